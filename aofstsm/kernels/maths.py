"""Small jitted functions shared by members and the step loop."""

from __future__ import annotations

import math

from aofstsm._jit import njit


@njit(inline="always")
def sign(x):
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)


@njit(inline="always")
def sig(x, p):
    """sig(x)^p = |x|^p sign(x)."""
    return math.copysign(abs(x) ** p, x) if x != 0.0 else 0.0
