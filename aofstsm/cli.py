"""The ``aofstsm`` command: a Hydra app over ``conf/`` (``python -m aofstsm`` is the same).

The work function :func:`run_job` is separate from the thin ``@hydra.main`` so tests call it
directly. Every key is typed by the structured schema :mod:`aofstsm.schema` (an unknown key or a
wrong type fails while Hydra composes, exit status 1, key named); ranges and options (SPEC §7)
are checked right after composition (exit status 2, key named), before anything compiles.

A single run writes ``summary/`` and ``timeseries/`` Parquet (:mod:`aofstsm.dataset`) in its run
directory. Under ``--multirun`` the default launcher is the batch launcher
(``hydra_plugins/aofstsm_batch``), which never calls this task function; with
``hydra/launcher=basic`` (or another stock launcher) each job comes here and writes its rows
into the sweep directory's dataset, so both launchers leave the same layout.
"""

from __future__ import annotations

import logging
import sys
import time
from pathlib import Path

import hydra
from omegaconf import DictConfig, OmegaConf

from aofstsm import metrics as met
from aofstsm import schema
from aofstsm.config import ConfigError, RunConfig, from_dict, validate

log = logging.getLogger("aofstsm")

CONF_DIR = str(Path(__file__).resolve().parent.parent / "conf")

schema.register()


def split_app_config(data: dict) -> tuple[RunConfig, dict]:
    """A composed plain config → (validated :class:`RunConfig`, app keys such as ``resume``)."""
    data = dict(data)
    data.pop("hydra", None)
    app = {key: data.pop(key, default) for key, (_, default) in schema.APP_KEYS.items()}
    return validate(from_dict(data)), app


def to_run_config(cfg: DictConfig) -> RunConfig:
    """Hydra's composed config → validated :class:`RunConfig` (raises :class:`ConfigError`)."""
    return split_app_config(OmegaConf.to_container(cfg, resolve=True))[0]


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
):
    """Simulate one run and print its status and metrics; returns the result.

    With ``root``, the run's summary row and time series are written to ``root/summary/`` and
    ``root/timeseries/`` (:mod:`aofstsm.dataset`); with ``resume`` a run whose row is already
    there is not simulated again (returns None).
    """
    from aofstsm import dataset
    from aofstsm.engine import ensure_compiled, simulate

    rid = dataset.run_id(config)
    if root is not None and resume and rid in dataset.written_run_ids(root):
        out(f"run {rid} is already in {root}/summary (resume): not simulated again")
        return None
    info = ensure_compiled(config)
    out(f"kernel ready in {info.seconds:.2f} s ({'cache' if info.from_cache else 'compiled'})")
    start = time.perf_counter()
    result = simulate(config)
    wall = time.perf_counter() - start
    if root is not None:
        writer = dataset.DatasetWriter(root, metadata)
        writer.add(dataset.Record(job, rid, list(overrides), config, result, None, time.time()))
        writer.close()
    c = config
    out(
        f"{c.controller.kind} {c.observer.feedback}-feedback beta={c.controller.beta} "
        f"nu={c.controller.nu} memory={c.memory.kind} noise.power={c.noise.power} "
        f"T={c.T} s: {result.status} (t_stop={result.t_stop:g} s, {wall:.3f} s wall)"
    )
    out(format_metrics(result))
    return result


def run_study_job(name: str, overrides, output_dir, out=print):
    """Run a ``conf/experiment/`` study (``aofstsm experiment=NAME``) into ``output_dir``."""
    from aofstsm.engine import ensure_compiled
    from aofstsm.study import run_study

    start = time.perf_counter()
    # Every run is validated (simulate_batch) before the kernel is compiled or a file written.
    outcome = run_study(name, overrides, output_dir, log=out)
    info = ensure_compiled()
    out(f"kernel ready in {info.seconds:.2f} s ({'cache' if info.from_cache else 'compiled'})")
    table = outcome.table
    out(
        f"study {name}: {len(table)} runs, {int((table['status'] != 'ok').sum())} diverged, "
        f"{time.perf_counter() - start:.1f} s"
    )
    report = Path(output_dir) / "REPORT.md"
    if report.exists():
        out(f"report: {report}")
    return outcome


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
    return multirun, Path(str(root)).absolute(), job, overrides


@hydra.main(version_base=None, config_path=CONF_DIR, config_name="config")
def _hydra_main(cfg: DictConfig):
    import json

    from aofstsm import dataset

    multirun, root, job, overrides = _job_context()
    data = OmegaConf.to_container(cfg, resolve=True)
    try:
        config, app = split_app_config(data)
    except ConfigError as err:
        if not multirun:
            print(f"aofstsm: invalid config: {err}", file=sys.stderr)
            sys.exit(2)
        # One job of a sweep (basic launcher): record it as invalid and fail only this job.
        writer = dataset.DatasetWriter(root)
        writer.add(
            dataset.Record(job, dataset.invalid_run_id(overrides), overrides, error=str(err))
        )
        writer.close()
        raise
    if app["study"] is not None and not multirun:
        # A study preset as a single run runs the whole study (aofstsm.study) into the run
        # directory; inside --multirun each job is one run of its grid.
        study_overrides = [o for o in overrides if not o.startswith("experiment=")]
        run_study_job(app["study"]["name"], study_overrides, root)
        print(f"outputs: {root}")
        return None
    metadata = {
        "aofstsm.config": OmegaConf.to_yaml(cfg),
        "aofstsm.sweep": json.dumps(
            {"overrides": overrides, "launcher": "task function", "multirun": multirun}
        ),
    }
    result = run_job(
        config, root=root, job=job, overrides=overrides, resume=app["resume"], metadata=metadata
    )
    print(f"results: {root} (summary/, timeseries/)")
    if result is None:
        return None
    row = {"run_id": dataset.run_id(config), "status": result.status, "t_stop": result.t_stop}
    row.update(result.overall)
    return row


def main():
    """Console-script entry point."""
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    _hydra_main()


if __name__ == "__main__":
    main()
