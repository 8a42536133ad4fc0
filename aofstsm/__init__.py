"""aofstsm: a Numba-accelerated batch engine for fractional-order super-twisting SMC.

Public API: :func:`simulate`, :func:`simulate_batch`, :func:`tune` (gain tuning),
:func:`compare` (paired comparisons decided by the claims' rules), the typed
:class:`RunConfig` tree, and array-level helpers for the parts (GL operators, the differentiator,
the plant's terms).

Docstrings cite the project's model document, ``docs/model.md``, as "docs/model.md §N" or, for
short, "model §N" (its sections: plant, time stepping, noise, differentiator, fractional
memory, controllers, parameters, metrics, the paper's claims, n-joint arms, departures).
"""

from aofstsm._version import __version__
from aofstsm.config.tree import (
    ConfigError,
    ControllerConfig,
    MemoryConfig,
    MetricsConfig,
    NoiseConfig,
    ObserverConfig,
    OutputConfig,
    PlantConfig,
    RunConfig,
    TrajectoryConfig,
    from_dict,
    validate,
)
from aofstsm.engine import checks as _arm_checks  # noqa: F401 - registers M(q0) validation
from aofstsm.engine import result as _result
from aofstsm.engine.plant_api import coriolis_times_qdot, gravity, mass_matrix
from aofstsm.engine.result import BatchResult, Result
from aofstsm.engine.run import ensure_compiled, simulate, simulate_batch
from aofstsm.fractional import gl_operator, gl_weights, window_truncation_error
from aofstsm.metrics import METRIC_NAMES
from aofstsm.observers import differentiate
from aofstsm.trajectories import desired_trajectory


def _to_frame(results, kind):
    # Result.to_pandas() before the results floor was imported: import it (pandas with it) now;
    # importing it registers its own builder in place of this one.
    from aofstsm.results import frames

    return frames.to_frame(results, kind)


_result.register_frames(_to_frame)


def __getattr__(name):
    # aofstsm.tune (aofstsm/tuning/search.py) imports Optuna only when asked for (the [tune] extra)
    if name == "tune":
        from aofstsm.tuning.search import tune

        return tune
    # aofstsm.compare (aofstsm/study/compare.py) needs pandas and scipy: imported when asked for
    if name == "compare":
        from aofstsm.study.compare import compare

        return compare
    raise AttributeError(f"module 'aofstsm' has no attribute {name!r}")


__all__ = [
    "__version__",
    "METRIC_NAMES",
    "BatchResult",
    "ConfigError",
    "ControllerConfig",
    "MemoryConfig",
    "MetricsConfig",
    "NoiseConfig",
    "ObserverConfig",
    "OutputConfig",
    "PlantConfig",
    "Result",
    "RunConfig",
    "TrajectoryConfig",
    "compare",
    "coriolis_times_qdot",
    "desired_trajectory",
    "differentiate",
    "ensure_compiled",
    "from_dict",
    "gl_operator",
    "gl_weights",
    "gravity",
    "mass_matrix",
    "simulate",
    "simulate_batch",
    "tune",
    "validate",
    "window_truncation_error",
]
