"""Typed, validated run configuration (docs/model.md §7).

A run is described by :class:`RunConfig`, a tree of frozen dataclasses whose defaults are the
paper's settings (Sect. 5.1) with the corrections of docs/model.md. :func:`validate` checks
every field's type and range and raises :class:`ConfigError` naming the field, its value and
what is allowed; the engine calls it before anything is compiled. :func:`from_dict` builds a
config from nested mappings (YAML, Hydra) and refuses unknown keys.

Per-joint gains accept a scalar (broadcast to every joint) or a list with one value per joint;
the number of joints comes from the plant (2 for ``two_link``, one per link for ``serial``).
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, fields, is_dataclass
from typing import Any

from aofstsm import family
from aofstsm.fractional import DEFINITIONS, MEMORY_KINDS
from aofstsm.observers import DISCRETIZATIONS
from aofstsm.plants import _nonideal
from aofstsm.values import (  # noqa: F401 - re-exported: cfg.ConfigError, cfg._per_joint, ...
    MESSAGE_VALUE_CHARS,
    ConfigError,
    _is_number,
    _number,
    _per_joint,
    _range_text,
    coulomb_pair,
    short_repr,
    sine_terms,
)

PerJoint = float | Sequence[float]


class ConfigFileError(ConfigError):
    """A config file that cannot be read as a config: names the file and the problem."""

    def __init__(self, path, problem: str):
        self.path = str(path)
        self.problem = problem
        ValueError.__init__(self, f"config file {self.path}: {problem}")
        self.field, self.value, self.allowed = "file", self.path, problem


@dataclass(frozen=True)
class LinkConfig:
    """One row of a serial arm (``plant.kind = serial``; layout in :mod:`aofstsm.plants.serial`).

    Revolute: θ = q + offset (``theta`` must stay 0); prismatic: d = q + offset (``d`` must stay
    0). Inertial data in the link's own DH frame. Motor-side ``Jm``, ``B``, ``Tc`` are referred
    to the joint through the gear ratio ``G`` (armature J_m G², viscous B G², Coulomb abs(G) T_c),
    as in Corke's Robotics Toolbox.
    """

    joint: str = "revolute"
    a: float = 0.0
    alpha: float = 0.0
    d: float = 0.0
    theta: float = 0.0
    offset: float = 0.0
    m: float = 0.0
    #: Centre of mass in the link frame [m].
    r: Sequence[float] = (0.0, 0.0, 0.0)
    #: Inertia about the COM in the link frame: Ixx, Iyy, Izz, Ixy, Iyz, Ixz [kg m²].
    I: Sequence[float] = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    #: Motor (rotor) inertia [kg m²], gear ratio, motor viscous friction [N m s/rad].
    Jm: float = 0.0
    G: float = 1.0
    B: float = 0.0
    #: Motor Coulomb friction: one number (±) or [T_c+ >= 0, T_c- <= 0] [N m].
    Tc: PerJoint = 0.0


@dataclass(frozen=True)
class PlantConfig:
    """The manipulator (docs/model.md §1, paper Table 1).

    ``kind = "two_link"`` uses m1 … disturbance_scale (the closed form); ``kind = "serial"`` uses
    ``convention``, ``links``, ``gravity_vector``, ``coulomb_velocity`` and the per-joint
    disturbance d_i = disturbance_scale (c_i q̇_i + A_i sin(ω_i q_i)) (zero by default). A user's
    plant member (``kind`` its module path or registered name, :mod:`aofstsm.family`) reads its
    own ``params``; ``q0``, ``qdot0`` and the non-idealities apply to every plant.
    """

    kind: str = "two_link"
    m1: float = 0.1
    m2: float = 0.1
    I1: float = 0.1
    I2: float = 5.0
    l1: float = 1.0
    l2: float = 0.85
    g: float = 9.81
    #: "textbook" (the default, model §1; conserves energy) or "as_printed" (paper's cos q2 in G1).
    gravity: str = "textbook"
    #: Multiplies the paper's disturbance d (1 = paper, 0 = none).
    disturbance_scale: float = 1.0
    q0: PerJoint = (0.1, -0.3)
    qdot0: PerJoint = 0.0
    #: Serial arms: "standard" or "modified" (Craig) DH rows.
    convention: str = "standard"
    links: tuple = ()
    #: Gravity acceleration in base coordinates [m/s²] (serial arms).
    gravity_vector: Sequence[float] = (0.0, 0.0, -9.81)
    #: Coulomb friction smoothing tanh(q̇ / v_c); 0 = sign(q̇) (serial arms).
    coulomb_velocity: float = 0.0
    disturbance_viscous: PerJoint = 0.0
    disturbance_amplitude: PerJoint = 0.0
    disturbance_frequency: PerJoint = 0.0
    # Joint friction, both kinds (docs/model.md §14): F(q̇) = F_v q̇ + (F_c + (F_s − F_c)
    # exp(−(q̇/v_s)²)) tanh(q̇/v_c), per joint; on top of a serial arm's motor friction.
    #: F_v [N m s/rad], >= 0.
    friction_viscous: PerJoint = 0.0
    #: F_c [N m], >= 0.
    friction_coulomb: PerJoint = 0.0
    #: [F_s, v_s] (static level [N m], Stribeck velocity [rad/s]), one pair per joint, or None.
    friction_stribeck: Sequence | None = None
    #: v_c [rad/s] of tanh(q̇ / v_c); 0 = sign(q̇).
    friction_smoothing: PerJoint = 0.01
    #: A point mass [kg] at the tip of the last link (docs/model.md §14); 0 = none.
    payload_mass: float = 0.0
    #: The payload is picked up at this time [s] (absent before; 0 = from the start), in [0, T].
    payload_time: float = 0.0
    #: An external torque pulse added to the applied torque [N m], per joint ...
    pulse_amplitude: PerJoint = 0.0
    #: ... over [pulse_start, pulse_start + pulse_duration) [s]; pulse_start in [0, T].
    pulse_start: float = 0.0
    pulse_duration: float = 0.0
    #: A user member's parameters (its PARAMS, :mod:`aofstsm.family`).
    params: dict = field(default_factory=dict)


@dataclass(frozen=True)
class TrajectoryConfig:
    """Desired trajectory (model §1; layouts in :mod:`aofstsm.trajectories`).

    ``paper``: the 2-joint q_d of model §1. ``sines``: q_d,i = offset_i + Σ_k A_ik sin(ω_ik t +
    φ_ik); ``amplitude``, ``frequency`` [rad/s] and ``phase`` [rad] are each a number (every joint,
    one term), a list of n numbers (one term per joint) or a list of n lists (terms per joint).
    ``min_jerk``: from ``start`` to ``goal`` over [t_start, t_start + duration].
    """

    kind: str = "paper"
    offset: PerJoint = 0.0
    amplitude: Sequence = 0.0
    frequency: Sequence = 1.0
    phase: Sequence = 0.0
    start: PerJoint = 0.0
    goal: PerJoint = 0.0
    t_start: float = 0.0
    duration: float = 1.0
    #: A user member's parameters (its PARAMS, :mod:`aofstsm.family`).
    params: dict = field(default_factory=dict)


def _declared_fields() -> dict[str, family.Param]:
    """The built-in controllers' declared parameters (their ``PARAMS``), first declaration of
    each name: the shared gains below take their defaults and rules from it, so a gain is
    declared once, in its member (tested: every member declaring a name declares the same)."""
    out: dict[str, family.Param] = {}
    for kind in family.BUILTIN["controller"]:
        for p in family.resolve("controller", kind).PARAMS:
            out.setdefault(p.name, p)
    return out


_DECLARED = _declared_fields()


@dataclass(frozen=True)
class ControllerConfig:
    """AOFSTSM / OFSTSM gains (docs/model.md §6–§7, paper Sect. 5.1).

    The gains shared by the built-in controllers are fields (``controller.k1``, the CLI keys);
    their defaults and allowed ranges are those the members declare (``PARAMS``, e.g.
    :mod:`aofstsm.controllers.aofstsm`). A member's other parameters go in ``params``.
    """

    kind: str = "aofstsm"
    beta: float = 0.99
    nu: float = _DECLARED["nu"].default
    k1_bar: PerJoint = _DECLARED["k1_bar"].default
    k2_bar: PerJoint = _DECLARED["k2_bar"].default
    k1: PerJoint = _DECLARED["k1"].default
    k2: PerJoint = _DECLARED["k2"].default
    #: τ = N u (docs/model.md §6). Paper: diag(0.1, 0.1).
    N: PerJoint = _DECLARED["N"].default
    zeta: float = _DECLARED["zeta"].default
    gamma: float = _DECLARED["gamma"].default
    #: ς̂(0) for AOFSTSM, or the fixed bound ς for OFSTSM; 3 values, or n rows of 3.
    sigma_hat0: Sequence = _DECLARED["sigma_hat0"].default
    #: The super-twisting members (AOFSTSM, OFSTSM, STA): conditional integration of η while
    #: the actuator falls short of the command (docs/model.md §6); false as in the paper.
    anti_windup: bool = _DECLARED["anti_windup"].default
    #: FONFTSM only (a reconstruction, docs/model.md §6): exponent γ1 > 1 of its first surface term.
    gamma1: float = _DECLARED["gamma1"].default
    #: FONFTSM only: exponent 0 < γ2 < 1 of its second term; None = ν ("same as proposed").
    gamma2: float | None = _DECLARED["gamma2"].default
    #: FONFTSM only: reaching-law exponent 0 < ρ < 1 of K̂2 sig(s)^ρ.
    rho: float = _DECLARED["rho"].default
    #: FONFTSM only: adaptation rate μ ≥ 0 of K̂2; None = γ ("same as proposed").
    mu: float | None = _DECLARED["mu"].default
    #: A user member's parameters (its PARAMS, :mod:`aofstsm.family`); built-in members read
    #: the fields above.
    params: dict = field(default_factory=dict)

    @property
    def memory_inputs(self) -> int:
        """How many fractional-memory inputs the controller member declares (its ``MEMORY``):
        the histories each run keeps per joint (:mod:`aofstsm.engine.budget`)."""
        return len(family.resolve("controller", self.kind).MEMORY)


@dataclass(frozen=True)
class ObserverConfig:
    """Feedback mode and the robust exact differentiator (docs/model.md §4)."""

    #: The observer member: "state" (measured q, true q̇), "output" (differentiator estimates),
    #: or a user's member by module path or registered name (:mod:`aofstsm.family`).
    feedback: str = "state"
    #: Lipschitz constant L (bound on |q'''|), per joint. Not given by the paper.
    L: PerJoint = 1.0e3
    lambdas: Sequence[float] = (1.1, 1.5, 2.0)
    discretization: str = "taylor"
    #: A user member's parameters (its PARAMS, :mod:`aofstsm.family`).
    params: dict = field(default_factory=dict)


@dataclass(frozen=True)
class MemoryConfig:
    """Grünwald–Letnikov memory (docs/model.md §5)."""

    #: "soe" (the default: O(1) per step, within 4e-11 of the direct full GL sum, see
    #: :mod:`aofstsm.fractional.soe`), "full" (the direct sum, the reference), "window" or
    #: "oustaloup" (FOMCON's filters, :mod:`aofstsm.fractional.oustaloup`).
    kind: str = "soe"
    #: Ring-buffer length L for kind "window" (m = L − 1).
    window_length: int = 1000
    #: "riemann_liouville" (the default, docs/model.md §5), "caputo" (Caputo's derivative
    #: D^beta (x - x(0)); the integral D^(beta-1) x is the same under both) or "shifted_both"
    #: (x(0) subtracted before both operators: not Caputo's, kept to reproduce earlier runs).
    definition: str = "riemann_liouville"
    #: Exact GL weights K for kind "soe" (docs/model.md §5).
    soe_exact: int = 32
    #: Decaying exponentials M fitted to the weight tail j >= K for kind "soe" (docs/model.md
    #: §5); 44 keeps the fitted weights within ~1e-11 relative for horizons up to 1e5 steps.
    soe_terms: int = 44
    #: Kind "oustaloup": order N (2N + 1 zero/pole pairs), FOMCON's default 5.
    oustaloup_order: int = 5
    #: Kind "oustaloup": the band [low, high] in rad/s, FOMCON's default [1e-3, 1e3].
    oustaloup_low: float = 1.0e-3
    oustaloup_high: float = 1.0e3
    #: Kind "oustaloup": corner ω_c [rad/s] of the low-pass 1/(s/ω_c + 1) in series, FOMCON's
    #: default 1e3; 0 for none.
    oustaloup_lowpass: float = 1.0e3


@dataclass(frozen=True)
class NoiseConfig:
    """Band-limited white measurement noise on q (docs/model.md §3). Power 0 turns it off."""

    power: float = 0.0
    sample_time: float = 1.0e-3


@dataclass(frozen=True)
class ActuatorConfig:
    """What becomes of the commanded torque (docs/model.md §12): ``kind`` "ideal" (applied as it
    is) or "limited" (motor lag, rate limit, saturation; ``null`` skips a stage)."""

    kind: str = "ideal"
    #: Motor lag ω_a [rad/s] (limited); null: none.
    bandwidth: float | None = None
    #: Rate limit ρ [N·m/s] (limited); null: none.
    rate_max: float | None = None
    #: Saturation τmax [N·m], one number or one per joint (limited); null: none. Typed PerJoint
    #: (None allowed) so that the summary gets its per-joint columns ``actuator.tau_max[i]``.
    tau_max: PerJoint = None  # type: ignore[assignment]


@dataclass(frozen=True)
class SensorConfig:
    """What the controller sees of q (docs/model.md §12): ``kind`` "ideal" (q + noise) or
    "encoder" (quantized by Δ and delayed by whole control samples)."""

    kind: str = "ideal"
    #: Δ [rad] (encoder); 0: none.
    quantization: float = 0.0
    #: Counts per revolution (encoder), Δ = 2π / counts; null: use ``quantization``.
    counts_per_rev: int | None = None
    #: Delay d [control samples] (encoder); 0: none.
    delay: int = 0
    #: White-noise power on the velocity state feedback sees (encoder) [rad²/s]; 0: the exact
    #: (delayed) q̇.
    velocity_noise: float = 0.0


@dataclass(frozen=True)
class MetricsConfig:
    """Metric settings (docs/model.md §8).

    ``transient``: the "after" metrics use t >= transient [s]. ``None`` (the default) means the
    paper's 1 s, shortened to T/2 for runs of T < 2 s so that a short run still has an "after"
    part (:func:`transient_of`); a value set by hand must be < T. ``chattering_cutoff``: the
    cutoff f_c [Hz] of the ``chattering_hf`` metric's high-pass filter; ``None`` (the default)
    means 50 Hz, or no such metric (NaN) for a plant step dt too coarse to resolve it
    (:func:`chattering_cutoff_of`); a value set by hand must satisfy 0 < f_c < 1/(2 dt).
    """

    transient: float | None = None
    convergence_tol: float = 1.0e-2
    divergence_bound: float = 100.0
    chattering_cutoff: float | None = None


@dataclass(frozen=True)
class OutputConfig:
    """What a run keeps besides its metrics."""

    timeseries: bool = True
    decimation: int = 1


@dataclass(frozen=True)
class RunConfig:
    """One simulation run. Defaults: the paper's SF AOFSTSM run with β = 0.99."""

    plant: PlantConfig = field(default_factory=PlantConfig)
    trajectory: TrajectoryConfig = field(default_factory=TrajectoryConfig)
    controller: ControllerConfig = field(default_factory=ControllerConfig)
    observer: ObserverConfig = field(default_factory=ObserverConfig)
    memory: MemoryConfig = field(default_factory=MemoryConfig)
    noise: NoiseConfig = field(default_factory=NoiseConfig)
    actuator: ActuatorConfig = field(default_factory=ActuatorConfig)
    sensor: SensorConfig = field(default_factory=SensorConfig)
    metrics: MetricsConfig = field(default_factory=MetricsConfig)
    output: OutputConfig = field(default_factory=OutputConfig)
    dt: float = 1.0e-3
    T: float = 10.0
    seed: int = 0
    #: Period h_c of the controller, observer, sensor, actuator and fractional memory [s], a
    #: whole multiple of dt (docs/model.md §13); None: dt.
    control_dt: float | None = None

    def replace(self, **changes) -> RunConfig:
        """A copy with dotted-path changes, e.g. ``cfg.replace(**{"controller.beta": 0.5})``."""
        return replace(self, **changes)

    @property
    def n_joints(self) -> int:
        return n_joints(self)

    @property
    def n_steps(self) -> int:
        return int(round(self.T / self.dt))


