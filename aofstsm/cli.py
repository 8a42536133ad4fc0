"""The ``aofstsm`` command: a Hydra app over ``conf/`` (``python -m aofstsm`` is the same).

The work function :func:`run_job` is separate from the thin ``@hydra.main`` so tests call it
directly. A bad value exits with status 2 and a message naming the key before anything compiles.
"""

from __future__ import annotations

import logging
import sys
import time
from pathlib import Path

import hydra
from omegaconf import DictConfig, OmegaConf

from aofstsm import metrics as met
from aofstsm.config import ConfigError, RunConfig, from_dict, validate

log = logging.getLogger("aofstsm")

CONF_DIR = str(Path(__file__).resolve().parent.parent / "conf")


def to_run_config(cfg: DictConfig) -> RunConfig:
    """Hydra's composed config → validated :class:`RunConfig` (raises :class:`ConfigError`)."""
    data = {}
    for key in cfg:
        if key in ("hydra", "study"):  # Hydra's own node; a study's settings (aofstsm.study)
            continue
        node = cfg[key]
        is_node = OmegaConf.is_config(node)
        data[key] = OmegaConf.to_container(node, resolve=True) if is_node else node
    return validate(from_dict(data))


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


def run_job(config: RunConfig, out=print):
    """Simulate one run and print its status and metrics; returns the result."""
    from aofstsm.engine import ensure_compiled, simulate

    info = ensure_compiled()
    out(f"kernel ready in {info.seconds:.2f} s ({'cache' if info.from_cache else 'compiled'})")
    start = time.perf_counter()
    result = simulate(config)
    wall = time.perf_counter() - start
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

    info = ensure_compiled()
    out(f"kernel ready in {info.seconds:.2f} s ({'cache' if info.from_cache else 'compiled'})")
    start = time.perf_counter()
    outcome = run_study(name, overrides, output_dir, log=out)
    table = outcome.table
    out(
        f"study {name}: {len(table)} runs, {int((table['status'] != 'ok').sum())} diverged, "
        f"{time.perf_counter() - start:.1f} s"
    )
    report = Path(output_dir) / "REPORT.md"
    if report.exists():
        out(f"report: {report}")
    return outcome


@hydra.main(version_base=None, config_path=CONF_DIR, config_name="config")
def _hydra_main(cfg: DictConfig):
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    hydra_cfg = HydraConfig.get()
    try:
        config = to_run_config(cfg)
    except ConfigError as err:
        print(f"aofstsm: invalid config: {err}", file=sys.stderr)
        sys.exit(2)
    output_dir = hydra_cfg.runtime.output_dir
    # A study preset in a single run runs the whole study; inside --multirun each job is one run.
    if cfg.get("study") is not None and hydra_cfg.mode != RunMode.MULTIRUN:
        name = cfg.study.name
        overrides = [o for o in hydra_cfg.overrides.task if not o.startswith("experiment=")]
        run_study_job(name, overrides, output_dir)
    else:
        run_job(config)
    print(f"outputs: {output_dir}")


def main():
    """Console-script entry point."""
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    _hydra_main()


if __name__ == "__main__":
    main()
