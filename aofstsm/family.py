"""The families' contracts, written down once: what a member module provides, and how it is found.

A *member* is one Python module (one file) that implements one choice of a family: the
controller ``aofstsm``, the plant ``serial``, the trajectory ``sines`` … The step loop
(:mod:`aofstsm.kernels.loop_template`) calls each family only through the names below and
names no member; :mod:`aofstsm.kernels.codegen` writes a copy of it per chosen member set.

A member is named in a config by its built-in name (``controller.kind: fonftsm``) or, for a
user's own module, as its dotted module path (``controller.kind: my_lab.pid_ct``) or
``"package:module"`` (``my_lab:pid_ct``, a submodule or a module attribute of ``my_lab``). The
member is always a module: Numba's cache needs module-level functions. :func:`register` adds a
short name for a user module.

Controller contract (``family = "controller"``), per joint i of n:

- ``PARAMS``: tuple of :class:`Param` — the member's parameters (names, defaults, ranges). The
  engine packs them into a row ``p`` (one per joint; a ``size`` > 1 parameter takes ``size``
  columns, a scalar is repeated on every joint), validation and the docs come from them. Built-in
  members read them from :class:`aofstsm.config.tree.ControllerConfig`'s fields; a user member from
  ``controller.params`` (a mapping; a missing name takes its default).
- ``STATE``: tuple of names of the per-joint state (η, ς̂, K̂2, …). Names that are also
  time-series signals (``eta``, ``sigma_hat_0`` … ``sigma_hat_2``, ``tde``, ``k2_hat``) are
  recorded; other signals of that list are recorded as 0.
- ``MEMORY``: tuple of parameter names, one per fractional-memory input: input j of joint i is
  x = sig(e)^{p[name_j]} (docs/model.md §5 memory, order ``controller.beta``). ``()``: no memory.
- ``init(p, state)``: ``@njit``; writes the initial state (``state``: (len(STATE),)) from the
  joint's parameter row ``p``.
- ``step(p, state, e, edot, q_hat, qdot_hat, qddot_hat, qd_ddot, d_int, d_der, i, n, tau_prev,
  h)``: ``@njit(inline="always")``; returns ``(tau_i, s_i)`` and advances ``state`` by one
  sample (explicit Euler, docs/model.md §2). ``d_int[j n + i]`` and ``d_der[j n + i]`` are
  D^{β−1} x and D^β x of memory input j; ``tau_prev`` is the torque *applied* in the previous
  sample (the actuator member's output, which under a limited actuator differs from what the
  controller commanded; FONFTSM's time-delay estimate uses it).
- ``MODEL`` (optional, default False): ``True`` makes the member model-based. The loop then
  evaluates the plant member's ``terms`` at the estimate (q̂, q̂̇) once per step, before the
  controller, and reads ``step``'s first return as the joint's outer-loop acceleration v_i; the
  torque is τ = M(q̂) v + b(q̂, q̂̇), with b the terms' bias C q̇ + G + d (so the disturbance
  term is in the model; ``tau_prev`` is still the previous torque). Only kernels that hold such
  a member evaluate the terms (:mod:`aofstsm.kernels.codegen`'s ``model`` blocks); the model
  is the run's own plant row (a perfect model). Example: ``controllers/computed_torque.py``.

The functions of every contract are module-level Numba functions, with exactly the arguments
named above (:data:`SIGNATURES`; checked before anything compiles, as are the declarations'
shapes and the globals Numba cannot type): a member that breaks its contract is refused in one
line naming its file, line and rule, and ``aofstsm`` exits 2.

Every member may also declare:

- ``LABEL``: its display name in figures, tables and study labels (``"AOFSTSM"``, ``"SF"``);
  default its name. :func:`labels` gives a family's map.
- ``SIGNALS`` (controllers): the names of its ``STATE`` that the kernel records as time-series
  signals; default every ``STATE`` name that is one of the kernel's signal names
  (:func:`recorded_signals`).

Trajectory contract (``family = "trajectory"``):

- ``JOINTS``: number of joints it is defined for (0: any).
- ``PARAMS`` (optional, user members): as for controllers, values from ``trajectory.params``;
  with it the engine packs the (n, P) block. Without it, ``pack(trajectory_config, n)`` returns
  the (n, K) float block.
- ``desired(t, params, qd, qd_dot, qd_ddot)``: ``@njit``; writes q_d, q̇_d, q̈_d (n,) at t from
  the run's (n, K) block.

Plant contract (``family = "plant"``, chosen by ``plant.kind``), the manipulator of
docs/model.md §1, M(q) q̈ + C(q, q̇) q̇ + G(q) + d = τ:

- ``JOINTS``: its number of joints n (an int >= 1; 0: one per link of ``plant.links``, as the
  built-in ``serial`` arm).
- ``PARAMS`` (user members): as for controllers, values from ``plant.params`` (a missing name
  takes its default). The row ``p`` the kernel passes is their (n, P) block (P = :func:`width`)
  flattened joint by joint: column c of joint i is ``p[i * P + c]``, so a ``per_joint=False``
  parameter is ``p[c]`` (:func:`indices` gives c). Without ``PARAMS``, ``pack(run_config) ->
  (P,)`` gives the row from the group's own fields (the built-ins: ``m1`` … for ``two_link``,
  ``links`` … for ``serial``). A user plant reads none of those fields: they must keep their
  defaults. ``plant.q0``, ``plant.qdot0`` and the non-idealities (friction, a pulse; a payload
  when the member has ``with_payload``, docs/model.md §14) apply to every plant.
- ``terms(p, q, qdot, M, bias, work)``: ``@njit(inline="always")``; writes M(q) (n, n),
  symmetric positive definite, and ``bias`` = C q̇ + G + d (n,); the loop solves
  M q̈ = τ − bias and integrates by RK4 (docs/model.md §2). A ``MODEL`` controller calls it at
  the estimate (q̂, q̂̇) too.
- ``work_length(n)``: ``@njit``; the length of ``terms``' float scratch ``work``, allocated
  once per run.
- ``with_payload(row, m_p)`` (optional): the row with a point mass ``m_p`` [kg] at the tip
  (``plant.payload_mass`` > 0 needs it).

Observer contract (``family = "observer"``, chosen by ``observer.feedback``: ``state``,
``output``, a registered name or a module path), per joint i, once per control sample:

- ``STATE_SIZE``: floats of per-joint state.
- ``PARAMS`` (user members): as for controllers, values from ``observer.params``, packed into
  the joint's row ``p`` (``p[c]``, c from :func:`indices`). Without it, ``pack(observer_config,
  n) -> (n, P)`` gives the rows from the group's own fields (the built-ins: ``L``, ``lambdas``,
  ``discretization``); a user observer reads none of those: they must keep their defaults.
- ``@njit(inline="always")`` ``init(p, state, y_i, qdot_i)`` (before the first estimate),
  ``estimate(p, state, y_i, qdot_i, h) -> (q_hat, qdot_hat, qddot_hat)`` (from the sample y_i
  = q_i + noise and the velocity state feedback sees, qdot_i) and ``advance(p, state, y_i, h)``
  (after the controller, with the same measurement; ``h`` is the control period).

Actuator contract (``family = "actuator"``, docs/model.md §12), per joint, once per control
sample: ``PARAMS`` (declarations, for the docs), ``STATE`` (names of the per-joint state),
``pack(actuator_config, n) -> (n, P)`` (validated), ``@njit`` ``init(p, state)`` and
``@njit(inline="always")`` ``apply(p, state, tau_c, h) -> (tau_i, saturated_i)``: the applied
torque from the commanded ``tau_c`` (after a MODEL controller's inner loop), and whether the
saturation was active. The applied torque is held over the control period, recorded as ``tau``
(the command as ``tau_cmd``) and is the controller's next ``tau_prev``.

Sensor contract (``family = "sensor"``, docs/model.md §12), per joint, once per control sample:
``PARAMS``, ``pack(sensor_config, n) -> (n, P)`` (validated), ``@njit(inline="always")``
``history_length(p)`` (floats of per-joint history, allocated once per run) and ``measure(p,
hist, k, y_i, qdot_i, g_i, h) -> (y_i, qdot_i)``: the measurement delivered at sample k and the
velocity a state-feedback observer sees, from the raw sample q_k + n_k, the true q̇_k and, for a
member that declares ``DRAWS = True``, an N(0, 1) draw ``g_i`` of its own per joint and sample
(from a stream apart from the position noise's; 0 otherwise); ``h`` is the control period.

An actuator or sensor member that declares ``IDEAL = True`` passes everything through and the
code generator writes none of its code into the kernel (the default members: no cost).
"""

