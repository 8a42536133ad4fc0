"""Results ↔ pandas (floor 4): tables from result objects.

Summary rows carry every resolved config field as its own column (``controller.beta`` ...), the
status, stop time, seed and all metrics (overall and per joint). Time series are long format:
one row per (run, sample, joint) with one column per signal. :func:`load` reads the Parquet
dataset a run or a sweep writes (layout in :mod:`aofstsm.results.store`); :func:`pivot` turns its
summary into a metric table (e.g. RMSE vs β per ν).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.dataset as ds
import pyarrow.parquet as pq

from aofstsm.kernels.layout import SIGNAL_NAMES
from aofstsm.results import store as dataset
from aofstsm.results.frames import summary_row, to_frame

__all__ = ["load", "pivot", "summary_row", "to_frame"]


# --------------------------------------------------------------------------------------------
# Reading a results dataset (see aofstsm.results.store for the layout)
# --------------------------------------------------------------------------------------------


def _roots(path) -> list[Path]:
    """Result roots at or below ``path``: directories holding a ``summary/`` folder."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"no results at {str(path)!r}")
    if path.is_file():
        raise ValueError(f"path = {str(path)!r} is not allowed: a run or sweep directory")
    if path.name in (dataset.SUMMARY, dataset.TIMESERIES):
        path = path.parent
    if (path / dataset.SUMMARY).is_dir():
        return [path]
    # Not below a folder that readers skip (names starting with '_' or '.': the quarantine of
    # damaged parts, dataset.DAMAGED, holds a summary/ folder of its own).
    return sorted(
        p.parent
        for p in path.rglob(dataset.SUMMARY)
        if p.is_dir() and not any(n[:1] in "_." for n in p.relative_to(path).parts)
    )


def _read_parts(paths, columns=None, filter=None) -> pa.Table:
    schema = pa.unify_schemas([pq.read_schema(p) for p in paths], promote_options="permissive")
    table = ds.dataset([str(p) for p in paths], schema=schema, format="parquet").to_table(
        columns=columns, filter=filter
    )
    return table


def _readable(root: Path, parts: list[Path]) -> list[Path]:
    """The parts whose footer reads. A damaged one (or a symbolic link) is named in one warning
    and left out, so one bad file never hides every other row; when the directory's writer
    lock is free it is moved out of the dataset too (:func:`aofstsm.results.store.damaged`),
    so that raw readers (pandas, DuckDB, polars) read the directory again. A directory being
    written, or one this user cannot write, keeps it in place."""
    good, bad = [], []
    for part in parts:
        try:
            dataset.check_part(part)
            good.append(part)
        except (OSError, pa.ArrowException) as err:
            bad.append((part, err))
    if bad:
        try:
            with dataset.writer_lock(root, timeout=0):
                for part, err in bad:
                    dataset.damaged(root, part, err, stacklevel=4, left="left out")
        except (dataset.DirectoryLocked, dataset.DatasetWriteError):
            for part, err in bad:
                dataset.damaged(root, part, err, stacklevel=4, left="left out")
    return good


def _summary(roots) -> pd.DataFrame:
    frames = []
    for root in roots:
        parts = _readable(root, dataset.part_files(root, dataset.SUMMARY))
        if not parts:
            continue
        df = _read_parts(parts).to_pandas()
        df["_part"] = np.repeat(
            [str(p.relative_to(root)) for p in parts],
            [pq.ParquetFile(p).metadata.num_rows for p in parts],
        )
        df["_root"] = str(root)
        frames.append(df)
    if not frames:
        return pd.DataFrame(columns=["run_id", "job", "status", "message"])
    df = pd.concat(frames, ignore_index=True)
    # Re-runs into the same directory: keep the latest row of each (run, job), and drop refused
    # jobs that a later run with the same overrides replaced.
    df = df.sort_values("finished_at", kind="stable").drop_duplicates(
        ["_root", "run_id", "job"], keep="last"
    )
    good = set(
        zip(
            df["_root"],
            df["overrides"].where(df["status"] != dataset.STATUS_INVALID),
            strict=True,
        )
    )
    stale = [
        s == dataset.STATUS_INVALID and (r, o) in good
        for r, o, s in zip(df["_root"], df["overrides"], df["status"], strict=True)
    ]
    df = df[~np.asarray(stale, dtype=bool)]
    return df.sort_values(["_root", "job"], kind="stable").reset_index(drop=True)


