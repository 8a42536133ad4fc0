"""Paired comparisons of two controllers under the claims' decision rules (docs/model.md §9).

:func:`compare` (``aofstsm.compare``) is the user's call: two configs, the rules, the
randomised factors and the number of paired samples; both sides run as one
:func:`aofstsm.simulate_batch` over the same samples, and the rows of the claims table come
back (:mod:`aofstsm.study.claims`). The ``claims`` study kind (``conf/experiment/claims.yaml``,
part of ``experiment=paper``) and the ``compare`` preset use the same machinery.

Randomised factors (one draw per sample, the same draw on both sides):

=====================  =======================================================================
factor                 what a sample changes
=====================  =======================================================================
noise                  the run's seed (the measurement-noise realisation; model §3)
initial_condition      plant.q0: each joint uniform in [−0.3, 0.3] rad (q̇0 = 0)
trajectory             trajectory.kind = sines, one term per joint: amplitude uniform in
                       [0.2, 0.6] rad, frequency uniform in [1, 4] rad/s, offset and phase 0
plant                  m1, m2, I1, I2, l1, l2 each scaled by a factor uniform in [0.8, 1.2]
                       (two-link arm; the config has no payload field, so no payload)
=====================  =======================================================================
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np
import pandas as pd

from aofstsm.config.tree import ConfigError, RunConfig
from aofstsm.study import claims as cl

FACTORS = ("noise", "initial_condition", "trajectory", "plant")
#: The randomised factors of a noise-free comparison (one noise seed says nothing there).
NOISE_FREE_FACTORS = ("initial_condition", "trajectory", "plant")
#: Default number of paired samples.
N_SAMPLES = 30
#: Ranges of the factor draws (see the module docstring).
Q0_RANGE = (-0.3, 0.3)
AMPLITUDE_RANGE = (0.2, 0.6)
FREQUENCY_RANGE = (1.0, 4.0)
PLANT_SCALE = (0.8, 1.2)
PLANT_KEYS = ("m1", "m2", "I1", "I2", "l1", "l2")

#: The rules a user names by word in :func:`compare`.
RULES = {
    "tracking": cl.Rule(
        "tracking",
        "rmse_after",
        precondition="tracks",
        statement="a tracks better (lower RMSE after the transient)",
    ),
    "convergence": cl.Rule(
        "convergence",
        "convergence_time",
        effect="difference",
        censored=True,
        statement="a converges sooner (every joint within the convergence tolerance)",
    ),
    # Chattering is decided on the torque's high-frequency RMS (chattering_hf, docs/model.md
    # §8-§9), not on its total variation, which also counts the nominal torque's swings and
    # low-frequency limit cycles.
    "chattering": cl.Rule(
        "chattering",
        "chattering_hf",
        precondition="matched",
        statement="a chatters less at matched tracking (high-frequency torque RMS)",
    ),
}


def draw_samples(base: RunConfig, factors, n: int, seed: int = 0) -> list[dict]:
    """``n`` paired samples: per sample the dotted-path changes of each randomised factor.

    The draws come from ``numpy.random.default_rng(seed)`` in a fixed order, so the same
    arguments give the same samples on every machine.
    """
    factors = tuple(factors)
    bad = [f for f in factors if f not in FACTORS]
    if bad:
        raise ConfigError("factors", list(factors), f"each one of {list(FACTORS)}")
    if not (isinstance(n, int | np.integer) and not isinstance(n, bool) and n >= 1):
        raise ConfigError("seeds", n, "a count >= 1 of paired samples, or a list of seeds")
    if "plant" in factors and base.plant.kind != "two_link":
        raise ConfigError(
            "plant.kind", base.plant.kind, "'two_link' for the plant factor (its m1 … l2)"
        )
    rng = np.random.default_rng(seed)
    nj = base.n_joints
    samples = []
    for i in range(int(n)):
        s: dict = {"seed": int(seed) * 1_000_003 + i if "noise" in factors else base.seed}
        q0 = rng.uniform(*Q0_RANGE, nj)
        amp = rng.uniform(*AMPLITUDE_RANGE, nj)
        freq = rng.uniform(*FREQUENCY_RANGE, nj)
        scale = rng.uniform(*PLANT_SCALE, len(PLANT_KEYS))
        if "initial_condition" in factors:
            s["plant.q0"] = tuple(float(x) for x in q0)
            s["plant.qdot0"] = 0.0
        if "trajectory" in factors:
            s["trajectory.kind"] = "sines"
            s["trajectory.offset"] = 0.0
            s["trajectory.amplitude"] = [float(x) for x in amp]
            s["trajectory.frequency"] = [float(x) for x in freq]
            s["trajectory.phase"] = 0.0
        if "plant" in factors:
            for key, k in zip(PLANT_KEYS, scale, strict=True):
                s[f"plant.{key}"] = float(getattr(base.plant, key) * k)
        samples.append(s)
    return samples


def factors_for(a: RunConfig, b: RunConfig) -> tuple[str, ...]:
    """Default factors: noise seeds where either side is noisy, else the noise-free factors."""
    return ("noise",) if (a.noise.power > 0 or b.noise.power > 0) else NOISE_FREE_FACTORS


def _rules(rule) -> list[cl.Rule]:
    items = rule if isinstance(rule, list | tuple) else [rule]
    out = []
    for r in items:
        if isinstance(r, cl.Rule):
            out.append(r)
        elif isinstance(r, str) and r in RULES:
            out.append(RULES[r])
        else:
            raise ConfigError("rule", r, f"a claims.Rule or one of {sorted(RULES)}")
    if not out:
        raise ConfigError("rule", rule, "at least one rule")
    return out


def _side_frame(results) -> pd.DataFrame:
    return pd.DataFrame([r.summary() for r in results])


def compare(
    a: RunConfig,
    b: RunConfig,
    rule="tracking",
    factors=None,
    seeds=N_SAMPLES,
    *,
    names: tuple[str, str] = ("a", "b"),
    case: str = "",
    seed: int = 0,
    alpha: float = cl.ALPHA,
) -> pd.DataFrame:
    """Compare ``a`` against ``b`` over paired samples and decide each rule's claim.

    Parameters
    ----------
    a, b : RunConfig
        The two sides (same horizon T). Each sample applies the same changes to both.
    rule : str, Rule or list of them
        ``"tracking"``, ``"convergence"``, ``"chattering"`` (`RULES`) or
        `aofstsm.study.claims.Rule` objects; each gives one row.
    factors : sequence of str, optional
        Randomised factors, from `FACTORS`. Default: ``("noise",)`` when either side has
        measurement noise, else ``("initial_condition", "trajectory", "plant")``.
    seeds : int or sequence of int
        The number of paired samples (default 30), or the noise seeds themselves (then the
        other factors are drawn once per seed).
    names : (str, str)
        How the table names the sides.
    case : str
        The ``case`` column (default: the factors).
    seed : int
        Seed of the factor draws.
    alpha : float
        Significance level of the verdicts.

    Returns
    -------
    pandas.DataFrame
        One row per rule: the columns of ``claims.parquet`` (`aofstsm.study.claims.COLUMNS`)
        and then the detail columns (probability of improvement and its CI, the precondition,
        the factors).
    """
    from aofstsm.engine.run import simulate_batch

    for side, c in (("a", a), ("b", b)):
        if not isinstance(c, RunConfig):
            raise ConfigError(side, type(c).__name__, "a RunConfig")
    if a.T != b.T:
        raise ConfigError("b.T", b.T, f"the same horizon as a (T = {a.T})")
    rules = _rules(rule)
    factors = factors_for(a, b) if factors is None else tuple(factors)
    if "noise" in factors and a.noise.power == 0 and b.noise.power == 0:
        raise ConfigError("factors", list(factors), "'noise' only where a side has noise.power > 0")
    if isinstance(seeds, int | np.integer) and not isinstance(seeds, bool):
        samples = draw_samples(a, factors, int(seeds), seed)
    else:
        seeds = [int(s) for s in seeds]
        samples = draw_samples(a, factors, len(seeds), seed)
        for s, value in zip(samples, seeds, strict=True):
            s["seed"] = value
    configs = [c.replace(**s) for c in (a, b) for s in samples]
    results = list(simulate_batch(configs))
    n = len(samples)
    fa, fb = _side_frame(results[:n]), _side_frame(results[n:])
    label = case or ", ".join(factors)
    rows = [
        cl.compare(r, fa, fb, names[0], names[1], label, a.T, ", ".join(factors), seed)
        for r in rules
    ]
    return cl.decide(rows, alpha)


def write_claims(frame: pd.DataFrame, out: Path, metadata: dict | None = None) -> list[Path]:
    """``claims.parquet`` (exactly :data:`aofstsm.study.claims.COLUMNS`) and
    ``claims_detail.parquet`` in ``out``, each written atomically."""
    from aofstsm.study.outputs import write_parquet

    out = Path(out)
    return [
        write_parquet(cl.claims_only(frame), out / "claims.parquet", metadata),
        write_parquet(cl.details_only(frame), out / "claims_detail.parquet", metadata),
    ]


# ----------------------------------------------------------------------------------------------
# The claims study (conf/experiment/claims.yaml, kind: claims; the compare preset)
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Comparison:
    """One comparison of a claims study: the sides' overrides, the rules and the factors."""

    case: str
    a: str
    b: str
    a_overrides: tuple[str, ...]
    b_overrides: tuple[str, ...]
    rules: tuple[cl.Rule, ...]
    factors: tuple[str, ...]

    def key(self, side: str) -> str:
        return f"{self.case} | {self.a if side == 'a' else self.b}"


