"""The ``aofstsm`` command: a Hydra app over ``conf/`` (``python -m aofstsm`` is the same).

The work function :func:`run_job` is separate from the thin ``@hydra.main`` so tests call it
directly. Every key is typed by the structured schema :mod:`aofstsm.app.schema` (an unknown key or a
wrong type fails while Hydra composes, exit status 1, key named); ranges and options (model §7)
are checked right after composition (exit status 2, key named), before anything compiles.

A single run writes ``summary/`` and ``timeseries/`` Parquet (:mod:`aofstsm.results.store`) in
its run directory. Under ``--multirun`` the default launcher is the batch launcher
(``hydra_plugins/aofstsm_batch``), which never calls this task function; with
``hydra/launcher=basic`` (or another stock launcher) each job comes here and writes its rows
into the sweep directory's dataset, so both launchers leave the same layout.
"""

from __future__ import annotations

import logging
import os
import sys
import time
from pathlib import Path

import hydra
from omegaconf import DictConfig, OmegaConf

from aofstsm import metrics as met
from aofstsm.app.compose import (
    CONF_PATH,
    conf_dir,
    split_app_config,
    to_run_config,
    unvalidated,
)
from aofstsm.config.tree import ConfigError, RunConfig
from aofstsm.tuning import objective

__all__ = ["CONF_DIR", "main", "run_job", "split_app_config", "to_run_config"]

log = logging.getLogger("aofstsm")

#: Where ``conf/`` is on this installation (found through the package ``aofstsm.conf``).
CONF_DIR = conf_dir()


def format_metrics(result) -> str:
    """A small fixed-width table of per-joint and overall metrics."""
    n = result.metrics.shape[0]
    header = f"{'metric':<18}" + "".join(f"{'joint ' + str(i + 1):>14}" for i in range(n))
    lines = [header + f"{'overall':>14}"]
    overall = met.overall(result.metrics)
    for m, name in enumerate(met.METRIC_NAMES):
        row = f"{name:<18}" + "".join(f"{result.metrics[i, m]:>14.6g}" for i in range(n))
        lines.append(row + f"{overall[m]:>14.6g}")
    return "\n".join(lines)


def run_job(
    config: RunConfig,
    out=print,
    *,
    root=None,
    job: int = 0,
    overrides=(),
    resume: bool = False,
    metadata: dict | None = None,
    memory_budget: int | None = None,
    by_number: bool = False,
):
    """Simulate one run and print its status and metrics; returns the result.

    With ``root``, the run's summary row and time series are written to ``root/summary/`` and
    ``root/timeseries/`` (:mod:`aofstsm.results.store`); with ``resume`` a run whose row is already
    there, from the same code, is not simulated again (returns None).
    """
    from aofstsm.app.startup import announce_compile, ready_line
    from aofstsm.engine.run import code_of, ensure_compiled, simulate
    from aofstsm.results import store as dataset

    rid = dataset.run_id(config)
    # From this process's index of the directory (each part read once over a sweep of
    # basic-launcher jobs); a run whose time series are gone runs again when they are asked for.
    if (
        root is not None
        and resume
        and dataset.job_finished(
            root, rid, code_of(config), series=config.output.timeseries, by_number=by_number
        )
    ):
        out(f"run {rid} is already in {root}/summary (resume): not simulated again")
        return None
    from aofstsm.engine import stop

    def keep(result) -> None:  # the run's row, when there is a directory to write it in
        if root is not None:
            dataset.write_job(
                root, job, rid, overrides, config, result, metadata=metadata, by_number=by_number
            )

    # A first Ctrl-C while the kernel compiles is a stop request, as in a sweep: it says so at
    # once and takes effect when the compile ends (a KeyboardInterrupt raised inside Numba's
    # compiler can be reported and dropped by a finalizer, and the run would go on).
    with stop.signals() as outermost:
        announce_compile(out, config)
        try:
            info = ensure_compiled(config)
        except ConfigError as err:  # a member whose kernel does not compile: a failed row says why
            import numpy as np

            from aofstsm.engine.result import Result

            nan = np.full((config.n_joints, met.N_METRICS), np.nan)
            keep(Result(config, "failed", float("nan"), nan, message=str(err)))
            raise
        except KeyboardInterrupt as err:  # a second Ctrl-C inside the compile: not started
            from aofstsm.engine.run import NOT_STARTED, _unfinished

            keep(_unfinished(config, "interrupted", NOT_STARTED))
            if root is not None:
                err.root = root
            raise
        out(ready_line(info))
        start = time.perf_counter()
        try:
            result = simulate(config, memory_budget=memory_budget)
        except KeyboardInterrupt as err:  # a second signal, or a caller's block: rows say so
            results = getattr(err, "results", None)
            if results is not None:
                keep(results[0])
                if root is not None:
                    err.root = root
            raise
        # Inside this block a signal makes the run interrupted (before it starts, when it came
        # during the compile) rather than raising; the outermost block ends the command.
        signum = stop.requested() if outermost else None
    wall = time.perf_counter() - start
    keep(result)
    if signum is not None and result.status == "interrupted":
        err = stop.Interrupted(signum, [result])
        if root is not None:
            err.root = root
        raise err
    c = config
    out(
        f"{c.controller.kind} {c.observer.feedback}-feedback beta={c.controller.beta} "
        f"nu={c.controller.nu} memory={c.memory.kind} noise.power={c.noise.power} "
        f"T={c.T} s: {result.status} (t_stop={result.t_stop:g} s, {wall:.3f} s wall)"
    )
    if result.message:  # why a run failed, diverged or stopped early
        out(f"{result.status}: {result.message}")
    out(format_metrics(result))
    return result


