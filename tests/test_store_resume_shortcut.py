"""A resume recognises finished jobs by their overrides, without composing each
(:meth:`aofstsm.sweep.runner.SweepState.known_finished`), and never trusts a row it has not
checked: one job per group (same structural overrides, stored code and part) is composed and
must give the stored run id and code, else the whole group is composed job by job."""

import os
import subprocess
import sys

import aofstsm
from aofstsm.engine.run import code_of
from aofstsm.results import store as dataset
from aofstsm.results.read import load
from aofstsm.sweep.runner import Job, SweepState, run_sweep

BETAS = (0.3, 0.5, 0.7)


def finished_dir(root, series=False):
    base = aofstsm.RunConfig(T=0.05).replace(**{"output.timeseries": series})
    configs = [base.replace(**{"controller.beta": b}) for b in BETAS]
    jobs = [
        Job(i, [f"controller.beta={b}", "T=0.05"], c)
        for i, (b, c) in enumerate(zip(BETAS, configs, strict=True))
    ]
    assert run_sweep(jobs, root, progress="off").ok == 3
    return configs


def batch(extra=()):
    return [[f"controller.beta={b}", "T=0.05", *extra, "resume=true"] for b in BETAS]


def checker(configs, calls, code=None, rid=None, series=False):
    by_beta = {c.controller.beta: c for c in configs}

    def check(overrides):
        calls.append(list(overrides))
        c = by_beta[float(overrides[0].split("=")[1])]
        return rid or dataset.run_id(c), code or code_of(c), series

    return check


def test_finished_jobs_are_known_with_one_check_per_group(tmp_path, compiled):
    configs = finished_dir(tmp_path)
    calls = []
    known = SweepState(tmp_path).known_finished(batch(), lambda o: (), checker(configs, calls))
    assert known == {i: dataset.run_id(c) for i, c in enumerate(configs)}
    assert len(calls) == 1  # one part, one code, one structural group: one job composed


def test_another_code_or_run_id_trusts_nothing(tmp_path, compiled):
    configs = finished_dir(tmp_path)
    state = SweepState(tmp_path)
    edited = checker(configs, [], code="0" * 16)  # a member edited since: other code
    assert state.known_finished(batch(), lambda o: (), edited) == {}
    changed = checker(configs, [], rid="f" * 16)  # a preset file edited: another config
    assert state.known_finished(batch(), lambda o: (), changed) == {}
    refused = lambda overrides: None  # noqa: E731  (the check job does not compose now)
    assert state.known_finished(batch(), lambda o: (), refused) == {}


def test_interpolations_and_unknown_overrides_are_composed(tmp_path, compiled):
    configs = finished_dir(tmp_path)
    state = SweepState(tmp_path)
    calls = []
    assert state.known_finished(batch(), lambda o: None, checker(configs, calls)) == {}
    assert calls == []  # no group: nothing is trusted, nothing checked
    # Overrides no stored row has (a new key in the grid): nothing known.
    assert state.known_finished(batch(["seed=3"]), lambda o: (), checker(configs, calls)) == {}


def test_a_job_whose_series_are_gone_is_not_known(tmp_path, compiled):
    configs = finished_dir(tmp_path, series=True)
    for part in dataset.part_files(tmp_path, dataset.TIMESERIES):
        part.unlink()
    state = SweepState(tmp_path)
    wants_series = checker(configs, [], series=True)
    assert state.known_finished(batch(), lambda o: (), wants_series) == {}
    assert len(state.known_finished(batch(), lambda o: (), checker(configs, []))) == 3


def test_a_resumed_grid_skips_the_known_and_runs_the_new(tmp_path):
    env = {**os.environ, "MPLBACKEND": "Agg"}
    args = [sys.executable, "-m", "aofstsm", "-m", "T=0.05", "output=summary"]
    args += [f"hydra.sweep.dir={tmp_path}"]
    first = subprocess.run([*args, "seed=range(0,6)"], capture_output=True, text=True, env=env)
    assert first.returncode == 0, first.stderr
    again = subprocess.run(
        [*args, "seed=range(0,8)", "resume=true"], capture_output=True, text=True, env=env
    )
    assert again.returncode == 0, again.stderr
    assert "8 runs: 2 ok, 0 diverged, 0 failed, 0 invalid, 6 already written (resume)" in (
        again.stdout
    )
    df = load(tmp_path)
    assert sorted(df["seed"]) == list(range(8)) and df["job"].is_unique
    assert (df["status"] == "ok").all() and len(dataset.launches(tmp_path)) == 2
