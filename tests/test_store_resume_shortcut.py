"""A resume recognises finished jobs by their overrides, without composing each
(:meth:`aofstsm.sweep.runner.SweepState.known_finished`), and never trusts a row it has not
checked: one job per group (same structural overrides, stored code and part) is composed and
must give the stored run id and code, else the whole group is composed job by job."""

import json
import os
import re
import subprocess
import sys

import aofstsm
from aofstsm.engine.run import code_of
from aofstsm.kernels import cache
from aofstsm.results import store as dataset
from aofstsm.results.read import load
from aofstsm.sweep.runner import RULES_SOURCE, Job, SweepState, rules_code, run_sweep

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
    # The sweeper left the 6 finished jobs out before they became Hydra jobs: the launcher
    # was handed only the 2 new ones (it composes and skips every job it is handed).
    out = again.stdout + again.stderr
    assert "resume: 6 of jobs 0-7 already written, recognised by their overrides" in out
    assert re.findall(r"Launching (\d+) jobs", out) == ["2"]
    df = load(tmp_path)
    assert sorted(df["seed"]) == list(range(8)) and df["job"].is_unique
    assert (df["status"] == "ok").all() and len(dataset.launches(tmp_path)) == 2
    assert sorted(df["hydra_job"]) == list(range(8))  # the new jobs keep their grid numbers


STRICTER = """
import sys

import aofstsm.app.compose as compose
from aofstsm.config.tree import ConfigError

rules = compose.validate


def stricter(config):  # a validation rule changed, the kernels' code the same
    if config.controller.beta > 0.5:
        raise ConfigError("controller.beta", config.controller.beta, "at most 0.5")
    return rules(config)


compose.validate = stricter
from aofstsm.cli import main

sys.argv[0] = "aofstsm"
main()
"""


def test_rows_of_other_validation_rules_are_composed_and_validated_again(tmp_path):
    # A finished row skipped by the shortcut is never validated again, so the shortcut trusts
    # only rows of launches that ran the current rules (their digest, recorded per launch).
    script = tmp_path / "stricter.py"
    script.write_text(STRICTER)
    d = tmp_path / "d"
    env = {**os.environ, "MPLBACKEND": "Agg"}
    grid = ["-m", "controller.beta=0.3,0.7", "T=0.05", "output=summary", f"hydra.sweep.dir={d}"]
    first = subprocess.run(
        [sys.executable, "-m", "aofstsm", *grid], capture_output=True, text=True, env=env
    )
    assert first.returncode == 0, first.stderr
    (record,) = dataset.launches(d)
    assert record["rules"] == rules_code()

    def resume():
        return subprocess.run(
            [sys.executable, str(script), *grid, "resume=true"],
            capture_output=True,
            text=True,
            env=env,
        )

    # The same recorded rules (the edit above is not in the source): both rows are trusted.
    same = resume()
    assert same.returncode == 0, same.stderr
    assert "2 already written (resume)" in same.stdout
    # Rows of a launch under other rules: every job is composed and validated, and the job
    # the stricter rule refuses is said to be invalid instead of passing as finished.
    lines = (d / dataset.LAUNCHES).read_text().splitlines()
    old = [json.loads(line) | {"rules": "0" * 64} for line in lines]
    (d / dataset.LAUNCHES).write_text("".join(json.dumps(x) + "\n" for x in old))
    again = resume()
    out = again.stdout + again.stderr
    assert again.returncode == 1, out
    assert "1 invalid, 1 already written (resume)" in again.stdout
    assert "controller.beta = 0.7 is not allowed: at most 0.5" in out
    assert "recognised by their overrides" not in out


def test_the_rules_digest_covers_the_validation_code():
    reached = cache.reachable(RULES_SOURCE)
    for module in ("aofstsm.config.tree", "aofstsm.app.compose", "aofstsm.values"):
        assert module in reached
    assert "hydra_plugins.aofstsm_batch.composer" in reached
    assert rules_code() == cache.code_digest(RULES_SOURCE)


def test_a_text_of_several_finished_rows_or_of_an_untrusted_launch_decides_nothing(
    tmp_path, compiled
):
    base = aofstsm.RunConfig(T=0.05).replace(**{"output.timeseries": False})
    configs = [base.replace(seed=s) for s in (1, 2, 3)]
    texts = ["seed=x", "seed=x", "seed=3"]  # two rows of one text: it names no one row
    jobs = [Job(i, [t], c) for i, (t, c) in enumerate(zip(texts, configs, strict=True))]
    assert run_sweep(jobs, tmp_path, progress="off").ok == 3
    index = dataset.JobIndex(tmp_path)
    pos = index.finished_rows(["seed=x", "seed=3", "seed=4"])
    assert pos[0] == -1 and pos[2] == -1
    assert index.row([pos[1]], "run_id") == [dataset.run_id(configs[2])]
    (launch,) = dataset.launches(tmp_path)
    assert index.finished_rows(["seed=3"], launches=[launch["launch"]])[0] == pos[1]
    assert index.finished_rows(["seed=3"], launches=[launch["launch"] + 1])[0] == -1
