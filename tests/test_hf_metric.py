"""The ``chattering_hf`` metric (docs/model.md §8): the RMS after the transient of the applied
torque through a second-order Butterworth high-pass filter at ``metrics.chattering_cutoff``.

The filter is checked against its discrete transfer function, written here with NumPy from the
bilinear transform of H(s) = s² / (s² + √2 ω_c s + ω_c²) with the cutoff pre-warped, and
against SciPy's independent Butterworth design.
"""

import math

import numpy as np
import pytest

import aofstsm
from aofstsm import RunConfig
from aofstsm import metrics as met
from aofstsm.values import ConfigError

HF = met.METRIC_NAMES.index("chattering_hf")


def reference_coefficients(fc, h):
    """b, a of the pre-warped bilinear Butterworth high-pass: s ← (2/h)(1 − z⁻¹)/(1 + z⁻¹),
    ω_c ← (2/h) tan(π f_c h), so that with K = tan(π f_c h) the numerator is (1 − z⁻¹)² and
    the denominator (1 + z⁻¹)² K² + √2 K (1 − z⁻²) + (1 − z⁻¹)²."""
    K = math.tan(math.pi * fc * h)
    num = np.array([1.0, -2.0, 1.0])
    den = K * K * np.array([1.0, 2.0, 1.0]) + math.sqrt(2) * K * np.array([1.0, 0.0, -1.0])
    den = den + np.array([1.0, -2.0, 1.0])
    return num / den[0], den / den[0]


def gain(b, a, f, h):
    """|H(e^{jωh})| at f [Hz]."""
    z = np.exp(-1j * 2 * np.pi * f * h * np.arange(3))
    return abs(np.dot(b, z) / np.dot(a, z))


def run_metrics(tau, h, transient, fc):
    """The jitted accumulate/finalize over a torque array ``tau`` (steps, n), as the kernel calls
    them, with the error at 0."""
    steps, n = tau.shape
    acc = np.empty((n, met.N_ACC))
    met.reset(acc)
    hp = met.highpass_coeffs(fc, h)
    e = np.zeros(n)
    for k in range(steps):
        met.accumulate(acc, k, k * h, h, e, np.ascontiguousarray(tau[k]), transient, 0.01, hp)
    out = np.empty((n, met.N_METRICS))
    met.finalize(acc, steps, h, (steps - 1) * h, out, False, steps)
    return out


def test_coefficients_are_the_butterworth_design():
    signal = pytest.importorskip("scipy.signal")
    h, fc = 1e-3, 50.0
    b0, a1, a2 = met.highpass_coeffs(fc, h)
    b, a = reference_coefficients(fc, h)
    np.testing.assert_allclose([b0, -2 * b0, b0], b, rtol=1e-12)
    np.testing.assert_allclose([1.0, a1, a2], a, rtol=1e-12)
    sb, sa = signal.butter(2, fc, btype="highpass", fs=1.0 / h)
    np.testing.assert_allclose(b, sb, rtol=1e-10)
    np.testing.assert_allclose(a, sa, rtol=1e-10)
    # Pre-warping puts the half-power point exactly at f_c.
    assert gain(b, a, fc, h) == pytest.approx(1 / math.sqrt(2), rel=1e-12)


@pytest.mark.parametrize("f", [5.0, 50.0, 200.0])
def test_sine_rms_is_the_transfer_function_gain(f):
    """A sine of amplitude A reads A |H(e^{jωh})| / √2 after the filter's transient: ≈ A (f/f_c)²
    / √2 well below the cutoff, A / 2 at it, ≈ A / √2 above."""
    h, fc, A, transient = 1e-3, 50.0, 3.0, 1.0
    t = np.arange(3000) * h  # 2 s after the transient: whole periods of every f
    tau = np.stack([A * np.sin(2 * np.pi * f * t), -0.5 * A * np.sin(2 * np.pi * f * t)], axis=1)
    out = run_metrics(tau, h, transient, fc)
    b, a = reference_coefficients(fc, h)
    g = gain(b, a, f, h)
    np.testing.assert_allclose(out[:, HF], [A * g / math.sqrt(2), 0.5 * A * g / math.sqrt(2)], 1e-6)
    if f < fc:
        assert g < 2 * (f / fc) ** 2
    elif f > fc:
        assert g > 0.9


def test_slow_torque_reads_zero():
    """A constant torque and a ramp (the nominal torque's slow swing) pass no high-frequency
    power: the filter starts at rest on τ_0, so the start is no step either."""
    h = 1e-3
    t = np.arange(2000) * h
    tau = np.stack([np.full_like(t, 7.0), 2.0 + 4.0 * t], axis=1)
    out = run_metrics(tau, h, 1.0, 50.0)
    assert out[0, HF] == 0.0
    assert out[1, HF] < 1e-9


