"""A plant that breaks the contract: its ``terms`` takes 5 arguments (``work`` is missing)."""

from numba import njit

JOINTS = 2
PARAMS = ()


@njit
def work_length(n):
    return n


@njit(inline="always")
def terms(p, q, qdot, M, bias):
    for i in range(2):
        for j in range(2):
            M[i, j] = 1.0 if i == j else 0.0
        bias[i] = 0.0
