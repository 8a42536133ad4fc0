"""Plants: the manipulator being controlled (docs/model.md §1).

The family's contract, written once. Every plant kind provides, for a float64 parameter row ``p``
and joint vectors of length n:

- ``mass_matrix(p, q, M)`` (``two_link``) or ``mass_matrix(p, q, M, work)`` (``serial``):
  writes M(q), shape (n, n), symmetric positive definite;
- ``bias_forces(p, q, qdot, out, work)``: writes C(q, q̇) q̇ + G(q) + d (+ friction), shape (n,);
- ``work`` is float scratch of length ``kernels.dynamics.plant_work_length(kind, n)``, allocated
  once per run;

and the step loop turns them into q̈ = M⁻¹ (τ − bias) with :func:`aofstsm.kernels.dynamics`.
Kinds are selected with an integer (``PLANT_KINDS``) so that Numba's cache stays valid.
"""

from aofstsm.plants import serial, two_link

#: Name → integer kind used inside the kernels.
PLANT_KINDS = {"two_link": 0, "serial": 1}

__all__ = ["PLANT_KINDS", "serial", "two_link"]
