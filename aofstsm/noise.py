"""Measurement noise (docs/model.md §3): Simulink's band-limited white noise, seeded per run.

Power P at sample time Ts is, per sample, independent N(0, σ²) with σ = sqrt(P / Ts), held over
the sample and independent per joint. The generator is SplitMix64 (Steele, Lea & Flood 2014)
with Box–Muller: a few integer operations whose state is one uint64 per run, so a run's noise is
the same bits whatever batch or thread runs it.
"""

from __future__ import annotations

import math

import numpy as np

from aofstsm._jit import njit

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)
_S30 = np.uint64(30)
_S27 = np.uint64(27)
_S31 = np.uint64(31)
_S11 = np.uint64(11)
_TWO_POW_M53 = 1.0 / 9007199254740992.0


def noise_sigma(power, sample_time):
    """σ = sqrt(P / Ts) of Simulink's band-limited white noise block."""
    return math.sqrt(power / sample_time)


@njit(inline="always")
def splitmix64(state):
    """One SplitMix64 step: returns ``(new_state, output)``."""
    state = state + _GOLDEN
    z = state
    z = (z ^ (z >> _S30)) * _MIX1
    z = (z ^ (z >> _S27)) * _MIX2
    return state, z ^ (z >> _S31)


@njit(inline="always")
def standard_normal(state):
    """One N(0, 1) draw by Box–Muller from two 53-bit uniforms: ``(new_state, value)``."""
    state, a = splitmix64(state)
    state, b = splitmix64(state)
    u1 = (float(a >> _S11) + 0.5) * _TWO_POW_M53
    u2 = float(b >> _S11) * _TWO_POW_M53
    return state, math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)


@njit
def seed_state(seed):
    """Initial generator state for a run seed (decorrelates neighbouring seeds)."""
    state, out = splitmix64(np.uint64(seed))
    return out
