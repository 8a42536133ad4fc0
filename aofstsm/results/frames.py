"""The one place that builds pandas frames from result objects (summary rows, long time series).

:mod:`aofstsm.engine.result` (``Result.to_pandas``, through the builder this module registers
there: the engine imports nothing of the results floor) and :mod:`aofstsm.results.read` (which
also reads the Parquet dataset) both use it.
"""

from __future__ import annotations

import typing
from collections.abc import Sequence

import numpy as np
import pandas as pd

from aofstsm import family
from aofstsm.engine import result as _result
from aofstsm.kernels.layout import SIGNAL_NAMES
from aofstsm.results import store as dataset

if typing.TYPE_CHECKING:
    from aofstsm.engine.result import Result


def summary_row(result: Result, run_id: str | None = None) -> dict:
    """One flat row: the run's content id (:func:`aofstsm.results.store.run_id`, the same text
    the Parquet dataset holds), the config's fields as the dataset names and types them
    (:func:`aofstsm.results.store.param_columns`: per-joint ``controller.N[0]`` ..., plus
    ``controller.N`` when all joints share a value), every declared parameter of its members
    as a float column (:func:`aofstsm.family.param_cells`: ``controller.params.k1``, defaults
    included), then status and metrics."""
    row = {"run_id": dataset.run_id(result.config) if run_id is None else run_id}
    row.update(dataset.param_columns(result.config))
    row.update(family.param_cells(result.config))
    row.update(result.summary())
    row["wall_time"] = result.wall_time
    row["code"] = result.code
    return row


def to_frame(results: Sequence[Result], kind: str = "summary") -> pd.DataFrame:
    """DataFrame of ``results``; ``kind`` is "summary" or "timeseries". ``run_id`` is the
    run's content id, as on disk; the summary's ``job`` is the run's place in ``results``."""
    if kind == "summary":
        rows = []
        for job, r in enumerate(results):
            row = summary_row(r)
            rows.append({"run_id": row.pop("run_id"), "job": job, **row})
        return pd.DataFrame(rows)
    if kind == "timeseries":
        frames = []
        for r in results:
            if r.timeseries is None:
                continue
            n_rec, n_joints, _ = r.timeseries.shape
            data = {
                "run_id": np.full(n_rec * n_joints, dataset.run_id(r.config), dtype=object),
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


_result.register_frames(to_frame)
