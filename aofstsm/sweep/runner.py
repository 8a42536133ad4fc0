"""Run many jobs at batch-kernel speed and write them as one results dataset.

The work function behind the Hydra batch launcher (``hydra/launcher=batch``), usable without
Hydra: give it :class:`Job` s (already composed and validated, or refused with their error),
and :func:`run_sweep` groups the valid ones by structure (:func:`aofstsm.engine.run.structure_key`),
cuts each group into chunks sized to memory, runs each chunk as one kernel call on an executor
(:mod:`aofstsm.sweep.executors`), writes the results as they come (:mod:`aofstsm.results.store`) and
reports progress. Refused jobs get a summary row of status ``invalid`` and do not stop the rest.
"""

from __future__ import annotations

import functools
import math
import signal
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from aofstsm.config.tree import RunConfig
from aofstsm.engine.run import code_of, structure_key
from aofstsm.kernels.layout import N_SIGNALS
from aofstsm.results import store as dataset
from aofstsm.sweep.progress import Progress

#: Time series per kernel call at most (bytes); the engine's own limit is larger.
MAX_CHUNK_BYTES = 1 << 30


@dataclass
class Job:
    """One job of a sweep: its number, overrides, and a valid config or the reason it has none."""

    num: int
    overrides: list[str]
    config: RunConfig | None = None
    error: str | None = None
    #: The config as composed, when it failed validation (fills the invalid row's columns).
    unvalidated: RunConfig | None = None
    resume: bool = False
    #: Key of its entry in :attr:`SweepReport.rows` (default: ``num``); a tuning trial run
    #: once per seed keeps one job number and gets one key per seed.
    key: object = None
    #: The run id of its finished row, when a resume recognised it by its overrides without
    #: composing it (:meth:`SweepState.known_finished`; ``config`` is then None).
    finished: str | None = None

    @property
    def row_key(self):
        return self.num if self.key is None else self.key


@dataclass
class SweepReport:
    """What a sweep did; :meth:`line` is the one-line end summary."""

    root: Path
    total: int = 0
    ok: int = 0
    diverged: int = 0
    failed: int = 0
    interrupted: int = 0
    invalid: int = 0
    skipped: int = 0
    wall: float = 0.0
    kernel_calls: int = 0
    #: What the sweep wrote: ``summary`` and/or ``timeseries``.
    wrote: set = field(default_factory=set)
    #: The signal that stopped the sweep (SIGINT/SIGTERM), or None.
    signum: int | None = None
    #: Per job number (:attr:`Job.row_key`): ``{"run_id", "status", "message", <metrics>}``
    #: with overall and per-joint metrics (``rmse_after``, ``rmse_after_j1``).
    rows: dict[int, dict] = field(default_factory=dict)

    def add(self, other: SweepReport) -> None:
        """Totals of another batch of the same sweep."""
        for name in (
            "total", "ok", "diverged", "failed", "interrupted", "invalid", "skipped", "wall",
            "kernel_calls",
        ):  # fmt: skip
            setattr(self, name, getattr(self, name) + getattr(other, name))
        self.wrote |= other.wrote
        self.signum = self.signum or other.signum

    def count(self, status: str) -> None:
        setattr(self, status, getattr(self, status) + 1)

    def where(self) -> str:
        kinds = [k for k in (dataset.SUMMARY, dataset.TIMESERIES) if k in self.wrote]
        return f"{self.root} ({', '.join(k + '/' for k in kinds)})" if kinds else str(self.root)

    def line(self) -> str:
        rate = (self.ok + self.diverged) / self.wall if self.wall > 0 else 0.0
        skipped = f", {self.skipped} already written (resume)" if self.skipped else ""
        interrupted = f", {self.interrupted} interrupted" if self.interrupted else ""
        return (
            f"aofstsm: {self.total} runs: {self.ok} ok, {self.diverged} diverged, "
            f"{self.failed} failed{interrupted}, {self.invalid} invalid{skipped} in "
            f"{self.wall:.1f} s ({rate:.1f} runs/s, {self.kernel_calls} kernel calls); "
            f"results: {self.where()}"
        )


#: The code that composes and validates a job: the shortcut of a resume
#: (:meth:`SweepState.known_jobs`) trusts a row only if it was written under the same
#: (:func:`rules_code`), since a finished row is skipped without its config being validated.
RULES_SOURCE = "import aofstsm.app.compose\nimport hydra_plugins.aofstsm_batch.composer\n"


@functools.cache
def rules_code() -> str:
    """Hex digest of every file that composing and validating a job can reach
    (:data:`RULES_SOURCE`, walked as a kernel's code is: :func:`aofstsm.kernels.cache.code_digest`),
    recorded as ``rules`` in each launch's line of ``launches.jsonl``."""
    from aofstsm.kernels import cache

    return cache.code_digest(RULES_SOURCE)


