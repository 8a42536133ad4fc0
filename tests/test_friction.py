"""Joint friction (docs/model.md §14), checked against the energy balance it must obey.

With τ = 0, no disturbance and the textbook gravity, the arm's energy E = ½ q̇ᵀ M q̇ + P changes
only by friction: dE/dt = −q̇ᵀ F(q̇). M and P are written here in NumPy (model §1), and F from
the model's formula, so that nothing of the engine's plant code checks itself.
"""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

import aofstsm
from aofstsm import ConfigError, RunConfig
from aofstsm.cli import CONF_DIR
from aofstsm.config.tree import load_arm
from aofstsm.engine.run import call_kernel, kernel_args, members
from aofstsm.kernels import codegen
from aofstsm.kernels import layout as L

PLANTS = Path(CONF_DIR) / "plant"
FRICTION = dict(
    friction_viscous=(0.3, 0.2),
    friction_coulomb=(0.4, 0.25),
    friction_stribeck=((0.8, 0.3), (0.5, 0.2)),
    friction_smoothing=0.05,
)


def friction_reference(qdot, f_v, f_c, f_s, v_s, v_c):
    """F(q̇) = F_v q̇ + (F_c + (F_s − F_c) exp(−(q̇/v_s)²)) tanh(q̇/v_c), per joint."""
    return f_v * qdot + (f_c + (f_s - f_c) * np.exp(-((qdot / v_s) ** 2))) * np.tanh(qdot / v_c)


def energy_two_link(q, qdot, m1=0.1, m2=0.1, I1=0.1, I2=5.0, l1=1.0, l2=0.85, g=9.81):
    """E = ½ q̇ᵀ M(q) q̇ + P(q) of the paper's arm with the textbook gravity (model §1)."""
    c2 = np.cos(q[:, 1])
    m11 = (m1 + m2) * l1**2 + m2 * l2**2 + 2 * m2 * l1 * l2 * c2 + I1
    m12 = m2 * l2**2 + m2 * l1 * l2 * c2
    m22 = m2 * l2**2 + I2
    v1, v2 = qdot[:, 0], qdot[:, 1]
    kinetic = 0.5 * (m11 * v1 * v1 + 2 * m12 * v1 * v2 + m22 * v2 * v2)
    potential = (m1 + m2) * g * l1 * np.sin(q[:, 0]) + m2 * g * l2 * np.sin(q[:, 0] + q[:, 1])
    return kinetic + potential


def unforced(plant, **friction):
    """A run whose applied torque is zero to the last bit that matters: the limited actuator
    clips every command to ±1e-300 N·m (≪ one ulp of the bias forces)."""
    return RunConfig(
        plant=dataclasses.replace(
            plant, disturbance_scale=0.0, q0=(0.6, -0.4), qdot0=(1.5, -2.0), **friction
        ),
        T=1.0,
        dt=1e-4,
    ).replace(**{"actuator.kind": "limited", "actuator.tau_max": 1e-300})


def simpson(y, h):
    """∫ y dt over equally spaced samples (an even number of intervals)."""
    return h / 3.0 * (y[0] + y[-1] + 4.0 * y[1:-1:2].sum() + 2.0 * y[2:-1:2].sum())


@pytest.mark.parametrize("plant", ["two_link", "two_link_dh"])
def test_energy_falls_by_the_friction_work(plant):
    arm = aofstsm.PlantConfig() if plant == "two_link" else load_arm(PLANTS / "two_link_dh.yaml")
    config = unforced(arm, **FRICTION)
    run = aofstsm.simulate(config)
    assert run.status == "ok"
    q, qdot = run.signal("q"), run.signal("qdot")
    assert np.abs(run.signal("tau")).max() <= 1e-300
    energy = energy_two_link(q, qdot)
    f = np.stack(
        [
            friction_reference(qdot[:, i], 0.3 if i == 0 else 0.2, *p)
            for i, p in enumerate(((0.4, 0.8, 0.3, 0.05), (0.25, 0.5, 0.2, 0.05)))
        ],
        axis=1,
    )
    power = (qdot * f).sum(axis=1)
    assert (power >= 0.0).all()
    # Energy decreases (it never rises by more than RK4's local error).
    assert (np.diff(energy) <= 1e-12).all()
    lost = energy[0] - energy[-1]
    assert lost > 0.1  # friction does real work over the run ...
    # ... and E(T) − E(0) = −∫ q̇ᵀ F dt to RK4's accuracy (Simpson's rule on the samples).
    n_steps = len(energy) - 1 if (len(energy) - 1) % 2 == 0 else len(energy) - 2
    work = simpson(power[: n_steps + 1], config.dt)
    assert energy[0] - energy[n_steps] == pytest.approx(work, rel=1e-7)


def test_without_friction_energy_is_conserved():
    run = aofstsm.simulate(unforced(aofstsm.PlantConfig()))
    energy = energy_two_link(run.signal("q"), run.signal("qdot"))
    assert np.ptp(energy) < 1e-9 * abs(energy).max()


def test_friction_off_is_the_default_kernel():
    config = RunConfig()
    m = members(config)
    assert not (m.friction or m.payload or m.pulse)
    text = codegen.source(m)
    for name in ("add_friction", "plant_offsets", "payload_time", "tau_pulsed", '"friction"'):
        assert name not in text
    zero = RunConfig(
        plant=dataclasses.replace(config.plant, friction_viscous=0.0, friction_coulomb=0.0)
    )
    assert members(zero) == m
    with_friction = dataclasses.replace(m, friction=True)
    assert "add_friction(p, qdot, qddot)" in codegen.source(with_friction)


def test_zero_friction_in_a_friction_kernel_adds_nothing():
    # The friction kernel on a row whose friction is zero gives the default kernel's bits.
    config = RunConfig(T=0.5)
    default = call_kernel(kernel_args([config]))
    kernel = dataclasses.replace(members(config), friction=True)
    extended = call_kernel(kernel_args([config], kernel))
    assert extended[1][0] == L.STATUS_OK
    for a, b in zip(default, extended, strict=True):
        np.testing.assert_array_equal(a, b)


def test_friction_slows_a_free_swing():
    base = unforced(aofstsm.PlantConfig())
    free = aofstsm.simulate(base)
    damped = aofstsm.simulate(base.replace(**{"plant.friction_viscous": 1.0}))
    e_free = energy_two_link(free.signal("q"), free.signal("qdot"))
    e_damped = energy_two_link(damped.signal("q"), damped.signal("qdot"))
    assert e_damped[-1] < e_free[-1] - 0.1


@pytest.mark.parametrize(
    ("field", "value", "text"),
    [
        ("plant.friction_viscous", -0.1, ">= 0.0"),
        ("plant.friction_coulomb", (0.1, -0.2), "plant.friction_coulomb[1]"),
        ("plant.friction_smoothing", -0.01, ">= 0.0"),
        ("plant.friction_stribeck", (0.5, 0.0), "> 0.0"),
        ("plant.friction_stribeck", (-0.5, 0.1), ">= 0.0"),
        ("plant.friction_stribeck", (0.5,), "[F_s, v_s]"),
        ("plant.friction_stribeck", ((0.5, 0.1), (0.5, -0.1)), "plant.friction_stribeck[1][1]"),
    ],
)
def test_bad_friction_is_refused_in_one_line(field, value, text):
    with pytest.raises(ConfigError) as err:
        aofstsm.validate(RunConfig().replace(**{field: value}))
    message = str(err.value)
    assert field in message and text in message
    assert "\n" not in message
