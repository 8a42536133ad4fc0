"""Studies (conf/experiment/): presets compose and run, writers produce what they promise."""

from pathlib import Path

import pandas as pd
import pytest

import aofstsm
from aofstsm.results.read import load
from aofstsm.study import claims as cl
from aofstsm.study import drawing, expand_study, run_study
from aofstsm.study import figures as fig_module
from aofstsm.study.report import PICTURE_TOL, claim1_margin, picture
from aofstsm.study.runner import MD_COLUMNS, TABLE_METRICS, markdown_table

PRESETS = [
    "fig2_beta",
    "figs3_5_clean",
    "figs6_8_noise",
    "fig2_beta_matched",
    "figs3_5_matched",
    "figs6_8_matched",
    "interpretations",
    "claim1_search",
    "claim2_search",
    "puma560",
    "claims",
]
#: Studies of their own that the paper's report has a section for (not in its include).
STANDALONE = ["robustness", "stability"]
SHORT = ["T=1.2"]  # past the 1 s transient, so "after" metrics exist


@pytest.mark.parametrize("name", PRESETS + STANDALONE)
def test_every_preset_composes_to_valid_runs(name):
    runs = expand_study(name, SHORT)
    assert runs and all(r.config.T == 1.2 for r in runs)
    assert len({r.label for r in runs}) == len(runs)


def test_claims_preset_pairs_its_samples():
    """Both sides of a comparison run the same draws: same q0, trajectory and plant per sample
    without noise, the same seeds (and nominal plant) with noise."""
    runs = expand_study("claims", SHORT)
    by_case = {}
    for r in runs:
        by_case.setdefault(r.case, []).append(r)
    a = by_case["as printed, SF, no noise | AOFSTSM (SF)"]
    b = by_case["as printed, SF, no noise | FONFTSM (SF)"]
    assert len(a) == len(b) == 30
    for ra, rb in zip(a, b, strict=True):
        assert ra.config.plant == rb.config.plant
        assert ra.config.trajectory == rb.config.trajectory
        assert ra.config.controller.kind == "aofstsm" and rb.config.controller.kind == "fonftsm"
    assert len({r.config.plant.q0 for r in a}) == 30  # the initial condition varies
    assert {r.config.trajectory.kind for r in a} == {"sines"}
    na = by_case["as printed, SF, noise | AOFSTSM (SF)"]
    nb = by_case["as printed, SF, noise | FONFTSM (SF)"]
    assert [r.config.seed for r in na] == [r.config.seed for r in nb]
    assert len({r.config.seed for r in na}) == 30
    assert all(r.config.noise.power > 0 for r in na)
    intended = by_case["as intended, SF, no noise | AOFSTSM (SF)"]
    assert all(tuple(r.config.controller.N) == (0.5, 5.0) for r in intended)


def test_grid_presets_match_their_multirun_grid():
    labels = [r.label for r in expand_study("figs3_5_clean")]
    assert labels == ["AOFSTSM (SF)", "AOFSTSM (OF)", "FONFTSM (SF)", "FONFTSM (OF)"]
    noise = expand_study("figs6_8_noise")
    assert all(r.config.noise.power == 4e-8 for r in noise)
    betas = [r.config.controller.beta for r in expand_study("fig2_beta")]
    assert betas == [0.1, 0.5, 0.99]


@pytest.fixture(scope="module")
def paper_run(tmp_path_factory, compiled):
    out = tmp_path_factory.mktemp("paper")
    captured = []
    original = fig_module._save

    def capture(fig, path):
        captured.append(
            (Path(path).name, [ax for ax in fig.axes if ax.get_label() != "<colorbar>"])
        )
        return original(fig, path)

    fig_module._save = capture
    try:  # figure_workers=0 (the default): figures drawn here, where capture sees them
        outcome = run_study("paper", SHORT, out, log=lambda *_: None)
    finally:
        fig_module._save = original
    return out, outcome, dict(captured)


