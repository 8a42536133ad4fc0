"""One figure per setting (``study.figure_split``): the PUMA 560 study draws, for each
feedback × noise setting, the three controllers' tracking errors and torques, and no figure
mixes a noisy trace with a clean one."""

import numpy as np
import pytest

from aofstsm.study import figures
from aofstsm.study.definitions import expand_study, study_settings
from aofstsm.study.runner import _split_keys


def test_puma_runs_split_into_four_settings_of_three_controllers():
    runs = expand_study("puma560")
    keys = study_settings("puma560")["figure_split"]["tracking_error"]
    groups = figures.split_runs(runs, keys)
    assert {suffix for suffix, _ in groups} == {"sf_clean", "sf_noise", "of_clean", "of_noise"}
    for (_, title), idx in groups.items():
        group = [runs[i].config for i in idx]
        assert sorted(c.controller.kind for c in group) == ["aofstsm", "fonftsm", "ofstsm"]
        # Within a figure: one feedback, one noise setting (what the title names).
        assert len({c.observer.feedback for c in group}) == 1
        assert len({c.noise.power > 0 for c in group}) == 1
        noisy = group[0].noise.power > 0
        assert ("paper's noise" in title) == noisy and ("no noise" in title) == (not noisy)
    assert sum(len(i) for i in groups.values()) == len(runs)  # every run in one figure


def test_split_keys_by_figure_and_for_all():
    split = {"tracking_error": ["feedback"], "torque": ["controller", "noise"]}
    assert _split_keys(split, "torque") == ["controller", "noise"]
    assert _split_keys(split, "position") == []  # not named: drawn whole
    assert _split_keys(["noise"], "position") == ["noise"]
    assert _split_keys(None, "torque") == []


def test_an_unknown_split_key_is_refused_naming_what_is_allowed():
    runs = expand_study("puma560")[:1]
    with pytest.raises(ValueError, match="'beta' is not allowed.*'feedback', 'noise'"):
        figures.split_runs(runs, ["beta"])


class _Result:
    """Just what a figure reads of a run's result: clean vs noisy torques."""

    def __init__(self, n_joints, noisy, seed):
        from aofstsm.kernels.layout import SIGNAL_NAMES

        t = np.linspace(0.0, 2.0, 201)
        rng = np.random.default_rng(seed)
        ts = np.zeros((t.size, n_joints, len(SIGNAL_NAMES)))
        tau = np.sin(t)[:, None] + (rng.normal(0, 5.0, (t.size, n_joints)) if noisy else 0.0)
        ts[:, :, SIGNAL_NAMES.index("tau")] = tau
        self.t, self.timeseries, self.status, self.t_stop = t, ts, "ok", 2.0
        self.metrics = np.zeros((n_joints, 3))


def test_a_split_torque_figure_holds_one_trace_per_panel_and_no_noisy_one():
    runs = expand_study("puma560")
    groups = figures.split_runs(runs, ["feedback", "noise"])
    idx = groups[next(k for k in groups if k[0] == "sf_clean")]
    part = [runs[i] for i in idx]
    results = [_Result(6, r.config.noise.power > 0, i) for i, r in enumerate(part)]
    fig = figures.torque_figure(part, results, "t")
    traces = [
        [ln for ln in ax.get_lines() if ln.get_gid() is None and len(ln.get_xdata()) > 1]
        for ax in fig.axes
    ]
    assert len(fig.axes) == 6 * 2 * 3  # 6 joints × (run, zoom) × 3 controllers
    assert all(len(t) == 1 for t in traces)
    texts = [t.get_text() for leg in fig.legends for t in leg.get_texts()]
    assert len(texts) == 3 and not [t for t in texts if "noise" in t.replace("no noise", "")]
