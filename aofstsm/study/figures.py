"""Study figures styled like the paper's (one panel per joint, units, zooms), drawn with the
project's one style map (:func:`aofstsm.plotting.draw.series_style`): a controller has one colour
and a feedback one line style in every figure of every study; noisy runs are a lighter shade.

Each figure kind has a ``*_figure`` function that returns the :class:`~matplotlib.figure.Figure`
(tests look at it) and a wrapper of the name the presets use (``figures: [position, ...]`` in
``conf/experiment/``) that writes it as PNG and vector PDF. Diverged runs end in a stop marker
and say "diverged at t = … s" in the legend; y-limits come from the runs that did not diverge.
Legends sit below the panels, never over the data.
"""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path

import numpy as np

from aofstsm import family
from aofstsm.plotting.draw import (
    Series,
    axis_label,
    config_style_key,
    default_label,
    legend_below,
    mark_stop,
    member_label,
    new_figure,
    paper_style,
    save_figure,
    series_style,
    ylim_from,
)


def _save(fig, path: Path) -> list[Path]:
    return save_figure(fig, path)


def study_series(runs, results) -> list[Series]:
    """The runs of a study as :class:`~aofstsm.plotting.draw.Series`, labelled by the study.

    Runs that share controller × feedback × noise in one figure (Fig. 2's β values) keep the
    dash and get a hue and a marker each, in run order (``series_style``'s ``variant``).
    """
    from aofstsm.kernels.layout import SIGNAL_NAMES

    keys = [config_style_key(r.config) for r in runs]
    counts = defaultdict(int)
    for k in keys:
        counts[k] += 1
    seen = defaultdict(int)
    out = []
    for run, res, key in zip(runs, results, keys, strict=True):
        s = Series(
            run.label,
            *key,
            res.status,
            float(res.t_stop),
            np.asarray(res.t),
            {name: res.timeseries[:, :, i] for i, name in enumerate(SIGNAL_NAMES)},
        )
        if counts[key] > 1:
            s.variant = seen[key]
            seen[key] += 1
        out.append(s)
    return out


def _style(s: Series):
    return s.style


def _plot(ax, s: Series, t, y, **extra) -> bool:
    """Draw ``y`` (True), or nothing where it has no finite value (False): a run that stopped
    before the panel's window has no curve there, so it gets no legend entry from it."""
    from aofstsm.plotting.draw import diverged_label

    if not np.isfinite(y).any():
        return False
    label = extra.pop("label", diverged_label(s.label, s.status, s.t_stop))
    ax.plot(t, y, label=label, **{**_style(s), **extra})
    return True


def note(ax, text: str, where: str = "upper left") -> None:
    """A short note inside a panel (why a curve is missing, what is off scale)."""
    x, ha = (0.02, "left") if "left" in where else (0.98, "right")
    y, va = (0.96, "top") if "upper" in where else (0.04, "bottom")
    ax.text(
        x,
        y,
        text,
        transform=ax.transAxes,
        ha=ha,
        va=va,
        fontsize=6.0,
        gid="note",
        bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": "0.7", "lw": 0.4, "alpha": 0.9},
        zorder=6,
    )


def mark_clipping(ax, series, arrays, unit: str) -> None:
    """Say, with a triangle on the edge and a note, where the y-limits cut a drawn curve (the
    initial kick of a torque, say): the peak is off the scale, not absent."""
    lo, hi = ax.get_ylim()
    above, below = [], []
    for s, t, a in zip(series, (s.t for s in series), arrays, strict=True):
        finite = np.isfinite(a)
        for side, cut, out in ((1, a > hi, above), (-1, a < lo, below)):
            cut = cut & finite
            if not cut.any():
                continue
            k = int(np.flatnonzero(cut)[np.argmax(side * a[cut])])
            out.append(float(a[k]))
            ax.plot(
                [t[k]],
                [hi if side > 0 else lo],
                linestyle="none",
                marker="^" if side > 0 else "v",
                markersize=4.0,
                color=_style(s)["color"],
                markeredgecolor="k",
                markeredgewidth=0.4,
                clip_on=False,
                zorder=5,
                gid="clipped",
            )

    def short(v: float) -> str:  # 292, 5.7e3, -1.1e4
        text = f"{v:.3g}" if abs(v) < 1e3 else f"{v:.2g}"
        return text.replace("e+0", "e").replace("e+", "e")

    parts = []
    if above:
        parts.append(f"▲ {short(max(above))}")
    if below:
        parts.append(f"▼ {short(min(below))}")
    if parts:  # short: a torque panel is an eighth of the page wide
        note(ax, f"clipped [{unit}]:\n" + "  ".join(parts), "upper right")


