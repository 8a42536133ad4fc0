"""Engine: validated configs → kernel arrays → kernel → result objects.

:func:`simulate` runs one config, :func:`simulate_batch` many; both validate every config before
anything is compiled, group the runs that share a structure (plant/controller/observer kinds,
dt, T, outputs) and call the one batch kernel :func:`aofstsm.kernels.loop.run_batch` per group,
so a batch of 1 and a batch of 10,000 go through the same code.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numba
import numpy as np

from aofstsm import budget, stop
from aofstsm import config as cfg
from aofstsm import metrics as met
from aofstsm.controllers import CONTROLLER_KINDS
from aofstsm.controllers.super_twisting import N_JOINT_GAINS
from aofstsm.fractional import MEMORY_KINDS
from aofstsm.fractional.soe import soe_fit
from aofstsm.kernels import layout as L
from aofstsm.kernels.loop import run_batch
from aofstsm.noise import noise_sigma
from aofstsm.observers import DISCRETIZATIONS, FEEDBACK_KINDS
from aofstsm.plants import PLANT_KINDS, serial, two_link
from aofstsm.result import BatchResult, Result
from aofstsm.trajectories import TRAJECTORY_KINDS, parameter_rows

log = logging.getLogger("aofstsm")

#: Time series above this many bytes per kernel call are split into chunks.
TIMESERIES_CHUNK_BYTES = 1 << 30


@dataclass(frozen=True)
class CompileInfo:
    """How the kernel became ready in this process."""

    seconds: float
    from_cache: bool


_compile_info: CompileInfo | None = None


def plant_row(plant: cfg.PlantConfig) -> np.ndarray:
    """The plant's parameter row (layouts in :mod:`aofstsm.plants.two_link` and
    :mod:`aofstsm.plants.serial`; its length depends on the kind and, for serial arms, on n)."""
    if plant.kind == "serial":
        n = len(plant.links)
        links = []
        for i, link in enumerate(plant.links):
            row = dataclasses.asdict(link)
            row["Tc"] = cfg.coulomb_pair(f"plant.links[{i}].Tc", link.Tc)
            links.append(row)
        disturbance = np.stack(
            [
                cfg._per_joint(f"plant.{name}", getattr(plant, name), n)
                for name in (
                    "disturbance_viscous",
                    "disturbance_amplitude",
                    "disturbance_frequency",
                )
            ],
            axis=1,
        )
        return serial.pack_row(
            plant.convention,
            plant.gravity_vector,
            plant.coulomb_velocity,
            plant.disturbance_scale,
            links,
            disturbance,
        )
    row = np.empty(two_link.N_PARAMS)
    for idx, name in enumerate(two_link.PARAM_NAMES[:7]):
        row[idx] = float(getattr(plant, name))
    row[two_link.GRAVITY_AS_PRINTED] = 1.0 if plant.gravity == "as_printed" else 0.0
    row[two_link.DISTURBANCE_SCALE] = float(plant.disturbance_scale)
    return row


def trajectory_rows(c: cfg.RunConfig) -> np.ndarray:
    """The run's (n, K) trajectory block (layout in :mod:`aofstsm.trajectories`)."""
    tr = c.trajectory
    n = c.n_joints
    if tr.kind == "sines":
        return parameter_rows(
            "sines",
            n,
            offset=cfg._per_joint("trajectory.offset", tr.offset, n),
            terms=cfg.sine_terms(tr, n),
        )
    if tr.kind == "min_jerk":
        return parameter_rows(
            "min_jerk",
            n,
            start=cfg._per_joint("trajectory.start", tr.start, n),
            goal=cfg._per_joint("trajectory.goal", tr.goal, n),
            t_start=tr.t_start,
            duration=tr.duration,
        )
    return parameter_rows(tr.kind, n)


def structure_key(c: cfg.RunConfig) -> tuple:
    """What runs must share to go into one kernel call."""
    return (
        c.plant.kind,
        c.n_joints,
        c.trajectory.kind,
        c.controller.kind,
        c.observer.feedback,
        c.observer.discretization,
        c.memory.kind,
        c.memory.definition,
        c.memory.soe_terms if c.memory.kind == "soe" else 0,
        float(c.dt),
        c.n_steps,
        bool(c.output.timeseries),
        int(c.output.decimation),
    )


