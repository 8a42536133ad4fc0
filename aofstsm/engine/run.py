"""Engine: validated configs → kernel arrays → kernel → result objects.

:func:`simulate` runs one config, :func:`simulate_batch` many; both validate every config before
anything is compiled, group the runs that share a structure (plant/controller/observer kinds,
dt, T, outputs) and call the batch kernel of the group's members (generated from
:mod:`aofstsm.kernels.loop_template` by :mod:`aofstsm.kernels.codegen`) per group,
so a batch of 1 and a batch of 10,000 go through the same code.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numba
import numpy as np

from aofstsm import family
from aofstsm import metrics as met
from aofstsm.config import tree as cfg
from aofstsm.engine import budget, stop
from aofstsm.engine.result import BatchResult, Result
from aofstsm.fractional import memory_code, oustaloup_coeffs, oustaloup_terms
from aofstsm.fractional.soe import soe_coeffs
from aofstsm.kernels import batch, codegen, precompile
from aofstsm.kernels import layout as L
from aofstsm.noise import noise_sigma
from aofstsm.plants import _nonideal

log = logging.getLogger("aofstsm")

#: Time series above this many bytes per kernel call are split into chunks.
TIMESERIES_CHUNK_BYTES = 1 << 30


@dataclass(frozen=True)
class CompileInfo:
    """How the kernel became ready in this process."""

    seconds: float
    from_cache: bool


#: How each member set's kernel became ready in this process (first call measured).
_compile_info: dict = {}


def plant_row(plant: cfg.PlantConfig) -> np.ndarray:
    """The plant's parameter row: its member's declared PARAMS, their (n, P) block flattened
    joint by joint (:mod:`aofstsm.family`'s plant contract), else its ``pack`` (layouts in
    :mod:`aofstsm.plants.two_link` and :mod:`aofstsm.plants.serial`)."""
    member = family.resolve("plant", plant.kind)
    config = cfg.RunConfig(plant=plant)
    if hasattr(member, "PARAMS"):
        return _declared_rows("plant", member, plant, config.n_joints).ravel()
    return member.pack(config)


def _declared_rows(name: str, member, group, n: int) -> np.ndarray:
    """The (n, P) block of a member's declared PARAMS, from its config group ``name``."""
    builtin = family.is_builtin(name, family.kind_of(name, group))
    source = family.member_source(member, group, builtin)
    return family.pack_params(member.PARAMS, source, f"{name}.params.", n)


def observer_rows(c: cfg.RunConfig) -> np.ndarray:
    """The run's (n, P) observer block: its member's declared PARAMS, else its ``pack``."""
    member = family.resolve("observer", c.observer.feedback)
    if hasattr(member, "PARAMS"):
        return _declared_rows("observer", member, c.observer, c.n_joints)
    return member.pack(c.observer, c.n_joints)


def _kernel_plant_row(c: cfg.RunConfig, extended: bool) -> np.ndarray:
    """The plant row a kernel reads: the member's own, or for a kernel that holds a plant
    non-ideality the row extended with the payload's row, the pulse and the friction
    (:mod:`aofstsm.plants._nonideal`'s layout, docs/model.md §14)."""
    row = plant_row(c.plant)
    if not extended:
        return row
    member = family.resolve("plant", c.plant.kind)
    # A plant without with_payload has payload_mass 0 (validated): its loaded row is its own.
    with_payload = getattr(member, "with_payload", None)
    loaded = row if with_payload is None else with_payload(row, float(c.plant.payload_mass))
    return _nonideal.extend_row(row, loaded, c.plant, c.n_joints)


def trajectory_rows(c: cfg.RunConfig) -> np.ndarray:
    """The run's (n, K) trajectory block (its member's ``pack``, or its declared PARAMS)."""
    tr = c.trajectory
    member = family.resolve("trajectory", tr.kind)
    if hasattr(member, "PARAMS"):
        return _declared_rows("trajectory", member, tr, c.n_joints)
    return member.pack(tr, c.n_joints)


