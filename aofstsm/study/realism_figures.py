"""Figures of the realism study (:mod:`aofstsm.study.realism`), in the house style
(:mod:`aofstsm.plotting.draw`: 200 dpi PNG and vector PDF, units on the axes, one colour per
controller, the legend below the panels)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from aofstsm.plotting.draw import (
    controller_color,
    legend_below,
    new_figure,
    paper_style,
    save_figure,
)

#: Part 1's panels: the column of the amplitudes table, its axis label and Levant's order.
_QUANTITIES = (
    ("s_amp", "steady-state max |s|", 2.0),
    ("sdot_amp", "steady-state max |ds/dt| [1/s]", 1.0),
    ("chattering", "chattering [N·m/s]", None),
)


def chattering_figure_object(amplitudes, slopes):
    """The figure of part 1: one row per joint, one column per quantity, log-log against h_c,
    each controller's points with its fitted line (slope in the legend) and a grey guide of
    Levant's order."""
    joints = sorted(amplitudes["joint"].unique())
    with paper_style():
        fig, axes = new_figure(len(joints), len(_QUANTITIES), row_height=1.9)
        for r, joint in enumerate(joints):
            for c, (col, ylabel, order) in enumerate(_QUANTITIES):
                ax = axes[r, c]
                rows = amplitudes[amplitudes["joint"] == joint]
                slope_lines = []
                for label, g in rows.groupby("controller", sort=False):
                    color = controller_color(g["kind"].iloc[0])
                    h = g["control_dt"].to_numpy()
                    y = g[col].to_numpy()
                    fit = slopes[
                        (slopes["controller"] == label)
                        & (slopes["joint"] == joint)
                        & (slopes["quantity"] == col)
                    ].iloc[0]
                    ax.loglog(h * 1e3, y, "o", color=color, markersize=3.5, label=label)
                    if np.isfinite(fit["slope"]):
                        hh = np.array([h.min(), h.max()])
                        ax.loglog(
                            hh * 1e3,
                            np.exp(fit["intercept"]) * hh ** fit["slope"],
                            "-",
                            color=color,
                            linewidth=1.0,
                            label=f"_{label}",
                        )
                    slope_lines.append((f"slope {fit['slope']:.2f}", color))
                for k, (text, color) in enumerate(slope_lines):
                    ax.text(
                        0.03,
                        0.96 - 0.09 * k,
                        text,
                        transform=ax.transAxes,
                        fontsize=6,
                        color=color,
                        va="top",
                    )
                if order is not None:
                    # The guide through the median of the controllers at the shortest period.
                    h = np.sort(rows["control_dt"].unique())
                    level = np.nanmedian(rows.loc[rows["control_dt"] == h[0], col].to_numpy())
                    if np.isfinite(level) and level > 0:
                        ax.loglog(
                            h * 1e3,
                            level * (h / h[0]) ** order,
                            ":",
                            color="0.5",
                            linewidth=0.9,
                            label="Levant (2003): s ~ h_c², ds/dt ~ h_c" if c == 0 else "_levant",
                        )
                ax.set_xlabel("control period h_c [ms]")
                ax.set_ylabel(f"{ylabel}, joint {joint}")
        legend_below(fig, axes, ncol=5)
    return fig


def chattering_figure(amplitudes, slopes, path: Path) -> list[Path]:
    """:func:`chattering_figure_object` written as PNG and PDF at ``path``."""
    return save_figure(chattering_figure_object(amplitudes, slopes), path)


def events_figure_object(runs, results, spec: dict):
    """The figure of part 3: |e| per joint around the event, one row per event, one column per
    joint, each controller in its colour; the event as a vertical line."""
    t_event = float(spec.get("time", 5.0))
    events = list(dict.fromkeys(event for event, _, _ in runs))
    n = runs[0][2].n_joints
    with paper_style():
        fig, axes = new_figure(len(events), n, row_height=1.7)
        for (event, label, config), res in zip(runs, results, strict=True):
            r = events.index(event)
            if res.t is None:
                continue
            t = np.asarray(res.t)
            e = np.abs(res.signal("e"))
            for j in range(n):
                ax = axes[r, j]
                ax.semilogy(
                    t,
                    np.maximum(e[:, j], 1e-12),
                    color=controller_color(config.controller.kind),
                    linewidth=0.8,
                    label=label,
                )
                ax.axvline(t_event, color="0.4", linestyle=":", linewidth=0.8)
                # From a second before the event: the start-up transient is not the subject.
                ax.set_xlim(max(0.0, t_event - 1.0), float(t[-1]))
                ax.set_xlabel("t [s]")
                ax.set_ylabel(f"|e_{j + 1}| [rad], {event}")
        legend_below(fig, axes)
    return fig


def events_figure(runs, results, spec: dict, path: Path) -> list[Path]:
    """:func:`events_figure_object` written as PNG and PDF at ``path``."""
    return save_figure(events_figure_object(runs, results, spec), path)