def _job_context():
    """(multirun?, results root, job number, task overrides) from Hydra's runtime config."""
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    hc = HydraConfig.get()
    multirun = hc.mode == RunMode.MULTIRUN
    root = hc.sweep.dir if multirun else hc.runtime.output_dir
    job = int(hc.job.num) if multirun and hc.job.get("num") is not None else 0
    task = OmegaConf.to_container(hc.overrides.task, resolve=False)  # seed=${...} stays text
    overrides = [o for o in task if not o.startswith("resume=")]
    root = Path(str(root))
    if not root.is_absolute():  # hydra.job.chdir=true: relative to where the command ran
        root = Path(str(hc.runtime.cwd)) / root
    return multirun, root, job, overrides


@hydra.main(version_base=None, config_path=CONF_PATH, config_name="config")
def _hydra_main(cfg: DictConfig):
    import json

    from hydra.core.hydra_config import HydraConfig

    from aofstsm.results import store as dataset

    multirun, root, job, overrides = _job_context()
    if multirun:
        _claim_grid(root, cfg)
    data = OmegaConf.to_container(cfg, resolve=True)
    try:
        _refuse_empty_plant_file()
        config, app = split_app_config(data)
    except ConfigError as err:
        if not multirun:
            print(f"aofstsm: invalid config: {err}", file=sys.stderr)
            sys.exit(2)
        # One job of a sweep (basic launcher): record it as invalid and fail only this job.
        tuning = objective.optimizing(HydraConfig.get().sweeper)
        dataset.write_job(
            root,
            job,
            dataset.invalid_run_id(overrides),
            overrides,
            config=unvalidated(data),
            error=str(err),
            by_number=tuning,
        )
        if tuning:  # a tuning sweeper gets a score
            return objective.invalid_score(objective.from_app_or_default(data.get("objective")))
        raise
    if app["study"] is not None and not multirun:
        # A study preset as a single run runs the whole study (aofstsm.study) into the run
        # directory; inside --multirun each job is one run of its grid.
        study_overrides = [o for o in overrides if not o.startswith("experiment=")]
        from aofstsm.study.runner import run_study_job

        run_study_job(
            app["study"]["name"],
            study_overrides,
            root,
            out=log.info,
            memory_budget=app["memory_budget"],
        )
        log.info(f"outputs: {root}")
        return None
    metadata = {
        "aofstsm.config": OmegaConf.to_yaml(cfg),
        "aofstsm.sweep": json.dumps(
            {"overrides": overrides, "launcher": "task function", "multirun": multirun}
        ),
    }
    obj = app["objective"]
    if obj.active and obj.seeds is not None:  # a robust trial: one kernel call over its seeds
        from aofstsm.tuning.search import run_trial

        value = run_trial(config, obj, root=root, job=job, overrides=overrides, metadata=metadata)
        log.info(f"results: {root} (summary/, timeseries/); objective = {value}")
        return value
    # Through logging, so Hydra's job logging puts every line in the job's .log file too; its
    # console handler prints the message alone (conf/config.yaml), as print did.
    result = run_job(
        config,
        log.info,
        root=root,
        job=job,
        overrides=overrides,
        resume=app["resume"],
        metadata=metadata,
        memory_budget=app["memory_budget"],
        by_number=multirun and objective.optimizing(HydraConfig.get().sweeper),
    )
    log.info(
        f"results: {root} ({'summary/, timeseries/' if config.output.timeseries else 'summary/'})"
    )
    if result is None:
        return None
    if result.status == "failed" and not multirun:
        # A run that could not run is an error of the command; in a sweep it is one row.
        print(f"aofstsm: the run failed: {result.message}", file=sys.stderr)
        sys.exit(1)
    if obj.active:  # a float (a list for several metrics), as Hydra's tuning sweepers expect
        return objective.score([result.summary()], obj, config.T)
    row = {"run_id": dataset.run_id(config), "status": result.status, "t_stop": result.t_stop}
    row.update(result.overall)
    return row


