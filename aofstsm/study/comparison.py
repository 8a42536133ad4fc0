"""The fair comparison study: every controller tuned with the same budget on the same objective.

``conf/experiment/tuned_comparison.yaml`` (``study.kind: tuned_comparison``) names the cases
(controllers × feedback × noise), the search space of each controller's own gains, the trial
budget, the sampler and its seed, the tuning and held-out seeds, and the objective (RMSE after
1 s, a peak-torque limit as a penalty: :mod:`aofstsm.tuning.objective`). :func:`run` then

1. tunes every case with :func:`aofstsm.tuning.search.tune` (one kernel call per batch; noisy cases
   on a robust score over ``tuning_seeds``), writing every trial's row to
   ``trials/<case>/`` (a results dataset);
2. re-evaluates the printed and the tuned gains of every case on ``heldout_seeds`` in one
   kernel call: ``heldout/`` (every run) and ``tuned.parquet`` (mean ± std per case and gains);
3. checks the paper's claims (model §9) under printed and under tuned gains: ``claims.parquet``;
4. tunes each controller a second time on two objectives (RMSE after 1 s vs chattering) and
   writes its Pareto front: ``pareto/<controller>_<feedback>_<noise>.parquet`` and ``.png``;
5. writes ``REPORT.md`` from those Parquet files (:func:`report`), stating budget and wall time.
"""

from __future__ import annotations

import itertools
import json
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from aofstsm import family
from aofstsm.config.tree import RunConfig
from aofstsm.results import store as dataset
from aofstsm.study import claims as cl
from aofstsm.tuning import objective as ob

#: Display names: each controller's and observer's declared ``LABEL`` (aofstsm.family.labels),
#: and the noise settings'.
PRETTY = {
    **family.labels("controller"),
    **family.labels("observer"),
    "none": "no noise",
    "paper": "paper noise",
}


@dataclass(frozen=True)
class Case:
    controller: str
    feedback: str  # observer group: state | output
    noise: str  # noise group: none | paper

    @property
    def name(self) -> str:
        return f"{self.controller}_{PRETTY[self.feedback]}_{self.noise}"

    @property
    def label(self) -> str:
        return f"{PRETTY[self.controller]} ({PRETTY[self.feedback]}, {PRETTY[self.noise]})"


def _spec(value):
    """YAML ``[low, high]`` / ``[low, high, log]`` → the tuple spec of
    :func:`aofstsm.tuning.search.distribution`."""
    return tuple(value) if isinstance(value, (list, tuple)) else value


def space_of(settings: dict, case: Case) -> dict:
    """The search space of a case: ``space.common`` + ``space.<controller>`` (+ ``space.output``
    in output feedback)."""
    sp = settings["space"]
    out = {k: _spec(v) for k, v in (sp.get("common") or {}).items()}
    out.update({k: _spec(v) for k, v in (sp.get(case.controller) or {}).items()})
    if case.feedback == "output":
        out.update({k: _spec(v) for k, v in (sp.get("output") or {}).items()})
    return out


def base_config(name: str, case: Case, overrides=()) -> tuple[RunConfig, dict]:
    """The case's printed-gain config and the preset's objective block (through Hydra)."""
    from omegaconf import OmegaConf

    from aofstsm.app.compose import split_app_config
    from aofstsm.study.definitions import _compose

    cfg = _compose(
        [
            f"experiment={name}",
            f"controller={case.controller}",
            f"observer={case.feedback}",
            f"noise={case.noise}",
            *overrides,
        ]
    )
    config, app = split_app_config(OmegaConf.to_container(cfg, resolve=True))
    return config, app["objective"]


