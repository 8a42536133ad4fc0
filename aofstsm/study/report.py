"""The paper study's report: the metrics table and a verdict on each claim (docs/model.md §9).

Every number in the report is read from the study's tables; the prose around them only says
which comparison each verdict makes.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from aofstsm.study import claims as cl
from aofstsm.study.tables import MD_COLUMNS, markdown_table


def _fmt(v):
    return "never" if v is None or (isinstance(v, float) and not math.isfinite(v)) else f"{v:.4g}"


def _indent(lines, pad="   "):
    return "\n".join(pad + line for line in lines)


def _rows(table, experiment):
    return table[table["experiment"] == experiment]


def figure_lines(table: pd.DataFrame, experiment: str) -> list[str]:
    """The runs behind a figure group, one line each (what the figures show; the verdicts come
    from the claims table, not from these single runs)."""
    t = _rows(table, experiment).set_index("label")
    lines = []
    for label, row in t.iterrows():
        lines.append(
            f"- {label}: {row['status']}, RMSE after 1 s joint 1 / joint 2 = "
            f"{_fmt(row['rmse_after_j1'])} / {_fmt(row['rmse_after_j2'])} rad, convergence time "
            f"(|e| < 0.01 rad) joint 1 / joint 2 = {_fmt(row['convergence_time_j1'])} / "
            f"{_fmt(row['convergence_time_j2'])} s, chattering: high-frequency torque RMS "
            f"{_fmt(row['chattering_hf'])} N·m, total variation {_fmt(row['chattering'])} N·m/s, "
            f"peak torque {_fmt(row['peak_torque'])} N·m"
        )
    return lines


def claim1_margin(table: pd.DataFrame, experiment="fig2_beta") -> str:
    """Fig. 2's single runs: the best β overall and its margin over the runner-up (not the
    max–min spread)."""
    t = _rows(table, experiment).set_index("beta")["rmse_after"].astype(float).sort_values()
    if len(t) < 2:
        return ""
    best, runner = t.index[0], t.index[1]
    margin = (t.iloc[1] - t.iloc[0]) / t.iloc[0]
    return (
        f"- Single runs of Fig. 2 ({experiment}): the best β by overall RMSE after 1 s is {best}, "
        f"{100 * margin:.2g} % below the runner-up β = {runner}."
    )


def _single(a_val, b_val, a_ok, b_ok, censored=False, names=("a", "b")):
    """One pair's outcome in words, failures first (the rules of model §9 for n = 1); ``names``:
    the two sides' display names."""
    if not (a_ok and b_ok):
        return "failure: " + " and ".join(
            side for side, ok in zip(names, (a_ok, b_ok), strict=True) if not ok
        )
    if censored and not (np.isfinite(a_val) or np.isfinite(b_val)):
        return "both never converge: undecided"
    o = int(cl.outcome([a_val], [b_val])[0])
    return {1: names[0], -1: names[1], 0: "neither"}[o]


def claim2_search(table: pd.DataFrame, band: float = 2.0, bound: float = 1.0e-2) -> list[str]:
    """The ``claim2_search`` sweep: one pair of single runs per setting (n = 1, so no verdict;
    the rules' logic tells who converges sooner and whether chattering may be compared)."""
    from aofstsm.family import label

    search = _rows(table, "claim2_search")
    names = (label("controller", "aofstsm"), label("controller", "fonftsm"))
    lines = []
    for (N, definition, fb), g in search.groupby(["N", "definition", "feedback"], sort=False):
        g = g.set_index("controller")
        if not {"aofstsm", "fonftsm"} <= set(g.index):
            continue
        a, b = g.loc["aofstsm"], g.loc["fonftsm"]
        ok_a, ok_b = a["status"] == "ok", b["status"] == "ok"
        conv = [
            _single(
                a[f"convergence_time_j{j}"], b[f"convergence_time_j{j}"], ok_a, ok_b, True, names
            )
            for j in (1, 2)
        ]
        ra, rb = float(a["rmse_after"]), float(b["rmse_after"])
        matched = ok_a and ok_b and max(ra, rb) <= min(bound, band * min(ra, rb))
        chat = (
            _single(a["chattering_hf"], b["chattering_hf"], ok_a, ok_b, names=names)
            if matched
            else f"not comparable (RMSE after 1 s {_fmt(ra)} vs {_fmt(rb)} rad: not both "
            f"below {bound:g} rad and within {band:g}×)"
        )
        lines.append(
            f"- N = {N}, {definition}, {fb}: sooner on joint 1 / 2: {conv[0]} / {conv[1]}; "
            f"less chattering (high-frequency torque RMS): {chat}"
        )
    return lines


