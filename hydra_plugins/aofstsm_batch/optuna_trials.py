"""Hydra sweeper ``aofstsm_optuna``: Hydra's Optuna sweeper, numbered by trial, with a front.

Exactly ``hydra/sweeper=optuna`` (hydra-optuna-sweeper, the ``[tune]`` extra) with two additions:

- *trial numbers*: Hydra numbers jobs from 0 in every launch, so a study resumed from
  ``hydra.sweeper.storage`` (``sqlite:///…``) would reuse job numbers. This sweeper starts the
  job numbers at the number of trials already in the stored study, so every job number, and the
  ``job`` column of the results dataset, is the Optuna trial number.
- *interrupted trials*: trials a stopped or killed launch left ``RUNNING`` in the stored study
  are marked ``FAIL`` when the study resumes (:func:`fail_interrupted`).
- *one sweep*: under the batch launcher, the study's launches share one open sweep
  (:meth:`BatchLauncher.spanning`), so that a stop between two of them ends in the kept-rows
  line and the resume command.
- *Pareto front*: after a multi-objective study (``objective.metric`` a list of two), it writes
  ``<sweep dir>/pareto.parquet`` (every run, with a ``pareto`` flag) and ``pareto.png``.

Without hydra-optuna-sweeper installed this module registers nothing. NOTE: no ``from __future__
import annotations`` (Hydra's plugin scan; see composer.py).
"""

import logging
from dataclasses import dataclass
from pathlib import Path

from hydra.core.config_store import ConfigStore

log = logging.getLogger(__name__)

try:
    from hydra_plugins.hydra_optuna_sweeper.config import OptunaSweeperConf
    from hydra_plugins.hydra_optuna_sweeper.optuna_sweeper import OptunaSweeper
except ImportError:  # the [tune] extra is not installed
    OptunaSweeper = None


def trials_in_storage(storage, study_name) -> int:
    """Trials already in a stored study (0 for no storage or no such study)."""
    if storage is None or study_name is None:
        return 0
    import optuna

    try:
        summaries = optuna.get_all_study_summaries(storage=str(storage))
    except Exception:  # a new database file
        return 0
    for summary in summaries:
        if summary.study_name == study_name:
            return int(summary.n_trials)
    return 0


def fail_interrupted(storage, study_name) -> list[int]:
    """Mark the trials a stopped or killed launch left ``RUNNING`` in a stored study as
    ``FAIL``, so that the study counts them as failed (samplers skip them) instead of as still
    running; returns their numbers. NOTE: a study shared by several live sweeps at once would
    have its neighbours' running trials failed too; one sweep per stored study is assumed."""
    if storage is None or study_name is None or not trials_in_storage(storage, study_name):
        return []
    import optuna
    from optuna.trial import TrialState

    study = optuna.load_study(study_name=study_name, storage=str(storage))
    running = study.get_trials(deepcopy=False, states=(TrialState.RUNNING,))
    for trial in running:
        study.tell(trial.number, state=TrialState.FAIL)
    return [t.number for t in running]


def write_front(config) -> None:
    """Pareto front of a finished multi-objective sweep, from its results dataset."""

    from omegaconf import OmegaConf

    from aofstsm.results.read import load
    from aofstsm.tuning import objective
    from aofstsm.tuning.search import write_pareto

    data = (
        OmegaConf.to_container(config.get("objective"), resolve=True)
        if config.get("objective")
        else None
    )
    obj = objective.from_app_or_default(data)
    if not obj.multi or len(obj.metrics) != 2:
        return
    sweep_dir = Path(str(config.hydra.sweep.dir))
    frame = load(sweep_dir)
    paths, front = write_pareto(
        frame,
        obj.metrics,
        obj.directions,
        sweep_dir,
        penalty=obj.penalty,
        label=f"Pareto front: {obj.metrics[0]} vs {obj.metrics[1]}",
    )
    log.info(f"Pareto front: {len(front)} of {len(frame)} runs -> {paths[0]}, {paths[1]}")


if OptunaSweeper is not None:

    @dataclass
    class AofstsmOptunaSweeperConf(OptunaSweeperConf):
        _target_: str = "hydra_plugins.aofstsm_batch.optuna_trials.AofstsmOptunaSweeper"

    ConfigStore.instance().store(
        group="hydra/sweeper",
        name="aofstsm_optuna",
        node=AofstsmOptunaSweeperConf,
        provider="aofstsm",
    )

    class AofstsmOptunaSweeper(OptunaSweeper):
        """Hydra's Optuna sweeper; job number = trial number; a Pareto front when multi."""

        def sweep(self, arguments):
            impl = self.sweeper
            impl.job_idx = trials_in_storage(impl.storage, impl.study_name)
            if impl.job_idx:
                log.info(f"Resuming study {impl.study_name}: trials from #{impl.job_idx}")
                failed = fail_interrupted(impl.storage, impl.study_name)
                if failed:
                    log.info(
                        f"Trials {', '.join(f'#{n}' for n in failed)} of an interrupted launch "
                        "were still RUNNING in the study: marked FAIL"
                    )
            from hydra_plugins.aofstsm_batch.sweeper import _batch_launcher

            if _batch_launcher(impl.launcher):
                # One sweep across the study's launches: a stop while the sampler asks or the
                # study is told ends like one inside a launch (the kept runs of every launch
                # before, the resume command), not with a bare KeyboardInterrupt.
                with impl.launcher.spanning(Path(str(impl.config.hydra.sweep.dir))):
                    result = impl.sweep(arguments)
            else:
                result = impl.sweep(arguments)
            write_front(impl.config)
            return result
