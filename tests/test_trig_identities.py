"""The plant, the paper's trajectory and sig derive their angle functions by identities (one
sine and cosine per angle, docs/model.md §1). Each must agree with the formula as printed,
written out here with ``math``, to a few ulp (absolute, in units of the term's own scale), on
many random points; and sig, the super-twisting law and the differentiator with the arithmetic
they replace, bit for bit."""

import math
from fractions import Fraction

import numpy as np
import pytest

from aofstsm import PlantConfig
from aofstsm.controllers import aofstsm as aofstsm_controller
from aofstsm.engine.run import plant_row
from aofstsm.maths import sig
from aofstsm.observers import red
from aofstsm.plants import two_link
from aofstsm.trajectories import paper

#: A few ulp of 1. The identities are seen within 7.8e-16 (sin 3q1) of the exactly-argued
#: values below, and the printed formulas for |q| ≤ π within 8.9e-16 of those.
ULPS = 2e-15
RNG_POINTS = 2000


def _residual(exact, rounded):
    """The rounding error of an argument: exact − rounded, to double precision."""
    return float(exact - Fraction(rounded))


def cos_of_sum(a, b, exact_argument):
    """cos(a + b); with ``exact_argument`` to first order in the rounding of a + b."""
    x = a + b
    if not exact_argument:
        return math.cos(x)
    return math.cos(x) - math.sin(x) * _residual(Fraction(a) + Fraction(b), x)


def sin_of_multiple(k, a, exact_argument):
    """sin(k a); with ``exact_argument`` to first order in the rounding of k a."""
    x = k * a
    if not exact_argument:
        return math.sin(x)
    return math.sin(x) + math.cos(x) * _residual(Fraction(k) * Fraction(a), x)


def printed_terms(plant, q, qdot, exact_argument=False):
    """M(q), C q̇, G and d as printed (docs/model.md §1), every angle by its own call.

    As written, ``cos(q1 + q2)`` and ``sin 3q1`` are taken of a rounded argument: off by up to
    ulp(3 |q1|) / 2 ≈ 1.4e-14 for |q1| near 50, where the identities stay within a few ulp of 1.
    ``exact_argument`` corrects that rounding, the reference for large angles.
    """
    m1, m2, I1, I2, l1, l2, g = plant.m1, plant.m2, plant.I1, plant.I2, plant.l1, plant.l2, plant.g
    c2 = math.cos(q[1])
    m12 = m2 * l2**2 + m2 * l1 * l2 * c2
    M = np.array(
        [[(m1 + m2) * l1**2 + m2 * l2**2 + 2 * m2 * l1 * l2 * c2 + I1, m12], [m12, m2 * l2**2 + I2]]
    )
    h = m2 * l1 * l2 * math.sin(q[1])
    coriolis = np.array([-h * (2 * qdot[0] * qdot[1] + qdot[1] ** 2), h * qdot[0] ** 2])
    c12 = cos_of_sum(q[0], q[1], exact_argument)
    first = math.cos(q[1]) if plant.gravity == "as_printed" else math.cos(q[0])
    G = np.array([(m1 + m2) * g * l1 * first + m2 * g * l2 * c12, m2 * g * l2 * c12])
    sin3q1 = sin_of_multiple(3.0, q[0], exact_argument)
    sin2q2 = sin_of_multiple(2.0, q[1], exact_argument)
    d = plant.disturbance_scale * np.array([0.5 * qdot[0] + sin3q1, 1.3 * qdot[1] - sin2q2])
    return M, coriolis, G, d


def random_states(seed, q_range):
    rng = np.random.default_rng(seed)
    q = rng.uniform(-q_range, q_range, (RNG_POINTS, 2))
    qdot = rng.uniform(-10.0, 10.0, (RNG_POINTS, 2))
    return q, qdot