def _rule(spec, settings: dict) -> cl.Rule:
    if isinstance(spec, str):  # a named rule (RULES), at the study's thresholds
        if spec not in RULES:
            raise ConfigError("study.rules", spec, f"one of {sorted(RULES)} or a Rule mapping")
        spec = {k: getattr(RULES[spec], k) for k in RULES[spec].__dataclass_fields__}
        spec.pop("bound"), spec.pop("band")
    spec = dict(spec)
    spec.setdefault("bound", float(settings.get("bound", 1.0e-2)))
    spec.setdefault("band", float(settings.get("band", 2.0)))
    try:
        return cl.Rule(**spec)
    except TypeError as err:
        raise ConfigError("study.comparisons.rules", spec, f"Rule fields ({err})") from None


def _side(value, field: str) -> list[str]:
    """A side as overrides: a mapping (``{controller: sta, observer: output}``) or a list of
    ``key=value`` strings."""
    if isinstance(value, dict):
        return [f"{k}={v}" for k, v in value.items()]
    if isinstance(value, list | tuple) and all(isinstance(v, str) and "=" in v for v in value):
        return list(value)
    raise ConfigError(field, value, "a mapping of overrides or a list of 'key=value' strings")


def comparisons(settings: dict) -> list[Comparison]:
    """The comparisons a claims study's ``study`` node names: each entry of
    ``study.comparisons`` crossed with each of ``study.settings`` (name → overrides)."""
    out = []
    variants = settings.get("settings") or {"": []}
    entries = settings.get("comparisons") or []
    if not entries and settings.get("a") is not None:  # the compare preset: one comparison
        entries = [
            {
                "case": settings.get("case") or "",
                "factors": settings.get("factors"),
                "a": {settings.get("a_name") or "a": _side(settings["a"], "study.a")},
                "b": {settings.get("b_name") or "b": _side(settings["b"], "study.b")},
                "rules": settings.get("rules") or ["tracking"],
            }
        ]
    for entry in entries:
        for variant, extra in variants.items():
            factors = tuple(entry.get("factors") or ())
            case = ", ".join(x for x in (variant, entry.get("case", "")) if x)
            for b_name, b_ov in entry["b"].items():
                ((a_name, a_ov),) = entry["a"].items()
                out.append(
                    Comparison(
                        case,
                        a_name,
                        b_name,
                        (*extra, *a_ov),
                        (*extra, *b_ov),
                        tuple(_rule(r, settings) for r in entry["rules"]),
                        factors,
                    )
                )
    if not out:
        raise ConfigError("study.comparisons", settings.get("comparisons"), "at least one entry")
    return out


