"""Hydra launcher ``batch`` and sweeper ``batch`` for aofstsm.

``hydra/launcher=batch`` receives Hydra's batch of job overrides, composes and validates every
job, and hands them to :func:`aofstsm.sweep.runner.run_sweep`, which runs the jobs that share a
structure as chunks of one kernel call each (in this process, or on Ray with
``hydra.launcher.executor=ray``) and writes one Parquet dataset at the sweep directory. Jobs
that fail composition or validation are reported (status ``invalid``) and do not stop the
others; they come back as FAILED JobReturns, so the sweep still exits non-zero.

Composing a job through Hydra costs tens of milliseconds, more than a short run. Jobs whose
overrides differ only in config values (not in config-group choices or ``hydra.*``) are
therefore composed once per group choice and get their values applied with Hydra's own override
code (``ConfigLoaderImpl._apply_overrides_to_config``): the same result, a hundredth of the cost.
A job whose config refers to Hydra's runtime (``${hydra:...}``) is composed in full.

``hydra/sweeper=batch`` is Hydra's basic sweeper (same grammar, ``hydra.sweeper.params``,
``max_batch_size``) that leaves validating each job's composition to the batch launcher instead
of composing every job a second time up front; with any other launcher it behaves exactly like
the basic sweeper.

Heavy imports (numba, pyarrow, the engine) happen inside :meth:`BatchLauncher.launch`: Hydra
imports every plugin module of the environment at start-up. NOTE: no ``from __future__ import
annotations`` here: Hydra's plugin scan executes this module outside ``sys.modules``, where
dataclasses cannot resolve string annotations.
"""

import copy
import json
import logging
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hydra._internal.core_plugins.basic_sweeper import BasicSweeper, BasicSweeperConf
from hydra.core.config_store import ConfigStore
from hydra.core.utils import JobReturn, JobStatus, configure_log, setup_globals
from hydra.plugins.launcher import Launcher
from omegaconf import DictConfig, OmegaConf, open_dict

log = logging.getLogger(__name__)

_HYDRA_INTERPOLATION = re.compile(r"\$\{[^}]*hydra")
#: ``key=<float literal>`` as a tuning sweeper writes it (``controller.k1=12.16``, ``x=1e-05``).
_FLOAT_OVERRIDE = re.compile(
    r"^([A-Za-z_]\w*(?:\.[A-Za-z_]\w*)*)=([+-]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][+-]?\d+)?)$"
)


def float_override(line: str, config_loader=None):
    """The Override Hydra's parser makes of ``key=<float literal>`` (a literal with a point or
    an exponent), built directly — the grammar costs ~2 ms a line, and every trial of a tuning
    sweeper brings new ones; None for any other line."""
    from hydra.core.override_parser.types import Override, OverrideType, ValueType

    m = _FLOAT_OVERRIDE.match(line)
    if m is None or not any(c in m[2] for c in ".eE"):
        return None
    return Override(
        type=OverrideType.CHANGE,
        key_or_group=m[1],
        value_type=ValueType.ELEMENT,
        _value=float(m[2]),
        input_line=line,
        config_loader=config_loader,
    )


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
    _target_: str = "hydra_plugins.aofstsm_batch.batch_launcher.BatchLauncher"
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


@dataclass
class BatchSweeperConf(BasicSweeperConf):
    _target_: str = "hydra_plugins.aofstsm_batch.batch_launcher.BatchSweeper"