def controller_rows(c: cfg.RunConfig) -> np.ndarray:
    """The run's (n, P) controller block, from its member's declared PARAMS."""
    ct = c.controller
    member = family.resolve("controller", ct.kind)
    builtin = family.is_builtin("controller", ct.kind)
    source = family.member_source(member, ct, builtin)
    prefix = "controller." if builtin else "controller.params."
    return family.pack_params(member.PARAMS, source, prefix, c.n_joints)


#: The plant's non-idealities, as :func:`aofstsm.plants._nonideal.flags` gives them.
_EXTRAS = ("friction", "payload", "pulse")


def members(c: cfg.RunConfig) -> codegen.Members:
    """The compile-time choices of ``c``'s own kernel."""
    return codegen.Members(
        controller=(c.controller.kind,),
        observer=(c.observer.feedback,),
        trajectory=c.trajectory.kind,
        plant=c.plant.kind,
        memory=memory_code(c.memory.kind, c.memory.definition),
        actuator=c.actuator.kind,
        sensor=c.sensor.kind,
        held=cfg.control_substeps(c) > 1,
        **dict(zip(_EXTRAS, _nonideal.flags(c.plant, c.n_joints), strict=True)),
    )


def union_members(configs: Iterable[cfg.RunConfig]) -> dict[tuple, codegen.Members]:
    """Per (trajectory, plant, memory kind, actuator, sensor), one kernel holding every
    controller and observer the configs use: a study or sweep compiles one kernel per such
    choice, not one per controller × observer (each compile costs about as much as the whole
    step loop)."""
    found: dict[tuple, tuple[set, set]] = {}
    for c in configs:
        m = members(c)
        ctrl, obs = found.setdefault(m.fixed(), (set(), set()))
        ctrl.add(c.controller.kind)
        obs.add(c.observer.feedback)
    return {
        key: codegen.Members(tuple(sorted(ctrl)), tuple(sorted(obs)), *key)
        for key, (ctrl, obs) in found.items()
    }


def plan_kernels(configs: Iterable[cfg.RunConfig]) -> None:
    """Announce the runs a process will simulate (in several calls, e.g. a study's parts): each
    later call uses the one kernel per (trajectory, plant, memory kind) covering them all, and
    kernels not in the cache start compiling now, in parallel
    (:mod:`aofstsm.kernels.precompile`). A kernel compiling ahead (:func:`foresee_kernels`)
    for a cover that is not one of these is stopped."""
    configs = list(configs)
    kernels = union_members(configs)
    for kernel in kernels.values():
        codegen.plan(kernel)
    precompile.keep_only(_precompile(configs, kernels))


def foresee_kernels(configs: Sequence[cfg.RunConfig], before: dict) -> dict:
    """While a study is being expanded, part by part (``configs``: the runs of its parts so
    far; ``before``: what the previous call returned, ``{}`` at first): a kernel whose cover
    the last part left as it was starts compiling now, in a child (this process has nothing
    to compile yet, and expanding a study's parts takes seconds). Returns the covers so far.
    :func:`plan_kernels`, with every part, keeps those children whose kernel it plans."""
    covers = union_members(configs)
    stable = {key: m for key, m in covers.items() if before.get(key) == m}
    if stable:
        _precompile([c for c in configs if members(c).fixed() in stable], stable, first=False)
    return covers


def _precompile(configs, kernels: dict[tuple, codegen.Members], first: bool = True) -> dict:
    """Start the background compiles of ``kernels`` (the covers a call will use), each with
    one of ``configs`` that runs on it (``first``: but the first, compiled here); returns
    {kernel: its example}."""
    examples: dict[codegen.Members, cfg.RunConfig] = {}
    for c in configs:
        m = members(c)
        examples.setdefault(codegen.loaded_cover(kernels[m.fixed()]), c)
    precompile.start(examples, first_here=first)
    return examples