@lru_cache(maxsize=256)
def _side_config(overrides: tuple[str, ...], where: tuple) -> RunConfig:
    """A side's config (a frozen RunConfig, so shared safely), composed once per process, config
    search path (``where``) and overrides: a study with parts plans its kernels over the same
    sides it then runs, and the realism study names its claims' runs twice."""
    from aofstsm.app.compose import compose, to_run_config

    return to_run_config(compose(list(overrides)))


def claim_runs(name: str, settings: dict, base: tuple[str, ...]) -> list[tuple]:
    """Every run of a claims study, as the fields of a :class:`aofstsm.study.definitions.StudyRun`
    (label, case, overrides, config, axis, level): per side (``case`` = "<comparison case> |
    <side>") one run per paired sample (``axis`` "sample", ``level`` = sample), then its reruns
    at moved thresholds. A side that two comparisons share runs once."""
    from aofstsm.app.compose import search_path_key

    n = int(settings.get("samples", N_SAMPLES))
    seed = int(settings.get("seed", 0))
    runs, seen, limits = [], set(), {}
    for comp in comparisons(settings):
        for side, ov in (("a", comp.a_overrides), ("b", comp.b_overrides)):
            key = comp.key(side)
            if key in seen:
                continue
            seen.add(key)
            overrides = (*base, *ov)
            config = _side_config(overrides, search_path_key())
            factors = comp.factors or factors_for(config, config)
            samples = draw_samples(config, factors, n, seed)
            for i, s in enumerate(samples):
                runs.append(
                    (f"{key}, sample {i}", key, overrides, config.replace(**s), "sample", i)
                )
            for threshold, value in _reruns(settings, comp, config):
                for i, s in enumerate(samples):
                    sample = config.replace(**s)
                    runs.append(
                        (
                            f"{key}, sample {i}, {threshold}={value:g}",
                            key,
                            overrides,
                            sample.replace(**_moved(threshold, value, sample, limits)),
                            f"{threshold}={value:g}",
                            i,
                        )
                    )
    return runs