from __future__ import annotations

import dis
import importlib
import inspect
import math
import os
import pathlib
import pkgutil
import re
import traceback
import types
from collections.abc import Mapping
from dataclasses import dataclass

FAMILIES = ("controller", "trajectory", "plant", "observer", "actuator", "sensor")

#: Where built-in members live: every module of the package whose name does not start with "_"
#: is a member named after its file (so adding one is adding its file). Observers are named by
#: feedback mode.
PACKAGES = {
    "controller": "aofstsm.controllers",
    "trajectory": "aofstsm.trajectories",
    "plant": "aofstsm.plants",
    "actuator": "aofstsm.actuators",
    "sensor": "aofstsm.sensors",
}
OBSERVERS = {"state": "aofstsm.observers.state", "output": "aofstsm.observers.red"}


def _discover(package: str) -> dict[str, str]:
    path = pathlib.Path(__file__).resolve().parent / package.split(".", 1)[1]
    return {
        m.name: f"{package}.{m.name}"
        for m in sorted(pkgutil.iter_modules([str(path)]), key=lambda m: m.name)
        if not m.name.startswith("_") and not m.ispkg
    }


#: Built-in members: family → name → module.
BUILTIN = {f: _discover(pkg) for f, pkg in PACKAGES.items()}
BUILTIN["observer"] = dict(OBSERVERS)

