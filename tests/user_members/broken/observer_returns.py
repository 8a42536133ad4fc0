"""An observer that breaks the contract: its ``estimate`` returns 2 values, not 3 (only Numba
can tell)."""

from numba import njit

STATE_SIZE = 1
PARAMS = ()


@njit(inline="always")
def init(p, state, y_i, qdot_i):
    state[0] = y_i


@njit(inline="always")
def estimate(p, state, y_i, qdot_i, h):
    return y_i, qdot_i


@njit(inline="always")
def advance(p, state, y_i, h):
    state[0] = y_i
