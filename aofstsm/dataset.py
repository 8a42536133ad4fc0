"""The Parquet results dataset of a run or a sweep directory (floor 4: results ↔ files).

Layout, at the run directory (single run) or the sweep directory (``--multirun``)::

    summary/part-<first job>-<token>.parquet      one row per run
    timeseries/part-<first job>-<token>.parquet   long format, same token as its summary part

*Summary* columns: ``run_id`` (16 hex digits of the resolved config's hash), ``job`` (Hydra's
job number), ``status`` (ok / diverged / invalid) and ``message``; every resolved config field as
its own typed column (``controller.beta`` float64, ``seed`` int64, ``memory.kind`` string; a
per-joint field as ``controller.N[0]``, ``controller.N[1]``... plus ``controller.N`` when all joints
share one value); ``t_stop``; every metric of SPEC §8, overall (``rmse_after``) and per joint
(``rmse_after_j1``); ``wall_time`` (the run's share of its kernel call, s), ``finished_at``,
``overrides`` (the job's command-line overrides) and ``config`` (the resolved config as JSON).

*Time series* columns: ``run_id``, ``t``, ``joint`` (1-based) and one column per signal of
:data:`aofstsm.kernels.layout.SIGNAL_NAMES`, sorted by (run_id, t, joint) so that row-group
statistics prune a query for one run.

Every part carries provenance in its schema metadata: ``aofstsm.versions`` (aofstsm, numba,
numpy, pyarrow, python), ``aofstsm.command`` (the command line), ``aofstsm.config`` (the resolved
config of the launch) and whatever else the caller adds.

Writes are atomic: a part is written to a hidden temporary name (``.part-….tmp``), flushed to disk
and renamed, so a killed writer never leaves a partial ``part-*.parquet``; readers skip hidden
files. A time-series part is renamed before its summary part, and a run counts as written only
once its summary row is, so ``resume`` never trusts a half-written pair.
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
import os
import shlex
import sys
import time
import typing
import uuid
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, fields, is_dataclass
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from aofstsm import config as cfg
from aofstsm import metrics as met
from aofstsm.kernels.layout import SIGNAL_NAMES
from aofstsm.result import Result

SUMMARY = "summary"
TIMESERIES = "timeseries"
STATUS_INVALID = "invalid"
#: Rows per row group of the time series (a T = 10 s, 2-joint run is 20,000 rows).
TIMESERIES_ROW_GROUP = 1 << 17


# --------------------------------------------------------------------------------------------
# Identity
# --------------------------------------------------------------------------------------------


def _canonical(v):
    if isinstance(v, dict):
        return {k: _canonical(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_canonical(x) for x in v]
    if isinstance(v, int) and not isinstance(v, bool):
        return float(v)  # T = 1 and T = 1.0 are the same run
    return v


def _hash(payload) -> str:
    text = json.dumps(_canonical(payload), sort_keys=True, default=str)
    return hashlib.sha1(text.encode()).hexdigest()[:16]


def run_id(config: cfg.RunConfig) -> str:
    """Content id of a resolved run config: the same config (and seed) gives the same id."""
    return _hash(cfg.to_dict(config))


def invalid_run_id(overrides: Sequence[str]) -> str:
    """Id of a job that never became a valid config: a hash of its overrides."""
    return _hash({"invalid": list(overrides)})


# --------------------------------------------------------------------------------------------
# Typed columns from a config
# --------------------------------------------------------------------------------------------


def _float(v):
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return None
    return float(v)


def _int(v):
    return v if isinstance(v, int) and not isinstance(v, bool) else None


def _bool(v):
    return v if isinstance(v, bool) else None


def _str(v):
    return v if isinstance(v, str) else None


_SCALAR = {
    float: (pa.float64(), _float),
    int: (pa.int64(), _int),
    bool: (pa.bool_(), _bool),
    str: (pa.string(), _str),
}


def _flat_sequence(name, value, out):
    if isinstance(value, dict):  # a user member's parameters (controller.params, ...)
        for key, v in value.items():
            _flat_sequence(f"{name}.{key}", v, out)
    elif isinstance(value, (list, tuple)):
        for i, v in enumerate(value):
            _flat_sequence(f"{name}[{i}]", v, out)
    else:
        out[name] = (pa.float64(), _float(value))


@functools.cache
def _hints(cls) -> dict:
    return typing.get_type_hints(cls, vars(cfg))


def param_columns(config) -> dict[str, tuple[pa.DataType, object]]:
    """``{column: (arrow type, value)}`` for every field of a (possibly invalid) RunConfig."""
    try:
        n = config.n_joints
    except Exception:  # an invalid plant kind: per-joint fields are kept as given
        n = None
    out: dict[str, tuple[pa.DataType, object]] = {}

    def walk(obj, prefix):
        hints = _hints(type(obj))
        for f in fields(obj):
            value = getattr(obj, f.name)
            name = prefix + f.name
            hint = hints[f.name]
            if is_dataclass(value):
                walk(value, name + ".")
            elif hint in _SCALAR:
                typ, conv = _SCALAR[hint]
                out[name] = (typ, conv(value))
            elif hint == cfg.PerJoint:
                if isinstance(value, (list, tuple)):
                    values = list(value)
                    uniform = values[0] if values and all(v == values[0] for v in values) else None
                else:
                    values = [value] * (n or 1)
                    uniform = value
                out[name] = (pa.float64(), _float(uniform))
                for i, v in enumerate(values):
                    out[f"{name}[{i}]"] = (pa.float64(), _float(v))
            else:
                _flat_sequence(name, value, out)

    walk(config, "")
    return out


# --------------------------------------------------------------------------------------------
# Records → tables
# --------------------------------------------------------------------------------------------


@dataclass
class Record:
    """One summary row's source: a finished run, or a job that was refused."""

    job: int
    run_id: str
    overrides: list[str]
    config: cfg.RunConfig | None = None
    result: Result | None = None
    error: str | None = None
    finished_at: float = 0.0

    @property
    def status(self) -> str:
        return STATUS_INVALID if self.result is None else self.result.status

    @property
    def message(self) -> str:
        if self.result is None:
            return self.error or ""
        if self.result.diverged:
            return f"diverged at t = {self.result.t_stop:g} s"
        return ""

    def row(self) -> dict[str, tuple[pa.DataType, object]]:
        """Typed cells of this record's summary row."""
        row = {
            "run_id": (pa.string(), self.run_id),
            "job": (pa.int64(), int(self.job)),
            "status": (pa.string(), self.status),
            "message": (pa.string(), self.message),
        }
        if self.config is not None:
            row.update(param_columns(self.config))
        r = self.result
        row["t_stop"] = (pa.float64(), None if r is None else float(r.t_stop))
        if r is not None:
            for m, value in zip(met.METRIC_NAMES, met.overall(r.metrics), strict=True):
                row[m] = (pa.float64(), float(value))
            for i in range(r.metrics.shape[0]):
                for m, name in enumerate(met.METRIC_NAMES):
                    row[f"{name}_j{i + 1}"] = (pa.float64(), float(r.metrics[i, m]))
        else:
            for m in met.METRIC_NAMES:
                row[m] = (pa.float64(), None)
        wall = None if r is None or not math.isfinite(r.wall_time) else float(r.wall_time)
        row["wall_time"] = (pa.float64(), wall)
        row["finished_at"] = (pa.timestamp("ms", tz="UTC"), int(self.finished_at * 1000))
        row["overrides"] = (pa.string(), " ".join(self.overrides))
        config_json = None
        if self.config is not None:
            config_json = json.dumps(cfg.to_dict(self.config), default=str)
        row["config"] = (pa.string(), config_json)
        return row