def _structure_array(c: cfg.RunConfig) -> np.ndarray:
    s = np.zeros(len(L.STRUCTURE_NAMES), dtype=np.int64)
    s[L.K_PLANT] = PLANT_KINDS[c.plant.kind]
    s[L.K_TRAJECTORY] = TRAJECTORY_KINDS[c.trajectory.kind]
    s[L.K_CONTROLLER] = CONTROLLER_KINDS[c.controller.kind]
    s[L.K_FEEDBACK] = FEEDBACK_KINDS[c.observer.feedback]
    s[L.K_DISCRETIZATION] = DISCRETIZATIONS[c.observer.discretization]
    s[L.K_MEMORY] = MEMORY_KINDS[c.memory.kind]
    s[L.K_CAPUTO] = 1 if c.memory.definition == "caputo" else 0
    s[L.K_DECIMATION] = int(c.output.decimation)
    return s


def _n_records(c: cfg.RunConfig) -> int:
    if not c.output.timeseries:
        return 0
    d = int(c.output.decimation)
    return (c.n_steps + d - 1) // d


@dataclass
class KernelArgs:
    """The arrays of one kernel call (layouts in :mod:`aofstsm.kernels.layout`)."""

    structure: np.ndarray
    n_steps: int
    h: float
    plant_params: np.ndarray
    run_params: np.ndarray
    run_ints: np.ndarray
    joint_gains: np.ndarray
    observer_params: np.ndarray
    initial_state: np.ndarray
    memory_coeffs: np.ndarray
    n_records: int
    trajectory_params: np.ndarray

    def allocate_outputs(self):
        """Outputs of one call: status starts NOT_RUN and t_stop NaN, so a slot no run wrote
        can never read as a finished run (model §2)."""
        B, n = self.initial_state.shape[:2]
        return (
            np.full((B, n, met.N_METRICS), np.nan),
            np.full(B, L.STATUS_NOT_RUN, dtype=np.int64),
            np.full(B, np.nan),
            np.zeros((B, self.n_records, n, len(L.SIGNAL_NAMES))),
        )

    def history_bytes(self, r: int) -> int:
        """Bytes run ``r`` allocates inside the kernel for its fractional memory (history and
        GL weights), the buffers that dominate a long run."""
        from aofstsm.fractional.gl import buffer_length, weights_length

        kind = int(self.structure[L.K_MEMORY])
        n = self.initial_state.shape[1]
        window = int(self.run_ints[r, L.I_WINDOW])
        exact = int(self.run_ints[r, L.I_SOE_EXACT])
        terms = self.memory_coeffs.shape[1] // 2
        hist = buffer_length.py_func(kind, self.n_steps, window, exact, terms)
        fonftsm = int(self.structure[L.K_CONTROLLER]) == CONTROLLER_KINDS["fonftsm"]
        weights = 2 * weights_length.py_func(kind, self.n_steps, window, exact)
        return 8 * (n * hist * (2 if fonftsm else 1) + weights)


