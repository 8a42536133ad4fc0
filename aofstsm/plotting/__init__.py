"""Figures (floor 5): the house style and the plotters, from results or result objects.

The names of :mod:`aofstsm.plotting.draw` are reachable from here
(``from aofstsm.plotting import ...``) without importing it until one is asked for.
"""

from aofstsm._lazy import forwarding

__getattr__ = forwarding(__name__, "aofstsm.plotting.draw")
