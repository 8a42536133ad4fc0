"""The baseline controllers (built-in members) against NumPy references of their laws, from the
recorded signals of a closed-loop run."""

import numpy as np
import pytest

import aofstsm
from aofstsm import RunConfig

TUNED = {"controller.N": (0.5, 5.0), "T": 2.0}


def _errors(r):
    qd, qd_dot, qd_ddot = aofstsm.desired_trajectory(r.t)
    e = r.signal("q") - qd
    edot = r.signal("qdot") - qd_dot
    return e, edot, qd_ddot


def test_sta_is_the_integer_order_super_twisting_law():
    c = RunConfig().replace(**{**TUNED, "controller.kind": "sta"})
    r = aofstsm.simulate(c)
    assert r.status == "ok"
    e, edot, qd_ddot = _errors(r)
    lam, k1, k2, N = 60.0, 20.0, 10.0, np.array([0.5, 5.0])
    s = edot + lam * e
    np.testing.assert_allclose(r.signal("s"), s, rtol=1e-9, atol=1e-9)
    # η_k = −h k2 Σ_{j<k} sign(s_j); the recorded eta is η after the sample's update.
    eta = np.vstack([np.zeros((1, 2)), np.cumsum(-c.dt * k2 * np.sign(s), axis=0)[:-1]])
    np.testing.assert_allclose(r.signal("eta"), eta - c.dt * k2 * np.sign(s), atol=1e-12)
    tau = N * (qd_ddot - lam * edot - k1 * np.sign(s) * np.sqrt(np.abs(s)) + eta)
    np.testing.assert_allclose(r.signal("tau"), tau, rtol=1e-9, atol=1e-8)
    assert r.metric("rmse_after", joint=1) < 1e-2


def test_boundary_layer_smc_saturates_inside_the_layer():
    phi = 0.02
    c = RunConfig().replace(
        **{**TUNED, "controller.kind": "boundary_layer", "controller.params": {"phi": phi}}
    )
    r = aofstsm.simulate(c)
    assert r.status == "ok"
    e, edot, qd_ddot = _errors(r)
    lam, k1, N = 60.0, 20.0, np.array([0.5, 5.0])
    s = edot + lam * e
    tau = N * (qd_ddot - lam * edot - k1 * np.clip(s / phi, -1.0, 1.0))
    np.testing.assert_allclose(r.signal("tau"), tau, rtol=1e-9, atol=1e-8)
    # Inside the layer after the transient: |s| < φ (no switching, hence no chattering).
    assert np.abs(r.signal("s")[r.t >= 1.0]).max() < phi


def test_baselines_reject_their_bad_parameters():
    with pytest.raises(aofstsm.ConfigError, match=r"controller.params.phi = 0.0"):
        aofstsm.validate(
            RunConfig().replace(
                **{"controller.kind": "boundary_layer", "controller.params": {"phi": 0.0}}
            )
        )


# --------------------------------------------------------------------------------------------
# Computed-torque PD (model-based: MODEL = True, the loop forms τ = M(q̂) v + C q̂̇ + G + d)
# --------------------------------------------------------------------------------------------

KP, KD = np.array([400.0, 100.0]), np.array([40.0, 30.0])  # joint 1 critical, 2 overdamped


def _computed_torque(**changes):
    gains = {"kp": KP.tolist(), "kd": KD.tolist()}
    return RunConfig().replace(
        **{"controller.kind": "computed_torque", "controller.params": gains, **changes}
    )


def _disturbance(plant, q, qdot):
    """The paper's d (aofstsm/plants/two_link.py), scaled: part of the plant's model terms."""
    return plant.disturbance_scale * np.array(
        [0.5 * qdot[0] + np.sin(3.0 * q[0]), 1.3 * qdot[1] - np.sin(2.0 * q[1])]
    )


def _bias(plant, q, qdot):
    return (
        aofstsm.coriolis_times_qdot(q, qdot, plant)
        + aofstsm.gravity(q, plant)
        + _disturbance(plant, q, qdot)
    )


def _ct_torque(plant, q, qdot, t):
    qd, qd_dot, qd_ddot = (a[0] for a in aofstsm.desired_trajectory(np.array([t])))
    v = qd_ddot - KD * (qdot - qd_dot) - KP * (q - qd)
    return aofstsm.mass_matrix(q, plant) @ v + _bias(plant, q, qdot)