def _declared_cells(text, cache: dict) -> dict | None:
    """The typed parameter cells (:func:`aofstsm.family.param_cells`) of the run whose
    resolved config is the JSON ``text``; None when it cannot be rebuilt (a refused job, or a
    member module this process cannot import)."""
    import json

    from aofstsm import family
    from aofstsm.config.tree import ConfigError, from_dict

    if not isinstance(text, str):
        return None
    data = json.loads(text)
    # Only the members (observer included) and the arm decide the cells: one rebuild per
    # such combination.
    key = json.dumps(
        [data.get(k) for k in ("controller", "trajectory", "plant", "observer")],
        sort_keys=True,
        default=str,
    )
    if key not in cache:
        try:
            cache[key] = family.param_cells(from_dict(data))
        except (ConfigError, family.MemberError, ValueError, TypeError, KeyError):
            cache[key] = None
    return cache[key]


def _spread_params(frame: pd.DataFrame) -> pd.DataFrame:
    """Every declared parameter of each run's members as a float column
    (``controller.params.kp``, ``controller.params.k1[0]`` ..., defaults included: the values
    :func:`aofstsm.family.param_cells` gives the same run in memory), rebuilt from the row's
    resolved ``config``; a row whose members cannot be imported here falls back to the keys
    the user set (``controller.params``, JSON text). So a sweep over them pivots like any
    other field."""
    import json

    cache: dict = {}
    texts = frame["config"] if "config" in frame.columns else pd.Series(None, index=frame.index)
    rows = []
    for index, text in zip(frame.index, texts, strict=True):
        cells = _declared_cells(text, cache)
        if cells is None:
            cells = {}
            for name in [c for c in frame.columns if c.endswith(".params")]:
                given = frame.at[index, name]
                if isinstance(given, str):
                    cells.update({f"{name}.{k}": v for k, v in json.loads(given).items()})
        rows.append(cells)
    spread = pd.DataFrame(rows, index=frame.index)
    for column in spread.columns:
        values = spread[column]
        if values.map(lambda v: v is None or isinstance(v, (int, float))).all():
            values = values.astype("float64")
        frame[column] = values
    return frame


def load(path, kind: str = "summary", *, run=None, job=None, columns=None) -> pd.DataFrame:
    """Read a run's or a sweep's results as a DataFrame.

    Parameters
    ----------
    path : path-like
        A run or sweep directory (or its ``summary/``), or a folder above several of them.
    kind : {"summary", "timeseries"}
        One row per run, or the long-format time series.
    run : str or sequence of str, optional
        For ``"timeseries"``: only these run ids (row groups of other runs are not read).
    job : int or sequence of int, optional
        For ``"timeseries"``: only these job numbers (looked up in the summary).
    columns : sequence of str, optional
        Only these columns.

    Returns
    -------
    pandas.DataFrame
        Summary rows sorted by job (latest row per run when a directory was re-run), or the
        time series sorted by run id, t and joint.
    """
    roots = _roots(path)
    summary = _summary(roots)
    if kind == "summary":
        out = _spread_params(summary.drop(columns=["_part", "_root"], errors="ignore"))
        return out if columns is None else out[list(columns)]
    if kind != "timeseries":
        raise ValueError(f"kind = {kind!r} is not allowed: 'summary' or 'timeseries'")
    chosen = summary[summary["status"] != dataset.STATUS_INVALID] if len(summary) else summary
    if run is not None:
        runs = [run] if isinstance(run, str) else list(run)
        chosen = chosen[chosen["run_id"].isin(runs)]
    if job is not None:
        jobs = [job] if isinstance(job, (int, np.integer)) else list(job)
        chosen = chosen[chosen["job"].isin(jobs)]
    # One part per run: the one paired with its latest summary row (a run asked for by two
    # jobs, or re-run into the same directory, is read once).
    chosen = chosen.drop_duplicates(["_root", "run_id"], keep="last")
    frames = []
    for (root, part), rows in chosen.groupby(["_root", "_part"], sort=True):
        ts_path = Path(root, dataset.TIMESERIES, Path(part).name)
        if not ts_path.exists() or not _readable(Path(root), [ts_path]):
            continue
        ids = sorted(set(rows["run_id"]))
        table = pq.read_table(ts_path, columns=columns, filters=[("run_id", "in", ids)])
        frames.append(table.to_pandas())
    if not frames:
        return pd.DataFrame(columns=["run_id", "t", "joint", *SIGNAL_NAMES])
    df = pd.concat(frames, ignore_index=True)
    keys = [k for k in ("run_id", "t", "joint") if k in df.columns]
    return df.sort_values(keys, kind="stable").reset_index(drop=True) if keys else df