def interpretations(table: pd.DataFrame) -> str:
    t = _rows(table, "interpretations")
    return markdown_table(
        t,
        [
            "label",
            "status",
            "rmse_after_j1",
            "rmse_after_j2",
            "chattering",
            "chattering_hf",
            "peak_torque",
        ],
    )


def _n_paragraph(table: pd.DataFrame) -> str:
    t = _rows(table, "interpretations").set_index("label")
    printed = t[t.index.str.startswith("SF, as settled")].iloc[0]
    matched = t[t.index.str.startswith("SF, N = diag(0.5, 5)")].iloc[0]
    of = t[t.index.str.startswith("OF, L = 1e3")].iloc[0]
    # M22 = m2 l2² + I2 for Table 1 (0.1 kg, 0.85 m, 5 kg m²).
    m22 = 0.1 * 0.85**2 + 5.0
    return (
        f"The printed N = diag(0.1, 0.1) against M22 = {m22:.3g} kg m² starves joint 2 "
        f"({m22 / 0.1:.3g}× less gain than N = M22 would give): its RMSE after 1 s is "
        f"{_fmt(printed['rmse_after_j2'])} rad in SF and {_fmt(of['rmse_after_j2'])} rad in "
        f"OF, while N = diag(0.5, 5) brings it to {_fmt(matched['rmse_after_j2'])} rad. Output "
        f"feedback with that N needs L large enough for the differentiator (rows above)."
    )


#: Studies of their own that the paper's report has a section for: run apart
#: (``aofstsm experiment=<name>``), their section is filled by :func:`fill_standalone`
#: (``python experiments/paper.py`` does it for the README).
STANDALONE = ("robustness", "stability")


def _standalone(name: str) -> str:
    return (
        f"Not part of `aofstsm experiment=paper`: a study of its own, `aofstsm "
        f"experiment={name}` (`python experiments/{name}.py`). `python experiments/paper.py` "
        "runs it after the paper and fills this section from its table.\n"
    )


def robustness(table: pd.DataFrame) -> str:
    """Mean [95 % bootstrap CI] over the seeds per point (:mod:`aofstsm.study.robustness`)."""
    from aofstsm.study import robustness as rb

    t = _rows(table, "robustness")
    return _standalone("robustness") if t.empty else rb.markdown(t)


def stability_section(table: pd.DataFrame) -> str:
    """The stability maps' cells (:mod:`aofstsm.study.stability`), as the preset defines them."""
    from aofstsm.study import stability as sm
    from aofstsm.study.definitions import study_settings

    t = _rows(table, "stability")
    if t.empty:
        return _standalone("stability")
    return sm.markdown(t, study_settings("stability")["maps"])


def fill_standalone(report: str, name: str, table: pd.DataFrame, figures: dict) -> str:
    """``report`` (the paper's REPORT.md text) with the section of study ``name`` (one of
    :data:`STANDALONE`), run on its own, filled from that run's ``table`` and ``figures``
    (stem → path, relative to the report's folder)."""
    if name not in STANDALONE:
        raise ValueError(f"name = {name!r} is not allowed: one of {STANDALONE}")
    if _standalone(name) not in report:
        raise ValueError(f"the report has no section waiting for study {name!r}")
    section = robustness(table) if name == "robustness" else stability_section(table)
    section += "".join(f"\n![{stem}]({path})\n" for stem, path in figures.items())
    return report.replace(_standalone(name), section)


def puma(table: pd.DataFrame) -> str:
    t = _rows(table, "puma560")
    if t.empty:
        return "(not run)\n"
    return markdown_table(
        t,
        [
            "label",
            "status",
            "rmse_after",
            "max_abs_e_after",
            "convergence_time",
            "chattering",
            "chattering_hf",
            "peak_torque",
        ],
    )