def run(name: str, settings: dict, overrides=(), output_dir="results", log=print):
    """Run the comparison study into ``output_dir``; returns a StudyOutcome."""
    from aofstsm.engine.run import simulate_batch
    from aofstsm.study.compare import write_claims
    from aofstsm.study.outputs import StudyOutcome, write_parquet, write_text
    from aofstsm.tuning.search import apply_params, tune, write_pareto
    from aofstsm.tuning.search import mean_std as _mean_std

    start = time.perf_counter()
    out = Path(output_dir)
    cases = [
        Case(*c)
        for c in itertools.product(settings["controllers"], settings["feedback"], settings["noise"])
    ]
    n_trials, batch = int(settings["n_trials"]), int(settings["batch_size"])
    heldout = [int(s) for s in settings["heldout_seeds"]]
    bases, objectives = {}, {}
    for case in cases:  # compose and validate everything before the first kernel call
        bases[case], objectives[case] = base_config(name, case, overrides)
        for key in space_of(settings, case):
            apply_params(bases[case], {key: 1.0})  # every searched key exists
    # 1. tuning
    tuned_rows, tuned = [], {}
    for case in cases:
        obj = objectives[case]
        if case.noise != "none":
            obj = ob.from_app(
                {
                    **obj.__dict__,
                    "seeds": list(settings["tuning_seeds"]),
                    "aggregate": settings.get("aggregate", "mean"),
                    "k": float(settings.get("k", 1.0)),
                }
            )
        t0 = time.perf_counter()
        stale = _parts(out / "trials" / case.name)
        study, trials = tune(
            bases[case],
            space_of(settings, case),
            obj,
            n_trials,
            batch_size=batch,
            sampler=settings.get("sampler", "tpe"),
            seed=int(settings["seed"]),
            root=out / "trials" / case.name,
        )
        wall = time.perf_counter() - t0
        _remove(stale)  # a rerun replaces the case's trials (once the new ones are written)
        best = study.best_trial
        tuned[case] = apply_params(bases[case], best.params)
        feasible = int(
            np.sum([t.value is not None and t.value < obj.penalty for t in study.trials])
        )
        log(
            f"{name}: {case.label}: {n_trials} trials in {wall:.1f} s, best {best.value:.4g} "
            f"({feasible} feasible)"
        )
        tuned_rows.append(
            {
                "case": case.name,
                "label": case.label,
                **case.__dict__,
                "best_trial": best.number,
                "best_value": best.value,
                "feasible_trials": feasible,
                "trials": n_trials,
                "runs": trials.attrs["timing"]["runs"],
                "wall_s": wall,
                "sampler_s": trials.attrs["timing"]["sampler_s"],
                "kernel_s": trials.attrs["timing"]["kernel_s"],
                "params": json.dumps(best.params),
            }
        )
    tuning_wall = time.perf_counter() - start
    # 2. held-out evaluation of printed and tuned gains, one kernel call
    runs = []
    for case in cases:
        for gains, c in (("printed", bases[case]), ("tuned", tuned[case])):
            for i, sample in enumerate(heldout_samples(settings, case, c)):
                runs.append((case, gains, i, c.replace(**sample)))
    claim1 = tuned.get(Case("aofstsm", "state", "none"))
    beta_runs = []
    if claim1 is not None:
        sf = Case("aofstsm", "state", "none")
        for gains, c in (("printed", bases[sf]), ("tuned", claim1)):
            for beta in (0.1, 0.5, 0.99):
                for i, sample in enumerate(heldout_samples(settings, sf, c)):
                    beta_runs.append(
                        (gains, beta, i, c.replace(**sample, **{"controller.beta": beta}))
                    )
    t0 = time.perf_counter()
    results = simulate_batch([c for *_, c in runs] + [c for *_, c in beta_runs])
    heldout_wall = time.perf_counter() - t0
    stale = _parts(out / "heldout")
    writer = dataset.DatasetWriter(out / "heldout", {"aofstsm.study": json.dumps(name)})
    records, now = [], time.time()
    for job, ((case, gains, i, c), r) in enumerate(zip(runs, results, strict=False)):
        rec = dataset.Record(
            job, dataset.run_id(c), [case.name, gains, f"sample={i}"], c, r, None, now
        )
        writer.add(rec)
        records.append(rec)
    writer.close()
    _remove(stale)
    frame = dataset.summary_table(records).to_pandas()
    frame["case"] = [case.name for case, *_ in runs]
    frame["gains"] = [g for _, g, *_ in runs]
    frame["sample"] = [i for *_, i, _ in runs]
    table = _mean_std(frame, ["case", "gains"])
    info = {c.name: c for c in cases}
    table.insert(1, "label", [info[c].label for c in table["case"]])
    for col in ("controller", "feedback", "noise"):
        table.insert(2, col, [getattr(info[c], col) for c in table["case"]])
    table["status"] = np.where(table["diverged"] == 0, "ok", "diverged")
    by_case = {r["case"]: r for r in tuned_rows}
    table["params"] = [
        by_case[c]["params"] if g == "tuned" else ""
        for c, g in zip(table["case"], table["gains"], strict=True)
    ]
    table["gains_config"] = [
        json.dumps(
            {
                k: _plain(v)
                for k, v in _gains(bases[info[c]] if g == "printed" else tuned[info[c]]).items()
            }
        )
        for c, g in zip(table["case"], table["gains"], strict=True)
    ]
    beta_table = pd.DataFrame(
        [
            {"gains": g, "beta": b, "sample": i, "status": r.status, **r.summary()}
            for (g, b, i, _), r in zip(beta_runs, results[len(runs) :], strict=True)
        ]
    )
    # 3. claims (model §9) over the held-out paired samples
    claims = claim_rows(frame, beta_table, float(bases[cases[0]].T))
    # 4. Pareto fronts
    pareto_rows = []
    t0 = time.perf_counter()
    p_set = settings.get("pareto") or {}
    for controller in settings["controllers"]:
        for feedback, noise in p_set.get("cases", []):
            case = Case(controller, feedback, noise)
            base = bases.get(case) or base_config(name, case, overrides)[0]
            obj = ob.from_app(
                {
                    **objectives.get(case, ob.ObjectiveConfig()).__dict__,
                    "metric": ["rmse_after", "chattering"],
                    "direction": ["minimize", "minimize"],
                    "seeds": None,
                }
            )
            study, trials = tune(
                base,
                space_of(settings, case),
                obj,
                int(p_set["n_trials"]),
                batch_size=batch,
                sampler=p_set.get("sampler", "tpe"),
                seed=int(settings["seed"]),
            )
            paths, front = write_pareto(
                trials,
                obj.metrics,
                obj.directions,
                out / "pareto",
                name=case.name,
                penalty=obj.penalty,
                label=f"{case.label}: Pareto front",
            )
            pareto_rows.append(
                {
                    "case": case.name,
                    "label": case.label,
                    "front": len(front),
                    "trials": int(p_set["n_trials"]),
                    "min_rmse_after": float(front["rmse_after"].min()) if len(front) else math.nan,
                    "min_chattering": float(front["chattering"].min()) if len(front) else math.nan,
                }
            )
    pareto_wall = time.perf_counter() - t0
    wall = time.perf_counter() - start
    meta = {
        "study": name,
        "overrides": list(overrides),
        "n_trials": n_trials,
        "batch_size": batch,
        "sampler": settings.get("sampler", "tpe"),
        "seed": settings["seed"],
        "tuning_seeds": settings["tuning_seeds"],
        "heldout_seeds": heldout,
        "aggregate": settings.get("aggregate", "mean"),
        "k": settings.get("k", 1.0),
        "objective": objectives[cases[0]].__dict__,
        "wall_s": wall,
        "tuning_s": tuning_wall,
        "heldout_s": heldout_wall,
        "pareto_s": pareto_wall,
        "cases": len(cases),
        "pareto": p_set,
        "controllers": list(settings["controllers"]),
        "feedback": list(settings["feedback"]),
        "noise": list(settings["noise"]),
        "command_line": " ".join(["python experiments/tuned_comparison.py", *overrides]),
    }
    files = [
        write_parquet(pd.DataFrame(tuned_rows), out / "tuning.parquet", meta),
        write_parquet(table, out / "tuned.parquet", meta),
        write_parquet(beta_table, out / "claim1_beta.parquet", meta),
        *write_claims(claims, out, meta),
        write_parquet(pd.DataFrame(pareto_rows), out / "pareto.parquet", meta),
    ]
    files.append(write_text(report(out), out / "REPORT.md"))
    log(
        f"{name}: {len(cases)} cases x {n_trials} trials, held-out {len(heldout)} seeds; "
        f"{wall:.1f} s -> {out}"
    )
    return StudyOutcome(name, table, files)


