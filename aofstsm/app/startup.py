"""What the user sees before the kernel is ready: one line per kernel that must compile, with
the reason.

A cold compile of a member set's kernel takes about 10–15 s on a 2-core x86-64 machine
(``python -m benchmarks.coldstart``, benchmarks/README.md) and longer under load; without a word
first, the command looks hung. A study runs many parts on a few kernels: each kernel is
announced once, when it is about to compile, never for a part whose kernel is ready.
"""

from __future__ import annotations

import json

#: Shown before a compile, after the reason (the README's measured times, with margin for a
#: loaded machine).
COMPILE_NOTICE = (
    "compiling the simulation kernel ({reason}): about 10-60 s; later runs load it from the "
    "cache in under a second"
)

#: The reasons a kernel compiles (``compile_reason``).
REASONS = {
    "empty": "empty cache: the first run on this machine",
    "changed": "code changed since this member set last compiled",
    "new": "new member set",
    "uncached": "no kernel directory: compiled in memory for this process only",
}

#: Kernels already announced in this process.
_announced: set = set()


def kernel_is_cached(config=None) -> bool:
    """Whether Numba's on-disk cache holds the kernel of ``config``'s members (default: the
    paper run's) for the current sources.

    Reads the cache's index the way Numba does (its source stamp must match); any doubt
    counts as "not cached", which at worst prints the notice once too often.
    """
    return compile_reason(config) is None


def _kernels_of(configs) -> list:
    """The kernels a call of ``configs`` will use, as :func:`aofstsm.simulate_batch` picks
    them: one cover per fixed choice (trajectory, plant, memory, ...) of the call, or one this
    process compiled or planned (a study's parts share their kernels)."""
    from aofstsm.config import tree as cfg
    from aofstsm.engine import run as engine
    from aofstsm.kernels import codegen

    configs = [cfg.RunConfig() if c is None else c for c in configs]
    union = engine.union_members(configs)
    out = []
    for c in configs:
        m = engine.members(c)
        kernel = codegen.loaded_cover(union[m.fixed()])
        if kernel not in out:
            out.append(kernel)
    return out


def compile_reason(config=None, kernel=None) -> str | None:
    """Why the kernel of ``config`` (or ``kernel``, a member set) must compile before it runs,
    one of :data:`REASONS`' values; ``None`` when it is ready (compiled in this process or in
    Numba's cache for the current code)."""

    from aofstsm.kernels import cache, codegen

    try:
        if kernel is None:  # the config's own member set
            from aofstsm.config import tree as cfg
            from aofstsm.engine import run as engine

            kernel = engine.members(cfg.RunConfig() if config is None else config)
        if codegen.is_cached(kernel):
            return None
        name, path = codegen.write_source(kernel)
    except Exception:  # a member that cannot be resolved: validation will say why
        return REASONS["new"]
    if path is None:
        return REASONS["uncached"]
    wanted = codegen.header_choices(kernel)  # as the module's first line records them
    others = [p for p in path.parent.glob(cache.KERNEL_GLOB + ".py") if p.stem != name]
    if not others:
        return REASONS["empty"]
    for other in others:
        try:
            with open(other, encoding="utf-8") as fh:
                first = fh.readline()
            if first.startswith(codegen.HEADER) and json.loads(
                first[len(codegen.HEADER) :]
            ) == json.loads(json.dumps(wanted)):
                return REASONS["changed"]
        except (OSError, UnicodeDecodeError, ValueError):
            continue
    return REASONS["new"]


def announce_compile(out=print, config=None, configs=None) -> None:
    """Print :data:`COMPILE_NOTICE` once per kernel that must compile before ``config`` (or
    the call of ``configs``) runs, with its reason (:func:`compile_reason`)."""
    try:
        kernels = _kernels_of([config] if configs is None else list(configs))
    except Exception:  # a member that cannot be resolved: validation will say why
        return
    for kernel in kernels:
        if kernel in _announced:
            continue
        reason = compile_reason(kernel=kernel)
        if reason is not None:
            _announced.add(kernel)
            out(COMPILE_NOTICE.format(reason=reason))


def ready_line(info) -> str:
    """The line after the kernel is ready: how long it took and whence it came."""
    return f"kernel ready in {info.seconds:.2f} s ({'cache' if info.from_cache else 'compiled'})"
