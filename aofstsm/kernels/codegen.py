"""One kernel module per member set, written from the template and compiled with Numba's cache.

Why generated source: in Numba 0.6x a jitted function passed as an argument or closed over
defeats ``cache=True``, and Numba's cache does not notice an edit in any file but the cached
function's own. A module whose imports name the chosen members caches like any other, so
:func:`kernel` writes ``aofstsm_kernel_<key>.py`` from :mod:`aofstsm.kernels.loop_template` into
the kernel directory, where ``<key>`` hashes the generated source and everything its code can
reach: every module it imports, transitively, and the toolchain's versions
(:func:`aofstsm.kernels.cache.code_digest`). An edit to any of them (a helper a member imports
from another file, a user's member and its own helpers) or an upgrade gives a new file name,
hence a fresh compile; an unchanged set loads from Numba's cache in a new process. Only the
members a call uses are compiled.

The kernel directory (:func:`aofstsm.kernels.cache.kernel_dir`) is ``$AOFSTSM_KERNEL_DIR``, else
``$NUMBA_CACHE_DIR/aofstsm_kernels``, else ``~/.cache/aofstsm/kernels`` (``$XDG_CACHE_HOME``
honoured), created 0700; with none usable the kernel compiles in memory, uncached.
"""

from __future__ import annotations

import hashlib
import json
import linecache
import os
import pathlib
import re
import sys
import tempfile
import threading
import types
from dataclasses import asdict, dataclass

from aofstsm import family
from aofstsm.kernels import cache
from aofstsm.kernels import layout as L

_TEMPLATE = pathlib.Path(__file__).with_name("loop_template.py")
#: The first line of every kernel module: its members, for ``aofstsm-kernels list``.
HEADER = "# aofstsm kernel: "

_lock = threading.Lock()
_modules: dict[str, object] = {}


@dataclass(frozen=True)
class Members:
    """The compile-time choices of one kernel: the controllers and observers it holds (a run picks
    one by its index, ``structure[K_CONTROLLER]``), its trajectory, plant, memory kind, actuator
    and sensor."""

    controller: tuple[str, ...]
    observer: tuple[str, ...]
    trajectory: str
    plant: str
    memory: int
    actuator: str = "ideal"
    sensor: str = "ideal"
    #: Whether the control period is a multiple m > 1 of dt (the torque held over m steps).
    held: bool = False
    #: The plant's non-idealities the kernel holds code for (docs/model.md §14): joint
    #: friction, a payload picked up at payload_time, an external torque pulse.
    friction: bool = False
    payload: bool = False
    pulse: bool = False

    def fixed(self) -> tuple:
        """The choices a kernel cannot hold several of (one per kernel)."""
        return (
            self.trajectory,
            self.plant,
            self.memory,
            self.actuator,
            self.sensor,
            self.held,
            self.friction,
            self.payload,
            self.pulse,
        )

    def covers(self, other: Members) -> bool:
        return (
            set(other.controller) <= set(self.controller)
            and set(other.observer) <= set(self.observer)
            and self.fixed() == other.fixed()
        )


_by_members: dict[Members, object] = {}


def kernel_dir() -> pathlib.Path | None:
    """The kernel directory (:func:`aofstsm.kernels.cache.kernel_dir`; None: compile in memory)."""
    return cache.kernel_dir()


def _block(text: str, name: str, lines: list[str], optional: bool = False) -> str:
    """Replace the template block ``name`` by ``lines`` (``pass`` if none, or nothing at all
    for an ``optional`` block: the ``model`` blocks leave other kernels' source as it was)."""
    pattern = re.compile(rf"^( *)# <{name}>\n.*?^ *# </{name}>\n", re.M | re.S)
    match = pattern.search(text)
    if match is None:
        raise RuntimeError(f"template block <{name}> not found")
    indent = match.group(1)
    body = "".join(f"{indent}{line}\n" for line in (lines or ([] if optional else ["pass"])))
    return text[: match.start()] + body + text[match.end() :]


