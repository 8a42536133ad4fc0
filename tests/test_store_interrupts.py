"""Ctrl-C while the kernel compiles: real processes in a fresh kernel cache, real SIGINTs.

The signal goes to the whole process group, as a terminal's Ctrl-C does (precompile children
included). Whatever moment it comes, the command ends in the one line an interrupt during runs
gives (what was kept, the exact resume command), exit status 130, no traceback, and every
Parquet part in the directory is whole.
"""

import os
import shlex
import signal
import subprocess
import sys
import time

import pyarrow.parquet as pq
import pytest

from aofstsm.engine import stop
from aofstsm.results.read import load

GRID = ["controller.beta=0.3,0.5", "T=0.2", "output=summary"]


def start(tmp_path, *args):
    env = {**os.environ, "MPLBACKEND": "Agg", "NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    return subprocess.Popen(
        [sys.executable, "-m", "aofstsm", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env=env,
        start_new_session=True,  # its own process group, signalled as a terminal would
    )


def read_until(proc, text: bytes, timeout=300) -> bytes:
    seen = b""
    os.set_blocking(proc.stdout.fileno(), False)
    deadline = time.monotonic() + timeout
    while text not in seen:
        assert proc.poll() is None, seen.decode(errors="replace")
        assert time.monotonic() < deadline, seen.decode(errors="replace")
        seen += proc.stdout.read() or b""
        time.sleep(0.05)
    os.set_blocking(proc.stdout.fileno(), True)
    return seen


def ctrl_c(proc, times: int, out_before: bytes, wait: float = 1.5):
    """Ctrl-C ``times`` times, ``wait`` s apart, once the compile notice is out; (rc, out, err)."""
    try:
        for _ in range(times):
            time.sleep(wait)  # inside the cold compile
            os.killpg(proc.pid, signal.SIGINT)
        out, err = proc.communicate(timeout=300)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    return proc.returncode, (out_before + out).decode(), err.decode()


def whole_parts(root):
    parts = sorted((root / "summary").glob("*.parquet"))
    for part in parts:
        pq.read_table(part)  # a half-written file does not read
    assert not [p for p in (root / "summary").iterdir() if p.suffix != ".parquet"]
    return parts


@pytest.mark.parametrize("times", [1, 2])
def test_ctrl_c_during_a_sweeps_compile_ends_in_the_resume_line(tmp_path, times):
    root = tmp_path / "sweep"
    proc = start(tmp_path, "-m", *GRID, f"hydra.sweep.dir={root}")
    seen = read_until(proc, b"compiling the simulation kernel")
    rc, out, err = ctrl_c(proc, times, seen)
    assert rc == 130, err
    assert "Traceback" not in err
    # The first Ctrl-C says at once that the stop waits for the compile.
    (notice,) = [x for x in err.splitlines() if "while the kernel compiles" in x]
    assert notice.startswith("aofstsm: SIGINT while the kernel compiles (")
    assert notice.endswith("stopping once the compile ends; press Ctrl-C again to stop now")
    (line,) = [x for x in err.splitlines() if "stopped by SIGINT" in x]
    assert line.startswith("aofstsm: stopped by SIGINT: kept 0 finished runs")
    assert "and 2 interrupted in " in line
    # The first waits for the compile, whose kernel call then stops at once; the second stops
    # inside the compile: no kernel call at all.
    calls = 1 if times == 1 else 0
    assert "2 interrupted, 0 invalid in " in out and f"{calls} kernel calls)" in out, out
    whole_parts(root)
    df = load(root)
    assert sorted(df["status"]) == ["interrupted", "interrupted"]
    resume = shlex.split(line.split("resume with: ", 1)[1])
    assert resume[0] == "aofstsm" and resume[-1] == "resume=true"
    assert f"hydra.sweep.dir={root}" in resume


#: A tuning sweeper hands the launcher one batch of trials at a time (no grid around it).
OPTUNA = [
    "hydra/sweeper=aofstsm_optuna",
    "controller.k1=interval(1,50)",
    "hydra.sweeper.n_trials=2",
    "hydra.sweeper.n_jobs=2",
    *GRID[1:],
]


@pytest.mark.parametrize("wait", [0.0, 0.1])
@pytest.mark.parametrize("sweep", ["grid", "optuna"])
def test_ctrl_c_while_the_jobs_are_composed_keeps_them_as_interrupted(tmp_path, sweep, wait):
    # The signal comes right after "Launching", while the launcher composes the batch, before
    # the sweep runner is in charge: the batch is written as interrupted all the same, and the
    # stop ends in the kept-rows line with its resume command, not in a bare KeyboardInterrupt.
    if sweep == "optuna":
        pytest.importorskip("hydra_plugins.hydra_optuna_sweeper")
    root = tmp_path / "sweep"
    proc = start(tmp_path, "-m", *(GRID if sweep == "grid" else OPTUNA), f"hydra.sweep.dir={root}")
    seen = read_until(proc, b"Launching 2 jobs")
    rc, out, err = ctrl_c(proc, 1, seen, wait=wait)
    assert rc == 130, err
    assert "Traceback" not in err
    (line,) = [x for x in err.splitlines() if "stopped by SIGINT" in x]
    assert line.startswith("aofstsm: stopped by SIGINT: kept 0 finished runs")
    assert "and 2 interrupted in " in line and line.endswith("resume=true")
    whole_parts(root)
    df = load(root)
    assert sorted(df["status"]) == ["interrupted", "interrupted"]
    assert (df["t_stop"].isna() | (df["t_stop"] < 0.2)).all()


def test_ctrl_c_during_a_single_runs_compile_keeps_an_interrupted_row(tmp_path):
    root = tmp_path / "run"
    proc = start(tmp_path, *GRID[1:], f"hydra.run.dir={root}")
    seen = read_until(proc, b"compiling the simulation kernel")
    # Soon after the notice: a single run's compile can end within 1.5 s of it (a precompile
    # child may have started it before), and the 0.2 s run after it too.
    rc, out, err = ctrl_c(proc, 1, seen, wait=0.2)
    assert rc == 130, err
    assert "Traceback" not in err
    # As in a sweep, the first Ctrl-C says the stop waits for the compile; the run then does
    # not start.
    notice, line = err.strip().splitlines()
    assert notice.startswith("aofstsm: SIGINT while the kernel compiles (")
    assert notice.endswith("stopping once the compile ends; press Ctrl-C again to stop now")
    assert line == (
        f"aofstsm: stopped by SIGINT; the run is recorded as interrupted in {root}; resume "
        f"with: aofstsm T=0.2 output=summary hydra.run.dir={root} resume=true"
    )
    (part,) = whole_parts(root)
    df = load(root)
    assert list(df["status"]) == ["interrupted"]
    assert df.loc[0, "message"] == "interrupted before it started"


def test_a_stop_asked_before_a_group_compiles_compiles_nothing(monkeypatch):
    monkeypatch.setenv("AOFSTSM_PRECOMPILE", "0")
    # simulate_batch over two structures with a stop already pending: no kernel is compiled
    # (the compile of a later group would cost the user its 10-60 s for nothing).
    import aofstsm
    from aofstsm.engine import run

    calls = []
    monkeypatch.setattr(run, "_compiled_kernel", lambda *a: calls.append(a))
    first = aofstsm.RunConfig(T=0.1)
    configs = [first, first.replace(**{"memory.kind": "full"})]
    with stop.signals():
        stop.request(signal.SIGINT)
        results = run.simulate_batch(configs)
    assert calls == []
    assert [r.status for r in results] == ["interrupted", "interrupted"]


def test_the_first_signal_in_a_compile_says_so_and_the_second_raises(capfd):
    with stop.signals():
        with stop.compiling():
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.1)  # the handler runs here
            assert stop.requested() == signal.SIGINT
            with pytest.raises(KeyboardInterrupt):
                os.kill(os.getpid(), signal.SIGINT)
                time.sleep(1.0)
    err = capfd.readouterr().err
    assert "aofstsm: SIGINT while the kernel compiles (0 s so far): stopping once" in err
    # Outside a compile the first signal is silent (runs stop within about a second).
    with stop.signals():
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(0.1)
        assert stop.requested() == signal.SIGINT
    assert capfd.readouterr().err == ""


