"""Results ↔ pandas (floor 4): tables from result objects.

Summary rows carry every resolved config field as its own column (``controller.beta`` ...), the
status, stop time, seed and all metrics (overall and per joint). Time series are long format:
one row per (run, sample, joint) with one column per signal.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from aofstsm.config import PER_JOINT_FIELDS, _per_joint, flatten
from aofstsm.kernels.layout import SIGNAL_NAMES
from aofstsm.result import Result


def summary_row(result: Result, run_id: int) -> dict:
    """One flat row: config fields (per-joint ones as ``key.j1``, ``key.j2`` ... so every column
    has one type whether a run gave a scalar or a list), then status and metrics."""
    row = {"run_id": run_id}
    n = result.metrics.shape[0]
    for key, value in flatten(result.config).items():
        if key in PER_JOINT_FIELDS:
            for j, v in enumerate(_per_joint(key, value, n)):
                row[f"{key}.j{j + 1}"] = v
        elif isinstance(value, list):
            row[key] = str(value)
        elif value is None:
            row[key] = float("nan")
        else:
            row[key] = value
    row.update(result.summary())
    row["wall_time"] = result.wall_time
    return row


def to_frame(results: Sequence[Result], kind: str = "summary") -> pd.DataFrame:
    """DataFrame of ``results``; ``kind`` is "summary" or "timeseries"."""
    if kind == "summary":
        return pd.DataFrame([summary_row(r, i) for i, r in enumerate(results)])
    if kind == "timeseries":
        frames = []
        for run_id, r in enumerate(results):
            if r.timeseries is None:
                continue
            n_rec, n_joints, _ = r.timeseries.shape
            data = {
                "run_id": np.full(n_rec * n_joints, run_id, dtype=np.int64),
                "t": np.repeat(r.t, n_joints),
                "joint": np.tile(np.arange(1, n_joints + 1), n_rec),
            }
            for s, name in enumerate(SIGNAL_NAMES):
                data[name] = r.timeseries[:, :, s].reshape(-1)
            frames.append(pd.DataFrame(data))
        if not frames:
            return pd.DataFrame(columns=["run_id", "t", "joint", *SIGNAL_NAMES])
        return pd.concat(frames, ignore_index=True)
    raise ValueError(f"kind = {kind!r} is not allowed: 'summary' or 'timeseries'")