_CONTROLLER_ARGS = (
    "p, state, e, edot, q_hat, qdot_hat, qddot_hat, qd_ddot, d_int, d_der, i, n, tau_prev, h"
)


def _chain(names, call, ret):
    """``if kind == 0: …`` over the members; the last one is the ``else`` (no fall-through)."""
    return _chain_values([call.format(j=j) for j in range(len(names))], "return " if ret else "")


def _dispatch(ctrls, obs, ctrl_mods, obs_mods) -> list[str]:
    lines = []
    for j, m in enumerate(ctrl_mods):
        lines.append(f"from {m} import init as controller_init_{j}  # noqa: E402")
        lines.append(f"from {m} import step as controller_step_{j}  # noqa: E402")
    for j, m in enumerate(obs_mods):
        for fn in ("advance", "estimate", "init"):
            lines.append(f"from {m} import {fn} as observer_{fn}_{j}  # noqa: E402")

    def fn(head, body):
        lines.extend(["", "", '@njit(inline="always")', head, *body])

    sizes = [f"({len(c.MEMORY)}, {len(c.STATE)})" for c in ctrls]
    fn("def controller_sizes(kind):", _chain_values(sizes))
    fn(
        "def controller_init(kind, p, state):",
        _chain(ctrls, "controller_init_{j}(p, state)", False),
    )
    fn(
        f"def controller_step(kind, {_CONTROLLER_ARGS}):",
        _chain(ctrls, f"controller_step_{{j}}({_CONTROLLER_ARGS})", True),
    )
    fn("def observer_size(kind):", _chain_values([str(int(o.STATE_SIZE)) for o in obs]))
    fn(
        "def observer_init(kind, p, state, y_i, qdot_i):",
        _chain(obs, "observer_init_{j}(p, state, y_i, qdot_i)", False),
    )
    fn(
        "def observer_estimate(kind, p, state, y_i, qdot_i, h):",
        _chain(obs, "observer_estimate_{j}(p, state, y_i, qdot_i, h)", True),
    )
    fn(
        "def observer_advance(kind, p, state, y_i, h):",
        _chain(obs, "observer_advance_{j}(p, state, y_i, h)", False),
    )
    return [*lines, "", ""]


def _chain_values(values, prefix="return "):
    lines = []
    for j, v in enumerate(values):
        if len(values) == 1:
            lines.append(f"    {prefix}{v}")
        elif j < len(values) - 1:
            lines += [f"    {'if' if j == 0 else 'elif'} kind == {j}:", f"        {prefix}{v}"]
        else:
            lines += ["    else:", f"        {prefix}{v}"]
    return lines


def _raw_block(text: str, name: str, lines: list[str]) -> str:
    pattern = re.compile(rf"^# <{name}>\n.*?^# </{name}>\n", re.M | re.S)
    match = pattern.search(text)
    if match is None:
        raise RuntimeError(f"template block <{name}> not found")
    return text[: match.start()] + "".join(f"{line}\n" for line in lines) + text[match.end() :]