def _finish_panel(ax, series, arrays, times=None):
    """y-limits from the runs that did not diverge, then the stop markers."""
    ok = [a for s, a in zip(series, arrays, strict=True) if s.status == "ok"]
    if ok and len(ok) < len(series):
        ylim_from(ax, ok)
    elif not ok and any(s.status == "diverged" for s in series):
        # Only diverged runs: the central 99 % of their samples, not the blow-up before the
        # stop (the stop marker sits on the edge and says where the run went off).
        finite = [a[np.isfinite(a)] for a in arrays]
        values = np.concatenate([v for v in finite if v.size] or [np.array([])])
        if values.size:
            lo, hi = np.percentile(values, [0.5, 99.5])
            pad = 0.1 * (hi - lo) if hi > lo else max(abs(hi), 1e-12)
            ax.set_ylim(lo - pad, hi + pad)
    for i, (s, a) in enumerate(zip(series, arrays, strict=True)):
        if s.status == "diverged":
            t = s.t if times is None else times[i]
            mark_stop(ax, t, a, s.t_stop, _style(s))


#: Two runs' curves "coincide" when they differ by less than this fraction of their range.
COINCIDE_RTOL = 0.01


def coinciding(series, name: str, rtol: float = COINCIDE_RTOL) -> list[str]:
    """ "B with A" for each run B whose signal ``name`` stays within ``rtol`` × A's peak |value|
    of an earlier run A's on every joint (both ``ok``): drawn later, B hides A or A hides B,
    so the figure's title says so."""
    out, taken = [], set()
    for i, a in enumerate(series):
        for b in series[i + 1 :]:
            if a.status != "ok" or b.status != "ok" or b.label in taken:
                continue
            x, y = a.signals[name], b.signals[name]
            if x.shape != y.shape:
                continue
            scale = np.nanmax(np.abs(x))
            if scale > 0 and np.nanmax(np.abs(x - y)) <= rtol * scale:
                out.append(f"{b.label} with {a.label}")
                taken.add(b.label)
    return out


def _title_with_coinciding(title: str, series, name: str, what: str) -> str:
    import textwrap

    same = coinciding(series, name)
    if not same:
        return title
    text = f"({what} coincide within {100 * COINCIDE_RTOL:g} %: {'; '.join(same)})"
    # Wrapped, so that a long list does not widen the figure past its column width.
    return title + "\n" + textwrap.fill(text, 110)


def _n_joints(results):
    return results[0].metrics.shape[0]


def _columns_title(axes, titles):
    for ax, title in zip(axes[0], titles, strict=True):
        ax.set_title(title)


# --------------------------------------------------------------------------------------------
# One figure per setting (``study.figure_split``; the PUMA 560 study)
# --------------------------------------------------------------------------------------------


def _split_value(key: str, config) -> tuple[str, str]:
    """(file-name part, title part) of ``config``'s value of split key ``key``."""
    if key == "feedback":
        sf = config.observer.feedback == "state"
        return ("sf", "state feedback (SF)") if sf else ("of", "output feedback (OF)")
    if key == "noise":
        noisy = config.noise.power > 0
        return ("noise", "paper's noise") if noisy else ("clean", "no noise")
    if key == "controller":
        from aofstsm.plotting.draw import CONTROLLER_NAMES

        kind = config.controller.kind
        return (kind, CONTROLLER_NAMES.get(kind, kind))
    raise ValueError(
        f"study.figure_split: {key!r} is not allowed: each one of 'feedback', 'noise', 'controller'"
    )