#: The "as printed" study of each of the paper's figure groups, and its "as intended" twin.
PRINTED_INTENDED = (
    ("Fig. 2", "fig2_beta", "fig2_beta_matched"),
    ("Figs. 3–5", "figs3_5_clean", "figs3_5_matched"),
    ("Figs. 6–8", "figs6_8_noise", "figs6_8_matched"),
)
#: The claim (and metric) each figure group illustrates, in the claims table.
FIGURE_CLAIMS = {
    "fig2": ("1", "rmse_after"),
    "figs3_5": ("2", "chattering_hf"),
    "figs6_8": ("3", "chattering_hf"),
}
#: "On the reference at the scale of the paper's figures": RMSE after 1 s on every joint [rad].
PICTURE_TOL = 0.01


def _tracks(table, experiment) -> bool:
    t = _rows(table, experiment)
    t = t[t["controller"] == "aofstsm"]
    cols = [c for c in t.columns if c.startswith("rmse_after_j")]
    # Columns of joints this arm does not have (j3 … of a 6-joint study) are all NaN.
    values = t[cols].dropna(axis=1, how="all").to_numpy(dtype=float)
    return (
        bool(len(t))
        and bool((t["status"] == "ok").all())
        and bool(np.isfinite(values).all())
        and bool((values < PICTURE_TOL).all())
    )


def figure_claim(claims: pd.DataFrame | None, experiment: str, setting: str) -> tuple[str, bool]:
    """The verdicts, from the claims table, of the claim a figure group illustrates in one
    setting ("as printed" / "as intended"): their text and whether every one holds."""
    claim, metric = next(v for k, v in FIGURE_CLAIMS.items() if experiment.startswith(k + "_"))
    if claims is None or not len(claims):
        return "no claims table", False
    rows = claims[
        (claims["claim"] == claim)
        & (claims["metric"] == metric)
        & claims["case"].str.startswith(setting + ",")
    ]
    if not len(rows):
        return "no comparison", False
    text = "; ".join(
        f"{r['case'].removeprefix(setting + ', ')}, {r['a']} vs {r['b']}: {r['verdict']}"
        for _, r in rows.iterrows()
    )
    return f"claim {claim} ({metric}): {text}", bool((rows["verdict"] == "holds").all())


def picture(
    table: pd.DataFrame, printed: str, intended: str, claims: pd.DataFrame | None = None
) -> dict[str, dict[str, object]]:
    """Per setting: does AOFSTSM track every joint, and does the figure's claim hold (every
    verdict of it in the claims table ``holds``)?"""
    out = {}
    for name, exp in (("as printed", printed), ("as intended", intended)):
        if _rows(table, exp).empty:
            continue
        verdict, holds = figure_claim(claims, exp, name)
        worst = _rows(table, exp)
        worst = worst[worst["controller"] == "aofstsm"]
        cols = [c for c in worst.columns if c.startswith("rmse_after_j")]
        diverged = worst.loc[worst["status"] != "ok", "label"].tolist()
        if diverged:
            why = ", ".join(diverged) + " diverged"
        elif len(worst) and float(np.nanmax(worst[cols].to_numpy(dtype=float))) >= PICTURE_TOL:
            why = "a joint misses its reference"
        else:
            why = "tracks"
        out[name] = {
            "experiment": exp,
            "tracks": _tracks(table, exp),
            "why": why,
            "worst_rmse": float(np.nanmax(worst[cols].to_numpy(dtype=float)))
            if len(worst)
            else math.nan,
            "verdict": verdict,
            "claim_holds": holds,
        }
    return out


