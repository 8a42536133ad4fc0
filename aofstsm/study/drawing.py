"""A study's figures, drawn in a worker process while the study goes on.

Drawing and saving a figure (PNG and PDF, constrained layout, 1e4-sample time series) takes
about 1 s; the paper study draws 17, about half its run time once its kernels are cached.
Inside :func:`figure_worker` (the CLI's study with parts), :func:`draw` hands each figure to a
worker process and returns at once with the paths the figure will have; the block's end waits
for every figure and raises the first drawing error. A worker that dies (SIGKILL, as the OOM
killer sends) costs no figure: those it had not delivered are drawn in this process, and one
line through ``log`` names them and why. Outside it, :func:`draw` draws in-process. The
workers start when the block opens, each importing what drawing needs as its first task, so a
study that opens the block before reading its parts has them ready for its first figure.
The workers are *spawned*, so the main module is imported again in them: the CLI's is guarded,
a user's script calling :func:`aofstsm.study.run_study` with ``figure_workers`` must guard its
top level with ``if __name__ == "__main__":`` (as multiprocessing requires). A machine with one
core draws in-process.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from contextlib import contextmanager
from pathlib import Path

_state: dict = {"pool": None, "futures": [], "procs": {}, "redrawn": []}


def _figure(kind: str, *args) -> list[Path]:
    from aofstsm.study import figures

    return getattr(figures, kind)(*args)


def _warm() -> None:
    """A worker's first task: import what drawing needs (about 2 s of matplotlib and the
    package), while the study is still being read, before the first figure comes."""
    from aofstsm.study import figures  # noqa: F401


def draw(kind: str, *args, path: Path) -> list[Path]:
    """``aofstsm.study.figures.<kind>(*args)``, which saves the figure at ``path`` (PNG + PDF);
    returns the files it writes (or will have written by the end of :func:`figure_worker`)."""
    pool = _state["pool"]
    if pool is None:
        return _figure(kind, *args)
    files = [path.with_suffix(".png"), path.with_suffix(".pdf")]
    try:
        future = pool.submit(_figure, kind, *args)
    except BrokenProcessPool:  # a worker died before: this one is drawn here, now
        _state["redrawn"].append(path.with_suffix(".png").stem)
        return _figure(kind, *args)
    # The worker processes, kept to say how one died (the pool forgets them once broken).
    _state["procs"].update(getattr(pool, "_processes", None) or {})
    _state["futures"].append((future, files, kind, args))
    return files


def _how_they_died(procs) -> str:
    causes = []
    for p in procs.values():
        code = p.exitcode
        if code is not None and code < 0:
            causes.append(f"pid {p.pid} killed by {signal.Signals(-code).name}")
        elif code:
            causes.append(f"pid {p.pid} exited with status {code}")
    return ", ".join(causes) or "a worker process ended abruptly"


def check_workers(workers) -> None:
    """Refuse a ``figure_workers`` that is not a count (before any work starts)."""
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 0:
        raise ValueError(f"figure_workers = {workers!r} is not allowed: an integer >= 0")


@contextmanager
def figure_worker(workers: int = 2, log=print):
    """Within the block, :func:`draw` draws in up to ``workers`` worker processes (at most one
    per core; 0: in-process). Re-entrant: an inner block uses the outer one's workers.

    A figure whose worker died is drawn in this process at the block's end, and ``log`` gets
    one line naming the figures so drawn and how the worker ended."""
    check_workers(workers)
    cores = os.cpu_count() or 1
    if _state["pool"] is not None or workers < 1 or cores < 2:
        yield
        return
    workers = min(workers, cores)
    # spawn, not fork: this process holds threads (the kernel's, the compile launcher's).
    pool = ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"))
    _state.update(pool=pool, futures=[], procs={}, redrawn=[])
    for _ in range(workers):  # each submit with no idle worker starts one
        pool.submit(_warm)
    try:
        yield
        futures: list[tuple[Future, list[Path], str, tuple]] = _state["futures"]
        redrawn = _state["redrawn"]
        for future, files, kind, args in futures:
            try:
                written = future.result()
            except BrokenProcessPool:
                written = _figure(kind, *args)
                redrawn.append(files[0].stem)
            if [Path(f) for f in written] != files:
                raise RuntimeError(f"a figure wrote {written}, not the files announced: {files}")
        if redrawn:
            log(
                f"figure worker died ({_how_they_died(_state['procs'])}): drawn in this "
                f"process instead: {', '.join(redrawn)}"
            )
    finally:
        _state["pool"] = None
        pool.shutdown(wait=True, cancel_futures=True)