def _parts(root: Path) -> list[Path]:
    return [
        p for kind in (dataset.SUMMARY, dataset.TIMESERIES) for p in dataset.part_files(root, kind)
    ]


def _remove(paths) -> None:
    for p in paths:
        p.unlink(missing_ok=True)


def _plain(v):
    return list(v) if isinstance(v, tuple) else v


_GAIN_KEYS = ("N", "k1", "k2", "k1_bar", "k2_bar", "beta", "nu", "gamma1", "rho")


def _gains(c: RunConfig) -> dict:
    g = {k: getattr(c.controller, k) for k in _GAIN_KEYS}
    if c.observer.feedback == "output":
        g["L"] = c.observer.L
    return g


# ----------------------------------------------------------------------------------------------
# Claims (model §9) on the held-out paired samples
# ----------------------------------------------------------------------------------------------


def heldout_samples(settings: dict, case: Case, config: RunConfig) -> list[dict]:
    """The held-out samples of a case, the same for every case of its noise group: the held-out
    noise seeds with noise; without noise (where seeds change nothing) as many draws of the
    initial condition, sines trajectory and plant perturbation (:mod:`aofstsm.study.compare`)."""
    from aofstsm.study.compare import NOISE_FREE_FACTORS, draw_samples

    seeds = [int(s) for s in settings["heldout_seeds"]]
    if case.noise != "none":
        return [{"seed": s} for s in seeds]
    return draw_samples(config, NOISE_FREE_FACTORS, len(seeds), int(settings["seed"]))


