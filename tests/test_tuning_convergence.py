"""Convergence evidence of the tuned comparison (aofstsm/tuning/convergence.py) against closed
forms, hand-built trial lists and an independent NumPy inverse dynamics."""

import math

import numpy as np
import pytest

from aofstsm import RunConfig
from aofstsm.tuning import convergence as cv


def test_best_so_far_of_a_hand_built_trial_list():
    values = [5.0, 7.0, math.nan, 3.0, 4.0, math.inf, 1.0, 2.0]
    got = cv.best_so_far(values)
    assert got.tolist() == [5.0, 5.0, 5.0, 3.0, 3.0, 3.0, 1.0, 1.0]
    up = cv.best_so_far([1.0, 0.5, 2.0, 1.5], direction="maximize")
    assert up.tolist() == [1.0, 1.0, 2.0, 2.0]
    lead = cv.best_so_far([math.nan, 2.0])
    assert math.isnan(lead[0]) and lead[1] == 2.0
    with pytest.raises(ValueError, match="direction"):
        cv.best_so_far([1.0], direction="down")


def test_curve_band_is_the_median_and_range_over_seeds():
    curves = np.array([[3.0, 2.0, 1.0], [5.0, 4.0, 4.0], [4.0, 1.0, 0.5]])
    band = cv.curve_band(curves)
    assert band["median"].tolist() == [4.0, 2.0, 1.0]
    assert band["low"].tolist() == [3.0, 1.0, 0.5]
    assert band["high"].tolist() == [5.0, 4.0, 4.0]


def test_plateau_rule():
    # 8 trials, tail 25 % = last 2: compares b[5] with b[7]
    flat = [10, 8, 6, 5, 5, 5.0, 4.99, 4.98]
    ok, imp = cv.plateau(flat)
    assert ok and imp == pytest.approx((5.0 - 4.98) / 5.0)
    ok, imp = cv.plateau([10, 8, 6, 5, 5, 5.0, 4.0, 3.0])
    assert not ok and imp == pytest.approx(0.4)
    assert cv.plateau([math.nan] * 8) == (False, pytest.approx(math.nan, nan_ok=True))


def test_hypervolume_of_a_two_point_front_is_its_closed_form():
    ref = (4.0, 5.0)
    front = np.array([[1.0, 3.0], [2.0, 1.0]])
    # union of [1,4]x[3,5] and [2,4]x[1,5]: 3*2 + 2*4 - overlap [2,4]x[3,5] = 6 + 8 - 4
    assert cv.hypervolume_2d(front, ref) == pytest.approx(10.0)
    # a dominated point, a point outside the reference and a NaN add nothing
    more = np.vstack([front, [[3.0, 3.5], [5.0, 0.5], [np.nan, 0.0]]])
    assert cv.hypervolume_2d(more, ref) == pytest.approx(10.0)
    assert cv.hypervolume_2d(np.empty((0, 2)), ref) == 0.0


def test_dominated_share():
    a = np.array([[1.0, 1.0]])
    b = np.array([[2.0, 2.0], [0.5, 3.0]])
    assert cv.dominated_share(a, b) == 0.5
    assert cv.dominated_share(b, a) == 0.0


def _paper_trajectory(t):
    s3, c3, s6, c6 = np.sin(3 * t), np.cos(3 * t), np.sin(6 * t), np.cos(6 * t)
    q = np.array([0.5 * s3 + 0.05 * s6, -0.2 * c3 - 0.04 * s6 - 0.2 * c6 + 0.4])
    qd = np.array([1.5 * c3 + 0.3 * c6, 0.6 * s3 - 0.24 * c6 + 1.2 * s6])
    qdd = np.array([-4.5 * s3 - 1.8 * s6, 1.8 * c3 + 1.44 * s6 + 7.2 * c6])
    return q, qd, qdd


