"""General serial manipulator from Denavit–Hartenberg rows.

Rigid-body dynamics of a fixed-base open chain of n revolute or prismatic joints,

    M(q) q̈ + C(q, q̇) q̇ + G(q) + F(q̇) + d(q, q̇) = τ,

with M from the composite rigid-body algorithm (CRBA) and C q̇ + G from the recursive
Newton–Euler algorithm (RNEA), both in Featherstone's spatial-vector form (Featherstone,
*Rigid Body Dynamics Algorithms*, 2008, Tables 5.1 and 6.2) written in base (world) coordinates:
every joint's motion subspace S_i, link velocity V_i, acceleration A_i and spatial inertia I_i is
expressed at the base origin, so composite inertias are plain sums. Cost per call: O(n) for the
kinematics and RNEA, O(n²) for the n(n+1)/2 entries of M. Nothing is allocated: every
intermediate lives in the caller's ``work`` array (length :func:`work_length`).

Kinematics (``convention``):

- standard DH (Denavit–Hartenberg; Spong, Corke): ``A_i = Rz(θ_i) Tz(d_i) Tx(a_i) Rx(α_i)``;
  joint i moves about/along z_{i−1}; link i's inertial data are in frame i;
- modified DH (Craig): ``A_i = Rx(α_{i−1}) Tx(a_{i−1}) Rz(θ_i) Tz(d_i)`` (row i stores α_{i−1},
  a_{i−1}, as in Corke's toolbox); joint i moves about/along z_i; link i's data in frame i.

A revolute joint has θ_i = q_i + offset_i (d_i fixed), a prismatic one d_i = q_i + offset_i
(θ_i fixed).

Joint-side terms, per joint (motor-side data referred through the gear ratio G_i, as in Corke's
toolbox): armature ``J_m G²`` added to M_ii (the rotor is a constant inertia on its joint; its
gyroscopic coupling is neglected, as in Corke's ``rne``), viscous friction ``B G² q̇`` and
Coulomb friction ``|G| T_c±`` (``T_c+`` for q̇ > 0, ``T_c−`` for q̇ < 0; smoothed as
``tanh(q̇ / v_c)`` when ``coulomb_velocity`` v_c > 0). Disturbance (default zero),
``d_i = scale · (c_i q̇_i + A_i sin(ω_i q_i))``: with c = (0.5, 1.3), A = (1, −1), ω = (3, 2)
it is the paper's d of docs/model.md §1.

Parameter row layout (``p``), the one place it is written down
(header, then one block of ``JOINT_BLOCK`` per joint starting at ``HEADER + JOINT_BLOCK * i``):

======  =================  ====================================================================
header  name               meaning
======  =================  ====================================================================
0       n                  number of joints (as a float)
1       convention         0: standard DH, 1: modified DH
2–4     gravity            gravity acceleration vector in base coordinates [m/s²]
5       coulomb_velocity   v_c of the tanh smoothing [rad/s or m/s]; 0: sign(q̇)
6       disturbance_scale  multiplies d
7       (reserved)         0
======  =================  ====================================================================

======  =================  ====================================================================
block   name               meaning
======  =================  ====================================================================
0       joint              0: revolute, 1: prismatic
1–5     a, alpha, d,       DH link length [m], twist [rad], offset [m], angle [rad],
        theta, offset      joint-variable offset (rad or m)
6       m                  link mass [kg]
7–9     r                  centre of mass in the link frame [m]
10–15   I                  inertia about the COM in the link frame: Ixx Iyy Izz Ixy Iyz Ixz
16      armature           J_m G² [kg m²] (or kg for a prismatic joint), added to M_ii
17      viscous            B G² [N m s/rad]
18–19   coulomb            |G| T_c+, |G| T_c− [N m] (T_c− is negative, as in Corke's data)
20–22   dist               c_i, A_i, ω_i of the disturbance
======  =================  ====================================================================
"""