def summary_table(records: Sequence[Record], metadata: dict[str, str] | None = None) -> pa.Table:
    """One row per record; columns typed from the configs' dataclass annotations."""
    rows = [r.row() for r in records]
    types: dict[str, pa.DataType] = {}
    for row in rows:
        for name, (typ, _) in row.items():
            types.setdefault(name, typ)
    schema = pa.schema([pa.field(n, t) for n, t in types.items()], metadata=metadata)
    columns = {n: [row[n][1] if n in row else None for row in rows] for n in types}
    return pa.Table.from_pydict(columns, schema=schema)


def timeseries_table(
    items: Iterable[tuple[str, Result]], metadata: dict[str, str] | None = None
) -> pa.Table | None:
    """Long-format time series of ``(run_id, result)`` pairs, sorted by (run_id, t, joint)."""
    items = sorted((i for i in items if i[1].timeseries is not None), key=lambda i: i[0])
    if not items:
        return None
    ids, ts, joints, signals = [], [], [], [[] for _ in SIGNAL_NAMES]
    for rid, r in items:
        n_rec, n, _ = r.timeseries.shape
        ids.append(np.full(n_rec * n, rid, dtype=object))
        ts.append(np.repeat(r.t, n))
        joints.append(np.tile(np.arange(1, n + 1, dtype=np.int16), n_rec))
        flat = r.timeseries.reshape(n_rec * n, -1)
        for s in range(len(SIGNAL_NAMES)):
            signals[s].append(flat[:, s])
    data = {
        "run_id": pa.array(np.concatenate(ids), type=pa.string()),
        "t": np.concatenate(ts),
        "joint": np.concatenate(joints),
    }
    for s, name in enumerate(SIGNAL_NAMES):
        data[name] = np.concatenate(signals[s])
    table = pa.table(data)
    return table.replace_schema_metadata(metadata)