def replace(config, _prefix="", **changes):
    """``dataclasses.replace`` that accepts dotted paths into nested configs."""
    nested: dict[str, dict[str, Any]] = {}
    direct: dict[str, Any] = {}
    for key, value in changes.items():
        head, _, rest = key.partition(".")
        if rest:
            nested.setdefault(head, {})[rest] = value
        else:
            direct[key] = value
    names = {f.name for f in fields(config)}
    for key in list(nested) + list(direct):
        if key not in names:
            value = changes.get(key, nested.get(key))
            raise ConfigError(_prefix + key, value, f"unknown key; known: {sorted(names)}")
    for head, sub in nested.items():
        if not is_dataclass(getattr(config, head)):
            raise ConfigError(_prefix + head, sub, "a plain value, not a group of fields")
        direct[head] = replace(getattr(config, head), _prefix=f"{_prefix}{head}.", **sub)
    return dataclasses.replace(config, **direct)


# --------------------------------------------------------------------------------------------
# Building from mappings
# --------------------------------------------------------------------------------------------


def _from_mapping(cls, data: Mapping, prefix: str):
    if not isinstance(data, Mapping):
        raise ConfigError(prefix.rstrip(".") or "config", data, "a mapping of fields")
    known = {f.name: f for f in fields(cls)}
    kwargs = {}
    for key, value in data.items():
        if key not in known:
            raise ConfigError(f"{prefix}{key}", value, f"unknown key; known: {sorted(known)}")
        default = (
            known[key].default_factory()
            if known[key].default_factory is not dataclasses.MISSING
            else known[key].default
        )
        if is_dataclass(default):
            kwargs[key] = _from_mapping(type(default), value, f"{prefix}{key}.")
        elif cls is PlantConfig and key == "links":
            kwargs[key] = _links_from(value, f"{prefix}{key}")
        else:
            kwargs[key] = _plain(value)
    return cls(**kwargs)