from __future__ import annotations

import math

from aofstsm._jit import njit

HEADER = 8
H_N, H_CONVENTION, H_GX, H_GY, H_GZ, H_COULOMB_VELOCITY, H_DIST_SCALE = range(7)
JOINT_BLOCK = 23
(
    J_TYPE,
    J_A,
    J_ALPHA,
    J_D,
    J_THETA,
    J_OFFSET,
    J_M,
    J_RX,
    J_RY,
    J_RZ,
    J_IXX,
    J_IYY,
    J_IZZ,
    J_IXY,
    J_IYZ,
    J_IXZ,
    J_ARMATURE,
    J_VISCOUS,
    J_COULOMB_POS,
    J_COULOMB_NEG,
    J_DIST_VISCOUS,
    J_DIST_AMPLITUDE,
    J_DIST_FREQUENCY,
) = range(JOINT_BLOCK)
REVOLUTE, PRISMATIC = 0, 1
#: The plant contract's number of joints (:mod:`aofstsm.family`): one per link of ``plant.links``.
JOINTS = 0
STANDARD, MODIFIED = 0, 1

# work layout: S (6 n), link inertias (10 n), link forces (6 n), COMs (3 n), scratch (48), a
# zero vector (n) standing for q̇ = 0 or q̈ = 0.
_INERTIA = 10  # m, h = m c (3), Ī = inertia about the base origin (xx yy zz xy yz xz)
_SCRATCH = 48


def pack_row(convention, gravity_vector, coulomb_velocity, disturbance_scale, links, disturbance):
    """The parameter row (layout above) from plain, validated values.

    ``links``: per joint a dict with ``joint`` ("revolute"/"prismatic"), ``a``, ``alpha``, ``d``,
    ``theta``, ``offset``, ``m``, ``r`` (3), ``I`` (6), ``Jm``, ``G``, ``B``, ``Tc`` ((+, −));
    ``disturbance``: per joint (c_i, A_i, ω_i).
    """
    import numpy as np

    n = len(links)
    p = np.zeros(row_length(n))
    p[H_N] = n
    p[H_CONVENTION] = MODIFIED if convention == "modified" else STANDARD
    p[H_GX : H_GZ + 1] = gravity_vector
    p[H_COULOMB_VELOCITY] = coulomb_velocity
    p[H_DIST_SCALE] = disturbance_scale
    for i, link in enumerate(links):
        b = HEADER + JOINT_BLOCK * i
        p[b + J_TYPE] = PRISMATIC if link["joint"] == "prismatic" else REVOLUTE
        for key, col in (("a", J_A), ("alpha", J_ALPHA), ("d", J_D), ("theta", J_THETA)):
            p[b + col] = link[key]
        p[b + J_OFFSET] = link["offset"]
        p[b + J_M] = link["m"]
        p[b + J_RX : b + J_RZ + 1] = link["r"]
        p[b + J_IXX : b + J_IXZ + 1] = link["I"]
        G = link["G"]
        p[b + J_ARMATURE] = link["Jm"] * G * G
        p[b + J_VISCOUS] = link["B"] * G * G
        p[b + J_COULOMB_POS] = abs(G) * link["Tc"][0]
        p[b + J_COULOMB_NEG] = abs(G) * link["Tc"][1]
        p[b + J_DIST_VISCOUS : b + J_DIST_FREQUENCY + 1] = disturbance[i]
    return p


@njit
def work_length(n):
    """Length of the ``work`` array the functions below need for n joints."""
    return 26 * n + _SCRATCH


@njit
def row_length(n):
    """Length of the parameter row for n joints."""
    return HEADER + JOINT_BLOCK * n


@njit(inline="always")
def _zeros(work, n):
    z = work[25 * n + _SCRATCH : 26 * n + _SCRATCH]
    for i in range(n):
        z[i] = 0.0
    return z


