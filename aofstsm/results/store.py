"""The Parquet results dataset of a run or a sweep directory (floor 4: results ↔ files).

Layout, at the run directory (single run) or the sweep directory (``--multirun``)::

    summary/part-<first job>-<token>.parquet      one row per job
    timeseries/part-<first job>-<token>.parquet   long format, same token as its summary part
    launches.jsonl                                one line per launch into the directory
    grid.json                                     the grid's fixed config (its identity)
    _damaged/summary/, _damaged/timeseries/       parts that could not be read (quarantine)
    .aofstsm.lock                                 the writers' lock

*Summary*: one schema for every part (:func:`summary_schema`), whatever its rows, launcher or
plant, so that pandas, ``pyarrow.dataset``, DuckDB and polars read a directory whole. Columns:
``run_id`` (16 hex digits of the resolved config's hash: the run's identity), ``job`` (unique in
the directory across launches), ``status`` (ok / diverged / failed / interrupted / invalid) and
``message`` (why it failed, was stopped, diverged or was refused); every resolved config field as
its own typed column (``controller.beta`` float64, ``seed`` int64, ``memory.kind`` string); a
per-joint field as ``controller.N`` (the value every joint shares, else null) plus
``controller.N[0]`` … ``controller.N[7]`` (null beyond the plant's joints); ``n_joints``;
``t_stop``; every metric of model §8 overall (``rmse_after``) and for joints 1 … 8
(``rmse_after_j1`` …); ``wall_time`` (the run's share of its kernel call, s), ``code`` (hex
digest of the code the run executed, :func:`aofstsm.kernels.codegen.code`), ``finished_at``,
``launch`` (its line in ``launches.jsonl``), ``hydra_job`` (Hydra's ``job.num`` in that launch),
``overrides`` (the job's command-line overrides) and ``config`` (the resolved config as JSON,
every value, also of a plant with more than :data:`MAX_JOINTS` joints). Nulls where a row has no
value (a refused job's metrics, a failed run's ``t_stop``).

*Time series* columns: ``run_id``, ``t``, ``joint`` (1-based) and one column per signal of
:data:`aofstsm.kernels.layout.SIGNAL_NAMES`, sorted by (run_id, t, joint) so that row-group
statistics prune a query for one run.

Every part carries provenance in its schema metadata: ``aofstsm.versions`` (aofstsm, numba,
numpy, pyarrow, python), ``aofstsm.command`` (the command line), ``aofstsm.config`` (the resolved
config of the launch) and whatever else the caller adds.

Writes are atomic: a part is written to a hidden temporary named after its writer
(``.part-….HOST.PID.tmp``), fsynced, renamed, and the directory fsynced, so a killed writer never
leaves a partial ``part-*.parquet``; readers skip hidden files. A time-series part is renamed
before its summary part, and a run counts as written only once its summary row is, so
``resume`` never trusts a half-written pair. No file is opened through a symbolic link
(``O_NOFOLLOW``; a link is refused in one line).

Any number of processes write one directory at once: each writes its own uniquely named parts
under a *shared* hold of the directory's lock (:func:`writer_lock`), and takes it *exclusively*,
blocking up to :data:`LOCK_TIMEOUT`, only for the short steps that must see the directory
whole: checking the grid's identity (:func:`claim_grid`), cleaning up after dead writers
(:func:`clean`), indexing the rows and recording a launch with a reserved range of job numbers
(:class:`JobIndex`, :func:`record_launch`), and compacting superseded rows at the end of every
launch (:func:`superseded`, :func:`compact`). An OS error (disk full, read-only, file-size
limit) is one :class:`DatasetWriteError` line naming the path and the cause; what was written
stays, and no temporary is left.
"""

from __future__ import annotations

import errno
import fcntl
import functools
import hashlib
import json
import math
import os
import shlex
import socket
import sys
import time
import typing
import uuid
from collections.abc import Iterable, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, fields, is_dataclass
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.compute  # noqa: F401  (pa.compute)
import pyarrow.parquet as pq

from aofstsm import metrics as met
from aofstsm.config import tree as cfg
from aofstsm.kernels.layout import SIGNAL_NAMES

if typing.TYPE_CHECKING:  # annotations only: result -> frames -> dataset must not loop back
    from aofstsm.engine.result import Result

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


@functools.cache
def _hints(cls) -> dict:
    return typing.get_type_hints(cls, vars(cfg))


#: Per-joint columns exist for joints 1 … MAX_JOINTS in every part, whatever the plant's joint
#: count (null beyond it), so that every part of every dataset has one schema. A plant with more
#: joints keeps joints above MAX_JOINTS in ``config`` (JSON), in the overall metrics and in the
#: time series.
MAX_JOINTS = 8
#: Fixed-width list fields that are not per joint: ``name[i]`` for i < width.
_FIXED_WIDTH = {
    "plant.gravity_vector": 3,
    "observer.lambdas": 3,
    # ς̂(0) as 3 numbers shared by every joint (null when the joints' rows differ).
    "controller.sigma_hat0": 3,
}
#: Fields that are columns only through ``config`` (JSON) and ``n_joints``: the links of a
#: serial arm (a table of their own, not a value).
_NOT_COLUMNS = {"plant.links"}
#: Per-joint fields that may also hold lists of terms per joint (``sines``): a joint's column is
#: its value when that joint has one term, null when it has several.
_TERMS = {"trajectory.amplitude", "trajectory.frequency", "trajectory.phase"}


def _params_text(value):
    """A member's own parameters (``controller.params``) as JSON text, null when it has none;
    :func:`aofstsm.results.read.load` spreads them into ``controller.params.<name>`` columns."""
    if not isinstance(value, dict) or not value:
        return None
    return json.dumps(value, sort_keys=True, default=str)


def _number_or_none(v):
    if isinstance(v, (list, tuple)) and len(v) == 1:
        v = v[0]
    return _float(v)


def _per_joint_cells(name, value, n, out):
    """``name`` (the value all joints share, else null) and ``name[0]`` … ``name[MAX−1]``."""
    if isinstance(value, (list, tuple)):
        values = [_number_or_none(v) for v in value]
        shared = values[0] if values and all(v == values[0] for v in values) else None
    else:
        shared = _float(value)
        values = [shared] * (n if n is not None else 1)
    out[name] = shared
    for i in range(MAX_JOINTS):
        out[f"{name}[{i}]"] = values[i] if i < len(values) else None