def test_a_worker_draws_the_figures_a_study_announces(tmp_path, compiled):
    runs = expand_study("figs3_5_clean", SHORT)
    results = list(aofstsm.simulate_batch([r.config for r in runs]))
    here = drawing.draw("torque", runs, results, tmp_path / "here", "t", path=tmp_path / "here")
    with drawing.figure_worker(2):
        announced = drawing.draw(
            "torque", runs, results, tmp_path / "there", "t", path=tmp_path / "there"
        )
        assert drawing._state["pool"] is not None
    assert [p.suffix for p in announced] == [p.suffix for p in here] == [".png", ".pdf"]
    for a, b in zip(here, announced, strict=True):
        assert b.is_file() and b.stat().st_size > 0
        assert b.read_bytes()[:4] == a.read_bytes()[:4]  # same formats: PNG, PDF
    # A figure that fails in the worker fails the block, as it would in-process.
    with pytest.raises(IndexError), drawing.figure_worker(2):
        drawing.draw("torque", runs[:0], results[:0], tmp_path / "x", "t", path=tmp_path / "x")


def test_figure_workers_start_and_import_when_the_block_opens():
    # Before any figure: the workers start at once and import what drawing needs, while the
    # study is still being read (a pool starts its workers only as figures come otherwise).
    import time

    with drawing.figure_worker(2):
        pool = drawing._state["pool"]
        deadline = time.monotonic() + 60
        while len(pool._processes) < 2 and time.monotonic() < deadline:
            time.sleep(0.05)
        assert len(pool._processes) == 2  # each given the import as its first task


def test_paper_study_writes_every_file(paper_run):
    out, outcome, _ = paper_run
    for name in ("fig2_beta", "figs3_5_clean", "figs6_8_noise"):
        assert (out / name / "table.parquet").stat().st_size > 0
        # The runs are a results dataset like a sweep's: aofstsm.results.read.load reads them.
        summary = load(out / name)
        assert len(summary) == len(expand_study(name, SHORT))
        assert set(summary["status"]) <= {"ok", "diverged"}
        series = load(out / name, "timeseries")
        assert series["run_id"].nunique() == len(summary)
        assert list((out / name).glob("*.png")) and list((out / name).glob("*.pdf"))
    assert (out / "REPORT.md").exists() and (out / "table.md").exists()
    assert not any((out / name).exists() for name in STANDALONE)  # studies of their own
    assert not list(out.rglob("*.tmp"))


def test_figures_have_one_panel_per_joint(paper_run):
    _, _, captured = paper_run
    assert len(captured["figs3_5_clean_position"]) == 2
    # Per joint: (whole run, chattering zoom) per controller, each on its own scale.
    assert len(captured["figs3_5_clean_torque"]) == 2 * 2 * 2
    # Whole run + β difference per joint; whole run + zoom + OF − SF per joint.
    assert len(captured["fig2_beta_tracking_error_difference"]) == 4
    assert len(captured["figs3_5_clean_tracking_error"]) == 6
    # Noisy runs: positions and the RMS of q̂ − q and of q̂̇ − q̇ per joint.
    assert len(captured["figs6_8_noise_position"]) == 6
    for ax in captured["figs3_5_clean_position"]:
        assert ax.get_ylabel().endswith("[rad]")
    (legend,) = captured["figs3_5_clean_position"][0].figure.legends
    labels = [t.get_text() for t in legend.get_texts()]
    assert "desired $q_d$" in labels and "FONFTSM (SF)" in labels


def test_table_has_spec_metrics_and_markdown_comes_from_parquet(paper_run):
    out, outcome, _ = paper_run
    table = pd.read_parquet(out / "table.parquet")
    assert set(TABLE_METRICS) <= set(table.columns)
    assert {"rmse_after_j1", "rmse_after_j2", "convergence_time_j1", "status"} <= set(table.columns)
    assert len(table) == len(outcome.table) == sum(len(expand_study(p, SHORT)) for p in PRESETS)
    assert (out / "table.md").read_text() == markdown_table(table, MD_COLUMNS)
    sub = pd.read_parquet(out / "figs3_5_clean" / "table.parquet")
    assert (out / "figs3_5_clean" / "table.md").read_text() == markdown_table(sub, MD_COLUMNS)