def source(members: Members) -> str:
    """The kernel module's source for ``members`` (the template with the choices filled in)."""
    mods = {f: family.module_name(f, getattr(members, f)) for f in ("trajectory", "plant")}
    ctrl_mods = [family.module_name("controller", c) for c in members.controller]
    obs_mods = [family.module_name("observer", o) for o in members.observer]
    ctrls = [family.resolve("controller", c) for c in members.controller]
    obs = [family.resolve("observer", o) for o in members.observer]
    family.resolve("trajectory", members.trajectory)
    family.resolve("plant", members.plant)
    text = _TEMPLATE.read_text()
    # The plant's and trajectory's functions, right below the package's imports (the blank
    # line before the block goes with it: the imports stay one group).
    text, count = re.subn(
        r"^\n# <members>\n.*?^# </members>\n",
        f"from {mods['plant']} import terms as plant_terms\n"
        f"from {mods['plant']} import work_length as plant_work_length\n"
        f"from {mods['trajectory']} import desired\n",
        text,
        count=1,
        flags=re.M | re.S,
    )
    if count != 1:
        raise RuntimeError("template block <members> not found")
    text, count = re.subn(
        r"^MEMORY_KIND = .*  # constant: .*$",
        f"MEMORY_KIND = {int(members.memory)}",
        text,
        flags=re.M,
    )
    if count != 1:
        raise RuntimeError("template constant MEMORY_KIND not found")
    text = _raw_block(text, "dispatch", _dispatch(ctrls, obs, ctrl_mods, obs_mods))
    inputs, record = [], []
    for j, ctrl in enumerate(ctrls):
        ins = [
            f"    x[{m} * n + i] = sig(q_hat[i] - qd[i], cp[i, "
            f"{family.column_index(ctrl.PARAMS, p)}])"
            for m, p in enumerate(ctrl.MEMORY)
        ]
        rec = [
            f"    row[i, {L.SIGNAL_NAMES.index(name)}] = cstate[i, {k}]"
            for k, name in enumerate(ctrl.STATE)
            if name in L.SIGNAL_NAMES
        ]
        if ins:
            inputs += [f"if ckind == {j}:", *ins]
        if rec:
            record += [f"if ckind == {j}:", *rec]
    text = _block(text, "memory inputs", inputs)
    text = _block(text, "record state", record)
    text = _actuator_sensor_blocks(text, members)
    buffers, terms, torque = _model_blocks(ctrls)
    text = _block(text, "model buffers", buffers, optional=True)
    text = _block(text, "model terms", terms, optional=True)
    text = _block(text, "model torque", torque, optional=True)
    text = _plant_blocks(text, members)
    return HEADER + json.dumps(header_choices(members)) + "\n" + text


_PLANT_EXTRAS = ("friction", "payload", "pulse")


def header_choices(members: Members) -> dict:
    """The member choices a kernel module's first line records (after :data:`HEADER`).

    The plant's non-idealities are named only when on: the default kernels' source stays as it
    was before they existed (so their cache files do too).
    """
    return {k: v for k, v in asdict(members).items() if k not in _PLANT_EXTRAS or v}


_RK4 = "rk4_step(p, q, qdot, {tau}, h, kq, kv, qs, vs, M, work)"


def _plant_blocks(text: str, members: Members) -> str:
    """The ``friction``, ``payload``, ``plant buffers`` and ``plant step`` blocks (docs/model.md
    §14): the plant row extended past the member's own (:mod:`aofstsm.plants._nonideal`'s
    layout), read only by kernels that hold a non-ideality; the others get the plain RK4 step."""
    imports, buffers, payload, friction = [], [], [], []
    step = [_RK4.format(tau="tau")]
    mod = "aofstsm.plants._nonideal"
    if members.friction or members.payload or members.pulse:
        imports.append(f"from {mod} import offsets as plant_offsets  # noqa: E402")
        buffers.append("p_own, pulse_at, friction_at = plant_offsets(plant_params.shape[1], n)")
    if members.friction:
        imports.append(f"from {mod} import add_friction  # noqa: E402")
        friction = ["add_friction(p, qdot, qddot)"]
    if members.payload:
        # The run's own copy of its row: the pickup overwrites it, never the caller's array.
        buffers += [
            "p = plant_params[r].copy()",
            "payload_time = run_params[r, L.R_PAYLOAD_TIME]",
            "picked = False",
        ]
        payload = [
            "if not picked and t >= payload_time:",
            "    for j in range(p_own):",
            "        p[j] = plant_params[r, p_own + j]",
            "    picked = True",
        ]
    if members.pulse:
        buffers += [
            "pulse_start = run_params[r, L.R_PULSE_START]",
            "pulse_end = run_params[r, L.R_PULSE_END]",
            "tau_pulsed = np.empty(n)",
        ]
        step = [
            "plant_tau = tau",
            "if pulse_start <= t < pulse_end:",
            "    for i in range(n):",
            "        tau_pulsed[i] = tau[i] + p[pulse_at + i]",
            "    plant_tau = tau_pulsed",
            _RK4.format(tau="plant_tau"),
        ]
    if imports:
        # Beside the members' imports, before the first constant (the member imports block is
        # gone by now: it was replaced with the actuator's and sensor's).
        text, count = re.subn(
            r"^MEMORY_KIND = ",
            "".join(f"{x}\n" for x in imports) + "MEMORY_KIND = ",
            text,
            flags=re.M,
        )
        if count != 1:
            raise RuntimeError("template constant MEMORY_KIND not found")
    for name, lines in (
        ("friction", friction),
        ("plant buffers", buffers),
        ("payload", payload),
        ("plant step", step),
    ):
        text = _block(text, name, lines, optional=True)
    return text