def printed_vs_intended(table: pd.DataFrame, figures: dict, claims=None) -> str:
    """The "as printed" / "as intended" section: the figures side by side and which one
    reproduces the paper's picture (every AOFSTSM joint on its reference, RMSE after 1 s below
    :data:`PICTURE_TOL`, and the figure's claim holding)."""
    lines = [
        "| figures | setting | AOFSTSM worst joint RMSE after 1 s [rad] | claim | figures |",
        "|---|---|---|---|---|",
    ]
    sentences = []
    for title, printed, intended in PRINTED_INTENDED:
        result = picture(table, printed, intended, claims)
        if not result:
            continue
        for name, r in result.items():
            pngs = " ".join(
                f"[{stem.removeprefix(r['experiment'] + '_')}]({path})"
                for stem, path in figures.items()
                if path.split("/")[0] == r["experiment"]
            )
            lines.append(
                f"| {title} | {name} (`{r['experiment']}`) | {_fmt(r['worst_rmse'])} | "
                f"{r['verdict']} | {pngs} |"
            )
        good = [n for n, r in result.items() if r["tracks"] and r["claim_holds"]]
        which = " and ".join(good) if good else "neither setting"
        sentences.append(
            f"- {title}: the paper's picture is reproduced by **{which}**"
            + (
                ""
                if good
                else " ("
                + "; ".join(
                    f"{n}: " + r["why"] + (", claim holds" if r["claim_holds"] else ", claim fails")
                    for n, r in result.items()
                )
                + ")"
            )
            + "."
        )
    gallery = ["| as printed | as intended |", "|---|---|"]
    for _, printed, intended in PRINTED_INTENDED:
        mine = {
            s.removeprefix(printed + "_"): p
            for s, p in figures.items()
            if p.split("/")[0] == printed
        }
        twins = {
            s.removeprefix(intended + "_"): p
            for s, p in figures.items()
            if p.split("/")[0] == intended
        }
        for kind in mine:
            if kind in twins:
                gallery.append(
                    f"| ![{printed} {kind}]({mine[kind]}) | ![{intended} {kind}]({twins[kind]}) |"
                )
    return (
        "\n".join(lines)
        + "\n\n"
        + "\n".join(sentences)
        + "\n\n"
        + ("\n".join(gallery) + "\n" if len(gallery) > 2 else "")
    )


def _claim1_search(table: pd.DataFrame) -> list[str]:
    search = _rows(table, "claim1_search")
    lines = []
    for (N, k1_bar), g in search.groupby(["N", "k1_bar"], sort=False):
        g = g.set_index("beta")
        ok = g["status"].eq("ok").all()
        best = {
            c: g[c].astype(float).idxmin() for c in ("rmse_after", "rmse_after_j1", "rmse_after_j2")
        }
        lines.append(
            f"- N = {N}, k̄1 = {k1_bar}: best β overall / joint 1 / joint 2 = {best['rmse_after']} "
            f"/ {best['rmse_after_j1']} / {best['rmse_after_j2']}"
            + ("" if ok else " (a run diverged)")
        )
    return lines


CLAIM_TITLES = {
    "1": "β = 0.99 gives better tracking than β = 0.1 and β = 0.5 (Fig. 2)",
    "2": "Without noise, the proposed method in SF and OF converges faster than FONFTSM, with "
    "chatter-free torque (Figs. 3–5)",
    "3": "Under measurement noise, the proposed method shows small chattering and FONFTSM immense "
    "oscillations (Figs. 6–8)",
    "C": "Conclusion: better robustness, fast response and tracking error than FONFTSM",
}


