"""Compile the kernels a process will need in parallel, each in a child process.

Each member set's kernel compiles on one core (LLVM does not spread one function over cores),
5–8 s cold on a 2-core x86-64 machine, and a study or a sweep over plants, trajectories or
memory kinds needs several. When a process knows them up front (a study plans its kernels,
:func:`aofstsm.engine.run.plan_kernels`; a batch over several member sets), :func:`start`
launches one child per uncached kernel but the first (compiled here, as it is needed first), as
many at a time as there are cores but one: each compiles its kernel into Numba's on-disk cache
and exits, while this process goes on composing, validating and running what is ready.
:func:`wait` (called before a kernel's first use) waits for its child; the kernel then loads
from the cache. While this process waits, its core is idle: one more child may start meanwhile
(the next kernel queued), so that every core compiles. A child that fails costs nothing but its
time: the kernel compiles here as it would have without it.

A study with parts takes seconds to expand (Hydra composes every part's runs) before it knows
its kernels, and this process has none to compile meanwhile: a kernel whose cover the parts
expanded so far agree on starts in a child then (``start(..., first_here=False)``, from
:func:`aofstsm.engine.run.foresee_kernels`); once the study is planned whole, :func:`keep_only`
stops such a child if a later part widened its cover.

Only the package's own members are compiled this way: a user's member may live where a child
process cannot import it (a test module, ``__main__``), so its kernel compiles in-process.
Set ``AOFSTSM_PRECOMPILE=0`` to compile everything in-process.

Child: ``python -c`` :data:`CHILD` ``FILE`` (FILE: a pickled ``(Members, RunConfig)``).
"""

from __future__ import annotations

import atexit
import contextlib
import os
import pickle
import subprocess
import sys
import tempfile
import threading

from aofstsm import family
from aofstsm.kernels import codegen

#: The child's program: compile (and so cache) the kernel of the pickled members and config.
CHILD = (
    "import pickle, sys; from aofstsm.engine.run import ensure_compiled; "
    "members, config = pickle.load(open(sys.argv[1], 'rb')); ensure_compiled(config, members)"
)

_lock = threading.Lock()
_jobs: dict[codegen.Members, dict] = {}
_queue: list[codegen.Members] = []
#: Children running now, and how many may run: the cores but one, and one more while this
#: process waits for a child (:func:`wait`). Guarded by ``_slots``.
_slots = threading.Condition(_lock)
_running = {"children": 0, "waiting": 0}


def _limit() -> int:
    cores = os.cpu_count() or 1
    return max(1, cores - 1) + (1 if _running["waiting"] else 0)


def enabled() -> bool:
    """Children help only with a kernel directory: a kernel compiled in memory (none usable)
    cannot be handed over."""
    return (
        os.environ.get("AOFSTSM_PRECOMPILE", "1") != "0"
        and (os.cpu_count() or 1) > 1
        and codegen.kernel_dir() is not None
    )


def _own(members: codegen.Members) -> bool:
    """Whether every member is one of the package's (importable by any child process)."""
    for f in family.FAMILIES:
        names = getattr(members, f)
        for name in (names,) if isinstance(names, str) else names:
            if not family.module_name(f, name).startswith("aofstsm."):
                return False
    return True


def start(kernels: dict, *, first_here: bool = True) -> int:
    """Compile ``kernels`` ({Members: a RunConfig it runs}, in the order they will be needed) in
    child processes, those not yet in Numba's cache or with a child, but the first, which this
    process compiles itself when it needs it (``first_here=False``: that one too, as while
    a study is still being expanded and this process has no kernel to compile yet); returns
    how many were queued."""
    if not enabled():
        return 0
    first = next(iter(kernels), None) if first_here else None
    todo = [
        (m, c)
        for m, c in kernels.items()
        # The first is needed first: it compiles here, at once, while the children take the
        # rest.
        if m != first and m not in _jobs and _own(m) and not codegen.is_cached(m)
    ]
    if not todo:
        return 0
    with _lock:
        for members, config in todo:
            codegen.write_source(members)  # stamped once, before any child reads it
            _jobs[members] = {
                "members": members,
                "config": config,
                "process": None,
                "done": threading.Event(),
                # Started before its study was planned whole (``first_here=False``): stopped
                # by :func:`keep_only` unless the plan holds it.
                "ahead": not first_here,
            }
            _queue.append(members)
    threading.Thread(target=_launch, name="aofstsm-precompile", daemon=True).start()
    return len(todo)


def _launch() -> None:
    """Run the queued children, at most one per core but one at a time (the other core is this
    process's, compiling or running what it needs now; one more while it waits, :func:`wait`)."""
    while True:
        with _slots:
            while _queue and _running["children"] >= _limit():
                _slots.wait()
            if not _queue:
                return
            members = _queue.pop(0)
            job = _jobs[members]
            _running["children"] += 1
        threading.Thread(target=_run_child, args=(job,), daemon=True).start()


def _run_child(job: dict) -> None:
    path = None
    try:
        fd, path = tempfile.mkstemp(prefix="aofstsm-precompile-", suffix=".pkl")
        with os.fdopen(fd, "wb") as fh:
            pickle.dump((job["members"], job["config"]), fh)
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join(p or os.getcwd() for p in sys.path)
        env["AOFSTSM_PRECOMPILE"] = "0"
        with _lock:
            job["process"] = subprocess.Popen(
                [sys.executable, "-c", CHILD, path],
                env=env,
                stdin=subprocess.DEVNULL,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
            )
        job["process"].wait()
    except OSError:
        pass  # no child: the kernel compiles in-process
    finally:
        if path is not None:
            with contextlib.suppress(OSError):
                os.unlink(path)
        job["done"].set()
        with _slots:
            _running["children"] -= 1
            _slots.notify_all()


def keep_only(kernels) -> None:
    """Stop every child started ahead (``start(..., first_here=False)``) whose kernel is not in
    ``kernels``, the plan: a cover a later part of the study widened is not used, and its core
    is wanted for the kernels that will be."""
    keep = set(kernels)
    with _slots:
        for members, job in _jobs.items():
            if not job["ahead"] or job["done"].is_set():
                continue
            if members in keep:
                job["ahead"] = False  # planned now: a later, smaller plan leaves it alone
                continue
            if members in _queue:
                _queue.remove(members)
                job["done"].set()
            elif job["process"] is not None and job["process"].poll() is None:
                # Numba writes each cache file to a temporary and renames it: a killed child
                # leaves the file whole or absent (and at worst a stray temporary).
                job["process"].kill()


def wait(members: codegen.Members) -> None:
    """Wait until the child compiling ``members`` (if any) has finished; a kernel still queued
    is taken off the queue (it compiles in-process now, as soon as it is needed)."""
    with _slots:
        job = _jobs.get(members)
        if job is None:
            return
        if members in _queue:
            _queue.remove(members)
            job["done"].set()
        if job["done"].is_set():
            return
        _running["waiting"] += 1  # this core idles now: the next queued kernel may start
        _slots.notify_all()
    try:
        job["done"].wait()
    finally:
        with _slots:
            _running["waiting"] -= 1


@atexit.register
def _stop_children() -> None:
    for job in list(_jobs.values()):
        process = job.get("process")
        if process is not None and process.poll() is None:
            process.kill()
