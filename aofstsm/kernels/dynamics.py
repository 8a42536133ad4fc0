"""Forward dynamics and the RK4 step with a plant-kind switch (model §1–§2), for array-level use
(``benchmarks/ndof.py``); the generated step loop (:mod:`aofstsm.kernels.loop_template`) calls
its plant member directly and shares :func:`cholesky_solve`."""

from __future__ import annotations

from aofstsm._jit import njit
from aofstsm.plants import serial, two_link

TWO_LINK = 0
SERIAL = 1


@njit
def plant_work_length(kind, n):
    """Length of the plant scratch ``work`` for ``kind`` and n joints (allocated once per run)."""
    if kind == SERIAL:
        return serial.work_length(n)
    return n


@njit(inline="always")
def plant_terms(kind, p, q, qdot, M, bias, work):
    """M(q) and C q̇ + G + d for the plant ``kind`` (the family's one switch).

    ``work`` has length :func:`plant_work_length` (kind, n).
    """
    if kind == TWO_LINK:
        two_link.mass_matrix(p, q, M)
        two_link.bias_forces(p, q, qdot, bias, work)
    elif kind == SERIAL:
        serial.plant_terms(p, q, qdot, M, bias, work)


@njit(inline="always")
def cholesky_solve(M, b):
    """Solve M x = b in place (x overwrites b; M is overwritten by its Cholesky factor).

    NOTE: no pivoting; M is symmetric positive definite for every physical plant.
    """
    n = b.shape[0]
    for j in range(n):
        d = M[j, j]
        for k in range(j):
            d -= M[j, k] * M[j, k]
        d = d**0.5
        M[j, j] = d
        for i in range(j + 1, n):
            v = M[i, j]
            for k in range(j):
                v -= M[i, k] * M[j, k]
            M[i, j] = v / d
    for i in range(n):
        v = b[i]
        for k in range(i):
            v -= M[i, k] * b[k]
        b[i] = v / M[i, i]
    for i in range(n - 1, -1, -1):
        v = b[i]
        for k in range(i + 1, n):
            v -= M[k, i] * b[k]
        b[i] = v / M[i, i]


@njit(inline="always")
def forward_dynamics(kind, p, q, qdot, tau, qddot, M, work):
    """q̈ = M(q)⁻¹ (τ − C q̇ − G − d), written into ``qddot`` (docs/model.md §1, eq. 7)."""
    plant_terms(kind, p, q, qdot, M, qddot, work)
    for i in range(q.shape[0]):
        qddot[i] = tau[i] - qddot[i]
    cholesky_solve(M, qddot)


@njit(inline="always")
def rk4_step(kind, p, q, qdot, tau, h, kq, kv, qs, vs, M, work):
    """Classic RK4 over one step with τ held (zero-order hold), in place on ``q``, ``qdot``.

    ``kq``, ``kv`` are (4, n) stage slopes; ``qs``, ``vs`` (n,) stage states; ``M`` (n, n)
    and ``work`` (:func:`plant_work_length`,) scratch.
    """
    # The kind is tested once per step, and each branch inlines _rk4 with a constant kind, so
    # the closed-form plant's stages carry no call into the (large, not inlined) serial plant:
    # that call alone cost about 5 % of an SOE step (benchmarks/README.md).
    if kind == SERIAL:
        _rk4(SERIAL, p, q, qdot, tau, h, kq, kv, qs, vs, M, work)
    else:
        _rk4(TWO_LINK, p, q, qdot, tau, h, kq, kv, qs, vs, M, work)


@njit(inline="always")
def _rk4(kind, p, q, qdot, tau, h, kq, kv, qs, vs, M, work):
    n = q.shape[0]
    for stage in range(4):
        if stage == 0:
            for i in range(n):
                qs[i] = q[i]
                vs[i] = qdot[i]
        else:
            c = 0.5 * h if stage < 3 else h
            for i in range(n):
                qs[i] = q[i] + c * kq[stage - 1, i]
                vs[i] = qdot[i] + c * kv[stage - 1, i]
        for i in range(n):
            kq[stage, i] = vs[i]
        forward_dynamics(kind, p, qs, vs, tau, kv[stage], M, work)
    for i in range(n):
        q[i] += h / 6.0 * (kq[0, i] + 2.0 * kq[1, i] + 2.0 * kq[2, i] + kq[3, i])
        qdot[i] += h / 6.0 * (kv[0, i] + 2.0 * kv[1, i] + 2.0 * kv[2, i] + kv[3, i])