def kernel_args(configs: Sequence[cfg.RunConfig]) -> KernelArgs:
    """Pack validated configs of one structure into kernel arrays."""
    first = configs[0]
    n = first.n_joints
    B = len(configs)
    plant_params = np.empty((B, plant_row(first.plant).size))
    blocks = [trajectory_rows(c) for c in configs]
    trajectory_params = np.zeros((B, n, max(b.shape[1] for b in blocks)))
    run_params = np.empty((B, len(L.RUN_PARAM_NAMES)))
    run_ints = np.empty((B, len(L.RUN_INT_NAMES)), dtype=np.int64)
    joint_gains = np.empty((B, n, N_JOINT_GAINS))
    observer_params = np.empty((B, n, len(L.OBSERVER_PARAM_NAMES)))
    initial_state = np.empty((B, n, 2))
    memory_coeffs = np.zeros((B, 2 * first.memory.soe_terms if first.memory.kind == "soe" else 0))
    for r, c in enumerate(configs):
        plant_params[r] = plant_row(c.plant)
        trajectory_params[r, :, : blocks[r].shape[1]] = blocks[r]
        ct = c.controller
        run_params[r, L.R_BETA] = ct.beta
        run_params[r, L.R_NU] = ct.nu
        run_params[r, L.R_ZETA] = ct.zeta
        run_params[r, L.R_GAMMA] = ct.gamma
        run_params[r, L.R_NOISE_SIGMA] = (
            noise_sigma(c.noise.power, c.noise.sample_time) if c.noise.power > 0 else 0.0
        )
        run_params[r, L.R_TRANSIENT] = cfg.transient_of(c)
        run_params[r, L.R_CONVERGENCE_TOL] = c.metrics.convergence_tol
        run_params[r, L.R_DIVERGENCE_BOUND] = c.metrics.divergence_bound
        run_params[r, L.R_GAMMA1] = ct.gamma1
        run_params[r, L.R_GAMMA2] = ct.nu if ct.gamma2 is None else ct.gamma2
        run_params[r, L.R_RHO] = ct.rho
        run_params[r, L.R_MU] = ct.gamma if ct.mu is None else ct.mu
        run_ints[r, L.I_WINDOW] = budget.window_length(c)  # clamped to the steps
        run_ints[r, L.I_NOISE_HOLD] = int(round(c.noise.sample_time / c.dt))
        run_ints[r, L.I_SEED] = c.seed
        run_ints[r, L.I_SOE_EXACT] = c.memory.soe_exact
        if c.memory.kind == "soe":
            # Cached: a batch fits once per distinct (α, N, K, M).
            memory_coeffs[r] = soe_fit(
                float(ct.beta) - 1.0, c.n_steps, int(c.memory.soe_exact), int(c.memory.soe_terms)
            )
        for g, name in enumerate(("k1_bar", "k2_bar", "k1", "k2", "N")):
            joint_gains[r, :, g] = cfg._per_joint(f"controller.{name}", getattr(ct, name), n)
        joint_gains[r, :, 5:8] = cfg.sigma_rows("controller.sigma_hat0", ct.sigma_hat0, n)
        observer_params[r, :, L.O_L] = cfg._per_joint("observer.L", c.observer.L, n)
        observer_params[r, :, L.O_LAMBDA0 : L.O_LAMBDA2 + 1] = c.observer.lambdas
        initial_state[r, :, 0] = cfg._per_joint("plant.q0", c.plant.q0, n)
        initial_state[r, :, 1] = cfg._per_joint("plant.qdot0", c.plant.qdot0, n)
    return KernelArgs(
        _structure_array(first),
        first.n_steps,
        float(first.dt),
        plant_params,
        run_params,
        run_ints,
        joint_gains,
        observer_params,
        initial_state,
        memory_coeffs,
        _n_records(first),
        trajectory_params,
    )


def call_kernel(args: KernelArgs, stop_flag: np.ndarray | None = None, outputs=None):
    """Run the batch kernel on packed arrays in this thread; returns (metrics, status, t_stop,
    timeseries). ``stop_flag`` (int64, shape (1,)): default a fresh zero flag."""
    outputs = args.allocate_outputs() if outputs is None else outputs
    run_batch(
        args.structure,
        args.n_steps,
        args.h,
        args.plant_params,
        args.run_params,
        args.run_ints,
        args.joint_gains,
        args.observer_params,
        args.initial_state,
        args.trajectory_params,
        args.memory_coeffs,
        *outputs,
        np.zeros(1, dtype=np.int64) if stop_flag is None else stop_flag,
    )
    return outputs


def _kernel_in_worker(args: KernelArgs, outputs, threads: int):
    # Numba's thread count is per thread: set it where the kernel is called.
    numba.set_num_threads(threads)
    call_kernel(args, stop.FLAG, outputs)


def _need(args: KernelArgs, r: int) -> str:
    need = args.history_bytes(r)
    return (
        f"{need / 2**30:.3g} GiB of fractional-memory history and GL weights "
        f"for {args.n_steps} steps"
    )