def split_runs(runs, keys) -> dict[tuple[str, str], list[int]]:
    """The indices of ``runs`` grouped by their values of ``keys`` (in run order), keyed by
    (file-name suffix, title suffix): a figure drawn per group compares only what differs
    within it (the controllers of one feedback and noise setting, say), so a noisy band never
    hides a clean trace and a legend lists a handful of curves."""
    groups: dict[tuple[str, str], list[int]] = {}
    for i, run in enumerate(runs):
        parts = [_split_value(k, run.config) for k in keys]
        key = ("_".join(p[0] for p in parts), ", ".join(p[1] for p in parts))
        groups.setdefault(key, []).append(i)
    return groups


# --------------------------------------------------------------------------------------------
# Position (paper Figs. 3 and 6)
# --------------------------------------------------------------------------------------------


#: Window of the moving RMS that shows how much noise passes into the estimates [s].
RMS_WINDOW = 0.05


def moving_rms(t: np.ndarray, x: np.ndarray, window: float = RMS_WINDOW) -> np.ndarray:
    """RMS of ``x`` over the trailing ``window`` seconds (NaN where the run had stopped)."""
    if t.size < 2:
        return np.abs(x)
    width = max(1, int(round(window / (t[1] - t[0]))))
    sq = np.where(np.isfinite(x), x * x, np.nan)
    csum = np.concatenate([[0.0], np.cumsum(np.nan_to_num(sq))])
    count = np.minimum(np.arange(1, x.size + 1), width)
    out = np.sqrt((csum[1:] - csum[np.maximum(np.arange(1, x.size + 1) - width, 0)]) / count)
    out[~np.isfinite(sq)] = np.nan
    return out


def position_figure(runs, results, title: str):
    """Desired vs actual positions per joint. With noise, also what the noise does to the
    estimates the controller uses, as a moving RMS over :data:`RMS_WINDOW`: of q̂ − q (in SF
    the noise itself, in OF what the differentiator lets through) and, for the OF runs, of
    q̂̇ − q̇ (the differentiated noise). SF uses the true q̇, so that error is exactly zero: it
    is not drawn, the panel's title says so, and without OF runs the column is left out."""
    series = study_series(runs, results)
    n = _n_joints(results)
    noisy = any(s.noisy for s in series)
    has_of = any(s.feedback == "output" for s in series)
    has_sf = any(s.feedback == "state" for s in series)
    ms = f"{1000 * RMS_WINDOW:g} ms"
    estimates = [("q_hat", "q", "q", "rad")]
    if has_of:
        estimates.append(("qdot_hat", "qdot", "\\dot q", "rad/s"))
    with paper_style():
        fig, axes = new_figure(n, 1 + len(estimates) if noisy else 1, width="two", sharex=True)
        for j in range(n):
            ax = axes[j, 0]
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
                _plot(ax, s, s.t, s.signals["q"][:, j])
            _finish_panel(ax, series, [s.signals["q"][:, j] for s in series])
            ax.set_ylabel(f"$q_{j + 1}$ [rad]")
            if not noisy:
                continue
            for col, (est, true, sym, unit) in enumerate(estimates, start=1):
                ax = axes[j, col]
                # SF feeds the true q̇ to the controller: its q̂̇ error is identically zero.
                shown = [s for s in series if est != "qdot_hat" or s.feedback == "output"]
                arrays = [
                    moving_rms(s.t, s.signals[est][:, j] - s.signals[true][:, j]) for s in shown
                ]
                for s, a in zip(shown, arrays, strict=True):
                    _plot(ax, s, s.t, a)
                _finish_panel(ax, shown, arrays)
                ax.set_ylabel(f"RMS $\\hat{{{sym}}}_{j + 1} - {sym}_{j + 1}$ [{unit}]")
        titles = ["position"]
        if noisy:
            titles.append(f"error of $\\hat q$, RMS over {ms}")
            if has_of:
                titles.append(
                    f"error of $\\hat{{\\dot q}}$, RMS over {ms}"
                    + ("\n(OF only: SF uses the true $\\dot q$)" if has_sf else "")
                )
        _columns_title(axes, titles)
        for ax in axes[-1]:
            ax.set_xlabel("time [s]")
        fig.suptitle(title)
        legend_below(fig, axes)
    return fig