def _ambiguous(rows: pd.DataFrame, keys: list[str]) -> str | None:
    """The first cell of ``keys`` holding rows of more than one run, as one line naming the
    config columns whose values differ there (None when every cell is one run)."""
    runs = rows.groupby(keys, dropna=False)["run_id"].nunique()
    many = runs[runs > 1]
    if many.empty:
        return None
    coord = many.index[0] if len(keys) > 1 else (many.index[0],)
    cell = rows
    for k, v in zip(keys, coord, strict=True):
        cell = cell[cell[k].isna()] if pd.isna(v) else cell[cell[k] == v]
    config = [n for n, _ in dataset._config_layout() if n in cell.columns and n not in keys]
    differ = [n for n in config if cell[n].astype(str).nunique() > 1]
    where = ", ".join(f"{k} = {v!r}" for k, v in zip(keys, coord, strict=True))
    what = (
        "; ".join(f"{n}: {', '.join(sorted(cell[n].astype(str).unique()))}" for n in differ)
        or "no config column (the same config run as different run ids)"
    )
    return (
        f"pivot: the cell {where} holds {int(many.iloc[0])} different runs ({what}); "
        "select rows first, or pass aggfunc='mean' (or another) to combine them"
    )


def pivot(
    df: pd.DataFrame,
    metric: str = "rmse_after",
    index: str = "controller.beta",
    columns: str = "controller.nu",
    *,
    aggfunc: str | None = None,
    status: Sequence[str] | None = ("ok",),
) -> pd.DataFrame:
    """A metric as a table: ``index`` down, ``columns`` across (e.g. RMSE vs β per ν).

    Rows whose status is not in ``status`` (default: only ``ok`` runs) are left out, so a
    diverged run shows as a gap rather than as a number. A cell that holds rows of more than
    one run (two seeds, two grids in one directory) is refused with a ``ValueError`` naming
    the config columns that differ there, unless ``aggfunc`` (``"mean"``, ``"median"``, ...)
    says how to combine them: a pivot never averages silently. Rows of one run (one run id
    asked for by two jobs) are one value.
    """
    for name in (metric, index, columns):
        if name not in df.columns:
            raise KeyError(f"column {name!r} not in the results; known: {sorted(df.columns)}")
    rows = df if status is None else df[df["status"].isin(status)]
    if aggfunc is None:
        if "run_id" in rows.columns:
            rows = rows.drop_duplicates("run_id")
            problem = _ambiguous(rows, [index, columns])
            if problem is not None:
                raise ValueError(problem)
        aggfunc = "first"
    return rows.pivot_table(index=index, columns=columns, values=metric, aggfunc=aggfunc)