#: The rules of each claim the comparison checks (the same as conf/experiment/claims.yaml).
CLEAN_RULES = (
    cl.Rule("2", "convergence_time_j1", effect="difference", censored=True),
    cl.Rule("2", "convergence_time_j2", effect="difference", censored=True),
    cl.Rule("2", "chattering", precondition="matched"),
    cl.Rule("C", "rmse_after", precondition="tracks"),
)
NOISY_RULES = (
    cl.Rule("3", "chattering", precondition="matched"),
    cl.Rule("C", "rmse_after", precondition="tracks"),
)
BETA_RULE = cl.Rule("1", "rmse_after", precondition="tracks")


def claim_rows(frame: pd.DataFrame, beta_table: pd.DataFrame, horizon: float) -> pd.DataFrame:
    """The claims table (:data:`aofstsm.study.claims.COLUMNS`, then the detail columns) under
    printed and under tuned gains: AOFSTSM against FONFTSM per feedback and noise, and claim 1's
    β = 0.99 against 0.1 and 0.5, each over the held-out paired samples."""
    rows = []
    factors = {"none": "initial_condition, trajectory, plant", "paper": "noise"}
    for gains in ("printed", "tuned"):
        b = beta_table[beta_table["gains"] == gains] if len(beta_table) else beta_table
        if len(b):
            a_side = b[b["beta"] == 0.99].sort_values("sample")
            for other in (0.1, 0.5):
                rows.append(
                    cl.compare(
                        BETA_RULE,
                        a_side,
                        b[b["beta"] == other].sort_values("sample"),
                        "AOFSTSM, β = 0.99",
                        f"AOFSTSM, β = {other}",
                        f"{gains} gains, SF, no noise",
                        horizon,
                        factors["none"],
                    )
                )
        t = frame[frame["gains"] == gains]
        for feedback in ("state", "output"):
            for noise in ("none", "paper"):
                pa = Case("aofstsm", feedback, noise)
                pf = Case("fonftsm", feedback, noise)
                fa = t[t["case"] == pa.name].sort_values("sample")
                fb = t[t["case"] == pf.name].sort_values("sample")
                if not (len(fa) and len(fb)):
                    continue
                for rule in CLEAN_RULES if noise == "none" else NOISY_RULES:
                    rows.append(
                        cl.compare(
                            rule,
                            fa,
                            fb,
                            f"AOFSTSM ({PRETTY[feedback]})",
                            f"FONFTSM ({PRETTY[feedback]})",
                            f"{gains} gains, {PRETTY[feedback]}, {PRETTY[noise]}",
                            horizon,
                            factors.get(noise, "noise"),
                        )
                    )
    return cl.decide(rows)


