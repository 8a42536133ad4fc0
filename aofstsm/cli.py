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
        data[key] = OmegaConf.to_container(node, resolve=True) if OmegaConf.is_config(node) else node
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


@hydra.main(version_base=None, config_path=CONF_DIR, config_name="config")
def _hydra_main(cfg: DictConfig):
    try:
        config = to_run_config(cfg)
    except ConfigError as err:
        print(f"aofstsm: invalid config: {err}", file=sys.stderr)
        sys.exit(2)
    run_job(config)
    try:
        from hydra.core.hydra_config import HydraConfig

        print(f"outputs: {HydraConfig.get().runtime.output_dir}")
    except ValueError:
        pass


def main():
    """Console-script entry point."""
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    _hydra_main()


if __name__ == "__main__":
    main()
