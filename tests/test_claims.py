"""The claims' decision rules and statistics (aofstsm/study/claims.py, docs/model.md §9).

The rules are checked on hand-made paired samples (no simulation); the statistics against
closed forms: Holm's adjustment by hand, the exact Wilcoxon signed-rank null distribution, the
probability of improvement by counting, and the bootstrap CI of a mean against the normal
interval it approaches.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from aofstsm.study import claims as cl


def side(values, tracking=None, status=None, metric="m"):
    n = len(values)
    return pd.DataFrame(
        {
            "status": status or ["ok"] * n,
            metric: np.asarray(values, dtype=float),
            "rmse_after": np.asarray(tracking if tracking is not None else [1e-3] * n, float),
        }
    )


def decide_one(rule, a, b, horizon=10.0):
    row = cl.compare(rule, a, b, "a", "b", "case", horizon)
    return cl.decide([row]).iloc[0]


# ----------------------------------------------------------------------------------------------
# The rules
# ----------------------------------------------------------------------------------------------

CONV = cl.Rule("2", "m", effect="difference", censored=True)
CHAT = cl.Rule("2", "m", precondition="matched", band=2.0)


def test_two_censored_sides_are_undecided():
    """Neither side converges in any pair: every pair ties, so no verdict (not `inf < inf`)."""
    nan = [math.nan] * 12
    r = decide_one(CONV, side(nan), side(nan))
    assert r["verdict"] == "undecided"
    assert r["p_value"] == 1.0  # all differences zero
    assert r["effect"] == 0.0
    assert (cl.outcome([math.nan], [math.nan]) == 0).all()


def test_converging_run_beats_a_censored_one():
    """a converges at 2 s in every pair, b never: a wins every pair and the claim holds."""
    a = side([2.0 + 0.01 * i for i in range(12)])
    b = side([math.nan] * 12)
    assert (cl.outcome(a["m"], b["m"]) == 1).all()
    r = decide_one(CONV, a, b)
    assert r["verdict"] == "holds"
    assert r["p_improve"] == 1.0
    # the effect is a bound: censored at the horizon 10 s, so a − b <= −(10 − 2.11)
    assert r["effect"] == pytest.approx(np.mean(a["m"]) - 10.0)
    # and the reverse comparison does not hold
    assert decide_one(CONV, b, a)["verdict"] == "does_not_hold"


def test_diverged_comparator_does_not_make_a_claim_hold():
    """b diverges in some pairs: a comparison with a failure on either side is undecided, however
    well a does on the pairs that remain."""
    n = 12
    a = side([1.0] * n)
    b = side([100.0] * n, status=["diverged"] * 3 + ["ok"] * (n - 3))
    r = decide_one(cl.Rule("3", "m"), a, b)
    assert r["b_failed"] == 3 and r["a_failed"] == 0
    assert r["verdict"] == "undecided"
    # every b diverged: still undecided, never `holds`
    b_all = side([100.0] * n, status=["diverged"] * n)
    assert decide_one(cl.Rule("3", "m"), a, b_all)["verdict"] == "undecided"
    # the same numbers without failures do decide (the failure alone blocks the verdict)
    assert decide_one(cl.Rule("3", "m"), a, side([100.0 + i for i in range(n)]))["verdict"] == (
        "holds"
    )


def test_non_tracking_run_does_not_chatter_less():
    """A run that does not track (RMSE 0.1 rad, it does not move) has low chattering, but
    chattering is compared only at matched tracking: undecided, not `holds`."""
    n = 12
    frozen = side([600.0 + i for i in range(n)], tracking=[0.1] * n)
    tracking = side([1.8e4 + i for i in range(n)], tracking=[1e-4] * n)
    r = decide_one(CHAT, frozen, tracking)
    assert not r["precondition_met"]
    assert r["verdict"] == "undecided"
    # at matched tracking (within 2x) the same chattering numbers do decide
    matched = side([600.0 + i for i in range(n)], tracking=[1.5e-4] * n)
    assert decide_one(CHAT, matched, tracking)["verdict"] == "holds"
    # two runs that both miss the reference match each other, but neither tracks: undecided
    also_frozen = side([1.8e4 + i for i in range(n)], tracking=[0.15] * n)
    r = decide_one(CHAT, frozen, also_frozen)
    assert not r["precondition_met"] and r["verdict"] == "undecided"


def test_tracks_precondition_needs_both_sides_within_the_bound():
    rule = cl.Rule("1", "rmse_after", precondition="tracks", bound=1e-2)
    n = 10
    a = side([1e-3 + 1e-5 * i for i in range(n)], tracking=[1e-3 + 1e-5 * i for i in range(n)])
    b_off = side([0.28] * n, tracking=[0.28] * n)
    assert decide_one(rule, a, b_off)["verdict"] == "undecided"
    b_on = side([5e-3] * n, tracking=[5e-3] * n)
    assert decide_one(rule, a, b_on)["verdict"] == "holds"


def test_no_significant_difference_is_undecided():
    """A sign that flips from pair to pair: no verdict either way."""
    a = side([1.0, 2.0, 1.0, 2.0, 1.0, 2.0, 1.0, 2.0])
    b = side([2.0, 1.0, 2.0, 1.0, 2.0, 1.0, 2.0, 1.0])
    r = decide_one(cl.Rule("x", "m", effect="difference"), a, b)
    assert r["verdict"] == "undecided"
    assert r["p_value"] == pytest.approx(1.0)


def test_single_sample_has_no_p_value_and_no_verdict():
    r = decide_one(cl.Rule("x", "m"), side([1.0]), side([2.0]))
    assert r["n"] == 1
    assert r["p_value"] is None or math.isnan(r["p_value"])
    assert r["verdict"] == "undecided"
    assert r["effect"] == pytest.approx(0.5)


def test_rule_refuses_bad_fields_naming_them():
    with pytest.raises(ValueError, match="precondition = 'tracking'"):
        cl.Rule("1", "m", precondition="tracking")
    with pytest.raises(ValueError, match="band = 0.5"):
        cl.Rule("1", "m", band=0.5)
    with pytest.raises(ValueError, match="censored metric needs effect='difference'"):
        cl.Rule("1", "m", censored=True)


def test_claims_table_has_exactly_the_columns():
    rows = [cl.compare(cl.Rule("1", "m"), side([1.0, 2.0]), side([2.0, 3.0]), "a", "b", "c", 1.0)]
    t = cl.claims_only(cl.decide(rows))
    assert tuple(t.columns) == cl.COLUMNS
    assert set(t["verdict"]) <= set(cl.VERDICTS)


# ----------------------------------------------------------------------------------------------
# Statistics against closed forms
# ----------------------------------------------------------------------------------------------


def test_holm_by_hand():
    # sorted 0.01, 0.03, 0.04 (m = 3): 3 * 0.01 = 0.03, 2 * 0.03 = 0.06, 1 * 0.04 -> max 0.06
    np.testing.assert_allclose(cl.holm([0.01, 0.04, 0.03]), [0.03, 0.06, 0.06])
    # capped at 1, NaN left out of m
    np.testing.assert_allclose(cl.holm([0.5, math.nan, 0.6]), [1.0, math.nan, 1.0])
    np.testing.assert_allclose(cl.holm([0.001]), [0.001])


def test_wilcoxon_exact_small_samples():
    """All n differences of one sign, distinct magnitudes: the exact two-sided p is 2 / 2^n
    (only the all-positive sign pattern reaches W = n(n+1)/2)."""
    for n in (5, 6, 8):
        d = np.arange(1, n + 1, dtype=float)
        assert cl.wilcoxon_p(d) == pytest.approx(2.0 / 2**n)
        assert cl.wilcoxon_p(-d) == pytest.approx(2.0 / 2**n)
    # n = 5 can never reach alpha = 0.05: a verdict needs n >= 6 pairs
    assert cl.wilcoxon_p(np.arange(1.0, 6.0)) > cl.ALPHA
    assert math.isnan(cl.wilcoxon_p([1.0]))


def test_probability_of_improvement_by_counting():
    # wins, wins, wins, tie, loss -> (3 + 0.5) / 5
    a = [1.0, 1.0, 1.0, 2.0, 3.0]
    b = [2.0, 2.0, 2.0, 2.0, 1.0]
    assert cl.probability_of_improvement(a, b) == pytest.approx(0.7)
    # censoring: a finite value beats NaN, two NaN tie
    assert cl.probability_of_improvement([1.0, math.nan], [math.nan, math.nan]) == 0.75


def test_bootstrap_ci_of_a_mean_matches_the_normal_interval():
    """For n = 400 normal differences the percentile / BCa CI of the mean is close to
    mean ± 1.96 s / sqrt(n)."""
    rng = np.random.default_rng(3)
    d = rng.normal(0.3, 1.0, 400)
    zeros = np.zeros_like(d)

    def mean_diff(a, b, axis=-1):
        return np.mean(a - b, axis=axis)

    lo, hi = cl.bootstrap_ci(d, zeros, mean_diff)
    half = 1.96 * d.std(ddof=1) / math.sqrt(len(d))
    assert lo == pytest.approx(d.mean() - half, abs=0.15 * half)
    assert hi == pytest.approx(d.mean() + half, abs=0.15 * half)


def test_bootstrap_ci_of_a_constant_effect_is_a_point():
    a = np.full(10, 2.0)
    b = np.full(10, 4.0)
    r = decide_one(cl.Rule("x", "m"), side(a), side(b))
    assert r["effect"] == pytest.approx(0.5)
    assert (r["ci_low"], r["ci_high"]) == pytest.approx((0.5, 0.5))
    assert r["verdict"] == "holds"


def test_ratio_effect_is_the_geometric_mean():
    a, b = [1.0, 4.0, 2.0], [2.0, 2.0, 8.0]
    r = cl.compare(cl.Rule("x", "m"), side(a), side(b), "a", "b", "c", 1.0)
    # (0.5 * 2 * 0.25) ** (1/3)
    assert r["effect"] == pytest.approx(0.25 ** (1 / 3))


# ----------------------------------------------------------------------------------------------
# aofstsm.compare: one batch over paired samples
# ----------------------------------------------------------------------------------------------


def test_compare_a_side_with_itself_finds_no_difference(compiled):
    """The same config on both sides: every pair ties exactly (paired samples, deterministic
    runs), so the effect is 1 with a point CI, p = 1 and no verdict."""
    import aofstsm

    a = aofstsm.RunConfig(T=1.0, output=aofstsm.OutputConfig(timeseries=False))
    rows = aofstsm.compare(a, a, rule=["tracking", "chattering"], seeds=6)
    assert tuple(rows.columns[: len(cl.COLUMNS)]) == cl.COLUMNS
    assert list(rows["effect"]) == [1.0, 1.0]
    assert list(rows["ci_low"]) == list(rows["ci_high"]) == [1.0, 1.0]
    assert list(rows["p_value"]) == [1.0, 1.0]
    assert set(rows["verdict"]) == {"undecided"}
    assert (rows["n"] == 6).all()
    assert rows["factors"].iloc[0] == "initial_condition, trajectory, plant"


def test_compare_refuses_bad_arguments_before_running():
    import aofstsm
    from aofstsm.config.tree import ConfigError

    a = aofstsm.RunConfig(T=1.0)
    with pytest.raises(ConfigError, match="rule"):
        aofstsm.compare(a, a, rule="faster")
    with pytest.raises(ConfigError, match="factors"):
        aofstsm.compare(a, a, factors=["weather"])
    with pytest.raises(ConfigError, match="noise"):
        aofstsm.compare(a, a, factors=["noise"])  # noise-free sides: seeds change nothing
    with pytest.raises(ConfigError, match="b.T"):
        aofstsm.compare(a, a.replace(T=2.0))
    with pytest.raises(ConfigError, match="seeds"):
        aofstsm.compare(a, a, seeds=0)


def test_samples_are_paired_and_reproducible():
    from aofstsm import RunConfig
    from aofstsm.study.compare import PLANT_KEYS, draw_samples

    base = RunConfig()
    s1 = draw_samples(base, ("initial_condition", "trajectory", "plant"), 5, seed=7)
    assert s1 == draw_samples(base, ("initial_condition", "trajectory", "plant"), 5, seed=7)
    for s in s1:
        assert all(-0.3 <= q <= 0.3 for q in s["plant.q0"])
        for key in PLANT_KEYS:
            assert 0.8 <= s[f"plant.{key}"] / getattr(base.plant, key) <= 1.2
        assert all(0.2 <= x <= 0.6 for x in s["trajectory.amplitude"])
        assert all(1.0 <= x <= 4.0 for x in s["trajectory.frequency"])


def test_sensitivity_counts_the_verdicts_a_threshold_flips():
    """One comparison: a tracks 10x better than b under the study's bound (0.01 rad); with the
    bound at 2e-3 b no longer tracks (undecided: one flip), and a rerun at another convergence
    tolerance where b converges first flips the convergence verdict."""
    from aofstsm.study import compare as cp

    n = 10
    settings = {
        "samples": n,
        "bound": 1e-2,
        "comparisons": [
            {
                "case": "c",
                "factors": ["initial_condition"],
                "a": {"A": ["controller=aofstsm"]},
                "b": {"B": ["controller=fonftsm"]},
                "rules": [
                    {"claim": "1", "metric": "rmse_after", "precondition": "tracks"},
                    {
                        "claim": "2",
                        "metric": "convergence_time",
                        "effect": "difference",
                        "censored": True,
                    },
                ],
            }
        ],
        "T_horizon": 10.0,
        "study_values": {"metrics.convergence_tol": 0.01},
    }
    rows = []
    for axis, a_conv, b_conv in (("sample", 1.0, 3.0), ("metrics.convergence_tol=0.02", 3.0, 1.0)):
        for side, rmse, conv in (("A", 4e-4, a_conv), ("B", 4e-3, b_conv)):
            for i in range(n):
                rows.append(
                    {
                        "experiment": "x",
                        "case": f"c | {side}",
                        "axis": axis,
                        "level": i,
                        "status": "ok",
                        "noise_power": 0.0,
                        "t_stop": 10.0,
                        "rmse_after": rmse * (1 + 0.01 * i),
                        "convergence_time": conv + 0.01 * i,
                    }
                )
    table = pd.DataFrame(rows)
    base = cp.evaluate(table, settings, "x")
    assert list(base["verdict"]) == ["holds", "holds"]
    sens = cp.sensitivity(table, settings, "x", base).set_index(["threshold", "value"])
    assert sens.loc[("bound", 2e-3), "flipped"] == 1  # b's 4e-3 rad no longer "tracks"
    assert sens.loc[("bound", 1e-2), "flipped"] == 0
    assert sens.loc[("metrics.convergence_tol", 0.02), "flipped"] == 1
    assert sens.loc[("metrics.convergence_tol", 0.02), "does_not_hold"] == 1


# ----------------------------------------------------------------------------------------------
# Which chattering metric decides (docs/model.md §8–§9)
# ----------------------------------------------------------------------------------------------


def _torque_metrics(tau, h, transient, fc):
    """TV per second and ``chattering_hf`` of a torque array ``tau`` (steps, n) through the
    jitted accumulate/finalize the kernel calls, with the tracking error at 0."""
    from aofstsm import metrics as met

    steps, n = tau.shape
    acc = np.empty((n, met.N_ACC))
    met.reset(acc)
    hp = met.highpass_coeffs(fc, h)
    e = np.zeros(n)
    for k in range(steps):
        met.accumulate(acc, k, k * h, h, e, np.ascontiguousarray(tau[k]), transient, 0.01, hp)
    out = np.empty((n, met.N_METRICS))
    met.finalize(acc, steps, h, (steps - 1) * h, out, False, steps)
    return out[:, met.METRIC_NAMES.index("chattering")], out[
        :, met.METRIC_NAMES.index("chattering_hf")
    ]


def _chattering_rules():
    """Every chattering rule the claims study decides (conf/experiment/claims.yaml), and the
    one a user names by word in aofstsm.compare."""
    from aofstsm.study import compare as cp
    from aofstsm.study.definitions import study_settings

    rules = {r for c in cp.comparisons(study_settings("claims")) for r in c.rules}
    chat = [r for r in rules if "chatter" in r.statement]
    assert chat, "the claims study has chattering rules (claims 2 and 3)"
    return [*chat, cp.RULES["chattering"]]


def test_chattering_verdict_follows_the_high_frequency_rms_not_the_total_variation():
    """Paired runs at matched tracking: ``slow`` swings its torque by ±50 N·m at 5 Hz (a
    low-frequency limit cycle), ``fast`` chatters by ±1 N·m at 200 Hz around a constant. The
    total variation per second says the slow run chatters more (4 A f: 1000 against 800 N·m/s);
    the RMS above the 50 Hz cutoff says the fast one does (≈ A (f/f_c)² / √2 = 0.35 against
    ≈ A / √2 = 0.7 N·m). The claims' rules decide on the latter: "slow chatters less" holds."""
    h, transient, fc, n = 1e-3, 1.0, 50.0, 12
    t = np.arange(2001) * h
    rng = np.random.default_rng(3)
    slow, fast = [], []
    for _ in range(n):
        scale, phase = rng.uniform(0.95, 1.05), rng.uniform(0, 2 * np.pi)
        tau = np.stack(
            [
                50.0 * scale * np.sin(2 * np.pi * 5.0 * t + phase),
                10.0 + 1.0 * scale * np.sin(2 * np.pi * 200.0 * t + phase),
            ],
            axis=1,
        )
        tv, hf = _torque_metrics(tau, h, transient, fc)
        slow.append((tv[0], hf[0]))
        fast.append((tv[1], hf[1]))
    slow, fast = np.array(slow), np.array(fast)
    assert np.all(slow[:, 0] > fast[:, 0])  # the total variation: slow "chatters more"
    assert np.all(slow[:, 1] < fast[:, 1])  # the high-frequency RMS: fast chatters more
    track = 1e-3 * (1 + 0.01 * np.arange(n))

    def frame(values):
        return pd.DataFrame(
            {
                "status": ["ok"] * n,
                "chattering": values[:, 0],
                "chattering_hf": values[:, 1],
                "rmse_after": track,
            }
        )

    for rule in _chattering_rules():
        assert rule.metric == "chattering_hf" and rule.precondition == "matched"
        assert decide_one(rule, frame(slow), frame(fast))["verdict"] == "holds"
        # the same rule on the total variation would say the opposite
        tv_rule = cl.Rule(rule.claim, "chattering", precondition="matched")
        assert decide_one(tv_rule, frame(slow), frame(fast))["verdict"] == "does_not_hold"