def _numpy_closed_loop(c):
    """The slow reference: SF, no noise, the torque held over each step, classic RK4."""
    plant, h = c.plant, c.dt
    q, qdot = np.array(plant.q0, float), np.zeros(2) + plant.qdot0
    n_steps = round(c.T / h)
    qs, taus = np.empty((n_steps, 2)), np.empty((n_steps, 2))

    def f(q, qdot, tau):
        return qdot, np.linalg.solve(aofstsm.mass_matrix(q, plant), tau - _bias(plant, q, qdot))

    for k in range(n_steps):
        tau = _ct_torque(plant, q, qdot, k * h)
        qs[k], taus[k] = q, tau
        k1 = f(q, qdot, tau)
        k2 = f(q + 0.5 * h * k1[0], qdot + 0.5 * h * k1[1], tau)
        k3 = f(q + 0.5 * h * k2[0], qdot + 0.5 * h * k2[1], tau)
        k4 = f(q + h * k3[0], qdot + h * k3[1], tau)
        q = q + h / 6.0 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0])
        qdot = qdot + h / 6.0 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1])
    return qs, taus


def test_computed_torque_matches_a_numpy_closed_loop():
    c = _computed_torque(T=0.3)
    r = aofstsm.simulate(c)
    assert r.status == "ok"
    # The law, sample by sample, from the recorded state (SF: q̂ = q, q̂̇ = q̇).
    q, qdot = r.signal("q"), r.signal("qdot")
    law = np.array([_ct_torque(c.plant, q[k], qdot[k], t) for k, t in enumerate(r.t)])
    np.testing.assert_allclose(r.signal("tau"), law, rtol=1e-10, atol=1e-9)
    e, edot, _ = _errors(r)
    np.testing.assert_allclose(r.signal("s"), edot + KP / KD * e, rtol=1e-10, atol=1e-12)
    # The whole closed loop against the NumPy one.
    ref_q, ref_tau = _numpy_closed_loop(c)
    np.testing.assert_allclose(q, ref_q, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(r.signal("tau"), ref_tau, rtol=1e-9, atol=1e-8)


def _pd_closed_form(t, kp, kd, e0, edot0):
    """e(t) of e'' + kd e' + kp e = 0 from e(0), e'(0)."""
    if kd * kd == 4.0 * kp:
        w = kd / 2.0
        return (e0 + (edot0 + w * e0) * t) * np.exp(-w * t)
    r1, r2 = np.roots([1.0, kd, kp]).astype(complex)
    c2 = (edot0 - r1 * e0) / (r2 - r1)
    return ((e0 - c2) * np.exp(r1 * t) + c2 * np.exp(r2 * t)).real


def test_computed_torque_with_a_perfect_model_decays_like_the_pd():
    deviation = {}
    for dt in (1e-3, 5e-4):
        r = aofstsm.simulate(_computed_torque(T=1.0, dt=dt))
        assert r.status == "ok"
        e, edot, _ = _errors(r)
        assert np.allclose(np.abs(e[0]), [0.1, 0.3]) and np.abs(edot[0]).min() > 0.2
        closed = np.column_stack(
            [_pd_closed_form(r.t, KP[j], KD[j], e[0, j], edot[0, j]) for j in range(2)]
        )
        deviation[dt] = np.abs(e - closed).max(axis=0) / np.abs(e[0])
    # Within 0.5 % of the initial error, and first order in h (the zero-order hold of τ).
    assert (deviation[1e-3] < 5e-3).all()
    np.testing.assert_allclose(deviation[1e-3] / deviation[5e-4], 2.0, rtol=0.1)


def test_computed_torque_in_a_kernel_with_model_free_members():
    # One kernel holds both: the model terms run for the MODEL member only.
    configs = [
        _computed_torque(T=0.3),
        RunConfig().replace(**{**TUNED, "T": 0.3, "controller.kind": "sta"}),
    ]
    batch = aofstsm.simulate_batch(configs)
    for config, together in zip(configs, batch, strict=True):
        alone = aofstsm.simulate(config)
        np.testing.assert_array_equal(together.timeseries, alone.timeseries)


def test_computed_torque_is_in_the_baselines_study_and_checks_its_gains():
    with pytest.raises(aofstsm.ConfigError, match=r"controller.params.kd = -1.0"):
        aofstsm.validate(_computed_torque(**{"controller.params": {"kd": -1.0}}))
    from aofstsm.study import expand_study

    labels = [r.label for r in expand_study("baselines", ["T=1.2"])]
    assert labels == ["AOFSTSM", "STA", "boundary-layer SMC", "computed-torque PD", "FONFTSM"]