def verdicts_section(claims: pd.DataFrame | None, figures: dict | None = None) -> str:
    """The verdicts, generated from the claims table (its rows, factors, sample counts and
    preconditions are read from it): per claim a Markdown table, then the counts."""
    from aofstsm.study.compare import claims_markdown

    if claims is None or not len(claims):
        return "## Verdicts on the paper's claims (docs/model.md §9)\n\n(no claims study ran)\n"
    counts = claims["verdict"].value_counts()
    ns = sorted({int(n) for n in claims["n"]})
    factors = sorted({f for f in claims["factors"]})
    lines = [
        "## Verdicts on the paper's claims (docs/model.md §9)",
        "",
        f"{len(claims)} comparisons over {' / '.join(map(str, ns))} paired samples each "
        f"(`claims.parquet`, `claims_detail.parquet`): "
        + ", ".join(f"{counts.get(v, 0)} {v}" for v in cl.VERDICTS)
        + f". A verdict is `holds` when both sides meet the precondition in every pair, neither "
        f"side failed a run, the Holm-adjusted Wilcoxon p-value is below {cl.ALPHA:g} and the 95 % "
        "bootstrap CI of the effect lies on a's side; `does_not_hold` when the evidence lies on "
        "b's side; `undecided` otherwise. Effects: a / b (geometric mean) for ratios, a − b "
        "(mean, censored times at T) for convergence times. Chattering is decided on "
        "`chattering_hf`, the RMS of the applied torque above the cutoff (docs/model.md §8): "
        "the total variation (`chattering`) also counts the nominal torque's swings and "
        "low-frequency limit cycles, so it stays a reported column of the tables and decides "
        "nothing. The factors randomised per sample: " + "; ".join(f"`{f}`" for f in factors) + ".",
        "",
    ]
    for claim, g in claims.groupby("claim", sort=False):
        pre = "; ".join(
            dict.fromkeys(f"{r['metric']}: {r['precondition']}" for _, r in g.iterrows())
        )
        lines += [
            f"### Claim {claim}: {CLAIM_TITLES.get(str(claim), '')}",
            "",
            f"Preconditions: {pre}.",
            "",
            claims_markdown(g),
        ]
    sens = claims.attrs.get("sensitivity")
    if sens is not None and len(sens):
        lines += [
            "### Sensitivity of the verdicts to their thresholds",
            "",
            "Each threshold moved alone over the range below (the others at the study's values); "
            "`flipped` counts the verdicts that change (`sensitivity.parquet`).",
            "",
            markdown_table(
                sens, ["threshold", "value", "study_value", "flipped", "verdicts", *cl.VERDICTS]
            ),
        ]
    if figures:
        for stem in ("claims_effects", "claims_sensitivity"):
            path = next((p for s, p in figures.items() if s == stem), None)
            if path:
                lines.append(f"![{stem}]({path})")
        lines.append("")
    return "\n".join(lines)


def sliding_section(table: pd.DataFrame) -> str:
    """Which settings can hold a sliding mode at all: super-twisting's necessary condition
    |dη_eq/dt| ≤ k2 along the reference (docs/model.md §6), from the table's
    ``sliding_margin_j*`` columns (the fraction of the run where it fails)."""
    cols = sorted(c for c in table.columns if c.startswith("sliding_margin_j"))
    rows = table.dropna(subset=cols[:1]) if cols else table.iloc[0:0]
    cols = [c for c in cols if rows[c].notna().any()]  # the joints these arms have
    if rows.empty:
        return "No run of a super-twisting controller: the condition does not apply.\n"
    rows = rows.drop_duplicates(["controller", "N", *cols])
    lines = [
        "| controller | N | " + " | ".join(f"fails, joint {c[-1]}" for c in cols) + " | slides? |",
        "|---|---|" + "---|" * len(cols) + "---|",
    ]
    for _, r in rows.iterrows():
        failing = [float(r[c]) for c in cols]
        verdict = (
            "can slide"
            if max(failing) == 0
            else "cannot slide on "
            + ", ".join(f"joint {c[-1]}" for c, v in zip(cols, failing, strict=True) if v > 0)
        )
        cells = " | ".join(f"{100 * v:.1f} % of the run" for v in failing)
        lines.append(f"| {r['controller']} | {r['N']} | {cells} | {verdict} |")
    return (
        "Super-twisting holds s = ṡ = 0 only while its integral term can follow the rate the\n"
        "reference asks of it, |dη_eq/dt| ≤ k2 (a necessary condition; docs/model.md §6,\n"
        "`aofstsm.diagnostics.sliding_condition`). Where it fails, a run is not in a sliding\n"
        "mode, whatever its error: this report calls no such run sliding.\n\n"
        + "\n".join(lines)
        + "\n"
    )


def _memory_text(table: pd.DataFrame) -> str:
    """The memory kinds and GL definitions the runs used, read from the table (model §5)."""
    kinds = sorted(set(table["memory"])) if "memory" in table else []
    definitions = sorted(set(table["definition"])) if "definition" in table else []
    kind = " / ".join(f"`{k}`" for k in kinds) or "an unrecorded"
    definition = " / ".join(d.replace("_", "–").title() for d in definitions) or "unrecorded"
    return f"{kind} memory ({definition})"