def check_slots(args: KernelArgs, status, t_stop, stopped: bool) -> list[tuple[str, str]]:
    """``(status name, message)`` of every slot after a kernel call (model §2).

    A slot still NOT_RUN was interrupted before it started (after a stop request) or failed
    (no stop: its per-run buffers could not be allocated, an error Numba drops on a ``prange``
    worker); a slot that says OK but did not reach T failed.
    """
    T = args.n_steps * args.h
    out = []
    for j in range(status.shape[0]):
        code = int(status[j])
        ts = float(t_stop[j])
        if code == L.STATUS_NOT_RUN:
            if stopped:
                out.append(("interrupted", "interrupted before it started"))
                continue
            out.append(
                (
                    "failed",
                    "the run did not start: the kernel could not allocate its per-run buffers "
                    f"({_need(args, j)})",
                )
            )
        elif code == L.STATUS_OK and not (math.isfinite(ts) and math.isclose(ts, T)):
            out.append(
                ("failed", f"the kernel reported ok but stopped at t = {ts:g} s of T = {T:g} s")
            )
        elif code == L.STATUS_INTERRUPTED:
            out.append(("interrupted", f"interrupted at t = {ts:g} s"))
        elif code in (L.STATUS_OK, L.STATUS_DIVERGED):
            out.append((L.STATUS_NAMES[code], ""))
        else:
            out.append(("failed", f"the kernel wrote an unknown status code {code}"))
    return out


def ensure_compiled() -> CompileInfo:
    """Compile (or load from Numba's cache) the batch kernel once per process, timed."""
    global _compile_info
    if _compile_info is None:
        hits_before = sum(run_batch.stats.cache_hits.values())
        start = time.perf_counter()
        call_kernel(kernel_args([cfg.RunConfig(T=1e-3, output=cfg.OutputConfig(timeseries=False))]))
        seconds = time.perf_counter() - start
        from_cache = sum(run_batch.stats.cache_hits.values()) > hits_before
        _compile_info = CompileInfo(seconds, from_cache)
        log.debug(
            "kernel ready in %.2f s (%s)",
            seconds,
            "loaded from cache" if from_cache else "compiled",
        )
    return _compile_info


def _validate_all(configs: Iterable[cfg.RunConfig]) -> list[cfg.RunConfig]:
    configs = list(configs)
    for index, c in enumerate(configs):
        try:
            cfg.validate(c)
        except cfg.ConfigError as err:
            if len(configs) == 1:
                raise
            raise cfg.ConfigError(f"configs[{index}].{err.field}", err.value, err.allowed) from None
    return configs


