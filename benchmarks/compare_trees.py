"""Steps/s of two checkouts, interleaved: the ratio of each ``families_speed.py`` variant.

    git archive eef1eaf | tar -x -C /tmp/before      # any earlier commit
    python benchmarks/compare_trees.py /tmp/before . --rounds 6 --repeats 3

Each round runs ``benchmarks/families_speed.py`` of the first tree, then of the second, in fresh
processes (each tree imports its own ``aofstsm`` and keeps its own Numba cache folder), so that a
drift in the machine's load falls on both sides alike. Per variant the best rate over the rounds
is kept; the ratio second / first is printed for the variants both trees time. Compilation is
not timed (``families_speed.py`` calls each kernel once before timing).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path


def run_tree(tree: Path, repeats: int, cache: str) -> dict:
    """One ``families_speed.py`` run of ``tree``: variant → steps/s."""
    env = dict(os.environ, PYTHONPATH=str(tree), NUMBA_CACHE_DIR=cache)
    out = subprocess.run(
        [sys.executable, "benchmarks/families_speed.py", str(repeats)],
        cwd=tree,
        env=env,
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    return json.loads(out.strip().splitlines()[-1])


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("before", type=Path)
    parser.add_argument("after", type=Path)
    parser.add_argument("--rounds", type=int, default=6)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)
    trees = (args.before.resolve(), args.after.resolve())
    best: list[dict] = [{}, {}]
    with tempfile.TemporaryDirectory() as first, tempfile.TemporaryDirectory() as second:
        caches = (first, second)
        for _ in range(args.rounds):
            for side in (0, 1):
                for name, rate in run_tree(trees[side], args.repeats, caches[side]).items():
                    best[side][name] = max(best[side].get(name, 0.0), rate)
    rows = {}
    for name in best[1]:
        if name in best[0]:
            rows[name] = {
                "before": best[0][name],
                "after": best[1][name],
                "ratio": best[1][name] / best[0][name],
            }
    for name, row in rows.items():
        before, after, ratio = row["before"], row["after"], row["ratio"]
        print(f"{name:28s} {before:12.4g} {after:12.4g}  after/before {ratio:.4f}")
    only = sorted(set(best[1]) - set(best[0]))
    for name in only:
        print(f"{name:28s} {'-':>12s} {best[1][name]:12.4g}  (only in the second tree)")
    return rows


if __name__ == "__main__":
    main()