def paper_report(
    table: pd.DataFrame, command: str, seconds: float, figures: dict, claims=None
) -> str:
    """Markdown report for the ``paper`` study (its verdicts from ``claims``, the claims table)."""
    main = table[table["experiment"].isin([exp for _, *pair in PRINTED_INTENDED for exp in pair])]
    fig_lines = "\n".join(f"![{name}]({path})" for name, path in figures.items())
    finished = table.loc[table["status"] == "ok", "t_stop"].astype(float)
    horizon = f"T = {finished.max():g} s" if len(finished) else "T unknown"
    return f"""# The paper's Section 5, reproduced by aofstsm

Generated by `{command}` in {seconds:.0f} s (all numbers below are read from the Parquet tables
it wrote; rerun it to regenerate this page). {horizon}, dt = 1 ms, RK4, metrics from t ≥ 1 s.

The same claims with every controller's gains tuned on the same budget and objective, next to
these verdicts: `experiments/TUNED.md` in the repository (`python experiments/tuned_comparison.py`).

{verdicts_section(claims, figures)}
## Can it slide? The gains against the sliding condition

{sliding_section(main)}
## The single runs behind the figures

These are the figures' runs, one each; the verdicts above are over paired samples.

1. Fig. 2 (`fig2_beta`):
{_indent(figure_lines(table, "fig2_beta"))}
   {claim1_margin(table)}
   - Sweep `claim1_search` (β × k̄1 × N), the best β by overall RMSE after 1 s per setting:
{_indent(_claim1_search(table), "     ")}
2. Figs. 3–5 (`figs3_5_clean`):
{_indent(figure_lines(table, "figs3_5_clean"))}
   - Sweep `claim2_search` (controller × feedback × N × GL definition; single runs, so no
     verdict: who converges sooner, and chattering only where tracking is matched):
{_indent(claim2_search(table), "     ")}
3. Figs. 6–8 (`figs6_8_noise`, one noise seed):
{_indent(figure_lines(table, "figs6_8_noise"))}

## As printed and as intended (Figs. 2–8)

Each figure group is drawn twice: with the printed gains (N = diag(0.1, 0.1), L = 1e3) and with
N matched to the inertia, N = diag(0.5, 5), and L = 1e4 (`conf/experiment/*_matched.yaml`;
docs/model.md §7). A setting reproduces the paper's picture when AOFSTSM keeps every joint on
its reference at the figures' scale (RMSE after 1 s below {PICTURE_TOL:g} rad, SF and OF) and the
figure's claim holds (Fig. 2: claim 1; Figs. 3–5: claim 2's chattering; Figs. 6–8: claim 3).

{printed_vs_intended(table, figures, claims)}
## Metrics (docs/model.md §8)

{markdown_table(main, MD_COLUMNS)}
## Interpretations taken (docs/model.md §1–§6) and their effect

Settled as docs/model.md says: textbook gravity (the printed cos q2 in G1 does not conserve energy),
the Euler–Lagrange C q̇ that belongs to the printed M, τ = N u (the paper writes N twice),
the differentiator's `sign(z0 − y)` and v0 (the printed `sign(z0 − s)`, ż0 are typos), λ =
(1.1, 1.5, 2.0) and L chosen by us (the paper gives none), the Grünwald–Letnikov operator
with {_memory_text(main)}, Livne–Levant discretization of the differentiator, noise σ = sqrt(P/Ts).
Each row changes one of them on the paper's run (`conf/experiment/interpretations.yaml`):

{interpretations(table)}
{_n_paragraph(table)}

## Robustness (I1, I2, l1, l2, payload, disturbance, noise; printed and tuned gains)

One axis at a time about the paper's run under the paper's noise (`conf/experiment/robustness.yaml`,
which says where the tuned gains come from); each point: mean over its noise seeds that did not
diverge [95 % bootstrap CI], and how many of its seeds diverged.

{robustness(table)}
## Stability maps (divergence and tracking over L × N in OF, β × ν in SF)

{stability_section(table)}
## Beyond two joints: PUMA 560 (`conf/experiment/puma560.yaml`)

The model-free claim on a 6-DOF arm (serial-arm plant, sum-of-sines trajectory, per-joint N =
diag M(qn)); overall metrics:

{puma(table)}
## Figures

{fig_lines}
"""