@njit
def _offsets(n):
    o_s = 0
    o_i = 6 * n
    o_f = 16 * n
    o_c = 22 * n
    o_x = 25 * n
    return o_s, o_i, o_f, o_c, o_x


@njit
def kinematics(p, q, work):
    """Joint motion subspaces S_i and link spatial inertias I_i at the base origin.

    Writes S_i = [z; o × z] (revolute about axis z through o) or [0; z] (prismatic) into
    ``work[6i:6i+6]``, the link's (m, m c, Ī) into ``work[6n+10i : 6n+10i+10]`` where c is the COM
    and Ī = I_c + m (|c|² 1 − c cᵀ) its rotational inertia about the base origin (parallel
    axes), and c into ``work[22n+3i : 22n+3i+3]``. All in base coordinates.
    """
    n = int(p[H_N])
    o_s, o_i, o_f, o_c, o_x = _offsets(n)
    modified = p[H_CONVENTION] == MODIFIED
    # Running frame: rotation R (row-major in scratch) and origin o.
    R = work[o_x : o_x + 9]
    Rn = work[o_x + 9 : o_x + 18]
    o = work[o_x + 18 : o_x + 21]
    for a in range(9):
        R[a] = 0.0
    R[0] = 1.0
    R[4] = 1.0
    R[8] = 1.0
    o[0] = 0.0
    o[1] = 0.0
    o[2] = 0.0
    for i in range(n):
        b = HEADER + JOINT_BLOCK * i
        prismatic = p[b + J_TYPE] == PRISMATIC
        if prismatic:
            theta = p[b + J_THETA]
            d = q[i] + p[b + J_OFFSET]
        else:
            theta = q[i] + p[b + J_OFFSET]
            d = p[b + J_D]
        a_len = p[b + J_A]
        ct = math.cos(theta)
        st = math.sin(theta)
        ca = math.cos(p[b + J_ALPHA])
        sa = math.sin(p[b + J_ALPHA])
        if modified:
            # Rx(α) Tx(a) Rz(θ) Tz(d)
            l00, l01, l02 = ct, -st, 0.0
            l10, l11, l12 = st * ca, ct * ca, -sa
            l20, l21, l22 = st * sa, ct * sa, ca
            t0, t1, t2 = a_len, -sa * d, ca * d
        else:
            # Rz(θ) Tz(d) Tx(a) Rx(α); the joint axis is the previous frame's z.
            zx, zy, zz = R[2], R[5], R[8]
            _write_axis(work, o_s + 6 * i, prismatic, zx, zy, zz, o[0], o[1], o[2])
            l00, l01, l02 = ct, -st * ca, st * sa
            l10, l11, l12 = st, ct * ca, -ct * sa
            l20, l21, l22 = 0.0, sa, ca
            t0, t1, t2 = a_len * ct, a_len * st, d
        # o ← o + R t ; R ← R L
        o0 = o[0] + R[0] * t0 + R[1] * t1 + R[2] * t2
        o1 = o[1] + R[3] * t0 + R[4] * t1 + R[5] * t2
        o2 = o[2] + R[6] * t0 + R[7] * t1 + R[8] * t2
        o[0] = o0
        o[1] = o1
        o[2] = o2
        for r in range(3):
            r0 = R[3 * r]
            r1 = R[3 * r + 1]
            r2 = R[3 * r + 2]
            Rn[3 * r] = r0 * l00 + r1 * l10 + r2 * l20
            Rn[3 * r + 1] = r0 * l01 + r1 * l11 + r2 * l21
            Rn[3 * r + 2] = r0 * l02 + r1 * l12 + r2 * l22
        for a in range(9):
            R[a] = Rn[a]
        if modified:
            _write_axis(work, o_s + 6 * i, prismatic, R[2], R[5], R[8], o[0], o[1], o[2])
        # Link i's inertial data, from frame i to base coordinates.
        m = p[b + J_M]
        rx, ry, rz = p[b + J_RX], p[b + J_RY], p[b + J_RZ]
        cx = o[0] + R[0] * rx + R[1] * ry + R[2] * rz
        cy = o[1] + R[3] * rx + R[4] * ry + R[5] * rz
        cz = o[2] + R[6] * rx + R[7] * ry + R[8] * rz
        oc = o_c + 3 * i
        work[oc] = cx
        work[oc + 1] = cy
        work[oc + 2] = cz
        # I_c (local, symmetric) in scratch Rn as full 3x3, then R I_c Rᵀ.
        Il = work[o_x + 21 : o_x + 30]
        Il[0] = p[b + J_IXX]
        Il[4] = p[b + J_IYY]
        Il[8] = p[b + J_IZZ]
        Il[1] = Il[3] = p[b + J_IXY]
        Il[5] = Il[7] = p[b + J_IYZ]
        Il[2] = Il[6] = p[b + J_IXZ]
        T = work[o_x + 30 : o_x + 39]  # T = R I_l
        for r in range(3):
            for c in range(3):
                T[3 * r + c] = (
                    R[3 * r] * Il[c] + R[3 * r + 1] * Il[3 + c] + R[3 * r + 2] * Il[6 + c]
                )
        oi = o_i + _INERTIA * i
        cc = cx * cx + cy * cy + cz * cz
        work[oi] = m
        work[oi + 1] = m * cx
        work[oi + 2] = m * cy
        work[oi + 3] = m * cz
        # (R I_l Rᵀ)[r, c] = Σ_k T[r, k] R[c, k]; plus m (|c|² δ − c cᵀ).
        work[oi + 4] = _rrt(T, R, 0, 0) + m * (cc - cx * cx)
        work[oi + 5] = _rrt(T, R, 1, 1) + m * (cc - cy * cy)
        work[oi + 6] = _rrt(T, R, 2, 2) + m * (cc - cz * cz)
        work[oi + 7] = _rrt(T, R, 0, 1) - m * cx * cy
        work[oi + 8] = _rrt(T, R, 1, 2) - m * cy * cz
        work[oi + 9] = _rrt(T, R, 0, 2) - m * cx * cz