def _actuator_sensor_blocks(text: str, members: Members) -> str:
    """The actuator and sensor blocks: empty for an ``IDEAL`` member (the default kernels hold
    no actuator or sensor code), else calls of the member's functions (docs/model.md §12)."""
    actuator = family.resolve("actuator", members.actuator)
    sensor = family.resolve("sensor", members.sensor)
    imports, a_buffers, a_step, a_metrics = [], [], [], []
    record = ["row[i, L.S_TAU_CMD] = tau[i]"]
    actuated = not getattr(actuator, "IDEAL", False)
    if actuated:
        mod = family.module_name("actuator", members.actuator)
        imports += [
            f"from {mod} import apply as actuator_apply  # noqa: E402",
            f"from {mod} import init as actuator_init  # noqa: E402",
        ]
        a_buffers = [
            "ap = actuator_params[r]",
            "tau_cmd = np.zeros(n)",
            "saturated = np.zeros(n)",
            f"astate = np.zeros((n, {max(1, len(actuator.STATE))}))",
            "for i in range(n):",
            "    actuator_init(ap[i], astate[i])",
        ]
        a_step = [
            "for i in range(n):",
            "    tau_cmd[i] = tau[i]",
            "    tau_i, saturated_i = actuator_apply(ap[i], astate[i], tau[i], hc)",
            "    tau[i] = tau_i",
            "    saturated[i] = 1.0 if saturated_i else 0.0",
            "    if not math.isfinite(tau_i):",
            "        finite = False",
        ]
        a_metrics = ["metrics.accumulate_actuator(acc, tau_cmd, saturated)"]
        record = ["row[i, L.S_TAU_CMD] = tau_cmd[i]"]
    s_buffers, s_step = [], []
    if not getattr(sensor, "IDEAL", False):
        mod = family.module_name("sensor", members.sensor)
        imports += [
            f"from {mod} import history_length as sensor_history_length  # noqa: E402",
            f"from {mod} import measure as sensor_measure  # noqa: E402",
        ]
        draws = bool(getattr(sensor, "DRAWS", False))
        s_buffers = [
            "sp = sensor_params[r]",
            "qdot_seen = np.empty(n)",
            "shist = np.zeros((n, sensor_history_length(sp[0])))",
            # the sensor's own stream: its draws leave the position noise's sequence as it was
            "srng = seed_state(run_ints[r, L.I_SEED] ^ SENSOR_STREAM)",
            "g_i = 0.0",
        ]
        s_step = [
            "for i in range(n):",
            *(["    srng, g_i = standard_normal(srng)"] if draws else []),
            "    y_i, qdot_i = sensor_measure(sp[i], shist[i], kc, y[i], qdot[i], g_i, hc)",
            "    y[i] = y_i",
            "    qdot_seen[i] = qdot_i",
        ]
    text = _raw_block(text, "member imports", imports)
    text, count = re.subn(
        r"^ACTUATED = .*  # constant: .*$", f"ACTUATED = {actuated}", text, flags=re.M
    )
    if count != 1:
        raise RuntimeError("template constant ACTUATED not found")
    text, count = re.subn(
        r"^HELD = .*  # constant: .*$", f"HELD = {bool(members.held)}", text, flags=re.M
    )
    if count != 1:
        raise RuntimeError("template constant HELD not found")
    for name, lines in (
        ("sensor buffers", s_buffers),
        ("actuator buffers", a_buffers),
        ("sensor", s_step),
        ("actuator", a_step),
        ("actuator metrics", a_metrics),
        ("record command", record),
    ):
        text = _block(text, name, lines, optional=True)
    return text


