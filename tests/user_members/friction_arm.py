"""A user's plant, outside the package: the paper's 2-link arm plus joint friction.

    M(q) q̈ + C(q, q̇) q̇ + G(q) + d + F(q̇) = τ,   F_i(q̇_i) = fv_i q̇_i + fc_i tanh(q̇_i / vc)

M, C, G and d are the built-in ``two_link`` plant's (docs/model.md §1), from its own parameters
declared here; the friction law is in the helper module ``friction_law``. Use it as
``plant.kind: user_members.friction_arm`` with ``plant.params.fv`` etc.
"""

from numba import njit
from user_members.friction_law import friction

from aofstsm.family import Param, indices, width
from aofstsm.plants import two_link

JOINTS = 2
LABEL = "friction arm"
# The first nine, one number per run, are the two_link row's layout (p[0] … p[8]).
PARAMS = (
    Param("m1", 0.1, low=0.0, per_joint=False, doc="link 1 mass [kg]"),
    Param("m2", 0.1, low=0.0, per_joint=False, doc="link 2 mass [kg]"),
    Param("I1", 0.1, low=0.0, low_open=False, per_joint=False, doc="link 1 inertia [kg m²]"),
    Param("I2", 5.0, low=0.0, low_open=False, per_joint=False, doc="link 2 inertia [kg m²]"),
    Param("l1", 1.0, low=0.0, per_joint=False, doc="link 1 length [m]"),
    Param("l2", 0.85, low=0.0, per_joint=False, doc="link 2 length [m]"),
    Param("g", 9.81, low=0.0, low_open=False, per_joint=False, doc="gravity [m/s²]"),
    Param("gravity_as_printed", False, per_joint=False, doc="the paper's cos q2 in G1"),
    Param("disturbance_scale", 1.0, per_joint=False, doc="multiplies the paper's d"),
    Param("fv", 0.5, low=0.0, low_open=False, doc="viscous friction [N m s/rad]"),
    Param("fc", 0.2, low=0.0, low_open=False, doc="Coulomb friction [N m]"),
    Param("vc", 0.05, low=0.0, per_joint=False, doc="tanh smoothing velocity [rad/s]"),
)
P = width(PARAMS)
FV, FC, VC = (indices(PARAMS)[k] for k in ("fv", "fc", "vc"))


@njit
def work_length(n):
    return two_link.work_length(n)


@njit(inline="always")
def terms(p, q, qdot, M, bias, work):
    two_link.terms(p, q, qdot, M, bias, work)
    for i in range(JOINTS):
        bias[i] += friction(p[i * P + FV], p[i * P + FC], p[VC], qdot[i])