@njit(inline="always")
def _rrt(T, R, r, c):
    return T[3 * r] * R[3 * c] + T[3 * r + 1] * R[3 * c + 1] + T[3 * r + 2] * R[3 * c + 2]


@njit(inline="always")
def _write_axis(work, at, prismatic, zx, zy, zz, ox, oy, oz):
    if prismatic:
        work[at] = 0.0
        work[at + 1] = 0.0
        work[at + 2] = 0.0
        work[at + 3] = zx
        work[at + 4] = zy
        work[at + 5] = zz
    else:
        work[at] = zx
        work[at + 1] = zy
        work[at + 2] = zz
        # linear part at the base origin: o × z
        work[at + 3] = oy * zz - oz * zy
        work[at + 4] = oz * zx - ox * zz
        work[at + 5] = ox * zy - oy * zx


@njit(inline="always")
def _inertia_times(I, oi, w0, w1, w2, v0, v1, v2, out, oo):
    """Spatial inertia (m, h, Ī) at ``I[oi:]`` times the motion vector [w; v]:
    [Ī w + h × v; m v − h × w] into ``out[oo:oo+6]`` (Featherstone eq. 2.63 at the origin)."""
    m = I[oi]
    hx, hy, hz = I[oi + 1], I[oi + 2], I[oi + 3]
    ixx, iyy, izz = I[oi + 4], I[oi + 5], I[oi + 6]
    ixy, iyz, ixz = I[oi + 7], I[oi + 8], I[oi + 9]
    out[oo] = ixx * w0 + ixy * w1 + ixz * w2 + (hy * v2 - hz * v1)
    out[oo + 1] = ixy * w0 + iyy * w1 + iyz * w2 + (hz * v0 - hx * v2)
    out[oo + 2] = ixz * w0 + iyz * w1 + izz * w2 + (hx * v1 - hy * v0)
    out[oo + 3] = m * v0 - (hy * w2 - hz * w1)
    out[oo + 4] = m * v1 - (hz * w0 - hx * w2)
    out[oo + 5] = m * v2 - (hx * w1 - hy * w0)


