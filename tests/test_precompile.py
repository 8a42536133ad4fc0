"""Kernels planned up front compile in child processes and load from the cache here
(aofstsm.kernels.precompile), in a fresh process with an empty cache, as a new install would."""

import json
import os
import signal
import subprocess
import sys

import pytest

SCRIPT = r"""
import json, sys, tempfile
from aofstsm import RunConfig, simulate_batch
from aofstsm.engine import run as engine
from aofstsm.kernels import precompile
from aofstsm.kernels import codegen
from aofstsm.sweep.runner import Job, run_sweep
if sys.argv[1] == "fail":
    precompile.CHILD = "import sys; sys.exit(3)"
soe = RunConfig(T=0.05)
window = soe.replace(**{"memory.kind": "window"})
if sys.argv[1] == "sweep":  # the sweep plans its kernels itself
    report = run_sweep([Job(0, [], config=soe), Job(1, [], config=window)], tempfile.mkdtemp(),
                       progress="off")
    batch = [type("R", (), {"status": s})() for s in ("ok",) * report.ok]
elif sys.argv[1] == "cli":  # a --multirun through the batch launcher, in this process
    from aofstsm.cli import main
    from aofstsm.results.read import load
    sweep_dir = tempfile.mkdtemp()
    sys.argv = ["aofstsm", "-m", "memory.kind=soe,window", "T=0.05", "output=summary",
                f"hydra.sweep.dir={sweep_dir}"]
    try:
        main()
    except SystemExit as exit:
        assert not exit.code, exit.code
    batch = [type("R", (), {"status": s})() for s in load(sweep_dir)["status"]]
else:
    engine.plan_kernels([soe, window])
    batch = simulate_batch([soe, window])
jobs = {m.memory: j for m, j in precompile._jobs.items()}
child = jobs[1]
child["done"].wait()
window_kernel = codegen.loaded_cover(engine.members(window))
print(json.dumps(dict(
    queued=sorted(jobs),
    status=[r.status for r in batch],
    child_rc=child["process"].returncode,
    window_from_cache=engine._compile_info[window_kernel].from_cache,
    soe_from_cache=engine._compile_info[codegen.loaded_cover(engine.members(soe))].from_cache,
)))
"""


def _run(tmp_path, mode, script=SCRIPT):
    """``script`` in a fresh process with an empty cache, precompile on; its last line's JSON."""
    env = dict(
        os.environ,
        NUMBA_CACHE_DIR=str(tmp_path / "numba"),
        AOFSTSM_KERNEL_DIR=str(tmp_path / "kernels"),
        AOFSTSM_PRECOMPILE="1",
    )
    proc = subprocess.run(
        [sys.executable, "-c", script, mode], env=env, capture_output=True, text=True, timeout=600
    )
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout.strip().splitlines()[-1])


@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="one core: everything compiles in-process")
def test_the_second_planned_kernel_compiles_in_a_child_and_loads_from_the_cache(tmp_path):
    out = _run(tmp_path, "ok")
    # The first kernel (SOE) is needed first and compiles here; the window one in a child.
    assert out["queued"] == [1]
    assert out["child_rc"] == 0
    assert out["soe_from_cache"] is False and out["window_from_cache"] is True
    assert out["status"] == ["ok", "ok"]


@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="one core: everything compiles in-process")
def test_a_child_that_fails_costs_only_its_time(tmp_path):
    out = _run(tmp_path, "fail")
    assert out["queued"] == [1] and out["child_rc"] == 3
    assert out["window_from_cache"] is False  # compiled here instead
    assert out["status"] == ["ok", "ok"]


@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="one core: everything compiles in-process")
@pytest.mark.parametrize("how", ["sweep", "cli"])
def test_a_sweep_over_member_sets_compiles_them_in_parallel(tmp_path, how):
    out = _run(tmp_path, how)
    assert out["queued"] == [1] and out["child_rc"] == 0
    assert out["window_from_cache"] is True
    assert out["status"] == ["ok", "ok"]


