"""The tuned comparison's adaptive budget: aofstsm.tuning.convergence.until_plateau on hand-made
score curves, the study's budget settings, and tuning sessions that share one kernel call."""

import math

import numpy as np
import pytest

import aofstsm
from aofstsm.config.tree import ConfigError
from aofstsm.tuning import convergence as cv


def _curves(score, seeds):
    """An ``advance`` over hand-made per-seed score curves ``score(seed, trial)``; it records the
    sizes it was asked for."""
    sizes, done = [], [0]

    def advance(n):
        sizes.append(n)
        done[0] += n
        return [[score(s, i) for i in range(done[0])] for s in seeds]

    return advance, sizes


def test_adaptive_budget_stops_when_the_plateau_rule_holds():
    # Seed s scores max(10 - i, 2) + s at trial i: the median of seeds 0, 1, 5 is seed 1's
    # curve, b[i] = max(11 - i, 3), flat from trial 8 on. At 8 trials the tail is trials 6-7:
    # b[5] = 6 -> b[7] = 4, 33 % better, no plateau. At 12 the tail is trials 9-11 and
    # b[8] = b[11] = 3: 0 % better, a plateau, after one step of 4.
    advance, sizes = _curves(lambda s, i: max(10.0 - i, 2.0) + s, seeds=(0, 1, 5))
    got = cv.until_plateau(advance, start=8, step=4, cap=32)
    assert sizes == [8, 4]
    assert got["trials"] == 12 and got["plateau"] and not got["capped"]
    assert got["improvement"] == 0.0 and got["steps"] == 2
    assert [len(v) for v in got["values"]] == [12, 12, 12]


def test_adaptive_budget_runs_to_its_cap_when_the_rule_never_holds():
    # Halving every trial: the last quarter always improves by far more than 1 %. The cap (30)
    # is not a multiple of the step: the last step is cut to 2.
    advance, sizes = _curves(lambda s, i: (1.0 + s) * 0.5**i, seeds=(0, 1, 2, 3, 4))
    got = cv.until_plateau(advance, start=8, step=4, cap=30)
    assert sizes == [8, 4, 4, 4, 4, 4, 2]
    assert got["trials"] == 30 and not got["plateau"] and got["capped"]
    # the improvement the rule saw at the cap: b[k] -> b[29] with k = 30 - ceil(7.5) - 1 = 21
    assert got["improvement"] == pytest.approx(1.0 - 0.5**8)


def test_adaptive_budget_with_cap_equal_to_start_is_a_fixed_budget():
    advance, sizes = _curves(lambda s, i: 0.5**i, seeds=(0,))
    got = cv.until_plateau(advance, start=16, step=8, cap=16)
    assert sizes == [16] and got["trials"] == 16 and got["capped"]
    # a plateau at the start stops there too
    advance, sizes = _curves(lambda s, i: 1.0, seeds=(0, 1))
    got = cv.until_plateau(advance, start=16, step=8, cap=64)
    assert sizes == [16] and got["plateau"]


@pytest.mark.filterwarnings("ignore:All-NaN slice:RuntimeWarning")
def test_adaptive_budget_scores_failures_like_the_plateau_rule():
    # every trial failed (NaN): the rule cannot hold, so the budget runs to the cap
    advance, sizes = _curves(lambda s, i: math.nan, seeds=(0, 1, 2))
    got = cv.until_plateau(advance, start=4, step=4, cap=12)
    assert sizes == [4, 4, 4] and not got["plateau"] and math.isnan(got["improvement"])


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"start": 0, "step": 4, "cap": 8}, "start 0"),
        ({"start": 8, "step": 0, "cap": 8}, "step 0"),
        ({"start": 8, "step": 4, "cap": 4}, "cap 4: at least start"),
        ({"start": 8, "step": 4.0, "cap": 16}, "step 4.0"),
    ],
)
def test_adaptive_budget_refuses_bad_settings_before_any_trial(kwargs, match):
    advance, sizes = _curves(lambda s, i: 1.0, seeds=(0,))
    with pytest.raises(ValueError, match=match):
        cv.until_plateau(advance, **kwargs)
    assert sizes == []


def test_adaptive_budget_checks_what_advance_returns():
    with pytest.raises(ValueError, match="advance returned"):
        cv.until_plateau(lambda n: [[1.0] * (n - 1)], start=4, step=4, cap=8)


