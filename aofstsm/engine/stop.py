"""Stop requests: SIGINT/SIGTERM while a kernel runs, and the kernel's stop flag.

The batch kernel is compiled with ``nogil=True`` and polls ``FLAG[0]`` every
``STOP_POLL_STEPS`` steps (:mod:`aofstsm.kernels.layout`). The engine runs it in a worker thread
(:func:`run_in_thread`) so that the main thread, which is the only one Python delivers signals
to, stays free to run the handler installed by :func:`signals`: the handler sets the flag and
every running run stops within about a second as ``interrupted``.

A kernel compile cannot be stopped part-way without losing it, so a stop requested while one
runs (:func:`compiling`) waits for it: the first signal then says so at once, in one line. A
second signal while a stop is already pending restores Python's default behaviour and raises
``KeyboardInterrupt`` at once (the escape hatch while, say, the kernel compiles for 40 s); the
sweep runner (:func:`aofstsm.sweep.runner.run_sweep`) turns it into the same stopped sweep.
"""

from __future__ import annotations

import os
import signal
import threading
import time
from contextlib import contextmanager

import numpy as np

#: The process's stop flag, passed to every kernel call (int64, shape (1,)).
FLAG = np.zeros(1, dtype=np.int64)

#: Exit status of a process stopped by a signal, as a shell reports it (128 + signal number).
EXIT_STATUS = {signal.SIGINT: 130, signal.SIGTERM: 143}

#: The one line the first signal prints while a kernel compiles (on its own line: a redrawn
#: progress bar may hold the cursor).
COMPILING_NOTICE = (
    "\naofstsm: {name} while the kernel compiles ({seconds:.0f} s so far): stopping once the "
    "compile ends; press Ctrl-C again to stop now\n"
)

_state = {"depth": 0, "signum": None, "end": None}
#: Start times (time.monotonic) of the compiles running now, in any thread.
_compiles: list[float] = []


class Interrupted(KeyboardInterrupt):
    """A batch stopped by SIGINT/SIGTERM; ``results`` holds every run, finished or interrupted."""

    def __init__(self, signum: int, results=None):
        super().__init__(f"stopped by {signal.Signals(signum).name}")
        self.signum = signum
        self.results = results


def requested() -> int | None:
    """The signal number of a pending stop request, or None."""
    return _state["signum"] if FLAG[0] != 0 else None


def request(signum: int = signal.SIGINT) -> None:
    """Ask every running and later kernel call of this process to stop."""
    _state["signum"] = signum
    FLAG[0] = 1


def on_stop(end) -> None:
    """Say how a stop of this process ends when it comes outside every :func:`signals` block:
    ``end(signum)`` (the batch launcher's kept-rows line and resume command, for a stop in a
    tuning sweeper's own code between two launches); see :func:`stop_end`."""
    _state["end"] = end


def stop_end():
    """The ``end(signum)`` given to :func:`on_stop`, or None."""
    return _state["end"]


@contextmanager
def compiling():
    """Mark a kernel compile (or the wait for a child compiling it) for the signal handler: a
    first signal inside says at once that the stop waits for the compile to end."""
    started = time.monotonic()
    _compiles.append(started)
    try:
        yield
    finally:
        _compiles.remove(started)


def _handler(signum, frame):
    if FLAG[0] != 0:  # the second signal: stop now, whatever is running
        signal.signal(signal.SIGINT, signal.default_int_handler)
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        raise KeyboardInterrupt
    request(signum)
    if _compiles:
        seconds = time.monotonic() - min(_compiles)
        text = COMPILING_NOTICE.format(name=signal.Signals(signum).name, seconds=seconds)
        # Straight to the descriptor: the handler may run inside a write to sys.stderr, and a
        # buffered stream refuses a reentrant call.
        try:
            os.write(2, text.encode())
        except OSError:
            pass  # no stderr: the stop goes on all the same


@contextmanager
def signals():
    """Turn SIGINT/SIGTERM into stop requests inside the block (re-entrant; main thread only);
    yields whether this block is the outermost one.

    The outermost block clears the flag when it starts and restores the previous handlers when
    it ends; the flag stays readable (:func:`requested`) until the next outermost block starts.
    """
    main = threading.current_thread() is threading.main_thread()
    outermost = _state["depth"] == 0
    previous = {}
    if outermost:
        FLAG[0] = 0
        _state["signum"] = None
        if main:
            for sig in (signal.SIGINT, signal.SIGTERM):
                previous[sig] = signal.signal(sig, _handler)
    _state["depth"] += 1
    try:
        yield outermost
    finally:
        _state["depth"] -= 1
        for sig, old in previous.items():
            signal.signal(sig, old)


#: The :func:`signals` block :func:`hold` entered, until :func:`release`.
_held: list = []


def hold() -> None:
    """Keep SIGINT/SIGTERM stop requests from now until :func:`release` (main thread only):
    the launches of a sweep run by a sweeper the project does not own (``hydra/sweeper=optuna``)
    are separate blocks, and between them a signal would otherwise raise ``KeyboardInterrupt``
    anywhere in the sweeper's code, where it can be lost (a finalizer reports and drops it). Held,
    it is a request that the next launch, or the command's end, acts on."""
    if not _held and threading.current_thread() is threading.main_thread():
        block = signals()
        block.__enter__()
        _held.append(block)


def release() -> None:
    """End the block :func:`hold` entered (the previous handlers are back); no-op without one."""
    while _held:
        _held.pop().__exit__(None, None, None)


def run_in_thread(func, *args):
    """``func(*args)`` in a worker thread, the calling thread waiting in short joins (so that
    it runs signal handlers meanwhile); returns its value or raises its exception."""
    box: dict = {}

    def target():
        try:
            box["value"] = func(*args)
        except BaseException as err:  # handed to the caller below
            box["error"] = err

    worker = threading.Thread(target=target, name="aofstsm-kernel", daemon=True)
    worker.start()
    try:
        while worker.is_alive():
            worker.join(0.05)
    except BaseException:
        # A second Ctrl-C: ask the kernel to stop and wait the short time it needs, so that no
        # thread is left writing into arrays the caller is about to drop.
        FLAG[0] = 1
        worker.join(5.0)
        raise
    if "error" in box:
        raise box["error"]
    return box.get("value")