@pytest.mark.parametrize("gravity_form", ["textbook", "as_printed"])
@pytest.mark.parametrize(
    ("q_range", "exact_argument"), [(math.pi, False), (math.pi, True), (50.0, True)]
)
def test_plant_terms_equal_the_printed_formulas(gravity_form, q_range, exact_argument):
    plant = PlantConfig(gravity=gravity_form)
    p = plant_row(plant)
    M, bias, work = np.empty((2, 2)), np.empty(2), np.empty(two_link.work_length(2))
    G, d = np.empty(2), np.empty(2)
    coefficient = (plant.m1 + plant.m2) * plant.g * plant.l1 + plant.m2 * plant.g * plant.l2
    worst = 0.0
    for q, qdot in zip(*random_states(1, q_range), strict=True):
        M_ref, c_ref, G_ref, d_ref = printed_terms(plant, q, qdot, exact_argument)
        two_link.terms(p, q, qdot, M, bias, work)
        np.testing.assert_allclose(M, M_ref, rtol=0, atol=ULPS * np.abs(M_ref).max())
        # Every bias term is a coefficient times a sine or cosine (≤ 1), plus the q̇ parts.
        scale = coefficient + np.abs(c_ref).max() + 1.3 * np.abs(qdot).max() + 1.0
        np.testing.assert_allclose(bias, c_ref + G_ref + d_ref, rtol=0, atol=ULPS * scale)
        two_link.gravity(p, q, G)
        np.testing.assert_allclose(G, G_ref, rtol=0, atol=ULPS * coefficient)
        two_link.disturbance(p, q, qdot, d)
        np.testing.assert_allclose(d, d_ref, rtol=0, atol=ULPS * (1.0 + np.abs(qdot).max()))
        worst = max(worst, np.abs(G - G_ref).max() / coefficient)
    assert worst > 0.0  # the identities are in use (not bit-identical to the direct calls)


def test_single_terms_agree_with_the_fused_call_bit_for_bit():
    # mass_matrix, coriolis_times_qdot, gravity and bias_forces (the public plant API and the
    # serial-arm checks) give exactly what the kernel's terms give.
    p = plant_row(PlantConfig())
    M, M1, bias, b1 = np.empty((2, 2)), np.empty((2, 2)), np.empty(2), np.empty(2)
    c, g, d, work = np.empty(2), np.empty(2), np.empty(2), np.empty(2)
    for q, qdot in zip(*random_states(2, math.pi), strict=True):
        two_link.terms(p, q, qdot, M, bias, work)
        two_link.mass_matrix(p, q, M1)
        two_link.bias_forces(p, q, qdot, b1, work)
        two_link.coriolis_times_qdot(p, q, qdot, c)
        two_link.gravity(p, q, g)
        two_link.disturbance(p, q, qdot, d)
        assert np.array_equal(M, M1) and np.array_equal(bias, b1)
        assert np.array_equal(bias, (c + g) + d)


def test_potential_energy_equals_the_printed_formula():
    plant = PlantConfig()
    p = plant_row(plant)
    m1, m2, l1, l2, g = plant.m1, plant.m2, plant.l1, plant.l2, plant.g
    scale = (m1 + m2) * g * l1 + m2 * g * l2
    for q, _ in zip(*random_states(3, 50.0), strict=True):
        # Exactly argued, as in printed_terms: the rounding of q1 + q2 is 7e-15 near |q| = 100.
        x = q[0] + q[1]
        s12 = math.sin(x) + math.cos(x) * _residual(Fraction(q[0]) + Fraction(q[1]), x)
        ref = (m1 + m2) * g * l1 * math.sin(q[0]) + m2 * g * l2 * s12
        assert abs(two_link.potential_energy(p, q) - ref) <= ULPS * scale


def direct_desired(t):
    s3, c3, s6, c6 = math.sin(3 * t), math.cos(3 * t), math.sin(6 * t), math.cos(6 * t)
    return (
        np.array([0.5 * s3 + 0.05 * s6, -0.2 * c3 - 0.04 * s6 - 0.2 * c6 + 0.4]),
        np.array([1.5 * c3 + 0.3 * c6, 0.6 * s3 - 0.24 * c6 + 1.2 * s6]),
        np.array([-4.5 * s3 - 1.8 * s6, 1.8 * c3 + 1.44 * s6 + 7.2 * c6]),
    )


@pytest.mark.parametrize("t_max", [10.0, 1e5])
def test_paper_trajectory_equals_the_printed_formula(t_max):
    rng = np.random.default_rng(4)
    # The kernel's own sample times k h, and random times up to t_max.
    times = np.concatenate([np.arange(0, 10_000) * 1e-3, rng.uniform(0.0, t_max, RNG_POINTS)])
    qd, qd_dot, qd_ddot = np.empty(2), np.empty(2), np.empty(2)
    params = paper.pack(None, 2)
    for t in times:
        ref = direct_desired(float(t))
        paper.desired(float(t), params, qd, qd_dot, qd_ddot)
        # Scales: the sums of the absolute coefficients of each line (0.55, 1.8, 6.3, ...).
        np.testing.assert_allclose(qd, ref[0], rtol=0, atol=ULPS * 1.0)
        np.testing.assert_allclose(qd_dot, ref[1], rtol=0, atol=ULPS * 2.0)
        np.testing.assert_allclose(qd_ddot, ref[2], rtol=0, atol=ULPS * 10.0)