def position(runs, results, path: Path, title: str) -> list[Path]:
    """Desired vs actual joint positions (paper Figs. 3 and 6)."""
    return _save(position_figure(runs, results, title), path)


# --------------------------------------------------------------------------------------------
# Tracking error (Figs. 2, 4, 7)
# --------------------------------------------------------------------------------------------


def _sf_of_pairs(series):
    """(SF, OF) pairs of one controller and noise setting, for the OF − SF panel."""
    by_key = {(s.controller, s.noisy, s.feedback): s for s in series}
    pairs = []
    for s in series:
        if s.feedback == "state" and (s.controller, s.noisy, "output") in by_key:
            pairs.append((s, by_key[(s.controller, s.noisy, "output")]))
    return pairs


#: Window of the moving RMS of the tracking error that compares Fig. 2's β values [s].
ERROR_RMS_WINDOW = 0.5


def error_figure(runs, results, title: str, transient: float = 1.0, difference: bool = False):
    """Tracking error per joint: the whole run, a zoom on t ≥ transient, and OF − SF.

    ``difference=True`` (Fig. 2) replaces the zoom by each run's moving RMS of e over
    :data:`ERROR_RMS_WINDOW` on t ≥ transient (log scale), with each run's RMS over all of
    t ≥ transient in the panel: a lower curve tracks better, which a signed difference of
    errors cannot show. An OF − SF curve is drawn where both runs have samples after the
    transient; a panel says which pairs it leaves out and why (OF diverged before).
    """
    series = study_series(runs, results)
    n = _n_joints(results)
    pairs = [] if difference else _sf_of_pairs(series)
    ncols = 2 + (1 if pairs else 0)
    titles = ["tracking error", f"zoom, t ≥ {transient:g} s"]
    if difference:
        titles[1] = f"RMS of e over {ERROR_RMS_WINDOW:g} s windows, t ≥ {transient:g} s"
    if pairs:
        titles.append(f"OF − SF, t ≥ {transient:g} s")
    with paper_style():
        fig, axes = new_figure(n, ncols, width="two", sharex="col")
        for j in range(n):
            full, second = axes[j, 0], axes[j, 1]
            arrays = [s.signals["e"][:, j] for s in series]
            for s, e in zip(series, arrays, strict=True):
                _plot(full, s, s.t, e)
            _finish_panel(full, series, arrays)
            full.set_ylabel(f"$e_{j + 1}$ [rad]")
            after = [s.t >= transient for s in series]
            if difference:
                rms, overall = [], []
                for s, keep in zip(series, after, strict=True):
                    e = s.signals["e"][keep, j]
                    r = moving_rms(s.t[keep], e, ERROR_RMS_WINDOW)
                    _plot(second, s, s.t[keep], r)
                    rms.append(r)
                    done = e[np.isfinite(e)]
                    overall.append(
                        f"{s.label}: {np.sqrt(np.mean(done * done)):.4g}"
                        if s.status == "ok" and done.size
                        else f"{s.label}: {s.status}"
                    )
                kept = [r for s, r in zip(series, rms, strict=True) if s.status == "ok"]
                ok = np.concatenate([r[np.isfinite(r)] for r in kept] or [np.array([])])
                if ok.size and ok.min() > 0:  # the runs that did not diverge set the scale
                    second.set_yscale("log")
                    second.set_ylim(ok.min() / 1.25, ok.max() * 1.25)
                for s, r, keep in zip(series, rms, after, strict=True):
                    if s.status == "diverged":
                        mark_stop(second, s.t[keep], r, s.t_stop, _style(s))
                note(second, f"RMS, t ≥ {transient:g} s [rad]\n" + "\n".join(overall))
                second.set_ylabel(f"RMS $e_{j + 1}$ [rad]")
            else:
                zoomed = [e[keep] for e, keep in zip(arrays, after, strict=True)]
                for s, z, keep in zip(series, zoomed, after, strict=True):
                    _plot(second, s, s.t[keep], z)
                _finish_panel(
                    second, series, zoomed, [s.t[k] for s, k in zip(series, after, strict=True)]
                )
                second.set_ylabel(f"$e_{j + 1}$ [rad]")
            if pairs:
                ax = axes[j, 2]
                diffs, shown, times, missing = [], [], [], []
                for sf, of in pairs:
                    keep = sf.t >= transient
                    d = (of.signals["e"][:, j] - sf.signals["e"][:, j])[keep]
                    # The difference inherits OF's status (SF never diverges alone here).
                    if _plot(ax, of, sf.t[keep], d, label=f"{of.label} − {sf.label}"):
                        diffs.append(d)
                        shown.append(of)
                        times.append(sf.t[keep])
                    else:
                        stopped = next((x for x in (of, sf) if x.status != "ok"), of)
                        missing.append(
                            f"{stopped.label} {stopped.status} at {stopped.t_stop:.3g} s"
                        )
                _finish_panel(ax, shown, diffs, times)
                if missing:
                    text = "OF − SF not drawn:\n" + "\n".join(missing)
                    note(ax, text, "lower left" if shown else "upper left")
                if shown:
                    ax.axhline(0.0, color="k", lw=0.5, zorder=1)
                else:  # nothing to draw: no axis of a made-up range either
                    ax.set_xlim(transient, max(float(s.t[-1]) for s in series))
                    ax.set_yticks([])
                ax.set_ylabel(f"$e_{j + 1}^{{OF}} - e_{j + 1}^{{SF}}$ [rad]")
        _columns_title(axes, titles)
        for ax in axes[-1]:
            ax.set_xlabel("time [s]")
        fig.suptitle(_title_with_coinciding(title, series, "e", "errors"))
        legend_below(fig, axes)
    return fig