# ----------------------------------------------------------------------------------------------
# Report (every number from the Parquet files)
# ----------------------------------------------------------------------------------------------


def _pm(row, col, digits=3):
    m, s = row.get(col, math.nan), row.get(f"{col}_std", math.nan)
    if not (isinstance(m, float) and math.isfinite(m)):
        return "–"
    return f"{m:.{digits}g} ± {s:.2g}"


def _dominated_share(a: np.ndarray, b: np.ndarray) -> float:
    """Share of the points of front ``b`` that some point of front ``a`` dominates (minimise)."""
    if not len(b):
        return math.nan
    if not len(a):
        return 0.0
    hit = [np.any(np.all(a <= p, axis=1) & np.any(a < p, axis=1)) for p in b]
    return float(np.mean(hit))


def front_lines(out: Path, pareto: pd.DataFrame) -> list[str]:
    """What the fronts say about claims 2–3 beyond one tuned point: per setting, how much of
    FONFTSM's front AOFSTSM's front dominates, and the reverse."""
    lines = []
    for setting in sorted({c.split("_", 1)[1] for c in pareto["case"]}):
        fronts = {}
        for controller in ("aofstsm", "fonftsm"):
            path = out / "pareto" / f"{controller}_{setting}.parquet"
            if path.exists():
                f = pd.read_parquet(path)
                fronts[controller] = f.loc[f["pareto"], ["rmse_after", "chattering"]].to_numpy()
        if len(fronts) == 2:
            a, f = fronts["aofstsm"], fronts["fonftsm"]
            lines.append(
                f"- {setting.replace('_', ', ')}: AOFSTSM's front dominates "
                f"{100 * _dominated_share(a, f):.0f} % of FONFTSM's front points "
                f"({len(f)}); FONFTSM's dominates {100 * _dominated_share(f, a):.0f} % of "
                f"AOFSTSM's ({len(a)}). A claim of less chattering at equal tracking holds "
                "along the trade-off where the first share is high and the second low."
            )
    return lines