@njit
def crba(p, M, work):
    """M(q) by the composite rigid-body algorithm (Featherstone Table 6.2), after
    :func:`kinematics`: with composite inertias I^c_i = Σ_{j≥i} I_j (world frame),
    M_ji = S_jᵀ I^c_i S_i for j ≤ i, plus the armature on the diagonal. O(n²)."""
    n = int(p[H_N])
    o_s, o_i, o_f, o_c, o_x = _offsets(n)
    comp = o_x  # 10 numbers of the running composite inertia
    F = o_x + 10  # 6 numbers: I^c_i S_i
    for a in range(_INERTIA):
        work[comp + a] = 0.0
    for i in range(n - 1, -1, -1):
        oi = o_i + _INERTIA * i
        for a in range(_INERTIA):
            work[comp + a] += work[oi + a]
        s = o_s + 6 * i
        _inertia_times(
            work,
            comp,
            work[s],
            work[s + 1],
            work[s + 2],
            work[s + 3],
            work[s + 4],
            work[s + 5],
            work,
            F,
        )
        for j in range(i + 1):
            sj = o_s + 6 * j
            v = 0.0
            for a in range(6):
                v += work[sj + a] * work[F + a]
            M[j, i] = v
            M[i, j] = v
        M[i, i] += p[HEADER + JOINT_BLOCK * i + J_ARMATURE]


@njit
def rnea(p, qdot, qddot, with_gravity, out, work):
    """Inverse dynamics of the rigid chain by the recursive Newton–Euler algorithm
    (Featherstone Table 5.1), after :func:`kinematics`: τ = M_rigid q̈ + C q̇ + G (G only if
    ``with_gravity``), without armature, friction or disturbance. O(n).

    Forward: V_i = V_{i−1} + S_i q̇_i, A_i = A_{i−1} + S_i q̈_i + V_i × S_i q̇_i, A_0 = −[0; g];
    F_i = I_i A_i + V_i ×* I_i V_i. Backward: τ_i = S_iᵀ Σ_{j≥i} F_j.
    """
    n = int(p[H_N])
    o_s, o_i, o_f, o_c, o_x = _offsets(n)
    V = o_x
    A = o_x + 6
    IV = o_x + 12
    acc = o_x + 18
    for a in range(6):
        work[V + a] = 0.0
        work[A + a] = 0.0
    if with_gravity:
        work[A + 3] = -p[H_GX]
        work[A + 4] = -p[H_GY]
        work[A + 5] = -p[H_GZ]
    for i in range(n):
        s = o_s + 6 * i
        qd = qdot[i]
        for a in range(6):
            work[V + a] += work[s + a] * qd
        w0, w1, w2 = work[V], work[V + 1], work[V + 2]
        v0, v1, v2 = work[V + 3], work[V + 4], work[V + 5]
        # V_i × (S_i q̇_i), motion cross product [w × w'; w × v' + v × w'].
        a0, a1, a2 = work[s] * qd, work[s + 1] * qd, work[s + 2] * qd
        b0, b1, b2 = work[s + 3] * qd, work[s + 4] * qd, work[s + 5] * qd
        work[A] += work[s] * qddot[i] + (w1 * a2 - w2 * a1)
        work[A + 1] += work[s + 1] * qddot[i] + (w2 * a0 - w0 * a2)
        work[A + 2] += work[s + 2] * qddot[i] + (w0 * a1 - w1 * a0)
        work[A + 3] += work[s + 3] * qddot[i] + (w1 * b2 - w2 * b1) + (v1 * a2 - v2 * a1)
        work[A + 4] += work[s + 4] * qddot[i] + (w2 * b0 - w0 * b2) + (v2 * a0 - v0 * a2)
        work[A + 5] += work[s + 5] * qddot[i] + (w0 * b1 - w1 * b0) + (v0 * a1 - v1 * a0)
        oi = o_i + _INERTIA * i
        f = o_f + 6 * i
        _inertia_times(
            work,
            oi,
            work[A],
            work[A + 1],
            work[A + 2],
            work[A + 3],
            work[A + 4],
            work[A + 5],
            work,
            f,
        )
        _inertia_times(work, oi, w0, w1, w2, v0, v1, v2, work, IV)
        # V ×* (I V), force cross product [w × n + v × f; w × f].
        n0, n1, n2 = work[IV], work[IV + 1], work[IV + 2]
        f0, f1, f2 = work[IV + 3], work[IV + 4], work[IV + 5]
        work[f] += (w1 * n2 - w2 * n1) + (v1 * f2 - v2 * f1)
        work[f + 1] += (w2 * n0 - w0 * n2) + (v2 * f0 - v0 * f2)
        work[f + 2] += (w0 * n1 - w1 * n0) + (v0 * f1 - v1 * f0)
        work[f + 3] += w1 * f2 - w2 * f1
        work[f + 4] += w2 * f0 - w0 * f2
        work[f + 5] += w0 * f1 - w1 * f0
    for a in range(6):
        work[acc + a] = 0.0
    for i in range(n - 1, -1, -1):
        f = o_f + 6 * i
        s = o_s + 6 * i
        v = 0.0
        for a in range(6):
            work[acc + a] += work[f + a]
            v += work[s + a] * work[acc + a]
        out[i] = v