def tracking_error(runs, results, path: Path, title: str, transient: float = 1.0) -> list[Path]:
    """Tracking error per joint (Figs. 4, 7): whole run, zoom on t ≥ transient, OF − SF."""
    return _save(error_figure(runs, results, title, transient, difference=False), path)


def tracking_error_difference(
    runs, results, path: Path, title: str, transient: float = 1.0
) -> list[Path]:
    """Tracking error per joint, and each run's moving RMS of it after the transient (Fig. 2;
    the name is the presets')."""
    return _save(error_figure(runs, results, title, transient, difference=True), path)


# --------------------------------------------------------------------------------------------
# Torque (Figs. 5 and 8)
# --------------------------------------------------------------------------------------------


def zoom_window(t_end: float, transient: float = 1.0, width: float = 0.2) -> tuple[float, float]:
    """A short window in the middle of the steady part, where the chattering band shows."""
    width = min(width, max(t_end - transient, 0.0) / 2 or t_end / 4)
    mid = transient + 0.5 * (t_end - transient) if t_end > transient else 0.5 * t_end
    return (mid - width / 2, mid + width / 2)


def torque_figure(runs, results, title: str, transient: float = 1.0):
    """Torques per joint, one pair of columns per controller (its own scale): the whole run
    (view clipped to the central 99 % of its samples, so an initial kick does not flatten the
    rest; a triangle on the edge and a note give the peak the view cuts) and a zoom on a short
    window that shows the chattering band."""
    series = study_series(runs, results)
    n = _n_joints(results)
    controllers = list(dict.fromkeys(s.controller for s in series))
    t_end = max(float(s.t[-1]) for s in series)
    window = zoom_window(t_end, transient)
    titles = []
    for c in controllers:
        titles += [member_label("controller", c), f"zoom {window[0]:.3g}–{window[1]:.3g} s"]
    with paper_style():
        fig, axes = new_figure(n, 2 * len(controllers), width="two", row_height=1.3)
        for j in range(n):
            for c, controller in enumerate(controllers):
                mine = [s for s in series if s.controller == controller]
                full, zoom = axes[j, 2 * c], axes[j, 2 * c + 1]
                arrays = [s.signals["tau"][:, j] for s in mine]
                for s, a in zip(mine, arrays, strict=True):
                    _plot(full, s, s.t, a)
                values = np.concatenate(
                    [
                        a[np.isfinite(a)]
                        for s, a in zip(mine, arrays, strict=True)
                        if s.status == "ok"
                    ]
                    or [a[np.isfinite(a)] for a in arrays]
                )
                if values.size:
                    lo, hi = np.percentile(values, [0.5, 99.5])
                    pad = 0.1 * (hi - lo) if hi > lo else max(abs(hi), 1e-9)
                    full.set_ylim(lo - pad, hi + pad)
                # The view hides the initial kick and a diverged run's blow-up: say so.
                mark_clipping(
                    full,
                    [s for s in mine if s.status == "ok"] or mine,
                    [a for s, a in zip(mine, arrays, strict=True) if s.status == "ok"] or arrays,
                    "N·m",
                )
                for s, a in zip(mine, arrays, strict=True):
                    if s.status == "diverged":
                        mark_stop(full, s.t, a, s.t_stop, _style(s))
                zoomed, times = [], []
                for s, a in zip(mine, arrays, strict=True):
                    keep = (s.t >= window[0]) & (s.t <= window[1])
                    _plot(zoom, s, s.t[keep], a[keep])
                    zoomed.append(a[keep])
                    times.append(s.t[keep])
                ok = [z for s, z in zip(mine, zoomed, strict=True) if s.status == "ok"]
                ylim_from(zoom, ok or zoomed)
                zoom.set_xlim(*window)
                if c == 0:
                    full.set_ylabel(f"$\\tau_{j + 1}$ [N·m]")
        _columns_title(axes, titles)
        for ax in axes[-1]:
            ax.set_xlabel("time [s]")
        fig.suptitle(_title_with_coinciding(title, series, "tau", "torques"))
        legend_below(fig, axes)
    return fig