#: When this process started (near enough: when the CLI was imported), to tell the
#: ``multirun.yaml`` this launch wrote from one a former launch left.
_STARTED = time.time()
#: Sweep directories whose grid identity this process has checked.
_claimed: set[str] = set()


def _claim_grid(root: Path, cfg: DictConfig) -> None:
    """Check the sweep directory's grid identity (``grid.json``) once per process, before the
    first job of a stock launcher does any work, as the batch launcher does: a directory that
    holds another grid is refused in the batch launcher's line (exit status 1).

    The grid is that of the launch's master config: the ``multirun.yaml`` Hydra's basic
    sweeper (and the batch sweeper) writes before the first job. NOTE: a sweeper that writes
    none (Optuna's) is judged by this job's config, less the keys it searches: those of
    ``hydra.sweeper.params`` and of the command line's sweep overrides
    (``controller.k1=interval(1,50)``; a stock launcher runs its jobs in the command's process).
    """
    from hydra.core.hydra_config import HydraConfig

    from aofstsm.app.compose import claim_sweep_grid

    key = str(root.resolve())
    if key in _claimed:
        return
    path = root / "multirun.yaml"
    try:
        current = not path.is_symlink() and path.stat().st_mtime >= _STARTED - 1.0
    except OSError:
        current = False
    if current:
        master = OmegaConf.load(path)
    else:
        params = OmegaConf.to_container(HydraConfig.get().sweeper, resolve=False).get("params")
        task = OmegaConf.to_container(cfg, resolve=False)
        hydra = {"sweeper": {"params": params or {}}, "overrides": {"task": _sweep_arguments()}}
        master = OmegaConf.create({**task, "hydra": hydra})
    claim_sweep_grid(root, master)
    _claimed.add(key)