class SweepState:
    """What one launch into a results directory keeps across its batches: the job numbers
    (:class:`aofstsm.results.store.JobIndex`) and its line in ``launches.jsonl``.

    Opening it takes the directory's lock only for its short steps: check the grid's identity
    (``grid``: its fixed config, :func:`aofstsm.results.store.claim_grid`), clean up after dead
    writers, index the rows there and record the launch with a reserved range of job numbers.
    Other launches may then write into the directory at the same time. :meth:`close` (at the
    end of every launch, interrupted or not) rewrites the parts holding superseded rows, so
    the directory has one row per job for any reader.

    With ``log`` (a function of one line), indexing a directory that holds rows is said in a
    start line, a running count of parts and rows read (:class:`Progress` in mode
    ``progress``, on stderr) and an end line.
    """

    def __init__(
        self,
        root,
        launch: dict | None = None,
        by_number: bool = False,
        grid: dict | None = None,
        log=None,
        progress: str = "auto",
    ):
        self.root = Path(root)
        launch = dict(launch or {})
        with dataset.writer_lock(self.root):
            if grid is not None:
                dataset.claim_grid(self.root, grid)
            dataset.clean(self.root)
            parts = len(dataset.part_files(self.root))
            start = time.perf_counter()
            counter = None
            if log is not None and parts:  # a resume of a big sweep reads its rows first
                log(f"indexing the {parts} summary parts in {self.root} ...")
                counter = Progress(parts, progress, unit="parts")

                def count(done, rows):
                    counter.note = f"{rows} rows"
                    counter.update(done - counter.done)

            self.index = dataset.JobIndex(
                self.root, by_number, progress=None if counter is None else count
            )
            if counter is not None:
                counter.close()
                log(f"indexed {self.index.rows} rows in {time.perf_counter() - start:.1f} s")
            jobs = launch.get("jobs")
            if isinstance(jobs, int) and not by_number:
                launch.update(self.index.reserve(jobs))
            launch["rules"] = rules = rules_code()
            #: The launches whose rows a resume may recognise without composing them: those
            #: that ran the current validation rules (:meth:`known_jobs`).
            self.trusted = {
                x["launch"]
                for x in dataset.launches(self.root)
                if x.get("rules") == rules and isinstance(x.get("launch"), int)
            }
            self.launch = dataset.record_launch(self.root, launch)
        self.closed = False

    def known_finished(self, batch, group, check) -> dict[int, str]:
        """The jobs of a resumed ``batch`` (lists of override strings) that have a finished row
        of the current code, recognised by their overrides without composing them:
        ``{index in batch: run id}`` (:meth:`known_jobs`, its groups given by
        ``group(overrides)``: a tuple, or None for a job that must be composed)."""
        texts, keys, ids = [], [], {}
        for overrides in batch:
            texts.append(" ".join(o for o in overrides if not o.startswith("resume=")))
            key = group(overrides)
            keys.append(-1 if key is None else ids.setdefault(key, len(ids)))
        known = self.known_jobs(texts, np.array(keys, np.int64), lambda i: check(batch[i]))
        hit = np.flatnonzero(known >= 0)
        return dict(zip(hit.tolist(), self.index.row(known[hit], "run_id"), strict=True))

    def known_jobs(self, texts, groups: np.ndarray, check, verdicts=None) -> np.ndarray:
        """Which of a resume's jobs have a finished row of the current code and rules,
        recognised by their overrides text without composing each: per job, the position of
        that row in the index (:meth:`aofstsm.results.store.JobIndex.row`), or -1 (the job is
        composed as usual). Vectorised over the texts (a grid of 10^6 jobs at once).

        Composing a job costs milliseconds, so a resume of 10^6 finished jobs would compose
        for an hour before its first new run. A job's finished row is found by its overrides
        text (``texts``: the row's ``overrides``); it is trusted only when

        - the launch that wrote it ran the current validation rules (:attr:`rules`, recorded
          per launch; a rule edited without a change to the kernels' ``code`` would
          otherwise let a job it now refuses pass as finished), and
        - one job of its group composes to that row's run id and code: jobs of one
          ``groups`` value (their structural overrides; -1 for a job whose config is not a
          function of its overrides text, an interpolation, which is then composed), of one
          stored code and one part (rows one launch wrote from one base). ``check(i)`` gives
          job ``i``'s ``(run id, code, wants time series)``, or None when it must be
          composed (refused, say); a group whose job wants series and whose part has none
          is run again.

        The launcher's grid identity (:func:`aofstsm.results.store.claim_grid`) has already
        refused a launch whose fixed config differs. ``verdicts`` (a dict) keeps each group's
        verdict across calls: a grid checked block by block composes each group once.
        """
        index = self.index
        verdicts = {} if verdicts is None else verdicts
        pos = index.finished_rows(texts, self.trusted)
        pos[np.asarray(groups) < 0] = -1
        hit = np.flatnonzero(pos >= 0)
        if not len(hit):
            return pos
        code_ids, part_ids, codes, parts = index.keys(pos[hit])
        keys = np.stack([np.asarray(groups)[hit], code_ids, part_ids], axis=1)
        unique, first, inverse = np.unique(keys, axis=0, return_index=True, return_inverse=True)
        trusted = np.zeros(len(unique), bool)
        for k, (gid, c, p) in enumerate(unique.tolist()):
            i = int(hit[first[k]])
            code, part = codes[c], parts[p]
            verdict = verdicts.get((gid, code, part))
            if verdict is None:
                (rid,) = index.row([pos[i]], "run_id")
                checked = check(i)
                verdict = (
                    checked is not None
                    and checked[:2] == (rid, code)
                    and (not checked[2] or index.has_series(part))  # series gone: run again
                )
                verdicts[(gid, code, part)] = verdict
            trusted[k] = verdict
        pos[hit[~trusted[inverse.ravel()]]] = -1
        return pos

    def close(self) -> None:
        """Compact: rows this launch replaced, and any superseded row another launch left."""
        if self.closed:
            return
        self.closed = True
        with dataset.writer_lock(self.root):
            replaced = self.index.replaced | dataset.superseded(dataset.read_index(self.root))
            if replaced:
                dataset.compact(self.root, replaced)
            self.index.replaced.clear()