def _fixed_cells(name, value, width, out):
    if (
        isinstance(value, (list, tuple))
        and value
        and all(isinstance(r, (list, tuple)) for r in value)
    ):  # one row per joint: the shared row, if the joints agree
        rows = [tuple(r) for r in value]
        value = rows[0] if all(r == rows[0] for r in rows) else ()
    value = list(value) if isinstance(value, (list, tuple)) else []
    for i in range(width):
        out[f"{name}[{i}]"] = _float(value[i]) if i < len(value) else None


def _config_layout() -> list[tuple[str, pa.DataType]]:
    """Every config column, in order, with its type: from the dataclass annotations alone."""
    layout: list[tuple[str, pa.DataType]] = []

    def walk(cls, prefix):
        hints = _hints(cls)
        for f in fields(cls):
            name = prefix + f.name
            hint = hints[f.name]
            if is_dataclass(hint):
                walk(hint, name + ".")
            elif name in _NOT_COLUMNS:
                continue
            elif hint is dict:  # a member's own parameters: one JSON text column
                layout.append((name, pa.string()))
            elif hint in _SCALAR:
                layout.append((name, _SCALAR[hint][0]))
            elif name in _FIXED_WIDTH:
                layout.extend((f"{name}[{i}]", pa.float64()) for i in range(_FIXED_WIDTH[name]))
            elif hint == cfg.PerJoint or name in _TERMS:
                layout.append((name, pa.float64()))
                layout.extend((f"{name}[{i}]", pa.float64()) for i in range(MAX_JOINTS))
            else:  # float | None and the like
                layout.append((name, pa.float64()))

    walk(cfg.RunConfig, "")
    layout.append(("n_joints", pa.int64()))
    return layout


def param_columns(config) -> dict[str, object]:
    """``{column: value}`` of every config column (:func:`summary_schema`) of a (possibly
    invalid) RunConfig; a value of the wrong type becomes null."""
    try:
        n = config.n_joints
    except Exception:  # an invalid plant kind: per-joint fields are kept as given
        n = None
    out: dict[str, object] = {}

    def walk(obj, prefix):
        hints = _hints(type(obj))
        for f in fields(obj):
            value = getattr(obj, f.name)
            name = prefix + f.name
            hint = hints[f.name]
            if is_dataclass(value):
                walk(value, name + ".")
            elif name in _NOT_COLUMNS:
                continue
            elif hint is dict:
                out[name] = _params_text(value)
            elif hint in _SCALAR:
                out[name] = _SCALAR[hint][1](value)
            elif name in _FIXED_WIDTH:
                _fixed_cells(name, value, _FIXED_WIDTH[name], out)
            elif hint == cfg.PerJoint or name in _TERMS:
                _per_joint_cells(name, value, n, out)
            else:
                out[name] = _float(value)

    walk(config, "")
    out["n_joints"] = n
    return out


_HEAD = [
    ("run_id", pa.string()),
    ("job", pa.int64()),
    ("status", pa.string()),
    ("message", pa.string()),
]


def _tail() -> list[tuple[str, pa.DataType]]:
    cols = [("t_stop", pa.float64())]
    cols += [(m, pa.float64()) for m in met.METRIC_NAMES]
    cols += [(f"{m}_j{i + 1}", pa.float64()) for i in range(MAX_JOINTS) for m in met.METRIC_NAMES]
    cols += [
        ("wall_time", pa.float64()),
        ("code", pa.string()),
        ("finished_at", pa.timestamp("ms", tz="UTC")),
        ("launch", pa.int64()),
        ("hydra_job", pa.int64()),
        ("overrides", pa.string()),
        ("config", pa.string()),
    ]
    return cols


@functools.cache
def summary_schema() -> pa.Schema:
    """The one schema of every summary part: bookkeeping, every config column, every metric
    overall and for joints 1 … MAX_JOINTS, typed the same whatever the rows hold."""
    return pa.schema([pa.field(n, t) for n, t in _HEAD + _config_layout() + _tail()])


#: The one schema of every time-series part.
TIMESERIES_SCHEMA = pa.schema(
    [("run_id", pa.string()), ("t", pa.float64()), ("joint", pa.int16())]
    + [(name, pa.float64()) for name in SIGNAL_NAMES]
)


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
    #: Which launch into the directory wrote it (its line in ``launches.jsonl``), and the job's
    #: number within that launch (Hydra's ``job.num``); ``job`` is unique in the directory.
    launch: int | None = None
    hydra_job: int | None = None

    @property
    def status(self) -> str:
        return STATUS_INVALID if self.result is None else self.result.status

    @property
    def message(self) -> str:
        if self.result is None:
            return self.error or ""
        if self.result.message:
            return self.result.message
        if self.result.diverged:
            return f"diverged at t = {self.result.t_stop:g} s"
        return ""

    def row(self) -> dict[str, object]:
        """This record's summary cells by column name (absent columns are null)."""
        row: dict[str, object] = {
            "run_id": self.run_id,
            "job": int(self.job),
            "status": self.status,
            "message": self.message,
        }
        if self.config is not None:
            row.update(param_columns(self.config))
        r = self.result
        if r is not None:
            row["t_stop"] = None if not math.isfinite(r.t_stop) else float(r.t_stop)
            for m, value in zip(met.METRIC_NAMES, met.overall(r.metrics), strict=True):
                row[m] = float(value)
            for i in range(min(r.metrics.shape[0], MAX_JOINTS)):
                for m, name in enumerate(met.METRIC_NAMES):
                    row[f"{name}_j{i + 1}"] = float(r.metrics[i, m])
            row["wall_time"] = float(r.wall_time) if math.isfinite(r.wall_time) else None
            row["code"] = r.code or None
        row["finished_at"] = int(self.finished_at * 1000)
        row["launch"] = self.launch
        row["hydra_job"] = self.hydra_job
        row["overrides"] = " ".join(self.overrides)
        if self.config is not None:
            row["config"] = json.dumps(cfg.to_dict(self.config), default=str)
        return row


def summary_table(records: Sequence[Record], metadata: dict[str, str] | None = None) -> pa.Table:
    """One row per record, in the one summary schema (:func:`summary_schema`)."""
    schema = summary_schema().with_metadata(metadata)
    tables = []
    for start in range(0, max(1, len(records)), 1000):  # rows as dicts, 1,000 at a time
        rows = [r.row() for r in records[start : start + 1000]]
        columns = {f.name: [row.get(f.name) for row in rows] for f in schema}
        tables.append(pa.Table.from_pydict(columns, schema=schema))
    return pa.concat_tables(tables)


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
    return pa.table(data, schema=TIMESERIES_SCHEMA.with_metadata(metadata))


# --------------------------------------------------------------------------------------------
# Provenance
# --------------------------------------------------------------------------------------------