def _chunks(indices: list[int], bytes_per_run: int) -> Iterable[list[int]]:
    size = (
        max(1, TIMESERIES_CHUNK_BYTES // max(1, bytes_per_run)) if bytes_per_run else len(indices)
    )
    for start in range(0, len(indices), size):
        yield indices[start : start + size]


def _unfinished(config: cfg.RunConfig, status: str, message: str) -> Result:
    n = config.n_joints
    return Result(
        config, status, float("nan"), np.full((n, met.N_METRICS), np.nan), message=message
    )


def _run_chunk(configs: list[cfg.RunConfig], threads: int) -> list[Result]:
    """One kernel call over ``configs`` (one structure), in a worker thread; every slot checked.

    A chunk whose outputs cannot be allocated, or whose kernel call raises (Numba raises a
    lone run's allocation error as ``SystemError``), is retried run by run, so that one run
    that cannot run is one ``failed`` result and the others still run.
    """
    if stop.requested() is not None:
        return [_unfinished(c, "interrupted", "interrupted before it started") for c in configs]
    start = time.perf_counter()
    args = kernel_args(configs)
    try:
        outputs = args.allocate_outputs()
    except MemoryError as err:
        if len(configs) > 1:
            return [r for c in configs for r in _run_chunk([c], threads)]
        need = args.n_records * configs[0].n_joints * len(L.SIGNAL_NAMES) * 8
        return [
            _unfinished(
                configs[0],
                "failed",
                f"could not allocate its time series ({need / 2**30:.3g} GiB; "
                f"output=summary or a larger output.decimation needs less): {err}",
            )
        ]
    try:
        stop.run_in_thread(_kernel_in_worker, args, outputs, threads)
    except Exception as err:
        if len(configs) > 1:
            return [r for c in configs for r in _run_chunk([c], threads)]
        return [
            _unfinished(
                configs[0],
                "failed",
                f"the run could not run: the kernel call raised {type(err).__name__} "
                f"({err}); its per-run buffers need {_need(args, 0)}",
            )
        ]
    metrics, status, t_stop, series = outputs
    wall = (time.perf_counter() - start) / len(configs)
    first = configs[0]
    t = (np.arange(args.n_records) * int(first.output.decimation)) * args.h
    checked = check_slots(args, status, t_stop, stop.requested() is not None)
    return [
        Result(
            config=c,
            status=name,
            t_stop=float(t_stop[j]),
            metrics=metrics[j],
            t=t if first.output.timeseries else None,
            timeseries=series[j] if first.output.timeseries else None,
            wall_time=wall,
            message=message,
        )
        for j, (c, (name, message)) in enumerate(zip(configs, checked, strict=True))
    ]


def simulate_batch(
    configs: Sequence[cfg.RunConfig],
    threads: int | None = None,
    *,
    memory_budget: int | None = None,
) -> BatchResult:
    """Simulate many runs, in parallel over the batch.

    Parameters
    ----------
    configs : sequence of RunConfig
        Every config is validated before any work starts; runs with the same structure share
        one kernel call.
    threads : int, optional
        Numba threads to use (default: all).
    memory_budget : int, optional
        Bytes the call may use (default: 80 % of the machine's available memory); a run or a
        call estimated above it is refused before anything is allocated (:mod:`aofstsm.budget`).

    Returns
    -------
    BatchResult
        One :class:`Result` per config, in input order.
    """
    configs = _validate_all(configs)
    if not configs:
        return BatchResult([])
    live = threads if isinstance(threads, int) and threads > 0 else numba.get_num_threads()
    problem = budget.call_problem(configs, live, memory_budget)
    if problem is not None:
        raise cfg.ConfigError(*problem)
    budget.warn_if_slow(configs, live)
    ensure_compiled()
    previous_threads = numba.get_num_threads()
    if threads is not None:
        if not (isinstance(threads, int) and 1 <= threads <= numba.config.NUMBA_NUM_THREADS):
            raise cfg.ConfigError(
                "threads", threads, f"an integer 1 <= threads <= {numba.config.NUMBA_NUM_THREADS}"
            )
    results: list[Result | None] = [None] * len(configs)
    groups: dict[tuple, list[int]] = {}
    for index, c in enumerate(configs):
        groups.setdefault(structure_key(c), []).append(index)
    with stop.signals() as outermost:
        for indices in groups.values():
            first = configs[indices[0]]
            bytes_per_run = _n_records(first) * first.n_joints * len(L.SIGNAL_NAMES) * 8
            for chunk in _chunks(indices, bytes_per_run):
                if threads is not None:
                    n_threads = threads
                else:
                    # prange spreads runs, not steps: a lone run gains nothing from more
                    # threads (the batch table of benchmarks/README.md, 1 run: efficiency 0.5),
                    # so it does not wake the thread pool.
                    n_threads = 1 if len(chunk) == 1 else previous_threads
                chunk_configs = [configs[i] for i in chunk]
                for i, result in zip(chunk, _run_chunk(chunk_configs, n_threads), strict=True):
                    results[i] = result
        signum = stop.requested()
    if signum is not None and outermost:
        raise stop.Interrupted(signum, BatchResult(results))
    return BatchResult(results)


def simulate(
    config: cfg.RunConfig | None = None, *, memory_budget: int | None = None, **changes
) -> Result:
    """Simulate one run.

    Parameters
    ----------
    config : RunConfig, optional
        Defaults to the paper's SF AOFSTSM run (:class:`RunConfig`).
    **changes
        Dotted-path overrides applied to ``config``, e.g. ``simulate(**{"controller.beta": 0.5})``
        or, for top-level fields, ``simulate(T=2.0)``.
    memory_budget : int, optional
        Bytes the run may use (see :func:`simulate_batch`).
    """
    config = cfg.RunConfig() if config is None else config
    if changes:
        config = cfg.replace(config, **changes)
    return simulate_batch([config], memory_budget=memory_budget)[0]
