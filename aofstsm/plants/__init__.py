"""Plants: the manipulator being controlled (docs/model.md §1).

Each module here is a member of the plant family, following its contract as
:mod:`aofstsm.family` writes it down (``JOINTS``, ``pack`` or ``PARAMS``, ``terms(p, q, qdot,
M, bias, work)``, ``work_length(n)``): ``two_link``, the paper's arm in closed form, and
``serial``, fixed-base DH arms. The step loop turns ``terms`` into q̈ = M⁻¹ (τ − bias)
(:mod:`aofstsm.kernels.dynamics`'s Cholesky solve) and integrates it by RK4; a user's plant is
a module of its own, named by its path (``plant.kind: my_lab.friction_arm``).
"""

from aofstsm.plants import serial, two_link

#: Name → integer kind used inside the kernels.
PLANT_KINDS = {"two_link": 0, "serial": 1}

__all__ = ["PLANT_KINDS", "serial", "two_link"]
