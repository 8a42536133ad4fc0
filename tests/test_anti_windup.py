"""The super-twisting anti-windup (docs/model.md §6): η is held while the actuator falls short of
the command in the direction η's step pushes the torque, and integrates as in the paper
otherwise.

The rule is replayed here from the run's recorded signals: at sample k, η's step −h k2 sign(s_k)
is taken unless (τc_{k−1} − τ_{k−1}) sign(s_k) < 0 (τc commanded, τ applied).
"""

import numpy as np
import pytest

import aofstsm
from aofstsm import ConfigError, RunConfig

KINDS = ["aofstsm", "ofstsm", "sta"]


def saturated(kind, anti_windup, tau_max=3.0):
    return RunConfig(T=2.0).replace(
        **{
            "controller.kind": kind,
            "controller.anti_windup": anti_windup,
            "actuator.kind": "limited",
            "actuator.tau_max": tau_max,
        }
    )


@pytest.mark.parametrize("kind", KINDS)
def test_eta_is_held_exactly_while_saturated_in_its_steps_direction(kind):
    config = saturated(kind, True)
    run = aofstsm.simulate(config)
    assert run.status == "ok"
    eta, s = run.signal("eta"), run.signal("s")
    tau, tau_cmd = run.signal("tau"), run.signal("tau_cmd")
    h, k2 = config.dt, config.controller.k2
    sign_s = np.sign(s[1:])
    step = -h * k2 * sign_s
    held = (tau_cmd[:-1] - tau[:-1]) * sign_s < 0.0
    # The recorded η is the state after sample k's update: η_k = η_{k−1} + (0 or the step).
    expected = eta[:-1] + np.where(held, 0.0, step)
    np.testing.assert_array_equal(eta[1:], expected)
    # The run did saturate against η's step, and did not all the time.
    assert 0.05 < held.mean() < 0.95
    assert (np.abs(tau) <= 3.0).all()


@pytest.mark.parametrize("kind", KINDS)
def test_without_anti_windup_eta_integrates_through_the_saturation(kind):
    config = saturated(kind, False)
    run = aofstsm.simulate(config)
    eta, s = run.signal("eta"), run.signal("s")
    step = -config.dt * config.controller.k2 * np.sign(s[1:])
    np.testing.assert_array_equal(eta[1:], eta[:-1] + step)


@pytest.mark.parametrize("kind", KINDS)
def test_anti_windup_bounds_the_wound_up_integral(kind):
    off = aofstsm.simulate(saturated(kind, False))
    on = aofstsm.simulate(saturated(kind, True))
    # Windup: without the rule η grows while the torque cannot follow it.
    assert np.abs(on.signal("eta")).max() < 0.5 * np.abs(off.signal("eta")).max()


@pytest.mark.parametrize("kind", KINDS)
def test_with_an_ideal_actuator_anti_windup_changes_nothing(kind):
    base = RunConfig(T=1.0).replace(**{"controller.kind": kind})
    off = aofstsm.simulate(base)
    on = aofstsm.simulate(base.replace(**{"controller.anti_windup": True}))
    np.testing.assert_array_equal(on.timeseries, off.timeseries)
    np.testing.assert_array_equal(on.metrics, off.metrics)


@pytest.mark.parametrize(
    ("changes", "text"),
    [
        ({"controller.anti_windup": "yes"}, "true or false"),
        ({"controller.anti_windup": 1}, "true or false"),
        (
            {"controller.kind": "boundary_layer", "controller.anti_windup": True},
            "no super-twisting integral",
        ),
    ],
)
def test_bad_anti_windup_is_refused_in_one_line(changes, text):
    with pytest.raises(ConfigError) as err:
        aofstsm.validate(RunConfig().replace(**changes))
    message = str(err.value)
    assert "controller.anti_windup" in message and text in message and "\n" not in message