def test_sig_special_exponents_and_the_general_pow():
    rng = np.random.default_rng(5)
    xs = np.concatenate([rng.normal(0.0, 1.0, RNG_POINTS), 10.0 ** rng.uniform(-300, 300, 200)])
    xs = np.concatenate([xs, -xs])
    for x in xs:
        x = float(x)
        # p = 1: exactly x; a general p: the same pow call as before.
        assert sig(x, 1.0) == x
        assert sig(x, 0.8) == math.copysign(abs(x) ** 0.8, x)
        assert sig(x, 2.0 / 3.0) == math.copysign(abs(x) ** (2.0 / 3.0), x)
        # p = 1/2: sqrt, correctly rounded; pow is within an ulp of it.
        half = sig(x, 0.5)
        assert half == math.copysign(math.sqrt(abs(x)), x)
        assert abs(half - math.copysign(abs(x) ** 0.5, x)) <= 2.3e-16 * abs(half)
    for p in (1.0, 0.5, 0.8):
        assert sig(0.0, p) == 0.0 and sig(-0.0, p) == 0.0
        assert math.isnan(sig(math.nan, p))
        assert sig(math.inf, p) == math.inf and sig(-math.inf, p) == -math.inf


def test_super_twisting_shares_one_square_root():
    # The torque and eq. 34's update from one sqrt|s| equal the law written with sig(s)^{1/2}
    # and its own sqrt (docs/model.md §6), bit for bit.
    # The last entry is the anti-windup switch (off: η integrates every sample).
    p = np.array([0.1, 60.0, 20.0, 10.0, 0.1, 2.0, 2.0, 2.0, 0.8, 2.0, 0.01, 0.0])
    rng = np.random.default_rng(6)
    for _ in range(RNG_POINTS):
        e, edot, q_hat, qdot_hat, qd_ddot, d_int, d_der = rng.normal(0.0, 1.0, 7)
        eta0 = rng.normal()
        state = np.array([eta0, 2.0, 1.5, 1.0, 0.0])  # η, ς̂ (3), the last command
        tau_prev = rng.normal()
        tau, s = aofstsm_controller.super_twisting(
            p, state, e, edot, q_hat, qdot_hat, qd_ddot, d_int, d_der, tau_prev, 1e-3, True
        )
        s_ref = edot + p[0] * d_int + p[1] * e
        xi = np.array([1.0, abs(q_hat), qdot_hat * qdot_hat])
        sigma = np.array([2.0, 1.5, 1.0])
        u = qd_ddot - p[0] * d_der - p[1] * edot + (sigma[0] + xi[1] * sigma[1] + xi[2] * sigma[2])
        u = u - p[2] * sig(s_ref, 0.5) + eta0
        assert s == s_ref and tau == p[4] * u
        if abs(s_ref) > p[9]:
            sign_s = math.copysign(1.0, s_ref)
            drive = 0.5 * ((4 * p[3] + p[2] ** 2) * sign_s - p[2] * eta0 / math.sqrt(abs(s_ref)))
            assert state[1] == 2.0 - 1e-3 * p[10] * drive
            assert state[2] == 1.5 - 1e-3 * p[10] * xi[1] * drive


def test_differentiator_step_equals_the_written_out_law():
    # The differentiator's sig is the shared one (docs/model.md §4): same arithmetic as before.
    rng = np.random.default_rng(7)
    c0, c1, c2 = red.red_gains(1000.0, 1.1, 1.5, 2.0)
    for kind in (red.EULER, red.TAYLOR):
        for _ in range(RNG_POINTS // 4):
            z = rng.normal(0.0, 1.0, 3)
            y, h = rng.normal(), 1e-3
            z0, z1, z2 = z
            v0 = -c0 * math.copysign(abs(z0 - y) ** (2 / 3), z0 - y) + z1
            v1 = -c1 * math.copysign(math.sqrt(abs(z1 - v0)), z1 - v0) + z2
            v2 = -c2 * np.sign(z2 - v1)
            ref = [
                z0 + h * v0 + (0.5 * h * h * z2 if kind == red.TAYLOR else 0.0),
                z1 + h * v1,
                z2 + h * v2,
            ]
            red.red_step(kind, z, y, c0, c1, c2, h)
            np.testing.assert_array_equal(z, ref)