def test_a_wait_for_a_child_lets_the_next_queued_kernel_start_on_the_idle_core(monkeypatch):
    # Two cores: one child at a time while this process works, a second one while it waits for
    # the first (its own core idles then), none beyond that.
    import threading
    import time

    from aofstsm.kernels import precompile

    monkeypatch.setattr(precompile.os, "cpu_count", lambda: 2)
    monkeypatch.setattr(precompile, "CHILD", "import time; time.sleep(1.5)")
    monkeypatch.setattr(precompile, "_jobs", {})
    monkeypatch.setattr(precompile, "_queue", [])
    monkeypatch.setattr(precompile, "_running", {"children": 0, "waiting": 0})
    for name in ("a", "b", "c"):
        precompile._jobs[name] = {
            "members": name, "config": None, "process": None, "done": threading.Event()
        }  # fmt: skip
        precompile._queue.append(name)
    threading.Thread(target=precompile._launch, daemon=True).start()
    time.sleep(0.5)
    assert precompile._running["children"] == 1  # "a" alone: this process has the other core
    assert precompile._queue == ["b", "c"]
    waiter = threading.Thread(target=precompile.wait, args=("a",), daemon=True)
    waiter.start()
    time.sleep(0.5)
    assert precompile._running["children"] == 2  # "b" started on the waiting core
    assert precompile._queue == ["c"]
    waiter.join(10)
    assert not waiter.is_alive() and precompile._jobs["a"]["done"].is_set()
    time.sleep(0.3)
    # The wait is over: back to one child beside this process, so "c" waits for "b".
    assert precompile._running["children"] == 1 and precompile._queue == ["c"]
    for name in ("b", "c"):
        assert precompile._jobs[name]["done"].wait(10)
    assert precompile._running["children"] == 0


AHEAD = r"""
import json, signal, sys, time
from aofstsm import RunConfig
from aofstsm.engine import run as engine
from aofstsm.kernels import precompile
precompile.CHILD = "import time; time.sleep(60)"  # a compile that lasts: what is stopped shows
sf = RunConfig(T=0.05)
of = sf.replace(**{"observer.feedback": "output"})
window = sf.replace(**{"memory.kind": "window"})
seen = {}
covers = engine.foresee_kernels([sf], {})  # the first part: no cover has held over a part yet
seen["after_one_part"] = len(precompile._jobs)
covers = engine.foresee_kernels([sf, window], covers)  # the SOE cover held: it starts ahead
(ahead,) = precompile._jobs.values()
deadline = time.monotonic() + 30
while ahead["process"] is None and time.monotonic() < deadline:
    time.sleep(0.05)
seen["ahead"] = [ahead["members"].memory, list(ahead["members"].observer)]
seen["running"] = ahead["process"].poll() is None
engine.plan_kernels([sf, window, of])  # the whole study: OF widens the SOE cover
ahead["done"].wait(30)
seen["ahead_rc"] = ahead["process"].returncode
seen["planned"] = sorted(
    [m.memory, list(m.observer), job["ahead"]] for m, job in precompile._jobs.items()
)
print(json.dumps(seen))
"""


@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="one core: everything compiles in-process")
def test_a_kernel_foreseen_compiles_ahead_and_stops_when_a_later_part_widens_it(tmp_path):
    out = _run(tmp_path, "ahead", AHEAD)
    assert out["after_one_part"] == 0
    # SOE (memory 2), SF only: the cover the first two parts agree on, in a child already.
    assert out["ahead"] == [2, ["state"]] and out["running"] is True
    # Widened by the third part: the child is stopped (SIGKILL), not left to hold a core. The
    # plan's own kernels: the widened SOE one is needed first (compiled in-process), the window
    # one queued for a child as usual.
    assert out["ahead_rc"] == -signal.SIGKILL
    assert out["planned"] == [[1, ["state"], False], [2, ["state"], True]]