def structure_key(c: cfg.RunConfig) -> tuple:
    """What runs must share to go into one kernel call."""
    return (
        c.plant.kind,
        c.n_joints,
        c.trajectory.kind,
        c.controller.kind,
        c.observer.feedback,
        c.observer.discretization,
        c.actuator.kind,
        c.sensor.kind,
        cfg.control_substeps(c),
        _nonideal.flags(c.plant, c.n_joints),
        c.memory.kind,
        c.memory.definition,
        c.memory.soe_terms if c.memory.kind == "soe" else 0,
        c.memory.oustaloup_order if c.memory.kind == "oustaloup" else 0,
        float(c.dt),
        c.n_steps,
        bool(c.output.timeseries),
        int(c.output.decimation),
    )


def _structure_array(c: cfg.RunConfig, kernel: codegen.Members) -> np.ndarray:
    s = np.zeros(len(L.STRUCTURE_NAMES), dtype=np.int64)
    # "shifted_both" shifts x_0 off before both operators in the step loop; Caputo's derivative
    # is a variant of the memory kind (fractional.gl.memory_code).
    s[L.K_CAPUTO] = 1 if c.memory.definition == "shifted_both" else 0
    s[L.K_DECIMATION] = int(c.output.decimation)
    s[L.K_CONTROLLER] = kernel.controller.index(c.controller.kind)
    s[L.K_OBSERVER] = kernel.observer.index(c.observer.feedback)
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
    controller_params: np.ndarray
    observer_params: np.ndarray
    actuator_params: np.ndarray
    sensor_params: np.ndarray
    initial_state: np.ndarray
    memory_coeffs: np.ndarray
    n_records: int
    trajectory_params: np.ndarray
    members: codegen.Members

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


