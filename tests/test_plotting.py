"""Figures: the one style map, diverged-run markers, axis limits, legends, the plotters and the
CLI. Built from synthetic results (no kernel), so these tests are fast."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.lines import Line2D

from aofstsm.config.tree import RunConfig
from aofstsm.engine.result import BatchResult, Result
from aofstsm.kernels.layout import N_SIGNALS, SIGNAL_NAMES
from aofstsm.metrics import N_METRICS
from aofstsm.plotting import draw as plotting
from aofstsm.results import store as dataset
from aofstsm.study import figures
from aofstsm.study.definitions import StudyRun

T = 2.0
H = 1e-3


def fake_result(controller="aofstsm", feedback="state", noise=0.0, t_stop=None, n=2, amp=1.0):
    """A Result with smooth signals; ``t_stop`` makes it diverge there (blow-up, then NaN)."""
    cfg = RunConfig().replace(
        **{"controller.kind": controller, "observer.feedback": feedback, "noise.power": noise}
    )
    t = np.arange(int(T / H)) * H
    ts = np.zeros((t.size, n, N_SIGNALS))
    for j in range(n):
        ts[:, j, SIGNAL_NAMES.index("q_d")] = np.sin(3 * t + j)
        e = 1e-3 * amp * np.cos(5 * t) * np.exp(-t)
        ts[:, j, SIGNAL_NAMES.index("e")] = e
        ts[:, j, SIGNAL_NAMES.index("q")] = np.sin(3 * t + j) + e
        ts[:, j, SIGNAL_NAMES.index("q_hat")] = ts[:, j, 0] + (1e-3 if noise else 0.0)
        ts[:, j, SIGNAL_NAMES.index("tau")] = amp * (np.sin(7 * t) + 0.05 * np.sin(400 * t))
    status = "ok"
    if t_stop is not None:
        status = "diverged"
        k = int(t_stop / H)
        ts[k - 5 : k] *= 1e6  # the blow-up just before detection
        ts[k:] = np.nan
    return Result(cfg, status, t_stop or T, np.zeros((n, N_METRICS)), t, ts)


def study(cases):
    """(runs, results) from (label, result) pairs."""
    runs = [StudyRun(label, label, (), res.config) for label, res in cases]
    return runs, [res for _, res in cases]


def four_runs(fon_of_stop=0.713):
    return study(
        [
            ("AOFSTSM (SF)", fake_result("aofstsm", "state")),
            ("AOFSTSM (OF)", fake_result("aofstsm", "output")),
            ("FONFTSM (SF)", fake_result("fonftsm", "state", amp=1000.0)),
            ("FONFTSM (OF)", fake_result("fonftsm", "output", amp=1000.0, t_stop=fon_of_stop)),
        ]
    )


def lines_by_label(fig):
    """{legend label: (colour, dash pattern)} over every data line of a figure."""
    out = {}
    for ax in fig.axes:
        for line in ax.get_lines():
            label = line.get_label()
            if label.startswith("_") or line.get_gid() == "diverged":
                continue
            key = label.split("; diverged")[0]
            out.setdefault(key, set()).add((line.get_color(), str(line.get_linestyle())))
    return out


def all_figures(runs, results):
    return [
        figures.position_figure(runs, results, "p"),
        figures.error_figure(runs, results, "e"),
        figures.torque_figure(runs, results, "tau"),
    ]


def test_one_colour_and_dash_per_label_in_every_figure():
    runs, results = four_runs()
    styles = {}
    for fig in all_figures(runs, results):
        for label, seen in lines_by_label(fig).items():
            if " − " in label or label.startswith("desired"):
                continue
            assert len(seen) == 1, f"{label} drawn in {seen}"
            styles.setdefault(label, set()).update(seen)
    assert all(len(v) == 1 for v in styles.values()), styles
    colours = {label: next(iter(v))[0] for label, v in styles.items()}
    dashes = {label: next(iter(v))[1] for label, v in styles.items()}
    # Colour follows the controller, dash follows the feedback.
    assert colours["AOFSTSM (SF)"] == colours["AOFSTSM (OF)"] != colours["FONFTSM (SF)"]
    assert dashes["AOFSTSM (SF)"] == dashes["FONFTSM (SF)"] != dashes["AOFSTSM (OF)"]
    assert plotting.series_style("aofstsm", "state")["color"] == colours["AOFSTSM (SF)"]


def test_twelve_puma_series_are_all_distinct():
    cases = []
    for controller in ("aofstsm", "fonftsm", "ofstsm"):
        for feedback in ("state", "output"):
            for noise in (0.0, 4e-8):
                label = plotting.default_label(controller, feedback, noise > 0)
                cases.append((label, fake_result(controller, feedback, noise, n=6)))
    runs, results = study(cases)
    fig = figures.torque_figure(runs, results, "puma")
    styles = lines_by_label(fig)
    assert len(styles) == 12
    assert len({next(iter(v)) for v in styles.values()}) == 12
    # One column pair per controller, each joint a row.
    assert len(fig.axes) == 6 * 6
    assert_legend_outside_panels(fig)


def assert_legend_outside_panels(fig):
    FigureCanvasAgg(fig).draw()
    renderer = fig.canvas.get_renderer()
    legends = fig.legends + [ax.get_legend() for ax in fig.axes if ax.get_legend()]
    assert legends, "no legend"
    for legend in legends:
        box = legend.get_window_extent(renderer)
        for ax in fig.axes:
            assert not box.overlaps(ax.get_window_extent(renderer)), "legend over a panel"


@pytest.mark.parametrize("index", [0, 1, 2])
def test_diverged_run_is_marked_and_does_not_set_the_scale(index):
    runs, results = four_runs()
    fig = all_figures(runs, results)[index]
    markers = [line for ax in fig.axes for line in ax.get_lines() if line.get_gid() == "diverged"]
    assert markers, "no stop marker"
    assert all(m.get_marker() == "X" for m in markers)
    for m in markers:
        lo, hi = m.axes.get_ylim()
        assert lo <= m.get_ydata()[0] <= hi
    texts = [t.get_text() for leg in fig.legends for t in leg.get_texts()]
    assert any(t == "FONFTSM (OF); diverged at t = 0.713 s" for t in texts), texts
    # The blow-up (1e6 × the signal) does not set any panel's scale.
    for ax in fig.axes:
        assert max(abs(v) for v in ax.get_ylim()) < 1e5
    assert_legend_outside_panels(fig)


def test_torque_has_own_scale_per_controller_and_a_chattering_zoom():
    runs, results = four_runs(fon_of_stop=None)
    fig = figures.torque_figure(runs, results, "tau")
    assert len(fig.axes) == 2 * 4  # 2 joints × (full, zoom) × 2 controllers
    titles = [ax.get_title() for ax in fig.axes]
    aof_full = fig.axes[titles.index("AOFSTSM")]
    fon_full = fig.axes[titles.index("FONFTSM")]
    aof_span = np.ptp(aof_full.get_ylim())
    # AOFSTSM's torque (amplitude ~1 N·m) is readable on its own panel: not at FONFTSM's scale.
    assert aof_span < 5.0 < 1000.0 < np.ptp(fon_full.get_ylim())
    # The zoom sits right of its controller's panel.
    zoom = fig.axes[titles.index("AOFSTSM") + 1]
    assert zoom.get_title().startswith("zoom ")
    t0, t1 = figures.zoom_window(T - H)
    assert zoom.get_xlim() == pytest.approx((t0, t1))
    assert 0 < t1 - t0 <= 0.2 + 1e-12


def test_error_figure_has_of_minus_sf_panel():
    runs, results = four_runs(fon_of_stop=None)
    fig = figures.error_figure(runs, results, "e")
    assert len(fig.axes) == 2 * 3
    diff_labels = {line.get_label() for line in fig.axes[2].get_lines()}
    assert "AOFSTSM (OF) − AOFSTSM (SF)" in diff_labels
    for ax in fig.axes:
        assert ax.get_ylabel().endswith("[rad]") or ax.get_ylabel() == ""


def test_noisy_position_figure_shows_what_the_noise_does():
    runs, results = study(
        [
            ("AOFSTSM (SF)", fake_result(noise=4e-8)),
            ("AOFSTSM (OF)", fake_result(feedback="output", noise=4e-8)),
        ]
    )
    fig = figures.position_figure(runs, results, "noise")
    assert len(fig.axes) == 2 * 3  # positions, RMS of q̂ − q and of q̂̇ − q̇, per joint
    # SF uses the true q̇: its velocity estimate error is zero; OF's is not (fake: 0 too here,
    # so check the drawn values are the moving RMS of the estimate error).
    rms_line = fig.axes[1].get_lines()[0]
    assert np.allclose(rms_line.get_ydata(), 1e-3)
    clean = figures.position_figure(*study([("x", fake_result())]), "clean")
    assert len(clean.axes) == 2


def test_moving_rms_against_closed_forms():
    t = np.arange(0, 2.0, H)
    assert np.allclose(figures.moving_rms(t, np.full(t.size, -2.0)), 2.0)
    # A sine over whole periods (window 0.05 s = 5 periods of 100 Hz): amplitude / sqrt 2.
    rms = figures.moving_rms(t, 3.0 * np.sin(2 * np.pi * 100 * t), 0.05)
    assert np.allclose(rms[50:], 3.0 / np.sqrt(2), rtol=1e-3)
    x = np.ones(t.size)
    x[1000:] = np.nan
    out = figures.moving_rms(t, x)
    assert np.isnan(out[1000:]).all() and np.allclose(out[:1000], 1.0)


def _hue(colour):
    import colorsys

    from matplotlib.colors import to_rgb

    return colorsys.rgb_to_hsv(*to_rgb(colour))[0]


def _naive_moving_rms(t, x, window):
    """RMS over the trailing window, one sample at a time (the slow, obvious reference)."""
    width = max(1, int(round(window / (t[1] - t[0]))))
    return np.array(
        [np.sqrt(np.mean(x[max(0, k - width + 1) : k + 1] ** 2)) for k in range(x.size)]
    )


def test_fig2_runs_of_one_kind_get_distinct_hues_markers_and_a_moving_rms():
    amps = (1.0, 2.0, 3.0)
    runs, results = study(
        [(f"β = {b}", fake_result(amp=a)) for b, a in zip((0.1, 0.5, 0.99), amps, strict=True)]
    )
    fig = figures.error_figure(runs, results, "fig2", difference=True)
    styles = lines_by_label(fig)
    colours = [next(iter(v))[0] for v in styles.values()]
    hues = sorted(_hue(c) for c in colours)
    # Three hues, not three shades of one: pairwise at least 0.05 of the colour wheel apart.
    assert len(hues) == 3 and min(np.diff(hues)) > 0.05
    right = fig.axes[1]
    lines = [ln for ln in right.get_lines() if not ln.get_label().startswith("_")]
    assert len({ln.get_marker() for ln in lines}) == 3
    assert right.get_yscale() == "log"
    # The right panel is each run's moving RMS of e after the transient, not a difference.
    for line, res in zip(lines, results, strict=True):
        keep = res.t >= 1.0
        e = res.timeseries[keep, 0, SIGNAL_NAMES.index("e")]
        want = _naive_moving_rms(res.t[keep], e, figures.ERROR_RMS_WINDOW)
        assert np.allclose(line.get_ydata(), want, rtol=1e-9, atol=1e-15)
    note = " ".join(t.get_text() for t in right.texts if t.get_gid() == "note")
    for run, res in zip(runs, results, strict=True):
        e = res.timeseries[res.t >= 1.0, 0, SIGNAL_NAMES.index("e")]
        assert f"{run.label}: {np.sqrt(np.mean(e * e)):.4g}" in note


def legend_texts(fig):
    return [t.get_text() for leg in fig.legends for t in leg.get_texts()]


def test_legend_never_lists_a_curve_that_is_not_drawn():
    """FONFTSM (OF) diverges before the transient: no OF − SF curve, so no legend entry, and
    the panel says why."""
    runs, results = four_runs(fon_of_stop=0.5)
    fig = figures.error_figure(runs, results, "e")
    texts = legend_texts(fig)
    assert "AOFSTSM (OF) − AOFSTSM (SF)" in texts
    assert not any(t.startswith("FONFTSM (OF) − ") for t in texts), texts
    drawn = {
        line.get_label()
        for ax in fig.axes
        for line in ax.get_lines()
        if np.isfinite(np.asarray(line.get_ydata(), dtype=float)).any()
    }
    assert set(texts) <= drawn
    notes = [t.get_text() for t in fig.axes[2].texts if t.get_gid() == "note"]
    assert notes and "FONFTSM (OF) diverged at 0.5 s" in notes[0]


def test_an_empty_of_minus_sf_panel_says_why():
    runs, results = study(
        [
            ("AOFSTSM (SF)", fake_result("aofstsm", "state")),
            ("AOFSTSM (OF)", fake_result("aofstsm", "output", t_stop=0.7)),
        ]
    )
    fig = figures.error_figure(runs, results, "e")
    for ax in (fig.axes[2], fig.axes[5]):
        assert not [ln for ln in ax.get_lines() if not ln.get_label().startswith("_")]
        assert not [ln for ln in ax.get_lines() if np.size(ln.get_ydata()) > 2]
        note = [t.get_text() for t in ax.texts if t.get_gid() == "note"]
        assert note == ["OF − SF not drawn:\nAOFSTSM (OF) diverged at 0.7 s"]
        assert ax.get_xlim() == pytest.approx((1.0, T - H)) and len(ax.get_yticks()) == 0


def test_sf_velocity_estimate_error_is_not_drawn():
    """SF uses the true q̇: its q̂̇ − q̇ is identically zero, so only OF runs are drawn there
    and the title says so; with SF runs only, the column is left out."""
    runs, results = study(
        [
            ("AOFSTSM (SF)", fake_result(noise=4e-8)),
            ("AOFSTSM (OF)", fake_result(feedback="output", noise=4e-8)),
        ]
    )
    fig = figures.position_figure(runs, results, "noise")
    for ax in (fig.axes[2], fig.axes[5]):
        labels = [ln.get_label() for ln in ax.get_lines()]
        assert labels == ["AOFSTSM (OF), noise"] or labels == ["AOFSTSM (OF)"], labels
    assert "SF uses the true" in fig.axes[2].get_title()
    sf_only = figures.position_figure(*study([("SF", fake_result(noise=4e-8))]), "sf")
    assert len(sf_only.axes) == 2 * 2
    assert all("dot q" not in ax.get_title() for ax in sf_only.axes)


def test_torque_view_marks_what_it_clips():
    res = fake_result()
    tau = res.timeseries[:, :, SIGNAL_NAMES.index("tau")]
    tau[3, 0] = 250.0  # an initial kick: 3 samples of 2000, outside the central 99 %
    runs, results = study([("AOFSTSM (SF)", res)])
    fig = figures.torque_figure(runs, results, "tau")
    full = fig.axes[0]
    lo, hi = full.get_ylim()
    assert hi < 250.0  # clipped, so that the rest stays readable ...
    marks = [ln for ln in full.get_lines() if ln.get_gid() == "clipped"]
    assert len(marks) == 1 and marks[0].get_xdata()[0] == pytest.approx(3 * H)
    assert marks[0].get_ydata()[0] == pytest.approx(hi) and marks[0].get_marker() == "^"
    notes = [t.get_text() for t in full.texts if t.get_gid() == "note"]
    assert notes == ["clipped [N·m]:\n▲ 250"]  # ... and it says so
    assert not [ln for ln in fig.axes[2].get_lines() if ln.get_gid() == "clipped"]  # joint 2


def test_png_is_written_at_200_dpi_and_pdf_as_a_vector(tmp_path):
    fig = plotting.timeseries(fake_result(), signals=("e",))  # drawn, its rc context closed
    width_in = fig.get_size_inches()[0]
    png, pdf = plotting.save_figure(fig, tmp_path / "f")
    head = png.read_bytes()[:24]
    assert head[:8] == b"\x89PNG\r\n\x1a\n"
    width_px = int.from_bytes(head[16:20], "big")
    # bbox_inches="tight" trims or pads the margins a little: within 10 % of 200 px/inch.
    assert abs(width_px / width_in - 200) < 20, (width_px, width_in)
    assert pdf.read_bytes()[:4] == b"%PDF"


def test_a_figure_is_laid_out_once_and_drawn_once_per_format_as_a_tight_save_draws_it(
    tmp_path, monkeypatch
):
    # The reference: matplotlib's own savefig(bbox_inches="tight") of the same figure.
    from PIL import Image

    reference = tmp_path / "reference.png"
    plotting.timeseries(fake_result(), signals=("e", "tau")).savefig(
        reference, bbox_inches="tight", dpi=plotting.PAPER_RC["savefig.dpi"]
    )
    fig = plotting.timeseries(fake_result(), signals=("e", "tau"))
    draws, layouts = [], []
    real_draw, engine = type(fig).draw, fig.get_layout_engine()
    real_execute = type(engine).execute
    monkeypatch.setattr(type(fig), "draw", lambda self, r: draws.append(r) or real_draw(self, r))
    monkeypatch.setattr(
        type(engine), "execute", lambda self, f: layouts.append(f) or real_execute(self, f)
    )
    png, pdf = plotting.save_figure(fig, tmp_path / "f")
    # One layout and one measuring draw, then one draw per file (a tight save draws twice and
    # lays the figure out in each).
    assert (len(layouts), len(draws)) == (1, 3)
    assert np.array_equal(np.asarray(Image.open(png)), np.asarray(Image.open(reference)))
    assert pdf.read_bytes()[:4] == b"%PDF"


def test_robustness_marks_diverged_levels():
    rows = []
    for level in (0.0, 1.0, 10.0):
        for case, ctl, fb in (("AOFSTSM (SF)", "aofstsm", "SF"), ("FONFTSM (SF)", "fonftsm", "SF")):
            diverged = ctl == "fonftsm" and level == 10.0
            rows.append(
                {
                    "axis": "noise",
                    "case": case,
                    "controller": ctl,
                    "feedback": fb,
                    "level": level,
                    "status": "diverged" if diverged else "ok",
                    "rmse_after_j1": np.nan if diverged else 1e-3 * (1 + level),
                    "rmse_after_j2": 1e-3,
                    "chattering": 10.0 * (1 + level),
                }
            )
    fig = figures.robustness_figure(pd.DataFrame(rows), {"noise": {"label": "noise"}}, "r")
    markers = [line for line in fig.axes[0].get_lines() if line.get_gid() == "diverged"]
    assert markers and list(markers[0].get_xdata()) == [10.0]
    texts = [t.get_text() for leg in fig.legends for t in leg.get_texts()]
    assert texts == ["AOFSTSM (SF)", "FONFTSM (SF)"]  # each case once
    notes = [t.get_text() for t in fig.axes[0].texts if t.get_gid() == "note"]
    assert notes == ["diverged at level (seeds):\nFONFTSM (SF): 10"]


# ------------------------------------------------------------------ timeseries() and its CLI


def test_timeseries_of_a_result_and_a_batch():
    fig = plotting.timeseries(fake_result(), signals=("q", "e", "tau"))
    assert len(fig.axes) == 3 * 2
    assert [ax.get_ylabel() for ax in fig.axes[::2]] == [
        "$q$ [rad]",
        "$e$ [rad]",
        "$\\tau$ [N·m]",
    ]
    assert "desired $q_d$" in [line.get_label() for line in fig.axes[0].get_lines()]
    batch = BatchResult([fake_result(), fake_result("fonftsm", t_stop=1.0)])
    fig = plotting.timeseries(batch, signals=("tau",), joints=[1])
    assert len(fig.axes) == 1
    assert any(line.get_gid() == "diverged" for line in fig.axes[0].get_lines())
    with pytest.raises(ValueError, match="signals: 'torque' is not allowed"):
        plotting.timeseries(fake_result(), signals=("torque",))
    with pytest.raises(TypeError, match="source = int is not allowed"):
        plotting.timeseries(3)


@pytest.fixture
def sweep_dir(tmp_path):
    writer = dataset.DatasetWriter(tmp_path)
    results = [fake_result(), fake_result("fonftsm", "output", t_stop=1.5)]
    for job, res in enumerate(results):
        writer.add(
            dataset.Record(
                job,
                dataset.run_id(res.config),
                [f"controller={res.config.controller.kind}"],
                res.config,
                res,
                finished_at=float(job),
            )
        )
    writer.close()
    return tmp_path


def test_timeseries_of_a_sweep_directory(sweep_dir):
    fig = plotting.timeseries(sweep_dir, signals=("e",), job=1)
    labels = [t.get_text() for leg in fig.legends for t in leg.get_texts()]
    assert labels == ["FONFTSM (OF); diverged at t = 1.5 s"]
    fig = plotting.timeseries(sweep_dir, signals=("q",))
    labels = [t.get_text() for leg in fig.legends for t in leg.get_texts()]
    assert "job 0: controller=aofstsm" in labels
    with pytest.raises(ValueError, match=r"job = \[7\] is not allowed"):
        plotting.timeseries(sweep_dir, job=7)


def test_plot_cli_writes_the_file(sweep_dir, tmp_path, capsys):
    out = tmp_path / "f.png"
    assert plotting.main([str(sweep_dir), "--job", "0", "-o", str(out)]) == 0
    assert out.stat().st_size > 1000 and out.read_bytes()[:4] == b"\x89PNG"
    assert plotting.main([str(sweep_dir), "--signals", "q,bogus", "-o", str(out)]) == 2
    assert "signals: 'bogus' is not allowed" in capsys.readouterr().err
    pdf = tmp_path / "f.pdf"
    assert plotting.main([str(sweep_dir), "-o", str(pdf)]) == 0
    assert pdf.read_bytes()[:4] == b"%PDF"


# ------------------------------------------------------------------ metric_vs


def test_metric_vs_shows_the_seed_spread_and_units():
    rng = np.random.default_rng(0)
    rows = [
        {
            "controller.beta": b,
            "controller.nu": nu,
            "seed": s,
            "status": "ok",
            "rmse_after": 1e-3 * (1 + b) * (1 + 0.1 * rng.standard_normal()),
        }
        for b in (0.1, 0.5, 0.99)
        for nu in (0.6, 0.8)
        for s in range(4)
    ]
    rows.append(
        {
            "controller.beta": 0.5,
            "controller.nu": 0.8,
            "seed": 9,
            "status": "diverged",
            "rmse_after": np.nan,
        }
    )
    df = pd.DataFrame(rows)
    fig = plotting.metric_vs(df, "rmse_after", x="controller.beta", by="controller.nu")
    ax = fig.axes[0]
    assert ax.get_xlabel() == "β"
    assert ax.get_ylabel() == "rmse after [rad]"
    bands = [c for c in ax.collections if c.get_gid() == "band"]
    assert len(bands) == 2
    texts = [t.get_text() for leg in fig.legends for t in leg.get_texts()]
    assert "ν = 0.6 (mean, ± 1 sd; 4 runs/point)" in texts
    assert any("1 diverged, not drawn" in t for t in texts)
    # The line is the mean over seeds, not one seed.
    line = ax.get_lines()[0]
    expected = df[(df["controller.nu"] == 0.6)].groupby("controller.beta")["rmse_after"].mean()
    assert np.allclose(line.get_ydata(), expected.to_numpy())
    # by=None over both ν is a spread too (nothing averaged silently); one ν, one seed is not.
    pooled = plotting.metric_vs(df[df["seed"] == 0], "rmse_after", by=None)
    assert [c for c in pooled.axes[0].collections if c.get_gid() == "band"]
    one = df[(df["seed"] == 0) & (df["controller.nu"] == 0.6)]
    single = plotting.metric_vs(one, "rmse_after", by=None)
    assert not [c for c in single.axes[0].collections if c.get_gid() == "band"]


def test_metric_vs_by_a_string_column():
    df = pd.DataFrame(
        {
            "controller.kind": ["aofstsm", "fonftsm"] * 2,
            "controller.beta": [0.5, 0.5, 0.99, 0.99],
            "status": "ok",
            "chattering": [1.0, 100.0, 2.0, 200.0],
        }
    )
    fig = plotting.metric_vs(df, "chattering", by="controller.kind")
    texts = [t.get_text() for leg in fig.legends for t in leg.get_texts()]
    assert texts == ["controller.kind = aofstsm", "controller.kind = fonftsm"]
    assert fig.axes[0].get_yscale() == "log"  # two decades apart
    assert fig.axes[0].get_ylabel() == "chattering [N·m/s]"


def test_axis_labels_have_units():
    assert plotting.axis_label("chattering_j2") == "chattering, joint 2 [N·m/s]"
    assert plotting.axis_label("observer.L") == "L [rad/s³]"
    assert plotting.axis_label("controller.N[1]") == "N[1] [kg·m²]"


def test_line_is_a_matplotlib_line():
    # The stop marker is an ordinary Line2D with a gid, so tests and users can find it.
    fig = plotting.timeseries(fake_result(t_stop=1.0), signals=("q",))
    assert any(
        isinstance(line, Line2D) and line.get_gid() == "diverged" for line in fig.axes[0].lines
    )


def test_module_entry_is_the_cli():
    import subprocess
    import sys

    proc = subprocess.run(
        [sys.executable, "-m", "aofstsm.plotting.draw", "/nonexistent-dir", "-o", "x.png"],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 2
    assert "no results at '/nonexistent-dir'" in proc.stderr


@pytest.fixture
def beta_sweep(tmp_path):
    """A 3-job sweep of controller.beta (one controller and feedback: one style key)."""
    writer = dataset.DatasetWriter(tmp_path)
    for job, beta in enumerate((0.1, 0.5, 0.99)):
        res = fake_result(amp=1.0 + job)
        res.config = res.config.replace(**{"controller.beta": beta})
        writer.add(
            dataset.Record(
                job,
                dataset.run_id(res.config),
                [f"controller.beta={beta}", "T=2.0"],
                res.config,
                res,
                finished_at=float(job),
            )
        )
    writer.close()
    return tmp_path


def test_swept_values_name_what_differs_between_jobs():
    summary = pd.DataFrame(
        {
            "job": [0, 1],
            "overrides": ["controller.beta=0.1 T=2.0 experiment=x", "controller.beta=0.5 T=2.0"],
        }
    )
    assert plotting.swept_values(summary) == {0: "β = 0.1", 1: "β = 0.5"}
    one = summary.iloc[:1]
    assert plotting.swept_values(one) == {0: "β = 0.1, T = 2.0"}


def test_plot_cli_gives_each_job_a_colour_and_names_its_swept_values(
    beta_sweep, tmp_path, monkeypatch
):
    drawn = []
    real_save = plotting.save_figure

    def keep(fig, path, formats=("png", "pdf")):
        drawn.append(fig)
        return real_save(fig, path, formats)

    monkeypatch.setattr(plotting, "save_figure", keep)
    assert plotting.main([str(beta_sweep), "--signals", "e", "-o", str(tmp_path / "a.png")]) == 0
    fig = drawn[-1]
    texts = legend_texts(fig)
    assert texts == ["job 0: β = 0.1", "job 1: β = 0.5", "job 2: β = 0.99"]
    styles = lines_by_label(fig)
    assert len({next(iter(styles[t]))[0] for t in texts}) == 3
    assert fig.get_suptitle() == str(beta_sweep)
    out = tmp_path / "b.png"
    assert plotting.main([str(beta_sweep), "--job", "1", "-o", str(out)]) == 0
    assert drawn[-1].get_suptitle() == f"{beta_sweep}: job 1 (β = 0.5)"


def test_robustness_names_a_left_out_case_and_labels_short_log_axes_sparsely():
    rows = []
    for level in (0.0, 1.0, 10.0):
        for case, ctl, fb in (
            ("AOFSTSM (SF)", "aofstsm", "SF"),
            ("AOFSTSM (OF)", "aofstsm", "OF"),
            ("FONFTSM (SF)", "fonftsm", "SF"),
        ):
            rows.append(
                {
                    "axis": "noise",
                    "case": case,
                    "controller": ctl,
                    "feedback": fb,
                    "level": level,
                    "status": "ok",
                    "rmse_after_j1": 2e-3 * (1 + 0.3 * level),  # 2e-3 ... 8e-3: under a decade
                    "rmse_after_j2": 1e-3,
                    "chattering": 10.0 * (1 + 1e3 * level),
                }
            )
    fig = figures.robustness_figure(pd.DataFrame(rows), {"noise": {"label": "noise"}}, "r")
    assert "FONFTSM (OF): not in this study" in fig.get_suptitle()
    assert "AOFSTSM" not in fig.get_suptitle()
    FigureCanvasAgg(fig).draw()
    short = fig.axes[0]
    lo, hi = short.get_ylim()
    labelled = [
        t.get_position()[1]
        for t in short.get_yticklabels()
        if t.get_text() and lo <= t.get_position()[1] <= hi
    ]
    assert sorted(labelled) == pytest.approx([2e-3, 5e-3])
    assert not [t for t in short.get_yticklabels(minor=True) if t.get_text()]


def test_title_says_which_curves_coincide():
    """OFSTSM drawn over AOFSTSM with the same error (within 1 %) would hide it: the title
    names the pair; a run that differs by more, or a diverged one, is not named."""
    base = fake_result("aofstsm", "state")
    near = fake_result("ofstsm", "state")
    near.timeseries[:, :, SIGNAL_NAMES.index("e")] *= 1.005  # 0.5 % of the peak
    far = fake_result("fonftsm", "state", amp=1.1)  # 10 % off
    runs, results = study([("AOFSTSM (SF)", base), ("OFSTSM (SF)", near), ("FONFTSM (SF)", far)])
    series = figures.study_series(runs, results)
    assert figures.coinciding(series, "e") == ["OFSTSM (SF) with AOFSTSM (SF)"]
    fig = figures.error_figure(runs, results, "PUMA")
    assert fig.get_suptitle() == "PUMA\n(errors coincide within 1 %: OFSTSM (SF) with AOFSTSM (SF))"
    stopped = fake_result("ofstsm", "state", t_stop=1.0)
    runs, results = study([("AOFSTSM (SF)", base), ("OFSTSM (SF)", stopped)])
    assert figures.error_figure(runs, results, "PUMA").get_suptitle() == "PUMA"
