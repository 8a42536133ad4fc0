"""The external torque pulse (docs/model.md §14): the plant sees τ + pulse exactly in its window.

Each step of the engine's run is replayed from its own start state by an RK4 step of the paper's
arm written here in NumPy (model §1 and §2), with the recorded applied torque plus the pulse on
the steps whose start time t_k lies in [pulse_start, pulse_start + pulse_duration).
"""

import dataclasses

import numpy as np
import pytest

import aofstsm
from aofstsm import ConfigError, RunConfig

M1, M2, I1, I2, L1, L2, G = 0.1, 0.1, 0.1, 5.0, 1.0, 0.85, 9.81


def qddot_reference(q, qdot, tau):
    """q̈ = M⁻¹ (τ − C q̇ − G − d) of the paper's arm, textbook gravity, the paper's d."""
    c2, s2 = np.cos(q[1]), np.sin(q[1])
    m11 = (M1 + M2) * L1**2 + M2 * L2**2 + 2 * M2 * L1 * L2 * c2 + I1
    m12 = M2 * L2**2 + M2 * L1 * L2 * c2
    m22 = M2 * L2**2 + I2
    h = M2 * L1 * L2 * s2
    coriolis = np.array([-h * (2 * qdot[0] * qdot[1] + qdot[1] ** 2), h * qdot[0] ** 2])
    c12 = np.cos(q[0] + q[1])
    gravity = np.array([(M1 + M2) * G * L1 * np.cos(q[0]) + M2 * G * L2 * c12, M2 * G * L2 * c12])
    d = np.array([0.5 * qdot[0] + np.sin(3 * q[0]), 1.3 * qdot[1] - np.sin(2 * q[1])])
    return np.linalg.solve([[m11, m12], [m12, m22]], tau - coriolis - gravity - d)


def rk4_reference(q, qdot, tau, h):
    k1q, k1v = qdot, qddot_reference(q, qdot, tau)
    k2q, k2v = qdot + h / 2 * k1v, qddot_reference(q + h / 2 * k1q, qdot + h / 2 * k1v, tau)
    k3q, k3v = qdot + h / 2 * k2v, qddot_reference(q + h / 2 * k2q, qdot + h / 2 * k2v, tau)
    k4q, k4v = qdot + h * k3v, qddot_reference(q + h * k3q, qdot + h * k3v, tau)
    return (
        q + h / 6 * (k1q + 2 * k2q + 2 * k3q + k4q),
        qdot + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v),
    )


AMPLITUDE = np.array([3.0, -2.0])


def pulsed(config, start=0.2, duration=0.05):
    return config.replace(
        plant=dataclasses.replace(
            config.plant,
            pulse_amplitude=tuple(AMPLITUDE),
            pulse_start=start,
            pulse_duration=duration,
        )
    )


def test_the_plant_sees_tau_plus_the_pulse_exactly_in_its_window():
    config = pulsed(RunConfig(T=0.4))
    run = aofstsm.simulate(config)
    assert run.status == "ok"
    h = config.dt
    q, qdot, tau = run.signal("q"), run.signal("qdot"), run.signal("tau")
    start, end = 0.2, 0.2 + 0.05
    inside = 0
    for k in range(config.n_steps - 1):
        t = k * h
        window = start <= t < end
        inside += window
        applied = tau[k] + (AMPLITUDE if window else 0.0)
        q_next, v_next = rk4_reference(q[k], qdot[k], applied, h)
        np.testing.assert_allclose(q[k + 1], q_next, rtol=0, atol=1e-13)
        np.testing.assert_allclose(qdot[k + 1], v_next, rtol=0, atol=1e-11)
        if window:
            # Without the pulse the step would have gone elsewhere: the test can fail.
            v_plain = rk4_reference(q[k], qdot[k], tau[k], h)[1]
            assert np.abs(v_plain - qdot[k + 1]).min() > 1e-6
    assert inside == round(0.05 / h)


def test_the_pulse_is_not_in_the_recorded_torque_and_moves_the_arm():
    base = RunConfig(T=0.4)
    plain = aofstsm.simulate(base)
    kicked = aofstsm.simulate(pulsed(base))
    t = np.arange(base.n_steps) * base.dt
    before = t <= 0.2
    np.testing.assert_array_equal(kicked.signal("q")[before], plain.signal("q")[before])
    # After the window the arm has been pushed off the plain run's path.
    assert np.abs(kicked.signal("q")[t > 0.26] - plain.signal("q")[t > 0.26]).max() > 1e-5


def test_a_zero_length_pulse_is_the_default_kernel():
    config = pulsed(RunConfig(T=0.2), duration=0.0)
    assert not aofstsm.engine.run.members(config).pulse
    np.testing.assert_array_equal(
        aofstsm.simulate(config).timeseries, aofstsm.simulate(RunConfig(T=0.2)).timeseries
    )


@pytest.mark.parametrize(
    ("field", "value", "text"),
    [
        ("plant.pulse_start", -0.1, "0.0 <= value <= 10.0"),
        ("plant.pulse_start", 10.5, "0.0 <= value <= 10.0"),
        ("plant.pulse_duration", -1.0, ">= 0.0"),
        ("plant.pulse_amplitude", (1.0, 2.0, 3.0), "list of 2 numbers"),
    ],
)
def test_bad_pulse_is_refused_in_one_line(field, value, text):
    with pytest.raises(ConfigError) as err:
        aofstsm.validate(RunConfig().replace(**{field: value}))
    message = str(err.value)
    assert field in message and text in message
    assert "\n" not in message
