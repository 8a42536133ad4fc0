"""Cold start per kernel specialisation: variant → compile s → steps/s.

Each variant runs in a fresh process with a fresh, empty ``NUMBA_CACHE_DIR`` (and a fresh
kernel-source directory), so its compile time is what a new install pays for that choice of
members. In that process: the time to import ``aofstsm``, the time to the first result of a
T = 1e-3 s run (compile + run), then single-thread steps/s on a T = ``--T`` run (best of
``--repeats`` kernel calls, compile excluded). ``cli_T1`` is the wall time of ``aofstsm T=1``
from process start to exit, with an empty cache; ``paper`` (``--paper``) the main job's.

    python -m benchmarks.coldstart                 # prints the table (markdown)
    python -m benchmarks.coldstart --json out.json # also writes the rows

Two checkouts, interleaved (``--trees BEFORE AFTER``): each round runs the CLI rows (``aofstsm
T=1`` unless ``--no-cli``, the main job with ``--paper``) of the first tree, then of the second,
each tree importing its own ``aofstsm``, so that a drift in the machine's speed falls on both
sides alike; it prints each run's wall and CPU seconds and, per command, the median over the
rounds::

    git archive b53e1ee | tar -x -C /tmp/before      # any earlier commit
    python -m benchmarks.coldstart --trees /tmp/before . --rounds 3 --no-cli --paper
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(os.environ.get("AOFSTSM_ROOT", Path(__file__).resolve().parents[1]))

#: name → dotted-path changes of RunConfig (plant presets by file name under conf/plant).
VARIANTS = {
    "sf_soe (default)": {},
    "of_noise_soe": {"observer.feedback": "output", "noise.power": 4e-8},
    "sf_full": {"memory.kind": "full"},
    "sf_window": {"memory.kind": "window"},
    "fonftsm_sf_soe": {"controller.kind": "fonftsm"},
    "planar3_sf_soe": {
        "plant": "planar3",
        "trajectory.kind": "sines",
        "trajectory.offset": [0.3, -0.4, 0.2],
        "controller.N": [1.99, 0.398, 0.035],
    },
}

_CHILD = r"""
import json, sys, time
t0 = time.perf_counter()
import numpy as np
import aofstsm
from aofstsm import RunConfig, OutputConfig
from aofstsm.config.tree import load_arm
from aofstsm.engine.run import call_kernel, kernel_args
t_import = time.perf_counter() - t0
changes = json.loads(sys.argv[1]); T = float(sys.argv[2]); repeats = int(sys.argv[3])
plant = changes.pop("plant", None)
base = RunConfig(plant=load_arm(f"{sys.argv[4]}/{plant}.yaml")) if plant else RunConfig()
base = base.replace(**{k: tuple(v) if isinstance(v, list) else v for k, v in changes.items()})
t1 = time.perf_counter()
r = aofstsm.simulate(base.replace(T=1e-3))
first = time.perf_counter() - t1
args = kernel_args([base.replace(T=T, output=OutputConfig(timeseries=False))])
import numba
numba.set_num_threads(1)
call_kernel(args)
best = float("inf")
for _ in range(repeats):
    s = time.perf_counter(); call_kernel(args); best = min(best, time.perf_counter() - s)
