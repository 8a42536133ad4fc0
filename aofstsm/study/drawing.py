"""A study's figures, drawn in a worker process while the study goes on.

Drawing and saving a figure (PNG and PDF, constrained layout, 1e4-sample time series) takes
about 1 s; the paper study draws 17, about half its run time once its kernels are cached.
Inside :func:`figure_worker` (the CLI's study with parts), :func:`draw` hands each figure to a
worker process and returns at once with the paths the figure will have; the block's end waits
for every figure and raises the first drawing error. Outside it, :func:`draw` draws in-process.
The workers are *spawned*, so the main module is imported again in them: the CLI's is guarded,
a user's script calling :func:`aofstsm.study.run_study` with ``figure_workers`` must guard its
top level with ``if __name__ == "__main__":`` (as multiprocessing requires). A machine with one
core draws in-process.
"""

from __future__ import annotations

import multiprocessing
import os
from concurrent.futures import Future, ProcessPoolExecutor
from contextlib import contextmanager
from pathlib import Path

_state: dict = {"pool": None, "futures": []}


def _figure(kind: str, *args) -> list[Path]:
    from aofstsm.study import figures

    return getattr(figures, kind)(*args)


def draw(kind: str, *args, path: Path) -> list[Path]:
    """``aofstsm.study.figures.<kind>(*args)``, which saves the figure at ``path`` (PNG + PDF);
    returns the files it writes (or will have written by the end of :func:`figure_worker`)."""
    pool = _state["pool"]
    if pool is None:
        return _figure(kind, *args)
    files = [path.with_suffix(".png"), path.with_suffix(".pdf")]
    _state["futures"].append((pool.submit(_figure, kind, *args), files))
    return files


def check_workers(workers) -> None:
    """Refuse a ``figure_workers`` that is not a count (before any work starts)."""
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 0:
        raise ValueError(f"figure_workers = {workers!r} is not allowed: an integer >= 0")


@contextmanager
def figure_worker(workers: int = 2):
    """Within the block, :func:`draw` draws in up to ``workers`` worker processes (at most one
    per core; 0: in-process). Re-entrant: an inner block uses the outer one's workers."""
    check_workers(workers)
    cores = os.cpu_count() or 1
    if _state["pool"] is not None or workers < 1 or cores < 2:
        yield
        return
    workers = min(workers, cores)
    # spawn, not fork: this process holds threads (the kernel's, the compile launcher's).
    pool = ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"))
    _state["pool"], _state["futures"] = pool, []
    try:
        yield
        futures: list[tuple[Future, list[Path]]] = _state["futures"]
        for future, files in futures:
            written = future.result()
            if [Path(f) for f in written] != files:
                raise RuntimeError(f"a figure wrote {written}, not the files announced: {files}")
    finally:
        _state["pool"] = None
        pool.shutdown(wait=True, cancel_futures=True)
