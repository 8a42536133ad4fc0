"""The robustness study: its seeds, its statistics (bootstrap CI against the normal closed
form), its figure's bands and divergence notes."""

import numpy as np
import pandas as pd
import pytest

from aofstsm.study import figures
from aofstsm.study import robustness as rb
from aofstsm.study.definitions import _seeds, expand_study


def test_mean_ci_matches_the_normal_interval_for_a_large_sample():
    x = np.random.default_rng(3).normal(2.0, 0.5, 400)
    mean, lo, hi = rb.mean_ci(x)
    assert mean == pytest.approx(x.mean())
    half = 1.959964 * x.std(ddof=1) / np.sqrt(x.size)  # the CLT interval's half-width
    assert lo < mean < hi
    assert (hi - lo) / 2 == pytest.approx(half, rel=0.1)
    assert (mean - lo) == pytest.approx(hi - mean, rel=0.2)  # symmetric for a normal sample


def test_mean_ci_degenerate_samples():
    assert rb.mean_ci([1.5, 1.5, 1.5]) == (1.5, 1.5, 1.5)  # one value: a point, not NaN
    m, lo, hi = rb.mean_ci([2.0, np.nan])  # one finite value: a mean, no interval
    assert m == 2.0 and np.isnan(lo) and np.isnan(hi)
    assert all(np.isnan(rb.mean_ci([np.nan, np.inf])))


def _rows(case, controller, feedback, level, values, statuses):
    return [
        {
            "axis": "noise",
            "case": case,
            "controller": controller,
            "feedback": feedback,
            "level": level,
            "status": st,
            "rmse_after_j1": v,
            "rmse_after_j2": 1e-3,
            "chattering": 10.0 + v,
        }
        for v, st in zip(values, statuses, strict=True)
    ]


def test_summarise_counts_every_seed_and_averages_the_finished_ones():
    rows = _rows("A", "aofstsm", "SF", 1.0, [1.0, 3.0, 99.0], ["ok", "ok", "diverged"])
    s = rb.summarise(pd.DataFrame(rows)).iloc[0]
    assert (s["n"], s["diverged"]) == (3, 1)
    assert s["rmse_after_j1"] == pytest.approx(2.0)  # the diverged seed's 99 is not in it
    assert s["rmse_after_j1_low"] >= 1.0 and s["rmse_after_j1_high"] <= 3.0


def test_figure_draws_ci_bands_and_says_how_many_seeds_diverged():
    rng = np.random.default_rng(0)
    rows = []
    for level in (0.0, 1.0, 10.0):
        rows += _rows(
            "AOFSTSM (SF), printed",
            "aofstsm",
            "SF",
            level,
            1e-3 * (1 + rng.random(10)),
            ["ok"] * 10,
        )
        lost = 3 if level == 10.0 else 0
        rows += _rows(
            "AOFSTSM (SF), tuned",
            "aofstsm",
            "SF",
            level,
            1e-4 * (1 + rng.random(10)),
            ["diverged"] * lost + ["ok"] * (10 - lost),
        )
    fig = figures.robustness_figure(pd.DataFrame(rows), {"noise": {"label": "noise"}}, "r")
    first = fig.axes[0]
    assert len([c for c in first.collections if c.get_gid() == "ci"]) == 2  # one band a case
    texts = [t.get_text() for leg in fig.legends for t in leg.get_texts()]
    assert texts == ["AOFSTSM (SF), printed", "AOFSTSM (SF), tuned"]
    notes = [t.get_text() for t in first.texts if t.get_gid() == "note"]
    assert notes == ["diverged at level (seeds):\nAOFSTSM (SF), tuned: 10 (3/10)"]
    assert "mean over 10 noise seeds" in fig.get_suptitle()
    tuned = [ln for ln in first.get_lines() if ln.get_label() == "AOFSTSM (SF), tuned"][0]
    assert tuned.get_marker() == "s"


def test_the_preset_runs_every_point_over_its_seeds_at_printed_and_tuned_gains():
    runs = expand_study("robustness")
    cases = list(dict.fromkeys(r.case for r in runs))
    assert len(cases) == 6 and sum(c.endswith(figures.TUNED_SUFFIX) for c in cases) == 3
    axes = {r.axis for r in runs}
    assert axes == {"I1", "I2", "l1", "l2", "payload", "disturbance", "noise"}
    points = {}
    for r in runs:
        points.setdefault((r.case, r.axis, r.level), []).append(r.config.seed)
    assert all(sorted(s) == list(range(10)) for s in points.values())
    assert all(r.config.noise.power > 0 or r.level == 0.0 for r in runs)
    payload = [r for r in runs if r.axis == "payload" and r.level == 21.0][0]
    assert payload.config.plant.m2 == pytest.approx(2.1)  # 0.1 kg link + 2 kg payload
    tuned = [r for r in runs if r.case == "AOFSTSM (OF), tuned"][0].config
    assert tuned.observer.L == 2407.0 and tuned.controller.beta == 0.3833


@pytest.mark.parametrize("bad", [0, -2, True, "3", [1, "a"], []])
def test_bad_seeds_are_refused(bad):
    with pytest.raises(ValueError, match="study.seeds"):
        _seeds(bad)


def test_seeds_replicate_cases_without_axes_too():
    plain = expand_study("interpretations")
    seeded = expand_study("interpretations", ["+study.seeds=3"])
    assert len(seeded) == 3 * len(plain)
    for i, run in enumerate(plain):
        copies = seeded[3 * i : 3 * i + 3]
        assert [c.config.seed for c in copies] == [0, 1, 2]
        assert all(c.config.replace(seed=run.config.seed) == run.config for c in copies)


def test_every_point_is_the_config_its_overrides_compose_to():
    """Levels and seeds are applied to one composition per case: each run's config is still
    what Hydra composes from the run's own overrides."""
    from aofstsm.app.compose import compose, to_run_config

    runs = expand_study("robustness")
    for run in runs[:: len(runs) // 9]:
        assert run.config == to_run_config(compose(list(run.overrides))), run.label


def test_report_table_gives_each_level_its_mean_ci_and_lost_seeds():
    rows = _rows("A", "aofstsm", "SF", 0.5, [1.0, 3.0, 99.0], ["ok", "ok", "diverged"])
    rows += _rows("A", "aofstsm", "SF", 2.0, [4.0, 4.0, 4.0], ["ok"] * 3)
    text = rb.markdown(pd.DataFrame(rows), metrics=("rmse_after_j1",))
    line = next(x for x in text.splitlines() if x.startswith("| noise | A |"))
    cells = [c.strip() for c in line.strip("|").split("|")]
    assert cells[2].startswith("0.5: 2 [") and cells[2].endswith("†1/3")
    assert cells[3] == "2: 4 [4, 4]"  # equal values: a zero-width interval, nothing lost