def _sweep_arguments() -> list[str]:
    """The command line's sweep overrides (``key=a,b``, ``key=interval(1,50)``, ...)."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    parser = OverridesParser.create()
    out = []
    for arg in sys.argv[1:]:
        if arg.startswith("-") or "=" not in arg:
            continue
        try:
            (o,) = parser.parse_overrides([arg])
        except Exception:  # not an override of this command (an embedding program's argv)
            continue
        if o.is_sweep_override() and not o.is_hydra_override():
            out.append(arg)
    return out


def version_text() -> str:
    """``aofstsm --version``: aofstsm's version, with Hydra's (also ``--hydra-version``)."""
    from importlib.metadata import version

    import aofstsm

    return f"aofstsm {aofstsm.__version__} (Hydra {version('hydra-core')})"


def _refuse_empty_plant_file() -> None:
    """An empty ``plant=NAME`` file would compose to the schema's defaults (the paper's arm)
    without a word: refuse it, naming the file."""
    from hydra._internal.config_repository import ConfigRepository
    from hydra._internal.config_search_path_impl import ConfigSearchPathImpl
    from hydra.core.hydra_config import HydraConfig

    runtime = HydraConfig.get().runtime
    choice = runtime.choices.get("plant")
    if not choice:
        return
    # The job's own search path (hydra.searchpath included), as Hydra composed it.
    path = ConfigSearchPathImpl()
    for source in runtime.config_sources:
        path.append(source.provider, f"{source.schema}://{source.path}")
    loaded = ConfigRepository(path).load_config(f"plant/{choice}")
    if loaded is None:
        return
    body = {k: v for k, v in OmegaConf.to_container(loaded.config).items() if k != "defaults"}
    if not body:
        where = f"{loaded.path}/plant/{choice}.yaml"
        raise ConfigError("plant", choice, f"a plant file that defines the arm; {where} is empty")


def _resume_command(root) -> str:
    """This command again with ``resume=true``, into the same directory (a single run's
    default directory is a new timestamped one)."""
    import shlex

    args = [a for a in sys.argv[1:] if not a.startswith("resume=")]
    key = "hydra.sweep.dir" if {"-m", "--multirun"} & set(args) else "hydra.run.dir"
    if not any(a.startswith(key + "=") for a in args):
        args.append(f"{key}={root}")
    return shlex.join(["aofstsm", *args, "resume=true"])


def _say(err: BaseException) -> str:
    """One line for an error at the boundary (Hydra composition, YAML, a config file)."""
    import yaml

    from aofstsm.config.tree import yaml_problem

    if isinstance(err, yaml.YAMLError):
        mark = getattr(err, "problem_mark", None)
        name = getattr(mark, "name", None) or "a config file"
        return f"config file {name}: {yaml_problem(err)}"
    text = " ".join(line.strip() for line in str(err).splitlines() if line.strip())
    return text or type(err).__name__


def main():
    """Console-script entry point.

    No ``logging.basicConfig`` here: Hydra configures logging (its job logging writes each
    job's ``.log``); a handler installed before it would print every line twice. Errors while
    composing (a YAML syntax error in a config file, an unknown key, a missing file) come here
    and are said in one line, exit status 1 (2 for an invalid value); ``HYDRA_FULL_ERROR=1``
    shows Hydra's traceback instead.
    """
    if "--version" in sys.argv[1:]:
        print(version_text())
        return
    if "--hydra-version" in sys.argv[1:]:
        sys.argv = [a if a != "--hydra-version" else "--version" for a in sys.argv]
    import yaml
    from hydra.errors import HydraException
    from omegaconf.errors import OmegaConfBaseException

    full = os.environ.get("HYDRA_FULL_ERROR") == "1"
    os.environ["HYDRA_FULL_ERROR"] = "1"  # Hydra re-raises, and this says it in one line
    from aofstsm.engine import stop

    try:
        _hydra_main()
        end = stop.stop_end()
        if end is not None and stop.requested() is not None:  # after a sweep's last launch
            end(stop.requested())  # the kept-rows line and the resume command; exits
    except ConfigError as err:
        if full:
            raise
        print(f"aofstsm: invalid config: {err}", file=sys.stderr)
        sys.exit(2)
    except (yaml.YAMLError, HydraException, OmegaConfBaseException) as err:
        if full:
            raise
        print(f"aofstsm: {_say(err)}", file=sys.stderr)
        print("(HYDRA_FULL_ERROR=1 shows the traceback)", file=sys.stderr)
        sys.exit(1)
    except (
        KeyboardInterrupt
    ) as err:  # a single run or a basic-launcher job stopped (aofstsm.engine.stop)
        import signal

        from aofstsm.engine.stop import EXIT_STATUS, stop_end

        signum = getattr(err, "signum", signal.SIGINT)
        end = stop_end()
        if end is not None and not hasattr(err, "root"):  # between a sweep's launches
            end(signum)  # the kept-rows line and the resume command; exits
        where = (
            f"; the run is recorded as interrupted in {err.root}; resume with: "
            f"{_resume_command(err.root)}"
            if hasattr(err, "root")
            else ""
        )
        print(f"aofstsm: stopped by {signal.Signals(signum).name}{where}", file=sys.stderr)
        sys.exit(EXIT_STATUS.get(signum, 130))
    finally:
        stop.release()


if __name__ == "__main__":
    main()
