"""Plants: the manipulator being controlled (SPEC §1).

The family's contract, written once. Every plant kind provides, for a float64 parameter row ``p``
and joint vectors of length n:

- ``mass_matrix(p, q, M)``: writes M(q), shape (n, n), symmetric positive definite;
- ``bias_forces(p, q, qdot, out, work)``: writes C(q, q̇) q̇ + G(q) + d, shape (n,);

and the step loop turns them into q̈ = M⁻¹ (τ − bias) with :func:`aofstsm.kernels.dynamics`.
Kinds are selected with an integer (``PLANT_KINDS``) so that Numba's cache stays valid.
"""

from aofstsm.plants import two_link

#: Name → integer kind used inside the kernels.
PLANT_KINDS = {"two_link": 0}

__all__ = ["PLANT_KINDS", "two_link"]