def _links_from(value, name):
    if isinstance(value, Mapping) or not (
        isinstance(value, (list, tuple)) or type(value).__name__ == "ListConfig"
    ):
        raise ConfigError(name, value, "a list of link mappings (DH rows)")
    return tuple(
        v if isinstance(v, LinkConfig) else _from_mapping(LinkConfig, v, f"{name}[{i}].")
        for i, v in enumerate(value)
    )


#: Largest arm file read [bytes], and most values it may expand to (YAML aliases can nest a
#: 1.4 KB file into millions of values).
ARM_FILE_BYTES = 1 << 20
ARM_FILE_VALUES = 100_000


def _expanded_values(data, limit: int) -> int:
    """How many scalars ``data`` holds once aliases are expanded, counting up to ``limit``."""
    count, stack = 0, [data]
    while stack:
        item = stack.pop()
        if isinstance(item, Mapping):
            stack.extend(item.values())
        elif isinstance(item, (list, tuple)):
            stack.extend(item)
        else:
            count += 1
        if count + len(stack) > limit:
            return limit + 1
    return count


def read_arm_file(path) -> dict:
    """The mapping of an arm file, or :class:`ConfigFileError` naming the file and problem
    (missing, too big, YAML syntax, unknown tag, empty, alias expansion past the cap)."""
    import yaml

    try:
        size = os.path.getsize(path)
        if size > ARM_FILE_BYTES:
            raise ConfigFileError(path, f"{size} bytes, more than the {ARM_FILE_BYTES} allowed")
        with open(path) as fh:
            data = yaml.safe_load(fh)
    except OSError as err:
        raise ConfigFileError(path, err.strerror or str(err)) from None
    except yaml.YAMLError as err:
        raise ConfigFileError(path, yaml_problem(err)) from None
    if data is None:
        raise ConfigFileError(path, "empty (an arm file holds kind: serial and its links)")
    if not isinstance(data, Mapping):
        raise ConfigFileError(path, f"a mapping of plant fields, not {type(data).__name__}")
    if _expanded_values(data, ARM_FILE_VALUES) > ARM_FILE_VALUES:
        raise ConfigFileError(
            path, f"expands to more than {ARM_FILE_VALUES} values (nested YAML aliases?)"
        )
    return data