def _inverse_dynamics(p, q, qd, qdd):
    """Textbook two-link arm, point masses at the link ends plus the rotor inertias on the
    diagonal, written out by hand."""
    m1, m2, I1, I2, l1, l2, g = p.m1, p.m2, p.I1, p.I2, p.l1, p.l2, p.g
    c2, s2 = np.cos(q[1]), np.sin(q[1])
    M = np.array(
        [
            [
                (m1 + m2) * l1**2 + m2 * l2**2 + 2 * m2 * l1 * l2 * c2 + I1,
                m2 * (l2**2 + l1 * l2 * c2),
            ],
            [m2 * (l2**2 + l1 * l2 * c2), m2 * l2**2 + I2],
        ]
    )
    h = m2 * l1 * l2 * s2
    C = np.array([-h * (2 * qd[0] * qd[1] + qd[1] ** 2), h * qd[0] ** 2])
    G = np.array(
        [
            (m1 + m2) * g * l1 * np.cos(q[0]) + m2 * g * l2 * np.cos(q[0] + q[1]),
            m2 * g * l2 * np.cos(q[0] + q[1]),
        ]
    )
    return M @ qdd + C + G


@pytest.mark.parametrize("scale", [1.0, 1.3])
def test_torque_limits_match_an_independent_inverse_dynamics(scale):
    config = RunConfig().replace(**{"plant.m2": 0.1 * scale, "plant.I2": 5.0 * scale})
    got = cv.torque_limits(config, factor=2.0, samples=1001)
    peak = np.zeros(2)
    for t in np.linspace(0.0, config.T, 1001):
        peak = np.maximum(peak, np.abs(_inverse_dynamics(config.plant, *_paper_trajectory(t))))
    np.testing.assert_allclose(got, 2.0 * peak, rtol=1e-12)
    assert cv.torque_limits(config, factor=3.0, samples=1001)[1] == pytest.approx(3 * peak[1])
    with pytest.raises(ValueError, match="factor"):
        cv.torque_limits(config, factor=0.0)


def test_generalisation_gap_ci_on_synthetic_data():
    rng = np.random.default_rng(1)
    tuned = rng.normal(1.0, 0.05, 200)
    held = rng.normal(1.5, 0.05, 200)
    gap = cv.generalisation_gap(tuned, held, seed=3)
    assert gap["gap"] == pytest.approx(np.mean(held) / np.mean(tuned))
    assert gap["ci_low"] < 1.5 < gap["ci_high"]
    assert gap["ci_high"] - gap["ci_low"] < 0.05  # sd of the ratio ~ 0.006
    # no difference: the CI covers 1
    same = cv.generalisation_gap(tuned, rng.normal(1.0, 0.05, 200), seed=3)
    assert same["ci_low"] < 1.0 < same["ci_high"]
    # diverged runs are counted, not averaged
    bad = cv.generalisation_gap([1.0, 1.0, math.nan], [2.0, math.inf, 2.0])
    assert (bad["failed_tuned"], bad["failed_heldout"]) == (1, 1)
    assert bad["gap"] == 2.0 and bad["ci_low"] == bad["ci_high"] == 2.0
    assert math.isnan(cv.generalisation_gap([math.nan], [1.0])["gap"])


def test_generalisation_gap_with_one_tuned_run_resamples_the_held_out_side():
    rng = np.random.default_rng(2)
    held = rng.normal(3.0, 0.3, 100)
    gap = cv.generalisation_gap([2.0], held, seed=1)
    assert gap["gap"] == pytest.approx(np.mean(held) / 2.0)
    se = np.std(held) / np.sqrt(len(held)) / 2.0  # sd of mean(held) / 2
    assert gap["ci_low"] == pytest.approx(gap["gap"] - 1.96 * se, abs=0.5 * se)
    assert gap["ci_high"] == pytest.approx(gap["gap"] + 1.96 * se, abs=0.5 * se)


def test_mean_ci():
    m, lo, hi = cv.mean_ci([1.0, 2.0, 3.0, 4.0, 5.0, math.nan])
    assert m == 3.0 and 1.0 <= lo < 3.0 < hi <= 5.0
    assert cv.mean_ci([2.0, 2.0]) == (2.0, 2.0, 2.0)
    assert all(math.isnan(x) for x in cv.mean_ci([math.nan]))


def test_at_bound_flags_values_near_an_end_of_their_range():
    from aofstsm.study.comparison import at_bound

    space = {"a": (1.0, 100.0, "log"), "b": (0.0, 1.0), "c": (0.0, 1.0), "d": [1, 2]}
    params = {"a": 95.0, "b": 0.5, "c": 0.015, "d": 1}
    # a: log position ln 95 / ln 100 = 0.989 > 0.98; c: 0.015 < 0.02
    assert at_bound(params, space) == ["a", "c"]
    assert at_bound({"a": 90.0}, space) == []  # log position 0.977
