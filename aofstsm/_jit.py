"""One place for Numba's compilation flags.

Every kernel in the package is decorated with :func:`njit` from here,
so the caching and floating-point policy is set once. ``fastmath`` stays off: the GL sums and the
differentiator's fractional powers must be reproducible to the bit across runs and batch sizes.
"""

from __future__ import annotations

import numba

CACHE = True
FASTMATH = False

#: Keyword arguments shared by every kernel.
JIT_OPTIONS = {"cache": CACHE, "fastmath": FASTMATH, "error_model": "numpy", "nogil": True}


def njit(*args, **kwargs):
    """``numba.njit`` with the package's flags (see module docstring)."""
    options = dict(JIT_OPTIONS)
    options.update(kwargs)
    if args and callable(args[0]):
        return numba.njit(**options)(args[0])
    return numba.njit(*args, **options)