def yaml_problem(err) -> str:
    """One line from a PyYAML error: what went wrong and where (line, column)."""
    mark = getattr(err, "problem_mark", None)
    problem = getattr(err, "problem", None) or str(err).splitlines()[0]
    where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark is not None else ""
    context = getattr(err, "context", None)
    return f"{context + ': ' if context else ''}{problem}{where}"


def load_arm(path, **changes) -> PlantConfig:
    """A serial arm from a YAML file of DH rows (the format of ``conf/plant/*.yaml``).

    The file holds :class:`PlantConfig` fields (``kind: serial``, ``convention``, ``links`` …);
    ``changes`` override fields; ``q0`` defaults to 0 on every joint. The result is validated.
    A file that cannot be read as an arm raises :class:`ConfigFileError` (one line).
    """
    data = dict(read_arm_file(path))
    data.setdefault("q0", 0.0)
    plant = _from_mapping(PlantConfig, data, "plant.")
    plant = dataclasses.replace(plant, **changes) if changes else plant
    validate(RunConfig(plant=plant, trajectory=TrajectoryConfig(kind="sines")))
    return plant


def _plain(value):
    """Lists (from YAML/OmegaConf) become tuples so configs stay frozen; mappings plain dicts."""
    if isinstance(value, Mapping) or type(value).__name__ == "DictConfig":
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)) or type(value).__name__ == "ListConfig":
        return tuple(_plain(v) for v in value)
    return value


