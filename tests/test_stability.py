"""Stability maps (aofstsm.study.stability): the grid's runs, the per-cell statistics, the heat
maps and the report's section, and one small study end to end."""

import numpy as np
import pandas as pd
import pytest

from aofstsm.study import stability as st
from aofstsm.study.definitions import expand_study, study_settings
from aofstsm.study.runner import run_study


def test_the_preset_expands_to_every_cell_times_every_seed():
    settings = study_settings("stability")
    runs = expand_study("stability")
    maps = settings["maps"]
    per_map = {
        name: len(m["x"]["levels"]) * len(m["y"]["levels"]) * settings["seeds"]
        for name, m in maps.items()
    }
    assert len(runs) == sum(per_map.values())
    of = [r for r in runs if r.case == "OF"]
    assert len(of) == per_map["OF"]
    assert {r.config.observer.feedback for r in of} == {"output"}
    # Cell (i, j) holds L = level_i and N = level_j × diag(0.5, 5); the seeds are 0 … n−1.
    for r in of[:: settings["seeds"]]:
        i, j = (int(v) for v in r.axis.split(","))
        assert r.config.observer.L == pytest.approx(maps["OF"]["x"]["levels"][i])
        level = maps["OF"]["y"]["levels"][j]
        assert list(r.config.controller.N) == pytest.approx([0.5 * level, 5.0 * level])
    cell = [r for r in of if r.axis == "0,0"]
    assert sorted(r.config.seed for r in cell) == list(range(settings["seeds"]))
    sf = [r for r in runs if r.case == "SF"]
    assert {(r.config.controller.beta, r.config.controller.nu) for r in sf} == {
        (b, n) for b in maps["SF"]["x"]["levels"] for n in maps["SF"]["y"]["levels"]
    }
    assert all(r.config.noise.power > 0 for r in runs)


@pytest.mark.parametrize("levels", [[], [0.0, 1.0], [-1.0], None])
def test_bad_levels_are_refused(levels):
    with pytest.raises(ValueError, match="levels"):
        st._values({"key": "controller.beta", "levels": levels}, "study.maps.SF.x")


def _table():
    rows = []
    # Cell (0, 0): 2 of 4 seeds diverge; (1, 0): all finish; (0, 1): all diverge.
    for cell, statuses, values in (
        ("0,0", ["ok", "diverged", "ok", "diverged"], [1e-3, np.nan, 3e-3, np.nan]),
        ("1,0", ["ok"] * 4, [1e-2, 2e-2, 4e-2, 3e-2]),
        ("0,1", ["diverged"] * 4, [np.nan] * 4),
        ("1,1", ["ok"] * 4, [5e-3] * 4),
    ):
        for s, v in zip(statuses, values, strict=True):
            rows.append({"case": "M", "axis": cell, "status": s, "rmse_after": v})
    return pd.DataFrame(rows)


MAPS = {
    "M": {
        "label": "m",
        "x": {"key": "controller.beta", "levels": [0.2, 0.8]},
        "y": {"key": "controller.nu", "levels": [0.5, 0.9]},
    }
}


def test_cells_count_divergence_over_all_seeds_and_take_the_median_of_the_rest():
    c = st.cells(_table()).set_index(["i", "j"])
    assert c.loc[(0, 0), "diverged_fraction"] == 0.5
    assert c.loc[(0, 0), "rmse_after"] == pytest.approx(2e-3)  # median of 1e-3, 3e-3
    assert c.loc[(1, 0), "rmse_after"] == pytest.approx(2.5e-2)
    assert c.loc[(0, 1), "diverged_fraction"] == 1.0 and np.isnan(c.loc[(0, 1), "rmse_after"])
    assert (c["n"] == 4).all()


def test_heat_maps_put_each_cell_where_its_levels_are_and_mark_lost_cells():
    fig = st.stability_figure(_table(), MAPS, "t")
    div_ax, rmse_ax = fig.axes[0], fig.axes[1]
    div = div_ax.get_images()[0].get_array()
    # Row j = y level j (ν), column i = x level i (β).
    assert div[0, 0] == 0.5 and div[1, 0] == 1.0 and div[0, 1] == 0.0
    rmse = rmse_ax.get_images()[0].get_array()
    assert np.ma.is_masked(rmse[1, 0]) and rmse[0, 1] == pytest.approx(2.5e-2)
    assert "×" in [t.get_text() for t in rmse_ax.texts]
    assert [t.get_text() for t in div_ax.get_xticklabels()] == ["0.2", "0.8"]


def test_report_section_lists_every_cell():
    text = st.markdown(_table(), MAPS)
    assert "| controller.nu \\ controller.beta | 0.2 | 0.8 |" in text
    assert "| 0.5 | 0.5 / 0.002 | 0 / 0.025 |" in text
    assert "| 0.9 | 1 / — | 0 / 0.005 |" in text
    assert "38 % of all runs diverged" in text  # 6 of 16


def test_a_small_study_end_to_end(tmp_path):
    overrides = [
        "T=0.2",
        "study.seeds=1",
        "study.maps.OF.x.levels=[1000.0,10000.0]",
        "study.maps.OF.y.levels=[0.1,1.0]",
        "study.maps.SF.x.levels=[0.5,0.99]",
        "study.maps.SF.y.levels=[0.8]",
    ]
    out = run_study("stability", overrides, tmp_path / "s", log=lambda *_: None)
    assert len(out.table) == 2 * 2 + 2 * 1
    names = {p.name for p in out.files}
    assert {"stability_stability.png", "stability_stability.pdf", "table.parquet"} <= names
    assert (out.table["status"] != "failed").all()