@njit
def joint_forces(p, qdot, q, out):
    """Add friction F(q̇) and the disturbance d(q, q̇) of every joint to ``out``."""
    n = int(p[H_N])
    vc = p[H_COULOMB_VELOCITY]
    scale = p[H_DIST_SCALE]
    for i in range(n):
        b = HEADER + JOINT_BLOCK * i
        v = qdot[i]
        f = p[b + J_VISCOUS] * v
        sv = math.tanh(v / vc) if vc > 0.0 else (1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0))
        if sv > 0.0:
            f += sv * p[b + J_COULOMB_POS]
        elif sv < 0.0:
            f -= sv * p[b + J_COULOMB_NEG]
        f += scale * (
            p[b + J_DIST_VISCOUS] * v
            + p[b + J_DIST_AMPLITUDE] * math.sin(p[b + J_DIST_FREQUENCY] * q[i])
        )
        out[i] += f


@njit
def mass_matrix(p, q, M, work):
    """M(q) (n, n), symmetric positive definite for physical data (CRBA + armature)."""
    kinematics(p, q, work)
    crba(p, M, work)


@njit
def bias_forces(p, q, qdot, out, work):
    """C(q, q̇) q̇ + G(q) + F(q̇) + d(q, q̇) into ``out`` (n,): all but M q̈ (RNEA with q̈ = 0)."""
    kinematics(p, q, work)
    _bias_after_kinematics(p, q, qdot, out, work)


@njit
def _bias_after_kinematics(p, q, qdot, out, work):
    n = int(p[H_N])
    zero = _zeros(work, n)
    rnea(p, qdot, zero, True, out, work)
    joint_forces(p, qdot, q, out)


@njit
def plant_terms(p, q, qdot, M, bias, work):
    """M(q) and C q̇ + G + F + d sharing one kinematics pass (the step loop's entry)."""
    kinematics(p, q, work)
    crba(p, M, work)
    _bias_after_kinematics(p, q, qdot, bias, work)