#: What each family's member module must define (checked when it is resolved).
REQUIRED = {
    "controller": ("PARAMS", "STATE", "MEMORY", "init", "step"),
    "trajectory": ("JOINTS", "desired"),
    "plant": ("JOINTS", "terms", "work_length"),
    "observer": ("STATE_SIZE", "init", "estimate", "advance"),
    "actuator": ("PARAMS", "STATE", "pack", "init", "apply"),
    "sensor": ("PARAMS", "pack", "history_length", "measure"),
}

#: The families whose members give their packed rows by ``PARAMS`` or, without it, ``pack``.
PACKED = ("trajectory", "plant", "observer")

#: The jitted functions of each family's contract and the arguments each takes, in order (the
#: loop template calls them positionally, so a missing or extra argument would surface only as a
#: Numba binding error inside the generated kernel).
SIGNATURES = {
    "controller": {
        "init": ("p", "state"),
        "step": (
            "p",
            "state",
            "e",
            "edot",
            "q_hat",
            "qdot_hat",
            "qddot_hat",
            "qd_ddot",
            "d_int",
            "d_der",
            "i",
            "n",
            "tau_prev",
            "h",
        ),
    },
    "trajectory": {"desired": ("t", "params", "qd", "qd_dot", "qd_ddot")},
    "plant": {"terms": ("p", "q", "qdot", "M", "bias", "work"), "work_length": ("n",)},
    "observer": {
        "init": ("p", "state", "y_i", "qdot_i"),
        "estimate": ("p", "state", "y_i", "qdot_i", "h"),
        "advance": ("p", "state", "y_i", "h"),
    },
    "actuator": {"init": ("p", "state"), "apply": ("p", "state", "tau_c", "h")},
    "sensor": {
        "history_length": ("p",),
        "measure": ("p", "hist", "k", "y_i", "qdot_i", "g_i", "h"),
    },
}
#: What a contract function returns, where the loop unpacks it: (count, names).
RETURNS = {
    ("controller", "step"): ("tau_i", "s_i"),
    ("observer", "estimate"): ("q_hat", "qdot_hat", "qddot_hat"),
    ("actuator", "apply"): ("tau_i", "saturated_i"),
    ("sensor", "measure"): ("y_i", "qdot_i"),
}
#: The generated kernel's name of each contract function (:mod:`aofstsm.kernels.codegen`), so a
#: Numba error at a call site in the generated file can be traced to the member it calls.
KERNEL_NAMES = {
    "controller_step": ("controller", "step"),
    "controller_init": ("controller", "init"),
    "observer_init": ("observer", "init"),
    "observer_estimate": ("observer", "estimate"),
    "observer_advance": ("observer", "advance"),
    "plant_terms": ("plant", "terms"),
    "plant_work_length": ("plant", "work_length"),
    "desired": ("trajectory", "desired"),
    "actuator_init": ("actuator", "init"),
    "actuator_apply": ("actuator", "apply"),
    "sensor_history_length": ("sensor", "history_length"),
    "sensor_measure": ("sensor", "measure"),
}
#: Set to 1 to get Numba's and Python's full messages instead of the one-line summaries.
DEBUG_ENV = "AOFSTSM_DEBUG"
#: The line every summarised member error ends with.
DEBUG_HINT = f"{DEBUG_ENV}=1 shows the full message"

_registered: dict[str, dict[str, str]] = {f: {} for f in FAMILIES}
_checked: dict[tuple[str, str], types.ModuleType] = {}