#: The torque limit's rerun: ``torque_limit`` = v runs the samples with ``actuator=limited`` at
#: v × the arm's rule, :data:`TORQUE_FACTOR` × the peak inverse-dynamics torque of the sample's
#: own plant and trajectory (:func:`aofstsm.tuning.convergence.torque_limits`); the study itself
#: runs the ideal actuator (no limit).
TORQUE_LIMIT = "torque_limit"
TORQUE_FACTOR = 2.0
#: Instants over [0, T] at which the rule reads the inverse dynamics (the samples' sines are at
#: most 4 rad/s: 20 ms steps over T = 10 s put the peak within 0.01 %).
TORQUE_SAMPLES = 501


def _moved(threshold: str, value: float, sample: RunConfig, limits: dict) -> dict:
    """The dotted-path changes of a rerun of ``sample`` at ``threshold`` = ``value``."""
    if threshold != TORQUE_LIMIT:
        return {threshold: value}
    from aofstsm.tuning.convergence import torque_limits

    key = repr((sample.plant, sample.trajectory, sample.T))
    if key not in limits:  # the sides share their draws: one evaluation per plant and reference
        limits[key] = np.asarray(torque_limits(sample, TORQUE_FACTOR, TORQUE_SAMPLES))
    return {"actuator.kind": "limited", "actuator.tau_max": tuple(value * limits[key])}


#: Thresholds read inside the kernel (the metrics accumulate there): moving them means running
#: the samples again. Which rules each one changes decides which comparisons rerun.
RERUN_METRICS = {
    "metrics.convergence_tol": ("convergence_time",),
    "metrics.transient": ("rmse_after", "max_abs_e_after", "chattering_hf"),
    "metrics.chattering_cutoff": ("chattering_hf",),
    TORQUE_LIMIT: ("",),  # a saturation moves every metric: every comparison runs again
}


def _reruns(settings: dict, comp: Comparison, config: RunConfig):
    """The (threshold, value) pairs at which a comparison's samples run again: those of
    ``study.reruns`` that one of its rules reads (a transient must stay below T)."""
    out = []
    for threshold, values in (settings.get("reruns") or {}).items():
        if threshold not in RERUN_METRICS:
            raise ConfigError(
                f"study.reruns.{threshold}", values, f"one of {sorted(RERUN_METRICS)}"
            )
        reads = RERUN_METRICS[threshold]
        if not any(r.metric.startswith(reads) or r.tracking.startswith(reads) for r in comp.rules):
            continue
        for v in values:
            if not (isinstance(v, int | float) and not isinstance(v, bool) and v > 0):
                raise ConfigError(f"study.reruns.{threshold}", v, "a number > 0")
            if threshold == "metrics.transient" and not float(v) < config.T:
                continue  # no "after" part: this level does not exist for the run
            if threshold == "metrics.chattering_cutoff" and not float(v) < 0.5 / config.dt:
                raise ConfigError(
                    f"study.reruns.{threshold}",
                    v,
                    f"below the step's Nyquist {0.5 / config.dt:g} Hz",
                )
            out.append((threshold, float(v)))
    return out