def test_report_numbers_are_the_tables(paper_run):
    out, outcome, _ = paper_run
    report = (out / "REPORT.md").read_text()
    fig2 = outcome.table[outcome.table["experiment"] == "fig2_beta"]
    assert f"{fig2['rmse_after'].iloc[0]:.4g}" in report
    assert claim1_margin(outcome.table) in report


def test_paper_writes_the_claims_table_and_its_report_section(paper_run):
    """claims.parquet (exact columns) at the paper's top and in the claims part; REPORT.md's
    verdicts are its rows."""
    out, _, _ = paper_run
    claims = pd.read_parquet(out / "claims.parquet")
    assert tuple(claims.columns) == cl.COLUMNS
    assert set(claims["verdict"]) <= set(cl.VERDICTS)
    assert (claims["n"] == 30).all()
    assert set(claims["claim"]) == {"1", "2", "3", "C"}
    part = pd.read_parquet(out / "claims" / "claims.parquet")
    assert tuple(part.columns) == cl.COLUMNS and len(part) == len(claims)
    report = (out / "REPORT.md").read_text()
    for _, r in claims.iterrows():
        assert f"| {r['claim']} | {r['case']} | {r['metric']} | {r['a']} | {r['b']} |" in report
    counts = claims["verdict"].value_counts()
    assert ", ".join(f"{counts.get(v, 0)} {v}" for v in cl.VERDICTS) in report
    # a comparison with a failed run is never `holds`
    failed = claims[(claims["a_failed"] > 0) | (claims["b_failed"] > 0)]
    assert (failed["verdict"] == "undecided").all()
    sens = pd.read_parquet(out / "claims" / "sensitivity.parquet")
    assert set(sens["threshold"]) == {"bound", "band"}
    assert (out / "claims" / "claims_sensitivity.png").exists()


def _fig2_table(values):
    rows = [
        {"experiment": "fig2_beta", "beta": b, "status": "ok", "rmse_after": v}
        for b, v in values.items()
    ]
    return pd.DataFrame(rows)


def test_claim1_margin_is_over_the_runner_up():
    """The margin is best vs second best, not the max–min spread (1.0 vs 1.1 here, not 1.5)."""
    line = claim1_margin(_fig2_table({0.1: 1.5, 0.5: 1.1, 0.99: 1.0}))
    assert "best β by overall RMSE after 1 s is 0.99, 10 % below the runner-up β = 0.5" in line


def test_study_script_refuses_bad_values_before_writing(tmp_path, capsys, monkeypatch):
    from aofstsm.engine import run as engine
    from aofstsm.study.runner import main

    monkeypatch.setattr(engine, "ensure_compiled", lambda: pytest.fail("compiled a bad study"))
    with pytest.raises(SystemExit) as info:
        main("fig2_beta", ["--out", str(tmp_path / "out"), "T=-1"])
    assert info.value.code == 2
    assert "T = -1.0 is not allowed" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_report_puts_as_printed_next_to_as_intended(paper_run):
    out, outcome, captured = paper_run
    report = (out / "REPORT.md").read_text()
    assert "## As printed and as intended (Figs. 2–8)" in report
    for group in ("Fig. 2", "Figs. 3–5", "Figs. 6–8"):
        assert f"- {group}: the paper's picture is reproduced by **" in report
    # Side by side: each printed figure with its matched twin in one table row.
    assert (
        "| ![figs3_5_clean torque](figs3_5_clean/figs3_5_clean_torque.png) | "
        "![figs3_5_matched torque](figs3_5_matched/figs3_5_matched_torque.png) |"
    ) in report
    # The matched twins draw the same figures as the printed studies.
    assert (
        "figs3_5_matched_torque" in captured
        and "fig2_beta_matched_tracking_error_difference" in (captured)
    )
    matched = outcome.table[outcome.table["experiment"] == "figs3_5_matched"]
    assert set(matched["N"]) == {"(0.5, 5.0)"}