def _model_blocks(ctrls):
    """The ``model`` blocks: empty unless a controller of the set declares ``MODEL = True``.

    For such a member the plant's terms are evaluated at the estimate (q̂, q̂̇) once per step,
    its ``step`` gives the outer-loop v_i (written into ``tau`` by the controller loop, after
    ``tau_prev`` was read) and τ = M(q̂) v + bias(q̂, q̂̇) replaces it (family.py's contract).
    """
    kinds = [j for j, c in enumerate(ctrls) if getattr(c, "MODEL", False)]
    if not kinds:
        return [], [], []
    when = "if " + " or ".join(f"ckind == {j}" for j in kinds) + ":"
    buffers = [
        "model_M = np.empty((n, n))",
        "model_bias = np.empty(n)",
        "model_v = np.empty(n)",
    ]
    terms = [when, "    plant_terms(p, q_hat, qdot_hat, model_M, model_bias, work)"]
    torque = [
        when,
        "    for i in range(n):",
        "        model_v[i] = tau[i]",
        "    for i in range(n):",
        "        tau_i = model_bias[i]",
        "        for col in range(n):",
        "            tau_i += model_M[i, col] * model_v[col]",
        "        tau[i] = tau_i",
        "        if not math.isfinite(tau_i):",
        "            finite = False",
    ]
    return buffers, terms, torque


#: The ``code`` digest of each member set, computed once per process (:func:`code`).
_codes: dict[Members, str] = {}


def code(members: Members) -> str:
    """Hex digest of all the code a run on ``members`` executes and the toolchain that compiles
    it (:func:`aofstsm.kernels.cache.code_digest` of its generated source): the ``code`` a
    result records. Once per member set per process."""
    found = _codes.get(members)
    if found is None:
        found = _codes[members] = _code_of(source(members))
    return found


#: ``code_digest`` by generated source, so that a kernel's key and its runs' ``code`` walk once.
_by_text: dict[str, str] = {}


def _code_of(text: str) -> str:
    if text not in _by_text:
        _by_text[text] = cache.code_digest(text)
    return _by_text[text]


def key(members: Members, text: str) -> str:
    """The kernel's name: a hash of its generated source ``text`` and of everything that code
    can reach (every module it imports, transitively, and the toolchain's versions)."""
    digest = hashlib.sha256(text.encode())
    digest.update(_code_of(text).encode())
    return digest.hexdigest()[:20]


