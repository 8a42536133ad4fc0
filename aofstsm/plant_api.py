"""Array-level plant helpers: M(q), C(q, q̇) q̇, G(q) for a :class:`PlantConfig` (SPEC §1)."""

from __future__ import annotations

import numpy as np

from aofstsm.config import PlantConfig, RunConfig, validate
from aofstsm.plants import two_link


def _row(plant):
    from aofstsm.engine import plant_row

    plant = PlantConfig() if plant is None else plant
    validate(RunConfig(plant=plant))
    return plant_row(plant)


def mass_matrix(q, plant: PlantConfig | None = None) -> np.ndarray:
    """Inertia matrix M(q), shape (2, 2)."""
    M = np.empty((2, 2))
    two_link.mass_matrix(_row(plant), np.asarray(q, dtype=np.float64), M)
    return M


def coriolis_times_qdot(q, qdot, plant: PlantConfig | None = None) -> np.ndarray:
    """C(q, q̇) q̇, shape (2,)."""
    out = np.empty(2)
    two_link.coriolis_times_qdot(
        _row(plant), np.asarray(q, dtype=np.float64), np.asarray(qdot, dtype=np.float64), out
    )
    return out


def gravity(q, plant: PlantConfig | None = None) -> np.ndarray:
    """G(q), shape (2,), textbook or as printed per ``plant.gravity``."""
    out = np.empty(2)
    two_link.gravity(_row(plant), np.asarray(q, dtype=np.float64), out)
    return out