def provenance(extra: dict[str, str] | None = None) -> dict[str, str]:
    """Schema metadata: package versions and the command line, plus ``extra``."""
    import numba

    from aofstsm._version import __version__

    meta = {
        "aofstsm.versions": json.dumps(
            {
                "aofstsm": __version__,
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


class DatasetWriteError(OSError):
    """A part could not be written (disk full, read-only directory, file-size limit): the
    message is one line naming the path and the cause; parts written before it are kept."""

    def __str__(self) -> str:  # the line itself, without OSError's "[Errno N]" prefix
        return self.strerror or super().__str__()


_HOST = socket.gethostname().replace(".", "_")


def _fsync_dir(directory: Path) -> None:
    # The rename is durable only once the directory entry is on disk.
    fd = os.open(directory, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def write_part(table: pa.Table, directory: Path, name: str, **options) -> Path:
    """Write ``table`` as ``directory/name`` through a hidden temporary file and a rename.

    The temporary is named after its writer (``.NAME.HOST.PID.tmp``) so that :func:`clean`
    removes only the temporaries of dead writers; the file and then the directory are fsynced.
    Raises :class:`DatasetWriteError` (one line: path and cause) on any OS error.
    """
    final = directory / name
    tmp = directory / f".{name}.{_HOST}.{os.getpid()}.tmp"
    try:
        try:
            directory.mkdir(parents=True, exist_ok=True)
            tmp.unlink(missing_ok=True)  # a leftover of a dead writer with our pid, or a link
            # Created here, exclusively and never through a symbolic link, then filled.
            # Unbuffered: pyarrow buffers already, and a write error surfaces at its write.
            fd = open_nofollow(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL)
            with os.fdopen(fd, "wb", buffering=0) as fh:
                pq.write_table(table, fh, compression="zstd", **options)
                os.fsync(fh.fileno())
            os.replace(tmp, final)
            _fsync_dir(directory)
        finally:
            try:
                tmp.unlink()
            except OSError:
                pass
    except DatasetWriteError:
        raise
    except OSError as err:
        raise _write_error(final, err) from err
    return final


def write_text(path: Path, text: str) -> Path:
    """Write a small text file atomically: a temporary created exclusively (never through a
    symbolic link), fsynced and renamed over ``path`` (a link there is replaced, not
    followed). Raises :class:`DatasetWriteError` (one line) on any OS error."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{_HOST}.{os.getpid()}.tmp")
    try:
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp.unlink(missing_ok=True)
            fd = open_nofollow(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL)
            try:
                _write_all(fd, text.encode())
                os.fsync(fd)
            finally:
                os.close(fd)
            os.replace(tmp, path)
        finally:
            tmp.unlink(missing_ok=True)
    except DatasetWriteError:
        raise
    except OSError as err:
        raise _write_error(path, err) from err
    return path


def part_files(root, kind: str = SUMMARY) -> list[Path]:
    """The finished part files of ``kind`` under ``root`` (hidden temporaries excluded)."""
    return sorted(Path(root, kind).glob("part-*.parquet"))


#: Statuses of a run that ``resume`` does not run again.
FINISHED = ("ok", "diverged")
_INDEX_COLUMNS = ["run_id", "job", "status", "finished_at", "overrides"]
#: Columns :func:`read_index` adds to those asked for, null where a part lacks them.
_INDEX_EXTRA = [("code", pa.string()), ("launch", pa.int64())]


#: Where damaged parts go (``ROOT/_damaged/summary/``, ``ROOT/_damaged/timeseries/``): out of
#: the read path of every reader, since pyarrow's dataset discovery skips names starting with
#: ``_`` and a glob of ``summary/*.parquet`` does not reach it.
DAMAGED = "_damaged"


def holds_exclusive(root) -> bool:
    """Whether this process holds ``root``'s writer lock exclusively (:func:`writer_lock`)."""
    held = _locks.get(str(Path(root).resolve()))
    return held is not None and held[2] == fcntl.LOCK_EX


def quarantine(root, path: Path) -> Path:
    """Move the damaged part ``path`` (of ``summary/`` or ``timeseries/``) to
    ``ROOT/_damaged/<kind>/`` (:data:`DAMAGED`), out of every reader's way, and a summary
    part's time-series partner with it (their pairing kept); returns where ``path`` went.

    Call under the exclusive writer lock. A symbolic link is moved as the link itself, never
    followed. Raises OSError when it cannot be moved (a read-only directory).
    """
    root = Path(root)
    kind = path.parent.name
    moves = [path]
    if kind == SUMMARY:
        partner = root / TIMESERIES / path.name
        if partner.exists() or partner.is_symlink():
            moves.append(partner)
    out = None
    for source in moves:
        folder = root / DAMAGED / source.parent.name
        folder.mkdir(parents=True, exist_ok=True)
        target = folder / source.name
        if target.exists() or target.is_symlink():  # damaged twice under one name: keep both
            target = folder / f"{source.stem}.{uuid.uuid4().hex[:8]}{source.suffix}"
        os.rename(source, target)
        _fsync_dir(source.parent)
        out = out or target
    return out


def _reason(err: BaseException) -> str:
    return " ".join(str(getattr(err, "strerror", None) or err).split())


def damaged(
    root, path: Path, err: BaseException, *, stacklevel: int = 2, left="treated as missing"
):
    """Say in one warning that the part ``path`` cannot be read (``err``) and, when this
    process holds ``root``'s lock exclusively, quarantine it (:func:`quarantine`) so that
    raw readers (pandas, pyarrow.dataset, DuckDB, polars) read the directory again."""
    import warnings

    where = ""
    if holds_exclusive(root):
        try:
            where = f"; moved to {quarantine(root, path)}"
        except OSError as move:
            where = f"; left in place ({_reason(move)})"
    warnings.warn(
        f"cannot read {path}: {_reason(err)}{where}; its rows are {left}",
        stacklevel=stacklevel + 1,
    )


def check_part(path: Path) -> None:
    """Raise OSError or ArrowException when ``path`` is not a readable Parquet part (a symbolic
    link counts as unreadable: aofstsm never follows one)."""
    if path.is_symlink():
        raise OSError(errno.ELOOP, "a symbolic link, which aofstsm never follows")
    pq.read_metadata(path)


def read_index(
    root,
    columns: Sequence[str] = _INDEX_COLUMNS,
    paths: Sequence[Path] | None = None,
    progress=None,
) -> dict[str, pa.Table]:
    """``{part name: table of columns}`` of every readable summary part under ``root`` (of
    ``paths`` only, when given); ``progress(parts read, rows read)`` is called after each part
    (a resume's running count).

    A part that cannot be read (garbage, truncated, a symbolic link) is named in one warning
    and treated as missing: its jobs count as never written, so ``resume`` runs them again.
    Under the exclusive writer lock (a launch's indexing, a compaction) it is moved out of the
    dataset as well (:func:`damaged`).
    """
    out = {}
    rows = 0
    for done, path in enumerate(part_files(root, SUMMARY) if paths is None else paths, 1):
        try:
            if path.is_symlink():
                raise OSError(errno.ELOOP, "a symbolic link, which aofstsm never follows")
            # The code each row ran (resume re-runs a row of other code) and the launch that
            # wrote it: null in a part written before the column existed.
            extra = [(n, t) for n, t in _INDEX_EXTRA if n not in columns]
            try:
                table = pq.read_table(path, columns=[*columns, *(n for n, _ in extra)])
            except pa.ArrowInvalid:  # an older part without them (or a damaged one)
                names = set(pq.read_schema(path).names)
                table = pq.read_table(
                    path, columns=[*columns, *(n for n, _ in extra if n in names)]
                )
                for name, kind in extra:
                    if name not in names:
                        table = table.append_column(name, pa.nulls(table.num_rows, kind))
            out[path.name] = table
            rows += table.num_rows
        except (OSError, pa.ArrowException) as err:
            damaged(root, path, err)
        if progress is not None:
            progress(done, rows)
    return out


def written_run_ids(root, code: str | None = None) -> set[str]:
    """Run ids with a summary row of status ok or diverged (what ``resume`` skips); with
    ``code``, only rows that ran that code (a row of other code is run again)."""
    done: set[str] = set()
    for table in read_index(root, ["run_id", "status"]).values():
        for rid, status, row_code in zip(
            table.column("run_id").to_pylist(),
            table.column("status").to_pylist(),
            table.column("code").to_pylist(),
            strict=True,
        ):
            if status in FINISHED and (code is None or row_code == code):
                done.add(rid)
    return done


def superseded(tables: dict[str, pa.Table]) -> set[tuple[str, str, int]]:
    """(part, run id, job) of every row that :func:`aofstsm.results.read.load` would not show:
    an older row of the same (run id, job), and a refused (``invalid``) row whose overrides a
    valid row of the directory has. :func:`compact` removes them, so that raw readers (pandas,
    DuckDB, polars) see one row per job as ``load`` does.

    Vectorised (a resumed directory holds a million rows); only rows of a repeated key are
    looked at one by one.
    """
    if not tables:
        return set()
    pieces = []
    for part, table in sorted(tables.items()):
        n = table.num_rows
        pieces.append(
            table.select(_INDEX_COLUMNS)
            .append_column("part", pa.repeat(pa.scalar(part), n).cast(pa.string()))
            .append_column("row", pa.array(np.arange(n, dtype=np.int64)))
        )
    rows = pa.concat_tables(pieces)
    out = set()
    repeated = None
    # Distinct job numbers (most directories) repeat no (run id, job): no grouping.
    if pa.compute.count_distinct(rows.column("job")).as_py() < rows.num_rows:
        counts = rows.group_by(["run_id", "job"]).aggregate([("row", "count")])
        repeated = counts.filter(pa.compute.greater(counts.column("row_count"), 1))
    if repeated is not None and repeated.num_rows:
        ids = pa.array(sorted(set(repeated.column("run_id").to_pylist())), pa.string())
        few = rows.filter(pa.compute.is_in(rows.column("run_id"), value_set=ids))
        at = few.column("finished_at").cast(pa.int64()).to_pylist()  # ms since the epoch
        latest: dict[tuple[str, int], tuple] = {}
        keyed = []
        for rid, job, part, i, t in zip(
            few.column("run_id").to_pylist(),
            few.column("job").to_pylist(),
            few.column("part").to_pylist(),
            few.column("row").to_pylist(),
            at,
            strict=True,
        ):
            key, order = (rid, int(job)), (t if t is not None else -(1 << 62), part, i)
            keyed.append((part, key, order))
            if key not in latest or order > latest[key]:
                latest[key] = order
        out |= {(part, *key) for part, key, order in keyed if latest[key] != order}
    invalid = pa.compute.equal(rows.column("status"), STATUS_INVALID)
    if pa.compute.any(invalid).as_py():
        valid = rows.filter(pa.compute.invert(invalid)).column("overrides").unique()
        refused = rows.filter(invalid)
        stale = refused.filter(pa.compute.is_in(refused.column("overrides"), value_set=valid))
        out |= set(
            zip(
                stale.column("part").to_pylist(),
                stale.column("run_id").to_pylist(),
                [int(j) for j in stale.column("job").to_pylist()],
                strict=True,
            )
        )
    return out


def _writer_alive(tmp: Path) -> bool:
    """Whether the process that writes the temporary ``tmp`` may still be running."""
    parts = tmp.name.rsplit(".", 3)  # .NAME . HOST . PID . tmp
    try:
        pid = int(parts[-2])
    except (ValueError, IndexError):
        return False
    host = parts[-3] if len(parts) >= 4 else _HOST
    if host != _HOST:
        return True  # another machine's writer: its lock is what protects it
    if pid == os.getpid():
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def clean(root) -> list[Path]:
    """Remove temporaries of dead writers and time-series parts without a summary part, and
    quarantine time-series parts that cannot be read (:func:`damaged`).

    Runs under the directory's writer lock (:func:`writer_lock`), so no live writer of this
    package is between a write and its rename; a temporary whose writer process still runs is
    kept all the same.
    """
    removed = []
    root = Path(root)
    with writer_lock(root):
        summaries = {p.name for p in part_files(root, SUMMARY)}
        for kind in (SUMMARY, TIMESERIES):
            for tmp in sorted(Path(root, kind).glob(".part-*.tmp")):
                if not _writer_alive(tmp):
                    tmp.unlink()
                    removed.append(tmp)
        for path in part_files(root, TIMESERIES):
            if path.name not in summaries:
                path.unlink()
                removed.append(path)
                continue
            try:
                check_part(path)
            except (OSError, pa.ArrowException) as err:  # its runs' series count as gone
                damaged(root, path, err)
    return removed


# --------------------------------------------------------------------------------------------
# The writer lock and the launch record of a directory
# --------------------------------------------------------------------------------------------

LOCK_NAME = ".aofstsm.lock"
LAUNCHES = "launches.jsonl"


class DirectoryLocked(RuntimeError):
    """Another process held the results directory's lock for longer than the timeout."""


#: Seconds a writer waits for the directory's lock before it gives up (:func:`writer_lock`).
#: The lock guards only short steps (indexing, recording a launch, compaction), never a run.
LOCK_TIMEOUT = 600.0
_LOCK_POLL = 0.05

_locks: dict[str, list] = {}  # resolved root -> [fd, depth, mode]


def open_nofollow(path: Path, flags: int, mode: int = 0o644) -> int:
    """``os.open`` that refuses a symbolic link at ``path`` (``O_NOFOLLOW``): a planted link
    must never make this package truncate or append to the file it points at. Raises
    :class:`DatasetWriteError` (one line: the path and the cause) on any OS error."""
    try:
        return os.open(path, flags | os.O_NOFOLLOW | getattr(os, "O_CLOEXEC", 0), mode)
    except OSError as err:
        if err.errno == errno.ELOOP:
            raise DatasetWriteError(
                err.errno,
                f"cannot write {path}: it is a symbolic link, which aofstsm never follows",
            ) from err
        raise _write_error(path, err) from err


def _write_all(fd: int, data: bytes) -> None:
    """Write every byte: ``os.write`` may write part of it (a file-size limit, a full disk), and
    only the next write says why."""
    view = memoryview(data)
    while view:
        view = view[os.write(fd, view) :]


def _write_error(path, err: OSError) -> DatasetWriteError:
    cause = err.strerror or str(err)
    if err.errno is not None:
        cause = f"{cause} ({errno.errorcode.get(err.errno, err.errno)})"
    return DatasetWriteError(err.errno, f"cannot write {path}: {cause}")


def _flock(fd: int, op: int, root: Path, timeout: float) -> None:
    """``flock(fd, op)``, blocking up to ``timeout`` seconds (polled, so that a signal handler
    runs meanwhile and a dead holder is waited for no longer than the kernel takes to release)."""
    deadline = time.monotonic() + timeout
    while True:
        try:
            fcntl.flock(fd, op | fcntl.LOCK_NB)
            return
        except BlockingIOError:
            if time.monotonic() >= deadline:
                holder = os.pread(fd, 4096, 0).decode(errors="replace").strip()
                raise DirectoryLocked(
                    f"{root} stayed locked by another aofstsm process "
                    f"({holder or 'unknown holder'}) for {timeout:g} s; wait for it to finish, "
                    "or give this sweep another hydra.sweep.dir"
                ) from None
            time.sleep(_LOCK_POLL)


@contextmanager
def writer_lock(root, *, shared: bool = False, timeout: float | None = None):
    """The lock of a results directory (``flock`` on ``ROOT/.aofstsm.lock``).

    Exclusive (default): indexing the directory, recording a launch, compaction, cleaning.
    ``shared``: writing one's own uniquely named parts, which any number of writers do at once;
    a shared holder only keeps :func:`clean` and :func:`compact` from touching a pair between
    its two renames. Taken *blocking*, up to ``timeout`` seconds (default
    :data:`LOCK_TIMEOUT`), then :class:`DirectoryLocked` naming the holder; the kernel
    releases the lock of a killed process. Re-entrant within a process (an exclusive hold
    covers an inner shared one; an inner exclusive one upgrades a shared hold for its block).
    """
    root = Path(root)
    timeout = LOCK_TIMEOUT if timeout is None else timeout
    key = str(root.resolve())
    held = _locks.get(key)
    want = fcntl.LOCK_SH if shared else fcntl.LOCK_EX
    if held is not None:
        upgrade = want == fcntl.LOCK_EX and held[2] == fcntl.LOCK_SH
        if upgrade:
            _flock(held[0], fcntl.LOCK_EX, root, timeout)
            held[2] = fcntl.LOCK_EX
        held[1] += 1
        try:
            yield
        finally:
            held[1] -= 1
            if upgrade:
                fcntl.flock(held[0], fcntl.LOCK_SH)
                held[2] = fcntl.LOCK_SH
        return
    try:
        root.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise _write_error(root, err) from err
    fd = open_nofollow(root / LOCK_NAME, os.O_RDWR | os.O_CREAT)
    try:
        _flock(fd, want, root, timeout)
        if want == fcntl.LOCK_EX:  # who holds it, for the message of a writer that waited
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"pid {os.getpid()} on {socket.gethostname()}".encode(), 0)
    except OSError as err:
        os.close(fd)
        raise _write_error(root / LOCK_NAME, err) from err
    except BaseException:
        os.close(fd)
        raise
    _locks[key] = [fd, 1, want]
    try:
        yield
    finally:
        del _locks[key]
        fcntl.flock(fd, fcntl.LOCK_UN)
        os.close(fd)


def _read_lines(path: Path) -> list[str]:
    """The lines of a JSON-lines file; a symbolic link or a directory there is refused."""
    fd = open_nofollow(path, os.O_RDONLY)
    try:
        with os.fdopen(fd, "rb", closefd=False) as fh:
            data = fh.read()
    except OSError as err:
        raise _write_error(path, err) from err
    finally:
        os.close(fd)
    return data.decode(errors="replace").splitlines()


def record_launch(root, entry: dict) -> int | None:
    """Append one launch to ``ROOT/launches.jsonl`` (never rewritten); returns its number.

    A damaged last line (a writer killed mid-line) is ended first, so the new record stands on
    a line of its own; numbers count every line, damaged ones included, so that they never
    repeat. A directory in its place is warned about and the launch goes unrecorded (None).
    """
    path = Path(root, LAUNCHES)
    with writer_lock(root):
        try:
            fd = open_nofollow(path, os.O_RDWR | os.O_APPEND | os.O_CREAT)
        except DatasetWriteError as err:
            if err.errno != errno.EISDIR:
                raise
            import warnings

            warnings.warn(f"{err}: this launch is not recorded there", stacklevel=2)
            return None
        try:
            size = os.fstat(fd).st_size
            data = os.pread(fd, size, 0) if size else b""
            lines = [x for x in data.decode(errors="replace").splitlines() if x.strip()]
            number = len(lines)
            line = json.dumps({"launch": number, **entry}, default=str) + "\n"
            if data and not data.endswith(b"\n"):
                line = "\n" + line
            _write_all(fd, line.encode())
            os.fsync(fd)
        except OSError as err:
            raise _write_error(path, err) from err
        finally:
            os.close(fd)
    return number


def launches(root) -> list[dict]:
    """Every launch recorded in a results directory, oldest first; a line that is not a JSON
    record (truncated, binary) is skipped with a warning naming it."""
    import warnings

    path = Path(root, LAUNCHES)
    if not path.exists() and not path.is_symlink():
        return []
    try:
        lines = _read_lines(path)
    except DatasetWriteError as err:
        if err.errno == errno.ELOOP:  # a planted link: refused, as every write to it is
            raise
        warnings.warn(f"{err}; its launches are not read", stacklevel=2)
        return []
    out = []
    for i, line in enumerate(lines):
        if not line.strip():
            continue
        try:
            record = json.loads(line)
        except ValueError:
            record = None
        if not isinstance(record, dict):
            warnings.warn(f"{path} line {i + 1} is not a launch record: skipped", stacklevel=2)
            continue
        out.append(record)
    return out


#: The columns of a :class:`JobIndex`'s table, in its order, and their types.
_JOB_INDEX = [
    ("run_id", pa.string()),
    ("job", pa.int64()),
    ("status", pa.string()),
    ("code", pa.string()),
    ("overrides", pa.string()),
    ("launch", pa.int64()),
    ("part", pa.string()),
]


def _index_table(tables: dict[str, pa.Table]) -> pa.Table:
    """The rows of ``tables`` (``{part name: read_index table}``) as one table of
    :data:`_JOB_INDEX`, a column ``part`` naming each row's part."""
    schema = pa.schema(_JOB_INDEX)
    pieces = []
    for part, t in sorted(tables.items()):
        if t.num_rows:
            name = pa.DictionaryArray.from_arrays(
                pa.array(np.zeros(t.num_rows, np.int32)), pa.array([part], pa.string())
            )
            columns = [t.column(n).cast(kind) for n, kind in _JOB_INDEX[:-1]]
            pieces.append(pa.table([*columns, name.dictionary_decode()], schema=schema))
    return pa.concat_tables(pieces) if pieces else schema.empty_table()


class JobIndex:
    """Job numbers that never collide across launches into one directory, even at once.

    Identity is the run id: a job whose run (or refused overrides) already has rows keeps
    their job number (the k-th job of a launch with one run id gets the k-th number that id
    has); any other job keeps Hydra's number in a fresh directory and otherwise gets the next
    number above every number in the directory *and* above every range a launch reserved
    (``first_job`` + ``jobs`` in ``launches.jsonl``), so that launches writing at the same time
    never hand out one number twice. Memory: the rows already there, not the grid.

    ``by_number``: under a tuning sweeper every trial is a job of its own, numbered by the trial
    (Hydra's job number, which continues when a stored study resumes): two trials that draw the
    same gains are two rows, and only a row of the same run id *and* number is replaced.

    The rows are one Arrow table (a resumed directory holds 10^6 of them), never a Python
    object per row: the answers about a run id (:meth:`number`, :meth:`finished`,
    :meth:`has_row`) come from entries made for the run ids a launch asks about
    (:meth:`load`: one vectorised pass for a whole batch), and finished jobs are found by
    their overrides text for a whole grid at once (:meth:`finished_rows`).
    """

    def __init__(self, root, by_number: bool = False, progress=None):
        self.root = Path(root)
        self.by_number = by_number
        #: run id -> sorted (job, status, part) of its rows, for the run ids loaded.
        self.prior: dict[str, list[tuple[int, str, str]]] = {}
        #: run id -> (part, ``code``) of each of its finished rows (code None: written before
        #: the column existed, so never the current code's), for the run ids loaded.
        self._finished: dict[str, list[tuple[str, str | None]]] = {}
        self._loaded: set[str] = set()
        self._rows = _index_table({})
        self._parts: set[str] = set()  # the summary parts indexed
        self._by_text = None  # per row: finished?, code and part ids (_finished_keys)
        self._top = -1
        self._taken: dict[str, int] = {}
        tables = read_index(self.root, progress=progress)
        self._add(tables)
        self._reserved()
        #: (part name, run id, job) of prior rows that a row of this launch replaces, and of
        #: rows already superseded on disk (a launch killed before its compaction).
        self.replaced: set[tuple[str, str, int]] = superseded(tables)

    @property
    def rows(self) -> int:
        """How many rows the directory holds (its readable parts)."""
        return self._rows.num_rows

    def _add(self, tables: dict[str, pa.Table]) -> None:
        self._parts |= set(tables)
        new = _index_table(tables)
        if not new.num_rows:
            return
        self._top = max(self._top, pa.compute.max(new.column("job")).as_py())
        self._rows = pa.concat_tables([self._rows, new])
        self._by_text = None
        if self._loaded:  # rows of run ids asked about before: their entries grow
            self._load_rows(new, self._loaded)

    def _load_rows(self, table: pa.Table, rids) -> None:
        ids = pa.array(sorted(rids), pa.string())
        hit = table.filter(pa.compute.is_in(table.column("run_id"), value_set=ids))
        touched = set()
        columns = [hit.column(c).to_pylist() for c in ("run_id", "job", "status", "code", "part")]
        for rid, job, status, code, part in zip(*columns, strict=True):
            self.prior.setdefault(rid, []).append((job, status, part))
            touched.add(rid)
            if status in FINISHED:
                self._finished.setdefault(rid, []).append((part, code))
        for rid in touched:
            self.prior[rid].sort()

    def load(self, rids: Iterable[str]) -> None:
        """Make the entries of ``rids`` in one pass over the rows; a batch's run ids are
        loaded before it asks about each (any other run id is loaded when asked about)."""
        want = {r for r in rids if r not in self._loaded}
        if want:
            self._loaded |= want
            if self._rows.num_rows:
                self._load_rows(self._rows, want)

    def _finished_keys(self):
        """(finished?, code id, part id) of every row as NumPy arrays, with the codes and the
        parts the ids stand for; made once per set of rows, chunk by chunk (a part's rows)."""
        if self._by_text is None:
            rows = self._rows
            finished = pa.compute.is_in(rows.column("status"), value_set=pa.array(FINISHED))
            ids, names = {}, {}
            for column in ("code", "part"):
                lookup: dict = {}
                pieces = []
                for chunk in rows.column(column).chunks:
                    encoded = chunk.dictionary_encode()
                    values = [*encoded.dictionary.to_pylist(), None]
                    lut = np.array([lookup.setdefault(v, len(lookup)) for v in values], np.int64)
                    at = encoded.indices.fill_null(len(values) - 1).to_numpy()
                    pieces.append(lut[at])
                ids[column] = np.concatenate(pieces) if pieces else np.zeros(0, np.int64)
                names[column] = list(lookup)
            self._by_text = (
                np.array(finished.to_numpy(), bool) if len(finished) else np.zeros(0, bool),
                ids["code"],
                ids["part"],
                names["code"],
                names["part"],
            )
        return self._by_text

    def finished_rows(self, texts, launches: Iterable[int] | None = None) -> np.ndarray:
        """For each overrides text of ``texts`` (a sequence or an Arrow string array), the
        position in :meth:`row` of its one finished (ok or diverged) row, or -1: none, or
        several (the text then decides nothing). With ``launches``, only rows that one of
        those launches wrote count. Vectorised: one hash of the texts, one pass over the
        rows, for a grid of 10^6 texts."""
        texts = pa.array(texts, pa.string()) if not isinstance(texts, pa.Array) else texts
        pos = np.full(len(texts), -1, np.int64)
        if not self._rows.num_rows or not len(texts):
            return pos
        finished = self._finished_keys()[0]
        overrides = self._rows.column("overrides")
        where = pa.compute.index_in(overrides, value_set=texts).fill_null(-1).to_numpy()
        where = where.astype(np.int64)  # (a writable copy)
        where[~finished] = -1  # per row: the position of its text among ``texts``
        rows = np.flatnonzero(where >= 0)
        at = where[rows]
        single = np.bincount(at, minlength=len(texts))[at] == 1
        pos[at[single]] = rows[single]
        if launches is not None:
            by = self._rows.column("launch")
            ok = pa.compute.is_in(by, value_set=pa.array(sorted(launches), pa.int64()))
            ok = ok.fill_null(False).to_numpy()
            hit = np.flatnonzero(pos >= 0)
            pos[hit[~ok[pos[hit]]]] = -1
        return pos

    def keys(self, positions) -> tuple[np.ndarray, np.ndarray, list, list]:
        """(code id, part id) of the rows at ``positions``, and the codes and the parts the
        ids stand for (a resume groups its finished jobs by them)."""
        _, code, part, codes, parts = self._finished_keys()
        return code[positions], part[positions], codes, parts

    def column(self, positions, column: str) -> pa.Array:
        """The values of ``column`` (run_id, job, status, code, overrides, launch, part) at
        ``positions`` of the index's rows, as an Arrow array."""
        taken = self._rows.column(column).take(pa.array(positions, pa.int64()))
        return taken.combine_chunks()

    def row(self, positions, column: str) -> list:
        """:meth:`column` as a list."""
        return self.column(positions, column).to_pylist()

    def _reserved(self) -> None:
        reserved = [
            int(x["first_job"]) + int(x["jobs"])
            for x in launches(self.root)
            if isinstance(x.get("first_job"), int) and isinstance(x.get("jobs"), int)
        ]
        self.fresh = not self._rows.num_rows and not reserved
        self.next = max([self._top + 1, *reserved])
        self._series = {p.name for p in part_files(self.root, TIMESERIES)}

    def has_series(self, part: str) -> bool:
        """Whether the time-series part of summary part ``part`` is there."""
        return part in self._series

    def refresh(self) -> None:
        """Bring the index up to the directory by reading only the parts it has not indexed
        (a part's name is never reused: a rewritten part gets a new name) and forgetting
        those gone; call it under the writer lock. A process writing one job at a time (the
        task function under Hydra's basic launcher) thus reads each part once over a sweep,
        not every part at every job. Afterwards the index answers as a new one would (its
        :attr:`replaced` aside: what this index's rows replaced, until compacted)."""
        self._taken.clear()
        names = {p.name for p in part_files(self.root, SUMMARY)}
        gone = self._parts - names
        if gone:
            self._parts -= gone
            gone_ids = pa.array(sorted(gone), pa.string())
            kept = pa.compute.invert(pa.compute.is_in(self._rows.column("part"), gone_ids))
            self._rows = self._rows.filter(kept)
            self._by_text = None
            for rid in list(self.prior):
                self.prior[rid] = [r for r in self.prior[rid] if r[2] not in gone]
                if not self.prior[rid]:
                    del self.prior[rid]
            for rid in list(self._finished):
                self._finished[rid] = [r for r in self._finished[rid] if r[0] not in gone]
                if not self._finished[rid]:
                    del self._finished[rid]
            jobs = self._rows.column("job")
            self._top = pa.compute.max(jobs).as_py() if len(jobs) else -1
        new = sorted(names - self._parts)
        if new:
            self._add(read_index(self.root, paths=[self.root / SUMMARY / n for n in new]))
        self._reserved()

    def reserve(self, jobs: int) -> dict:
        """The launch-record fields that reserve ``jobs`` numbers for this launch's new jobs."""
        return {"first_job": 0 if self.fresh else self.next, "jobs": int(jobs)}

    def finished(self, rid: str, code: str | None = None, series: bool = False) -> bool:
        """Whether ``rid`` has an ok or diverged row: with ``code``, one that ran that code (a
        row of other code is run again); with ``series``, one whose time-series part is there
        (a run whose series is gone is run again when its launch asks for series)."""
        self.load((rid,))
        return any(
            (code is None or row_code == code) and (not series or part in self._series)
            for part, row_code in self._finished.get(rid, ())
        )

    def has_row(self, rid: str, num: int | None = None) -> bool:
        self.load((rid,))
        if self.by_number:
            return any(j == num for j, _, _ in self.prior.get(rid, ()))
        return rid in self.prior

    def number(self, rid: str, hydra_num: int) -> int:
        if self.by_number:
            return hydra_num
        self.load((rid,))
        rows = self.prior.get(rid)
        if rows:
            k = self._taken.get(rid, 0)
            if k < len(rows):
                self._taken[rid] = k + 1
                return rows[k][0]
        if self.fresh:
            return hydra_num
        self.next += 1
        return self.next - 1

    def replace(self, rid: str, job: int) -> None:
        """A new row of (rid, job) supersedes the prior ones (rewritten by :func:`compact`)."""
        self.load((rid,))
        for j, _, part in self.prior.get(rid, ()):
            if j == job:
                self.replaced.add((part, rid, j))


def compact(root, replaced: set[tuple[str, str, int]], metadata=None) -> None:
    """Rewrite the parts holding replaced rows without them, so that the directory has one row
    per job (a resumed ``interrupted``/``failed`` job, a re-run); time series go with them.

    Crash-safe: the new pair is written before the old pair is removed, and readers keep the
    latest row of a job meanwhile.
    """
    by_part: dict[str, set[tuple[str, int]]] = {}
    for part, rid, job in replaced:
        by_part.setdefault(part, set()).add((rid, job))
    root = Path(root)
    with writer_lock(root):
        for part, drop in sorted(by_part.items()):
            old = root / SUMMARY / part
            if not old.exists():
                continue
            table = pq.read_table(old)
            keep = [
                (rid, int(job)) not in drop
                for rid, job in zip(
                    table.column("run_id").to_pylist(), table.column("job").to_pylist(), strict=True
                )
            ]
            kept = table.filter(pa.array(keep, type=pa.bool_()))
            old_ts = root / TIMESERIES / part
            if kept.num_rows:
                first = min(kept.column("job").to_pylist())
                name = f"part-{first:06d}-{uuid.uuid4().hex[:8]}.parquet"
                if old_ts.exists():
                    ts = pq.read_table(old_ts)
                    ids = pa.array(sorted(set(kept.column("run_id").to_pylist())), pa.string())
                    ts = ts.filter(pa.compute.is_in(ts.column("run_id"), value_set=ids))
                    if ts.num_rows:
                        write_part(ts, root / TIMESERIES, name, row_group_size=TIMESERIES_ROW_GROUP)
                write_part(kept, root / SUMMARY, name)
            old.unlink()
            if old_ts.exists():
                old_ts.unlink()
            _fsync_dir(root / SUMMARY)


# --------------------------------------------------------------------------------------------
# The identity of a sweep directory: its grid's fixed config
# --------------------------------------------------------------------------------------------

GRID = "grid.json"
#: Keys that never make two launches different grids: ``seed`` (a replicate of the same grid,
#: a column of every row), ``output`` (what is recorded, not what runs) and the application
#: keys that do not change a run.
NOT_IDENTITY = ("seed", "output", "resume", "memory_budget", "study", "objective", "search")


class GridMismatch(ValueError):
    """A launch into a results directory whose grid has another fixed config."""


def _flat(data, prefix="") -> dict:
    out = {}
    for k, v in data.items():
        name = f"{prefix}{k}"
        if isinstance(v, dict) and v:
            out.update(_flat(v, name + "."))
        else:
            out[name] = v
    return out


def fixed_config(config: dict, swept: Iterable[str]) -> dict:
    """The grid's fixed config: every leaf of ``config`` (dotted keys) that is not swept (a key
    equal to or below a swept key or group) nor in :data:`NOT_IDENTITY`, values canonical
    (``1`` and ``1.0`` are one value)."""
    drop = [*swept, *NOT_IDENTITY]
    return {
        k: _canonical(v)
        for k, v in sorted(_flat(config).items())
        if not any(k == d or k.startswith(d + ".") for d in drop)
    }


def claim_grid(root, fixed: dict) -> str:
    """Record the grid's fixed config in ``ROOT/grid.json`` (first launch) or check it against
    the recorded one; returns its hash.

    Raises :class:`GridMismatch` before any work, one line naming every differing key and
    its two values: a resume or a later launch with another fixed config would mix grids
    (and a ``pivot`` average runs of different grids).
    """
    root = Path(root)
    path = root / GRID
    fixed = json.loads(json.dumps(fixed, default=str))  # as it reads back
    digest = _hash(fixed)
    with writer_lock(root):
        if path.exists() or path.is_symlink():
            try:
                recorded = json.loads("\n".join(_read_lines(path)))
                old = recorded["fixed"]
                if not isinstance(old, dict):
                    raise ValueError(old)
            except (DatasetWriteError, ValueError, KeyError, TypeError) as err:
                raise GridMismatch(
                    f"{path} cannot be read ({err}); it records this directory's grid: "
                    "repair or remove it, or give this sweep another hydra.sweep.dir"
                ) from None
            if _hash(old) == digest:
                return digest
            diff = [
                f"{k} = {old.get(k, '(unset)')!r} there, {fixed.get(k, '(unset)')!r} here"
                for k in sorted(set(old) | set(fixed))
                if old.get(k, "(unset)") != fixed.get(k, "(unset)")
            ]
            raise GridMismatch(
                f"{root} holds another grid ({'; '.join(diff)}): give this sweep another "
                "hydra.sweep.dir, or launch it with the same fixed config"
            )
        text = json.dumps({"hash": digest, "fixed": fixed}, indent=1, default=str) + "\n"
        write_text(path, text)
        try:
            _fsync_dir(root)
        except OSError as err:
            raise _write_error(path, err) from err
    return digest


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
        flush_rows: int = 10_000,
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
        # Shared: parts have unique names, so writers of one directory write at once; the
        # shared hold only keeps clean() and compact() away from a pair between its renames.
        with writer_lock(self.root, shared=True):
            self._write(records)

    def _write(self, records: list[Record]) -> None:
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


_process_launch: dict[str, int] = {}  # resolved root -> this process's launch number
#: (resolved root, by_number) -> this process's index of the directory, brought up to date
#: (:meth:`JobIndex.refresh`) at each job instead of rebuilt from every part.
_process_index: dict[tuple[str, bool], JobIndex] = {}


def _job_index(root: Path, by_number: bool) -> JobIndex:
    """This process's index of ``root``, refreshed; call under the writer lock."""
    key = (str(root.resolve()), by_number)
    index = _process_index.get(key)
    if index is None:
        index = _process_index[key] = JobIndex(root, by_number)
    else:
        index.refresh()
    return index


def job_finished(
    root, rid: str, code: str | None = None, series: bool = False, by_number: bool = False
) -> bool:
    """Whether ``rid`` has a finished row in ``root`` (:meth:`JobIndex.finished`): what a
    one-job launch asks before it runs (``resume``), from this process's index of the
    directory, which reads only the parts written since the last question."""
    root = Path(root)
    if not Path(root, SUMMARY).is_dir():
        return False
    with writer_lock(root):
        return _job_index(root, by_number).finished(rid, code, series)


def write_job(
    root,
    hydra_num: int,
    rid: str,
    overrides: Sequence[str],
    config=None,
    result=None,
    error: str | None = None,
    metadata: dict | None = None,
    launch: dict | None = None,
    by_number: bool = False,
) -> int | None:
    """Write one job's row as a one-job launch does (the task function under Hydra's basic
    launcher): under the writer lock, with a job number that never collides
    (:class:`JobIndex`) and the process's launch recorded once. A refused job that already has
    its row is not written again. Returns the job number (None when nothing was written)."""
    root = Path(root)
    key = str(root.resolve())
    with writer_lock(root):
        index = _job_index(root, by_number)
        if key not in _process_launch:
            entry = {"started_at": time.time(), "command": provenance()["aofstsm.command"]}
            entry["launcher"] = "task function"
            _process_launch[key] = record_launch(root, {**entry, **(launch or {})})
        num = index.number(rid, hydra_num)
        if result is None and index.has_row(rid, num):
            return None
        index.replace(rid, num)
        writer = DatasetWriter(root, metadata)
        writer.add(
            Record(
                num,
                rid,
                list(overrides),
                config,
                result,
                error,
                time.time(),
                _process_launch[key],
                hydra_num,
            )
        )
        writer.close()
        if index.replaced:
            compact(root, index.replaced)
            index.replaced.clear()
    return num
