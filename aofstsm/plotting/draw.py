"""Figures from results (floor 5): one style map, a paper-like look, and two plotters.

Everything here uses matplotlib's object API (:class:`~matplotlib.figure.Figure`), so it needs
no display and keeps no pyplot state: a function returns its figure and
:func:`save_figure` (or :meth:`~matplotlib.figure.Figure.savefig`) writes it.

- :func:`series_style` is **the** style map of the project: one colour per controller (a
  darker shade without noise, a lighter one with it) and one line style per feedback (SF solid,
  OF dashed), so a curve means the same thing in every figure of every study.
- :func:`timeseries` draws one run or a sweep's runs (a :class:`~aofstsm.engine.result.Result`, a
  :class:`~aofstsm.engine.result.BatchResult`, or a run/sweep directory with a ``job``/``run_id``
  selection); ``aofstsm-plot DIR --job 3 -o f.png`` (or ``python -m aofstsm.plotting.draw``) does it
  from the shell.
- :func:`metric_vs` draws a summary metric against a parameter, the mean over seeds with a band.

Diverged runs are marked, never silently clipped: a stop marker where the run ended and
"diverged at t = … s" in the legend. Legends sit outside the panels.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
import zlib
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import matplotlib
import numpy as np
import pandas as pd
from matplotlib.colors import to_hex, to_rgb
from matplotlib.figure import Figure

from aofstsm import family

# --------------------------------------------------------------------------------------------
# Paper-like style
# --------------------------------------------------------------------------------------------

#: Figure widths [inch] of a two-column journal page (IEEE/Elsevier-like).
WIDTHS = {"one": 3.5, "two": 7.16}

#: The rc settings every figure is drawn under: one font family and size scale, thin lines,
#: embedded TrueType fonts in the PDF (editable text, no Type 3).
PAPER_RC = {
    "font.family": "serif",
    "font.serif": ["DejaVu Serif"],
    "mathtext.fontset": "dejavuserif",
    "font.size": 8.0,
    "axes.titlesize": 8.0,
    "axes.labelsize": 8.0,
    "xtick.labelsize": 7.0,
    "ytick.labelsize": 7.0,
    "legend.fontsize": 7.0,
    "figure.titlesize": 9.0,
    "lines.linewidth": 0.9,
    "axes.linewidth": 0.6,
    "grid.linewidth": 0.4,
    "grid.alpha": 0.35,
    "axes.grid": True,
    "pdf.fonttype": 42,
    "savefig.dpi": 200,
}


def paper_style():
    """Context manager: draw under :data:`PAPER_RC` (text takes its font when it is created)."""
    return matplotlib.rc_context(PAPER_RC)


def new_figure(nrows: int, ncols: int, *, width: str = "two", row_height: float = 1.45, **kw):
    """A constrained-layout figure of the given journal width and its (nrows, ncols) axes.

    Call inside :func:`paper_style`. ``width`` is ``"one"`` or ``"two"`` (columns) or inches.
    """
    w = WIDTHS[width] if isinstance(width, str) else float(width)
    fig = Figure(figsize=(w, 0.55 + row_height * nrows), layout="constrained")
    axes = fig.subplots(nrows, ncols, squeeze=False, **kw)
    return fig, axes


#: Vector formats: written without a resolution (text and lines stay vectors).
VECTOR_FORMATS = ("pdf", "svg", "eps", "ps")


def save_figure(fig: Figure, path: str | Path, formats=("png", "pdf")) -> list[Path]:
    """Write ``fig`` as vector PDF and PNG (``path``'s suffix is replaced); atomic per file.

    A raster file is written at ``PAPER_RC["savefig.dpi"]`` (200 dpi: a two-column figure is
    about 1450 px wide) whatever rc settings are active when it is saved: the rc context a
    figure was drawn in has ended by then, and matplotlib's own default is 100 dpi.

    The figure is laid out (constrained layout) and measured (its tight bounding box) once,
    by one draw that renders nothing, as ``savefig(bbox_inches="tight")`` would at the PNG's
    resolution; every format is then written with that box, in one draw each (each
    ``bbox_inches="tight"`` save would draw twice, for the same box: ``benchmarks/README.md``
    gives what it saves). A PDF is cut to the PNG's box: its text measures up to about 2 pt
    wider, well inside the box's padding. The figure is done with after this call.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    box = _tight_box(fig, PAPER_RC["savefig.dpi"])
    out = []
    for ext in formats:
        target = path.with_suffix(f".{ext}")
        tmp = target.with_name(f".{target.name}.tmp")
        dpi = {} if ext in VECTOR_FORMATS else {"dpi": PAPER_RC["savefig.dpi"]}
        fig.savefig(tmp, format=ext, bbox_inches=box, **dpi)
        os.replace(tmp, target)
        out.append(target)
    return out


def _tight_box(fig: Figure, dpi: float):
    """``fig``'s padded tight bounding box [in], as ``savefig(..., bbox_inches="tight",
    dpi=dpi)`` finds it (one draw at ``dpi`` that renders nothing, the layout run once in it);
    the figure has no layout engine afterwards, so the positions stay where this put them."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(fig)  # savefig's PNG canvas: the same text metrics
    previous = fig.get_dpi()
    fig.set_dpi(dpi)
    try:
        fig.draw_without_rendering()
        pad = matplotlib.rcParams["savefig.pad_inches"]
        box = fig.get_tightbbox(canvas.get_renderer()).padded(pad)
    finally:
        fig.set_dpi(previous)
    # No engine at all ("none" keeps a placeholder, and savefig draws once more for any engine).
    with matplotlib.rc_context(
        {"figure.autolayout": False, "figure.constrained_layout.use": False}
    ):
        fig.set_layout_engine(None)
    return box


# --------------------------------------------------------------------------------------------
# The style map
# --------------------------------------------------------------------------------------------

#: One colour per controller kind (Okabe–Ito palette: distinguishable with colour-blindness).
CONTROLLER_COLORS = {
    "aofstsm": "#0072B2",  # blue: the proposed method
    "ofstsm": "#009E73",  # green
    "fonftsm": "#D55E00",  # vermillion: the comparison controller
    "sta": "#CC79A7",  # baselines
    "boundary_layer": "#E69F00",
    "computed_torque": "#56B4E9",
}
#: Colours for controller kinds not named above (picked by a stable hash of the name).
_EXTRA_COLORS = ("#8C564B", "#7F7F7F", "#BCBD22", "#17BECF", "#9467BD")
#: One line style per feedback.
FEEDBACK_LINESTYLES = {"state": "-", "output": (0, (4.0, 1.6))}
#: How much lighter (mixed with white) a noisy run's colour is.
NOISE_LIGHTEN = 0.45
#: Hues and markers of several runs of one controller × feedback in one figure (Fig. 2's β
#: values, a sweep's jobs): Okabe–Ito, then Tol's muted, so that neighbours never look alike;
#: the markers tell curves apart where they coincide and in greyscale print.
VARIANT_COLORS = (
    "#0072B2",
    "#E69F00",
    "#009E73",
    "#CC79A7",
    "#D55E00",
    "#56B4E9",
    "#332288",
    "#999933",
    "#882255",
    "#44AA99",
)
VARIANT_MARKERS = ("o", "s", "^", "D", "v", "P", "X", "<", ">", "*")


def _lighten(color: str, amount: float) -> str:
    rgb = np.asarray(to_rgb(color))
    return to_hex(rgb + (1.0 - rgb) * amount)


def controller_color(controller: str) -> str:
    """The colour of a controller kind (stable for kinds the map does not name)."""
    if controller in CONTROLLER_COLORS:
        return CONTROLLER_COLORS[controller]
    return _EXTRA_COLORS[zlib.crc32(controller.encode()) % len(_EXTRA_COLORS)]


def series_style(
    controller: str,
    feedback: str,
    noisy: bool = False,
    shade: float = 0.0,
    variant: int | None = None,
) -> dict[str, object]:
    """Line properties of a run: colour from the controller, line style from the feedback.

    ``noisy`` lightens the colour (the noisy twin of a curve keeps its hue and dash).
    ``variant`` k tells apart several runs of one controller × feedback in one figure (Fig.
    2's β values, a sweep's jobs): its own hue (``VARIANT_COLORS[k]``) and marker, every tenth
    of the line, offset per run so coinciding curves all show. ``shade`` in (0, 1] (kept for
    callers that want one hue) goes from light (small) to dark (1). Returns ``color``,
    ``linestyle``, ``linewidth``, ``zorder`` (and ``marker``, ``markevery``, ``markersize``
    with a variant).
    """
    color = controller_color(controller)
    extra: dict[str, object] = {}
    if variant is not None:
        color = VARIANT_COLORS[variant % len(VARIANT_COLORS)]
        extra = {
            "marker": VARIANT_MARKERS[variant % len(VARIANT_MARKERS)],
            "markevery": (0.025 * (variant % 4), 0.1),
            "markersize": 3.5,
            "markeredgewidth": 0.5,
        }
    if noisy:
        color = _lighten(color, NOISE_LIGHTEN)
    if shade and variant is None:
        rgb = np.asarray(to_rgb(_lighten(color, 0.6 * (1.0 - shade))))
        color = to_hex(rgb * (1.0 - 0.45 * shade))
    return {
        "color": color,
        "linestyle": FEEDBACK_LINESTYLES.get(feedback, ":"),
        "linewidth": 0.9 if feedback == "state" else 1.0,
        # The proposed method on top, so the comparison controller never hides it; a noisy
        # run behind its clean twin, whose curve it would otherwise bury.
        "zorder": (3.0 if controller == "aofstsm" else 2.5) - (1.0 if noisy else 0.0),
        **extra,
    }


def config_style_key(config) -> tuple[str, str, bool]:
    """(controller, feedback, noisy) of a :class:`~aofstsm.config.tree.RunConfig`."""
    return (config.controller.kind, config.observer.feedback, config.noise.power > 0.0)


def member_label(fam: str, kind: str) -> str:
    """The display name a member declares (its ``LABEL``, :func:`aofstsm.family.labels`:
    ``"AOFSTSM"``, the observer ``"SF"``), else ``kind`` itself."""
    return family.labels(fam).get(kind, kind)


def default_label(controller: str, feedback: str, noisy: bool) -> str:
    name = member_label("controller", controller)
    return f"{name} ({member_label('observer', feedback)})" + (", noise" if noisy else "")


def diverged_label(label: str, status: str, t_stop: float) -> str:
    """``label``, plus "diverged at t = … s" for a diverged run."""
    return f"{label}; diverged at t = {t_stop:.3g} s" if status == "diverged" else label


#: Marker drawn where a diverged run stopped.
STOP_MARKER = {"marker": "X", "markersize": 6.0, "markeredgecolor": "k", "markeredgewidth": 0.5}


def mark_stop(ax, t, values, t_stop, style) -> None:
    """Put the stop marker at a diverged run's last finite sample (kept inside the y-limits).

    A panel that shows none of the run (a zoom after it stopped) gets no marker: the run's
    legend entry and its other panels say when it stopped.
    """
    finite = np.isfinite(values)
    if not finite.any():
        return
    last = np.flatnonzero(finite)[-1]
    x, y = t[last], values[last]
    lo, hi = ax.get_ylim()
    ax.plot(
        [x],
        [min(max(y, lo), hi)],
        linestyle="none",
        color=style["color"],
        clip_on=False,
        zorder=5,
        gid="diverged",
        **STOP_MARKER,
    )


def legend_below(fig: Figure, axes, ncol: int | None = None):
    """One legend for the figure, below every panel (constrained layout makes room for it)."""
    handles, labels, seen = [], [], set()
    for ax in np.ravel(axes):
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            if lab not in seen and not lab.startswith("_"):
                seen.add(lab)
                handles.append(h)
                labels.append(lab)
    if not handles:
        return None
    ncol = ncol or min(len(labels), 3)
    return fig.legend(handles, labels, loc="outside lower center", ncol=ncol, frameon=False)


# --------------------------------------------------------------------------------------------
# Units and axis labels
# --------------------------------------------------------------------------------------------

#: Units of the time-series signals (``aofstsm.kernels.layout.SIGNAL_NAMES``), revolute joints.
SIGNAL_UNITS = {
    "q": "rad",
    "qdot": "rad/s",
    "q_d": "rad",
    "q_hat": "rad",
    "qdot_hat": "rad/s",
    "qddot_hat": "rad/s²",
    "e": "rad",
    "s": "rad/s",
    "tau": "N·m",
    "eta": "rad/s²",
    "sigma_hat_0": "rad/s²",
    "sigma_hat_1": "1/s²",
    "sigma_hat_2": "1/rad",
    "tde": "N·m",
    "k2_hat": "rad^½/s^{3/2}",
}
SIGNAL_SYMBOLS = {
    "q": "q",
    "qdot": r"\dot q",
    "q_d": "q_d",
    "q_hat": r"\hat q",
    "qdot_hat": r"\hat{\dot q}",
    "qddot_hat": r"\hat{\ddot q}",
    "e": "e",
    "s": "s",
    "tau": r"\tau",
    "eta": r"\eta",
    "sigma_hat_0": r"\hat\varsigma_0",
    "sigma_hat_1": r"\hat\varsigma_1",
    "sigma_hat_2": r"\hat\varsigma_2",
    "tde": r"\hat N",
    "k2_hat": r"\hat K_2",
}
#: Units of the summary metrics (docs/model.md §8), overall or per joint (``_jN``).
METRIC_UNITS = {
    "rmse": "rad",
    "rmse_after": "rad",
    "iae": "rad·s",
    "ise": "rad²·s",
    "itae": "rad·s²",
    "max_abs_e_after": "rad",
    "convergence_time": "s",
    "control_effort": "N²·m²·s",
    "peak_torque": "N·m",
    "chattering": "N·m/s",
    "t_stop": "s",
    "wall_time": "s",
}
#: Names of config fields on axes (the paper's symbols) and their units.
PARAMETER_LABELS = {
    "controller.beta": ("β", ""),
    "controller.nu": ("ν", ""),
    "controller.k1_bar": ("$\\bar k_1$", ""),
    "controller.k2_bar": ("$\\bar k_2$", ""),
    "controller.k1": ("$k_1$", ""),
    "controller.k2": ("$k_2$", ""),
    "controller.N": ("N", "kg·m²"),
    "controller.zeta": ("ζ", "rad/s"),
    "controller.gamma": ("γ", ""),
    "observer.L": ("L", "rad/s³"),
    "noise.power": ("noise power P", "rad²·s"),
    "plant.m1": ("$m_1$", "kg"),
    "plant.m2": ("$m_2$", "kg"),
    "T": ("T", "s"),
    "dt": ("dt", "s"),
    "seed": ("seed", ""),
    "memory.window_length": ("window length", "samples"),
}


def axis_label(name: str) -> str:
    """Axis label with units for a metric, a config field or a signal name."""
    base, joint = name, ""
    if "_j" in name and name.rsplit("_j", 1)[1].isdigit():
        base, joint = name.rsplit("_j", 1)
        joint = f", joint {joint}"
    if base in METRIC_UNITS:
        return f"{base.replace('_', ' ')}{joint} [{METRIC_UNITS[base]}]"
    key = name.split("[")[0]
    if key in PARAMETER_LABELS:
        label, unit = PARAMETER_LABELS[key]
        index = name[len(key) :]
        return f"{label}{index}" + (f" [{unit}]" if unit else "")
    if name in SIGNAL_UNITS:
        return f"${SIGNAL_SYMBOLS[name]}$ [{SIGNAL_UNITS[name]}]"
    return name


# --------------------------------------------------------------------------------------------
# timeseries: one run or a sweep's runs
# --------------------------------------------------------------------------------------------


@dataclass
class Series:
    """One run's curves as the plotters need them."""

    label: str
    controller: str
    feedback: str
    noisy: bool
    status: str
    t_stop: float
    t: np.ndarray
    signals: dict[str, np.ndarray]  # name -> (n_samples, n_joints)
    #: Darker shade for the k-th of several runs of one controller × feedback in one figure.
    shade: float = 0.0
    #: Own hue and marker for the k-th of several runs in one figure (see series_style).
    variant: int | None = None
    #: The run's job number in its sweep directory, and its swept values ("β = 0.5").
    job: int | None = None
    swept: str = ""

    @property
    def style(self) -> dict[str, object]:
        return series_style(self.controller, self.feedback, self.noisy, self.shade, self.variant)


def _series_from_result(result, label: str | None = None) -> Series:
    from aofstsm.kernels.layout import SIGNAL_NAMES

    if result.timeseries is None:
        raise ValueError(
            "this run kept no time series (output.timeseries = false): nothing to draw"
        )
    key = config_style_key(result.config)
    signals = {name: result.timeseries[:, :, i] for i, name in enumerate(SIGNAL_NAMES)}
    return Series(
        label or default_label(*key),
        *key,
        result.status,
        float(result.t_stop),
        np.asarray(result.t),
        signals,
    )


def _overrides_of(row) -> dict[str, str]:
    """A summary row's command-line overrides as {key: value} (``experiment=`` left out)."""
    out = {}
    for item in str(row.get("overrides", "") or "").split():
        key, sep, value = item.partition("=")
        if sep and key.lstrip("+~") != "experiment":
            out[key.lstrip("+~")] = value
    return out


def swept_values(summary: pd.DataFrame) -> dict[object, str]:
    """{job: "β = 0.5, ν = 0.8"}: the values of the overrides that differ between the jobs of
    a sweep, named as on the figures' axes (every override when the sweep has one job)."""
    rows = [(row["job"], _overrides_of(row)) for _, row in summary.iterrows()]
    keys = list(dict.fromkeys(k for _, ov in rows for k in ov))
    if len(rows) > 1:
        keys = [k for k in keys if len({ov.get(k) for _, ov in rows}) > 1]
    return {
        job: ", ".join(
            f"{axis_label(k).split(' [')[0]} = {ov[k]}" if k in PARAMETER_LABELS else f"{k}={ov[k]}"
            for k in keys
            if k in ov
        )
        for job, ov in rows
    }


def _series_from_dir(path, job=None, run_id=None) -> list[Series]:
    from aofstsm.kernels.layout import SIGNAL_NAMES
    from aofstsm.results.read import load

    summary = load(path)
    if summary.empty:
        raise ValueError(f"path = {str(path)!r} holds no runs")
    chosen = summary[summary["status"] != "invalid"]
    swept = swept_values(chosen.drop_duplicates("job"))
    if job is not None:
        jobs = [job] if np.isscalar(job) else list(job)
        missing = sorted(set(jobs) - set(chosen["job"]))
        if missing:
            raise ValueError(
                f"job = {missing} is not allowed: runs in {str(path)!r} are jobs "
                f"{sorted(chosen['job'])}"
            )
        chosen = chosen[chosen["job"].isin(jobs)]
    if run_id is not None:
        ids = [run_id] if isinstance(run_id, str) else list(run_id)
        chosen = chosen[chosen["run_id"].isin(ids)]
        if chosen.empty:
            raise ValueError(f"run_id = {run_id!r} is not allowed: no such run in {str(path)!r}")
    chosen = chosen.drop_duplicates("run_id")
    ts = load(path, "timeseries", run=list(chosen["run_id"]))
    if ts.empty:
        raise ValueError(
            f"{str(path)!r} holds no time series for these runs (written with "
            "output=summary or output.timeseries=false): nothing to draw"
        )
    n_runs = len(chosen)
    out = []
    for _, row in chosen.iterrows():
        part = ts[ts["run_id"] == row["run_id"]]
        if part.empty:
            continue
        n_joints = int(part["joint"].max())
        t = part["t"].to_numpy()[::n_joints]
        signals = {
            name: part[name].to_numpy().reshape(-1, n_joints)
            for name in SIGNAL_NAMES
            if name in part.columns
        }
        key = (
            str(row.get("controller.kind", "aofstsm")),
            str(row.get("observer.feedback", "state")),
            bool(row.get("noise.power", 0.0) > 0.0),
        )
        label = default_label(*key)
        values = swept.get(row["job"], "")
        if n_runs > 1:
            label = f"job {row['job']}: " + (values or label)
        series = Series(label, *key, str(row["status"]), float(row["t_stop"]), t, signals)
        series.job, series.swept = int(row["job"]), values
        # Each job its own hue and marker: a sweep's runs share controller and feedback.
        series.variant = len(out) if n_runs > 1 else None
        out.append(series)
    return out


def _as_series(source, job=None, run_id=None, labels=None) -> list[Series]:
    from aofstsm.engine.result import BatchResult, Result

    if isinstance(source, Result):
        return [_series_from_result(source, labels[0] if labels else None)]
    if isinstance(source, BatchResult):
        indices = range(len(source)) if job is None else ([job] if np.isscalar(job) else job)
        return [
            _series_from_result(source[i], labels[k] if labels else None)
            for k, i in enumerate(indices)
        ]
    if isinstance(source, list) and source and all(isinstance(s, Series) for s in source):
        return source  # drawn already (aofstsm-plot reads the directory once)
    if isinstance(source, str | os.PathLike):
        series = _series_from_dir(source, job=job, run_id=run_id)
        if labels:
            for s, lab in zip(series, labels, strict=False):
                s.label = lab
        return series
    raise TypeError(
        f"source = {type(source).__name__} is not allowed: a Result, a BatchResult, or a run "
        "or sweep directory"
    )


def draw_series(ax, series: Series, name: str, joint: int, *, zoom=None) -> None:
    """One signal of one run on ``ax`` with the project's style; ``zoom = (t0, t1)``."""
    y = series.signals[name][:, joint]
    t = series.t
    if zoom is not None:
        keep = (t >= zoom[0]) & (t <= zoom[1])
        t, y = t[keep], y[keep]
    ax.plot(t, y, label=diverged_label(series.label, series.status, series.t_stop), **series.style)


def ylim_from(ax, arrays: Iterable[np.ndarray], pad: float = 0.08) -> None:
    """Set y-limits from ``arrays``' finite values (the runs that did not diverge)."""
    values = [a[np.isfinite(a)] for a in arrays]
    values = [v for v in values if v.size]
    if not values:
        return
    allv = np.concatenate(values)
    lo, hi = float(allv.min()), float(allv.max())
    span = hi - lo if hi > lo else max(abs(hi), 1e-12)
    ax.set_ylim(lo - pad * span, hi + pad * span)


def timeseries(
    source,
    signals: Sequence[str] = ("q", "e", "tau"),
    *,
    job=None,
    run_id=None,
    joints: Sequence[int] | None = None,
    labels: Sequence[str] | None = None,
    width: str | float = "two",
    title: str | None = None,
) -> Figure:
    """Draw time series of one run or several: one row per signal, one column per joint.

    Parameters
    ----------
    source : Result, BatchResult, path-like, or list of Series
        A run's result, a batch's results, or a run/sweep directory
        ([`aofstsm.results.read.load`][aofstsm.results.read.load] reads it; each of several
        jobs gets its own colour and its swept values in the legend).
    signals : sequence of str
        Names from ``aofstsm.kernels.layout.SIGNAL_NAMES``; ``"q"`` also draws ``q_d``.
    job : int or sequence of int, optional
        Runs to draw: job numbers of a directory, or indices of a BatchResult (default: all).
    run_id : str or sequence of str, optional
        Runs to draw from a directory, by run id.
    joints : sequence of int, optional
        0-based joints to draw (default: all).
    labels : sequence of str, optional
        Legend labels, in the order of the runs.
    width : {"one", "two"} or float
        Journal column width, or inches.
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
        Diverged runs end in a stop marker and say "diverged at t = … s" in the legend; the
        y-limits come from the runs that did not diverge (when any did not).
    """
    from aofstsm.kernels.layout import SIGNAL_NAMES

    for name in signals:
        if name not in SIGNAL_NAMES:
            raise ValueError(f"signals: {name!r} is not allowed: one of {list(SIGNAL_NAMES)}")
    series = _as_series(source, job=job, run_id=run_id, labels=labels)
    n_joints = series[0].signals["q"].shape[1]
    joints = list(range(n_joints)) if joints is None else list(joints)
    for j in joints:
        if not 0 <= j < n_joints:
            raise ValueError(f"joints: {j!r} is not allowed: 0 <= joint < {n_joints}")
    with paper_style():
        fig, axes = new_figure(len(signals), len(joints), width=width, sharex=True)
        for r, name in enumerate(signals):
            for c, j in enumerate(joints):
                ax = axes[r, c]
                if name == "q":
                    first = series[0]
                    ax.plot(
                        first.t,
                        first.signals["q_d"][:, j],
                        color="k",
                        lw=0.8,
                        linestyle=(0, (1.0, 1.2)),
                        label="desired $q_d$",
                        zorder=4,
                    )
                for s in series:
                    draw_series(ax, s, name, j)
                ok = [s.signals[name][:, j] for s in series if s.status == "ok"]
                if ok and len(ok) < len(series):
                    ylim_from(ax, ok)
                for s in series:
                    if s.status == "diverged":
                        mark_stop(ax, s.t, s.signals[name][:, j], s.t_stop, s.style)
                if r == 0:
                    ax.set_title(f"joint {j + 1}")
                if c == 0:
                    ax.set_ylabel(axis_label(name))
                if r == len(signals) - 1:
                    ax.set_xlabel("time [s]")
        if title:
            fig.suptitle(title)
        legend_below(fig, axes)
    return fig


# --------------------------------------------------------------------------------------------
# metric_vs: a summary metric against a parameter, spread over seeds
# --------------------------------------------------------------------------------------------


def metric_vs(
    df: pd.DataFrame,
    metric: str = "rmse_after",
    x: str = "controller.beta",
    by: str | None = "controller.nu",
    *,
    band: str = "std",
    logy: bool | None = None,
    ax=None,
    title: str | None = None,
    width: str | float = "one",
) -> Figure:
    """``metric`` against ``x``, one line per value of ``by`` (e.g. RMSE vs β per ν).

    Parameters
    ----------
    df : pandas.DataFrame
        A summary table ([`aofstsm.results.read.load`][aofstsm.results.read.load]). Only ``ok``
        runs are drawn; a line whose points lost runs to divergence says how many in its legend
        entry.
    metric, x, by : str
        Columns; ``by=None`` draws one line.
    band : {"std", "minmax", "none"}
        Where several runs share (x, by) (other seeds, or other values of a parameter that is
        neither x nor by), the line is their mean and the band is ± one standard deviation
        (``"std"``) or their range (``"minmax"``); the legend gives the number of runs per
        point. Nothing is averaged silently.
    logy : bool, optional
        Log y-axis; default when the values span more than a decade.

    Returns
    -------
    matplotlib.figure.Figure
    """
    if band not in ("std", "minmax", "none"):
        raise ValueError(f"band = {band!r} is not allowed: 'std', 'minmax' or 'none'")
    for name in (metric, x, *([by] if by else [])):
        if name not in df.columns:
            raise KeyError(f"column {name!r} not in the results; known: {sorted(df.columns)}")
    with contextlib.ExitStack() as stack:
        if ax is None:
            stack.enter_context(paper_style())
            fig, axes = new_figure(1, 1, width=width, row_height=2.1)
            ax = axes[0, 0]
        else:
            fig = ax.figure
        groups = [(None, df)] if by is None else list(df.groupby(by, sort=True))
        drawn = []
        for value, rows in groups:
            ok = rows[rows["status"] == "ok"]
            lost = int((rows["status"] == "diverged").sum())
            stats = ok.groupby(x, sort=True)[metric].agg(["mean", "std", "min", "max", "count"])
            shown = f"{value:g}" if isinstance(value, int | float | np.number) else str(value)
            label = "all runs" if by is None else f"{axis_label(by).split(' [')[0]} = {shown}"
            n_max = int(stats["count"].max()) if len(stats) else 0
            if n_max > 1 and band != "none":
                spread = "± 1 sd" if band == "std" else "range"
                label += f" (mean, {spread}; {n_max} runs/point)"
            if lost:
                label += f" ({lost} diverged, not drawn)"
            (line,) = ax.plot(stats.index, stats["mean"], marker="o", ms=3, label=label)
            if n_max > 1 and band != "none":
                if band == "std":
                    sd = stats["std"].fillna(0.0)
                    lo, hi = stats["mean"] - sd, stats["mean"] + sd
                else:
                    lo, hi = stats["min"], stats["max"]
                ax.fill_between(
                    stats.index, lo, hi, color=line.get_color(), alpha=0.2, lw=0, gid="band"
                )
            drawn.append(stats[["min", "max"]].to_numpy())
        ax.set_xlabel(axis_label(x))
        ax.set_ylabel(axis_label(metric))
        values = np.concatenate(drawn).ravel() if drawn else np.array([])
        values = values[np.isfinite(values) & (values > 0)]
        if logy is None:
            logy = values.size > 0 and values.max() > 10 * values.min()
        if logy:
            ax.set_yscale("log")
        ax.grid(True, which="both", alpha=0.3)
        fig.legend(
            *ax.get_legend_handles_labels(), loc="outside lower center", frameon=False, ncol=1
        )
        ax.set_title(title or f"{axis_label(metric).split(' [')[0]} vs {axis_label(x)}")
    return fig


# --------------------------------------------------------------------------------------------
# Command line: aofstsm-plot DIR [--job 3] [-o f.png]
# --------------------------------------------------------------------------------------------


def main(argv=None) -> int:
    """``aofstsm-plot DIR [--job J ...] [--run-id ID ...] [--signals q,e,tau] [-o FILE]``."""
    parser = argparse.ArgumentParser(
        prog="aofstsm-plot",
        description="Draw a run's (or a sweep's runs') time series to a file.",
    )
    parser.add_argument("path", help="a run or sweep directory (summary/, timeseries/)")
    parser.add_argument("--job", type=int, nargs="+", help="job numbers to draw (default: all)")
    parser.add_argument("--run-id", nargs="+", help="run ids to draw")
    parser.add_argument(
        "--signals", default="q,e,tau", help="comma-separated (default: %(default)s)"
    )
    parser.add_argument("--joints", type=int, nargs="+", help="1-based joints (default: all)")
    parser.add_argument("--width", default="two", choices=sorted(WIDTHS), help="column width")
    parser.add_argument(
        "-o",
        "--out",
        default="timeseries.png",
        help="output file; .pdf gives a vector file (default: %(default)s)",
    )
    args = parser.parse_args(argv)
    try:
        series = _as_series(args.path, job=args.job, run_id=args.run_id)
        title = str(args.path)
        if len(series) == 1 and series[0].job is not None:
            # One job: the title says which, and what it sweeps.
            only = series[0]
            title += f": job {only.job}" + (f" ({only.swept})" if only.swept else "")
        fig = timeseries(
            series,
            tuple(s for s in args.signals.split(",") if s),
            joints=None if args.joints is None else [j - 1 for j in args.joints],
            width=args.width,
            title=title,
        )
    except (ValueError, FileNotFoundError, TypeError) as err:
        print(f"aofstsm-plot: {err}", file=sys.stderr)
        return 2
    out = Path(args.out)
    ext = out.suffix.lstrip(".") or "png"
    (target,) = save_figure(fig, out, formats=(ext,))
    print(f"aofstsm-plot: wrote {target}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
