"""SOE memory (SPEC §5) against full memory: weights, the operator on the controller's own
signal, closed-loop metrics, and the fit cache."""

import numpy as np
import pytest

import aofstsm
from aofstsm import RunConfig
from aofstsm.fractional.gl import SOE, buffer_length, gl_weights, memory_step, weights_length
from aofstsm.fractional.soe import gl_weights_np, soe_fit, soe_weight_error

K, M = 64, 20
NO_SERIES = aofstsm.OutputConfig(timeseries=False)


def full_memory_reference(x, alpha, h):
    """Full-memory GL operator by FFT convolution (exact up to ~1e-13 of its scale)."""
    n = x.size
    w = gl_weights_np(alpha, n)
    size = 1 << int(np.ceil(np.log2(2 * n)))
    conv = np.fft.irfft(np.fft.rfft(w, size) * np.fft.rfft(x, size), size)[:n]
    return h ** (-alpha) * conv


def soe_memory(x, beta, h, n_exact=K, n_terms=M):
    """Drive memory_step(SOE) sample by sample; returns D^{β−1} x and D^β x, shape (N, n)."""
    n_steps, n = x.shape
    coef = np.array(soe_fit(beta - 1.0, n_steps, n_exact, n_terms))
    hist = np.zeros((n, buffer_length(SOE, n_steps, 0, n_exact, n_terms)))
    w_int = gl_weights(beta - 1.0, weights_length(SOE, n_steps, 0, n_exact))
    prev = np.zeros(n)
    d_int = np.empty((n_steps, n))
    d_der = np.empty((n_steps, n))
    for k in range(n_steps):
        memory_step(
            SOE, k, x[k], hist, w_int, np.zeros(0), coef, h ** (1 - beta), h**-beta, h, prev,
            d_int[k], d_der[k],
        )  # fmt: skip
    return d_int, d_der


def test_gl_weights_np_is_the_jitted_recursion_bit_for_bit():
    np.testing.assert_array_equal(gl_weights_np(-0.37, 5000), gl_weights(-0.37, 5000))


@pytest.mark.parametrize("beta", [0.1, 0.5, 0.99])
@pytest.mark.parametrize("n_steps", [10_001, 100_001])
def test_fitted_tail_weights_are_close_on_every_lag(beta, n_steps):
    assert soe_weight_error(beta - 1.0, n_steps, K, M) < 2e-6


def test_short_horizon_needs_no_tail():
    assert not np.any(soe_fit(-0.5, K, K, M))
    x = np.random.default_rng(1).normal(size=(K, 2))
    d_int, _ = soe_memory(x, 0.5, 1e-3)
    for i in range(2):
        np.testing.assert_allclose(
            d_int[:, i], full_memory_reference(x[:, i], -0.5, 1e-3), rtol=1e-10, atol=1e-12
        )


@pytest.mark.parametrize("T", [10.0, 100.0])
@pytest.mark.parametrize("beta", [0.1, 0.5, 0.99])
def test_operator_matches_full_memory_on_the_controllers_signal(compiled, T, beta):
    # The controller's own input x = sig(e)^ν from a closed-loop run (SF, no noise: ê = e).
    config = RunConfig(T=T).replace(**{"controller.beta": beta, "memory.kind": "soe"})
    run = aofstsm.simulate(config)
    assert run.status == "ok"
    nu, h = config.controller.nu, config.dt
    e = run.signal("e")
    x = np.sign(e) * np.abs(e) ** nu
    d_int, d_der = soe_memory(x, beta, h)
    for i in range(x.shape[1]):
        ref_int = full_memory_reference(x[:, i], beta - 1.0, h)
        ref_der = full_memory_reference(x[:, i], beta, h)
        err_int = np.max(np.abs(d_int[:, i] - ref_int)) / np.max(np.abs(ref_int))
        err_der = np.max(np.abs(d_der[:, i] - ref_der)) / np.max(np.abs(ref_der))
        assert err_int <= 1e-6, (i, err_int)
        assert err_der <= 1e-6, (i, err_der)


@pytest.mark.parametrize("feedback", ["state", "output"])
@pytest.mark.parametrize("beta", [0.1, 0.5, 0.99])
def test_closed_loop_metrics_equal_full_memory_to_4_digits(compiled, feedback, beta):
    config = RunConfig(T=10.0, output=NO_SERIES).replace(
        **{"controller.beta": beta, "observer.feedback": feedback}
    )
    full = aofstsm.simulate(config)
    soe = aofstsm.simulate(config, **{"memory.kind": "soe"})
    assert full.status == soe.status == "ok"
    np.testing.assert_allclose(soe.metrics, full.metrics, rtol=1e-4, atol=0.0)


def test_fit_is_cached_once_per_distinct_alpha_and_horizon(compiled):
    soe_fit.cache_clear()
    base = RunConfig(T=0.5, output=NO_SERIES).replace(
        **{"memory.kind": "soe", "metrics.transient": 0.25}
    )
    configs = [
        base.replace(**{"controller.beta": 0.5, "seed": 1}),
        base.replace(**{"controller.beta": 0.5, "controller.nu": 0.6}),
        base.replace(**{"controller.beta": 0.7}),
        base.replace(**{"controller.beta": 0.5, "T": 0.6}),
    ]
    aofstsm.simulate_batch(configs)
    info = soe_fit.cache_info()
    assert (info.misses, info.hits) == (3, 1)
    aofstsm.simulate_batch(configs)
    assert soe_fit.cache_info().misses == 3
    assert soe_fit.cache_info().hits == 5


def test_fit_coefficients_are_read_only():
    coef = soe_fit(-0.5, 1000, K, M)
    with pytest.raises(ValueError):
        coef[0] = 1.0


def test_own_least_squares_matches_numpy_lstsq():
    from aofstsm.fractional.soe import _lstsq

    rng = np.random.default_rng(7)
    A = rng.normal(size=(300, 12))
    b = rng.normal(size=300)
    np.testing.assert_allclose(_lstsq(A, b), np.linalg.lstsq(A, b, rcond=None)[0], rtol=1e-10)
    # Rank-deficient: the minimum-norm solution, as lstsq gives.
    A[:, 5] = A[:, 4]
    np.testing.assert_allclose(
        _lstsq(A, b), np.linalg.lstsq(A, b, rcond=None)[0], rtol=1e-8, atol=1e-12
    )