class MemberError(ValueError):
    """A member name that does not resolve to a module honouring its family's contract."""


def debug() -> bool:
    """Whether member errors should keep their full Numba or Python message."""
    return os.environ.get(DEBUG_ENV, "") not in ("", "0")


@dataclass(frozen=True)
class Param:
    """One parameter of a member: name, default and allowed range (bounds open unless closed).

    ``per_joint``: a number for every joint or a list of n; otherwise one number for the run.
    ``size``: numbers per joint (e.g. 3 for ς̂(0)); a list of ``size`` is shared by the joints, n
    lists of ``size`` are per joint. ``default_from``: when the value is None, take that other
    parameter's value (FONFTSM's γ2 = ν).
    """

    name: str
    default: object
    low: float | None = None
    high: float | None = None
    low_open: bool = True
    high_open: bool = True
    per_joint: bool = True
    size: int = 1
    doc: str = ""
    default_from: str | None = None

    def allowed(self) -> str:
        """The range in words (for the docs)."""
        from aofstsm.values import _range_text

        return _range_text(self.low, self.high, self.low_open, self.high_open).lstrip(", ")


def register(family: str, name: str, module: str) -> None:
    """Make ``name`` (e.g. ``"pid_ct"``) an alias of the member module ``module`` ("pkg.mod")."""
    if family not in FAMILIES:
        raise MemberError(f"family = {family!r} is not allowed: one of {list(FAMILIES)}")
    _registered[family][name] = module


def names(family: str) -> list[str]:
    """Built-in and registered names of a family."""
    return sorted({**BUILTIN[family], **_registered[family]})


def is_builtin(family: str, kind: str) -> bool:
    return kind in BUILTIN[family]


def module_name(family: str, kind: str) -> str:
    """The importable module path of the member ``kind``."""
    if kind in BUILTIN[family]:
        return BUILTIN[family][kind]
    if kind in _registered[family]:
        return _registered[family][kind]
    if isinstance(kind, str) and ":" in kind:
        mod, _, attr = kind.partition(":")
        return _attribute_module(family, kind, mod, attr).__name__
    if isinstance(kind, str) and "." in kind:
        return _attribute_module(family, kind, kind, "").__name__
    raise MemberError(
        f"{family}.kind = {kind!r} is not allowed: one of {names(family)}, or "
        "a member module's dotted path ('my_lab.pid_ct' or 'my_lab:pid_ct')"
    )


def _where(err: BaseException) -> str:
    """``file:line`` of the user's code an import error comes from: a SyntaxError's own place,
    else the innermost frame outside the import machinery."""
    if isinstance(err, SyntaxError) and err.filename:
        return f"{err.filename}:{err.lineno}"
    frames = [f for f in traceback.extract_tb(err.__traceback__) if "importlib" not in f.filename]
    return f"{frames[-1].filename}:{frames[-1].lineno}" if frames else "?"


def _import(family: str, kind: str, mod: str, missing: str | None = None) -> types.ModuleType:
    """Import a member's module; any failure in the user's file (a syntax error, a NameError
    at import, a missing import) becomes one MemberError naming its file and line."""
    try:
        return importlib.import_module(mod)
    except ModuleNotFoundError as err:
        if err.name is not None and (err.name == mod or mod.startswith(err.name + ".")):
            # the module itself (or its package) is not there: not an error in its code
            why = (
                missing
                if missing is not None and err.name == mod
                else f"cannot import {mod!r} ({err})"
            )
            raise MemberError(f"{family}.kind = {kind!r} is not allowed: {why}") from None
        if debug():
            raise
        raise MemberError(
            f"{family}.kind = {kind!r} is not allowed: importing {mod!r} failed at "
            f"{_where(err)}: {type(err).__name__}: {err} ({DEBUG_HINT})"
        ) from None
    except Exception as err:  # the user's module raised while it ran: say where
        if debug():
            raise
        text = err.msg if isinstance(err, SyntaxError) else str(err)
        raise MemberError(
            f"{family}.kind = {kind!r} is not allowed: importing {mod!r} failed at "
            f"{_where(err)}: {type(err).__name__}: {text} ({DEBUG_HINT})"
        ) from None


def _attribute_module(family, kind, mod, attr):
    owner = _import(family, kind, mod)
    target = getattr(owner, attr, None) if attr else owner
    if target is None:
        target = _import(family, kind, f"{mod}.{attr}", missing=f"{mod!r} has no member {attr!r}")
    if not isinstance(target, types.ModuleType):
        raise MemberError(
            f"{family}.kind = {kind!r} is not allowed: {attr!r} must be a module (one member "
            f"per file), not a {type(target).__name__}"
        )
    return target


