"""A stored Optuna study resumed after a stopped launch: the failed trials' parameters are
drawn and run again, never served from the interrupted runs.

The first launch asks for two trials and is stopped (a real SIGINT) inside their kernel call;
the resumed launch marks them FAIL and asks for two more. With a seeded sampler the new trials
draw the same gains (the sampler's own choice: its startup draws do not look at failed
trials), and each is scored by a run that ran to T in the resumed launch.
"""

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from aofstsm.results.read import load

ENV = {**os.environ, "MPLBACKEND": "Agg"}
T = 120.0  # full memory: a kernel call of several seconds, well inside which the SIGINT comes


def test_a_resumed_study_runs_the_failed_trials_parameters_again(tmp_path):
    optuna = pytest.importorskip("optuna")
    pytest.importorskip("hydra_plugins.hydra_optuna_sweeper")
    db = f"sqlite:///{tmp_path / 'study.db'}"
    sweep = tmp_path / "sweep"
    args = [sys.executable, "-m", "aofstsm", "--multirun", "hydra/sweeper=aofstsm_optuna"]
    args += ["hydra.sweeper.sampler.seed=7", "controller.k1=interval(1,50)"]
    args += [f"hydra.sweeper.storage={db}", "hydra.sweeper.study_name=redraw"]
    args += [f"hydra.sweep.dir={sweep}", f"T={T:g}", "memory=full", "output=summary"]
    args += ["hydra.sweeper.n_trials=2", "hydra.sweeper.n_jobs=2"]
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=ENV)
    try:
        seen = b""
        os.set_blocking(proc.stdout.fileno(), False)
        deadline = time.monotonic() + 300
        while b"Launching 2 jobs" not in seen:
            assert proc.poll() is None and time.monotonic() < deadline, seen
            seen += proc.stdout.read() or b""
            time.sleep(0.05)
        time.sleep(2.0)  # inside the trials' kernel call
        proc.send_signal(signal.SIGINT)
        proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130
    stopped = load(sweep).set_index("job")
    assert list(stopped["status"]) == ["interrupted", "interrupted"]
    # Stopped inside the kernel call (t_stop < T), or, on a cold kernel cache where the signal
    # lands in the compile, before the runs started (t_stop NaN): never run to T.
    assert ((stopped["t_stop"] < T) | stopped["t_stop"].isna()).all()

    done = subprocess.run(args, capture_output=True, text=True, env=ENV, timeout=600)
    assert done.returncode == 0, done.stderr
    study = optuna.load_study(study_name="redraw", storage=db)
    trials = study.trials
    assert [t.state.name for t in trials] == ["FAIL", "FAIL", "COMPLETE", "COMPLETE"]
    assert all(t.value is None for t in trials[:2])  # a failed trial scores nothing
    failed = sorted(t.params["controller.k1"] for t in trials[:2])
    redrawn = sorted(t.params["controller.k1"] for t in trials[2:])
    assert redrawn == pytest.approx(failed, rel=0, abs=0)  # drawn again, as the sampler would
    rows = load(sweep).set_index("job")
    assert sorted(rows.index) == [0, 1, 2, 3]  # the failed trials' rows are kept as they were
    assert list(rows.loc[[0, 1], "status"]) == ["interrupted", "interrupted"]
    for trial in trials[2:]:
        row = rows.loc[trial.number]
        # Run afresh in this launch to T: not the interrupted run of the same gains.
        assert row["status"] == "ok" and row["t_stop"] == T
        assert row["controller.k1"] == pytest.approx(trial.params["controller.k1"])
        assert trial.value == pytest.approx(row["rmse_after"]) and np.isfinite(trial.value)
        assert row["launch"] != rows.loc[0, "launch"]
