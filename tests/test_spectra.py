"""The torque's power above a cutoff (aofstsm/results/spectra.py), against closed forms."""

import numpy as np
import pytest

import aofstsm
from aofstsm.results.spectra import power_above, torque_power_above

FS = 1000.0


def _sines(amplitudes, freqs, seconds=8.0, offset=0.0):
    t = np.arange(int(seconds * FS)) / FS
    waves = (a * np.sin(2 * np.pi * f * t) for a, f in zip(amplitudes, freqs, strict=True))
    return offset + sum(waves)


def test_two_sines_split_their_power_by_the_squares_of_their_amplitudes():
    # A sine of amplitude A carries A²/2; the fraction above 50 Hz is A2² / (A1² + A2²).
    x = _sines((1.0, 0.3), (5.0, 200.0))
    expected = 0.3**2 / (1.0**2 + 0.3**2)
    assert power_above(x, FS, 50.0) == pytest.approx(expected, rel=2e-3)


def test_the_mean_is_power_below_any_cutoff():
    # offset c adds c² to the total: fraction = (A²/2) / (c² + A²/2)
    x = _sines((0.5,), (300.0,), offset=2.0)
    expected = 0.125 / (4.0 + 0.125)
    assert power_above(x, FS, 50.0) == pytest.approx(expected, rel=2e-3)


def test_columns_are_independent_and_a_zero_signal_is_nan():
    x = np.column_stack([_sines((1.0,), (10.0,)), _sines((1.0,), (400.0,)), np.zeros(8000)])
    out = power_above(x, FS, 50.0)
    assert out[0] < 1e-3 and out[1] > 0.999 and np.isnan(out[2])


@pytest.mark.parametrize("cutoff", [0.0, -1.0, 500.0, 800.0])
def test_a_cutoff_outside_zero_to_nyquist_is_refused(cutoff):
    with pytest.raises(ValueError, match=r"cutoff = .* Nyquist frequency 500 Hz"):
        power_above(np.ones(100), FS, cutoff)


def test_a_run_without_time_series_is_refused():
    result = aofstsm.simulate(
        aofstsm.RunConfig().replace(T=0.2, output=aofstsm.OutputConfig(timeseries=False))
    )
    with pytest.raises(ValueError, match="kept no time series"):
        torque_power_above(result)


def test_a_run_is_read_after_its_transient_at_the_records_rate():
    # Independent path: Welch on the recorded torque after t >= 1 s, the record's own rate.
    from scipy.signal import welch

    config = aofstsm.RunConfig().replace(T=3.0)
    result = aofstsm.simulate(config)
    tau = result.signal("tau")[result.t >= 1.0]
    f, p = welch(tau, fs=1.0 / config.dt, nperseg=1024, detrend=False, axis=0)
    expected = p[f > 50.0].sum(axis=0) / p.sum(axis=0)
    np.testing.assert_allclose(torque_power_above(result, 50.0), expected, rtol=1e-12)