def kernel_args(
    configs: Sequence[cfg.RunConfig], kernel: codegen.Members | None = None
) -> KernelArgs:
    """Pack validated configs of one structure into kernel arrays, for the kernel of ``kernel``
    (default: the first config's own members)."""
    first = configs[0]
    kernel = members(first) if kernel is None else kernel
    n = first.n_joints
    B = len(configs)
    extended = kernel.friction or kernel.payload or kernel.pulse
    plant_params = np.empty((B, _kernel_plant_row(first, extended).size))
    blocks = [trajectory_rows(c) for c in configs]
    trajectory_params = np.zeros((B, n, max(b.shape[1] for b in blocks)))
    run_params = np.empty((B, len(L.RUN_PARAM_NAMES)))
    run_ints = np.empty((B, len(L.RUN_INT_NAMES)), dtype=np.int64)
    cblocks = [controller_rows(c) for c in configs]
    controller_params = np.zeros((B, n, max(b.shape[1] for b in cblocks)))
    oblocks = [observer_rows(c) for c in configs]
    observer_params = np.zeros((B, n, max(b.shape[1] for b in oblocks)))
    actuator = family.resolve("actuator", first.actuator.kind)
    actuator_params = np.stack([actuator.pack(c.actuator, n) for c in configs])
    sensor = family.resolve("sensor", first.sensor.kind)
    sensor_params = np.stack([sensor.pack(c.sensor, n) for c in configs])
    initial_state = np.empty((B, n, 2))
    caputo = first.memory.definition == "caputo"
    n_coeffs = 2 * first.memory.soe_terms + (1 if caputo else 0)
    if first.memory.kind == "oustaloup":
        n_coeffs = 2 * oustaloup_terms(first.memory.oustaloup_order)
    elif first.memory.kind != "soe":
        n_coeffs = 0
    memory_coeffs = np.zeros((B, n_coeffs))
    for r, c in enumerate(configs):
        plant_params[r] = _kernel_plant_row(c, extended)
        trajectory_params[r, :, : blocks[r].shape[1]] = blocks[r]
        ct = c.controller
        controller_params[r, :, : cblocks[r].shape[1]] = cblocks[r]
        observer_params[r, :, : oblocks[r].shape[1]] = oblocks[r]
        run_params[r, L.R_BETA] = ct.beta
        run_params[r, L.R_NOISE_SIGMA] = (
            noise_sigma(c.noise.power, c.noise.sample_time) if c.noise.power > 0 else 0.0
        )
        run_params[r, L.R_TRANSIENT] = cfg.transient_of(c)
        run_params[r, L.R_CONVERGENCE_TOL] = c.metrics.convergence_tol
        run_params[r, L.R_DIVERGENCE_BOUND] = c.metrics.divergence_bound
        run_params[r, L.R_PAYLOAD_TIME] = c.plant.payload_time
        run_params[r, L.R_PULSE_START] = c.plant.pulse_start
        run_params[r, L.R_PULSE_END] = c.plant.pulse_start + c.plant.pulse_duration
        run_params[r, L.R_CHATTERING_CUTOFF] = cfg.chattering_cutoff_of(c)
        run_ints[r, L.I_WINDOW] = budget.window_length(c)  # clamped to the steps
        run_ints[r, L.I_NOISE_HOLD] = int(round(c.noise.sample_time / c.dt))
        run_ints[r, L.I_SEED] = c.seed
        run_ints[r, L.I_SOE_EXACT] = c.memory.soe_exact
        run_ints[r, L.I_SUBSTEPS] = cfg.control_substeps(c)
        if c.memory.kind == "soe":
            # Cached: a batch fits once per distinct (α, N, K, M); the memory runs at h_c.
            memory_coeffs[r] = soe_coeffs(
                float(ct.beta),
                cfg.n_control(c),
                int(c.memory.soe_exact),
                int(c.memory.soe_terms),
                caputo,
            )
        elif c.memory.kind == "oustaloup":
            m = c.memory
            # The filters are discretised at the memory's own period, h_c (docs/model.md §13).
            memory_coeffs[r] = oustaloup_coeffs(
                ct.beta,
                cfg.control_substeps(c) * float(c.dt),
                int(m.oustaloup_order),
                float(m.oustaloup_low),
                float(m.oustaloup_high),
                float(m.oustaloup_lowpass),
            )
        initial_state[r, :, 0] = cfg._per_joint("plant.q0", c.plant.q0, n)
        initial_state[r, :, 1] = cfg._per_joint("plant.qdot0", c.plant.qdot0, n)
    return KernelArgs(
        _structure_array(first, kernel),
        first.n_steps,
        float(first.dt),
        plant_params,
        run_params,
        run_ints,
        controller_params,
        observer_params,
        actuator_params,
        sensor_params,
        initial_state,
        memory_coeffs,
        _n_records(first),
        trajectory_params,
        kernel,
    )


def code_of(c: cfg.RunConfig) -> str:
    """The ``code`` a run of ``c`` would record now (:func:`aofstsm.kernels.codegen.code`)."""
    return codegen.code(members(c))


def kernel_for(args: KernelArgs):
    """The step loop of ``args``'s member set (generated and compiled or loaded once): its
    module's ``simulate_run``, one call per run (:mod:`aofstsm.kernels.batch`)."""
    return codegen.kernel(args.members).simulate_run


def call_kernel(
    args: KernelArgs,
    stop_flag: np.ndarray | None = None,
    outputs=None,
    threads: int | None = None,
    errors: dict | None = None,
):
    """Run the kernel on packed arrays, from this thread; returns (metrics, status, t_stop,
    timeseries).

    ``stop_flag`` (int64, shape (1,)): set ``stop_flag[0] = 1`` from another thread to stop the
    runs (each polls it every ``layout.STOP_POLL_STEPS`` steps; the kernel releases the GIL);
    default a fresh zero flag. ``threads``: how many runs at once (default Numba's thread
    count of this thread). A run whose call raises (its per-run buffers could not be allocated)
    keeps its NOT_RUN slots; its error goes into ``errors`` when given, else the first such
    error is raised after every other run has run.
    """
    outputs = args.allocate_outputs() if outputs is None else outputs
    if stop_flag is None:
        stop_flag = np.zeros(1, dtype=np.int64)
    arrays = (
        args.structure,
        args.n_steps,
        args.h,
        args.plant_params,
        args.run_params,
        args.run_ints,
        args.controller_params,
        args.observer_params,
        args.actuator_params,
        args.sensor_params,
        args.initial_state,
        args.trajectory_params,
        args.memory_coeffs,
        *outputs,
        stop_flag,
    )
    n_runs = args.initial_state.shape[0]
    threads = numba.get_num_threads() if threads is None else threads
    raised = batch.run_batch(kernel_for(args), n_runs, arrays, threads)
    if errors is not None:
        errors.update(raised)
    elif raised:
        raise raised[min(raised)]
    return outputs