def from_dict(data: Mapping) -> RunConfig:
    """Build a :class:`RunConfig` from nested mappings; unknown keys are refused."""
    return _from_mapping(RunConfig, data, "")


def to_dict(config) -> dict:
    """Nested plain dict of a config (tuples become lists)."""

    def conv(v):
        if is_dataclass(v):
            return {f.name: conv(getattr(v, f.name)) for f in fields(v)}
        if isinstance(v, tuple):
            return [conv(x) for x in v]
        if isinstance(v, dict):
            return {k: conv(x) for k, x in v.items()}
        return v

    return conv(config)


# --------------------------------------------------------------------------------------------
# Validation (docs/model.md §7)
# --------------------------------------------------------------------------------------------


def _choice(name, v, options):
    if not isinstance(v, str) or v not in options:
        raise ConfigError(name, v, f"one of {sorted(options)}")
    return v


def n_joints(config: RunConfig) -> int:
    """Number of joints, from the plant member's ``JOINTS`` (0: one per link, serial arms)."""
    kind = config.plant.kind
    joints = 2 if kind == "two_link" else _member("plant", kind).JOINTS
    if joints:
        return joints
    links = config.plant.links
    if not isinstance(links, tuple) or len(links) < 1:
        raise ConfigError("plant.links", links, "a non-empty list of links (DH rows)")
    return len(links)


def _vector(name, v, size, **rules):
    if not (isinstance(v, (list, tuple)) and len(v) == size):
        raise ConfigError(name, v, f"{size} numbers")
    return [_number(f"{name}[{i}]", x, **rules) for i, x in enumerate(v)]


def _validate_link(name, link) -> None:
    if not isinstance(link, LinkConfig):
        raise ConfigError(
            name, link, "an aofstsm.config.tree.LinkConfig (or a mapping of its fields)"
        )
    _choice(f"{name}.joint", link.joint, ("revolute", "prismatic"))
    for key in ("a", "alpha", "d", "theta", "offset"):
        _number(f"{name}.{key}", getattr(link, key))
    if link.joint == "revolute" and link.theta != 0.0:
        raise ConfigError(f"{name}.theta", link.theta, "0 for a revolute joint (use offset)")
    if link.joint == "prismatic" and link.d != 0.0:
        raise ConfigError(f"{name}.d", link.d, "0 for a prismatic joint (use offset)")
    _number(f"{name}.m", link.m, low=0.0, low_open=False)
    _vector(f"{name}.r", link.r, 3)
    ixx, iyy, izz, ixy, iyz, ixz = _vector(f"{name}.I", link.I, 6)
    inertia = [[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]]
    if _min_eigenvalue(inertia) < -1e-12 * max(1.0, ixx + iyy + izz):
        raise ConfigError(f"{name}.I", link.I, "a positive semidefinite inertia tensor")
    _number(f"{name}.Jm", link.Jm, low=0.0, low_open=False)
    if _number(f"{name}.G", link.G) == 0.0:
        raise ConfigError(f"{name}.G", link.G, "a non-zero gear ratio")
    _number(f"{name}.B", link.B, low=0.0, low_open=False)
    coulomb_pair(f"{name}.Tc", link.Tc)


def _min_eigenvalue(a) -> float:
    import numpy as np

    return float(np.linalg.eigvalsh(np.array(a, dtype=float)).min())