def resolve(family: str, kind: str) -> types.ModuleType:
    """The member module of ``kind``, checked against the family's contract
    (:func:`check_contract`, once per module and process)."""
    name = module_name(family, kind)
    module = _import(family, kind, name)
    if _checked.get((family, name)) is not module:
        problem = check_contract(family, module)
        if problem is not None:
            raise MemberError(f"{family}.kind = {kind!r} is not allowed: {problem}")
        _checked[(family, name)] = module
    return module


def _code_line(module: types.ModuleType, name: str) -> str:
    """``file:line`` of the module attribute ``name`` (a function's ``def``), else the file."""
    where = f"{getattr(module, '__file__', module.__name__)}"
    func = getattr(getattr(module, name, None), "py_func", getattr(module, name, None))
    code = getattr(func, "__code__", None)
    if code is None:
        return where
    line = code.co_firstlineno  # a decorated function's first decorator: find its ``def``
    try:
        lines, start = inspect.getsourcelines(func)
        line = start + next(k for k, t in enumerate(lines) if t.lstrip().startswith("def "))
    except (OSError, TypeError, StopIteration):
        pass
    return f"{code.co_filename}:{line}"


def _global_containers(module: types.ModuleType, func) -> tuple[str, int] | None:
    """The first module-level dict, list or set that ``func`` reads, with the line reading it:
    Numba freezes a global as a compile-time constant and cannot type these (the inliner then
    reports a misleading NameError)."""
    codes = [func.__code__]
    line = func.__code__.co_firstlineno
    while codes:
        code = codes.pop()
        for ins in dis.get_instructions(code):
            if ins.starts_line is not None:
                line = ins.starts_line
            if ins.opname == "LOAD_GLOBAL":
                value = vars(module).get(ins.argval)
                if isinstance(value, (dict, list, set)):
                    return f"{ins.argval} (a {type(value).__name__})", line
        codes.extend(c for c in code.co_consts if isinstance(c, types.CodeType))
    return None


def check_contract(family: str, module: types.ModuleType) -> str | None:
    """What ``module`` breaks of ``family``'s contract, in one sentence naming the file and
    line, or None. Checked before anything compiles: the required names, each contract
    function's argument count, the globals Numba cannot type, and the declarations'
    shapes (``PARAMS``: Param rows with distinct names; ``STATE``/``MEMORY``: names)."""
    rule = f"(the {family} contract, aofstsm/family.py)"
    where = getattr(module, "__file__", module.__name__)
    missing = [a for a in REQUIRED[family] if not hasattr(module, a)]
    if missing:
        return f"{where}: its module {module.__name__} lacks {missing} {rule}"
    if family in PACKED and not (hasattr(module, "PARAMS") or hasattr(module, "pack")):
        return f"{where}: its module {module.__name__} declares neither PARAMS nor pack {rule}"
    for fam, decl in (("plant", "JOINTS"), ("observer", "STATE_SIZE")):
        value = getattr(module, decl, 0)
        if family == fam and (isinstance(value, bool) or not isinstance(value, int) or value < 0):
            return f"{where}: {decl} must be an int >= 0, not {value!r} {rule}"
    params = getattr(module, "PARAMS", ())
    if not isinstance(params, (tuple, list)) or not all(isinstance(p, Param) for p in params):
        return f"{where}: PARAMS must be a tuple of aofstsm.family.Param {rule}"
    param_names = [p.name for p in params]
    if len(set(param_names)) != len(param_names):
        twice = sorted({n for n in param_names if param_names.count(n) > 1})
        return f"{where}: PARAMS names {twice} more than once {rule}"
    for decl in ("STATE", "MEMORY"):
        value = getattr(module, decl, ())
        if not isinstance(value, (tuple, list)) or not all(isinstance(v, str) for v in value):
            return f"{where}: {decl} must be a tuple of names (str), not {value!r} {rule}"
    for name in getattr(module, "MEMORY", ()):
        if name not in param_names:
            return f"{where}: MEMORY names {name!r}, which is not one of its PARAMS {rule}"
    for name, args in SIGNATURES[family].items():
        func = getattr(module, name)
        py_func = getattr(func, "py_func", None)
        if py_func is None:
            return (
                f"{_code_line(module, name)}: {name} must be a Numba function (@njit), "
                f"not a {type(func).__name__} {rule}"
            )
        try:
            sig = inspect.signature(py_func)
        except (TypeError, ValueError):  # pragma: no cover - a builtin or C function
            continue
        kinds = [p.kind for p in sig.parameters.values()]
        if inspect.Parameter.VAR_POSITIONAL in kinds:
            continue
        theirs = len(sig.parameters)
        if theirs != len(args):
            return (
                f"{_code_line(module, name)}: {name} must take {len(args)} arguments "
                f"({', '.join(args)}), yours takes {theirs} {rule}"
            )
        found = _global_containers(module, py_func)
        if found is not None:
            return (
                f"{py_func.__code__.co_filename}:{found[1]}: {name} reads the module-level "
                f"{found[0]}, which Numba cannot compile; pass numbers through PARAMS or a "
                f"tuple {rule}"
            )
    return None


