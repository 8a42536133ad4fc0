"""Run many jobs at batch-kernel speed and write them as one results dataset.

The work function behind the Hydra batch launcher (``hydra/launcher=batch``), usable without
Hydra: give it :class:`Job` s (already composed and validated, or refused with their error),
and :func:`run_sweep` groups the valid ones by structure (:func:`aofstsm.engine.structure_key`),
cuts each group into chunks sized to memory, runs each chunk as one kernel call on an executor
(:mod:`aofstsm.executors`), writes the results as they come (:mod:`aofstsm.dataset`) and
reports progress. Refused jobs get a summary row of status ``invalid`` and do not stop the rest.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from aofstsm import dataset
from aofstsm.config import RunConfig
from aofstsm.engine import structure_key
from aofstsm.kernels.layout import N_SIGNALS
from aofstsm.progress import Progress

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
    invalid: int = 0
    skipped: int = 0
    wall: float = 0.0
    kernel_calls: int = 0
    #: Per job number (:attr:`Job.row_key`): ``{"run_id", "status", "message", <metrics>}``
    #: with overall and per-joint metrics (``rmse_after``, ``rmse_after_j1``).
    rows: dict[int, dict] = field(default_factory=dict)

    def line(self) -> str:
        rate = (self.ok + self.diverged) / self.wall if self.wall > 0 else 0.0
        skipped = f", {self.skipped} already written (resume)" if self.skipped else ""
        return (
            f"aofstsm: {self.total} runs: {self.ok} ok, {self.diverged} diverged, "
            f"{self.invalid} invalid{skipped} in {self.wall:.1f} s ({rate:.1f} runs/s, "
            f"{self.kernel_calls} kernel calls); results: {self.root} (summary/, timeseries/)"
        )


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
) -> SweepReport:
    """Simulate every valid job, write every job's summary row, and report.

    Parameters
    ----------
    jobs : sequence of Job
    root : path-like
        The results directory (``summary/`` and ``timeseries/`` go below it).
    executor : LocalExecutor or RayExecutor, optional
        Default: :class:`aofstsm.executors.LocalExecutor` over all Numba threads.
    chunk_size : int, optional
        Runs per kernel call (default: automatic, see :func:`chunk_size_for`).
    max_chunk_bytes : int
        Time-series memory per kernel call at most.
    progress : {"auto", "bar", "off"}
    metadata : dict, optional
        Extra Parquet schema metadata (the launch's resolved config, ...).
    """
    from aofstsm.executors import LocalExecutor

    start = time.perf_counter()
    root = Path(root)
    report = SweepReport(root=root, total=len(jobs))
    executor = executor or LocalExecutor()
    if any(j.resume for j in jobs):
        dataset.clean(root)
        done = dataset.written_run_ids(root)
    else:
        done = set()
    writer = dataset.DatasetWriter(root, metadata, **(writer_options or {}))

    # Refused jobs are written first; valid ones are grouped and deduplicated by run id.
    by_run: dict[str, list[Job]] = {}
    for job in jobs:
        if job.config is None:
            rid = dataset.invalid_run_id(job.overrides)
            writer.add(
                dataset.Record(
                    job.num, rid, job.overrides, job.unvalidated, None, job.error, time.time()
                )
            )
            report.invalid += 1
            report.rows[job.row_key] = {"run_id": rid, "status": "invalid", "message": job.error}
            continue
        rid = dataset.run_id(job.config)
        if job.resume and rid in done:
            report.skipped += 1
            report.rows[job.row_key] = {"run_id": rid, "status": "skipped", "message": "resume"}
            continue
        by_run.setdefault(rid, []).append(job)

    groups: dict[tuple, list[str]] = {}
    for rid, same in by_run.items():
        groups.setdefault(structure_key(same[0].config), []).append(rid)
    chunks: list[list[str]] = []
    for rids in groups.values():
        first = by_run[rids[0]][0].config
        size = chunk_size_for(
            len(rids),
            first,
            executor.slots,
            executor.threads_per_slot,
            chunk_size,
            max_chunk_bytes,
        )
        chunks.extend(rids[i : i + size] for i in range(0, len(rids), size))

    bar = Progress(sum(len(by_run[r]) for c in chunks for r in c), progress)
    try:
        configs = ([by_run[rid][0].config for rid in chunk] for chunk in chunks)
        for index, results in executor.run(configs):
            report.kernel_calls += 1
            now = time.time()
            n_jobs = 0
            for rid, result in zip(chunks[index], results, strict=True):
                for job in by_run[rid]:
                    writer.add(
                        dataset.Record(job.num, rid, job.overrides, job.config, result, None, now)
                    )
                    if result.diverged:
                        report.diverged += 1
                    else:
                        report.ok += 1
                    row = {"run_id": rid, "status": result.status, "t_stop": result.t_stop}
                    row.update(result.summary())  # per-joint too: objectives may name a joint
                    report.rows[job.row_key] = row
                    n_jobs += 1
            bar.update(n_jobs)
    finally:
        bar.close()
        writer.close()
        executor.close()
    report.wall = time.perf_counter() - start
    return report