def with_horizon(settings: dict, runs) -> dict:
    """``settings`` with what deciding the claims reads from the runs (``runs``: the
    :class:`~aofstsm.study.definitions.StudyRun` list of :func:`claim_runs`): ``T_horizon``,
    the horizon at which a convergence time is censored, and ``study_values``, the study's own
    value of each threshold a rerun moves (the figure and the table mark them)."""
    from aofstsm.config.tree import chattering_cutoff_of, transient_of

    main = next(r.config for r in runs if r.axis == "sample")
    return {
        **settings,
        "T_horizon": float(main.T),
        "study_values": {
            "metrics.convergence_tol": main.metrics.convergence_tol,
            "metrics.transient": transient_of(main),
            "metrics.chattering_cutoff": chattering_cutoff_of(main),
        },
    }


def evaluate(
    table: pd.DataFrame,
    settings: dict,
    experiment: str,
    intervals: bool = True,
    axis: str = "sample",
) -> pd.DataFrame:
    """The claims table of a claims study from its metrics table (one row per run, columns
    ``case``, ``axis``, ``level``, ``status`` and the metrics;
    :func:`aofstsm.study.runner.metrics_table`). ``axis``: the study's samples (``"sample"``)
    or their rerun at a moved threshold (``"metrics.transient=2"``)."""
    t = table[(table["experiment"] == experiment) & (table["axis"] == axis)]
    horizon = float(settings.get("T_horizon", math.nan))
    seed = int(settings.get("seed", 0))
    rows = []
    for comp in comparisons(settings):
        fa = t[t["case"] == comp.key("a")].sort_values("level")
        fb = t[t["case"] == comp.key("b")].sort_values("level")
        if axis != "sample" and not (len(fa) and len(fb)):
            continue  # this comparison did not rerun at that threshold
        noisy = bool((fa["noise_power"] > 0).any() or (fb["noise_power"] > 0).any())
        factors = comp.factors or (("noise",) if noisy else NOISE_FREE_FACTORS)
        for rule in comp.rules:
            rows.append(
                cl.compare(
                    rule,
                    fa,
                    fb,
                    comp.a,
                    comp.b,
                    comp.case or ", ".join(factors),
                    horizon if math.isfinite(horizon) else float(fa["t_stop"].max()),
                    ", ".join(factors),
                    seed,
                    intervals,
                )
            )
    return cl.decide(rows, float(settings.get("alpha", cl.ALPHA)))


# ----------------------------------------------------------------------------------------------
# Sensitivity of the verdicts to their thresholds
# ----------------------------------------------------------------------------------------------

#: Thresholds the sensitivity analysis moves, and over which range (the defaults are 1e-2 rad
#: and 2×). Re-deciding at another threshold needs only the stored metrics.
SENSITIVITY = {
    "bound": (2.0e-3, 5.0e-3, 1.0e-2, 2.0e-2, 5.0e-2, 1.0e-1),
    "band": (1.1, 1.5, 2.0, 3.0, 5.0, 10.0),
}