def _write(path: pathlib.Path, text: str) -> None:
    """Write once, atomically: an existing file of the same bytes is left alone (Numba's cache
    keys on its stamp); one of other bytes (damaged) is replaced, with a line that says so."""
    data = text.encode()
    try:
        with open(path, "rb") as fh:
            if fh.read() == data:
                return
        cache._notice(f"aofstsm: damaged kernel file {path.name} discarded; writing it afresh")
    except FileNotFoundError:
        pass
    fd, tmp = tempfile.mkstemp(prefix=".tmp-", suffix=".py", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise


def kernel(members: Members):
    """The kernel module of ``members`` (written and imported once per process).

    Its ``simulate_run`` is the step loop of one run (:mod:`aofstsm.kernels.batch` spreads a
    batch's runs over threads); its first call compiles it or loads it from Numba's cache.
    NOTE: a member file edited while this process runs is seen by the next process.
    """
    module = _by_members.get(members)
    if module is None:
        module = _by_members[members] = _load(members)
    return module


#: Member sets announced by :func:`plan` (their kernels are compiled on first use).
_planned: list[Members] = []


def plan(members: Members) -> None:
    """Announce that this process will need ``members``: a smaller set it covers, needed first,
    uses its kernel instead of compiling one of its own."""
    if members not in _planned:
        _planned.append(members)


def loaded_cover(members: Members) -> Members:
    """A kernel compiled (or planned) in this process that holds ``members`` (the smallest),
    else ``members``: a later study of the same process reuses the kernel an earlier one
    compiled. A module only imported (to ask whether it is cached) does not count: using it
    would compile one kernel more."""
    ready = [m for m, module in _by_members.items() if module.simulate_run.signatures]
    covering = [m for m in [*ready, *_planned] if m.covers(members)]
    if not covering:
        return members
    return min(covering, key=lambda m: len(m.controller) + len(m.observer))


#: The generated source of each kernel module written or compiled in memory in this process.
_texts: dict[str, str] = {}


def write_source(members: Members) -> tuple[str, pathlib.Path | None]:
    """Write the kernel module of ``members`` into the kernel directory (once: an unchanged
    file keeps its stamp); returns its module name and path (None: no usable kernel
    directory, the module compiles in memory)."""
    text = source(members)
    name = f"aofstsm_kernel_{key(members, text)}"
    with _lock:
        _texts[name] = text
        directory = kernel_dir()
        if directory is None:
            return name, None
        path = directory / f"{name}.py"
        try:
            _write(path, text)
        except OSError as err:
            cache._notice(
                f"aofstsm: cannot write kernel {path} ({err.strerror}); "
                "kernels compile in memory (uncached)"
            )
            return name, None
    return name, path


def is_cached(members: Members) -> bool:
    """Whether ``members``' step loop is compiled in this process or in Numba's on-disk cache
    for the current sources (the cache's index read as Numba reads it; any doubt: False)."""
    try:
        dispatcher = kernel(members).simulate_run
        if dispatcher.signatures:
            return True
        return bool(dispatcher._cache._cache_file._load_index())
    except Exception:  # a Numba without this layout
        return False


#: The template's import of the package's ``njit``, rebound in memory to compile uncached.
_NJIT_IMPORT = "from aofstsm._jit import njit\n"
_NJIT_UNCACHED = (
    "from aofstsm._jit import njit as _cached_njit\n\n\n"
    "def njit(*args, **kwargs):\n"
    "    return _cached_njit(*args, **{**kwargs, 'cache': False})\n"
)


def _load(members: Members):
    name, path = write_source(members)
    with _lock:
        if name in _modules:
            return _modules[name]
        text = _texts[name]
        module = types.ModuleType(name)
        if path is None:
            # No kernel directory: a module of its own source, compiled without Numba's cache
            # (which needs a file); its lines go into linecache for tracebacks.
            if text.count(_NJIT_IMPORT) != 1:
                raise RuntimeError("template import of njit not found")
            text = text.replace(_NJIT_IMPORT, _NJIT_UNCACHED)
            filename = f"<{name}>"
            linecache.cache[filename] = (len(text), None, text.splitlines(True), filename)
        else:
            # Compiled from the text just checked against the file, never from a .pyc: a
            # damaged or planted bytecode file cannot run.
            filename = str(path)
        module.__file__ = filename
        sys.modules[name] = module
        try:
            exec(compile(text, filename, "exec"), module.__dict__)
        except BaseException:
            del sys.modules[name]
            raise
        if path is not None:
            cache.guard(module.simulate_run, path)
        _modules[name] = module
        return module
