"""Array-level plant helpers: M(q), C(q, q̇) q̇, G(q) for a :class:`PlantConfig` (docs/model.md §1).

Both plant kinds: the 2-DOF closed form (``two_link``) and serial DH arms (``serial``;
friction and disturbance are not part of these three terms).
"""

from __future__ import annotations

import numpy as np

from aofstsm.config.tree import ConfigError, PlantConfig, RunConfig, TrajectoryConfig, validate
from aofstsm.plants import serial, two_link


def _row(plant):
    from aofstsm.engine.run import plant_row

    plant = PlantConfig() if plant is None else plant
    if plant.kind not in ("two_link", "serial"):
        # M, C q̇ and G one by one exist for the built-in arms; a plant member gives its terms
        raise ConfigError(
            "plant.kind",
            plant.kind,
            "'two_link' or 'serial' (a plant member's terms give M(q) "
            "and C q̇ + G + d together: aofstsm.family.resolve('plant', kind).terms)",
        )
    trajectory = TrajectoryConfig(kind="paper" if plant.kind == "two_link" else "sines")
    n = validate(RunConfig(plant=plant, trajectory=trajectory)).n_joints
    return plant_row(plant), n, plant.kind == "serial"


def _vec(x):
    return np.ascontiguousarray(x, dtype=np.float64)


def mass_matrix(q, plant: PlantConfig | None = None) -> np.ndarray:
    """Inertia matrix M(q), shape (n, n)."""
    p, n, is_serial = _row(plant)
    M = np.empty((n, n))
    if is_serial:
        serial.mass_matrix(p, _vec(q), M, np.empty(serial.work_length(n)))
    else:
        two_link.mass_matrix(p, _vec(q), M)
    return M


def coriolis_times_qdot(q, qdot, plant: PlantConfig | None = None) -> np.ndarray:
    """C(q, q̇) q̇, shape (n,)."""
    p, n, is_serial = _row(plant)
    out = np.empty(n)
    if is_serial:
        serial.coriolis_times_qdot(p, _vec(q), _vec(qdot), out, np.empty(serial.work_length(n)))
    else:
        two_link.coriolis_times_qdot(p, _vec(q), _vec(qdot), out)
    return out


def gravity(q, plant: PlantConfig | None = None) -> np.ndarray:
    """G(q), shape (n,); for ``two_link`` textbook or as printed per ``plant.gravity``."""
    p, n, is_serial = _row(plant)
    out = np.empty(n)
    if is_serial:
        serial.gravity(p, _vec(q), out, np.empty(serial.work_length(n)))
    else:
        two_link.gravity(p, _vec(q), out)
    return out
