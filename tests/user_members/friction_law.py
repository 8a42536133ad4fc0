"""The friction law of ``friction_arm``, in a module of its own (a member's helper)."""

import math

from numba import njit


@njit(inline="always")
def friction(fv, fc, vc, v):
    """Viscous plus tanh-smoothed Coulomb friction at joint velocity ``v``."""
    return fv * v + fc * math.tanh(v / vc)
