"""Trials per second of a TPE study: Hydra's Optuna sweeper through the batch launcher, the same
study through Hydra's basic launcher, and ``aofstsm.tune``; the sampler's own time apart.

    NUMBA_CACHE_DIR=<warm cache> python benchmarks/tuning.py [--trials 1000] [--basic 40]
    NUMBA_CACHE_DIR=<warm cache> python benchmarks/tuning.py --sessions-only --sessions 5 \
        --trials 128 --batch 32

One after another, on the same machine, all with T = 10 s, the 2-DOF arm, SF AOFSTSM,
``memory=soe`` (the fastest memory), time series off, 7 gains searched (N, k1, k2, k̄1, k̄2, β, ν):

1. *start-up*: a 1-job multirun of one step, end to end (the CLI's fixed cost);
2. *batch*: ``aofstsm -m hydra/sweeper=optuna hydra.sweeper.n_trials=<trials>
   hydra.sweeper.n_jobs=<batch>`` (batch launcher: one kernel call per batch), end to end;
3. *basic*: the same study, ``hydra/launcher=basic``, ``<basic>`` trials, end to end;
4. *tune*: ``aofstsm.tune(..., n_trials=<trials>, batch_size=<batch>)`` in this process, split
   into sampler (ask, suggest, tell) and kernel time (``import optuna`` timed apart, before);
5. *sampler alone*: the same TPE ask/tell loop with a free objective (no simulation) — what
   the sampler costs by itself at this trial count — with
   ``aofstsm.tuning.samplers.BatchTPESampler``
   (used by all three forms above: Optuna's TPE, fitted once per batch, the same samples) and
   with Optuna's own ``TPESampler``.

6. *sessions* (``--sessions S``, S > 0; ``--sessions-only`` skips 1–5): S sampler seeds of the
   same study, ``<trials>`` each in batches of ``<batch>``, every seed's batch in one kernel
   call (``aofstsm.tuning.search.run_sessions``, as the tuned comparison runs them) against one
   call per seed and batch (``TuningSession.run``); the same trials either way.

Ratios are of trials/s measured in this one run. Not a test: no timing is asserted.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SPACE = {
    "controller.N": "tag(log, interval(0.05, 20.0))",
    "controller.k1": "tag(log, interval(1.0, 200.0))",
    "controller.k2": "tag(log, interval(0.5, 100.0))",
    "controller.k1_bar": "tag(log, interval(0.01, 10.0))",
    "controller.k2_bar": "tag(log, interval(1.0, 200.0))",
    "controller.beta": "interval(0.05, 0.99)",
    "controller.nu": "interval(0.5, 0.95)",
}
TUNE_SPACE = {
    "controller.N": (0.05, 20.0, "log"),
    "controller.k1": (1.0, 200.0, "log"),
    "controller.k2": (0.5, 100.0, "log"),
    "controller.k1_bar": (0.01, 10.0, "log"),
    "controller.k2_bar": (1.0, 200.0, "log"),
    "controller.beta": (0.05, 0.99),
    "controller.nu": (0.5, 0.95),
}


def cli(*args) -> tuple[float, subprocess.CompletedProcess]:
    start = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-m", "aofstsm", *args], capture_output=True, text=True, env=os.environ
    )
    wall = time.perf_counter() - start
    if proc.returncode != 0:
        raise RuntimeError(proc.stdout + proc.stderr)
    return wall, proc


def load_average() -> str:
    try:
        return " ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:
        return "?"


def study_args(n_trials: int, n_jobs: int, T: float, sweep_dir: Path, launcher="batch"):
    quiet = ["hydra.launcher.progress=off"] if launcher == "batch" else []
    return [
        "--multirun",
        f"hydra/launcher={launcher}",
        "hydra/sweeper=optuna",
        f"hydra.sweeper.n_trials={n_trials}",
        f"hydra.sweeper.n_jobs={n_jobs}",
        "hydra.sweeper.sampler.seed=1",
        "hydra.sweeper.sampler._target_=aofstsm.tuning.samplers.BatchTPESampler",
        f"T={T:g}",
        "memory=soe",
        "output=summary",
        *quiet,
        f"hydra.sweep.dir={sweep_dir}",
        *(f"{k}={v}" for k, v in SPACE.items()),
    ]


def sampler_alone(n_trials: int, batch: int, seed: int = 1, stock: bool = False) -> float:
    """Seconds of TPE ask/tell for ``n_trials`` in batches, objective free (a smooth bowl):
    aofstsm's BatchTPESampler, or (``stock``) Optuna's own TPESampler."""
    import optuna

    from aofstsm.tuning.samplers import BatchTPESampler
    from aofstsm.tuning.search import distribution

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    dists = {k: distribution(v) for k, v in TUNE_SPACE.items()}
    cls = optuna.samplers.TPESampler if stock else BatchTPESampler
    study = optuna.create_study(sampler=cls(seed=seed))
    start = time.perf_counter()
    done = 0
    while done < n_trials:
        size = min(batch, n_trials - done)
        trials = [study.ask(dists) for _ in range(size)]
        for t in trials:
            study.tell(t, sum((v - 0.5) ** 2 for v in t.params.values()))
        done += size
    return time.perf_counter() - start


def sessions(n_seeds: int, n_trials: int, batch: int, T: float) -> dict:
    """Wall time of ``n_seeds`` studies of ``n_trials``: every seed's batch in one kernel call,
    then one call per seed and batch (fresh studies, the same seeds)."""
    import optuna

    import aofstsm
    from aofstsm.tuning import objective as ob
    from aofstsm.tuning.search import TuningSession, distribution, run_sessions

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    base = aofstsm.RunConfig().replace(**{"T": T, "memory.kind": "soe", "output.timeseries": False})
    dists = {k: distribution(v) for k, v in TUNE_SPACE.items()}
    obj = ob.from_app({"metric": "rmse_after"})
    out = {}
    for mode in ("one call per batch", "one call per seed and batch"):
        studies = [TuningSession(base, dists, obj, "tpe", s, batch) for s in range(n_seeds)]
        start = time.perf_counter()
        for done in range(0, n_trials, batch):
            size = min(batch, n_trials - done)
            if mode == "one call per batch":
                run_sessions(studies, size)
            else:
                for st in studies:
                    st.run(size)
        out[mode] = time.perf_counter() - start
        kernel = sum(st.t_kernel for st in studies)
        print(
            f"{n_seeds} seeds x {n_trials} trials, {mode}: {out[mode]:.1f} s "
            f"(kernel {kernel:.1f} s)"
        )
    return out


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description="TPE trials/s: batch vs basic vs aofstsm.tune")
    parser.add_argument("--trials", type=int, default=1000)
    parser.add_argument("--batch", type=int, default=100, help="trials per batch (n_jobs)")
    parser.add_argument("--basic", type=int, default=40, help="trials under the basic launcher")
    parser.add_argument("--T", type=float, default=10.0)
    parser.add_argument("--json", default=None, help="also write the numbers here")
    parser.add_argument("--sessions", type=int, default=0, help="sampler seeds of section 6")
    parser.add_argument("--sessions-only", action="store_true", help="only section 6")
    args = parser.parse_args(argv)
    if args.sessions_only:
        from aofstsm.engine.run import ensure_compiled

        ensure_compiled()
        loads = {"start": load_average()}
        got = sessions(max(args.sessions, 1), args.trials, args.batch, args.T)
        loads["end"] = load_average()
        print(f"load average (1, 5, 15 min): {loads}")
        out = {"sessions_s": got, "load_average_1_5_15": loads}
        if args.json:
            Path(args.json).write_text(json.dumps(out, indent=2) + "\n")
        return out

    import numba

    import aofstsm
    from aofstsm.engine.run import ensure_compiled

    info = ensure_compiled()
    print(f"kernel ready in {info.seconds:.2f} s ({'cache' if info.from_cache else 'compiled'})")
    loads = {"start": load_average()}
    work = Path(tempfile.mkdtemp(prefix="aofstsm-tuning-bench-"))
    startup, _ = cli(
        "--multirun",
        "T=0.001",
        "output=summary",
        "hydra.launcher.progress=off",
        f"hydra.sweep.dir={work / 's'}",
    )
    print(f"start-up (1-job multirun of one step): {startup:.2f} s")

    batch, proc = cli(*study_args(args.trials, args.batch, args.T, work / "batch"))
    launches = [ln for ln in proc.stdout.splitlines() if "kernel calls" in ln]
    launch_s = sum(float(re.search(r" in ([\d.]+) s \(", ln)[1]) for ln in launches)
    calls = sum(int(re.search(r"(\d+) kernel calls", ln)[1]) for ln in launches)
    print(
        f"batch launcher: {args.trials} trials in {batch:.1f} s ({len(launches)} launches, "
        f"{calls} kernel calls, {launch_s:.1f} s in the launcher's sweeps)"
    )
    loads["after batch"] = load_average()

    basic, _ = cli(*study_args(args.basic, args.batch, args.T, work / "basic", "basic"))
    print(f"basic launcher: {args.basic} trials in {basic:.1f} s")
    loads["after basic"] = load_average()

    start = time.perf_counter()
    import optuna  # noqa: F401  (its import alone takes seconds: timed apart)

    import_s = time.perf_counter() - start
    print(f"import optuna: {import_s:.1f} s")
    base = aofstsm.RunConfig().replace(**{"T": args.T, "memory.kind": "soe"})
    start = time.perf_counter()
    _, frame = aofstsm.tune(
        base, TUNE_SPACE, "rmse_after", n_trials=args.trials, batch_size=args.batch, seed=1
    )
    tune_s = time.perf_counter() - start
    timing = frame.attrs["timing"]
    print(
        f"aofstsm.tune: {args.trials} trials in {tune_s:.1f} s (sampler "
        f"{timing['sampler_s']:.1f} s, kernel {timing['kernel_s']:.1f} s)"
    )
    loads["after tune"] = load_average()
    alone = sampler_alone(args.trials, args.batch)
    stock = sampler_alone(args.trials, args.batch, stock=True)
    print(
        f"TPE ask/tell alone, {args.trials} trials: {alone:.1f} s (Optuna's TPESampler: "
        f"{stock:.1f} s)"
    )

    session_s = sessions(args.sessions, args.trials, args.batch, args.T) if args.sessions else {}
    rate = {"batch": args.trials / batch, "basic": args.basic / basic, "tune": args.trials / tune_s}
    out = {
        "machine": f"{platform.machine()}, {os.cpu_count()} CPUs, numba threads "
        f"{numba.get_num_threads()}, Python {platform.python_version()}",
        "load_average_1_5_15": loads,
        "T": args.T,
        "trials": args.trials,
        "batch_size": args.batch,
        "basic_trials": args.basic,
        "startup_s": startup,
        "batch_s": batch,
        "batch_launch_s": launch_s,
        "batch_kernel_calls": calls,
        "basic_s": basic,
        "tune_s": tune_s,
        "import_optuna_s": import_s,
        "tune_sampler_s": timing["sampler_s"],
        "tune_kernel_s": timing["kernel_s"],
        "sampler_alone_s": alone,
        "stock_tpe_alone_s": stock,
        "trials_per_s": rate,
        "batch_over_basic": rate["batch"] / rate["basic"],
        "tune_over_basic": rate["tune"] / rate["basic"],
        "tune_over_batch": rate["tune"] / rate["batch"],
        "sessions_s": session_s,
    }
    print()
    print("| measure | value |")
    print("|---|---|")
    print(
        f"| batch launcher, {args.trials} trials, end to end | {batch:.1f} s "
        f"({rate['batch']:.1f} trials/s; {calls} kernel calls) |"
    )
    print(
        f"| basic launcher, {args.basic} trials, end to end | {basic:.1f} s "
        f"({rate['basic']:.2f} trials/s) |"
    )
    print(f"| aofstsm.tune, {args.trials} trials | {tune_s:.1f} s ({rate['tune']:.1f} trials/s) |")
    print(
        f"| of which sampler / kernel | {timing['sampler_s']:.1f} s / {timing['kernel_s']:.1f} s |"
    )
    print(f"| TPE ask/tell alone, {args.trials} trials (BatchTPESampler) | {alone:.1f} s |")
    print(f"| the same with Optuna's TPESampler | {stock:.1f} s |")
    print(f"| fixed start-up (1-job multirun) | {startup:.1f} s |")
    print(f"| import optuna (in every sweeper run; before tune's timing) | {import_s:.1f} s |")
    print(f"| trials/s: batch / basic | {out['batch_over_basic']:.0f}x |")
    print(f"| trials/s: tune / basic | {out['tune_over_basic']:.0f}x |")
    print(f"| load average (1, 5, 15 min) | {loads} |")
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=2) + "\n")
    return out


if __name__ == "__main__":
    main()
