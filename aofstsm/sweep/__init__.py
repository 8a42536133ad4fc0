"""Sweeps (floor 5): jobs to kernel calls to rows, on local or Ray executors.

The names of :mod:`aofstsm.sweep.runner` are reachable from here
(``from aofstsm.sweep import ...``) without importing it until one is asked for.
"""

from aofstsm._lazy import forwarding

__getattr__ = forwarding(__name__, "aofstsm.sweep.runner")
