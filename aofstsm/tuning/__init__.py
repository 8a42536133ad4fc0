"""Tuning (floor 5): Optuna's ask/tell at batch-kernel speed, objectives and samplers.

The names of :mod:`aofstsm.tuning.search` are reachable from here
(``from aofstsm.tuning import ...``) without importing it until one is asked for.
"""

from aofstsm._lazy import forwarding

__getattr__ = forwarding(__name__, "aofstsm.tuning.search")