@njit
def inverse_dynamics(p, q, qdot, qddot, out, work):
    """τ = M(q) q̈ + C q̇ + G + F + d (RNEA, with the armature term added)."""
    n = int(p[H_N])
    kinematics(p, q, work)
    rnea(p, qdot, qddot, True, out, work)
    for i in range(n):
        out[i] += p[HEADER + JOINT_BLOCK * i + J_ARMATURE] * qddot[i]
    joint_forces(p, qdot, q, out)


@njit
def gravity(p, q, out, work):
    """G(q) (RNEA with q̇ = q̈ = 0)."""
    n = int(p[H_N])
    kinematics(p, q, work)
    zero = _zeros(work, n)
    rnea(p, zero, zero, True, out, work)


@njit
def coriolis_times_qdot(p, q, qdot, out, work):
    """C(q, q̇) q̇ (RNEA without gravity, q̈ = 0)."""
    n = int(p[H_N])
    kinematics(p, q, work)
    zero = _zeros(work, n)
    rnea(p, qdot, zero, False, out, work)


@njit
def potential_energy(p, q, work):
    """U(q) = −Σ m_i g·c_i (for the energy check)."""
    n = int(p[H_N])
    kinematics(p, q, work)
    o_s, o_i, o_f, o_c, o_x = _offsets(n)
    u = 0.0
    for i in range(n):
        m = p[HEADER + JOINT_BLOCK * i + J_M]
        c = o_c + 3 * i
        u -= m * (p[H_GX] * work[c] + p[H_GY] * work[c + 1] + p[H_GZ] * work[c + 2])
    return u


#: The plant contract's step entry (:mod:`aofstsm.family`).
terms = plant_terms


def pack(config):
    """The parameter row of ``config.plant`` (validated values; layout above)."""
    import dataclasses

    import numpy as np

    from aofstsm import values as cfg

    plant = config.plant
    n = len(plant.links)
    links = []
    for i, link in enumerate(plant.links):
        row = dataclasses.asdict(link)
        row["Tc"] = cfg.coulomb_pair(f"plant.links[{i}].Tc", link.Tc)
        links.append(row)
    disturbance = np.stack(
        [
            cfg._per_joint(f"plant.{name}", getattr(plant, name), n)
            for name in ("disturbance_viscous", "disturbance_amplitude", "disturbance_frequency")
        ],
        axis=1,
    )
    return pack_row(
        plant.convention,
        plant.gravity_vector,
        plant.coulomb_velocity,
        plant.disturbance_scale,
        links,
        disturbance,
    )


def with_payload(row, m_p):
    """The row with a point mass ``m_p`` [kg] at the origin of the last link's frame (the tip
    for standard DH; docs/model.md §14): the last link's mass, centre of mass and inertia about
    it change by the parallel-axis theorem,

        m' = m + m_p,   r' = m r / m',   I' = I + m |d|² 1 − m d dᵀ + m_p |r'|² 1 − m_p r' r'ᵀ

    with d = r − r' (the tensor's entries Ixx Iyy Izz Ixy Iyz Ixz as stored)."""
    import numpy as np

    out = row.copy()
    if m_p == 0.0:
        return out
    b = HEADER + JOINT_BLOCK * (int(row[H_N]) - 1)
    m = row[b + J_M]
    r = row[b + J_RX : b + J_RZ + 1]
    m_new = m + m_p
    r_new = m * r / m_new
    d = r - r_new
    shift = m * (d @ d * np.eye(3) - np.outer(d, d))
    shift += m_p * (r_new @ r_new * np.eye(3) - np.outer(r_new, r_new))
    out[b + J_M] = m_new
    out[b + J_RX : b + J_RZ + 1] = r_new
    tensor = ((0, 0), (1, 1), (2, 2), (0, 1), (1, 2), (0, 2))  # Ixx Iyy Izz Ixy Iyz Ixz
    for col, (a, c) in zip(range(J_IXX, J_IXZ + 1), tensor, strict=True):
        out[b + col] += shift[a, c]
    return out
