"""Result objects: plain arrays for one run and for a batch.

Conversion to pandas lives on the results floor (:mod:`aofstsm.results.frames`), which registers
its builder here with :func:`register_frames`; the package's face (``aofstsm/__init__.py``)
registers one that imports it when first asked for. The engine thus never imports pandas, nor
anything above its floor.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field

import numpy as np

from aofstsm import metrics as met
from aofstsm.config.tree import RunConfig
from aofstsm.kernels.layout import SIGNAL_NAMES

#: Builds a pandas frame from result objects, ``(results, kind) -> DataFrame``: registered by the
#: results floor (:func:`register_frames`).
_to_frame = None


def register_frames(to_frame) -> None:
    """Install the builder of :meth:`Result.to_pandas` and :meth:`BatchResult.to_pandas`
    (``to_frame(results, kind)``, :func:`aofstsm.results.frames.to_frame`)."""
    global _to_frame
    _to_frame = to_frame


def _frame(results, kind: str):
    if _to_frame is None:  # only if aofstsm/__init__.py did not run, which Python never skips
        raise RuntimeError("no frame builder registered: import aofstsm.results.frames")
    return _to_frame(results, kind)


@dataclass
class Result:
    """One run's outcome.

    Attributes
    ----------
    config : RunConfig
        The validated config that produced it.
    status : {"ok", "diverged", "interrupted", "failed"}
        ``interrupted``: stopped by SIGINT/SIGTERM; ``failed``: could not run or finish.
    t_stop : float
        Time the run ended: T, the time divergence was detected or the run was interrupted
        (NaN for a run that never started).
    metrics : ndarray, shape (n_joints, N_METRICS)
        Per-joint metrics, columns ``aofstsm.metrics.METRIC_NAMES`` (docs/model.md §8).
    t : ndarray, shape (n_records,), or None
        Sample times of the time series (None when time series are off).
    timeseries : ndarray, shape (n_records, n_joints, N_SIGNALS), or None
        Signals ``aofstsm.kernels.layout.SIGNAL_NAMES`` per sample and joint.
    wall_time : float
        Seconds of kernel time attributed to this run (its batch's time / batch size).
    message : str
        Why a run failed or stopped ("" for ok and diverged runs).
    code : str
        Hex digest of the code the run executed: every module its kernel's code reaches and
        the toolchain's versions (`aofstsm.kernels.codegen.code`; "" for a run that
        never reached a kernel). ``resume`` re-runs a stored row whose code differs.
    """

    config: RunConfig
    status: str
    t_stop: float
    metrics: np.ndarray
    t: np.ndarray | None = None
    timeseries: np.ndarray | None = None
    wall_time: float = float("nan")
    message: str = ""
    code: str = ""

    @property
    def diverged(self) -> bool:
        return self.status == "diverged"

    @property
    def overall(self) -> dict[str, float]:
        """Overall metrics (joints combined, see ``aofstsm.metrics.overall``)."""
        values = met.overall(self.metrics)
        return dict(zip(met.METRIC_NAMES, map(float, values), strict=True))

    def metric(self, name: str, joint: int | None = None) -> float:
        """One metric, for a joint (1-based, as the columns ``rmse_after_j1`` …, the CLI's
        table and the time series' ``joint``) or overall (``joint=None``)."""
        if name not in met.METRIC_NAMES:
            raise KeyError(f"metric {name!r} unknown; known: {list(met.METRIC_NAMES)}")
        if joint is None:
            return self.overall[name]
        n = self.metrics.shape[0]
        if (
            isinstance(joint, bool)
            or not isinstance(joint, int | np.integer)
            or not 1 <= joint <= n
        ):
            raise ValueError(f"joint = {joint!r} is not allowed: 1 to {n} (joints count from 1)")
        return float(self.metrics[joint - 1, met.METRIC_NAMES.index(name)])

    def signal(self, name: str) -> np.ndarray:
        """A time-series signal, shape (n_records, n_joints)."""
        if self.timeseries is None:
            raise ValueError("this run kept no time series (output.timeseries = false)")
        if name not in SIGNAL_NAMES:
            raise KeyError(f"signal {name!r} unknown; known: {list(SIGNAL_NAMES)}")
        return self.timeseries[:, :, SIGNAL_NAMES.index(name)]

    def summary(self) -> dict:
        """Flat dict: status, t_stop, overall and per-joint metrics (``rmse_after_j1`` ...)."""
        row = {"status": self.status, "t_stop": self.t_stop, "seed": self.config.seed}
        row.update(self.overall)
        for i in range(self.metrics.shape[0]):
            for m, name in enumerate(met.METRIC_NAMES):
                row[f"{name}_j{i + 1}"] = float(self.metrics[i, m])
        return row

    def to_pandas(self, kind: str = "summary"):
        """DataFrame of the summary row (``kind="summary"``) or the time series (long format)."""
        return _frame([self], kind)


@dataclass
class BatchResult:
    """Results of [`simulate_batch`][aofstsm.simulate_batch], in the order of the configs."""

    results: list[Result] = field(default_factory=list)

    def __len__(self) -> int:
        return len(self.results)

    def __getitem__(self, index) -> Result:
        return self.results[index]

    def __iter__(self) -> Iterator[Result]:
        return iter(self.results)

    def to_pandas(self, kind: str = "summary"):
        """DataFrame with one row per run (``"summary"``) or the long time series."""
        return _frame(self.results, kind)