def sensitivity(
    table: pd.DataFrame, settings: dict, experiment: str, base: pd.DataFrame | None = None
) -> pd.DataFrame:
    """How many verdicts change when one threshold moves over :data:`SENSITIVITY` (the others at
    their study values): one row per threshold and value, with the verdict counts."""
    base = evaluate(table, settings, experiment) if base is None else base
    rows = []
    for threshold, values in SENSITIVITY.items():
        for value in values:
            moved = evaluate(table, {**settings, threshold: value}, experiment, intervals=False)
            # the statistics do not depend on the thresholds: the study's intervals, re-decided
            moved[["ci_low", "ci_high"]] = base[["ci_low", "ci_high"]].to_numpy()
            moved = cl.decide(moved.to_dict("records"), float(settings.get("alpha", cl.ALPHA)))
            flips = int((moved["verdict"] != base["verdict"]).sum())
            counts = moved["verdict"].value_counts()
            rows.append(
                {
                    "threshold": threshold,
                    "value": float(value),
                    "study_value": float(
                        settings.get(threshold, 1.0e-2 if threshold == "bound" else 2.0)
                    ),
                    "flipped": flips,
                    "verdicts": len(moved),
                    **{v: int(counts.get(v, 0)) for v in cl.VERDICTS},
                }
            )
    rerun = sorted({a for a in table.loc[table["experiment"] == experiment, "axis"]} - {"sample"})
    base_counts = base["verdict"].value_counts()
    for threshold in dict.fromkeys(a.partition("=")[0] for a in rerun):  # the study's own value
        if threshold not in settings.get("study_values", {}):
            continue  # the torque limit: the study runs the ideal actuator, no value to mark
        rows.append(
            {
                "threshold": threshold,
                "value": float(settings.get("study_values", {}).get(threshold, math.nan)),
                "study_value": float(settings.get("study_values", {}).get(threshold, math.nan)),
                "flipped": 0,
                "verdicts": len(base),
                **{v: int(base_counts.get(v, 0)) for v in cl.VERDICTS},
            }
        )
    for axis in rerun:
        threshold, _, value = axis.partition("=")
        moved = evaluate(table, settings, experiment, axis=axis)
        # the rerun rows replace theirs in the study's table, decided again as one family (Holm
        # over the same tests as the study's own verdicts)
        keys = ["case", "metric", "a", "b"]
        index = {tuple(r[k] for k in keys): r for r in moved.to_dict("records")}
        rows_all = [index.get(tuple(r[k] for k in keys), r) for r in base.to_dict("records")]
        after = cl.decide(rows_all, float(settings.get("alpha", cl.ALPHA)))["verdict"]
        counts = after.value_counts()
        merged = base
        rows.append(
            {
                "threshold": threshold,
                "value": float(value),
                "study_value": float(settings.get("study_values", {}).get(threshold, math.nan)),
                "flipped": int((after.to_numpy() != merged["verdict"].to_numpy()).sum()),
                "verdicts": len(base),
                **{v: int(counts.get(v, 0)) for v in cl.VERDICTS},
            }
        )
    out = pd.DataFrame(rows)
    order = {t: i for i, t in enumerate(dict.fromkeys(out["threshold"]))} if len(out) else {}
    if len(out):
        out = out.sort_values(
            ["threshold", "value"],
            key=lambda c: c.map(order) if c.name == "threshold" else c,
            kind="stable",
        ).reset_index(drop=True)
    return out


# ----------------------------------------------------------------------------------------------
# Markdown and figures
# ----------------------------------------------------------------------------------------------


def _g(v, digits=3):
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "–"
    return f"{v:.{digits}g}"


def _why(r) -> str:
    if r["a_failed"] or r["b_failed"]:
        return " (failed runs)"
    return "" if r["precondition_met"] else " (precondition not met)"