# --------------------------------------------------------------------------------------------
# Provenance
# --------------------------------------------------------------------------------------------


def provenance(extra: dict[str, str] | None = None) -> dict[str, str]:
    """Schema metadata: package versions and the command line, plus ``extra``."""
    import numba

    import aofstsm

    meta = {
        "aofstsm.versions": json.dumps(
            {
                "aofstsm": aofstsm.__version__,
                "numba": numba.__version__,
                "numpy": np.__version__,
                "pyarrow": pa.__version__,
                "python": sys.version.split()[0],
            }
        ),
        "aofstsm.command": shlex.join([Path(sys.argv[0]).name, *sys.argv[1:]]),
    }
    meta.update(extra or {})
    return meta


# --------------------------------------------------------------------------------------------
# Atomic part files
# --------------------------------------------------------------------------------------------


def write_part(table: pa.Table, directory: Path, name: str, **options) -> Path:
    """Write ``table`` as ``directory/name`` through a hidden temporary file and a rename."""
    directory.mkdir(parents=True, exist_ok=True)
    final = directory / name
    tmp = directory / f".{name}.{os.getpid()}.tmp"
    try:
        pq.write_table(table, tmp, compression="zstd", **options)
        with open(tmp, "rb") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, final)
    finally:
        if tmp.exists():
            tmp.unlink()
    return final


def part_files(root, kind: str = SUMMARY) -> list[Path]:
    """The finished part files of ``kind`` under ``root`` (hidden temporaries excluded)."""
    return sorted(Path(root, kind).glob("part-*.parquet"))


def written_run_ids(root) -> set[str]:
    """Run ids with a summary row of status ok or diverged (what ``resume`` skips)."""
    done: set[str] = set()
    for path in part_files(root, SUMMARY):
        table = pq.read_table(path, columns=["run_id", "status"])
        for rid, status in zip(
            table.column("run_id").to_pylist(), table.column("status").to_pylist(), strict=True
        ):
            if status != STATUS_INVALID:
                done.add(rid)
    return done


def clean(root) -> list[Path]:
    """Remove temporaries of killed writers and time-series parts without a summary part.

    Call only while no other process writes into ``root`` (the batch launcher does, on resume).
    """
    removed = []
    summaries = {p.name for p in part_files(root, SUMMARY)}
    for kind in (SUMMARY, TIMESERIES):
        for tmp in Path(root, kind).glob(".part-*.tmp"):
            tmp.unlink()
            removed.append(tmp)
    for path in part_files(root, TIMESERIES):
        if path.name not in summaries:
            path.unlink()
            removed.append(path)
    return removed


class DatasetWriter:
    """Buffers records and writes them as paired summary/time-series parts.

    A flush happens when ``flush_rows`` summary rows or ``flush_bytes`` of time series are
    buffered, ``flush_seconds`` after the previous flush, and on :meth:`close`.
    """

    def __init__(
        self,
        root,
        metadata: dict[str, str] | None = None,
        *,
        flush_rows: int = 100_000,
        flush_bytes: int = 512 << 20,
        flush_seconds: float = 60.0,
    ):
        self.root = Path(root)
        self.metadata = provenance(metadata)
        self.flush_rows = flush_rows
        self.flush_bytes = flush_bytes
        self.flush_seconds = flush_seconds
        self._records: list[Record] = []
        self._bytes = 0
        self._last = time.monotonic()
        self.parts: list[Path] = []

    def add(self, record: Record) -> None:
        self._records.append(record)
        if record.result is not None and record.result.timeseries is not None:
            self._bytes += record.result.timeseries.nbytes
        if (
            len(self._records) >= self.flush_rows
            or self._bytes >= self.flush_bytes
            or time.monotonic() - self._last >= self.flush_seconds
        ):
            self.flush()

    def flush(self) -> None:
        self._last = time.monotonic()
        if not self._records:
            return
        records, self._records, self._bytes = self._records, [], 0
        name = f"part-{min(r.job for r in records):06d}-{uuid.uuid4().hex[:8]}.parquet"
        seen: set[str] = set()
        series = []
        for r in records:  # a run simulated once but asked for by two jobs is stored once
            if r.result is not None and r.run_id not in seen:
                seen.add(r.run_id)
                series.append((r.run_id, r.result))
        ts = timeseries_table(series, self.metadata)
        if ts is not None:
            self.parts.append(
                write_part(ts, self.root / TIMESERIES, name, row_group_size=TIMESERIES_ROW_GROUP)
            )
        self.parts.append(
            write_part(summary_table(records, self.metadata), self.root / SUMMARY, name)
        )

    def close(self) -> None:
        self.flush()