def _need(config: cfg.RunConfig) -> str:
    parts = budget.run_bytes(config)
    need = parts["history"] + parts["window"]
    return (
        f"{need / 2**30:.3g} GiB of fractional-memory history and GL weights "
        f"for {config.n_steps} steps"
    )


def check_slots(args: KernelArgs, configs, status, t_stop, stopped: bool) -> list[tuple[str, str]]:
    """``(status name, message)`` of every slot after a kernel call (model §2).

    A slot still NOT_RUN was interrupted before it started (after a stop request) or failed
    (no stop: its per-run buffers could not be allocated); a slot that says OK but did not
    reach T failed.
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
                    f"({_need(configs[j])})",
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


def _kernel_cache_counts(args: KernelArgs) -> tuple[int, int]:
    """Numba's (cache hits, cache misses) so far for ``args``'s kernel."""
    stats = kernel_for(args).stats
    return sum(stats.cache_hits.values()), sum(stats.cache_misses.values())


def ensure_compiled(
    config: cfg.RunConfig | None = None, kernel: codegen.Members | None = None
) -> CompileInfo:
    """Compile (or load from Numba's cache) the kernel of ``config``'s members (or ``kernel``,
    a union holding them), timed once per process. Without a config: the first kernel this
    process made ready, else the paper run's."""
    if config is None:
        if _compile_info:
            return next(iter(_compile_info.values()))
        config = cfg.RunConfig()
    key = members(config) if kernel is None else kernel
    if key not in _compile_info:
        with stop.compiling():  # a stop requested meanwhile waits for the compile, and says so
            precompile.wait(key)  # a child compiling it: then it loads from the cache
            tiny = config.replace(T=config.dt, output=cfg.OutputConfig(timeseries=False))
            args = kernel_args([tiny], key)
            hits_before, _ = _kernel_cache_counts(args)
            start = time.perf_counter()
            try:
                call_kernel(args)
            except numba.core.errors.NumbaError as err:
                if family.debug():
                    raise
                raise _compile_error(err, key) from None
        seconds = time.perf_counter() - start
        hits, _ = _kernel_cache_counts(args)
        _compile_info[key] = CompileInfo(seconds, hits > hits_before)
        log.debug(
            "kernel %s ready in %.2f s (%s)",
            key,
            seconds,
            "loaded from cache" if hits > hits_before else "compiled",
        )
    return _compile_info[key]


def _config_list(configs) -> list[cfg.RunConfig]:
    """``simulate_batch``'s argument as a list, or a TypeError that names it and what it takes."""
    accepts = "a sequence (list, tuple, generator) of RunConfig"
    if isinstance(configs, cfg.RunConfig):
        raise TypeError(
            f"simulate_batch: configs is a single RunConfig: it takes {accepts} "
            "(simulate(config) runs one)"
        )
    if (
        configs is None
        or isinstance(configs, (str, bytes, dict))
        or not isinstance(configs, Iterable)
    ):
        raise TypeError(
            f"simulate_batch: configs = {configs!r:.80} ({type(configs).__name__}) is not "
            f"allowed: it takes {accepts}"
        )
    configs = list(configs)
    for index, c in enumerate(configs):
        if not isinstance(c, cfg.RunConfig):
            raise TypeError(
                f"simulate_batch: configs[{index}] = {c!r:.80} ({type(c).__name__}) is not a "
                f"RunConfig: it takes {accepts}"
            )
    return configs


def _compile_error(err: Exception, kernel: codegen.Members) -> cfg.ConfigError:
    """A kernel that Numba cannot compile, said in one line naming the member's file and line
    and the contract rule it breaks (:func:`aofstsm.family.explain_compile_error`)."""
    chosen = [("controller", k) for k in kernel.controller]
    chosen += [("observer", k) for k in kernel.observer]
    chosen += [("trajectory", kernel.trajectory), ("plant", kernel.plant)]
    chosen += [("actuator", kernel.actuator), ("sensor", kernel.sensor)]
    fam, kind, line = family.explain_compile_error(err, chosen)
    key = "observer.feedback" if fam == "observer" else f"{fam}.kind"
    return cfg.ConfigError(key, kind, f"its kernel does not compile: {line} ({family.DEBUG_HINT})")


#: Union kernels that did not compile in this process (one of their members breaks its
#: contract): their groups use their own members' kernels instead.
_uncompilable: set = set()


def _compiled_kernel(config: cfg.RunConfig, kernel: codegen.Members) -> codegen.Members:
    """``kernel`` compiled, or when it holds a member that does not compile and ``config``'s
    own members differ, the kernel of ``config``'s own members: one bad member then fails only
    the runs that use it. Raises the ConfigError of :func:`_compile_error`."""
    own = members(config)
    if kernel in _uncompilable and kernel != own:
        kernel = own
    try:
        ensure_compiled(config, kernel)
        return kernel
    except cfg.ConfigError:
        if kernel == own:
            raise
        _uncompilable.add(kernel)
    ensure_compiled(config, own)
    return own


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


#: The message of a run a stop request came before.
NOT_STARTED = "interrupted before it started"


def _unfinished(config: cfg.RunConfig, status: str, message: str) -> Result:
    n = config.n_joints
    return Result(
        config, status, float("nan"), np.full((n, met.N_METRICS), np.nan), message=message
    )


def _run_chunk(
    configs: list[cfg.RunConfig], threads: int, kernel: codegen.Members | None = None
) -> list[Result]:
    """One kernel call over ``configs`` (one structure), in a worker thread; every slot checked.

    A chunk whose arrays cannot be packed or whose outputs cannot be allocated is retried run
    by run, so that one run that cannot run is one ``failed`` result and the others still run;
    a run whose own buffers cannot be allocated fails alone (Numba raises it as
    ``SystemError`` or ``MemoryError``, :func:`call_kernel` keeps it per run).
    """
    if stop.requested() is not None:
        return [_unfinished(c, "interrupted", "interrupted before it started") for c in configs]
    start = time.perf_counter()
    try:
        args = kernel_args(configs, kernel)
    except MemoryError as err:  # the SOE fit's weights of a very long run, say
        if len(configs) > 1:
            return [r for c in configs for r in _run_chunk([c], threads, kernel)]
        return [_unfinished(configs[0], "failed", f"could not pack the run's arrays: {err}")]
    try:
        outputs = args.allocate_outputs()
    except MemoryError as err:
        if len(configs) > 1:
            return [r for c in configs for r in _run_chunk([c], threads, kernel)]
        need = args.n_records * configs[0].n_joints * len(L.SIGNAL_NAMES) * 8
        return [
            _unfinished(
                configs[0],
                "failed",
                f"could not allocate its time series ({need / 2**30:.3g} GiB; "
                f"output=summary or a larger output.decimation needs less): {err}",
            )
        ]
    errors: dict[int, Exception] = {}
    try:
        stop.run_in_thread(call_kernel, args, stop.FLAG, outputs, threads, errors)
    except Exception as err:
        if len(configs) > 1:
            return [r for c in configs for r in _run_chunk([c], threads, kernel)]
        return [
            _unfinished(
                configs[0],
                "failed",
                f"the run could not run: the kernel call raised {type(err).__name__} "
                f"({err}); its per-run buffers need {_need(configs[0])}",
            )
        ]
    metrics, status, t_stop, series = outputs
    wall = (time.perf_counter() - start) / len(configs)
    first = configs[0]
    t = (np.arange(args.n_records) * int(first.output.decimation)) * args.h
    checked = check_slots(args, configs, status, t_stop, stop.requested() is not None)
    code = codegen.code(members(first))  # one chunk, one structure: one member set
    for j, err in errors.items():
        checked[j] = (
            "failed",
            f"the run could not run: the kernel call raised {type(err).__name__} ({err}); "
            f"its per-run buffers need {_need(configs[j])}",
        )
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
            code=code,
        )
        for j, (c, (name, message)) in enumerate(zip(configs, checked, strict=True))
    ]


