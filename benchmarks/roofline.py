"""Jitted drivers for the memory micro-benchmarks.

``full_memory_sweep`` pushes N samples for two joints through the package's own
:func:`aofstsm.fractional.gl.memory_step` with full memory (the path the fused kernel inlines);
``bare_dot_sweep`` does only the history sums over the same lengths, Σ_k 2 (k + 1) products,
with ``fastmath`` so that the compiler vectorizes the reduction: the hardware's roofline for
that work. ``bare_dot_sweep_strict`` is the same loop under the package's strict flags
(no reassociation), for reference.
"""

from __future__ import annotations

import numba
import numpy as np

from aofstsm.fractional.gl import FULL, gl_weights, memory_step


@numba.njit(error_model="numpy")
def full_memory_sweep(n_steps, beta, h):
    """Full-memory D^{β−1}, D^β of a two-joint signal over n_steps samples; returns a checksum."""
    x = np.empty(2)
    hist = np.zeros((2, n_steps))
    w_int = gl_weights(beta - 1.0, n_steps)
    w_der = np.empty(0)
    coef = np.empty(0)
    prev = np.zeros(2)
    out_int = np.empty(2)
    out_der = np.empty(2)
    check = 0.0
    for k in range(n_steps):
        x[0] = 1e-3 * (k % 7)
        x[1] = -2e-3 * (k % 5)
        memory_step(
            FULL, k, x, hist, w_int, w_der, coef, h ** (1 - beta), h**-beta, h, prev,
            out_int, out_der,
        )  # fmt: skip
        check += out_int[0] + out_der[1]
    return check


@numba.njit(fastmath=True, error_model="numpy")
def bare_dot_sweep(w, hist):
    """Σ_k Σ_i Σ_{j≤k} w_j hist[i, N−1−k+j]: the same products as full memory, vectorized."""
    n_steps = hist.shape[1]
    check = 0.0
    for k in range(n_steps):
        start = n_steps - 1 - k
        for i in range(hist.shape[0]):
            acc = 0.0
            for j in range(k + 1):
                acc += w[j] * hist[i, start + j]
            check += acc
    return check


@numba.njit(error_model="numpy")
def bare_dot_sweep_strict(w, hist):
    """:func:`bare_dot_sweep` without fastmath: one serial accumulator per sum."""
    n_steps = hist.shape[1]
    check = 0.0
    for k in range(n_steps):
        start = n_steps - 1 - k
        for i in range(hist.shape[0]):
            acc = 0.0
            for j in range(k + 1):
                acc += w[j] * hist[i, start + j]
            check += acc
    return check


def history_elements(n_steps: int, n_joints: int = 2) -> int:
    """Products in a full-memory run: Σ_{k<N} n (k + 1)."""
    return n_joints * n_steps * (n_steps + 1) // 2