def _summary_line(text: str) -> str:
    """The line of a Numba message that says what went wrong (not its pipeline banners)."""
    for line in text.splitlines():
        line = line.strip()
        if line and not line.startswith(("Failed in", "During:", "File ", "<source", "^")):
            return line
    return text.strip().splitlines()[0] if text.strip() else "no message"


def _contract_function(family: str, module: types.ModuleType, line: int) -> str | None:
    """The contract function of ``module`` whose source holds ``line``, if any."""
    for name in SIGNATURES[family]:
        func = getattr(getattr(module, name, None), "py_func", None)
        try:
            lines, start = inspect.getsourcelines(func)
        except (OSError, TypeError):
            continue
        if start <= line < start + len(lines):
            return name
    return None


def explain_compile_error(err: BaseException, chosen) -> tuple[str, str, str]:
    """``(family, kind, one line)`` for a Numba error while compiling a kernel of the members
    ``chosen`` (``[(family, kind), ...]``): the member file and line the error is in, and the
    contract rule it breaks where that can be told.

    Numba reports the place as a ``File "...", line N`` of the member's own file, or as the
    call site in the generated kernel (``controller_step(`` ...); the latter is traced back to
    the member whose function the generated name calls.
    """
    text = str(err)
    files = {}
    for fam, kind in chosen:
        module = importlib.import_module(module_name(fam, kind))
        files[str(source_file(module))] = (fam, kind, module)
    culprit = None
    for path, line in re.findall(r'File "([^"]+)", line (\d+)', text):
        full = str(pathlib.Path(path).resolve())
        if full in files:
            fam, _, module = files[full]
            culprit = (*files[full], f"{full}:{line}", _contract_function(fam, module, int(line)))
    if culprit is None:  # a call site in the generated kernel: whose function it calls
        for name in re.findall(r"\b([a-z_]+)\(", text):
            key = KERNEL_NAMES.get(name)
            if key is None:
                continue
            for fam, kind, module in files.values():
                if fam == key[0] and not module.__name__.startswith("aofstsm."):
                    culprit = (fam, kind, module, _code_line(module, key[1]), key[1])
            if culprit is None:
                for fam, kind, module in files.values():
                    if fam == key[0]:
                        culprit = (fam, kind, module, _code_line(module, key[1]), key[1])
    if culprit is None:  # nowhere said: the first user member, else the controller
        users = [v for v in files.values() if not v[2].__name__.startswith("aofstsm.")]
        fam, kind, module = (users or list(files.values()))[0]
        culprit = (fam, kind, module, str(source_file(module)), None)
    fam, kind, module, where, func = culprit
    summary = _summary_line(text)
    unpacks = "unpack" in text or "wrong tuple length" in text
    if func is not None and (fam, func) in RETURNS and unpacks:
        names_ = RETURNS[(fam, func)]
        summary = f"{func} must return {len(names_)} values ({', '.join(names_)}); Numba: {summary}"
    elif (m := re.search(r"NameError: name '(\w+)' is not defined", text)) is not None:
        summary = (
            f"{m.group(1)} is a global Numba cannot compile (a module-level dict, list, set or "
            f"object is not a constant it can type; pass numbers through PARAMS)"
        )
    return fam, kind, f"{where}: {summary} (the {fam} contract, aofstsm/family.py)"


def label(family: str, kind: str) -> str:
    """The display name of member ``kind`` (its ``LABEL``, else ``kind``)."""
    return getattr(resolve(family, kind), "LABEL", kind)


def labels(family: str) -> dict[str, str]:
    """``{name: display name}`` of every built-in and registered member of ``family``: the one
    map figures, tables and study labels read (each member declares its ``LABEL`` once)."""
    return {name: label(family, name) for name in names(family)}