def simulate_batch(
    configs: Sequence[cfg.RunConfig],
    threads: int | None = None,
    *,
    memory_budget: int | None = None,
    _strict: bool = False,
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
        call estimated above it is refused before anything is allocated
        (``aofstsm.engine.budget``).

    Returns
    -------
    BatchResult
        One [`Result`][aofstsm.engine.result.Result] per config, in input order. The runs of a
        kernel that Numba cannot compile (a member breaking its contract) are ``failed``, their
        message naming the member's file and line; the other runs still run.

    Raises
    ------
    TypeError
        ``configs`` is not an iterable of RunConfig (None, a single RunConfig, a dict, ...).
    ConfigError
        A config, the thread count or the call's memory is out of range.
    """
    configs = _config_list(configs)
    configs = _validate_all(configs)
    if not configs:
        return BatchResult([])
    live = threads if isinstance(threads, int) and threads > 0 else numba.get_num_threads()
    problem = budget.call_problem(configs, live, memory_budget)
    if problem is not None:
        raise cfg.ConfigError(*problem)
    budget.warn_if_slow(configs, live)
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
    kernels = union_members(configs)
    if len(groups) > 1:
        _precompile(configs, kernels)
    with stop.signals() as outermost:
        for indices in groups.values():
            first = configs[indices[0]]
            if stop.requested() is not None:  # no compile starts once a stop is asked for
                for i in indices:
                    results[i] = _unfinished(configs[i], "interrupted", NOT_STARTED)
                continue
            m = members(first)
            kernel = codegen.loaded_cover(kernels[m.fixed()])
            try:
                kernel = _compiled_kernel(first, kernel)
            except cfg.ConfigError as err:  # a member Numba cannot compile (_compile_error)
                if _strict:
                    raise
                # The group's runs are flagged, naming the cause; the other groups still run.
                for i in indices:
                    results[i] = _unfinished(configs[i], "failed", str(err))
                continue
            bytes_per_run = _n_records(first) * first.n_joints * len(L.SIGNAL_NAMES) * 8
            for chunk in _chunks(indices, bytes_per_run):
                # A lone run goes on the calling thread (kernels/batch.py): more threads gain
                # nothing, runs are not split over threads.
                n_threads = threads if threads is not None else previous_threads
                chunk_configs = [configs[i] for i in chunk]
                chunk_results = _run_chunk(chunk_configs, n_threads, kernel)
                for i, result in zip(chunk, chunk_results, strict=True):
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
        Defaults to the paper's SF AOFSTSM run ([`RunConfig`][aofstsm.config.tree.RunConfig]).
    **changes
        Dotted-path overrides applied to ``config``, e.g. ``simulate(**{"controller.beta": 0.5})``
        or, for top-level fields, ``simulate(T=2.0)``.
    memory_budget : int, optional
        Bytes the run may use (see [`simulate_batch`][aofstsm.simulate_batch]).

    Raises
    ------
    ConfigError
        For an invalid config, or a member whose kernel Numba cannot compile (naming the
        member's file and line; ``AOFSTSM_DEBUG=1`` raises Numba's own error instead).
    """
    config = cfg.RunConfig() if config is None else config
    if changes:
        config = cfg.replace(config, **changes)
    return simulate_batch([config], memory_budget=memory_budget, _strict=True)[0]