def sigma_rows(name, v, n):
    """ς̂(0) as n rows of 3 non-negative numbers (3 values broadcast to every joint)."""
    if isinstance(v, (list, tuple)) and len(v) == 3 and all(_is_number(x) for x in v):
        row = [_number(f"{name}[{c}]", x, low=0.0, low_open=False) for c, x in enumerate(v)]
        return [row] * n
    if (
        isinstance(v, (list, tuple))
        and len(v) == n
        and all(isinstance(r, (list, tuple)) for r in v)
    ):
        rows = []
        for i, r in enumerate(v):
            if len(r) != 3:
                raise ConfigError(f"{name}[{i}]", r, "3 numbers [ς1, ς2, ς3]")
            rows.append(
                [_number(f"{name}[{i}][{c}]", x, low=0.0, low_open=False) for c, x in enumerate(r)]
            )
        return rows
    raise ConfigError(name, v, f"3 numbers, or {n} rows of 3 numbers (one row per joint)")


def _member(family_name, kind):
    """The member module of ``kind`` (:mod:`aofstsm.family`), or a ConfigError naming the key
    (``observer.feedback`` for an observer, else ``<family>.kind``)."""
    key = "observer.feedback" if family_name == "observer" else f"{family_name}.kind"
    if not isinstance(kind, str):
        raise ConfigError(key, kind, f"one of {family.names(family_name)}")
    try:
        return family.resolve(family_name, kind)
    except family.MemberError as err:
        allowed = str(err).split("is not allowed: ")[-1]
        raise ConfigError(key, kind, allowed) from None


def _member_params(family_name, member, group, n):
    """The member's declared parameters (:mod:`aofstsm.family`): a built-in member's fields of
    the group are checked above; what it or a user member reads from ``group.params`` here."""
    if not isinstance(group.params, Mapping):
        raise ConfigError(f"{family_name}.params", group.params, "a mapping of parameters")
    kind = family.kind_of(family_name, group)
    builtin = family.is_builtin(family_name, kind)
    params = getattr(member, "PARAMS", None)
    if params is None:
        if group.params:
            raise ConfigError(
                f"{family_name}.params", group.params, f"empty: {kind!r} declares none"
            )
        return
    source = family.member_source(member, group, builtin)
    own = [p for p in params if not (builtin and hasattr(group, p.name))]
    family.validate_params(own, {p.name: source[p.name] for p in own}, f"{family_name}.params.", n)


#: The shared gains (fields of ControllerConfig) as their members declare them, in field order.
_CONTROLLER_FIELDS = tuple(
    _DECLARED[f.name] for f in fields(ControllerConfig) if f.name in _DECLARED
)


