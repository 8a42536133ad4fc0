"""Tuning: the objective's scores, Hydra's Optuna sweeper with both launchers, aofstsm.tune.

The CLI tests run real ``--multirun`` subprocesses (as tests/test_sweep.py does) with short runs
(T = 1.5 s, metrics after 0.5 s) so that every metric is finite.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys

import numpy as np
import pytest
import yaml

import aofstsm
from aofstsm.config.tree import ConfigError
from aofstsm.results.read import load
from aofstsm.tuning import objective as ob

optuna = pytest.importorskip("optuna")
pytest.importorskip("hydra_plugins.hydra_optuna_sweeper")

SHORT = ["T=1.5", "metrics.transient=0.5", "output=summary", "memory=soe"]
P = 1.0e6


def cli(*args, timeout=600):
    proc = subprocess.run(
        [sys.executable, "-m", "aofstsm", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        env={**os.environ, "MPLBACKEND": "Agg"},
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return proc


def optuna_sweep(sweep_dir, *args, sweeper="optuna", n_trials=4, n_jobs=2):
    return cli(
        "--multirun",
        f"hydra/sweeper={sweeper}",
        f"hydra.sweeper.n_trials={n_trials}",
        f"hydra.sweeper.n_jobs={n_jobs}",
        "hydra.sweeper.sampler.seed=7",
        f"hydra.sweep.dir={sweep_dir}",
        *SHORT,
        *args,
    )


def results_yaml(sweep_dir):
    return yaml.safe_load((sweep_dir / "optimization_results.yaml").read_text())


# ----------------------------------------------------------------------------------------------
# Scores (no kernel)
# ----------------------------------------------------------------------------------------------


def test_scores_and_penalty_bands():
    obj = ob.from_app({"torque_limit": 100.0})
    ok = {"status": "ok", "t_stop": 10.0, "rmse_after": 0.01, "peak_torque": 50.0}
    assert ob.score([ok], obj, 10.0) == 0.01
    over = {**ok, "peak_torque": 150.0}
    assert ob.score([over], obj, 10.0) == pytest.approx(1.5 * P)
    assert ob.score([{**ok, "peak_torque": 1e9}], obj, 10.0) == pytest.approx(2 * P)
    late = ob.score([{"status": "diverged", "t_stop": 9.0}], obj, 10.0)
    early = ob.score([{"status": "diverged", "t_stop": 1.0}], obj, 10.0)
    assert 2 * P < late < early <= 3 * P
    assert ob.score([{**ok, "rmse_after": math.nan}], obj, 10.0) == 2 * P
    assert ob.invalid_score(obj) == 3 * P
    maxi = ob.from_app({"metric": "rmse_after", "direction": "maximize"})
    assert ob.invalid_score(maxi) == -3 * P


def test_chattering_limit_scores_a_penalty_band_above_its_bound():
    obj = ob.from_app({"chattering_limit": 2.0})
    ok = {"status": "ok", "t_stop": 10.0, "rmse_after": 0.01, "chattering_hf": 1.0}
    assert ob.score([ok], obj, 10.0) == 0.01
    assert ob.score([{**ok, "chattering_hf": 2.0}], obj, 10.0) == 0.01  # at the bound: within
    assert ob.score([{**ok, "chattering_hf": 3.0}], obj, 10.0) == pytest.approx(1.5 * P)
    assert ob.score([{**ok, "chattering_hf": 1e9}], obj, 10.0) == pytest.approx(2 * P)
    assert ob.score([{**ok, "chattering_hf": math.nan}], obj, 10.0) == 2 * P  # unresolved: over
    # with a torque limit too, the bound exceeded more sets the score
    both = ob.from_app({"chattering_limit": 2.0, "torque_limit": 100.0})
    row = {**ok, "chattering_hf": 2.5, "peak_torque": 170.0}
    assert ob.score([row], both, 10.0) == pytest.approx(1.7 * P)
    assert ob.score([{**row, "chattering_hf": 3.6}], both, 10.0) == pytest.approx(1.8 * P)
    # without the bound chattering never enters the score (the defaults' scores unchanged)
    assert ob.score([{**ok, "chattering_hf": 1e9}], ob.from_app({}), 10.0) == 0.01


def test_chattering_bound_of_the_study_settings():
    from aofstsm.study.comparison import chattering_bound

    tau = (10.0, 90.0)
    assert chattering_bound({"chattering_limit": {"fraction": 0.01}}, tau) == pytest.approx(0.9)
    assert chattering_bound({"chattering_limit": None}, tau) is None
    assert chattering_bound({}, tau) is None
    for bad in ({"fraction": 0.0}, {"fraction": "x"}, {"factor": 0.01}, 0.01):
        with pytest.raises(ConfigError) as err:
            chattering_bound({"chattering_limit": bad}, tau)
        assert err.value.field == "study.chattering_limit.fraction"
    with pytest.raises(ConfigError, match="torque_limit"):
        chattering_bound({"chattering_limit": {"fraction": 0.01}}, None)


def test_robust_multi_and_per_joint_scores():
    rows = [
        {"status": "ok", "rmse_after": a, "rmse_after_j2": 2 * a, "chattering": 10 * a}
        for a in (1.0, 2.0, 3.0)
    ]
    mean = ob.from_app({"seeds": [0, 1, 2]})
    assert ob.score(rows, mean, 1.0) == pytest.approx(2.0)
    robust = ob.from_app({"seeds": [0, 1, 2], "aggregate": "mean_std", "k": 2.0})
    assert ob.score(rows, robust, 1.0) == pytest.approx(2.0 + 2.0 * np.std([1.0, 2.0, 3.0]))
    joint = ob.from_app({"metric": "rmse_after_j2"})
    assert ob.score(rows[:1], joint, 1.0) == 2.0
    multi = ob.from_app({"metric": ["rmse_after", "chattering"]})
    assert ob.score(rows[:1], multi, 1.0) == [1.0, 10.0]


@pytest.mark.parametrize(
    "block, key",
    [
        ({"metric": "rmse_afterr"}, "objective.metric"),
        ({"metric": "rmse_after_j0"}, "objective.metric"),
        ({"direction": "down"}, "objective.direction"),
        ({"metric": ["rmse", "iae"], "direction": ["minimize"]}, "objective.direction"),
        ({"seeds": []}, "objective.seeds"),
        ({"seeds": [1, 1]}, "objective.seeds"),
        ({"aggregate": "median"}, "objective.aggregate"),
        ({"torque_limit": -1.0}, "objective.torque_limit"),
        ({"chattering_limit": 0.0}, "objective.chattering_limit"),
        ({"chattering_limit": math.inf}, "objective.chattering_limit"),
        ({"penalty": 0.0}, "objective.penalty"),
        ({"bogus": 1}, "objective.bogus"),
    ],
)
def test_bad_objective_names_the_key(block, key):
    with pytest.raises(ConfigError) as err:
        ob.from_app(block)
    assert err.value.field == key


def test_bad_objective_on_the_command_line_exits_2_naming_the_key():
    proc = subprocess.run(
        [sys.executable, "-m", "aofstsm", "objective.metric=rmse_afterr", "T=0.1"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 2
    assert "objective.metric" in proc.stderr


def test_pareto_mask():
    from aofstsm.tuning.search import pareto_mask

    v = np.array([[1, 5], [2, 2], [3, 3], [5, 1], [np.nan, 0], [1, 5]], dtype=float)
    assert pareto_mask(v, ["minimize", "minimize"]).tolist() == [
        True,
        True,
        False,
        True,
        False,
        True,
    ]
    assert pareto_mask(v, ["minimize", "maximize"]).tolist() == [
        True,
        False,
        False,
        False,
        False,
        True,
    ]


# ----------------------------------------------------------------------------------------------
# Hydra's Optuna sweeper, both launchers
# ----------------------------------------------------------------------------------------------


@pytest.mark.parametrize("launcher", ["batch", "basic"])
def test_optuna_sweeper_gets_floats_from_both_launchers(tmp_path, launcher):
    proc = optuna_sweep(
        tmp_path, f"hydra/launcher={launcher}", "controller.k1=interval(1,50)", n_trials=4
    )
    df = load(tmp_path).sort_values("job")
    assert df["job"].tolist() == [0, 1, 2, 3]
    assert (df["status"] == "ok").all()
    best = results_yaml(tmp_path)
    assert best["best_value"] == pytest.approx(df["rmse_after"].min())
    k1 = df.loc[df["rmse_after"].idxmin(), "controller.k1"]
    assert best["best_params"]["controller.k1"] == pytest.approx(k1)
    if launcher == "batch":  # each batch of n_jobs = 2 trials is one kernel call
        calls = [line for line in proc.stdout.splitlines() if "kernel calls" in line]
        assert len(calls) == 2 and all("2 runs" in c and "1 kernel calls" in c for c in calls)


@pytest.mark.parametrize("launcher", ["batch", "basic"])
def test_invalid_and_diverged_trials_score_penalties_and_the_study_goes_on(tmp_path, launcher):
    # beta = 1.5 is refused by validation; divergence_bound = 0.05 < |q0| diverges at once.
    optuna_sweep(
        tmp_path,
        f"hydra/launcher={launcher}",
        "controller.beta=choice(0.5,1.5)",
        "metrics.divergence_bound=choice(0.05,100.0)",
        n_trials=8,
        n_jobs=4,
    )
    df = load(tmp_path)
    assert len(df) == 8
    study_values = {}
    for _, row in df.iterrows():
        if row["status"] == "invalid":
            study_values[row["job"]] = 3 * P
        elif row["status"] == "diverged":
            study_values[row["job"]] = P * (3 - row["t_stop"] / 1.5)
        else:
            study_values[row["job"]] = row["rmse_after"]
    assert set(df["status"]) >= {"invalid", "ok"}
    best = results_yaml(tmp_path)
    assert best["best_value"] == pytest.approx(min(study_values.values()))


def test_sqlite_storage_resumes_the_study_with_trial_numbers(tmp_path):
    db = tmp_path / "study.db"
    args = [
        "controller.k1=interval(1,50)",
        f"hydra.sweeper.storage=sqlite:///{db}",
        "hydra.sweeper.study_name=resume_me",
    ]
    optuna_sweep(tmp_path / "sweep", *args, sweeper="aofstsm_optuna", n_trials=2)
    proc = optuna_sweep(tmp_path / "sweep", *args, sweeper="aofstsm_optuna", n_trials=3)
    assert "trials from #2" in proc.stdout + proc.stderr
    study = optuna.load_study(study_name="resume_me", storage=f"sqlite:///{db}")
    assert [t.number for t in study.trials] == [0, 1, 2, 3, 4]
    df = load(tmp_path / "sweep").set_index("job").sort_index()
    assert df.index.tolist() == [0, 1, 2, 3, 4]  # job = trial number, no reuse on resume
    for t in study.trials:
        assert df.loc[t.number, "controller.k1"] == pytest.approx(t.params["controller.k1"])
        assert df.loc[t.number, "rmse_after"] == pytest.approx(t.value)


@pytest.mark.parametrize("launcher", ["batch", "basic"])
def test_robust_trial_runs_its_seeds_in_one_kernel_call(tmp_path, launcher):
    proc = optuna_sweep(
        tmp_path,
        f"hydra/launcher={launcher}",
        "controller.k1=interval(1,50)",
        "noise=paper",
        "objective.seeds=[3,4,5]",
        "objective.aggregate=mean_std",
        "objective.k=2.0",
        n_trials=2,
        n_jobs=2,
    )
    if launcher == "batch":
        assert "6 runs" in proc.stdout and "1 kernel calls" in proc.stdout
    df = load(tmp_path)
    assert len(df) == 6
    values = []
    for _job, group in df.groupby("job"):
        assert sorted(group["seed"]) == [3, 4, 5]
        r = group["rmse_after"].to_numpy()
        assert np.ptp(r) > 0  # the noise differs per seed
        values.append(r.mean() + 2.0 * r.std())
    assert results_yaml(tmp_path)["best_value"] == pytest.approx(min(values))


def test_pareto_preset_writes_the_front(tmp_path):
    cli(
        "hparams_search=pareto",
        "hydra.sweeper.n_trials=6",
        "hydra.sweeper.n_jobs=3",
        f"hydra.sweep.dir={tmp_path}",
        *SHORT,
    )
    import pandas as pd

    front = pd.read_parquet(tmp_path / "pareto.parquet")
    assert (tmp_path / "pareto.png").stat().st_size > 0
    assert len(front) == 6 and front["pareto"].any()
    v = front[["rmse_after", "chattering"]].to_numpy()
    for i in np.flatnonzero(front["pareto"]):
        assert not np.any(np.all(v <= v[i], axis=1) & np.any(v < v[i], axis=1))
    assert len(results_yaml(tmp_path)["solutions"]) == int(front["pareto"].sum())


@pytest.mark.parametrize("preset", ["aofstsm_sf", "aofstsm_of"])
def test_gain_presets_compose_with_per_joint_N(preset):
    proc = cli(f"hparams_search={preset}", "--cfg", "hydra")
    cfg = yaml.safe_load(proc.stdout)
    params = cfg["hydra"]["sweeper"]["params"]
    keys = {
        "search.N1",
        "search.N2",
        "controller.k1",
        "controller.k2",
        "controller.k1_bar",
        "controller.k2_bar",
        "controller.beta",
        "controller.nu",
    }
    assert keys <= set(params)
    assert ("observer.L" in params) == (preset == "aofstsm_of")
    job = yaml.safe_load(cli(f"hparams_search={preset}", "--cfg", "job", "--resolve").stdout)
    assert job["controller"]["N"] == [0.1, 0.1]
    assert job["observer"]["feedback"] == ("output" if preset == "aofstsm_of" else "state")


# ----------------------------------------------------------------------------------------------
# aofstsm.tune
# ----------------------------------------------------------------------------------------------


def _base():
    return aofstsm.RunConfig().replace(**{"T": 1.5, "metrics.transient": 0.5, "memory.kind": "soe"})


def test_tune_one_kernel_call_per_batch_and_sweep_columns(monkeypatch, compiled, tmp_path):
    from aofstsm.engine import run as engine

    calls = []
    real = engine.simulate_batch

    def counting(configs, threads=None, **options):
        calls.append(len(configs))
        return real(configs, threads=threads, **options)

    monkeypatch.setattr(engine, "simulate_batch", counting)
    space = {"controller.k1": (1.0, 50.0, "log"), "controller.N[1]": (0.05, 5.0)}
    study, df = aofstsm.tune(
        _base(), space, "rmse_after", n_trials=7, batch_size=3, seed=1, root=tmp_path
    )
    assert calls == [3, 3, 1]
    assert len(study.trials) == 7 and df["trial"].tolist() == list(range(7))
    sweep_cols = set(load(tmp_path).columns)
    assert sweep_cols <= set(df.columns)
    assert np.allclose(df["value"], df["rmse_after"])
    assert np.allclose(df["controller.N[1]"], [t.params["controller.N[1]"] for t in study.trials])
    assert (df["controller.N[0]"] == 0.1).all()  # the other joint keeps the base value
    assert study.best_value == pytest.approx(df["rmse_after"].min())
    # each row reproduces with simulate
    row = df.iloc[int(np.argmin(df["value"]))]
    again = aofstsm.simulate(
        _base().replace(
            **{
                "controller.k1": row["controller.k1"],
                "controller.N": (0.1, row["controller.N[1]"]),
                "output.timeseries": False,
            }
        )
    )
    assert again.metric("rmse_after") == pytest.approx(row["rmse_after"], rel=1e-12)
    timing = df.attrs["timing"]
    assert timing["runs"] == 7 and timing["sampler_s"] > 0 and timing["kernel_s"] > 0


def test_tune_robust_seeds_invalid_trials_and_resume(compiled, tmp_path):
    base = _base().replace(**{"noise.power": 4e-8})
    obj = {"metric": "rmse_after", "seeds": [0, 1], "aggregate": "mean"}
    storage = f"sqlite:///{tmp_path / 't.db'}"
    space = {"controller.beta": (0.5, 1.5)}  # beta >= 1 is refused: the invalid score
    study, df = aofstsm.tune(
        base, space, obj, n_trials=6, batch_size=6, seed=3, storage=storage, study_name="r"
    )
    for trial in study.trials:
        rows = df[df["trial"] == trial.number]
        if trial.params["controller.beta"] >= 1.0:
            assert rows["status"].tolist() == ["invalid"] and trial.value == 3 * P
        else:
            assert sorted(rows["seed"]) == [0, 1]
            assert trial.value == pytest.approx(rows["rmse_after"].mean())
    study2, df2 = aofstsm.tune(
        base, space, obj, n_trials=2, batch_size=2, seed=4, storage=storage, study_name="r"
    )
    assert len(study2.trials) == 8 and sorted(set(df2["trial"])) == [6, 7]


# ----------------------------------------------------------------------------------------------
# The comparison study
# ----------------------------------------------------------------------------------------------


def test_tuned_comparison_study_small(compiled, tmp_path):
    import json

    import pandas as pd

    from aofstsm.study import run_study
    from aofstsm.study.comparison import Case, base_config, space_of
    from aofstsm.study.definitions import study_settings
    from aofstsm.tuning.convergence import plateau, torque_limits
    from aofstsm.tuning.search import apply_params

    overrides = [
        "study.controllers=[aofstsm,fonftsm,sta]",
        "study.feedback=[state]",
        "study.noise=[none]",
        "study.n_trials=6",
        "study.max_trials=12",
        "study.batch_size=3",
        "study.sampler_seeds=[0,1]",
        "study.heldout_seeds=[1,2]",
        "study.heldout_splits=[initial_condition,plant]",
        "study.pareto.n_trials=6",
        "study.pareto.cases=[[state,none]]",
        "T=1.5",
        "metrics.transient=0.5",
    ]
    outcome = run_study("tuned_comparison", overrides, tmp_path, log=lambda *_: None)
    settings = study_settings("tuned_comparison", overrides)
    table = pd.read_parquet(tmp_path / "tuned.parquet")
    tuning = pd.read_parquet(tmp_path / "tuning.parquet")
    assert set(table["gains"]) == {"printed", "tuned"} and len(table) == 6
    assert (table["runs"] == 4).all()  # 2 splits x 2 samples
    held = load(tmp_path / "heldout")
    # the saturation is in every run, from the arm's inverse dynamics (factor 2)
    base, _ = base_config("tuned_comparison", Case("aofstsm", "state", "none"), overrides)
    tau = torque_limits(base, 2.0)
    assert (held["actuator.kind"] == "limited").all()
    for j, limit in enumerate(tau, start=1):  # the applied torque never exceeds its joint's
        assert (held[f"peak_torque_j{j}"] <= limit * (1 + 1e-12)).all()
    # every parameter the controller reads is searched, and each seed ran every trial
    assert (tuning["sampler_seeds"] == 2).all()
    for _, t in tuning.iterrows():
        case = Case(t["controller"], t["feedback"], t["noise"])
        space = space_of(settings, case)
        assert t["dimensions"] == len(space) and set(json.loads(t["params"])) == set(space)
    assert set(space_of(settings, Case("aofstsm", "state", "none"))) >= {
        "controller.zeta",
        "controller.gamma",
        "controller.sigma_hat0[0]",
    }
    # best-so-far curves: the running minimum of each seed's trial scores, in trial order
    curves = pd.read_parquet(tmp_path / "convergence.parquet")
    used = dict(zip(tuning["case"], tuning["trials"], strict=True))
    assert len(curves) == 2 * sum(used.values())
    for (case, _), g in curves.groupby(["case", "sampler_seed"]):
        g = g.sort_values("trial")
        running = [min(g["value"].iloc[: i + 1]) for i in range(len(g))]
        assert g["best"].tolist() == running
        assert len(g) == used[case]
    # the adaptive budget: 6 trials, then 3 more at a time until the plateau rule holds on the
    # median curve over the seeds, or the cap of 12
    for _, t in tuning.iterrows():
        g = curves[curves["case"] == t["case"]]
        median = np.median(g.pivot(index="sampler_seed", columns="trial", values="best"), axis=0)
        assert t["trials"] in (6, 9, 12) and t["plateau"] == plateau(median)[0]
        assert t["capped"] == (not t["plateau"])
        assert t["plateau"] or t["trials"] == 12
        if t["trials"] > 6:  # it did not hold one step earlier
            assert not plateau(median[: t["trials"] - 3])[0]
    best_of_case = curves.groupby("case")["value"].min()
    for _, t in tuning.iterrows():
        assert t["best_value"] == best_of_case[t["case"]]
        for _, suffix in (("png", ".png"),):
            assert (tmp_path / "figures" / f"convergence_{t['case']}{suffix}").exists()
    # the tuned gains reproduce the best trial's score on the tuning config
    for _, t in tuning.iterrows():
        if t["best_value"] < 1e6:
            case = Case(t["controller"], t["feedback"], t["noise"])
            base, _ = base_config("tuned_comparison", case, overrides)
            base = base.replace(**{"actuator.kind": "limited", "actuator.tau_max": tau})
            again = aofstsm.simulate(apply_params(base, json.loads(t["params"])))
            assert again.overall["rmse_after"] == pytest.approx(t["best_value"], rel=1e-9)
            # within the preset's chattering bound: 1 % of the largest joint's saturation
            assert again.overall["chattering_hf"] <= 0.01 * max(tau)
    assert held["plant.m1"].nunique() > 1  # the plant split draws the plant
    # generalisation gap: held-out mean over tuned-set mean, per split
    gap = pd.read_parquet(tmp_path / "generalisation.parquet")
    assert set(gap["split"]) == {"initial_condition", "plant"} and len(gap) == 6
    ok = gap["failed_heldout"] == 0
    np.testing.assert_allclose(
        gap.loc[ok, "gap"], gap.loc[ok, "heldout_mean"] / gap.loc[ok, "tuned_mean"]
    )
    from aofstsm.study import claims as cl

    claims = pd.read_parquet(tmp_path / "claims.parquet")
    assert tuple(claims.columns) == cl.COLUMNS and set(claims["claim"]) == {"1", "2", "C"}
    assert {c.split(" gains")[0] for c in claims["case"]} == {"printed", "tuned"}
    assert (claims["n"] == 4).all()  # the held-out paired samples of both splits
    # Pareto: the pooled front is exactly the non-dominated feasible trials (checked pairwise)
    pareto = pd.read_parquet(tmp_path / "pareto.parquet")
    assert len(pareto) == 3 and (pareto["sampler_seeds"] == 2).all()
    for case in ("aofstsm_SF_none", "fonftsm_SF_none", "sta_SF_none"):
        f = pd.read_parquet(tmp_path / "pareto" / f"{case}.parquet")
        v = f[["rmse_after", "chattering_hf"]].to_numpy()
        for k, row in enumerate(v):
            beaten = any(
                (o[0] <= row[0] and o[1] <= row[1]) and (o[0] < row[0] or o[1] < row[1]) for o in v
            )
            assert bool(f["pareto"].iloc[k]) == (not beaten)
    assert (tmp_path / "pareto" / "SF_none.png").exists()
    hv = pareto["hv_per_seed"].map(json.loads)
    assert all(
        lo <= m <= hi
        for m, lo, hi in zip(
            pareto["hypervolume"], pareto["hv_ci_low"], pareto["hv_ci_high"], strict=True
        )
    )
    assert all(np.isclose(np.mean(h), m) for h, m in zip(hv, pareto["hypervolume"], strict=True))
    report = (tmp_path / "REPORT.md").read_text()
    assert "6 trials per sampler seed, then 3 more per seed at a time" in report
    assert "up to 12 trials per seed; 2 sampler seeds" in report
    assert "Plateau rule" in report and f"{tau[1]:.3g}" in report
    for _, r in claims.iterrows():  # the verdicts are the claims table's rows
        assert f"| {r['claim']} | {r['case']} | {r['metric']} | {r['a']} | {r['b']} |" in report
    assert len(outcome.table) == 6
    # a rerun replaces its datasets instead of adding to them
    run_study("tuned_comparison", overrides, tmp_path, log=lambda *_: None)
    assert len(load(tmp_path / "heldout")) == 3 * 2 * 4 + 3  # + the tuned set, one run per case
    again = load(tmp_path / "trials" / "aofstsm_SF_none" / "sampler_seed=0")
    assert len(again) == used["aofstsm_SF_none"]  # the same seeds: the same budget


def test_batch_tpe_sampler_suggests_exactly_what_tpe_does():
    from aofstsm.tuning.samplers import BatchTPESampler

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    space = {
        "x": optuna.distributions.UniformDistribution(-1, 1),
        "y": optuna.distributions.LogUniformDistribution(1e-3, 10.0),
        "n": optuna.distributions.IntUniformDistribution(1, 9),
    }

    def study_of(sampler, directions):
        study = optuna.create_study(sampler=sampler, directions=directions)
        for _ in range(5):  # 5 batches of 12: fits from 0, 12, 24, ... finished trials
            trials = [study.ask(space) for _ in range(12)]
            for t in trials:
                p = t.params
                v = [(p["x"] - 0.3) ** 2 + abs(math.log(p["y"])), p["n"] + p["x"]]
                study.tell(t, v[: len(directions)])
        return [t.params for t in study.trials]

    for directions in (["minimize"], ["minimize", "minimize"]):
        stock = study_of(optuna.samplers.TPESampler(seed=5, n_startup_trials=10), directions)
        batch = study_of(BatchTPESampler(seed=5, n_startup_trials=10), directions)
        assert batch == stock
        other = study_of(BatchTPESampler(seed=6, n_startup_trials=10), directions)
        assert other != stock
    # tune's "tpe_multivariate": Optuna's multivariate TPE, the same suggestions, seeded
    from aofstsm.tuning.search import make_sampler

    with pytest.warns(optuna.exceptions.ExperimentalWarning):
        stock = study_of(optuna.samplers.TPESampler(seed=5, multivariate=True), ["minimize"])
    named = study_of(make_sampler("tpe_multivariate", 5), ["minimize"])
    assert named == stock and named != study_of(BatchTPESampler(seed=5), ["minimize"])


@pytest.mark.parametrize(
    "line",
    [
        "controller.k1=12.167619236823386",
        "controller.k1=1e-05",
        "a.b_c=-3.5E+20",
        "x=10.",
        "x=.5",
        "x=10",
        "x=abc",
        "x=1_0.0",
        "hydra/launcher=basic",
        "+x=1.0",
        "x=[1.0,2.0]",
        "x=inf",
    ],
)
def test_float_override_fast_path_is_what_hydras_parser_makes(line):
    from hydra.core.override_parser.overrides_parser import OverridesParser

    from hydra_plugins.aofstsm_batch.composer import float_override

    fast = float_override(line)
    if fast is not None:
        (parsed,) = OverridesParser.create().parse_overrides([line])
        assert fast == parsed and type(fast.value()) is type(parsed.value()) is float
    else:  # left to the parser: not a plain key=<float literal with . or e>
        assert line in {
            "x=10",
            "x=abc",
            "x=1_0.0",
            "hydra/launcher=basic",
            "+x=1.0",
            "x=[1.0,2.0]",
            "x=inf",
        }


def test_evaluate_on_held_out_seeds(compiled):
    from aofstsm.tuning.search import evaluate

    base = _base().replace(**{"noise.power": 4e-8})
    table = evaluate({"a": base, "b": base.replace(**{"controller.k1": 5.0})}, seeds=[7, 8, 9])
    assert table["label"].tolist() == ["a", "b"] and (table["runs"] == 3).all()
    direct = [aofstsm.simulate(base.replace(seed=s)).metric("rmse_after") for s in (7, 8, 9)]
    assert table.loc[0, "rmse_after"] == pytest.approx(np.mean(direct))
    assert table.loc[0, "rmse_after_std"] == pytest.approx(np.std(direct))
    assert table.loc[0, "rmse_after_std"] > 0


@pytest.mark.parametrize("sampler", ["cmaes", "random", "nsga2", "tpe_multivariate"])
def test_tune_other_samplers(compiled, sampler):
    space = {"controller.k1": (1.0, 50.0, "log"), "controller.beta": (0.1, 0.99)}
    study, df = aofstsm.tune(
        _base(), space, "rmse_after", n_trials=6, batch_size=3, sampler=sampler, seed=2
    )
    assert len(study.trials) == 6 and df["status"].eq("ok").all()
    assert study.best_value == pytest.approx(df["rmse_after"].min())