def recorded_signals(module: types.ModuleType, signal_names) -> tuple[str, ...]:
    """The signals a controller member records: its ``SIGNALS``, else every ``STATE`` name that
    is one of ``signal_names`` (the kernel's, :data:`aofstsm.kernels.layout.SIGNAL_NAMES`).

    Raises
    ------
    MemberError
        When ``SIGNALS`` names something that is not one of its ``STATE`` or not a signal the
        kernel has a column for.
    """
    state = tuple(getattr(module, "STATE", ()))
    declared = getattr(module, "SIGNALS", None)
    if declared is None:
        return tuple(name for name in state if name in signal_names)
    for name in declared:
        if name not in state or name not in signal_names:
            raise MemberError(
                f"{getattr(module, '__file__', module.__name__)}: SIGNALS names {name!r}, which "
                f"is not one of its STATE {list(state)} and the kernel's signals "
                f"{list(signal_names)}"
            )
    return tuple(declared)


def source_file(module: types.ModuleType) -> pathlib.Path:
    return pathlib.Path(module.__file__).resolve()


# --------------------------------------------------------------------------------------------
# Parameters: validation and packing, from the declarations
# --------------------------------------------------------------------------------------------


def param_values(params, source, prefix: str) -> dict:
    """Each declared parameter's raw value: from ``source`` (a mapping, or an object whose
    attributes are the values) or its default; ``default_from`` resolved."""
    if source is None:
        source = {}
    if isinstance(source, Mapping):
        known = {p.name for p in params}
        for key in source:
            if key not in known:
                raise _config_error(
                    f"{prefix}{key}", source[key], f"unknown parameter; known: {sorted(known)}"
                )
        get = source.get
    else:

        def get(name, default=None):
            return getattr(source, name, default)

    raw = {p.name: get(p.name, p.default) for p in params}
    for p in params:
        if raw[p.name] is None and p.default_from is not None:
            raw[p.name] = raw[p.default_from]
    return raw


def member_source(member, group, builtin: bool) -> dict:
    """The raw parameter values of ``member`` from a config group (``controller``, ...).

    A built-in member reads a parameter from the group's field of that name when there is one
    (``controller.k1_bar``), else from ``group.params``; a user member only from ``params``.
    ``params`` may hold only declared names (and, for a built-in, none that is a field).
    """
    params = getattr(member, "PARAMS", ())
    declared = {p.name for p in params}
    fields = set(getattr(group, "__dataclass_fields__", ())) if builtin else set()
    extra = dict(group.params)
    for key in extra:
        if key not in declared or key in fields:
            allowed = sorted(declared - fields)
            raise _config_error(
                f"{type(group).__name__.removesuffix('Config').lower()}.params.{key}",
                extra[key],
                f"unknown parameter; known: {allowed}"
                + (" (the others are the group's own fields)" if fields & declared else ""),
            )
    return {
        p.name: getattr(group, p.name) if p.name in fields else extra.get(p.name, p.default)
        for p in params
    }


def _config_error(field, value, allowed):
    from aofstsm.values import ConfigError

    return ConfigError(field, value, allowed)


def validate_params(params, source, prefix: str, n: int) -> None:
    """Check every declared parameter's value (type, range, per-joint length)."""
    pack_params(params, source, prefix, n)


def pack_params(params, source, prefix: str, n: int):
    """The (n, P) float64 block of declared parameters (P = Σ size), validated."""
    import numpy as np

    from aofstsm import values as cfg

    raw = param_values(params, source, prefix)
    columns = []
    for p in params:
        name = prefix + p.name
        v = raw[p.name]
        rules = dict(low=p.low, high=p.high, low_open=p.low_open, high_open=p.high_open)
        if isinstance(p.default, bool):
            # A switch (e.g. the super-twisting anti-windup): true or false, packed as 1.0 / 0.0.
            if not isinstance(v, bool):
                raise _config_error(name, v, "true or false")
            columns.append([1.0 if v else 0.0] * n)
        elif p.size > 1:
            rows = _sized_rows(name, v, n, p.size, rules)
            for c in range(p.size):
                columns.append([rows[i][c] for i in range(n)])
        elif p.per_joint:
            columns.append(cfg._per_joint(name, v, n, **rules))
        else:
            columns.append([cfg._number(name, v, **rules)] * n)
    block = np.empty((n, len(columns)))
    for c, col in enumerate(columns):
        block[:, c] = col
    return block


