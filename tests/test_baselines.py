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
