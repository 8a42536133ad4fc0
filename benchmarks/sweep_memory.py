"""Peak memory of a sweep against its number of jobs: the grid streams through the batch
launcher in batches (``hydra.sweeper.max_batch_size``, default 5,000), so peak RSS stays flat.

    python benchmarks/sweep_memory.py                  # 10^4 and 10^5 jobs
    python benchmarks/sweep_memory.py --jobs 10000 100000 1000000

Each size is one ``aofstsm --multirun controller.beta=<100 values> seed=range(0,N/100)
T=0.002 output=summary hydra.launcher.progress=off`` subprocess (two steps per run: what is
measured is the launcher, composition and the dataset writer, not the kernel), in a temporary
sweep directory; its peak resident set size comes from ``wait4`` (``ru_maxrss``). Rows are
checked: one per job, job numbers 0 … N−1. Not a test: nothing is asserted about memory.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def sweep(n_jobs: int, root: Path) -> dict:
    betas = 100
    seeds = n_jobs // betas
    values = ",".join(f"{0.01 + 0.0098 * i:.4f}" for i in range(betas))
    args = [
        sys.executable,
        "-m",
        "aofstsm",
        "--multirun",
        f"controller.beta={values}",
        f"seed=range(0,{seeds})",
        "T=0.002",
        "output=summary",
        "hydra.launcher.progress=off",
        f"hydra.sweep.dir={root}",
    ]
    start = time.perf_counter()
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - start
    out, err = proc.stdout.read(), proc.stderr.read()
    if os.waitstatus_to_exitcode(status) != 0:
        raise RuntimeError(out + err)
    import pyarrow.dataset as ds

    jobs = ds.dataset(root / "summary", format="parquet").to_table(columns=["job"])
    numbers = sorted(jobs.column("job").to_pylist())
    assert numbers == list(range(betas * seeds)), "one row per job, numbered 0 … N−1"
    line = [x for x in out.splitlines() if x.startswith("aofstsm: ")][-1]
    return {
        "jobs": betas * seeds,
        "peak_rss_mib": usage.ru_maxrss / 1024,
        "wall_s": wall,
        "line": line,
    }


def main(argv=None) -> list[dict]:
    parser = argparse.ArgumentParser(description="peak RSS of a sweep vs its number of jobs")
    parser.add_argument("--jobs", type=int, nargs="+", default=[10_000, 100_000])
    parser.add_argument("--json", default=None, help="also write the numbers here")
    args = parser.parse_args(argv)
    rows = []
    for n in args.jobs:
        with tempfile.TemporaryDirectory() as tmp:
            row = sweep(n, Path(tmp) / "sweep")
        rows.append(row)
        print(
            f"{row['jobs']:>9,} jobs: peak RSS {row['peak_rss_mib']:7.1f} MiB, "
            f"{row['wall_s']:6.1f} s   ({row['line']})",
            flush=True,
        )
    print(
        f"machine: {platform.machine()}, {os.cpu_count()} CPUs, Python {platform.python_version()}"
    )
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2))
    return rows


if __name__ == "__main__":
    main()