def test_trial_budget_of_the_study_settings():
    from aofstsm.study.comparison import trial_budget

    assert trial_budget({"n_trials": 128, "batch_size": 32, "max_trials": 192}) == (128, 32, 192)
    assert trial_budget({"n_trials": 64, "batch_size": 32}) == (64, 32, 64)  # fixed budget
    assert trial_budget({"n_trials": 64, "batch_size": 32, "max_trials": None}) == (64, 32, 64)
    with pytest.raises(ConfigError, match="study.max_trials"):
        trial_budget({"n_trials": 128, "batch_size": 32, "max_trials": 64})
    with pytest.raises(ConfigError, match="study.batch_size"):
        trial_budget({"n_trials": 128, "batch_size": 0, "max_trials": 256})


def _base():
    return aofstsm.RunConfig().replace(
        **{"T": 1.5, "metrics.transient": 0.5, "memory.kind": "soe", "output.timeseries": False}
    )


def test_sessions_in_one_kernel_call_give_what_separate_tunes_give(monkeypatch, compiled):
    """Two sampler seeds' batches in one kernel call: the same trials and scores as two
    separate tune() calls with those seeds, in half the kernel calls."""
    from aofstsm.engine import run as engine
    from aofstsm.tuning import objective as ob
    from aofstsm.tuning.search import TuningSession, distribution, run_sessions

    space = {"controller.k1": (1.0, 50.0, "log"), "controller.N[1]": (0.05, 5.0)}
    separate = [
        aofstsm.tune(_base(), space, "rmse_after", n_trials=6, batch_size=3, seed=s)[0]
        for s in (1, 2)
    ]
    calls = []
    real = engine.simulate_batch

    def counting(configs, threads=None, **options):
        calls.append(len(configs))
        return real(configs, threads=threads, **options)

    monkeypatch.setattr(engine, "simulate_batch", counting)
    dists = {k: distribution(v) for k, v in space.items()}
    obj = ob.from_app({"metric": "rmse_after"})
    sessions = [TuningSession(_base(), dists, obj, "tpe", s, 3) for s in (1, 2)]
    for _ in range(2):
        run_sessions(sessions, 3)
    assert calls == [6, 6]
    for one, session in zip(separate, sessions, strict=True):
        a = sorted(one.trials, key=lambda t: t.number)
        b = sorted(session.study.trials, key=lambda t: t.number)
        assert [t.params for t in a] == [t.params for t in b]
        np.testing.assert_array_equal([t.value for t in a], [t.value for t in b])
    frame = sessions[0].frame()
    assert frame["trial"].tolist() == list(range(6))
    assert frame.attrs["timing"]["trials"] == 6 and frame.attrs["timing"]["runs"] == 6


def test_start_point_round_trips_through_apply_params():
    """The printed gains as a trial: applied back, they give the base config's values; a value
    outside its range is clipped to the nearer end; a searched-as-one key whose joints differ is
    left to the sampler."""
    from aofstsm.tuning.search import apply_params, start_point

    base = _base().replace(**{"controller.N": (0.5, 5.0), "controller.k2": (3.0, 4.0)})
    space = {
        "controller.N[0]": (0.01, 20.0, "log"),
        "controller.N[1]": (0.01, 50.0, "log"),
        "controller.k1": (1.0, 1000.0, "log"),
        "controller.beta": (0.05, 0.99),
        "controller.nu": (0.5, 0.95),
    }
    point = start_point(base, space)
    assert point == {
        "controller.N[0]": 0.5,
        "controller.N[1]": 5.0,
        "controller.k1": base.controller.k1,
        "controller.beta": base.controller.beta,
        "controller.nu": base.controller.nu,
    }
    again = apply_params(base, point)
    assert again.controller == base.controller
    clipped = start_point(base, {"controller.N[1]": (0.01, 2.0), "controller.k1": (100.0, 200.0)})
    assert clipped == {"controller.N[1]": 2.0, "controller.k1": 100.0}
    assert start_point(base, {"controller.k2": (0.5, 500.0, "log")}) == {}  # (3, 4): not one
    assert start_point(base, {"controller.k2[1]": (0.5, 500.0, "log")}) == {"controller.k2[1]": 4.0}


def test_enqueued_start_point_is_every_sessions_first_trial():
    from aofstsm.tuning import objective as ob
    from aofstsm.tuning.search import TuningSession, distribution

    space = {"controller.k1": (1.0, 50.0, "log"), "controller.beta": (0.05, 0.99)}
    dists = {k: distribution(v) for k, v in space.items()}
    first = {"controller.k1": 7.0, "controller.beta": 0.5}
    obj = ob.from_app({"metric": "rmse_after"})
    session = TuningSession(_base(), dists, obj, "tpe", 3, 4, enqueue=[first])
    configs = session.prepare(4)
    assert session.study.trials[0].params == first
    assert configs[0].controller.k1 == 7.0 and configs[0].controller.beta == 0.5
    assert session.study.trials[1].params != first  # then the sampler's own
