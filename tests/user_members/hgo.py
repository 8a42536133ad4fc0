"""A user's observer, outside the package: a high-gain observer of q, q̇, q̈ from q.

Per joint, from the sample y = q + noise, with z = (q̂, q̂̇, q̂̈) and e = y − z0::

    ż0 = z1 + (a1 / ε) e,   ż1 = z2 + (a2 / ε²) e,   ż2 = (a3 / ε³) e

(explicit Euler at the control period h; a1, a2, a3 = 3, 3, 1 put the error's poles at −1/ε,
thrice). Use it as ``observer.feedback: user_members.hgo`` with ``observer.params.eps`` etc.
"""

from numba import njit

from aofstsm.family import Param, indices

LABEL = "HGO"
STATE_SIZE = 3
PARAMS = (
    Param("eps", 0.02, low=0.0, doc="ε [s]: the smaller, the faster (and the noisier)"),
    Param("a1", 3.0, low=0.0),
    Param("a2", 3.0, low=0.0),
    Param("a3", 1.0, low=0.0),
)
EPS, A1, A2, A3 = (indices(PARAMS)[k] for k in ("eps", "a1", "a2", "a3"))


@njit(inline="always")
def init(p, state, y_i, qdot_i):
    state[0] = y_i
    state[1] = 0.0
    state[2] = 0.0


@njit(inline="always")
def estimate(p, state, y_i, qdot_i, h):
    return state[0], state[1], state[2]


@njit(inline="always")
def advance(p, state, y_i, h):
    eps = p[EPS]
    e = y_i - state[0]
    z0 = state[0] + h * (state[1] + p[A1] / eps * e)
    z1 = state[1] + h * (state[2] + p[A2] / (eps * eps) * e)
    state[2] += h * p[A3] / (eps * eps * eps) * e
    state[0] = z0
    state[1] = z1