def claims_markdown(frame: pd.DataFrame) -> str:
    """The claims table as Markdown: verdict, effect with its CI, p-values, P(a better)."""
    lines = [
        "| claim | case | metric | a | b | a | b | effect [95 % CI] | p (Holm) | P(a better) "
        "[95 % CI] | n | failed a / b | verdict |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for _, r in frame.iterrows():
        kind = "a/b" if str(r["effect_kind"]).startswith("a / b") else "a−b"
        lines.append(
            f"| {r['claim']} | {r['case']} | {r['metric']} | {r['a']} | {r['b']} | "
            f"{_g(r['a_value'])} | {_g(r['b_value'])} | {kind} = {_g(r['effect'])} "
            f"[{_g(r['ci_low'])}, {_g(r['ci_high'])}] | {_g(r['p_value'], 2)} "
            f"({_g(r['p_adjusted'], 2)}) | {_g(r['p_improve'], 2)} [{_g(r['p_improve_low'], 2)},"
            f" {_g(r['p_improve_high'], 2)}] | {r['n']} | {r['a_failed']} / {r['b_failed']} | "
            f"**{r['verdict']}**{_why(r)} |"
        )
    return "\n".join(lines) + "\n"


def draw_claims(frame: pd.DataFrame, sens: pd.DataFrame, out: Path, name: str) -> list[Path]:
    """``<name>_effects.png`` (each effect with its CI, coloured by verdict) and
    ``<name>_sensitivity.png`` (verdicts flipped against each threshold), PNG + PDF."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    colours = {"holds": "tab:green", "does_not_hold": "tab:red", "undecided": "tab:gray"}
    files = []
    out.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(8, 0.3 * len(frame) + 1.5))
    for i, (_, r) in enumerate(frame.iterrows()):
        ratio = str(r["effect_kind"]).startswith("a / b")
        e, lo, hi = (float(r[c]) for c in ("effect", "ci_low", "ci_high"))
        if ratio:  # log scale: plot log10 of the ratio
            e, lo, hi = (math.log10(x) if x > 0 else math.nan for x in (e, lo, hi))
        if not math.isfinite(e):
            why = "failed runs" if r["a_failed"] or r["b_failed"] else "no effect"
            ax.text(0.0, i, f" {why}", fontsize=6, va="center", color="tab:gray")
            continue
        ax.errorbar(
            e,
            i,
            xerr=[[max(e - lo, 0)], [max(hi - e, 0)]] if math.isfinite(lo) else None,
            fmt="o",
            color=colours[r["verdict"]],
        )
    ax.axvline(0.0, color="k", lw=0.8)
    ax.set_yticks(range(len(frame)))
    ax.set_yticklabels(
        [
            f"{r['claim']}: {r['metric']}, {r['case']} ({r['a']} vs {r['b']})"
            for _, r in frame.iterrows()
        ],
        fontsize=6,
    )
    ax.invert_yaxis()
    ax.set_xlabel("effect (< 0: a better): log10(a / b), or a − b [s] for convergence times")
    ax.set_title(
        f"{name}: effects with 95 % CI (green holds, red does not hold, grey undecided)", fontsize=8
    )
    fig.tight_layout()
    for ext in ("png", "pdf"):
        p = out / f"{name}_effects.{ext}"
        fig.savefig(p, dpi=120)
        files.append(p)
    plt.close(fig)
    panels = sens["threshold"].nunique()
    fig, axes = plt.subplots(1, panels, figsize=(4 * panels, 3))
    labels = {
        "bound": "tracking bound [rad] (RMSE after transient)",
        "band": "matched-tracking band (× the better side)",
        "metrics.convergence_tol": "convergence tolerance [rad]",
        "metrics.transient": "transient [s] (start of the 'after' metrics)",
        "metrics.chattering_cutoff": "chattering_hf cutoff [Hz]",
        TORQUE_LIMIT: f"torque limit (× the arm's rule, {TORQUE_FACTOR:g} × peak τ_ID)",
    }
    for ax, (threshold, g) in zip(
        np.atleast_1d(axes), sens.groupby("threshold", sort=False), strict=True
    ):
        ax.plot(g["value"], g["flipped"], "o-", label="verdicts flipped")
        study = float(g["study_value"].iloc[0])
        if math.isfinite(study):  # the torque limit's study value is no limit (ideal actuator)
            ax.axvline(study, color="k", lw=0.8, ls="--", label="study value")
        ax.set_xscale("log")
        ax.set_xlabel(labels.get(threshold, threshold))
        ax.set_ylabel(f"verdicts flipped (of {int(g['verdicts'].iloc[0])})")
        ax.legend(fontsize=7)
    fig.suptitle(f"{name}: sensitivity of the verdicts to their thresholds", fontsize=9)
    fig.tight_layout()
    for ext in ("png", "pdf"):
        p = out / f"{name}_sensitivity.{ext}"
        fig.savefig(p, dpi=120)
        files.append(p)
    plt.close(fig)
    return files


def outcome_claims(children) -> pd.DataFrame | None:
    """The claims of a bundle of studies: every part's claims rows, Holm-adjusted together."""
    frames = [c.claims for c in children if getattr(c, "claims", None) is not None]
    if not frames:
        return None
    rows = pd.concat(frames, ignore_index=True).to_dict("records")
    out = cl.decide(rows, cl.ALPHA)
    sens = [f.attrs["sensitivity"] for f in frames if "sensitivity" in f.attrs]
    if sens:
        out.attrs["sensitivity"] = pd.concat(sens, ignore_index=True)
    return out