def test_only_after_the_transient():
    """A burst before the transient does not count; the same burst after it does."""
    h = 1e-3
    t = np.arange(2000) * h
    burst = np.where((t > 0.2) & (t < 0.3), np.sin(2 * np.pi * 200 * t), 0.0)
    late = np.where((t > 1.2) & (t < 1.3), np.sin(2 * np.pi * 200 * t), 0.0)
    out = run_metrics(np.stack([burst, late], axis=1), h, 1.0, 50.0)
    assert out[0, HF] < 1e-12
    assert out[1, HF] > 0.1


def filtered_reference(tau, fc, h):
    """The biquad, sample by sample, started at rest on τ_0 (slow and obvious)."""
    b, a = reference_coefficients(fc, h)
    x = np.concatenate([np.repeat(tau[:1], 2, axis=0), tau])
    y = np.zeros_like(x)
    for k in range(2, x.shape[0]):
        y[k] = b[0] * x[k] + b[1] * x[k - 1] + b[2] * x[k - 2] - a[1] * y[k - 1] - a[2] * y[k - 2]
    return y[2:]


@pytest.mark.parametrize("fc", [50.0, 120.0])
def test_simulate_reads_the_applied_torque(compiled, fc):
    cfg = RunConfig(T=2.0).replace(**{"metrics.chattering_cutoff": fc})
    r = aofstsm.simulate(cfg)
    assert r.status == "ok"
    tau = r.signal("tau")
    after = r.t >= 1.0 - 0.5e-3
    y = filtered_reference(tau, fc, 1e-3)
    expected = np.sqrt(np.mean(y[after] ** 2, axis=0))
    assert np.all(np.isfinite(r.metrics[:, HF])) and np.all(expected > 0)
    np.testing.assert_allclose(r.metrics[:, HF], expected, rtol=1e-8)
    # Overall: the RMS over the joints, like rmse.
    assert r.metric("chattering_hf") == pytest.approx(math.sqrt(np.mean(expected**2)), rel=1e-8)


def test_summary_and_load_carry_it(compiled, tmp_path):
    pd = pytest.importorskip("pandas")
    pytest.importorskip("pyarrow")
    from aofstsm.results import load, store

    cfg = RunConfig(T=2.0)
    r = aofstsm.simulate(cfg)
    store.write_job(tmp_path, 0, store.run_id(cfg), [], cfg, r)
    frame = load(tmp_path)
    assert isinstance(frame, pd.DataFrame)
    for column in ("chattering_hf", "chattering_hf_j1", "chattering_hf_j2"):
        assert column in frame.columns
    assert frame["chattering_hf"].iloc[0] == pytest.approx(r.metric("chattering_hf"))
    assert frame["chattering_hf_j2"].iloc[0] == pytest.approx(r.metric("chattering_hf", joint=2))
    assert frame["chattering_hf"].iloc[0] > 0


def test_default_cutoff_is_50_hz_or_nan_where_dt_cannot_resolve_it(compiled):
    """The default (None) is 50 Hz: it equals 50 set by hand. A plant step too coarse for 50 Hz
    is not refused by the default (every other metric still scores it): its chattering_hf is
    NaN, while 50 Hz set by hand at that dt is refused."""
    base = RunConfig(T=2.0, output=aofstsm.OutputConfig(timeseries=False))
    default = aofstsm.simulate(base)
    by_hand = aofstsm.simulate(base.replace(**{"metrics.chattering_cutoff": 50.0}))
    np.testing.assert_array_equal(default.metrics, by_hand.metrics)
    coarse = base.replace(dt=0.01, **{"noise.sample_time": 0.01})
    assert math.isnan(aofstsm.config.tree.chattering_cutoff_of(coarse))
    r = aofstsm.simulate(coarse)
    assert np.all(np.isnan(r.metrics[:, HF]))
    assert np.all(np.isfinite(r.metrics[:, met.METRIC_NAMES.index("rmse")]))
    with pytest.raises(ConfigError, match="0.0 < value < 50.0"):
        aofstsm.config.tree.validate(coarse.replace(**{"metrics.chattering_cutoff": 50.0}))


@pytest.mark.parametrize(
    "value, text",
    [
        (0.0, "0.0 < value < 500.0"),
        (-5.0, "0.0 < value < 500.0"),
        (500.0, "0.0 < value < 500.0"),
        (1000.0, "0.0 < value < 500.0"),
        (float("nan"), "finite"),
        ("50", "a number"),
    ],
)
def test_cutoff_outside_zero_to_nyquist_is_refused(value, text):
    with pytest.raises(ConfigError) as info:
        aofstsm.config.tree.validate(RunConfig().replace(**{"metrics.chattering_cutoff": value}))
    message = str(info.value)
    assert "metrics.chattering_cutoff" in message and text in message
    assert "\n" not in message


def test_nyquist_follows_dt():
    cfg = RunConfig(dt=1e-4, T=1.0).replace(**{"metrics.chattering_cutoff": 1000.0})
    aofstsm.config.tree.validate(cfg)
    with pytest.raises(ConfigError, match="0.0 < value < 5000.0"):
        aofstsm.config.tree.validate(cfg.replace(**{"metrics.chattering_cutoff": 5000.0}))
