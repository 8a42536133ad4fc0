"""Robust exact differentiator against Levant's accuracy bounds (docs/model.md §4).

Levant (2003): with sampling step τ and a signal whose |f'''| ≤ L, after the transient
|z_i − f^{(i)}| ≤ μ_i L τ^{3−i}; with measurement noise bounded by ε,
|z_i − f^{(i)}| ≤ μ_i L^{i/3} ε^{(3−i)/3}. The μ_i depend only on λ; the tests check that the
errors scale as predicted (constant μ across τ or ε) and stay below stated μ's.
"""

import numpy as np
import pytest

from aofstsm import differentiate

A, OMEGA = 1.0, 2.0
L = 2 * A * OMEGA**3  # |f'''| = A ω³ ≤ L


def errors(z, t, start=10.0):
    m = t > start
    f = A * np.sin(OMEGA * t[m])
    f1 = A * OMEGA * np.cos(OMEGA * t[m])
    f2 = -A * OMEGA**2 * np.sin(OMEGA * t[m])
    return [np.max(np.abs(z[m, 0] - f)), np.max(np.abs(z[m, 1] - f1)), np.max(np.abs(z[m, 2] - f2))]


def test_clean_accuracy_scales_as_levant_predicts_with_taylor():
    mu = []
    for h in (4e-3, 2e-3, 1e-3):
        t = np.arange(int(20 / h)) * h
        e = errors(differentiate(A * np.sin(OMEGA * t), h, L, discretization="taylor"), t)
        mu.append([e[i] / (L * h ** (3 - i)) for i in range(3)])
    mu = np.array(mu)
    assert np.all(mu < 10.0), mu  # μ0, μ1, μ2 below 10 for λ = (1.1, 1.5, 2)
    # Same μ at every τ: the errors are O(τ³), O(τ²), O(τ).
    assert np.all(mu.max(axis=0) / mu.min(axis=0) < 1.2), mu


def test_euler_loses_an_order_on_the_derivative():
    # Plain Euler is not homogeneous in discrete time: its z1 error is O(τ), not O(τ²).
    e1 = []
    for h in (2e-3, 1e-3):
        t = np.arange(int(20 / h)) * h
        e1.append(errors(differentiate(A * np.sin(OMEGA * t), h, L, discretization="euler"), t)[1])
    order = np.log2(e1[0] / e1[1])
    assert 0.8 < order < 1.3, order


@pytest.mark.parametrize("eps", [1e-4, 1e-3, 1e-2])
def test_noisy_accuracy_within_levant_bound(eps):
    h = 1e-4
    t = np.arange(int(20 / h)) * h
    rng = np.random.default_rng(11)
    y = A * np.sin(OMEGA * t) + eps * rng.uniform(-1.0, 1.0, t.size)
    e = errors(differentiate(y, h, L), t)
    bound = [L ** (i / 3) * eps ** ((3 - i) / 3) for i in range(3)]
    mu = [e[i] / bound[i] for i in range(3)]
    assert all(m < 3.0 for m in mu), mu


def test_bad_arguments_are_refused():
    with pytest.raises(ValueError, match="L = "):
        differentiate(np.ones(5), 1e-3, -1.0)
    with pytest.raises(ValueError, match="discretization"):
        differentiate(np.ones(5), 1e-3, 1.0, discretization="rk4")