def validate(config: RunConfig) -> RunConfig:
    """Check every field of ``config`` (types, ranges, options; model §7). Returns it unchanged.

    Raises
    ------
    ConfigError
        For the first offending field, naming it, its value and what is allowed.
    """
    if not isinstance(config, RunConfig):
        raise ConfigError("config", config, "an aofstsm.RunConfig")
    for f in fields(RunConfig):
        sub = getattr(config, f.name)
        default = f.default_factory() if f.default_factory is not dataclasses.MISSING else None
        if default is not None and not isinstance(sub, type(default)):
            raise ConfigError(f.name, sub, f"a {type(default).__name__}")
    p = config.plant
    plant = _member("plant", p.kind)
    n = n_joints(config)
    if not family.is_builtin("plant", p.kind):
        _keep_defaults("plant", p, _BUILTIN_PLANT_FIELDS)
    for name in ("m1", "m2", "l1", "l2"):
        _number(f"plant.{name}", getattr(p, name), low=0.0)
    for name in ("I1", "I2", "g"):
        _number(f"plant.{name}", getattr(p, name), low=0.0, low_open=False)
    _choice("plant.gravity", p.gravity, ("textbook", "as_printed"))
    _number("plant.disturbance_scale", p.disturbance_scale)
    _per_joint("plant.q0", p.q0, n)
    _per_joint("plant.qdot0", p.qdot0, n)
    if p.kind == "serial":
        _choice("plant.convention", p.convention, ("standard", "modified"))
        for i, link in enumerate(p.links):
            _validate_link(f"plant.links[{i}]", link)
        _vector("plant.gravity_vector", p.gravity_vector, 3)
        _number("plant.coulomb_velocity", p.coulomb_velocity, low=0.0, low_open=False)
        for name in ("disturbance_viscous", "disturbance_amplitude", "disturbance_frequency"):
            _per_joint(f"plant.{name}", getattr(p, name), n)
    _member_params("plant", plant, p, n)

    tr = config.trajectory
    trajectory = _member("trajectory", tr.kind)
    need = trajectory.JOINTS
    if need and need != n:
        raise ConfigError(
            "trajectory.kind",
            tr.kind,
            f"defined for {need} joints, but the plant has {n}",
        )
    if tr.kind == "sines":
        _per_joint("trajectory.offset", tr.offset, n)
        sine_terms(tr, n)
    if tr.kind == "min_jerk":
        _per_joint("trajectory.start", tr.start, n)
        _per_joint("trajectory.goal", tr.goal, n)
        _number("trajectory.t_start", tr.t_start, low=0.0, low_open=False)
        _number("trajectory.duration", tr.duration, low=0.0)
    _member_params("trajectory", trajectory, tr, n)

    c = config.controller
    controller = _member("controller", c.kind)
    _number("controller.beta", c.beta, low=0.0, high=1.0)
    # Every shared gain, whichever member reads it, by the rule its members declare.
    family.validate_params(_CONTROLLER_FIELDS, c, "controller.", n)
    declared = {p.name for p in getattr(controller, "PARAMS", ())}
    if c.anti_windup is True and "anti_windup" not in declared:
        raise ConfigError(
            "controller.anti_windup",
            c.anti_windup,
            f"false: controller.kind={c.kind} has no super-twisting integral to hold",
        )
    _member_params("controller", controller, c, n)

    o = config.observer
    observer = _member("observer", o.feedback)
    if not family.is_builtin("observer", o.feedback):
        _keep_defaults("observer", o, ("L", "lambdas", "discretization"))
    _per_joint("observer.L", o.L, n, low=0.0)
    if not (isinstance(o.lambdas, (list, tuple)) and len(o.lambdas) == 3):
        raise ConfigError("observer.lambdas", o.lambdas, "3 numbers (λ0, λ1, λ2), each > 0")
    for i, lam in enumerate(o.lambdas):
        _number(f"observer.lambdas[{i}]", lam, low=0.0)
    _choice("observer.discretization", o.discretization, DISCRETIZATIONS)
    _member_params("observer", observer, o, n)

    m = config.memory
    _choice("memory.kind", m.kind, MEMORY_KINDS)
    _number("memory.window_length", m.window_length, low=1, low_open=False, integer=True)
    _choice("memory.definition", m.definition, DEFINITIONS)
    _number(
        "memory.soe_exact",
        m.soe_exact,
        low=1,
        low_open=False,
        high=4096,
        high_open=False,
        integer=True,
    )
    _number(
        "memory.soe_terms",
        m.soe_terms,
        low=1,
        low_open=False,
        high=64,
        high_open=False,
        integer=True,
    )

    _number(
        "memory.oustaloup_order",
        m.oustaloup_order,
        low=1,
        low_open=False,
        high=20,
        high_open=False,
        integer=True,
    )
    _number("memory.oustaloup_low", m.oustaloup_low, low=0.0)
    _number("memory.oustaloup_high", m.oustaloup_high, low=m.oustaloup_low)
    _number("memory.oustaloup_lowpass", m.oustaloup_lowpass, low=0.0, low_open=False)

    dt = _number("dt", config.dt, low=0.0)
    T = _number("T", config.T, low=0.0)
    if T < dt:
        raise ConfigError("T", config.T, f"at least one step: T >= dt = {dt}")
    _check_steps(dt, T)
    _number("seed", config.seed, low=0, low_open=False, high=2**63, integer=True)

    nz = config.noise
    _number("noise.power", nz.power, low=0.0, low_open=False)
    ts = _number("noise.sample_time", nz.sample_time, low=0.0)
    hold = ts / dt
    if abs(hold - round(hold)) > 1e-9 * max(1.0, hold) or round(hold) < 1:
        raise ConfigError(
            "noise.sample_time", nz.sample_time, f"a positive whole multiple of dt = {dt}"
        )

    _check_plant_nonideal(config, n, T)
    _check_control_dt(config, dt)
    _check_actuator_sensor(config, n)

    mt = config.metrics
    if mt.transient is not None:
        _number("metrics.transient", mt.transient, low=0.0, low_open=False)
        _check_transient(mt.transient, T)
    _number("metrics.convergence_tol", mt.convergence_tol, low=0.0)
    _number("metrics.divergence_bound", mt.divergence_bound, low=0.0)
    # The high-pass filter runs at the plant step: its cutoff must lie below dt's Nyquist
    # frequency, where the bilinear transform's pre-warping tan(π f_c dt) is finite.
    if mt.chattering_cutoff is not None:
        _number("metrics.chattering_cutoff", mt.chattering_cutoff, low=0.0, high=0.5 / dt)

    out = config.output
    if not isinstance(out.timeseries, bool):
        raise ConfigError("output.timeseries", out.timeseries, "true or false")
    _number("output.decimation", out.decimation, low=1, low_open=False, integer=True)
    for rule in RUN_RULES:
        rule(config)
    return config


# --------------------------------------------------------------------------------------------
# Rules across fields (what cannot run). Each rule is a function of the whole config that raises
# ConfigError naming the field; RUN_RULES runs after the per-field checks, in order, so a new
# rule is one function and one line in the list.
# --------------------------------------------------------------------------------------------


def _check_steps(dt: float, T: float) -> None:
    """``dt`` must divide ``T``: the kernel runs round(T / dt) steps, so a remainder would end
    the run early (dt = 0.3, T = 1 stopped at 0.9 s)."""
    steps = T / dt
    if abs(steps - round(steps)) > 1e-9 * max(1.0, steps):
        raise ConfigError(
            "T",
            T,
            f"a whole multiple of dt = {dt} (dt must divide T: T / dt = {steps:.6g} steps)",
        )


#: The paper's transient: its "after" metrics start at t = 1 s.
PAPER_TRANSIENT = 1.0


def transient_of(config: RunConfig) -> float:
    """The transient a run's "after" metrics use [s]: ``metrics.transient``, or when it is
    ``None`` the paper's 1 s, shortened to T/2 for runs of T < 2 s."""
    if config.metrics.transient is not None:
        return float(config.metrics.transient)
    return min(PAPER_TRANSIENT, 0.5 * float(config.T))


