"""Hydra sweeper ``batch`` for aofstsm.

``hydra/sweeper=batch`` is Hydra's basic sweeper (same grammar, ``hydra.sweeper.params``,
``max_batch_size``) that leaves validating each job's composition to the batch launcher
(:mod:`hydra_plugins.aofstsm_batch.launcher`) instead of composing every job a second time up
front, and streams the grid through it in batches; with any other launcher it behaves exactly
like the basic sweeper. Float ``range()`` values are rounded (:data:`RANGE_DIGITS`) under every
launcher.

NOTE: no ``from __future__ import annotations`` here (see
:mod:`hydra_plugins.aofstsm_batch.composer`).
"""

import sys
from dataclasses import dataclass
from pathlib import Path

from hydra._internal.core_plugins.basic_sweeper import BasicSweeper, BasicSweeperConf
from hydra.core.config_store import ConfigStore
from hydra.core.utils import JobStatus

from hydra_plugins.aofstsm_batch.launcher import InvalidJob, cannot_write, save_yaml


@dataclass
class BatchSweeperConf(BasicSweeperConf):
    _target_: str = "hydra_plugins.aofstsm_batch.sweeper.BatchSweeper"


ConfigStore.instance().store(
    group="hydra/sweeper", name="batch", node=BatchSweeperConf, provider="aofstsm"
)


def _batch_launcher(launcher) -> bool:
    """Whether ``launcher`` is the batch launcher. The class is looked up when asked: Hydra's
    plugin scan executes the launcher module again in place, so a class bound at import here
    could be the one before the scan."""
    from hydra_plugins.aofstsm_batch.launcher import BatchLauncher

    return isinstance(launcher, BatchLauncher)


#: Significant digits of a float from ``range()`` (``range(0.1, 0.5, 0.1)`` makes
#: 0.30000000000000004 by repeated addition): the value is rounded to them before it becomes a
#: job's override, so that it is the same run (the same run id) as the literal ``0.3``.
RANGE_DIGITS = 12


def sweep_strings(override) -> list:
    """The values of a discrete sweep override as strings; those of a float ``range()`` are
    rounded to :data:`RANGE_DIGITS` significant digits."""
    from hydra.core.override_parser.types import RangeSweep

    sweep = override.value()
    if isinstance(sweep, RangeSweep) and not sweep.shuffle:
        # Hydra's own strings of a range's values, without its per-value formatting (about
        # 4 µs a value: seconds for a 10^6-job grid).
        values = sweep.range()
        if isinstance(values, range):
            return [str(v) for v in values]
    else:
        values = list(override.sweep_string_iterator())
    if isinstance(sweep, RangeSweep) and any(
        isinstance(v, float) for v in (sweep.start, sweep.stop, sweep.step)
    ):
        values = [repr(float(f"{float(v):.{RANGE_DIGITS}g}")) for v in values]
    return values


#: Jobs per launcher call when ``hydra.sweeper.max_batch_size`` is not set: the grid streams
#: through the batch launcher in batches, so memory does not grow with the grid.
DEFAULT_BATCH = 5000

#: Jobs of a resumed grid looked up at once among the finished rows
#: (:meth:`BatchSweeper._left`): one vectorised pass per block, memory of one block's texts.
GRID_BLOCK = 1 << 20


class BatchSweeper(BasicSweeper):
    """Hydra's basic sweeper; with the batch launcher, jobs are validated by the launcher and
    the grid is streamed: its combinations are generated lazily, ``max_batch_size`` (default
    ``DEFAULT_BATCH``) at a time, and no JobReturn is kept after its batch, so a 10^6-job grid
    runs in the memory of one batch."""

    def sweep(self, arguments):
        from aofstsm.config.tree import ConfigError

        try:
            if _batch_launcher(getattr(self, "launcher", None)):
                return self._stream(arguments)
            from aofstsm.app.compose import claim_sweep_grid

            # A stock launcher's jobs write one by one: the grid's identity is checked here,
            # before the first, as the batch launcher checks it (the task function checks it
            # again, for a sweeper other than this one).
            claim_sweep_grid(Path(str(self.config.hydra.sweep.dir)), self.config)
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
                save_yaml(self.config, sweep_dir / "multirun.yaml")
            except OSError as err:
                self.launcher.finish()
                cannot_write(sweep_dir / "multirun.yaml", err)
            first_error = None
            initial_job_idx = 0
            try:
                left = None
                if self.launcher.grid_shortcut(lists):
                    left = self._left(lists, total)
                while stop.requested() is None:
                    if left is None:
                        batch = [list(x) for x in itertools.islice(combos, size)]
                        if not batch:
                            break
                        results = self.launcher.launch(batch, initial_job_idx=initial_job_idx)
                        initial_job_idx += len(batch)
                    else:
                        numbered = list(itertools.islice(left, size))
                        if not numbered:
                            break
                        batch = [combo for _, combo in numbered]
                        results = self.launcher.launch_numbered(batch, [n for n, _ in numbered])
                    for r in results:
                        if r.status == JobStatus.FAILED and first_error is None:
                            first_error = r._return_value
                    del results, batch
                signum = stop.requested()
                if signum is not None:  # after the last kernel call: the same line
                    self.launcher.stopped(sweep_dir, signum)
            finally:
                self.launcher.finish()
        if first_error is not None:
            raise first_error
        return []

    def _left(self, lists, total):
        """``(Hydra job number, overrides)`` of the grid's jobs that a resume has to launch:
        those the launcher does not recognise as finished (:meth:`BatchLauncher.known_in_grid`,
        block by block), which are counted as already written instead of becoming Hydra
        jobs (composing, then skipping, a job costs about 100 µs)."""
        import numpy as np

        verdicts: dict = {}
        sizes = [len(values) for values in lists]
        strides = [int(np.prod(sizes[k + 1 :], dtype=np.int64)) for k in range(len(sizes))]
        for start in range(0, total, GRID_BLOCK):
            stop = min(total, start + GRID_BLOCK)
            known = self.launcher.known_in_grid(lists, start, stop, verdicts)
            n_known = int(known.sum())
            if n_known:
                print(
                    f"aofstsm: resume: {n_known} of jobs {start}-{stop - 1} already written, "
                    "recognised by their overrides",
                    file=sys.stderr,
                    flush=True,
                )
            self.launcher.skip_known(n_known)
            for i in np.flatnonzero(~known).tolist():
                num = start + i
                at = [(num // stride) % size for stride, size in zip(strides, sizes, strict=True)]
                yield num, [values[k] for values, k in zip(lists, at, strict=True)]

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
        if _batch_launcher(getattr(self, "launcher", None)):
            return
        super().validate_batch_is_legal(batch)