def torque(runs, results, path: Path, title: str) -> list[Path]:
    """Control torques per joint (Figs. 5 and 8): own scale per controller, chattering zoom."""
    return _save(torque_figure(runs, results, title), path)


# --------------------------------------------------------------------------------------------
# Robustness (metric vs level)
# --------------------------------------------------------------------------------------------


def _sparse_log_labels(ax) -> None:
    """Label a short log y-axis at 1, 2, 5 × 10^k, with no minor labels."""
    from matplotlib.ticker import LogFormatterSciNotation, LogLocator, NullFormatter

    lo, hi = ax.get_ylim()
    if lo > 0 and hi / lo < 10**1.5:
        ax.yaxis.set_major_locator(LogLocator(base=10.0, subs=(1.0, 2.0, 5.0)))
        # minor_thresholds this high: every major tick (1, 2, 5 × 10^k) gets its label.
        ax.yaxis.set_major_formatter(
            LogFormatterSciNotation(labelOnlyBase=False, minor_thresholds=(100.0, 100.0))
        )
    ax.yaxis.set_minor_formatter(NullFormatter())


#: A robustness case whose name ends so runs at tuned gains: square markers, the printed
#: gains' twin keeps round ones (same controller colour and feedback dash).
TUNED_SUFFIX = ", tuned"