def report(out, command: str | None = None) -> str:
    """``REPORT.md`` of a finished comparison from its Parquet files (``python
    experiments/tuned_comparison.py --report-only`` rewrites it without rerunning)."""
    import pyarrow.parquet as pq

    out = Path(out)
    table = pd.read_parquet(out / "tuned.parquet")
    tuning = pd.read_parquet(out / "tuning.parquet")
    claims = pd.read_parquet(out / "claims.parquet")
    if (out / "claims_detail.parquet").exists():
        detail = pd.read_parquet(out / "claims_detail.parquet")
        claims = pd.concat(
            [claims, detail.drop(columns=list(claims.columns), errors="ignore")], axis=1
        )
    pareto = pd.read_parquet(out / "pareto.parquet")
    meta = {
        k.decode(): v.decode()
        for k, v in (pq.read_schema(out / "tuned.parquet").metadata or {}).items()
    }
    m = {
        k[len("aofstsm.") :]: json.loads(v)
        for k, v in meta.items()
        if k.startswith("aofstsm.")
        and k[len("aofstsm.") :]
        in (
            "n_trials",
            "batch_size",
            "sampler",
            "seed",
            "tuning_seeds",
            "heldout_seeds",
            "aggregate",
            "k",
            "objective",
            "wall_s",
            "tuning_s",
            "heldout_s",
            "pareto_s",
            "cases",
            "pareto",
            "controllers",
            "feedback",
            "noise",
        )
    }
    for key in ("controller", "feedback", "noise"):  # older runs kept only the table
        m.setdefault(key + ("s" if key == "controller" else ""), list(dict.fromkeys(table[key])))
    versions = json.loads(meta.get("aofstsm.versions", "{}"))
    if command is None and "aofstsm.command_line" in meta:
        command = json.loads(meta["aofstsm.command_line"])
    elif command is None:  # the process's own command line (provenance)
        command = "python experiments/" + meta.get("aofstsm.command", "tuned_comparison.py")
    obj = m["objective"]
    lines = [
        "# Tuned comparison: every controller tuned with the same budget",
        "",
        f"Generated by `{command}` (all numbers below are read from the Parquet files it wrote "
        f"in this folder; rerun it to regenerate this page). aofstsm {versions.get('aofstsm', '?')}"
        f", numba {versions.get('numba', '?')}.",
        "",
        f"- **Budget:** {m['n_trials']} trials per case ({m['cases']} cases: "
        f"{' / '.join(PRETTY[c] for c in m['controllers'])} × "
        f"{' / '.join(PRETTY[c] for c in m['feedback'])} × "
        f"{' / '.join(PRETTY[c] for c in m['noise'])}), {m['sampler'].upper()} sampler, seed "
        f"{m['seed']}, {m['batch_size']} trials per kernel call. Wall time "
        f"{m['wall_s']:.0f} s in all: tuning {m['tuning_s']:.0f} s, held-out evaluation "
        f"{m['heldout_s']:.1f} s, Pareto studies {m['pareto_s']:.0f} s.",
        f"- **Objective:** `{obj['metric']}` (RMSE after 1 s, overall), minimised; peak torque "
        f"above {obj['torque_limit']} N·m scores a penalty (p = {obj['penalty']:.0e}: over the "
        "limit (p, 2p], diverged (2p, 3p], refused 3p; `aofstsm/tuning/objective.py`). Noisy cases "
        f"score {m['aggregate']} (k = {m['k']}) over tuning seeds {m['tuning_seeds']}.",
        f"- **Held out:** printed and tuned gains re-run on {len(m['heldout_seeds'])} paired "
        f"samples per case: noisy cases on seeds {m['heldout_seeds'][0]}…"
        f"{m['heldout_seeds'][-1]}; noise-free cases (where a seed changes nothing) on as many "
        "draws of the initial condition, sines trajectory and plant perturbation (model §9). "
        "Metrics are mean ± std over the runs that did not diverge; `diverged` counts the others.",
        "- T = 10 s, dt = 1 ms, RK4, `memory=soe` (model §5; the fastest memory, within 4e-11 of "
        "the direct GL sum at its default settings), the paper's plant.",
        "",
        "## Verdicts on the paper's claims (model §9): printed vs tuned gains",
        "",
        "From `claims.parquet` (the rules of model §9 over the held-out paired samples; "
        + ", ".join(f"{int((claims['verdict'] == v).sum())} {v}" for v in cl.VERDICTS)
        + "):",
        "",
    ]
    if "effect_kind" in claims:
        from aofstsm.study.compare import claims_markdown

        lines.append(claims_markdown(claims))
    lines += [
        "",
        "Claims 2–3 under tuned gains are verdicts on the RMSE-optimal gains of each controller:"
        " the objective does not weigh chattering (only the torque limit bounds the torque), "
        "so a chattering term or limit in the objective would change them; the Pareto fronts "
        "at the end show the whole trade-off, and for which settings one controller's front "
        "dominates the other's.",
    ]
    lines += ["", "## Tuned gains and held-out metrics (mean ± std)", ""]
    cols = [
        "rmse_after",
        "rmse_after_j1",
        "rmse_after_j2",
        "max_abs_e_after",
        "convergence_time",
        "chattering",
        "control_effort",
        "peak_torque",
    ]
    lines.append("| case | gains | diverged | " + " | ".join(cols) + " |")
    lines.append("|---|---|---|" + "---|" * len(cols))
    for _, r in table.iterrows():
        lines.append(
            f"| {r['label']} | {r['gains']} | {r['diverged']}/{r['runs']} | "
            + " | ".join(_pm(r, c) for c in cols)
            + " |"
        )
    lines += [
        "",
        "Gains of each row (`tuned.parquet`, column `gains_config`; N, L per joint):",
        "",
        "| case | gains | N | k1 | k2 | k̄1 | k̄2 | β | ν | γ1 | ρ | L |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]

    def g(v):
        if isinstance(v, list):
            return "(" + ", ".join(f"{x:.3g}" for x in v) + ")"
        return "–" if v is None else (f"{v:.3g}" if isinstance(v, float) else str(v))

    for _, r in table.iterrows():
        gc = json.loads(r["gains_config"])
        fon = r["controller"] == "fonftsm"
        lines.append(
            f"| {r['label']} | {r['gains']} | {g(gc['N'])} | {g(gc['k1'])} | {g(gc['k2'])} | "
            f"{g(gc['k1_bar'])} | {g(gc['k2_bar'])} | {g(gc['beta'])} | {g(gc['nu'])} | "
            f"{g(gc['gamma1']) if fon else '–'} | {g(gc['rho']) if fon else '–'} | "
            f"{g(gc.get('L'))} |"
        )
    lines += [
        "",
        "## Tuning runs",
        "",
        "| case | best score | feasible trials | runs | wall [s] | sampler [s] |",
        "|---|---|---|---|---|---|",
    ]
    for _, r in tuning.iterrows():
        lines.append(
            f"| {r['label']} | {r['best_value']:.4g} | {r['feasible_trials']}/"
            f"{r['trials']} | {r['runs']} | {r['wall_s']:.1f} | {r['sampler_s']:.1f} |"
        )
    fon_of = tuning[(tuning["controller"] == "fonftsm") & (tuning["feedback"] == "output")]
    held = table[table["gains"] == "tuned"].set_index("case")
    if len(fon_of):
        lines += [
            "",
            "**FONFTSM in output feedback.** "
            + "; ".join(
                f"{r['label']}: {r['feasible_trials']} of {r['trials']} trials feasible (finite, "
                f"within the torque limit), best score {r['best_value']:.4g}; its tuned gains "
                f"diverge on {held.loc[r['case'], 'diverged']} of {held.loc[r['case'], 'runs']} "
                "held-out seeds"
                for _, r in fon_of.iterrows()
            )
            + ". A best score ≥ p means no trial in the search space was stable within the "
            "torque limit (evidence: `trials/<case>/`, every trial's status and t_stop).",
        ]
    if len(pareto):
        lines += [
            "",
            "## Pareto fronts: RMSE after 1 s vs chattering",
            "",
            "| case | trials | front size | min RMSE after 1 s | min chattering |",
            "|---|---|---|---|---|",
        ]
        for _, r in pareto.iterrows():
            lines.append(
                f"| {r['label']} | {r['trials']} | {r['front']} | "
                f"{r['min_rmse_after']:.3g} | {r['min_chattering']:.3g} |"
            )
        lines += ["", *front_lines(out, pareto), ""]
        lines += [f"![{r['case']}](pareto/{r['case']}.png)" for _, r in pareto.iterrows()]
    lines.append("")
    return "\n".join(lines)
