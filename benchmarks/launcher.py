"""Launcher overhead: a 1,000-job ``--multirun`` through the batch launcher against the kernel
running the same 1,000 runs directly, and the first 50 jobs under Hydra's basic launcher.

    NUMBA_CACHE_DIR=$(mktemp -d) python benchmarks/launcher.py

All in one process tree, one after another, on the same machine:

1. *kernel*: the 1,000 configs packed and run as one kernel call in this process
   (``aofstsm.engine.run.kernel_args`` + ``call_kernel``; compilation is done before timing).
2. *start-up*: a 1-job multirun of one step (T = dt), end to end (Python, imports, Hydra, loading
   the cached kernel, writing Parquet): the launcher's fixed cost.
3. *batch*: ``aofstsm --multirun controller.beta=<20 values> controller.nu=<50 values>
   T=10 output=summary``, end to end (a subprocess, wall clock).
4. *basic*: the first 50 of those jobs with ``hydra/launcher=basic``, end to end.

``--write-path N`` measures instead the basic launcher's write path alone: N one-job writes
(:func:`aofstsm.results.store.write_job`, as the task function makes under the basic launcher)
into a new directory, with the process's index of the directory kept between jobs (each part
read once) and, in the same run, with a new index at every job (the former path: every job
read every part written before it, O(N^2) reads over a sweep):

    python benchmarks/launcher.py --write-path 200

Goal: batch <= 1.5 x kernel + start-up. Results are checked: the batch sweep's
summary rows must equal the direct kernel's metrics. Not a test: no timing is asserted.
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

import numpy as np


def cli(*args) -> tuple[float, subprocess.CompletedProcess]:
    start = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-m", "aofstsm", *args], capture_output=True, text=True, env=os.environ
    )
    wall = time.perf_counter() - start
    if proc.returncode != 0:
        raise RuntimeError(proc.stdout + proc.stderr)
    return wall, proc


def write_path(n: int) -> dict:
    """Seconds and Parquet reads of ``n`` one-job writes, index kept against rebuilt per job.

    Each job writes a refused job's row (no run), so only the write path is timed.
    """
    from aofstsm.results import store

    read = store.pq.read_table
    reads = []

    def counting(path, *args, **kwargs):
        reads.append(path)
        return read(path, *args, **kwargs)

    store.pq.read_table = counting
    out = {}
    try:
        for name, kept in (("rebuilt", False), ("kept", True)):
            root = Path(tempfile.mkdtemp(prefix=f"aofstsm-write-path-{name}-"))
            reads.clear()
            start = time.perf_counter()
            for k in range(n):
                if not kept:  # the former path: a new index of the directory at each job
                    store._process_index.clear()
                store.write_job(root, k, f"job-{k}", [f"x={k}"], error="refused")
            out[name] = {"seconds": time.perf_counter() - start, "part_reads": len(reads)}
    finally:
        store.pq.read_table = read
    print(f"| {n} one-job writes | index rebuilt per job (before) | index kept (now) |")
    print("|---|---|---|")
    print(f"| seconds | {out['rebuilt']['seconds']:.2f} | {out['kept']['seconds']:.2f} |")
    print(f"| Parquet reads | {out['rebuilt']['part_reads']} | {out['kept']['part_reads']} |")
    return out


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description="batch launcher vs kernel vs basic launcher")
    parser.add_argument("--betas", type=int, default=20)
    parser.add_argument("--nus", type=int, default=50)
    parser.add_argument("--T", type=float, default=10.0)
    parser.add_argument("--basic", type=int, default=50, help="jobs under the basic launcher")
    parser.add_argument("--json", default=None, help="also write the numbers here")
    parser.add_argument(
        "--write-path", type=int, default=None, metavar="N",
        help="only time N one-job writes of the basic launcher, index kept vs rebuilt per job",
    )  # fmt: skip
    args = parser.parse_args(argv)
    if args.write_path is not None:
        out = write_path(args.write_path)
        if args.json:
            Path(args.json).write_text(json.dumps(out, indent=2) + "\n")
        return out

    import numba

    import aofstsm
    from aofstsm.engine.run import call_kernel, ensure_compiled, kernel_args
    from aofstsm.results.read import load

    betas = np.round(np.linspace(0.05, 0.99, args.betas), 6)
    nus = np.round(np.linspace(0.5, 0.98, args.nus), 6)
    n_jobs = len(betas) * len(nus)
    base = aofstsm.RunConfig().replace(T=args.T, **{"output.timeseries": False})
    # Hydra's basic sweeper orders the product with the first key outermost.
    configs = [
        base.replace(**{"controller.beta": float(b), "controller.nu": float(n)})
        for b in betas
        for n in nus
    ]

    info = ensure_compiled()
    print(f"kernel ready in {info.seconds:.2f} s ({'cache' if info.from_cache else 'compiled'})")
    start = time.perf_counter()
    metrics, status, _, _ = call_kernel(kernel_args(configs))
    kernel = time.perf_counter() - start
    print(f"kernel, {n_jobs} runs in one call: {kernel:.2f} s")

    work = Path(tempfile.mkdtemp(prefix="aofstsm-launcher-bench-"))
    common = [f"T={args.T:g}", "output=summary"]
    quiet = "hydra.launcher.progress=off"
    startup, _ = cli(
        "--multirun",
        "T=0.001",
        "metrics.transient=0",
        "output=summary",
        quiet,
        f"hydra.sweep.dir={work / 's'}",
    )
    print(f"start-up (1-job multirun of one step): {startup:.2f} s")

    beta_arg = "controller.beta=" + ",".join(f"{b:g}" for b in betas)
    nu_arg = "controller.nu=" + ",".join(f"{n:g}" for n in nus)
    batch, proc = cli(
        "--multirun", beta_arg, nu_arg, *common, quiet, f"hydra.sweep.dir={work / 'b'}"
    )
    print(f"batch launcher, {n_jobs} jobs: {batch:.2f} s  ({proc.stdout.strip().splitlines()[-1]})")

    df = load(work / "b").sort_values("job")
    direct = aofstsm.metrics.overall(metrics)
    rmse = direct[:, aofstsm.METRIC_NAMES.index("rmse")]
    same = np.array_equal(df["rmse"].to_numpy(), rmse, equal_nan=True) and len(df) == n_jobs
    print(f"batch rows equal the direct kernel's metrics: {same}")

    n_basic = min(args.basic, len(nus))
    basic_nus = "controller.nu=" + ",".join(f"{n:g}" for n in nus[:n_basic])
    basic, _ = cli(
        "--multirun",
        f"controller.beta={betas[0]:g}",
        basic_nus,
        *common,
        "hydra/launcher=basic",
        f"hydra.sweep.dir={work / 'basic'}",
    )
    print(f"basic launcher, first {n_basic} jobs: {basic:.2f} s")

    out = {
        "machine": f"{platform.machine()}, {os.cpu_count()} CPUs, numba threads "
        f"{numba.get_num_threads()}, Python {platform.python_version()}",
        "jobs": n_jobs,
        "T": args.T,
        "kernel_s": kernel,
        "startup_s": startup,
        "batch_s": batch,
        "batch_over_kernel": batch / kernel,
        "batch_minus_startup_over_kernel": (batch - startup) / kernel,
        "basic_jobs": n_basic,
        "basic_s": basic,
        "per_job_batch_s": batch / n_jobs,
        "per_job_basic_s": basic / n_basic,
        "speedup_per_job": (basic / n_basic) / (batch / n_jobs),
        "speedup_per_job_net": ((basic - startup) / n_basic) / ((batch - startup) / n_jobs),
        "rows_match_kernel": bool(same),
        "diverged": int(np.sum(status != 0)),
    }
    print()
    print("| measure | value |")
    print("|---|---|")
    print(f"| kernel, {n_jobs} runs in one call | {kernel:.1f} s |")
    print(f"| batch launcher, {n_jobs} jobs, end to end | {batch:.1f} s |")
    print(f"| fixed start-up (1-job multirun) | {startup:.1f} s |")
    print(f"| batch / kernel | {out['batch_over_kernel']:.2f} |")
    print(f"| (batch - start-up) / kernel | {out['batch_minus_startup_over_kernel']:.2f} |")
    print(f"| basic launcher, {n_basic} jobs | {basic:.1f} s |")
    print(f"| per job: basic / batch | {out['speedup_per_job']:.0f}x |")
    print(f"| per job, start-up taken off both | {out['speedup_per_job_net']:.0f}x |")
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=2) + "\n")
    return out


if __name__ == "__main__":
    main()
