"""Chattering in the frequency domain, from a run's recorded torque (docs/model.md §8).

The total variation of the torque counts every change of τ, the nominal torque's slow swings and
a low-frequency limit cycle included. The fraction of the torque's power above a cutoff
frequency separates the two: a smooth torque keeps almost all its power below a few hertz, a
chattering one spreads it up to the Nyquist frequency. It is estimated by Welch's method
(:func:`scipy.signal.welch`, Hann window, half-overlapping segments) on the recorded samples,
so it exists only for runs that kept a time series, at the time series' own rate.
"""

from __future__ import annotations

import numpy as np
from scipy.signal import welch

from aofstsm.config.tree import transient_of

#: Samples per Welch segment (fewer when the record is shorter): 1 Hz resolution at 1 kHz.
SEGMENT = 1024


def power_above(signal, sample_rate: float, cutoff: float, *, segment: int = SEGMENT):
    """Fraction of the mean-square power of ``signal`` above ``cutoff`` [Hz], per column.

    Parameters
    ----------
    signal : array_like, shape (n_samples,) or (n_samples, n_columns)
        Equally spaced samples (the mean is kept: a constant torque is power at 0 Hz, below
        any cutoff).
    sample_rate : float
        Samples per second; ``cutoff`` must lie in (0, sample_rate / 2).
    cutoff : float
        The frequency that separates tracking from chattering [Hz].
    segment : int
        Samples per Welch segment.

    Returns
    -------
    ndarray, shape (n_columns,) (a float for a 1-D signal)
        P(f > cutoff) / P(all f), in [0, 1]; NaN for a signal that is zero or not finite.
    """
    x = np.asarray(signal, dtype=float)
    nyquist = sample_rate / 2.0
    if not 0.0 < cutoff < nyquist:
        raise ValueError(
            f"cutoff = {cutoff!r} Hz is not allowed: between 0 and the Nyquist frequency "
            f"{nyquist:g} Hz (sample rate {sample_rate:g} Hz)"
        )
    one = x.ndim == 1
    x = x[:, None] if one else x
    if x.shape[0] < 8:
        raise ValueError(f"signal has {x.shape[0]} samples: Welch's estimate needs at least 8")
    f, pxx = welch(x, fs=sample_rate, nperseg=min(segment, x.shape[0]), detrend=False, axis=0)
    total = pxx.sum(axis=0)
    above = pxx[f > cutoff].sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        fraction = np.where((total > 0) & np.isfinite(total), above / total, np.nan)
    return float(fraction[0]) if one else fraction


def torque_power_above(result, cutoff: float = 50.0, signal: str = "tau") -> np.ndarray:
    """:func:`power_above` of a run's recorded applied torque, per joint.

    ``result`` is an :class:`aofstsm.engine.result.Result` that kept its time series; samples
    after the run stopped (NaN) are left out, and so is the transient, which is tracking.
    """
    if result.timeseries is None:
        raise ValueError("this run kept no time series (output.timeseries = false)")
    t = np.asarray(result.t)
    torque = result.signal(signal)
    keep = (t >= transient_of(result.config)) & np.all(np.isfinite(torque), axis=1)
    if keep.sum() < 8:
        return np.full(torque.shape[1], np.nan)
    step = float(np.median(np.diff(t[keep])))
    return power_above(torque[keep], 1.0 / step, cutoff)