def robustness_figure(
    table,
    axes_spec: dict,
    title: str,
    metrics=("rmse_after_j1", "rmse_after_j2", "chattering"),
    omitted: str | None = None,
):
    """Metric-vs-level curves per case, one row per axis and one column per metric.

    A case's point is the mean over its seeds that did not diverge, with the 95 % bootstrap CI
    over the seeds as a band (:func:`aofstsm.study.robustness.summarise`; one seed: no band).
    A level at which a case diverged is a stop marker on the panel's top edge, and a note in
    the row's first panel says at which levels and, with several seeds, for how many of them
    (the legend lists each case once). A log axis spanning
    less than 1.5 decades is labelled at 1, 2 and 5 × 10^k only (matplotlib's minor labels
    crowd there). A feedback of a drawn controller that the study leaves out is named in the
    title, with the reason when ``omitted`` gives one.
    """
    from aofstsm.study.robustness import summarise

    axis_names = list(axes_spec)
    shown = set(zip(table["controller"], table["feedback"], strict=True))
    absent = [
        default_label(c, "state" if f == "SF" else "output", False)
        for c in dict.fromkeys(table["controller"])
        for f in ("SF", "OF")
        if (c, f) not in shown
    ]
    if omitted:
        title = f"{title}\n({omitted})"
    elif absent:
        title = f"{title}\n({', '.join(absent)}: not in this study)"
    stats = summarise(table, metrics)
    with paper_style():
        fig, grid = new_figure(len(axis_names), len(metrics), width="two", row_height=1.5)
        for r, axis in enumerate(axis_names):
            part = stats[stats["axis"] == axis]
            lost_text: list[str] = []
            for c, metric in enumerate(metrics):
                ax = grid[r, c]
                lost_levels = []
                for case, rows in part.groupby("case", sort=False):
                    rows = rows.sort_values("level")
                    first = rows.iloc[0]
                    kinds = {label: kind for kind, label in family.labels("observer").items()}
                    style = series_style(
                        first["controller"], kinds.get(first["feedback"], first["feedback"])
                    )
                    tuned = str(case).endswith(TUNED_SUFFIX)
                    lost = rows[rows["diverged"] > 0]
                    div = lost["level"].tolist()
                    if div and c == 0:  # said once per row, in its first panel
                        lost_text.append(
                            f"{case}: "
                            + ", ".join(
                                f"{v:g}" if k == n else f"{v:g} ({k}/{n})"
                                for v, k, n in zip(div, lost["diverged"], lost["n"], strict=True)
                            )
                        )
                    has = np.isfinite(rows[metric])
                    x = rows["level"][has]
                    ax.plot(
                        x,
                        rows[metric][has],
                        marker="s" if tuned else "o",
                        ms=3,
                        mfc=style["color"] if tuned else "white",
                        label=case,
                        **style,
                    )
                    low, high = rows[f"{metric}_low"][has], rows[f"{metric}_high"][has]
                    band = np.isfinite(low) & np.isfinite(high)
                    if band.any():
                        ax.fill_between(
                            x[band],
                            low[band],
                            high[band],
                            color=style["color"],
                            alpha=0.18,
                            lw=0,
                            gid="ci",
                        )
                    lost_levels.append((div, style))
                ax.set_yscale("log")
                lo, hi = ax.get_ylim()
                for div, style in lost_levels:
                    if div:
                        ax.plot(
                            div,
                            [hi] * len(div),
                            linestyle="none",
                            color=style["color"],
                            clip_on=False,
                            zorder=5,
                            gid="diverged",
                            marker="X",
                            markersize=6.0,
                            markeredgecolor="k",
                            markeredgewidth=0.5,
                        )
                ax.set_ylim(lo, hi)
                _sparse_log_labels(ax)
                if c == 0 and lost_text:
                    note(ax, "diverged at level (seeds):\n" + "\n".join(lost_text))
                ax.set_xlabel(axes_spec[axis].get("label", axis))
                ax.set_ylabel(axis_label(metric))
                ax.grid(alpha=0.3, which="both")
        n = int(stats["n"].max()) if len(stats) else 0
        if n > 1:
            title += f"\nmean over {n} noise seeds per point, band: 95 % bootstrap CI"
        fig.suptitle(title)
        legend_below(fig, grid)
    return fig


def robustness(
    table,
    axes_spec: dict,
    path: Path,
    title: str,
    metrics=("rmse_after_j1", "rmse_after_j2", "chattering"),
    omitted: str | None = None,
) -> list[Path]:
    """Metric-vs-level curves per case with CI bands (see :func:`robustness_figure`)."""
    return _save(robustness_figure(table, axes_spec, title, metrics, omitted), path)


# --------------------------------------------------------------------------------------------
# Stability maps (heat maps over two settings)
# --------------------------------------------------------------------------------------------


def stability(table, maps: dict, path: Path, title: str) -> list[Path]:
    """Heat maps of divergence fraction and tracking per map
    (:func:`aofstsm.study.stability.stability_figure`)."""
    from aofstsm.study.stability import stability as draw_maps

    return draw_maps(table, maps, path, title)