print(json.dumps(dict(import_s=t_import, first_result_s=first, steps_per_s=args.n_steps / best)))
"""


#: ``--cache DIR``: use (and keep) this cache instead of a fresh one (steps/s without compiling).
CACHE: str | None = None


def _env(tmp: str) -> dict:
    root = CACHE or tmp
    return dict(
        os.environ,
        NUMBA_CACHE_DIR=os.path.join(root, "numba"),
        AOFSTSM_KERNEL_DIR=os.path.join(root, "kernels"),
        MPLBACKEND="Agg",
    )


def run_variant(changes: dict, T: float, repeats: int) -> dict:
    with tempfile.TemporaryDirectory(prefix="aofstsm-cold-") as tmp:
        out = subprocess.run(
            [
                sys.executable,
                "-c",
                _CHILD,
                json.dumps(changes),
                str(T),
                str(repeats),
                str(ROOT / "conf" / "plant"),
            ],
            env=_env(tmp),
            check=True,
            capture_output=True,
            text=True,
            cwd=ROOT,
        )
    return json.loads(out.stdout.strip().splitlines()[-1])


def run_cli(args: list[str], tree: Path | None = None) -> float:
    """Wall seconds of ``aofstsm ARGS`` from process start to exit, with an empty cache (of
    checkout ``tree``, imported from there, when given)."""
    return _timed_cli(args, tree)[0]


def _timed_cli(args: list[str], tree: Path | None = None) -> tuple[float, float]:
    """(wall s, CPU s of the process and its children) of one cold ``aofstsm ARGS``."""
    with tempfile.TemporaryDirectory(prefix="aofstsm-cold-") as tmp:
        env = _env(tmp)
        if tree is not None:
            env["PYTHONPATH"] = str(tree)
        before = os.times()
        start = time.perf_counter()
        subprocess.run(
            [sys.executable, "-m", "aofstsm", *args, f"hydra.run.dir={tmp}/run"],
            env=env,
            check=True,
            capture_output=True,
            text=True,
            cwd=tree or ROOT,
        )
        wall = time.perf_counter() - start
        after = os.times()
        cpu = (after.children_user - before.children_user) + (
            after.children_system - before.children_system
        )
        return wall, cpu


def compare_trees(trees: list[Path], commands: list[list[str]], rounds: int) -> dict:
    """Cold CLI runs of two checkouts, interleaved round by round; per tree and command, the
    (wall, CPU) seconds of every round."""
    import statistics

    out: dict = {str(t): {" ".join(c): [] for c in commands} for t in trees}
    for r in range(rounds):
        for command in commands:
            for tree in trees:
                wall, cpu = _timed_cli(command, tree.resolve())
                out[str(tree)][" ".join(command)].append((wall, cpu))
                print(
                    f"round {r + 1}: {tree}: aofstsm {' '.join(command)}: {wall:.1f} s wall, "
                    f"{cpu:.1f} s CPU",
                    flush=True,
                )
    for command in commands:
        key = " ".join(command)
        medians = [statistics.median(w for w, _ in out[str(t)][key]) for t in trees]
        print(
            f"aofstsm {key}: median wall {medians[0]:.1f} s ({trees[0]}) -> {medians[1]:.1f} s "
            f"({trees[1]}) over {rounds} rounds"
        )
    return out


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--T", type=float, default=2.0, help="horizon of the steps/s run")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--variants", nargs="*", default=list(VARIANTS))
    parser.add_argument("--no-cli", action="store_true", help="skip aofstsm T=1")
    parser.add_argument("--paper", action="store_true", help="also time aofstsm experiment=paper")
    parser.add_argument("--json", type=Path)
    parser.add_argument("--cache", help="a cache folder to reuse (default: a fresh one each)")
    parser.add_argument(
        "--trees", nargs=2, type=Path, help="two checkouts: their CLI rows, interleaved"
    )
    parser.add_argument("--rounds", type=int, default=3, help="rounds of --trees")
    a = parser.parse_args(argv)
    global CACHE
    CACHE = a.cache
    if a.trees:
        commands = ([] if a.no_cli else [["T=1"]]) + ([["experiment=paper"]] if a.paper else [])
        if not commands:
            parser.error("--trees times the CLI rows: drop --no-cli or add --paper")
        out = compare_trees(a.trees, commands, a.rounds)
        if a.json:
            tmp = a.json.with_suffix(".tmp")
            tmp.write_text(json.dumps(out, indent=1))
            tmp.replace(a.json)
        return
    rows = []
    for name in a.variants:
        row = dict(variant=name, **run_variant(dict(VARIANTS[name]), a.T, a.repeats))
        rows.append(row)
        print(json.dumps(row), flush=True)
    if not a.no_cli:
        rows.append(dict(variant="cli: aofstsm T=1", wall_s=run_cli(["T=1"])))
        print(json.dumps(rows[-1]), flush=True)
    if a.paper:
        rows.append(
            dict(variant="cli: aofstsm experiment=paper", wall_s=run_cli(["experiment=paper"]))
        )
        print(json.dumps(rows[-1]), flush=True)
    print("\n| variant | import s | first result s (compile) | steps/s (1 thread) | wall s |")
    print("|---|---|---|---|---|")
    for r in rows:
        cells = [r.get(k) for k in ("import_s", "first_result_s", "steps_per_s", "wall_s")]
        text = ["" if v is None else (f"{v:.3g}" if v >= 1e4 else f"{v:.2f}") for v in cells]
        print(f"| {r['variant']} | " + " | ".join(text) + " |")
    if a.json:
        tmp = a.json.with_suffix(".tmp")
        tmp.write_text(json.dumps(rows, indent=1))
        tmp.replace(a.json)


if __name__ == "__main__":
    main()