def _sized_rows(name, v, n, size, rules):
    from aofstsm import values as cfg

    if isinstance(v, (list, tuple)) and len(v) == size and all(cfg._is_number(x) for x in v):
        row = [cfg._number(f"{name}[{c}]", x, **rules) for c, x in enumerate(v)]
        return [row] * n
    rows = isinstance(v, (list, tuple)) and all(isinstance(r, (list, tuple)) for r in v)
    if rows and len(v) == n:
        out = []
        for i, r in enumerate(v):
            if len(r) != size:
                raise _config_error(f"{name}[{i}]", r, f"{size} numbers")
            out.append([cfg._number(f"{name}[{i}][{c}]", x, **rules) for c, x in enumerate(r)])
        return out
    raise _config_error(
        name, v, f"{size} numbers, or {n} rows of {size} numbers (one row per joint)"
    )


def column_index(params, name: str) -> int:
    """Column of parameter ``name`` in the packed row (:func:`indices`)."""
    return indices(params)[name]


def indices(declared) -> dict[str, int]:
    """Column of each declared name: for ``PARAMS`` (Param rows) the first column of each
    parameter in the packed row ``p`` (a ``size``-k parameter takes k columns), for ``STATE``
    or any tuple of names its position. A member computes its index constants from it,
    ``K1, N_GAIN = (indices(PARAMS)[k] for k in ("k1", "N"))``, rather than keeping them by
    hand; they are plain ints at import, so Numba compiles them as constants."""
    out: dict[str, int] = {}
    col = 0
    for d in declared:
        name, size = (d.name, d.size) if isinstance(d, Param) else (d, 1)
        if name in out:
            raise MemberError(
                f"{name!r} is declared twice in {[getattr(x, 'name', x) for x in declared]}"
            )
        out[name] = col
        col += size
    return out


def width(declared) -> int:
    """Columns of the packed row of ``declared`` (``PARAMS``): P = Σ size."""
    return sum(p.size for p in declared)


def kind_of(family: str, group) -> str:
    """The member name a config group chooses: ``observer.feedback``, else ``<group>.kind``."""
    return group.feedback if family == "observer" else group.kind


def params_doc(params) -> str:
    """A markdown table of the declared parameters (the docs, generated)."""
    lines = ["| parameter | default | allowed | per joint | meaning |", "|---|---|---|---|---|"]
    for p in params:
        default = p.default if p.default is not None else f"= {p.default_from}"
        allowed = p.allowed() or "any number"
        if isinstance(p.default, float) and not math.isfinite(p.default):
            default = str(p.default)
        lines.append(
            f"| `{p.name}` | {default} | {allowed} | {'yes' if p.per_joint else 'no'}"
            f"{f' ({p.size} values)' if p.size > 1 else ''} | {p.doc} |"
        )
    return "\n".join(lines)


#: The families whose members declare PARAMS and so get typed ``<family>.params.<name>`` columns.
PARAM_FAMILIES = ("controller", "trajectory", "plant", "observer")


def param_cells(config) -> dict[str, float | None]:
    """Every declared parameter of ``config``'s chosen members as typed cells, defaults
    included: ``controller.params.k1`` (the value every joint shares, else None), and for a
    per-joint parameter ``controller.params.k1[i]`` for each joint i; a parameter of ``size``
    numbers per joint gives ``name[c]`` (the row the joints share, else None).

    ``config`` is a validated :class:`aofstsm.config.tree.RunConfig`; the values are those the
    kernel gets (:func:`pack_params` of the member's own declaration).
    """
    n = config.n_joints
    out: dict[str, float | None] = {}
    for fam in PARAM_FAMILIES:
        group = getattr(config, fam, None)
        if group is None or not hasattr(group, "params"):  # a group without members' params
            continue
        kind = kind_of(fam, group)
        member = resolve(fam, kind)
        params = getattr(member, "PARAMS", None)
        if not params:
            continue
        source = member_source(member, group, is_builtin(fam, kind))
        block = pack_params(params, source, f"{fam}.params.", n)
        col = 0
        for p in params:
            name = f"{fam}.params.{p.name}"
            cells = block[:, col : col + p.size]
            col += p.size
            shared = bool((cells == cells[0]).all())
            if p.size > 1:
                for c in range(p.size):
                    out[f"{name}[{c}]"] = float(cells[0, c]) if shared else None
                continue
            out[name] = float(cells[0, 0]) if shared else None
            if p.per_joint:
                for i in range(n):
                    out[f"{name}[{i}]"] = float(cells[i, 0])
    return out
