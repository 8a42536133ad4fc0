"""The benchmark suite: steps per second of the fused kernel, measured on this machine.

Run from the repository root::

    python -m benchmarks.run            # the full suite, into a new temporary folder
    python -m benchmarks.run --out benchmarks/results   # regenerate the committed results
    python -m benchmarks.run --smoke    # tiny sizes (what the test suite runs)
    python -m benchmarks.run --wait-idle 600   # on a shared machine: start when it is idle

Every table is printed and written, with the machine, to ``<out>/results.json`` (one Parquet file
per table beside it, and the printed text as ``tables.md``), and the horizon sweep is plotted to
``<out>/steps_vs_T.png``.

Tables:

1. ``single``: steps/s of one run (OF + noise, AOFSTSM, T = 10 s) per memory option, one thread.
2. ``batch``: runs × steps / s for batches of 1 … 10,000 runs with 1 and all threads, and the
   parallel efficiency throughput(all) / (threads × throughput(1)), with the CPU share the
   all-thread call got (process CPU time / (wall × threads): below 1 when other processes held
   cores, and then the efficiency measures the machine, not the kernel). Each run is T = 1 s
   (1,000 steps) so that the 10,000-run batch takes seconds on 2 cores; SOE memory.
3. ``horizon``: steps/s against T ∈ {1, 10, 100} s per memory option (plot), and
   ``soe_fit``: the uncached SOE fit time (best of 3) against the SOE run time.
4. ``roofline``: the full-memory history sum against a bare, vectorized jitted dot product over
   the same lengths, both isolated (:mod:`benchmarks.roofline`) and inside the fused kernel
   (full minus SOE run time, per history product).
5. ``numpy``: the plain NumPy step loop (:mod:`benchmarks.numpy_loop`) and the speed-up over it.
6. ``peers``: the engine's batch throughput at T = 10 s with the default memory
   (all threads) over the engine's full memory, the JAX peer (:mod:`benchmarks.jax_peer`:
   vmap + lax.scan, full GL memory, per batch size; rows absent without jax) and the NumPy loop.
7. ``default_speed``: steps/s of the default memory at T = 10 and 100 s and of full memory at
   10 s, interleaved for 20 s (best call of each), the figures of the default memory's goals.
   ``nonideal``: the 2-link SF SOE run at T = 1 s with the defaults and with every
   non-ideality on (limited actuator, encoder, friction, payload pickup, pulse;
   ``benchmarks/families_speed.py``'s ALL_NONIDEAL), interleaved the same way, one thread.
8. ``memory_accuracy``: the default memory's distance from the direct full GL sum on closed-loop
   signals, per T, β and definition (relative, sup over the run; see
   :func:`bench_memory_accuracy`).
9. ``startup``: cold compile (fresh Numba cache, in a subprocess) and warm start (cached) of the
   default job, process start → kernel ready.

Timing: ``time.perf_counter`` around the kernel call only (arguments packed before, outputs
allocated inside, as in ``simulate``), best of at least ``repeats`` calls and of as many as fit in
``budget`` seconds; the kernel is compiled before any timing, so compile time is never counted in
steps/s. NOTE: on a shared or virtual machine the best of many calls is the stable figure; the
spread goes into ``spread`` (max/min − 1), and the load average at start and end is recorded.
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

import numba
import numpy as np

import aofstsm
from aofstsm import RunConfig
from aofstsm.engine.run import call_kernel, ensure_compiled, kernel_args
from aofstsm.fractional.soe import soe_fit
from benchmarks import roofline
from benchmarks.families_speed import ALL_NONIDEAL
from benchmarks.numpy_loop import simulate_numpy

ROOT = Path(__file__).resolve().parent.parent
MEMORY_OPTIONS = ("full", "window", "soe")

#: Problem sizes. ``smoke`` only checks that every table and column is produced.
SIZES = {
    "default": dict(
        T_single=10.0,
        horizons=(1.0, 10.0, 100.0),
        batch_sizes=(1, 10, 100, 1000, 10000),
        batch_T=1.0,
        numpy_T=10.0,
        roofline_T=10.0,
        peers_T=10.0,
        peers_engine_runs=64,
        peers_jax_batches=(1, 2, 4, 8),
        accuracy_T=(10.0, 100.0),
        speed_T=(10.0, 100.0),
        speed_budget=20.0,
        # 1 s calls (1000 steps, about 1 ms): on a shared machine a 10 ms call is preempted
        # more often, and the slower variant more often still, which skews the ratio.
        nonideal_T=1.0,
        repeats=5,
        budget=1.0,
    ),
    "smoke": dict(
        T_single=0.02,
        horizons=(0.01, 0.02),
        batch_sizes=(1, 3),
        batch_T=0.01,
        numpy_T=0.01,
        roofline_T=0.02,
        peers_T=0.02,
        peers_engine_runs=2,
        peers_jax_batches=(1, 2),
        accuracy_T=(0.05,),
        speed_T=(0.01, 0.02),
        speed_budget=0.0,
        nonideal_T=0.02,
        repeats=1,
        budget=0.0,
    ),
}

#: The columns of every table, written down once (the smoke test checks them).
COLUMNS = {
    "single": ["memory", "T", "n_steps", "seconds", "steps_per_s", "spread"],
    "batch": [
        "runs",
        "steps_per_run",
        "threads",
        "throughput_1_thread",
        "throughput_all_threads",
        "parallel_efficiency",
        "cpu_share_all_threads",
    ],
    "horizon": ["memory", "T", "n_steps", "steps_per_s", "relative_to_shortest_T"],
    "soe_fit": ["T", "n_steps", "fit_seconds", "run_seconds", "fit_over_run"],
    "roofline": [
        "T",
        "history_products",
        "full_memory_ns_per_product",
        "in_kernel_ns_per_product",
        "roofline_ns_per_product",
        "strict_dot_ns_per_product",
        "isolated_over_roofline",
        "in_kernel_over_roofline",
    ],
    "numpy": ["memory", "T", "numpy_steps_per_s", "kernel_steps_per_s", "speedup"],
    "peers": ["peer", "memory", "T", "runs", "threads", "steps_per_s", "default_over_this"],
    "default_speed": ["memory", "T", "n_steps", "calls", "steps_per_s", "relative_to_first_T"],
    "nonideal": ["variant", "T", "n_steps", "calls", "steps_per_s", "relative_to_default"],
    "memory_accuracy": [
        "T",
        "beta",
        "definition",
        "int_error",
        "der_error",
        "weight_error",
    ],
    "startup": [
        "cold_compile_s",
        "cold_process_s",
        "warm_load_s",
        "warm_from_cache",
        "warm_process_s",
        "cli_default_job_s",
    ],
}

#: The single-run benchmark config: OF + the paper's noise, AOFSTSM.
OF_NOISE = {"observer.feedback": "output", "noise.power": 4.0e-8}
NO_SERIES = aofstsm.OutputConfig(timeseries=False)


def bench_config(memory: str, T: float, **changes) -> RunConfig:
    # The "after" metrics need t >= metrics.transient inside the run (refused otherwise): the
    # paper's 1 s, or half of a shorter horizon. Metrics do not change the timings.
    transient = min(1.0, T / 2)
    return RunConfig(T=T, output=NO_SERIES).replace(
        **{"memory.kind": memory, "metrics.transient": transient, **OF_NOISE, **changes}
    )


def time_kernel(args, repeats: int, threads: int, budget: float = 0.0) -> tuple[float, float]:
    """Best and worst wall time of the kernel call on packed ``args`` with ``threads``.

    At least ``repeats`` calls, and more (up to 50) until ``budget`` seconds have gone by: on a
    shared machine the best of many short calls is the one that ran undisturbed.
    """
    best, worst, _ = _time_kernel(args, repeats, threads, budget)
    return best, worst


def _time_kernel(args, repeats, threads, budget):
    """:func:`time_kernel`, plus the CPU share of the best call: process CPU time over
    (wall time × threads); below 1 when other processes held some of the cores."""
    previous = numba.get_num_threads()
    numba.set_num_threads(threads)
    try:
        times = []
        share = 0.0
        started = time.perf_counter()
        while len(times) < repeats or (time.perf_counter() - started < budget and len(times) < 50):
            cpu = time.process_time()
            start = time.perf_counter()
            call_kernel(args)
            wall = time.perf_counter() - start
            if not times or wall < min(times):
                share = (time.process_time() - cpu) / (wall * threads)
            times.append(wall)
    finally:
        numba.set_num_threads(previous)
    return min(times), max(times), share


def bench_single(sizes) -> list[dict]:
    rows = []
    T = sizes["T_single"]
    for memory in MEMORY_OPTIONS:
        config = bench_config(memory, T)
        args = kernel_args([config])
        call_kernel(args)  # warm the caches (and the SOE fit's lru_cache)
        best, worst = time_kernel(args, sizes["repeats"], 1, sizes["budget"])
        rows.append(
            dict(
                memory=memory,
                T=T,
                n_steps=config.n_steps,
                seconds=best,
                steps_per_s=config.n_steps / best,
                spread=worst / best - 1.0,
            )
        )
    return rows


def bench_batch(sizes) -> list[dict]:
    rows = []
    all_threads = numba.config.NUMBA_NUM_THREADS
    base = bench_config("soe", sizes["batch_T"])
    time_kernel(kernel_args([base]), 2, all_threads)  # start the thread pool outside the timing
    for runs in sizes["batch_sizes"]:
        args = kernel_args([base.replace(seed=seed) for seed in range(runs)])
        total_steps = runs * base.n_steps
        # 1 and all threads alternate, so that a busy spell on a shared machine hits both.
        repeats = sizes["repeats"] if total_steps <= 1_000_000 else min(2, sizes["repeats"])
        one = many = float("inf")
        share = 0.0
        started = time.perf_counter()
        done = 0
        while done < repeats or (time.perf_counter() - started < sizes["budget"] and done < 50):
            one = min(one, time_kernel(args, 1, 1)[0])
            wall, _, call_share = _time_kernel(args, 1, all_threads, 0.0)
            if wall < many:
                many, share = wall, call_share
            done += 1
        rows.append(
            dict(
                runs=runs,
                steps_per_run=base.n_steps,
                threads=all_threads,
                throughput_1_thread=total_steps / one,
                throughput_all_threads=total_steps / many,
                parallel_efficiency=one / (all_threads * many),
                cpu_share_all_threads=share,
            )
        )
    return rows


def bench_horizon(sizes) -> tuple[list[dict], list[dict]]:
    rows, fits = [], []
    for memory in MEMORY_OPTIONS:
        first = None
        for T in sizes["horizons"]:
            config = bench_config(memory, T)
            if memory == "soe":
                # The fit as a batch's first run of this (α, N) pays it: uncached, best of 3.
                m = config.memory
                fit_seconds = float("inf")
                for _ in range(3):
                    soe_fit.cache_clear()
                    start = time.perf_counter()
                    soe_fit(config.controller.beta - 1.0, config.n_steps, m.soe_exact, m.soe_terms)
                    fit_seconds = min(fit_seconds, time.perf_counter() - start)
            args = kernel_args([config])
            n_products = roofline.history_elements(config.n_steps)
            repeats = sizes["repeats"] if (memory != "full" or n_products < 2e9) else 1
            best, _ = time_kernel(args, repeats, 1, sizes["budget"] if repeats > 1 else 0.0)
            rate = config.n_steps / best
            first = rate if first is None else first
            rows.append(
                dict(
                    memory=memory,
                    T=T,
                    n_steps=config.n_steps,
                    steps_per_s=rate,
                    relative_to_shortest_T=rate / first,
                )
            )
            if memory == "soe":
                fits.append(
                    dict(
                        T=T,
                        n_steps=config.n_steps,
                        fit_seconds=fit_seconds,
                        run_seconds=best,
                        fit_over_run=fit_seconds / best,
                    )
                )
    return rows, fits


def bench_roofline(sizes, horizon_rows) -> list[dict]:
    T = sizes["roofline_T"]
    config = bench_config("full", T)
    n_steps = config.n_steps
    beta, h = config.controller.beta, config.dt
    products = roofline.history_elements(n_steps)
    w = np.random.default_rng(0).random(n_steps)
    hist = np.random.default_rng(1).random((2, n_steps))
    timings = {}
    for name, f, a in (
        ("full", roofline.full_memory_sweep, (n_steps, beta, h)),
        ("roof", roofline.bare_dot_sweep, (w, hist)),
        ("strict", roofline.bare_dot_sweep_strict, (w, hist)),
    ):
        f(*a)  # compile outside the timing
        best = float("inf")
        for _ in range(sizes["repeats"]):
            start = time.perf_counter()
            f(*a)
            best = min(best, time.perf_counter() - start)
        timings[name] = best * 1e9 / products
    # In the fused kernel: the full-memory run's extra time over the SOE run, per product.
    by_key = {(r["memory"], r["T"]): r for r in horizon_rows}
    if ("full", T) in by_key and ("soe", T) in by_key:
        t_full = n_steps / by_key[("full", T)]["steps_per_s"]
        t_soe = n_steps / by_key[("soe", T)]["steps_per_s"]
        in_kernel = max(t_full - t_soe, 0.0) * 1e9 / products
    else:
        args_full = kernel_args([config])
        args_soe = kernel_args([bench_config("soe", T)])
        t_full, _ = time_kernel(args_full, sizes["repeats"], 1)
        t_soe, _ = time_kernel(args_soe, sizes["repeats"], 1)
        in_kernel = max(t_full - t_soe, 0.0) * 1e9 / products
    return [
        dict(
            T=T,
            history_products=products,
            full_memory_ns_per_product=timings["full"],
            in_kernel_ns_per_product=in_kernel,
            roofline_ns_per_product=timings["roof"],
            strict_dot_ns_per_product=timings["strict"],
            isolated_over_roofline=timings["full"] / timings["roof"],
            in_kernel_over_roofline=in_kernel / timings["roof"],
        )
    ]


def bench_numpy(sizes, single_rows) -> list[dict]:
    rows = []
    T = sizes["numpy_T"]
    kernel_rate = {r["memory"]: r["steps_per_s"] for r in single_rows if r["T"] == T}
    for memory in MEMORY_OPTIONS:
        config = bench_config(memory, T)
        start = time.perf_counter()
        simulate_numpy(config)
        numpy_rate = config.n_steps / (time.perf_counter() - start)
        if memory not in kernel_rate:
            best, _ = time_kernel(kernel_args([config]), sizes["repeats"], 1)
            kernel_rate[memory] = config.n_steps / best
        rows.append(
            dict(
                memory=memory,
                T=T,
                numpy_steps_per_s=numpy_rate,
                kernel_steps_per_s=kernel_rate[memory],
                speedup=kernel_rate[memory] / numpy_rate,
            )
        )
    return rows


def bench_peers(sizes, numpy_rows) -> list[dict]:
    """The engine's batch throughput (default memory, all threads) against what a user would
    pick instead, in one run: the engine's own full memory, the JAX peer (full memory, best of
    several batch sizes; skipped without jax) and the NumPy loop (one run, from ``numpy_rows``).
    ``default_over_this`` is the engine's default-memory batch throughput over the row's."""
    from benchmarks import jax_peer

    T = sizes["peers_T"]
    all_threads = numba.config.NUMBA_NUM_THREADS
    runs = sizes["peers_engine_runs"]
    rows = []
    for memory in ("soe", "full"):
        base = bench_config(memory, T)
        batch = [base.replace(seed=seed) for seed in range(runs if memory == "soe" else 8)]
        args = kernel_args(batch)
        call_kernel(args)
        best, _ = time_kernel(args, sizes["repeats"] if memory == "soe" else 1, all_threads)
        rows.append(
            dict(
                peer="aofstsm",
                memory=memory,
                T=T,
                runs=len(batch),
                threads=all_threads,
                steps_per_s=len(batch) * base.n_steps / best,
            )
        )
    if jax_peer.available():
        for r in jax_peer.best_batch(bench_config("full", T), sizes["peers_jax_batches"]):
            rows.append(
                dict(
                    peer="jax",
                    memory="full",
                    T=T,
                    runs=r["runs"],
                    threads=os.cpu_count(),
                    steps_per_s=r["throughput"],
                )
            )
    for r in numpy_rows:
        if r["memory"] in ("full", "soe"):
            rows.append(
                dict(
                    peer="numpy",
                    memory=r["memory"],
                    T=r["T"],
                    runs=1,
                    threads=1,
                    steps_per_s=r["numpy_steps_per_s"],
                )
            )
    default = rows[0]["steps_per_s"]
    for r in rows:
        r["default_over_this"] = default / r["steps_per_s"]
    return rows


def bench_default_speed(sizes) -> list[dict]:
    """Steps/s of one run, one thread, default memory at each of ``speed_T`` (and full memory
    at the first), the calls interleaved round by round for ``speed_budget`` seconds and the
    best call of each kept: on a shared machine every config then gets the same quiet spells,
    so the ratio across T measures the kernel, not the load."""
    configs = [("soe", T) for T in sizes["speed_T"]] + [("full", sizes["speed_T"][0])]
    args = {key: kernel_args([bench_config(*key)]) for key in configs}
    for a in args.values():
        call_kernel(a)
    best = dict.fromkeys(configs, float("inf"))
    calls = dict.fromkeys(configs, 0)
    started = time.perf_counter()
    while min(calls.values()) < 2 or time.perf_counter() - started < sizes["speed_budget"]:
        for key in configs:
            start = time.perf_counter()
            call_kernel(args[key])
            best[key] = min(best[key], time.perf_counter() - start)
            calls[key] += 1
    rows = []
    for memory, T in configs:
        n_steps = bench_config(memory, T).n_steps
        rows.append(
            dict(
                memory=memory,
                T=T,
                n_steps=n_steps,
                calls=calls[(memory, T)],
                steps_per_s=n_steps / best[(memory, T)],
            )
        )
    for r in rows:
        first = next(x for x in rows if x["memory"] == r["memory"])
        r["relative_to_first_T"] = r["steps_per_s"] / first["steps_per_s"]
    return rows


def bench_nonideal(sizes) -> list[dict]:
    """Steps/s of the 2-link SF SOE run, one thread, with the defaults and with every
    non-ideality on (``benchmarks/families_speed.py``'s ALL_NONIDEAL: limited actuator, encoder,
    friction, a payload pickup, a pulse), interleaved call by call as in
    :func:`bench_default_speed`, the best call of each kept."""
    T = sizes["nonideal_T"]
    # The payload is picked up and the pulse starts inside the run, whatever its length.
    timing = {
        "plant.payload_time": T / 2,
        "plant.pulse_start": 0.3 * T,
        "plant.pulse_duration": 0.05 * T,
    }
    variants = {
        "default": RunConfig(T=T, output=NO_SERIES).replace(**{"memory.kind": "soe"}),
        "all_nonideal": RunConfig(T=T, output=NO_SERIES).replace(
            **{"memory.kind": "soe", **ALL_NONIDEAL, **timing}
        ),
    }
    args = {name: kernel_args([c]) for name, c in variants.items()}
    for a in args.values():
        call_kernel(a)
    best = dict.fromkeys(variants, float("inf"))
    calls = dict.fromkeys(variants, 0)
    started = time.perf_counter()
    while min(calls.values()) < 2 or time.perf_counter() - started < sizes["speed_budget"]:
        for name in variants:
            start = time.perf_counter()
            call_kernel(args[name])
            best[name] = min(best[name], time.perf_counter() - start)
            calls[name] += 1
    rows = [
        dict(
            variant=name,
            T=T,
            n_steps=c.n_steps,
            calls=calls[name],
            steps_per_s=c.n_steps / best[name],
        )
        for name, c in variants.items()
    ]
    for r in rows:
        r["relative_to_default"] = r["steps_per_s"] / rows[0]["steps_per_s"]
    return rows


def bench_memory_accuracy(sizes) -> list[dict]:
    """How far the default memory is from the direct full GL sum (docs/model.md §5).

    For each horizon, β and definition: the closed-loop x = sig(e)^ν of a full-memory run (SF,
    no noise), then ``max_k |y_k − y_direct_k| / max_k |y_direct_k|`` per joint (the larger
    joint is reported) for y = D^{β−1} x (``int_error``) and y = D^β x (``der_error``), with
    y from :func:`aofstsm.fractional.soe.soe_operator` (the step loop's memory) and y_direct
    from :func:`aofstsm.gl_operator` (the direct sum, each operator with its own weights);
    ``weight_error`` is the fit's largest relative weight error over every lag.
    """
    from aofstsm.fractional.soe import soe_operator, soe_weight_error

    rows = []
    memory = RunConfig().memory
    for T in sizes["accuracy_T"]:
        for beta in (0.1, 0.5, 0.9, 0.99):
            config = RunConfig(T=T).replace(**{"controller.beta": beta, "memory.kind": "full"})
            run = aofstsm.simulate(config)
            e = run.signal("e")
            x = np.sign(e) * np.abs(e) ** config.controller.nu
            h = config.dt
            for definition in ("riemann_liouville", "caputo"):
                caputo = definition == "caputo"
                d_int, d_der = soe_operator(
                    x, beta, h, memory.soe_exact, memory.soe_terms, caputo=caputo
                )
                errors = {"int": 0.0, "der": 0.0}
                for i in range(x.shape[1]):
                    for key, alpha, y in (("int", beta - 1.0, d_int), ("der", beta, d_der)):
                        ref = aofstsm.gl_operator(x[:, i], alpha, h, caputo=caputo)
                        err = np.max(np.abs(y[:, i] - ref)) / np.max(np.abs(ref))
                        errors[key] = max(errors[key], float(err))
                rows.append(
                    dict(
                        T=T,
                        beta=beta,
                        definition=definition,
                        int_error=errors["int"],
                        der_error=errors["der"],
                        weight_error=soe_weight_error(
                            beta - 1.0, config.n_steps, memory.soe_exact, memory.soe_terms
                        ),
                    )
                )
    return rows


def default_memory_summary(tables: dict) -> str:
    """The default memory's goals, as measured in this run (markdown; ``default_memory.md``).

    Goals: ≥ 1e6 steps/s single-threaded at T = 10 s and flat to T = 100 s; within 1e-9 of the
    direct full GL sum; the engine's batch throughput ≥ 20× JAX's best batch at T = 10 s.
    """
    speed = [r for r in tables["default_speed"] if r["memory"] == "soe"]
    full = [r for r in tables["default_speed"] if r["memory"] == "full"]
    lines = ["| goal | measured | reached |", "|---|---|---|"]
    if speed:
        first = speed[0]
        lines.append(
            f"| default memory ≥ 1e6 steps/s, one run, one thread, T = {first['T']:g} s "
            f"| {first['steps_per_s']:.3e} (table `default_speed`, best of {first['calls']} "
            f"interleaved calls; full memory {full[0]['steps_per_s']:.3e}) "
            f"| {'yes' if first['steps_per_s'] >= 1e6 else 'no'} |"
        )
    if len(speed) >= 2:
        last = speed[-1]
        lines.append(
            f"| flat from T = {first['T']:g} to {last['T']:g} s (within 10 %) | "
            f"{last['steps_per_s']:.3e} at T = {last['T']:g} s: "
            f"{last['relative_to_first_T']:.3f} of T = {first['T']:g} s "
            f"| {'yes' if last['relative_to_first_T'] >= 0.9 else 'no'} |"
        )
    acc = tables["memory_accuracy"]
    if acc:
        worst = max(acc, key=lambda r: max(r["int_error"], r["der_error"]))
        value = max(worst["int_error"], worst["der_error"])
        lines.append(
            "| within 1e-9 of the direct GL sum (relative, sup over the run; D^(β−1) x and "
            "D^β x; β 0.1 … 0.99, RL and Caputo, T = "
            + ", ".join(f"{T:g}" for T in sorted({r["T"] for r in acc}))
            + f" s) | worst {value:.1e} (T = {worst['T']:g} s, β = {worst['beta']:g}, "
            f"{worst['definition']}); fitted weights ≤ {max(r['weight_error'] for r in acc):.1e} "
            f"| {'yes' if value <= 1e-9 else 'no'} |"
        )
    peers = tables["peers"]
    jax_rows = [r for r in peers if r["peer"] == "jax"]
    numpy_rows = {r["memory"]: r for r in peers if r["peer"] == "numpy"}
    engine = peers[0]
    if jax_rows:
        best = max(jax_rows, key=lambda r: r["steps_per_s"])
        ratio = engine["steps_per_s"] / best["steps_per_s"]
        lines.append(
            f"| engine batch ({engine['runs']} runs, {engine['threads']} threads, default "
            f"memory) ≥ 20× JAX's best batch (full memory), T = {engine['T']:g} s | "
            f"{ratio:.1f}× ({engine['steps_per_s']:.3e} vs {best['steps_per_s']:.3e} steps/s, "
            f"JAX best at {best['runs']} runs) | {'yes' if ratio >= 20 else 'no'} |"
        )
    else:
        lines.append("| engine batch ≥ 20× JAX's best batch | jax not installed: skipped | – |")
    if "full" in numpy_rows:
        ratio = engine["steps_per_s"] / numpy_rows["full"]["steps_per_s"]
        lines.append(
            f"| engine batch over the NumPy loop (one run, full memory) | {ratio:.0f}× "
            f"({numpy_rows['full']['steps_per_s']:.3g} steps/s) | – |"
        )
    return "\n".join(lines)


_READY_SCRIPT = (
    "import json, time; t0 = time.perf_counter(); import aofstsm; "
    "info = aofstsm.ensure_compiled(); "
    "print(json.dumps(dict(seconds=info.seconds, from_cache=info.from_cache, "
    "in_process=time.perf_counter() - t0)))"
)


def _ready(cache_dir: str) -> tuple[dict, float]:
    env = dict(os.environ, NUMBA_CACHE_DIR=cache_dir)
    start = time.perf_counter()
    out = subprocess.run(
        [sys.executable, "-c", _READY_SCRIPT], env=env, check=True, capture_output=True, text=True
    )
    wall = time.perf_counter() - start
    return json.loads(out.stdout.strip().splitlines()[-1]), wall


def _cli_default_job(cache_dir: str, run_dir: str) -> float:
    env = dict(os.environ, NUMBA_CACHE_DIR=cache_dir, PYTHONUNBUFFERED="1", MPLBACKEND="Agg")
    start = time.perf_counter()
    subprocess.run(
        [sys.executable, "-m", "aofstsm", f"hydra.run.dir={run_dir}"],
        env=env,
        check=True,
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    return time.perf_counter() - start


def bench_startup() -> list[dict]:
    with tempfile.TemporaryDirectory(prefix="aofstsm-bench-") as tmp:
        cache = os.path.join(tmp, "numba-cache")
        cold, cold_wall = _ready(cache)
        warm, warm_wall = _ready(cache)
        cli = _cli_default_job(cache, os.path.join(tmp, "run"))
    return [
        dict(
            cold_compile_s=cold["seconds"],
            cold_process_s=cold_wall,
            warm_load_s=warm["seconds"],
            warm_from_cache=bool(warm["from_cache"]),
            warm_process_s=warm_wall,
            cli_default_job_s=cli,
        )
    ]


def machine() -> dict:
    cpu = platform.processor()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return dict(
        load_average=list(os.getloadavg()),
        cpu=cpu,
        cores=os.cpu_count(),
        numba_threads=numba.config.NUMBA_NUM_THREADS,
        threading_layer=numba.threading_layer(),
        platform=platform.platform(),
        python=platform.python_version(),
        numba=numba.__version__,
        numpy=np.__version__,
        aofstsm=getattr(aofstsm, "__version__", "unknown"),
    )


def format_table(name: str, rows: list[dict]) -> str:
    columns = COLUMNS[name]
    cells = [[_fmt(row[c]) for c in columns] for row in rows]
    widths = [max(len(c), *(len(r[j]) for r in cells)) for j, c in enumerate(columns)]
    lines = [
        f"## {name}",
        "| " + " | ".join(c.ljust(w) for c, w in zip(columns, widths, strict=True)) + " |",
    ]
    lines.append("|" + "|".join("-" * (w + 2) for w in widths) + "|")
    for r in cells:
        lines.append("| " + " | ".join(v.rjust(w) for v, w in zip(r, widths, strict=True)) + " |")
    return "\n".join(lines)


def _fmt(v) -> str:
    if isinstance(v, bool) or isinstance(v, str):
        return str(v)
    if isinstance(v, (int, np.integer)):
        return f"{int(v):,}"
    v = float(v)
    if v == 0 or 1e-2 <= abs(v) < 1e4:
        return f"{v:.3g}" if abs(v) < 10 else f"{v:.4g}"
    return f"{v:.3e}"


def plot_horizon(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    for memory in MEMORY_OPTIONS:
        pts = [(r["T"], r["steps_per_s"]) for r in rows if r["memory"] == memory]
        ax.loglog(*zip(*pts, strict=True), marker="o", label=memory)
    ax.set_xlabel("horizon T [s] (dt = 1 ms)")
    ax.set_ylabel("steps / s (one run, one thread)")
    ax.set_title("fused kernel, OF + noise, AOFSTSM")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(title="memory")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _cpu_idle_fraction(seconds: float) -> float | None:
    """Fraction of all cores idle over ``seconds`` (Linux ``/proc/stat``; None elsewhere)."""

    def sample():
        fields = Path("/proc/stat").read_text().split("\n", 1)[0].split()[1:]
        values = [int(v) for v in fields]
        return sum(values), values[3] + values[4]

    try:
        total0, idle0 = sample()
        time.sleep(seconds)
        total1, idle1 = sample()
    except (OSError, ValueError, IndexError):
        return None
    return (idle1 - idle0) / max(1, total1 - total0)


def wait_for_idle(max_wait: float, threshold: float = 0.95) -> float:
    """Wait until the machine is ``threshold`` idle over 5 s, at most ``max_wait`` s; returns
    the seconds waited (a shared machine's other work would otherwise be in the figures)."""
    started = time.perf_counter()
    while time.perf_counter() - started < max_wait:
        idle = _cpu_idle_fraction(5.0)
        if idle is None or idle >= threshold:
            break
    return time.perf_counter() - started


def default_out(smoke: bool) -> Path:
    """Where results go without ``--out``: a new temporary directory, full run or ``--smoke``
    (a rerun never overwrites the committed ``benchmarks/results/``; regenerate them with
    ``--out benchmarks/results``)."""
    import tempfile

    prefix = "aofstsm-bench-smoke-" if smoke else "aofstsm-bench-"
    return Path(tempfile.mkdtemp(prefix=prefix))


def run(
    smoke: bool = False, out: Path | None = None, print_tables: bool = True, wait_idle: float = 0.0
) -> dict:
    """Run the suite; returns ``{"machine", "sizes", "tables": {name: rows}}`` and writes it."""
    sizes = SIZES["smoke" if smoke else "default"]
    out = Path(out) if out is not None else default_out(smoke)
    out.mkdir(parents=True, exist_ok=True)
    waited = wait_for_idle(wait_idle) if wait_idle > 0 else 0.0
    started = time.perf_counter()
    load_at_start = list(os.getloadavg())
    tables: dict[str, list[dict]] = {}
    previous_threads = numba.get_num_threads()
    numba.set_num_threads(1)  # compile and warm up on one thread: no idle worker spinning yet
    try:
        ensure_compiled()
        tables["single"] = bench_single(sizes)
    finally:
        numba.set_num_threads(previous_threads)
    # The batch table needs both cores free, so it runs early (after ``--wait-idle``, if given);
    # its CPU-share column says whether it got them.
    tables["batch"] = bench_batch(sizes)
    numba.set_num_threads(1)
    try:
        tables["horizon"], tables["soe_fit"] = bench_horizon(sizes)
        tables["roofline"] = bench_roofline(sizes, tables["horizon"])
        tables["numpy"] = bench_numpy(sizes, tables["single"])
    finally:
        numba.set_num_threads(previous_threads)
    numba.set_num_threads(1)
    try:
        tables["default_speed"] = bench_default_speed(sizes)
        tables["nonideal"] = bench_nonideal(sizes)
    finally:
        numba.set_num_threads(previous_threads)
    tables["peers"] = bench_peers(sizes, tables["numpy"])
    tables["memory_accuracy"] = bench_memory_accuracy(sizes)
    tables["startup"] = bench_startup()  # subprocesses with their own, fresh Numba cache
    report = dict(
        command="python -m benchmarks.run"
        + (" --smoke" if smoke else "")
        + (f" --wait-idle {wait_idle:g}" if wait_idle > 0 else ""),
        machine=machine(),
        load_average_at_start=load_at_start,
        waited_for_idle_s=waited,
        sizes={k: list(v) if isinstance(v, tuple) else v for k, v in sizes.items()},
        suite_seconds=time.perf_counter() - started,
        tables=tables,
    )
    (out / "results.json").write_text(json.dumps(report, indent=2, default=_json_default))
    report["out"] = str(out)
    try:
        import pandas as pd

        for name, rows in tables.items():
            pd.DataFrame(rows, columns=COLUMNS[name]).to_parquet(out / f"{name}.parquet")
    except ImportError:  # pragma: no cover - pandas/pyarrow are package dependencies
        pass
    plot_horizon(tables["horizon"], out / "steps_vs_T.png")
    text = [f"# aofstsm benchmarks (`{report['command']}`), {report['suite_seconds']:.0f} s"]
    text.append(json.dumps(report["machine"]))
    load_at_end = report["machine"]["load_average"]
    text.append(f"load average (1, 5, 15 min): at start {load_at_start}, at end {load_at_end}")
    for name in COLUMNS:
        text += ["", format_table(name, tables[name])]
    summary = default_memory_summary(tables)
    text += ["", "**default memory: goals**", "", summary]
    (out / "default_memory.md").write_text(summary + "\n")
    (out / "tables.md").write_text("\n".join(text) + "\n")
    if print_tables:
        print("\n".join(text))
    return report


def _json_default(v):
    if isinstance(v, np.generic):
        return v.item()
    raise TypeError(type(v))


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(
        prog="python -m benchmarks.run", description=__doc__.split("\n")[0]
    )
    parser.add_argument("--smoke", action="store_true", help="tiny sizes: checks the harness only")
    parser.add_argument(
        "--out",
        type=Path,
        default=None,
        help="results folder (default: a new temporary folder; benchmarks/results to regenerate)",
    )
    parser.add_argument(
        "--wait-idle",
        type=float,
        default=0.0,
        metavar="SECONDS",
        help="first wait (at most SECONDS) until the machine is 95%% idle over 5 s",
    )
    args = parser.parse_args(argv)
    report = run(smoke=args.smoke, out=args.out, wait_idle=args.wait_idle)
    print(f"results: {report['out']}")


if __name__ == "__main__":
    main()
