"""Behaviours the rest of the suite did not pin (breaking each left it green), each checked
through the public API (``aofstsm.simulate`` and its time-series signals) against an
independent computation: FONFTSM's torque uses its time-delay estimate; the divergence bound
stops a run whose state stays finite; the noise stream is SplitMix64 + Box–Muller per seed; the
adaptive law's step is eq. 34 with the pre-update η."""

import math

import numpy as np

import aofstsm
from aofstsm import RunConfig

H = 1e-3
MASK = (1 << 64) - 1


def splitmix64(state):
    """Plain-Python SplitMix64 (Steele, Lea & Flood 2014): (new state, output)."""
    state = (state + 0x9E3779B97F4A7C15) & MASK
    z = state
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK
    return state, z ^ (z >> 31)


def normals(seed, count):
    """The first ``count`` N(0, 1) draws of a run seed: state = SplitMix64 output of the seed,
    then Box–Muller on two 53-bit uniforms per draw (docs/model.md §3)."""
    _, state = splitmix64(seed)
    out = []
    for _ in range(count):
        state, a = splitmix64(state)
        state, b = splitmix64(state)
        u1 = ((a >> 11) + 0.5) * 2.0**-53
        u2 = (b >> 11) * 2.0**-53
        out.append(math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2))
    return np.array(out)


def test_reference_splitmix64_matches_the_published_vector():
    # SplitMix64 from state 0: first output 0xE220A8397B1DCDAF (the reference implementation).
    assert splitmix64(0)[1] == 0xE220A8397B1DCDAF


def test_noise_stream_is_splitmix64_box_muller_per_seed(compiled):
    power, ts = 4e-8, 1e-3
    sigma = math.sqrt(power / ts)
    for seed in (0, 7, 2**40 + 3):
        c = RunConfig(T=0.05, seed=seed).replace(
            **{"noise.power": power, "noise.sample_time": ts, "metrics.transient": 0.01}
        )
        r = aofstsm.simulate(c)
        # State feedback measures y = q + noise: q_hat − q is the draw, joint by joint per step.
        drawn = r.signal("q_hat") - r.signal("q")
        np.testing.assert_allclose(drawn[:8], sigma * normals(seed, 16).reshape(8, 2), atol=1e-15)


def test_noise_is_held_over_its_sample_time(compiled):
    c = RunConfig(T=0.05, seed=3).replace(
        **{"noise.power": 4e-8, "noise.sample_time": 4e-3, "metrics.transient": 0.01}
    )
    drawn = aofstsm.simulate(c)
    d = drawn.signal("q_hat") - drawn.signal("q")
    ref = math.sqrt(4e-8 / 4e-3) * normals(3, 4).reshape(2, 2)
    np.testing.assert_allclose(d[0:4], np.repeat(ref[:1], 4, axis=0), atol=1e-15)
    np.testing.assert_allclose(d[4:8], np.repeat(ref[1:2], 4, axis=0), atol=1e-15)


def test_divergence_bound_stops_a_run_whose_state_stays_finite(compiled):
    base = RunConfig(T=1.0).replace(**{"metrics.transient": 0.5})
    free = aofstsm.simulate(base)
    assert free.status == "ok"
    q = np.abs(free.signal("q")).max(axis=1)
    bound = 0.5 * (q.max() + q.min())  # crossed inside the run, far from any overflow
    first = int(np.argmax(q > bound))
    assert 0 < first < len(q) - 1
    stopped = aofstsm.simulate(base.replace(**{"metrics.divergence_bound": bound}))
    assert stopped.status == "diverged"
    assert stopped.t_stop == free.t[first] or abs(stopped.t_stop - free.t[first]) <= H + 1e-12
    kept = stopped.t < stopped.t_stop
    assert kept.sum() >= first - 1
    # Up to the stop it is the free run, and its state was finite all along.
    assert np.all(np.isfinite(stopped.signal("q")[kept]))
    np.testing.assert_array_equal(stopped.signal("q")[kept], free.signal("q")[kept])


def test_fonftsm_torque_is_its_time_delay_estimate_plus_N_u(compiled):
    # q_d ≡ 0 (min_jerk from 0 to 0), negligible surface gains, K̂2 frozen (μ = 0): then
    # u = −K1 s − K̂2 sig(s)^ρ from recorded signals alone, and τ must be tde + N u.
    c = RunConfig(T=0.3).replace(
        **{
            "controller.kind": "fonftsm",
            "controller.k1_bar": 1e-12,
            "controller.k2_bar": 1e-12,
            "controller.mu": 0.0,
            "trajectory.kind": "min_jerk",
            "trajectory.start": 0.0,
            "trajectory.goal": 0.0,
            "metrics.transient": 0.1,
        }
    )
    r = aofstsm.simulate(c)
    assert r.status == "ok"
    s, tau, tde, k2_hat = (r.signal(n) for n in ("s", "tau", "tde", "k2_hat"))
    N, K1, rho = 0.1, c.controller.k1, c.controller.rho
    u = -K1 * s - k2_hat * np.sign(s) * np.abs(s) ** rho
    np.testing.assert_allclose(tau, tde + N * u, rtol=0, atol=1e-9)
    assert np.abs(tde).max() > 1.0  # the estimate is large: leaving it out cannot pass


def test_adaptive_law_step_is_eq34_with_the_pre_update_eta(compiled):
    # ζ = 0: ς̂ adapts every step. Records are after each step's update, so η at k − 1 is the
    # η that step k's law uses (eq. 34 with ξ = [sig(s)^1/2, η]; η is updated in the same step).
    c = RunConfig(T=0.1).replace(
        **{"controller.zeta": 0.0, "controller.gamma": 0.5, "metrics.transient": 0.05}
    )
    r = aofstsm.simulate(c)
    s, eta, q_hat, qdot_hat = (r.signal(n) for n in ("s", "eta", "q_hat", "qdot_hat"))
    sigma = np.stack([r.signal(f"sigma_hat_{i}") for i in range(3)], axis=-1)
    k1, k2, gamma = c.controller.k1, c.controller.k2, c.controller.gamma
    xi = np.stack([np.ones_like(q_hat), np.abs(q_hat), qdot_hat**2], axis=-1)

    def predicted(eta_used):
        k = np.arange(1, len(s))
        drive = 0.5 * ((4 * k2 + k1 * k1) * np.sign(s[k]) - k1 * eta_used / np.sqrt(np.abs(s[k])))
        return sigma[k - 1] - H * gamma * xi[k] * drive[..., None]

    np.testing.assert_allclose(sigma[1:], predicted(eta[:-1]), rtol=1e-13, atol=1e-13)
    # With the post-update η the law would differ measurably (the test tells them apart).
    assert np.abs(sigma[1:] - predicted(eta[1:])).max() > 1e-5
    # Step 0 from ς̂(0) = 2 and η(0) = 0.
    drive0 = 0.5 * (4 * k2 + k1 * k1) * np.sign(s[0])
    np.testing.assert_allclose(sigma[0], 2.0 - H * gamma * xi[0] * drive0[:, None], rtol=1e-13)
