"""Hydra launcher ``batch`` for aofstsm.

``hydra/launcher=batch`` receives Hydra's batch of job overrides, composes and validates every
job (:class:`hydra_plugins.aofstsm_batch.composer.Composer`), and hands them to
:func:`aofstsm.sweep.runner.run_sweep`, which runs the jobs that share a structure as chunks of
one kernel call each (in this process, or on Ray with ``hydra.launcher.executor=ray``) and writes
one Parquet dataset at the sweep directory. Jobs that fail composition or validation are
reported (status ``invalid``) and do not stop the others; they come back as FAILED JobReturns,
so the sweep still exits non-zero. Under the batch sweeper
(:mod:`hydra_plugins.aofstsm_batch.sweeper`) the launcher is called once per batch of the grid
and keeps the directory's state (:meth:`BatchLauncher.open` to :meth:`BatchLauncher.finish`)
across them.

Heavy imports (numba, pyarrow, the engine) happen inside :meth:`BatchLauncher.launch`: Hydra
imports every plugin module of the environment at start-up. NOTE: no ``from __future__ import
annotations`` here (see :mod:`hydra_plugins.aofstsm_batch.composer`).
"""

import json
import logging
import sys
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hydra.core.config_store import ConfigStore
from hydra.core.utils import JobReturn, JobStatus, configure_log, setup_globals
from hydra.plugins.launcher import Launcher
from omegaconf import DictConfig, OmegaConf, open_dict

from hydra_plugins.aofstsm_batch.composer import Composer, one_line

log = logging.getLogger(__name__)


@dataclass
class RayConf:
    #: ``ray.init(address=...)``: null starts a local Ray; "auto" or "ray://host:10001" a cluster.
    address: str | None = None
    #: CPUs of a local Ray (null: all).
    num_cpus: int | None = None
    #: CPUs (and Numba threads) per task; each task is one chunk, one kernel call.
    cpus_per_task: int = 1
    #: More ray.init arguments, e.g. {runtime_env: {env_vars: {NUMBA_CACHE_DIR: /tmp/nb}}}.
    init_kwargs: dict = field(default_factory=dict)


@dataclass
class BatchLauncherConf:
    _target_: str = "hydra_plugins.aofstsm_batch.launcher.BatchLauncher"
    #: "local" (this process, all Numba threads) or "ray".
    executor: str = "local"
    #: Runs per kernel call; null: automatic (sized to threads and memory).
    chunk_size: int | None = None
    #: Numba threads of the local executor (null: all).
    threads: int | None = None
    #: Time-series memory per kernel call at most [bytes].
    max_chunk_bytes: int = 1 << 30
    #: "auto" (redraw on a terminal, a line every 10 s otherwise), "bar" or "off".
    progress: str = "auto"
    #: Also write <sweep dir>/<job>/.hydra/ per job, like the basic launcher (slow for big sweeps).
    job_dirs: bool = False
    ray: RayConf = field(default_factory=RayConf)


ConfigStore.instance().store(
    group="hydra/launcher", name="batch", node=BatchLauncherConf, provider="aofstsm"
)


class _JobReturn(JobReturn):
    """A JobReturn whose ``cfg`` may be given as a plain dict and becomes a DictConfig when read
    (creating 1,000 DictConfigs would cost more than the runs of a short sweep)."""

    @property
    def cfg(self):
        if isinstance(self._cfg, dict):
            self._cfg = OmegaConf.create(self._cfg)
        return self._cfg

    @cfg.setter
    def cfg(self, value):
        self._cfg = value


class InvalidJob(ValueError):
    """A job of a batch sweep refused at composition or validation (its row: status invalid),
    or one that failed to run (its row: status failed)."""


def cannot_write(path, err: OSError):
    """One line naming the path and the cause, exit status 1 (no traceback)."""
    import errno

    from aofstsm.results.store import DatasetWriteError

    if isinstance(err, DatasetWriteError):  # already the line, naming its own path
        print(f"aofstsm: {err}", file=sys.stderr)
        sys.exit(1)
    cause = err.strerror or str(err)
    if err.errno in errno.errorcode:
        cause += f" ({errno.errorcode[err.errno]})"
    print(f"aofstsm: cannot write {path}: {cause}", file=sys.stderr)
    sys.exit(1)