def test_torque_limit_and_cutoff_reruns_are_the_stated_settings():
    """``torque_limit`` = v reruns each sample with ``actuator=limited`` at v × 2 × the peak
    inverse-dynamics torque of that sample's own plant and trajectory; a cutoff rerun only the
    comparisons whose rules read ``chattering_hf``; a bad value is refused naming the field."""
    from aofstsm.config.tree import ConfigError
    from aofstsm.study import compare as cp
    from aofstsm.tuning.convergence import torque_limits

    def settings(rules, reruns):
        return {
            "samples": 3,
            "reruns": reruns,
            "comparisons": [
                {
                    "case": "c",
                    "factors": ["initial_condition", "trajectory", "plant"],
                    "a": {"A": ["controller=aofstsm"]},
                    "b": {"B": ["controller=fonftsm"]},
                    "rules": rules,
                }
            ],
        }

    chat = [{"claim": "2", "metric": "chattering_hf", "precondition": "matched"}]
    runs = cp.claim_runs(
        "x",
        settings(chat, {"torque_limit": [0.5, 2.0], "metrics.chattering_cutoff": [100.0]}),
        ("T=1.2",),
    )
    samples = {(r[1], r[5]): r[3] for r in runs if r[4] == "sample"}
    assert len(samples) == 6 and all(c.actuator.kind == "ideal" for c in samples.values())
    for _label, case, _, config, axis, i in runs:
        base = samples[(case, i)]
        if axis.startswith("torque_limit="):
            v = float(axis.partition("=")[2])
            assert config.actuator.kind == "limited"
            np.testing.assert_allclose(
                config.actuator.tau_max, v * np.asarray(torque_limits(base, 2.0, 2001)), rtol=1e-3
            )
            assert config.replace(**{"actuator.kind": "ideal", "actuator.tau_max": None}) == base
        elif axis != "sample":
            assert (
                axis == "metrics.chattering_cutoff=100" and config.metrics.chattering_cutoff == 100
            )
    # the perturbed plants differ per sample, so their limits do
    limits = {r[3].actuator.tau_max for r in runs if r[4] == "torque_limit=2"}
    assert len(limits) == 3
    # a cutoff moves no rule on the RMSE: that comparison does not rerun
    track = [{"claim": "1", "metric": "rmse_after", "precondition": "tracks"}]
    runs = cp.claim_runs("x", settings(track, {"metrics.chattering_cutoff": [100.0]}), ("T=1.2",))
    assert {r[4] for r in runs} == {"sample"}
    with pytest.raises(ConfigError, match="study.reruns.metrics.chattering_cutoff"):
        cp.claim_runs("x", settings(chat, {"metrics.chattering_cutoff": [600.0]}), ("T=1.2",))
    with pytest.raises(ConfigError, match="study.reruns.torque_limit"):
        cp.claim_runs("x", settings(chat, {"torque_limit": [0.0]}), ("T=1.2",))