def _clean_table(rmse_j2, fon_chatter):
    rows = []
    for exp in ("figs3_5_clean", "figs3_5_matched"):
        for ctl, fb in (("aofstsm", "SF"), ("aofstsm", "OF"), ("fonftsm", "SF")):
            rows.append(
                {
                    "experiment": exp,
                    "label": f"{ctl} {fb}",
                    "controller": ctl,
                    "feedback": fb,
                    "status": "ok",
                    "rmse_after_j1": 1e-3,
                    "rmse_after_j2": rmse_j2[exp] if ctl == "aofstsm" else 1e-3,
                    "convergence_time_j1": 1.0,
                    "convergence_time_j2": 1.0,
                    "chattering": fon_chatter if ctl == "fonftsm" else 10.0,
                    "peak_torque": 1.0,
                }
            )
    return pd.DataFrame(rows)


def _chatter_claims(printed: str, intended: str) -> pd.DataFrame:
    return pd.DataFrame(
        [
            {
                "claim": "2",
                "metric": "chattering_hf",
                "case": f"{setting}, {fb}, no noise",
                "a": f"AOFSTSM ({fb})",
                "b": f"FONFTSM ({fb})",
                "verdict": verdict,
            }
            for setting, verdict in (("as printed", printed), ("as intended", intended))
            for fb in ("SF", "OF")
        ]
    )


def test_picture_verdict_follows_the_numbers():
    """The picture needs AOFSTSM on its reference and the claim's verdicts (from the claims
    table) all `holds`."""
    table = _clean_table({"figs3_5_clean": 0.28, "figs3_5_matched": 6e-4}, fon_chatter=1e4)
    claims = _chatter_claims("holds", "holds")
    result = picture(table, "figs3_5_clean", "figs3_5_matched", claims)
    assert not result["as printed"]["tracks"] and result["as intended"]["tracks"]
    assert result["as intended"]["claim_holds"]
    assert result["as printed"]["worst_rmse"] == 0.28 > PICTURE_TOL
    calm = picture(table, "figs3_5_clean", "figs3_5_matched", _chatter_claims("holds", "undecided"))
    assert not calm["as intended"]["claim_holds"]  # an undecided verdict is no picture
    assert "as intended" in calm and "undecided" in calm["as intended"]["verdict"]
    assert not picture(table, "figs3_5_clean", "figs3_5_matched")["as intended"]["claim_holds"]


@pytest.mark.parametrize("workers", [-1, 1.5, "2", True])
def test_figure_workers_must_be_a_count(workers, tmp_path):
    with pytest.raises(ValueError, match="figure_workers"), drawing.figure_worker(workers):
        pass
    with pytest.raises(ValueError, match="figure_workers"):
        run_study("figs3_5_clean", SHORT, tmp_path, figure_workers=workers)
    assert not any(tmp_path.iterdir())  # refused before anything was written


def test_report_leaves_the_standalone_studies_a_section_to_fill(paper_run):
    """The robustness sweep and the stability maps run on their own: the paper's REPORT.md says
    how, and fill_standalone puts a run's section there (experiments/paper.py's README)."""
    from aofstsm.study.report import fill_standalone

    out, _, _ = paper_run
    report = (out / "REPORT.md").read_text()
    for name in STANDALONE:
        assert f"`aofstsm experiment={name}`" in report
    filled = fill_standalone(report, "robustness", pd.DataFrame({"experiment": []}), {"f": "x.png"})
    assert "![f](x.png)" in filled and "`aofstsm experiment=stability`" in filled
    with pytest.raises(ValueError, match="no section waiting"):
        fill_standalone(filled.replace("experiment=stability`", "x"), "stability", None, {})
    with pytest.raises(ValueError, match="one of"):
        fill_standalone(report, "claims", pd.DataFrame(), {})