@pytest.mark.parametrize("wait", [0.0, 0.05, 0.2, 0.4])
@pytest.mark.parametrize("sweeper", ["aofstsm_optuna", "optuna"])
def test_ctrl_c_between_a_tuning_sweeps_batches_keeps_every_batch(tmp_path, sweeper, wait):
    # One trial a batch, batches of a millisecond's runs: the signal lands as often in the
    # sampler's or the study's own code, between two launches, as inside one. Wherever it
    # lands, the stop ends in the kept-rows line, counting the runs of every batch before.
    pytest.importorskip("hydra_plugins.hydra_optuna_sweeper")
    root = tmp_path / "sweep"
    args = [f"hydra/sweeper={sweeper}", "controller.k1=interval(1,50)", "T=0.01"]
    args += ["output=summary", "hydra.sweeper.n_trials=400", "hydra.sweeper.n_jobs=1"]
    proc = start(tmp_path, "-m", *args, f"hydra.sweep.dir={root}")
    seen = read_until(proc, b"Launching 1 jobs")
    while seen.count(b"Launching 1 jobs") < 4:
        seen += read_until(proc, b"Launching 1 jobs")
    rc, out, err = ctrl_c(proc, 1, seen, wait=wait)
    assert rc == 130, err
    assert "Traceback" not in err
    (line,) = [x for x in err.splitlines() if "stopped by SIGINT" in x]
    assert line.startswith("aofstsm: stopped by SIGINT: kept "), line
    kept = int(line.split("kept ", 1)[1].split(" ", 1)[0])
    whole_parts(root)
    df = load(root)
    assert kept >= 3  # at least the three batches launched before the fourth
    assert kept == int((df["status"] == "ok").sum())
    assert set(df["status"]) <= {"ok", "interrupted"}
    resume = shlex.split(line.split("resume with: ", 1)[1])
    assert resume[0] == "aofstsm" and resume[-1] == "resume=true"
    assert f"hydra.sweep.dir={root}" in resume