def save_yaml(config, path: Path) -> None:
    """``OmegaConf.save`` made atomic and link-safe (:func:`aofstsm.results.store.write_text`):
    no half file, and a planted link is replaced, never written through."""
    from aofstsm.results import store as dataset

    text = config if isinstance(config, str) else OmegaConf.to_yaml(config)
    dataset.write_text(path, text)


class _KeepOpen:
    """An executor whose ``close`` is left to :meth:`BatchLauncher.finish`."""

    def __init__(self, executor):
        self._executor = executor

    def __getattr__(self, name):
        return getattr(self._executor, name)

    def close(self) -> None:
        pass


class BatchLauncher(Launcher):
    """Runs a Hydra sweep as batches of the aofstsm kernel (see the module docstring)."""

    def __init__(
        self,
        executor: str = "local",
        chunk_size: int | None = None,
        threads: int | None = None,
        max_chunk_bytes: int = 1 << 30,
        progress: str = "auto",
        job_dirs: bool = False,
        ray: Any = None,
    ) -> None:
        self.executor = executor
        self.chunk_size = chunk_size
        self.threads = threads
        self.max_chunk_bytes = max_chunk_bytes
        self.progress = progress
        self.job_dirs = job_dirs
        self.ray = ray
        self.config: DictConfig | None = None
        self.hydra_context = None
        self.task_function = None
        #: Set by the batch sweeper (total jobs of the grid): it calls :meth:`finish` at the end.
        self.expected_jobs: int | None = None
        self._state = None
        self._total = None
        #: The runs of every launch of this sweep (a tuning sweeper launches batch after
        #: batch, each opened and finished on its own): what a stop says it kept.
        self._kept = None
        #: Set by :meth:`spanning`: one open sweep across the sweeper's launches.
        self._spanning = False
        self._executor = None
        self._bar = None
        #: Composed bases (:class:`Composer`), one per set of structural overrides, kept
        #: across the batches of one sweep: composing one costs about a second.
        self._bases: dict = {}
        self._numbers = None  # Hydra's job numbers of a launch_numbered batch
        self._grid_composer = None

    def setup(self, *, hydra_context, task_function, config: DictConfig) -> None:
        self._bases = {}
        self._kept = None
        self.config = config
        self.hydra_context = hydra_context
        self.task_function = task_function

    # ----------------------------------------------------------------------------------------

    def _write_sweep_provenance(self, sweep_dir: Path) -> str:
        """``<sweep>/.hydra/{config,hydra,overrides}.yaml`` of the launch; returns config YAML."""
        master = self.config
        with open_dict(master):
            task = OmegaConf.masked_copy(master, [k for k in master if k != "hydra"])
        text = OmegaConf.to_yaml(task, resolve=False)
        subdir = master.hydra.output_subdir
        if subdir is not None:
            out = sweep_dir / str(subdir)
            out.mkdir(parents=True, exist_ok=True)
            save_yaml(text, out / "config.yaml")
            save_yaml(OmegaConf.masked_copy(master, ["hydra"]), out / "hydra.yaml")
            save_yaml(master.hydra.overrides.task, out / "overrides.yaml")
        return text

    def _write_job_dir(self, composer, job, num) -> str:
        from hydra.core.utils import _save_config

        config = composer.full(job, num)
        job_dir = Path(str(config.hydra.sweep.dir), str(config.hydra.sweep.subdir))
        if config.hydra.output_subdir is not None:
            out = job_dir / str(config.hydra.output_subdir)
            with open_dict(config):
                task = OmegaConf.masked_copy(config, [k for k in config if k != "hydra"])
            _save_config(task, "config.yaml", out)
            _save_config(OmegaConf.masked_copy(config, ["hydra"]), "hydra.yaml", out)
            _save_config(config.hydra.overrides.task, "overrides.yaml", out)
        return str(job_dir)

    def _check_options(self) -> None:
        """Refuse a bad launcher option before anything runs: exit status 2, key named."""
        import numba

        def bad(key, value, allowed):
            print(
                f"aofstsm: invalid config: hydra.launcher.{key} = {value!r} is not allowed: "
                f"{allowed}",
                file=sys.stderr,
            )
            sys.exit(2)

        def integer(v):
            return isinstance(v, int) and not isinstance(v, bool)

        if self.executor not in ("local", "ray"):
            bad("executor", self.executor, "'local' or 'ray'")
        if self.progress not in ("auto", "bar", "off"):
            bad("progress", self.progress, "'auto', 'bar' or 'off'")
        limit = numba.config.NUMBA_NUM_THREADS
        if self.threads is not None and not (integer(self.threads) and 1 <= self.threads <= limit):
            bad("threads", self.threads, f"null or an integer 1 <= threads <= {limit}")
        if self.chunk_size is not None and not (integer(self.chunk_size) and self.chunk_size >= 1):
            bad("chunk_size", self.chunk_size, "null or an integer >= 1")
        if not (integer(self.max_chunk_bytes) and self.max_chunk_bytes >= 1):
            bad("max_chunk_bytes", self.max_chunk_bytes, "an integer >= 1 (bytes)")

    def _resume_command(self, sweep_dir: Path) -> str:
        import shlex

        args = [a for a in sys.argv[1:] if not a.startswith("resume=")]
        if not any(a.startswith("hydra.sweep.dir=") for a in args):
            args.append(f"hydra.sweep.dir={sweep_dir}")
        return shlex.join(["aofstsm", *args, "resume=true"])

    def open(self, sweep_dir: Path, n_jobs: int | None = None) -> None:
        """Take the sweep directory's writer lock and record the launch (once per sweep);
        a bad launcher option, a locked or unwritable directory end the command here."""
        import time

        from aofstsm.app.compose import grid_fixed_config
        from aofstsm.results import store as dataset
        from aofstsm.sweep.runner import SweepReport, SweepState
        from aofstsm.tuning.objective import optimizing

        self._check_options()
        if self._state is not None:
            return
        try:
            sweep_dir.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            cannot_write(sweep_dir, err)
        task_overrides = OmegaConf.to_container(self.config.hydra.overrides.task, resolve=False)
        try:
            self._state = SweepState(
                sweep_dir,
                {
                    "started_at": time.time(),
                    "command": dataset.provenance()["aofstsm.command"],
                    "overrides": task_overrides,
                    "launcher": "batch",
                    "executor": self.executor,
                    "jobs": self.expected_jobs or n_jobs,
                },
                by_number=optimizing(self.config.hydra.sweeper),  # a trial is a job of its own
                grid=grid_fixed_config(self.config),
                log=lambda line: print(f"aofstsm: {line}", file=sys.stderr, flush=True),
            )
        except (dataset.DirectoryLocked, dataset.DatasetWriteError, dataset.GridMismatch) as err:
            print(f"aofstsm: {err}", file=sys.stderr)
            sys.exit(1)
        self._total = SweepReport(root=sweep_dir)
        if self.expected_jobs is not None:  # the batch sweeper's grid: one bar for all of it
            from aofstsm.sweep.progress import Progress

            self._bar = Progress(self.expected_jobs, self.progress)

    def finish(self) -> None:
        """End of the sweep: the total line, the directory's compaction."""
        state, self._state = self._state, None
        bar, self._bar = self._bar, None
        try:
            if bar is not None:
                bar.close()
            if state is not None:
                state.close()
        finally:
            if self._executor is not None:
                self._executor.close()
                self._executor = None
        if self._total is not None:
            print(self._total.line(), file=sys.stdout, flush=True)
            self._total = None

    def stopped(self, sweep_dir: Path, signum: int) -> None:
        """End a stopped sweep: compaction, then one line with what was kept and the exact
        resume command, and the signal's exit status."""
        import signal

        from aofstsm.engine.stop import EXIT_STATUS
        from aofstsm.sweep.runner import SweepReport

        total = self._kept or SweepReport(root=sweep_dir)
        self.finish()  # the total line
        finished = total.ok + total.diverged + total.failed
        print(
            f"aofstsm: stopped by {signal.Signals(signum).name}: kept {finished} "
            f"finished runs ({total.ok} ok, {total.diverged} diverged, {total.failed} "
            f"failed) and {total.interrupted} interrupted in {sweep_dir}; resume with: "
            f"{self._resume_command(sweep_dir)}",
            file=sys.stderr,
            flush=True,
        )
        sys.exit(EXIT_STATUS.get(signum, 128 + int(signum)))

    def _known_finished(self, composer, job_overrides) -> dict[int, str]:
        """The finished jobs of a resumed batch, recognised without composing each
        (:meth:`aofstsm.sweep.runner.SweepState.known_finished`); none under a tuning sweeper
        (a trial is its number, not its overrides)."""
        from aofstsm.app.compose import split_app_config
        from aofstsm.engine.run import code_of
        from aofstsm.results import store as dataset
        from aofstsm.tuning.objective import optimizing

        first = list(job_overrides[0]) if job_overrides else []
        if not composer.resumes(first) or optimizing(self.config.hydra.sweeper):
            return {}

        def check(overrides):
            try:
                _, data, _ = composer.compose(list(overrides), 0)
                config, _ = split_app_config(data)
            except Exception:  # refused: the launch composes it and says why
                return None
            return dataset.run_id(config), code_of(config), bool(config.output.timeseries)

        return self._state.known_finished(job_overrides, composer.group, check)

    def launch(self, job_overrides, initial_job_idx: int):
        try:
            return self._launch(job_overrides, initial_job_idx)
        finally:
            if self.expected_jobs is None and not self._spanning:  # one batch is all
                self.finish()

    @contextmanager
    def spanning(self, sweep_dir: Path):
        """One sweep across a sweeper's launches (the Optuna sweeper asks, launches and tells
        batch after batch): the writer lock and the directory's state stay open between them,
        and SIGINT/SIGTERM is a stop request all along, also while the sweeper samples or tells
        its trials. A stop requested between two launches ends the sweep before the next one
        composes a job, and every stop ends in :meth:`stopped`'s line: the runs kept by all the
        launches before and the resume command."""
        import signal

        from aofstsm.engine import stop

        with stop.signals():
            self._spanning = True
            try:
                yield
            except KeyboardInterrupt:  # a second signal in the sweeper's own code: stop now
                self.stopped(sweep_dir, stop.requested() or signal.SIGINT)
            finally:
                self._spanning = False
            signum = stop.requested()
            if signum is not None:  # after the last launch: the same line
                self.stopped(sweep_dir, signum)
            self.finish()

    def launch_numbered(self, job_overrides, numbers):
        """:meth:`launch` for jobs whose Hydra numbers are ``numbers`` (the batch sweeper's
        jobs left after :meth:`known_in_grid`, which keep their places in the grid)."""
        self._numbers = list(numbers)
        try:
            return self.launch(job_overrides, self._numbers[0] if self._numbers else 0)
        finally:
            self._numbers = None

    # ----------------------------------------------------------------------------------------
    # A resume's finished jobs, recognised for the whole grid before they become Hydra jobs

    def grid_shortcut(self, lists) -> bool:
        """Whether a resume of the grid ``lists`` (per key, its ``key=value`` strings; the
        jobs are their product) may leave out its finished jobs before they are launched
        (:meth:`known_in_grid`): ``resume=true``, not a tuning sweeper (a trial is its number,
        not its overrides), and rows there of a launch that ran the current rules."""
        from aofstsm.tuning.objective import optimizing

        state = self._state
        if state is None or not state.trusted or not state.index.rows:
            return False
        if optimizing(self.config.hydra.sweeper):
            return False
        if any(len(values) > 1 for values in lists if values[0].startswith("resume=")):
            return False  # resume itself swept: decided job by job
        composer = self._grid_composer = Composer(self.hydra_context, self.config)
        composer.bases = self._bases
        return composer.resumes([values[0] for values in lists])

    def known_in_grid(self, lists, start: int, stop: int, verdicts: dict):
        """Which jobs ``start`` … ``stop - 1`` of the grid ``lists`` (numbered as
        ``itertools.product`` yields them) have a finished row of the current code and rules:
        a boolean array (:meth:`aofstsm.sweep.runner.SweepState.known_jobs`), vectorised over
        the jobs' overrides texts; one job per group is composed (``verdicts`` keeps the
        groups' verdicts across blocks)."""
        import numpy as np
        import pyarrow as pa
        import pyarrow.compute as pc

        from aofstsm.app.compose import split_app_config
        from aofstsm.engine.run import code_of
        from aofstsm.results import store as dataset

        composer = self._grid_composer
        sizes = [len(values) for values in lists]
        strides = [int(np.prod(sizes[k + 1 :], dtype=np.int64)) for k in range(len(sizes))]
        flat = np.arange(start, stop, dtype=np.int64)
        at = [(flat // stride) % size for stride, size in zip(strides, sizes, strict=True)]
        shown = [k for k, values in enumerate(lists) if not values[0].startswith("resume=")]
        if not shown:
            return np.zeros(len(flat), bool)
        columns = [pa.array(lists[k], pa.string()).take(pa.array(at[k])) for k in shown]
        texts = pc.binary_join_element_wise(*columns, " ")
        # A job's group: its structural overrides (Composer.group), as one number; -1 for a
        # job with an interpolated override or a base composed job by job.
        groups = np.zeros(len(flat), np.int64)
        composed = np.zeros(len(flat), bool)  # jobs composed one by one
        structural = []
        for k, values in enumerate(lists):
            if composer.is_structural(values[0]):  # a key's lines are all structural or none
                structural.append(k)
                groups = groups * sizes[k] + at[k]
            interpolated = pc.match_substring(pa.array(values, pa.string()), "${")
            bad = np.flatnonzero(interpolated.to_numpy(zero_copy_only=False))
            if len(bad):
                composed |= np.isin(at[k], bad)
        groups[composed] = -1
        for gid in np.unique(groups[groups >= 0]).tolist():
            lines, rest = [], gid
            for k in reversed(structural):
                rest, i = divmod(rest, sizes[k])
                lines.insert(0, lists[k][i])
            if composer.group(lines) is None:  # a base with interpolations
                groups[groups == gid] = -1

        def check(i):
            overrides = [lists[k][at[k][i]] for k in range(len(lists))]
            try:
                _, data, _ = composer.compose(overrides, int(flat[i]))
                config, _ = split_app_config(data)
            except Exception:  # refused: the launch composes it and says why
                return None
            return dataset.run_id(config), code_of(config), bool(config.output.timeseries)

        return self._state.known_jobs(texts, groups, check, verdicts) >= 0

    def skip_known(self, n: int) -> None:
        """Count ``n`` finished jobs that :meth:`known_in_grid` left out of the launches: in
        the progress bar and the total line's "already written"."""
        if n and self._bar is not None:
            self._bar.skip(n)
        if n and self._total is not None:
            self._total.total += n
            self._total.skipped += n

    def _compose(self, job_overrides, initial_job_idx: int):
        """Every job of the batch composed and validated (:class:`Composer`): lists of the
        jobs (a refused one carries its error), their task and Hydra configs, job directories
        and objectives. A refused job is logged here and does not stop the others."""
        from hydra.core.hydra_config import HydraConfig

        from aofstsm.app.compose import split_app_config, unvalidated
        from aofstsm.config.tree import ConfigError
        from aofstsm.sweep.runner import Job
        from aofstsm.tuning.objective import from_app_or_default

        hydra_before = HydraConfig.instance().cfg  # the full path sets it per job; restored below
        composer = Composer(self.hydra_context, self.config)
        composer.bases = self._bases
        # The batch sweeper's jobs left after known_in_grid were looked up already.
        known = self._known_finished(composer, job_overrides) if self._numbers is None else {}
        jobs, task_cfgs, hydra_cfgs, job_dirs, objectives = [], [], [], [], []
        numbers = self._numbers
        for idx, overrides in enumerate(job_overrides):
            num = initial_job_idx + idx if numbers is None else numbers[idx]
            overrides = list(overrides)
            shown = [o for o in overrides if not o.startswith("resume=")]
            if idx in known:  # a finished job of a resume: not composed (SweepState)
                jobs.append(Job(num, shown, resume=True, finished=known[idx]))
                for column in (objectives, task_cfgs, hydra_cfgs, job_dirs):
                    column.append(None)
                continue
            task_cfg = hydra_cfg = objective = None
            try:
                task_cfg, data, hydra_cfg = composer.compose(overrides, num)
                resume = bool(data.get("resume", False))
                try:
                    config, app = split_app_config(data)
                    objective = app["objective"]
                    job = Job(num, shown, config=config, resume=resume)
                except ConfigError as err:
                    job = Job(
                        num, shown, error=str(err), unvalidated=unvalidated(data), resume=resume
                    )
                    objective = from_app_or_default(data.get("objective"))
            except Exception as err:  # composition: unknown key, wrong type, bad override
                job = Job(num, shown, error=one_line(err))
                objective = from_app_or_default(None)
            if task_cfg is None and job.error is None:
                task_cfg = data  # made a DictConfig only if someone reads JobReturn.cfg
            jobs.append(job)
            objectives.append(objective)
            task_cfgs.append(task_cfg)
            hydra_cfgs.append(hydra_cfg)
            job_dirs.append(
                self._write_job_dir(composer, overrides, num)
                if self.job_dirs and job.error is None
                else None
            )
        HydraConfig.instance().cfg = hydra_before
        for job in jobs:
            if job.error is not None:
                log.error(f"#{job.num} {' '.join(job.overrides)}: invalid: {job.error}")

        return jobs, task_cfgs, hydra_cfgs, job_dirs, objectives

    def _launch(self, job_overrides, initial_job_idx: int):
        import signal

        from aofstsm.engine import stop
        from aofstsm.results import store as dataset
        from aofstsm.sweep.executors import ExecutorError, make_executor
        from aofstsm.sweep.runner import SweepReport, run_sweep
        from aofstsm.tuning.objective import optimizing
        from aofstsm.tuning.search import expand_seeds, job_return

        setup_globals()
        assert self.config is not None and self.hydra_context is not None
        self._check_options()
        configure_log(self.config.hydra.hydra_logging, self.config.hydra.verbose)
        sweep_dir = Path(str(self.config.hydra.sweep.dir))
        if self.expected_jobs is None and not self._spanning:
            # A sweeper that launches batch after batch on its own (a stock one): a signal
            # between two launches is a stop request the next launch ends, until the command
            # ends (aofstsm.cli releases it).
            stop.hold()
        self.open(sweep_dir, len(job_overrides))
        if self._kept is None:
            self._kept = SweepReport(root=sweep_dir)
        # A stop that comes outside every launch of this sweep (in a stock tuning sweeper's own
        # code, between two launches) still ends in the kept-rows line (aofstsm.cli).
        stop.on_stop(lambda signum: self.stopped(sweep_dir, signum))
        if stop.requested() is not None:  # a stop requested between two launches (spanning)
            self.stopped(sweep_dir, stop.requested())
        try:
            config_text = self._write_sweep_provenance(sweep_dir)
        except OSError as err:
            self.finish()
            cannot_write(sweep_dir / str(self.config.hydra.output_subdir), err)
        # A signal from here on is a stop request (aofstsm.engine.stop), also while the jobs
        # are composed, before the sweep runner takes over: the batch is then written as
        # interrupted and the stop ends with the kept-rows line and the resume command, never
        # with a bare KeyboardInterrupt.
        with stop.signals():
            log.info(
                f"Launching {len(job_overrides)} jobs as kernel batches ({self.executor} executor)"
            )

            try:
                jobs, task_cfgs, hydra_cfgs, job_dirs, objectives = self._compose(
                    job_overrides, initial_job_idx
                )
            except KeyboardInterrupt:  # a second signal while composing: stop now
                self.stopped(sweep_dir, stop.requested() or signal.SIGINT)

            if self._executor is None:
                ray_options = OmegaConf.to_container(self.ray, resolve=True) if self.ray else {}
                try:
                    self._executor = make_executor(self.executor, self.threads, ray_options)
                except ExecutorError as err:  # e.g. ray.address with no cluster there: one line
                    print(f"aofstsm: {err}", file=sys.stderr)
                    sys.exit(1)
            executor = _KeepOpen(self._executor)  # one executor (one Ray) for every batch
            metadata = {
                "aofstsm.config": config_text,
                "aofstsm.sweep": json.dumps(
                    {
                        "sweep_dir": str(sweep_dir),
                        # unresolved: an override such as seed=${hydra:job.num} is text here
                        "overrides": OmegaConf.to_container(
                            self.config.hydra.overrides.task, resolve=False
                        ),
                        "launcher": "batch",
                        "executor": self.executor,
                    }
                ),
            }
            if self.executor == "local" and any(job.config is not None for job in jobs):
                from aofstsm.app.startup import announce_compile

                first = next(job.config for job in jobs if job.config is not None)
                announce_compile(lambda line: print(f"aofstsm: {line}", flush=True), first)
            # A tuning sweeper's batch (hydra.sweeper.n_jobs trials, times the objective's seeds)
            # is one kernel call unless chunk_size says otherwise; every job returns a score.
            tuning = optimizing(self.config.hydra.sweeper)
            run_jobs = expand_seeds(jobs, objectives)
            try:
                report = run_sweep(
                    run_jobs,
                    sweep_dir,
                    executor=executor,
                    chunk_size=self.chunk_size or (len(run_jobs) if tuning else None),
                    max_chunk_bytes=self.max_chunk_bytes,
                    progress=self._bar or self.progress,
                    metadata=metadata,
                    state=self._state,
                )
            except dataset.DatasetWriteError as err:
                self._total = None
                self.finish()
                print(
                    f"aofstsm: {err}; the parts written before are kept in {sweep_dir}",
                    file=sys.stderr,
                )
                sys.exit(1)
            self._total.add(report)
            self._kept.add(report)
            # A signal after the runner read its stop flag (while it closed its parts, say)
            # is still pending here: this block's stop, not lost to the next batch's block.
            signum = report.signum or stop.requested()
            if signum is not None:
                self.stopped(sweep_dir, signum)

        returns = []
        task_name = str(self.config.hydra.job.name)  # (read once: a DictConfig read is slow)
        for overrides, job, task_cfg, hydra_cfg, job_dir, objective in zip(
            job_overrides, jobs, task_cfgs, hydra_cfgs, job_dirs, objectives, strict=True
        ):
            ret = _JobReturn(
                overrides=list(overrides),
                cfg=task_cfg,
                hydra_cfg=hydra_cfg,
                working_dir=job_dir or str(sweep_dir),
                task_name=task_name,
            )
            row = report.rows.get(job.num) or {}
            if tuning or (job.error is None and objective is not None and objective.active):
                # a score (the documented penalty for a refused or diverged trial), never a
                # failure: an optimising sweeper would stop the study on a FAILED job
                ret.status = JobStatus.COMPLETED
                ret.return_value = job_return(job, objective, report.rows)
            elif job.error is not None:
                ret.status = JobStatus.FAILED
                ret.return_value = InvalidJob(
                    f"job #{job.num} {' '.join(job.overrides)}: {job.error}"
                )
            elif row.get("status") == "failed":
                ret.status = JobStatus.FAILED
                ret.return_value = InvalidJob(
                    f"job #{job.num} {' '.join(job.overrides)}: failed: {row.get('message')}"
                )
            else:
                ret.status = JobStatus.COMPLETED
                ret.return_value = report.rows.get(job.num)
            returns.append(ret)
        return returns