ConfigStore.instance().store(
    group="hydra/launcher", name="batch", node=BatchLauncherConf, provider="aofstsm"
)
ConfigStore.instance().store(
    group="hydra/sweeper", name="batch", node=BatchSweeperConf, provider="aofstsm"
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


def _cannot_write(path, err: OSError):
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


def _save_yaml(config, path: Path) -> None:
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


#: Significant digits of a float from ``range()`` (``range(0.1, 0.5, 0.1)`` makes
#: 0.30000000000000004 by repeated addition): the value is rounded to them before it becomes a
#: job's override, so that it is the same run (the same run id) as the literal ``0.3``.
RANGE_DIGITS = 12


def sweep_strings(override) -> list:
    """The values of a discrete sweep override as strings; those of a float ``range()`` are
    rounded to :data:`RANGE_DIGITS` significant digits."""
    from hydra.core.override_parser.types import RangeSweep

    values = list(override.sweep_string_iterator())
    sweep = override.value()
    if isinstance(sweep, RangeSweep) and any(
        isinstance(v, float) for v in (sweep.start, sweep.stop, sweep.step)
    ):
        values = [repr(float(f"{float(v):.{RANGE_DIGITS}g}")) for v in values]
    return values


#: Jobs per launcher call when ``hydra.sweeper.max_batch_size`` is not set: the grid streams
#: through the batch launcher in batches, so memory does not grow with the grid.
DEFAULT_BATCH = 5000


class BatchSweeper(BasicSweeper):
    """Hydra's basic sweeper; with the batch launcher, jobs are validated by the launcher and
    the grid is streamed: its combinations are generated lazily, ``max_batch_size`` (default
    ``DEFAULT_BATCH``) at a time, and no JobReturn is kept after its batch, so a 10^6-job grid
    runs in the memory of one batch."""

    def sweep(self, arguments):
        from aofstsm.config.tree import ConfigError

        try:
            if isinstance(getattr(self, "launcher", None), BatchLauncher):
                return self._stream(arguments)
            return super().sweep(arguments)
        except (InvalidJob, ConfigError) as err:  # ConfigError: a job under the basic launcher
            # The launcher has run and written every valid job and logged each invalid one;
            # end with a short message and a non-zero status instead of a Hydra traceback.
            print(f"aofstsm: jobs refused or failed in the sweep; first: {err}", file=sys.stderr)
            sys.exit(1)

    def _stream(self, arguments):
        import itertools

        from hydra.core.override_parser.overrides_parser import OverridesParser

        params_conf = self._parse_config()
        params_conf.extend(arguments)
        parser = OverridesParser.create(config_loader=self.hydra_context.config_loader)
        overrides = parser.parse_overrides(params_conf)
        lists = self.split_arguments_lists(overrides)
        sweep_dir = Path(self.config.hydra.sweep.dir)
        size = self.max_batch_size or DEFAULT_BATCH
        combos = itertools.product(*lists)
        total = 1
        for values in lists:
            total *= len(values)
        self.launcher.expected_jobs = total
        from aofstsm.engine import stop

        # SIGINT/SIGTERM are stop requests for the whole sweep, not only inside a kernel call:
        # one that comes while a batch is composed or written stops the next kernel call at
        # once, so every stop ends with the kept rows and the resume command.
        with stop.signals():
            # The directory's identity and lock first: a refused launch touches nothing.
            self.launcher.open(sweep_dir)
            try:
                _save_yaml(self.config, sweep_dir / "multirun.yaml")
            except OSError as err:
                self.launcher.finish()
                _cannot_write(sweep_dir / "multirun.yaml", err)
            first_error = None
            initial_job_idx = 0
            try:
                while stop.requested() is None:
                    batch = [list(x) for x in itertools.islice(combos, size)]
                    if not batch:
                        break
                    results = self.launcher.launch(batch, initial_job_idx=initial_job_idx)
                    for r in results:
                        if r.status == JobStatus.FAILED and first_error is None:
                            first_error = r._return_value
                    initial_job_idx += len(batch)
                    del results, batch
                signum = stop.requested()
                if signum is not None:  # after the last kernel call: the same line
                    self.launcher.stopped(sweep_dir, signum)
            finally:
                self.launcher.finish()
        if first_error is not None:
            raise first_error
        return []

    @staticmethod
    def split_arguments_lists(overrides):
        """Per swept key, the list of its ``key=value`` strings (the basic sweeper's lists,
        before their product)."""
        from collections import OrderedDict

        final = OrderedDict()
        for override in overrides:
            key = override.get_key_element()
            if override.is_sweep_override():
                if not override.is_discrete_sweep():
                    from hydra.errors import HydraException

                    raise HydraException(
                        f"BatchSweeper does not support sweep type : {override.value_type.name}"
                    )
                final[key] = [f"{key}={val}" for val in sweep_strings(override)]
            else:
                final[key] = [f"{key}={override.get_value_element_as_str()}"]
        return list(final.values())

    @staticmethod
    def split_arguments(overrides, max_batch_size):
        """Hydra's basic sweeper's batches (any launcher), float ``range()`` values rounded
        (:func:`sweep_strings`)."""
        import itertools

        lists = BatchSweeper.split_arguments_lists(overrides)
        jobs = [list(x) for x in itertools.product(*lists)]
        if max_batch_size is None:
            return [jobs]
        return [jobs[i : i + max_batch_size] for i in range(0, len(jobs), max_batch_size)]

    def validate_batch_is_legal(self, batch) -> None:
        if isinstance(getattr(self, "launcher", None), BatchLauncher):
            return
        super().validate_batch_is_legal(batch)


def _task_part(config: DictConfig) -> DictConfig:
    """The config without its ``hydra`` node, keeping node types and the struct flag (as
    Hydra's ``run_job`` does; ``masked_copy`` would drop the types of top-level values)."""
    task = copy.deepcopy(config)
    with open_dict(task):
        del task["hydra"]
    return task


def _one_line(err: BaseException) -> str:
    """An exception and its cause on one line (OmegaConf's cause names the full key)."""
    text = f"{type(err).__name__}: {err}"
    if err.__cause__ is not None and str(err.__cause__) not in text:
        text += f": {err.__cause__}"
    return " ".join(line.strip() for line in text.splitlines() if line.strip())


class _Composer:
    """Composes jobs exactly as Hydra does, sharing the work between jobs.

    Three paths, cheapest first:

    - *values*: the job's value overrides are plain ``key=value`` changes on a base without
      interpolations. Each distinct override is applied once, with Hydra's own code, to a copy
      of the base (type checks, struct checks and conversions included: ``T=1`` becomes 1.0,
      ``controller.beta=abc`` fails); a job is then its base's plain dict with those values set.
    - *copy*: other value overrides (``+key``, ``++key``, ``~key``, dicts): a copy of the base
      with the job's overrides applied by Hydra's code.
    - *full*: an override whose value is an interpolation (``seed=${hydra:job.num}``), or a base
      that refers to Hydra's runtime: Hydra's ``load_sweep_config`` for this job alone.

    The base of a job is composed once per distinct set of structural overrides (group choices
    and ``hydra.*``), with ``load_sweep_config``.
    """

    def __init__(self, hydra_context, master: DictConfig):
        from hydra._internal.config_loader_impl import ConfigLoaderImpl
        from hydra.core.override_parser.overrides_parser import OverridesParser
        from hydra.core.override_parser.types import OverrideType

        self.loader = hydra_context.config_loader
        self.master = master
        self.apply = ConfigLoaderImpl._apply_overrides_to_config
        self.parser = OverridesParser.create(config_loader=self.loader)
        self.change = OverrideType.CHANGE
        self.bases: dict[tuple, tuple] = {}
        self._parsed: dict[str, tuple] = {}
        self._effects: dict[tuple, tuple] = {}
        self._scratch: dict[tuple, DictConfig] = {}

    def _parse(self, line: str):
        """``(override, structural?, simple?, interpolated?)`` of one override, parsed once."""
        hit = self._parsed.get(line)
        if hit is None:
            o = float_override(line, self.loader)
            if o is None:
                (o,) = self.parser.parse_overrides([line])
            structural = (
                o.is_hydra_override()
                or o.package is not None
                or self.loader.repository.group_exists(o.key_or_group)
            )
            interpolated = _has_interpolation(o.value())
            simple = o.type == self.change and not isinstance(o.value(), dict)
            hit = self._parsed[line] = (o, structural, simple, interpolated)
        return hit

    def _base(self, structural: tuple):
        base = self.bases.get(structural)
        if base is None:
            config = self.loader.load_sweep_config(self.master, list(structural))
            task = _task_part(config)
            hydra_cfg = OmegaConf.masked_copy(config, ["hydra"])
            text = OmegaConf.to_yaml(task, resolve=False)
            slow = bool(_HYDRA_INTERPOLATION.search(text))
            plain = None if "${" in text else OmegaConf.to_container(task, resolve=False)
            base = self.bases[structural] = (task, hydra_cfg, slow, plain)
        return base

    def _effect(self, structural: tuple, task: DictConfig, o):
        """The value one simple override leaves at its key (or the error it raises)."""
        key = (structural, o.input_line)
        hit = self._effects.get(key)
        if hit is None:
            # A tuning sweeper's overrides are all distinct (key=<float>): a scalar key is set
            # on one scratch copy per base and set back, instead of a deep copy each.
            scratch = self._scratch.get(structural)
            if scratch is None:
                scratch = self._scratch[structural] = copy.deepcopy(task)
            old = OmegaConf.select(scratch, o.key_or_group, default=None)
            scalar = old is not None and not OmegaConf.is_config(old)
            try:
                job = scratch if scalar else copy.deepcopy(task)
                self.apply([o], job)
                node = OmegaConf.select(job, o.key_or_group)
                if OmegaConf.is_config(node):
                    node = OmegaConf.to_container(node, resolve=False)
                hit = (node, None)
            except Exception as err:
                hit = (None, err)
            finally:
                if scalar:
                    OmegaConf.update(scratch, o.key_or_group, old, merge=False)
            self._effects[key] = hit
        if hit[1] is not None:
            raise hit[1]
        return copy.deepcopy(hit[0])

    def full(self, overrides, num):
        """The job's full config through Hydra (sets the job number like the basic launcher)."""
        from hydra.core.hydra_config import HydraConfig

        config = self.loader.load_sweep_config(self.master, list(overrides))
        with open_dict(config):
            config.hydra.job.id = num
            config.hydra.job.num = num
        HydraConfig.instance().set_config(config)
        return config

    def compose(self, overrides, num):
        """``(task config or None, resolved plain dict, hydra config)`` of one job.

        The task config (a DictConfig) is None on the *values* path; the launcher makes it
        from the plain dict when it is needed.
        """
        parsed = [self._parse(line) for line in overrides]
        structural = tuple(p[0].input_line for p in parsed if p[1])
        values = [(p[0], p[2]) for p in parsed if not p[1]]
        task, hydra_cfg, slow, plain = self._base(structural)
        if slow or any(p[3] for p in parsed):
            config = self.full(overrides, num)
            job = _task_part(config)
            data = OmegaConf.to_container(job, resolve=True)
            return job, data, OmegaConf.masked_copy(config, ["hydra"])
        keys = [o.key_or_group for o, _ in values]
        nested = any(a != b and b.startswith(a + ".") for a in keys for b in keys)
        if plain is not None and not nested and all(simple for _, simple in values):
            data = copy.deepcopy(plain)
            for o, _ in values:
                _set(data, o.key_or_group, self._effect(structural, task, o))
            return None, data, hydra_cfg
        job = copy.deepcopy(task)
        self.apply([o for o, _ in values], job)
        return job, OmegaConf.to_container(job, resolve=True), hydra_cfg


def _has_interpolation(value) -> bool:
    if isinstance(value, str):
        return "${" in value
    if isinstance(value, dict):
        return any(_has_interpolation(v) for v in value.values())
    if isinstance(value, (list, tuple)):
        return any(_has_interpolation(v) for v in value)
    return False


def _set(data: dict, dotted: str, value) -> None:
    *heads, last = dotted.split(".")
    for head in heads:
        data = data[head]
    data[last] = value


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
        self._executor = None
        self._bar = None
        #: Composed bases (:class:`_Composer`), one per set of structural overrides, kept
        #: across the batches of one sweep: composing one costs about a second.
        self._bases: dict = {}

    def setup(self, *, hydra_context, task_function, config: DictConfig) -> None:
        self._bases = {}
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
            _save_yaml(text, out / "config.yaml")
            _save_yaml(OmegaConf.masked_copy(master, ["hydra"]), out / "hydra.yaml")
            _save_yaml(master.hydra.overrides.task, out / "overrides.yaml")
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

    def _fixed_config(self) -> dict:
        """The grid's fixed config (:func:`aofstsm.results.store.fixed_config`): the launch's
        task config, which Hydra composes without the sweep overrides, less every key they
        sweep and every key a tuning sweeper searches (``hydra.sweeper.params``)."""
        from hydra.core.override_parser.overrides_parser import OverridesParser

        from aofstsm.results import store as dataset

        parser = OverridesParser.create(config_loader=self.hydra_context.config_loader)
        task = OmegaConf.to_container(self.config.hydra.overrides.task, resolve=False)
        swept = [
            o.key_or_group
            for o in parser.parse_overrides([str(x) for x in task])
            if o.is_sweep_override()
        ]
        params = self.config.hydra.sweeper.get("params") or {}
        swept += [str(k) for k in params]
        data = OmegaConf.to_container(_task_part(self.config), resolve=False)
        return dataset.fixed_config(data, swept)

    def open(self, sweep_dir: Path, n_jobs: int | None = None) -> None:
        """Take the sweep directory's writer lock and record the launch (once per sweep);
        a bad launcher option, a locked or unwritable directory end the command here."""
        import time

        from aofstsm.results import store as dataset
        from aofstsm.sweep.runner import SweepReport, SweepState
        from aofstsm.tuning.objective import optimizing

        self._check_options()
        if self._state is not None:
            return
        try:
            sweep_dir.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            _cannot_write(sweep_dir, err)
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
                grid=self._fixed_config(),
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

        total = self._total or SweepReport(root=sweep_dir)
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
        resume = [composer._parse(o)[0] for o in first if o.startswith("resume=")]
        if not resume or resume[-1].value() is not True or optimizing(self.config.hydra.sweeper):
            return {}

        structural_key: dict[str, bool] = {}  # whether a plain key=value line is structural

        def group(overrides):
            # Parsing every distinct override (seed=123456) costs a millisecond: a plain
            # key=value line is judged by its key, parsed once; anything else is parsed.
            structural = []
            for line in overrides:
                key, eq, value = line.partition("=")
                plain = eq and "${" not in value and key[:1] not in "+~" and "@" not in key
                if plain and key in structural_key:
                    is_structural = structural_key[key]
                else:
                    _, is_structural, _, interpolated = composer._parse(line)
                    if interpolated:  # composed job by job
                        return None
                    if plain:
                        structural_key[key] = is_structural
                if is_structural:
                    structural.append(line)
            structural = tuple(structural)
            _, _, slow, plain_base = composer._base(structural)
            return None if slow or plain_base is None else structural

        def check(overrides):
            try:
                _, data, _ = composer.compose(list(overrides), 0)
                config, _ = split_app_config(data)
            except Exception:  # refused: the launch composes it and says why
                return None
            return dataset.run_id(config), code_of(config), bool(config.output.timeseries)

        return self._state.known_finished(job_overrides, group, check)

    def launch(self, job_overrides, initial_job_idx: int):
        try:
            return self._launch(job_overrides, initial_job_idx)
        finally:
            if self.expected_jobs is None:  # not under the batch sweeper: one batch is all
                self.finish()

    def _launch(self, job_overrides, initial_job_idx: int):
        from aofstsm.app.compose import split_app_config
        from aofstsm.app.schema import APP_KEYS
        from aofstsm.config.tree import ConfigError, from_dict
        from aofstsm.results import store as dataset
        from aofstsm.sweep.executors import ExecutorError, make_executor
        from aofstsm.sweep.runner import Job, run_sweep
        from aofstsm.tuning.objective import from_app_or_default, optimizing
        from aofstsm.tuning.search import expand_seeds, job_return

        setup_globals()
        assert self.config is not None and self.hydra_context is not None
        self._check_options()
        configure_log(self.config.hydra.hydra_logging, self.config.hydra.verbose)
        sweep_dir = Path(str(self.config.hydra.sweep.dir))
        self.open(sweep_dir, len(job_overrides))
        try:
            config_text = self._write_sweep_provenance(sweep_dir)
        except OSError as err:
            self.finish()
            _cannot_write(sweep_dir / str(self.config.hydra.output_subdir), err)
        log.info(
            f"Launching {len(job_overrides)} jobs as kernel batches ({self.executor} executor)"
        )

        from hydra.core.hydra_config import HydraConfig

        hydra_before = HydraConfig.instance().cfg  # the full path sets it per job; restored below
        composer = _Composer(self.hydra_context, self.config)
        composer.bases = self._bases
        known = self._known_finished(composer, job_overrides)
        jobs, task_cfgs, hydra_cfgs, job_dirs, objectives = [], [], [], [], []
        for idx, overrides in enumerate(job_overrides):
            num = initial_job_idx + idx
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
                    try:
                        unvalidated = from_dict(
                            {k: v for k, v in data.items() if k not in APP_KEYS}
                        )
                    except ConfigError:
                        unvalidated = None
                    job = Job(num, shown, error=str(err), unvalidated=unvalidated, resume=resume)
                    objective = from_app_or_default(data.get("objective"))
            except Exception as err:  # composition: unknown key, wrong type, bad override
                job = Job(num, shown, error=_one_line(err))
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
        if report.signum is not None:
            self.stopped(sweep_dir, report.signum)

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
