"""What the user sees before the kernel is ready: one line when it must compile first.

A cold compile of the fused kernel takes 30–40 s on a 2-core x86-64 machine (README) and
longer under load; without a word first, the command looks hung.
"""

from __future__ import annotations

#: Shown before a compile (the README's measured 30–40 s, with margin for a loaded machine).
COMPILE_NOTICE = (
    "compiling the simulation kernel (first run on this machine, or after an update): "
    "about 30-70 s; later runs load it from Numba's cache in under a second"
)


def kernel_is_cached() -> bool:
    """Whether Numba's on-disk cache holds a kernel for the current sources.

    Reads the cache's index the way Numba does (its source stamp must match); any doubt
    counts as "not cached", which at worst prints the notice once too often.
    """
    from aofstsm import engine
    from aofstsm.kernels.loop import run_batch

    if engine._compile_info is not None:
        return True
    try:
        return bool(run_batch._cache._cache_file._load_index())
    except Exception:  # a Numba without this layout: say it may compile
        return False


def announce_compile(out=print) -> None:
    """Print :data:`COMPILE_NOTICE` if the next :func:`aofstsm.ensure_compiled` will compile."""
    if not kernel_is_cached():
        out(COMPILE_NOTICE)


def ready_line(info) -> str:
    """The line after the kernel is ready: how long it took and whence it came."""
    return f"kernel ready in {info.seconds:.2f} s ({'cache' if info.from_cache else 'compiled'})"