def _bytes_per_run(c: RunConfig) -> int:
    if not c.output.timeseries:
        return 0
    records = math.ceil(c.n_steps / int(c.output.decimation))
    return records * c.n_joints * N_SIGNALS * 8


def chunk_size_for(
    n: int, config: RunConfig, slots: int, threads: int, chunk_size: int | None, max_bytes: int
) -> int:
    """Runs per kernel call: ``chunk_size`` or an automatic size, capped by memory.

    Automatic: enough runs per call to keep every thread busy (16 per thread, at least 64)
    while still giving each of ``slots`` workers at least two chunks.
    """
    if chunk_size is None:
        size = max(64, 16 * threads)
        if slots > 1:
            size = min(size, max(1, math.ceil(n / (2 * slots))))
    else:
        size = int(chunk_size)
    per_run = _bytes_per_run(config)
    if per_run:
        size = min(size, max(1, max_bytes // per_run))
    return max(1, min(size, n))


def run_sweep(
    jobs: Sequence[Job],
    root,
    *,
    executor=None,
    chunk_size: int | None = None,
    max_chunk_bytes: int = MAX_CHUNK_BYTES,
    progress: str = "auto",
    metadata: dict[str, str] | None = None,
    writer_options: dict | None = None,
    state: SweepState | None = None,
) -> SweepReport:
    """Simulate every valid job, write every job's summary row, and report.

    Parameters
    ----------
    jobs : sequence of Job
    root : path-like
        The results directory (``summary/`` and ``timeseries/`` go below it).
    executor : LocalExecutor or RayExecutor, optional
        Default: `LocalExecutor` (``aofstsm.sweep.executors``) over all Numba threads.
    chunk_size : int, optional
        Runs per kernel call (default: automatic, see `chunk_size_for`).
    max_chunk_bytes : int
        Time-series memory per kernel call at most.
    progress : {"auto", "bar", "off"} or Progress
        A `aofstsm.sweep.progress.Progress` is advanced and left open: the batch
        launcher's one bar over the whole grid, whose batches are several calls.
    metadata : dict, optional
        Extra Parquet schema metadata (the launch's resolved config, ...).
    writer_options : dict, optional
        Keyword arguments for the dataset writer (``aofstsm.results.store.DatasetWriter``).
    state : SweepState, optional
        The launch's lock and job numbers when a sweep comes in several batches (the batch
        launcher); default: a state of its own, closed on return.

    Returns
    -------
    SweepReport
        Counts by status, the row of every job and ``signum`` when a signal stopped the sweep.

    Raises
    ------
    aofstsm.results.store.DatasetWriteError
        An OS error while writing (what was written before is kept).

    Notes
    -----
    A run that fails (``failed``) or is stopped (``interrupted``) gets its row like any other;
    SIGINT/SIGTERM stop the running kernel call, the rest of the batch is written as
    ``interrupted`` and ``report.signum`` says which signal came.
    """
    from aofstsm.engine import stop
    from aofstsm.sweep.executors import LocalExecutor

    start = time.perf_counter()
    root = Path(root)
    report = SweepReport(root=root, total=len(jobs))
    own_state = state is None
    state = state or SweepState(root, {"jobs": len(jobs), "started_at": time.time()})
    index = state.index
    executor = executor or LocalExecutor()
    writer = dataset.DatasetWriter(root, metadata, **(writer_options or {}))

    def record(job, num, rid, config, result, error, now):
        if index.has_row(rid):
            index.replace(rid, num)
        writer.add(
            dataset.Record(
                num, rid, job.overrides, config, result, error, now, state.launch, job.num
            )
        )

    try:
        # Refused jobs are written first; valid ones are grouped and deduplicated by run id.
        by_run: dict[str, list[tuple[Job, int]]] = {}
        rids = [
            job.finished
            or (dataset.invalid_run_id(job.overrides) if job.config is None else None)
            or dataset.run_id(job.config)
            for job in jobs
        ]
        index.load(rids)  # one pass over the directory's rows for the whole batch
        for job, rid in zip(jobs, rids, strict=True):
            if job.finished is not None:  # recognised by its overrides (known_finished)
                index.number(job.finished, job.num)
                report.skipped += 1
                report.rows[job.row_key] = {
                    "run_id": job.finished,
                    "status": "skipped",
                    "message": "resume",
                }
                continue
            if job.config is None:
                num = index.number(rid, job.num)
                report.invalid += 1
                report.rows[job.row_key] = {
                    "run_id": rid,
                    "status": "invalid",
                    "message": job.error,
                }
                if not index.has_row(rid, num):  # one row per job: a resume does not repeat it
                    record(job, num, rid, job.unvalidated, None, job.error, time.time())
                    report.wrote.add(dataset.SUMMARY)
                continue
            num = index.number(rid, job.num)
            # A stored row of other code (an edited member, an upgrade) is run again, and so is
            # one whose time-series part is gone when this launch asks for series.
            if job.resume and index.finished(
                rid, code_of(job.config), series=job.config.output.timeseries
            ):
                report.skipped += 1
                report.rows[job.row_key] = {"run_id": rid, "status": "skipped", "message": "resume"}
                continue
            by_run.setdefault(rid, []).append((job, num))

        groups: dict[tuple, list[str]] = {}
        for rid, same in by_run.items():
            groups.setdefault(structure_key(same[0][0].config), []).append(rid)
        chunks: list[list[str]] = []
        for rids in groups.values():
            first = by_run[rids[0]][0][0].config
            size = chunk_size_for(
                len(rids),
                first,
                executor.slots,
                executor.threads_per_slot,
                chunk_size,
                max_chunk_bytes,
            )
            chunks.extend(rids[i : i + size] for i in range(0, len(rids), size))
        if executor.name == "local" and groups:  # (the launcher wraps its executor)
            # One kernel per (trajectory, plant, memory kind) for the whole sweep, and those not
            # cached compile in parallel (aofstsm.kernels.precompile) while the first group runs.
            from aofstsm.engine.run import plan_kernels

            plan_kernels(by_run[rids[0]][0][0].config for rids in groups.values())

        def write(rid, result, now):
            for job, num in by_run.pop(rid):
                record(job, num, rid, job.config, result, None, now)
                report.count(result.status)
                report.wrote.add(dataset.SUMMARY)
                if result.timeseries is not None:
                    report.wrote.add(dataset.TIMESERIES)
                row = {"run_id": rid, "status": result.status, "t_stop": result.t_stop}
                row["message"] = result.message
                row.update(result.summary())  # per-joint too: objectives may name a joint
                report.rows[job.row_key] = row

        if isinstance(progress, Progress):
            bar, own_bar = progress, False
            bar.skip(report.skipped + report.invalid)
        else:
            bar, own_bar = Progress(sum(len(by_run[r]) for c in chunks for r in c), progress), True
        try:
            with stop.signals():
                configs = ([by_run[rid][0][0].config for rid in chunk] for chunk in chunks)
                try:
                    for i, results in executor.run(configs):
                        report.kernel_calls += 1
                        now = time.time()
                        n_jobs = sum(len(by_run[rid]) for rid in chunks[i])
                        for rid, result in zip(chunks[i], results, strict=True):
                            write(rid, result, now)
                        bar.update(n_jobs)
                        if stop.requested() is not None:
                            break
                except KeyboardInterrupt as err:
                    # A second signal stops at once (inside a compile, say): the sweep ends as
                    # a stopped one all the same, its unfinished runs written below.
                    signum = getattr(err, "signum", None) or stop.requested() or signal.SIGINT
                    stop.request(signum)
                report.signum = stop.requested()
            if report.signum is not None:  # runs that never started: rows all the same
                from aofstsm.engine.run import _unfinished

                now = time.time()
                for rid in list(by_run):
                    config = by_run[rid][0][0].config
                    write(
                        rid,
                        _unfinished(config, "interrupted", "interrupted before it started"),
                        now,
                    )
        finally:
            if own_bar:
                bar.close()
            try:
                executor.close()
            finally:
                writer.close()
    finally:
        if own_state:
            state.close()
    report.wall = time.perf_counter() - start
    return report
