"""One place for Numba's compilation flags.

Every kernel in the package is decorated with :func:`njit` from here,
so the caching and floating-point policy is set once. ``fastmath`` stays off: the GL sums and the
differentiator's fractional powers must be reproducible to the bit across runs and batch sizes.
"""

from __future__ import annotations

import types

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


def pure_python(dispatcher):
    """The Python function behind a jitted one, calling the Python functions behind the jitted
    functions it calls: for a one-off evaluation (validation's M(q0) of a serial arm) that
    should not wait seconds for Numba to compile code it would run once."""
    func = dispatcher.py_func
    names = {
        name: pure_python(value)
        for name, value in func.__globals__.items()
        if isinstance(value, numba.core.registry.CPUDispatcher) and name in func.__code__.co_names
    }
    if not names:
        return func
    scope = {**func.__globals__, **names}
    return types.FunctionType(
        func.__code__, scope, func.__name__, func.__defaults__, func.__closure__
    )