#: The ``chattering_hf`` filter's default cutoff [Hz] (docs/model.md §8).
DEFAULT_CHATTERING_CUTOFF = 50.0


def chattering_cutoff_of(config: RunConfig) -> float:
    """The ``chattering_hf`` filter's cutoff [Hz]: ``metrics.chattering_cutoff``, or when it is
    ``None`` 50 Hz where that lies below the plant step's Nyquist frequency 1/(2 dt), else NaN
    (the metric reads NaN: a coarse dt cannot resolve 50 Hz, and the default must not refuse a
    run that every other metric can score)."""
    if config.metrics.chattering_cutoff is not None:
        return float(config.metrics.chattering_cutoff)
    if DEFAULT_CHATTERING_CUTOFF < 0.5 / float(config.dt):
        return DEFAULT_CHATTERING_CUTOFF
    return math.nan


def _check_transient(transient: float, T: float) -> None:
    """Metrics "after the transient" use t >= transient (docs/model.md §8): at or past T they
    would all be empty (NaN)."""
    if transient >= T:
        raise ConfigError(
            "metrics.transient",
            transient,
            f"< T = {T} (the 'after' metrics use t >= metrics.transient)",
        )


#: The plant fields only the built-in plants read (a user plant member reads its ``params``).
_BUILTIN_PLANT_FIELDS = (
    *("m1", "m2", "I1", "I2", "l1", "l2", "g", "gravity", "disturbance_scale", "convention"),
    *("links", "gravity_vector", "coulomb_velocity", "disturbance_viscous"),
    *("disturbance_amplitude", "disturbance_frequency"),
)


def _keep_defaults(name: str, group, unread) -> None:
    """Each field of ``group`` in ``unread`` keeps its default: the chosen member does not read
    it, so that a typo or a setting meant for another member is not silently ignored."""
    default = type(group)()
    kind = family.kind_of(name, group)
    for key in unread:
        value = getattr(group, key)
        if value != getattr(default, key):
            raise ConfigError(
                f"{name}.{key}",
                value,
                f"its default {getattr(default, key)!r}: {name}={kind} does not read it",
            )


def _check_actuator_sensor(config: RunConfig, n: int) -> None:
    """The actuator and sensor members and their parameters (docs/model.md §12); a parameter a
    member does not read must keep its default, so that a typo is not silently ignored."""
    for name, group in (("actuator", config.actuator), ("sensor", config.sensor)):
        member = _member(name, group.kind)
        member.pack(group, n)
        read = {p.name for p in getattr(member, "PARAMS", ())} | {"kind"}
        _keep_defaults(name, group, [f.name for f in fields(group) if f.name not in read])
    s = config.sensor
    samples = n_control(config)
    if s.kind != "ideal" and isinstance(s.delay, int) and s.delay >= samples:
        raise ConfigError(
            "sensor.delay", s.delay, f"< the run's {samples} control samples (T / control_dt)"
        )


def _check_plant_nonideal(config: RunConfig, n: int, T: float) -> None:
    """Friction, the payload and the pulse (docs/model.md §14): coefficients and the payload's
    mass >= 0, the pickup and the pulse's start inside the run, [0, T]."""
    p = config.plant
    _nonideal.friction_rows(p, n)
    m_p = _number("plant.payload_mass", p.payload_mass, low=0.0, low_open=False)
    if m_p > 0.0 and not hasattr(_member("plant", p.kind), "with_payload"):
        raise ConfigError(
            "plant.payload_mass", p.payload_mass, f"0: plant.kind={p.kind} has no with_payload"
        )
    inside = dict(low=0.0, low_open=False, high=T, high_open=False)
    _number("plant.payload_time", p.payload_time, **inside)
    _nonideal.pulse_amplitudes(p, n)
    _number("plant.pulse_start", p.pulse_start, **inside)
    _number("plant.pulse_duration", p.pulse_duration, low=0.0, low_open=False)


def _check_control_dt(config: RunConfig, dt: float) -> None:
    """``control_dt`` must be a whole multiple m >= 1 of dt: the torque is held over m steps."""
    if config.control_dt is None:
        return
    hc = _number("control_dt", config.control_dt, low=0.0)
    m = hc / dt
    if abs(m - round(m)) > 1e-9 * max(1.0, m) or round(m) < 1:
        raise ConfigError(
            "control_dt",
            config.control_dt,
            f"a whole multiple of dt = {dt} (control_dt / dt = {m:.6g}), or null for dt",
        )


def control_substeps(config: RunConfig) -> int:
    """Plant steps per control sample, m = control_dt / dt (1 when control_dt is None)."""
    if config.control_dt is None:
        return 1
    return max(1, int(round(config.control_dt / config.dt)))


def n_control(config: RunConfig) -> int:
    """Control samples of the run: ceil(steps / m) (docs/model.md §13)."""
    m = control_substeps(config)
    return (config.n_steps + m - 1) // m


#: Whole-config rules, run in order after the per-field checks. The rules that need the engine
#: (the memory budget of a run, M(q0) of a serial arm) are registered by
#: :mod:`aofstsm.engine.checks` when the package is imported: this floor must not import them.
RUN_RULES: list = []
