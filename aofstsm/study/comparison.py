"""The fair comparison study: every controller tuned with the same budget on the same objective.

``conf/experiment/tuned_comparison.yaml`` (``study.kind: tuned_comparison``) names the cases
(controllers × feedback × noise; the baselines without noise), each controller's search space
(every parameter it reads), the trial budget, the sampler and its seeds, the tuning seeds, the
held-out splits, the torque saturation rule and the objective (RMSE after 1 s:
:mod:`aofstsm.tuning.objective`). :func:`run` then

1. sets the in-loop saturation ``actuator.tau_max`` of every run from the arm
   (:func:`aofstsm.tuning.convergence.torque_limits`: ``factor`` × the peak inverse-dynamics
   torque of the paper's trajectory, per joint);
2. tunes every case once per sampler seed (:class:`aofstsm.tuning.search.TuningSession`, every
   seed's batch in one kernel call; noisy cases on a robust score over ``tuning_seeds``), adding
   batches until the plateau rule holds or the cap (:func:`trial_budget`), writing every trial's row
   to ``trials/<case>/sampler_seed=<s>/`` (a results dataset) and the best-so-far curves to
   ``convergence.parquet`` and ``figures/convergence_<case>.png``; the tuned gains are the best
   trial over all seeds;
3. re-evaluates the printed and the tuned gains of every case on each held-out split (noise seeds,
   initial conditions, trajectories, plant perturbations; model §9) and the tuned gains on the
   tuning condition, in one kernel call: ``heldout/`` (every run), ``tuned.parquet`` (mean ± std
   per case and gains), ``heldout_splits.parquet`` (per split) and ``generalisation.parquet`` (the
   gap, held-out over tuned set, with its bootstrap CI);
4. checks the paper's claims (model §9) under printed and under tuned gains: ``claims.parquet``;
5. tunes each controller on two objectives (RMSE after 1 s, ``chattering_hf``) once per sampler
   seed, in each setting of ``study.pareto.cases``:
   hypervolume per seed with its CI, pooled fronts, pairwise dominance (``pareto.parquet``,
   ``pareto_dominance.parquet``, ``pareto/<case>.parquet``, ``pareto/<setting>.png``);
6. writes ``REPORT.md`` from those Parquet files (:func:`report`), stating budget and wall time.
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
from aofstsm.config.tree import ConfigError, RunConfig, chattering_cutoff_of
from aofstsm.results import store as dataset
from aofstsm.study import claims as cl
from aofstsm.tuning import convergence as cv
from aofstsm.tuning import objective as ob

#: Display names: each controller's and observer's declared ``LABEL`` (aofstsm.family.labels),
#: and the noise settings'.
PRETTY = {
    **family.labels("controller"),
    **family.labels("observer"),
    "none": "no noise",
    "paper": "paper noise",
}
#: Units of the objective axes (docs/model.md §8). The Pareto fronts' chattering axis is
#: ``chattering_hf``: the RMS of the applied torque through a 2nd-order Butterworth high-pass at
#: ``metrics.chattering_cutoff`` (50 Hz), not the torque's total variation.
UNITS = {"rmse_after": "rad", "chattering_hf": "N·m"}
AXIS = {
    "rmse_after": "RMSE after the transient [rad]",
    "chattering_hf": "chattering: RMS torque above the cutoff [N·m]",
}
#: The Pareto studies' two objectives, both minimised.
PARETO_METRICS = ("rmse_after", "chattering_hf")
#: Display names of the tuning samplers (aofstsm.tuning.search.make_sampler).
SAMPLERS = {"tpe": "TPE", "tpe_multivariate": "multivariate TPE", "cmaes": "CMA-ES"}
#: The held-out splits, each varying one factor (aofstsm.study.compare.FACTORS).
SPLITS = ("noise", "initial_condition", "trajectory", "plant")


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
    """The search space of a case: ``space.common`` (if any) + ``space.<controller>``
    (+ ``space.output`` in output feedback)."""
    sp = settings["space"]
    out = {k: _spec(v) for k, v in (sp.get("common") or {}).items()}
    out.update({k: _spec(v) for k, v in (sp.get(case.controller) or {}).items()})
    if case.feedback == "output":
        out.update({k: _spec(v) for k, v in (sp.get("output") or {}).items()})
    return out


def cases_of(settings: dict) -> list[Case]:
    """controllers × feedback × noise; noisy cases only for ``noisy_controllers`` (default:
    every controller)."""
    noisy = settings.get("noisy_controllers")
    noisy = settings["controllers"] if noisy is None else noisy
    return [
        Case(*c)
        for c in itertools.product(settings["controllers"], settings["feedback"], settings["noise"])
        if c[2] == "none" or c[0] in noisy
    ]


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


def saturation(settings: dict, config: RunConfig) -> tuple[float, ...] | None:
    """The per-joint ``actuator.tau_max`` of ``study.torque_limit`` (None: the composed
    actuator as it is): ``factor`` × the peak inverse-dynamics torque along ``config``'s
    trajectory on its plant (:func:`aofstsm.tuning.convergence.torque_limits`)."""
    rule = settings.get("torque_limit")
    if rule is None:
        return None
    factor = rule.get("factor") if isinstance(rule, dict) else None
    if not (isinstance(factor, (int, float)) and not isinstance(factor, bool) and factor > 0):
        raise ConfigError(
            "study.torque_limit.factor", factor, "a number > 0 (or torque_limit null)"
        )
    return cv.torque_limits(config, float(factor))


def chattering_bound(settings: dict, tau_max) -> float | None:
    """The single-objective tuning's bound on ``chattering_hf`` [N·m]
    (``objective.chattering_limit``, :mod:`aofstsm.tuning.objective`) from
    ``study.chattering_limit``: ``fraction`` × the largest joint's saturation ``tau_max``
    (None: no bound)."""
    rule = settings.get("chattering_limit")
    if rule is None:
        return None
    fraction = rule.get("fraction") if isinstance(rule, dict) else None
    if not (
        isinstance(fraction, (int, float))
        and not isinstance(fraction, bool)
        and math.isfinite(fraction)
        and fraction > 0
    ):
        raise ConfigError(
            "study.chattering_limit.fraction", fraction, "a number > 0 (or chattering_limit null)"
        )
    if tau_max is None:
        raise ConfigError(
            "study.chattering_limit", rule, "null without study.torque_limit (its reference)"
        )
    return float(fraction) * max(float(t) for t in tau_max)


def _sampler_seeds(settings: dict) -> list[int]:
    seeds = settings.get("sampler_seeds")
    seeds = [settings["seed"]] if seeds is None else seeds
    if not seeds or len(set(seeds)) != len(seeds):
        raise ConfigError("study.sampler_seeds", seeds, "a non-empty list of distinct ints")
    return [int(s) for s in seeds]


def _noisy_objective(settings: dict, obj, case: Case):
    if case.noise == "none":
        return obj
    return ob.from_app(
        {
            **obj.__dict__,
            "seeds": list(settings["tuning_seeds"]),
            "aggregate": settings.get("aggregate", "mean"),
            "k": float(settings.get("k", 1.0)),
        }
    )


def trial_budget(settings: dict) -> tuple[int, int, int]:
    """``(start, step, cap)`` of the adaptive budget
    (:func:`aofstsm.tuning.convergence.until_plateau`): ``study.n_trials`` per sampler seed
    first, then ``study.batch_size`` more at a time until the plateau rule holds or
    ``study.max_trials`` (null: ``n_trials``, a fixed budget)."""
    start, step = settings["n_trials"], settings["batch_size"]
    cap = settings.get("max_trials")
    cap = start if cap is None else cap
    for key, v in (("n_trials", start), ("batch_size", step), ("max_trials", cap)):
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            raise ConfigError(f"study.{key}", v, "an int >= 1")
    if cap < start:
        raise ConfigError("study.max_trials", cap, f"null or at least study.n_trials ({start})")
    return start, step, cap


def tune_case(settings, case, base, obj, out: Path, log=print):
    """Tune one case once per sampler seed, every seed's batch in one kernel call, with the
    adaptive budget (:func:`trial_budget`); returns (tuned config, tuning row, curve rows)."""
    import optuna

    from aofstsm.tuning.search import (
        TuningSession,
        apply_params,
        distribution,
        run_sessions,
        start_point,
    )

    start, batch, cap = trial_budget(settings)
    space = space_of(settings, case)
    dists = {k: distribution(v) for k, v in space.items()}
    first = start_point(base, space)  # every seed's trial 0: the printed gains
    root = out / "trials" / case.name
    seeds = _sampler_seeds(settings)
    stale = _parts(root) + [p for s in seeds for p in _parts(root / f"sampler_seed={s}")]
    t0 = time.perf_counter()
    base = base.replace(**{"output.timeseries": False})
    verbosity = optuna.logging.get_verbosity()
    optuna.logging.set_verbosity(optuna.logging.WARNING)  # no line per study or trial
    sessions = [
        TuningSession(
            base,
            dists,
            obj,
            settings.get("sampler", "tpe"),
            s,
            batch,
            root=root / f"sampler_seed={s}",
            enqueue=[first],
        )
        for s in seeds
    ]

    def advance(n):
        while n > 0:
            run_sessions(sessions, min(batch, n))
            n -= min(batch, n)
        return [[t.value for t in sorted(x.study.trials, key=lambda t: t.number)] for x in sessions]

    try:
        budget = cv.until_plateau(advance, start=start, step=batch, cap=cap)
    finally:
        optuna.logging.set_verbosity(verbosity)
        for x in sessions:
            x.close()
    n_trials = budget["trials"]
    curves, bests, rows = [], [], []
    timing = {"runs": 0, "sampler_s": 0.0, "kernel_s": 0.0}
    best = None
    for s, x, values in zip(seeds, sessions, budget["values"], strict=True):
        for k, v in x.frame().attrs["timing"].items():
            if k in timing:
                timing[k] += v
        curve = cv.best_so_far(values)
        curves.append(curve)
        bests.append(x.study.best_value)
        rows += [
            {"case": case.name, "sampler_seed": s, "trial": i, "value": v, "best": float(b)}
            for i, (v, b) in enumerate(zip(values, curve, strict=True))
        ]
        if best is None or x.study.best_value < best[0]:
            best = (x.study.best_value, x.study.best_trial, s)
    wall = time.perf_counter() - t0
    _remove(stale)  # a rerun replaces the case's trials (once the new ones are written)
    flat, improvement = budget["plateau"], budget["improvement"]
    value, trial, seed = best
    feasible = [float(np.sum(np.asarray(c) < obj.penalty)) for c in curves]
    log(
        f"tuned_comparison: {case.label}: {len(curves)} seeds x {n_trials} trials "
        f"(start {start}, cap {cap}) in {wall:.1f} s, best {value:.4g} (seed {seed}); plateau "
        f"{'yes' if flat else 'no'} ({100 * improvement:.2g} % over the last "
        f"{100 * cv.PLATEAU_TAIL:g} %)"
    )
    row = {
        "case": case.name,
        "label": case.label,
        **case.__dict__,
        "best_trial": trial.number,
        "best_sampler_seed": seed,
        "best_value": value,
        "seed_best_median": float(np.median(bests)),
        "seed_best_min": float(np.min(bests)),
        "seed_best_max": float(np.max(bests)),
        "plateau": flat,
        "plateau_improvement": improvement,
        "capped": bool(budget["capped"]),
        "dimensions": len(space),
        "sampler_seeds": len(curves),
        "trials": n_trials,
        "trials_start": start,
        "trials_cap": cap,
        "trials_per_dimension": n_trials * len(curves) / len(space),
        "feasible_first_trial": int(
            np.min([np.argmax(np.asarray(c) < obj.penalty) for c in curves])
        )
        if min(feasible)
        else -1,
        "runs": timing["runs"],
        "wall_s": wall,
        "sampler_s": timing["sampler_s"],
        "kernel_s": timing["kernel_s"],
        "params": json.dumps(trial.params),
        "start_point": json.dumps(first),
        "at_bound": json.dumps(at_bound(trial.params, space)),
    }
    return apply_params(base, trial.params), row, rows


def at_bound(params: dict, space: dict, within: float = 0.02) -> list[str]:
    """The searched keys whose value lies within ``within`` of either end of its range (in
    log coordinates for a log range): where the optimum may lie outside the search space."""
    out = []
    for key, spec in space.items():
        if not (isinstance(spec, tuple) and len(spec) >= 2 and key in params):
            continue
        low, high = float(spec[0]), float(spec[1])
        v = float(params[key])
        if len(spec) == 3 and spec[2] == "log":
            low, high, v = math.log(low), math.log(high), math.log(v)
        x = (v - low) / (high - low)
        if x < within or x > 1.0 - within:
            out.append(key)
    return out


def split_samples(settings: dict, case: Case, config: RunConfig, split: str) -> list[dict]:
    """The held-out samples of one split, the same for every case of its noise group: the
    held-out noise seeds (noisy cases only: without noise a seed changes nothing, so the split
    is empty), or as many draws of that one factor (:func:`aofstsm.study.compare.draw_samples`)."""
    from aofstsm.study.compare import draw_samples

    seeds = [int(s) for s in settings["heldout_seeds"]]
    if split == "noise":
        return [{"seed": s} for s in seeds] if case.noise != "none" else []
    return draw_samples(config, (split,), len(seeds), int(settings["seed"]))


def heldout_samples(settings: dict, case: Case, config: RunConfig) -> list[tuple[str, dict]]:
    """Every held-out sample of a case as (``split:index``, changes), split by split."""
    splits = settings.get("heldout_splits") or list(SPLITS)
    bad = [s for s in splits if s not in SPLITS]
    if bad:
        raise ConfigError("study.heldout_splits", splits, f"each one of {list(SPLITS)}")
    return [
        (f"{split}:{i:04d}", sample)
        for split in splits
        for i, sample in enumerate(split_samples(settings, case, config, split))
    ]


def run(name: str, settings: dict, overrides=(), output_dir="results", log=print):
    """Run the comparison study into ``output_dir``; returns a StudyOutcome."""
    from aofstsm.engine.run import simulate_batch
    from aofstsm.study.compare import write_claims
    from aofstsm.study.outputs import StudyOutcome, write_parquet, write_text
    from aofstsm.tuning.search import apply_params
    from aofstsm.tuning.search import mean_std as _mean_std

    start = time.perf_counter()
    out = Path(output_dir)
    cases = cases_of(settings)
    n_trials, batch, max_trials = trial_budget(settings)
    sampler_seeds = _sampler_seeds(settings)
    heldout = [int(s) for s in settings["heldout_seeds"]]
    bases, objectives = {}, {}
    tau_max = None
    for case in cases:  # compose and validate everything before the first kernel call
        bases[case], objectives[case] = base_config(name, case, overrides)
        if tau_max is None:
            tau_max = saturation(settings, bases[case])
        if tau_max is not None:
            bases[case] = bases[case].replace(
                **{"actuator.kind": "limited", "actuator.tau_max": tau_max}
            )
        limit = chattering_bound(settings, tau_max)
        if limit is not None:
            objectives[case] = ob.from_app({**objectives[case].__dict__, "chattering_limit": limit})
        for key in space_of(settings, case):
            apply_params(bases[case], {key: 1.0})  # every searched key exists
        heldout_samples(settings, case, bases[case])
    # 1. tuning, once per sampler seed
    tuned_rows, tuned, curve_rows = [], {}, []
    for case in cases:
        obj = _noisy_objective(settings, objectives[case], case)
        tuned[case], row, rows = tune_case(settings, case, bases[case], obj, out, log)
        tuned_rows.append(row)
        curve_rows += rows
    tuning_wall = time.perf_counter() - start
    curves = pd.DataFrame(curve_rows)
    # 2. held-out evaluation of printed and tuned gains, split by split, one kernel call
    runs = []
    for case in cases:
        samples = heldout_samples(settings, case, bases[case])
        for gains, c in (("printed", bases[case]), ("tuned", tuned[case])):
            for label, sample in samples:
                runs.append((case, gains, label, c.replace(**sample)))
        tuned_set = (
            [int(s) for s in settings["tuning_seeds"]]
            if case.noise != "none"
            else [bases[case].seed]
        )
        for i, s in enumerate(tuned_set):  # the tuning condition itself
            runs.append((case, "tuned", f"tuned_set:{i:04d}", tuned[case].replace(seed=s)))
    sf = Case("aofstsm", "state", "none")
    beta_runs = []
    if sf in tuned:
        for gains, c in (("printed", bases[sf]), ("tuned", tuned[sf])):
            for beta in (0.1, 0.5, 0.99):
                for label, sample in heldout_samples(settings, sf, c):
                    beta_runs.append(
                        (gains, beta, label, c.replace(**sample, **{"controller.beta": beta}))
                    )
    t0 = time.perf_counter()
    results = simulate_batch([c for *_, c in runs] + [c for *_, c in beta_runs])
    heldout_wall = time.perf_counter() - t0
    stale = _parts(out / "heldout")
    writer = dataset.DatasetWriter(out / "heldout", {"aofstsm.study": json.dumps(name)})
    records, now = [], time.time()
    for job, ((case, gains, label, c), r) in enumerate(zip(runs, results, strict=False)):
        rec = dataset.Record(job, dataset.run_id(c), [case.name, gains, label], c, r, None, now)
        writer.add(rec)
        records.append(rec)
    writer.close()
    _remove(stale)
    every = dataset.summary_table(records).to_pandas()
    every["case"] = [case.name for case, *_ in runs]
    every["gains"] = [g for _, g, *_ in runs]
    every["sample"] = [label for *_, label, _ in runs]
    every["split"] = [label.split(":")[0] for *_, label, _ in runs]
    frame = every[every["split"] != "tuned_set"].reset_index(drop=True)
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
            _gains(
                bases[info[c]] if g == "printed" else tuned[info[c]], space_of(settings, info[c])
            )
        )
        for c, g in zip(table["case"], table["gains"], strict=True)
    ]
    splits_table = _mean_std(every, ["case", "gains", "split"])
    splits_table.insert(1, "label", [info[c].label for c in splits_table["case"]])
    gap = generalisation_table(every, info)
    beta_table = pd.DataFrame(
        [
            {"gains": g, "beta": b, "sample": label, "status": r.status, **r.summary()}
            for (g, b, label, _), r in zip(beta_runs, results[len(runs) :], strict=True)
        ]
    )
    # 3. claims (model §9) over the held-out paired samples
    claims = claim_rows(frame, beta_table, float(bases[cases[0]].T))
    # 4. Pareto fronts, once per sampler seed
    t0 = time.perf_counter()
    pareto_rows, dominance_rows = pareto_studies(
        name, settings, overrides, bases, objectives, tau_max, out
    )
    pareto_wall = time.perf_counter() - t0
    outcomes = {r["case"]: (r["plateau"], r["plateau_improvement"]) for r in tuned_rows}
    figures = convergence_figures(curves, {c.name: c for c in cases}, objectives, out, outcomes)
    wall = time.perf_counter() - start
    meta = {
        "study": name,
        "overrides": list(overrides),
        "n_trials": n_trials,
        "max_trials": max_trials,
        "batch_size": batch,
        "sampler": settings.get("sampler", "tpe"),
        "seed": settings["seed"],
        "sampler_seeds": sampler_seeds,
        "tuning_seeds": settings["tuning_seeds"],
        "heldout_seeds": heldout,
        "heldout_splits": list(settings.get("heldout_splits") or SPLITS),
        "aggregate": settings.get("aggregate", "mean"),
        "k": settings.get("k", 1.0),
        "objective": objectives[cases[0]].__dict__,
        "torque_limit": settings.get("torque_limit"),
        "chattering_limit": settings.get("chattering_limit"),
        "tau_max": list(tau_max) if tau_max is not None else None,
        "plateau_rule": cv.PLATEAU_RULE,
        "wall_s": wall,
        "tuning_s": tuning_wall,
        "heldout_s": heldout_wall,
        "pareto_s": pareto_wall,
        "cases": len(cases),
        "pareto": settings.get("pareto") or {},
        "controllers": list(settings["controllers"]),
        "noisy_controllers": list(settings.get("noisy_controllers") or settings["controllers"]),
        "feedback": list(settings["feedback"]),
        "noise": list(settings["noise"]),
        "command_line": " ".join(["python experiments/tuned_comparison.py", *overrides]),
        "T": float(bases[cases[0]].T),
        "dt": float(bases[cases[0]].dt),
        "chattering_cutoff": chattering_cutoff_of(bases[cases[0]]),
        "memory": bases[cases[0]].memory.kind,
    }
    files = [
        write_parquet(pd.DataFrame(tuned_rows), out / "tuning.parquet", meta),
        write_parquet(curves, out / "convergence.parquet", meta),
        write_parquet(table, out / "tuned.parquet", meta),
        write_parquet(splits_table, out / "heldout_splits.parquet", meta),
        write_parquet(gap, out / "generalisation.parquet", meta),
        write_parquet(beta_table, out / "claim1_beta.parquet", meta),
        *write_claims(claims, out, meta),
        write_parquet(pd.DataFrame(pareto_rows), out / "pareto.parquet", meta),
        write_parquet(pd.DataFrame(dominance_rows), out / "pareto_dominance.parquet", meta),
        *figures,
    ]
    files.append(write_text(report(out), out / "REPORT.md"))
    log(
        f"{name}: {len(cases)} cases x {len(sampler_seeds)} sampler seeds x {n_trials} to "
        f"{max_trials} trials ({int(sum(r['plateau'] for r in tuned_rows))} reached the plateau), "
        f"held-out {len(heldout)} samples per split; {wall:.1f} s -> {out}"
    )
    return StudyOutcome(name, table, files)


def generalisation_table(every: pd.DataFrame, info: dict) -> pd.DataFrame:
    """Per case and held-out split: the gap mean(held-out) / mean(tuned set) of the tuned gains'
    RMSE after the transient, with its bootstrap CI (a diverged run counts as a failure, not a
    value)."""
    rows = []
    tuned = every[every["gains"] == "tuned"]
    for case, g in tuned.groupby("case", sort=False):
        ref = g[g["split"] == "tuned_set"]
        a = np.where(ref["status"] == "ok", ref["rmse_after"], np.nan)
        for split, h in g[g["split"] != "tuned_set"].groupby("split", sort=False):
            b = np.where(h["status"] == "ok", h["rmse_after"], np.nan)
            rows.append(
                {
                    "case": case,
                    "label": info[case].label,
                    "split": split,
                    "metric": "rmse_after",
                    "tuned_mean": float(np.nanmean(a)) if np.isfinite(a).any() else math.nan,
                    "heldout_mean": float(np.nanmean(b)) if np.isfinite(b).any() else math.nan,
                    **cv.generalisation_gap(a, b),
                }
            )
    return pd.DataFrame(rows)


def _parts(root: Path) -> list[Path]:
    return [
        p for kind in (dataset.SUMMARY, dataset.TIMESERIES) for p in dataset.part_files(root, kind)
    ]


def _remove(paths) -> None:
    for p in paths:
        p.unlink(missing_ok=True)


def _plain(v):
    return list(v) if isinstance(v, tuple) else v


def _gains(c: RunConfig, space: dict) -> dict:
    """The value of every searched key of ``space`` in ``c`` (``key[i]``: joint i)."""
    from aofstsm.tuning.search import _INDEXED, _current

    out = {}
    for key in space:
        m = _INDEXED.match(key)
        name = key if m is None else m["key"]
        v = _current(c, name)
        if m is not None and not np.isscalar(v):
            v = v[int(m["index"])]
        out[key] = _plain(v)
    return out


def pareto_studies(name, settings, overrides, bases, objectives, tau_max, out: Path):
    """Step 5: per controller and Pareto case, one NSGA-II study per sampler seed on (RMSE after
    the transient, ``chattering_hf``). Returns the rows of ``pareto.parquet`` and
    ``pareto_dominance.parquet``; writes ``pareto/<case>.parquet`` (every feasible trial of every
    seed, with ``pareto`` for the pooled front) and one figure per setting."""
    import optuna

    from aofstsm.tuning.search import (
        TuningSession,
        distribution,
        pareto_mask,
        run_sessions,
        start_point,
    )

    p_set = settings.get("pareto") or {}
    metrics = list(PARETO_METRICS)
    ref = np.log10(np.asarray(p_set.get("reference", (0.1, 100.0)), dtype=float))
    n_trials, batch = int(p_set["n_trials"]), int(settings["batch_size"])
    rows, fronts, seed_fronts = [], {}, {}
    for controller in settings["controllers"]:
        for feedback, noise in p_set.get("cases", []):
            case = Case(controller, feedback, noise)
            base = bases.get(case)
            if base is None:
                base = base_config(name, case, overrides)[0]
                if tau_max is not None:
                    base = base.replace(**{"actuator.kind": "limited", "actuator.tau_max": tau_max})
            base = base.replace(**{"output.timeseries": False})
            obj = ob.from_app(
                {
                    **objectives.get(case, ob.ObjectiveConfig()).__dict__,
                    "metric": metrics,
                    "direction": ["minimize", "minimize"],
                    "seeds": None,
                    "chattering_limit": None,  # the front is the whole trade-off
                }
            )
            dists = {k: distribution(v) for k, v in space_of(settings, case).items()}
            first = start_point(base, space_of(settings, case))  # trial 0: the printed gains
            seeds = _sampler_seeds(settings)
            verbosity = optuna.logging.get_verbosity()
            optuna.logging.set_verbosity(optuna.logging.WARNING)
            try:
                sessions = [
                    TuningSession(
                        base, dists, obj, p_set.get("sampler", "nsga2"), s, batch, enqueue=[first]
                    )
                    for s in seeds
                ]
                done = 0
                while done < n_trials:  # every seed's batch in one kernel call
                    run_sessions(sessions, min(batch, n_trials - done))
                    done += min(batch, n_trials - done)
            finally:
                optuna.logging.set_verbosity(verbosity)
            hv, parts = [], []
            for s, session in zip(seeds, sessions, strict=True):
                trials = session.frame()
                trials = trials[trials["status"].eq("ok")].copy()
                v = trials[metrics].to_numpy(dtype=float)
                keep = np.all(np.isfinite(v) & (v > 0), axis=1)
                trials, v = trials[keep].copy(), v[keep]
                trials["sampler_seed"] = s
                hv.append(cv.hypervolume_2d(np.log10(v), ref) if len(v) else 0.0)
                parts.append(trials)
                seed_fronts.setdefault(case, []).append(v[pareto_mask(v, obj.directions)])
            pooled = pd.concat(parts, ignore_index=True) if parts else pd.DataFrame()
            if len(pooled):
                pooled["pareto"] = pareto_mask(pooled[metrics].to_numpy(float), obj.directions)
                dataset.write_part(_arrow(pooled), out / "pareto", f"{case.name}.parquet")
                fronts[case] = pooled.loc[pooled["pareto"], metrics].to_numpy(float)
            else:
                fronts[case] = np.empty((0, 2))
            m, lo, hi = cv.mean_ci(hv)
            rows.append(
                {
                    "case": case.name,
                    "label": case.label,
                    "controller": controller,
                    "setting": f"{PRETTY[feedback]}_{noise}",
                    "trials": n_trials,
                    "sampler_seeds": len(hv),
                    "hypervolume": m,
                    "hv_ci_low": lo,
                    "hv_ci_high": hi,
                    "hv_per_seed": json.dumps(hv),
                    "front": len(fronts[case]),
                    "min_rmse_after": float(fronts[case][:, 0].min())
                    if len(fronts[case])
                    else math.nan,
                    "min_chattering_hf": float(fronts[case][:, 1].min())
                    if len(fronts[case])
                    else math.nan,
                }
            )
    dominance = []
    for a, b in itertools.permutations(fronts, 2):
        if (a.feedback, a.noise) == (b.feedback, b.noise):
            # per sampler seed: seed i's front of a against seed i's front of b
            per_seed = [
                cv.dominated_share(fa, fb)
                for fa, fb in zip(seed_fronts.get(a, []), seed_fronts.get(b, []), strict=True)
            ]
            mean, lo, hi = cv.mean_ci(per_seed)
            dominance.append(
                {
                    "setting": f"{PRETTY[a.feedback]}_{a.noise}",
                    "a": a.name,
                    "b": b.name,
                    "share_of_b_dominated": cv.dominated_share(fronts[a], fronts[b]),
                    "b_front": len(fronts[b]),
                    "per_seed_mean": mean,
                    "per_seed_ci_low": lo,
                    "per_seed_ci_high": hi,
                }
            )
    pareto_figures(fronts, out / "pareto", 10.0**ref)
    return rows, dominance


def _arrow(frame: pd.DataFrame):
    import pyarrow as pa

    return pa.Table.from_pandas(frame, preserve_index=False)


def pareto_figures(fronts: dict, folder: Path, reference=None) -> list[Path]:
    """One figure per setting: every controller's pooled front on common log axes, and the
    hypervolume's reference point (the region that counts lies below and left of it)."""
    from aofstsm.plotting.draw import (
        controller_color,
        legend_below,
        new_figure,
        paper_style,
        save_figure,
    )

    paths = []
    for setting in sorted({(c.feedback, c.noise) for c in fronts}):
        with paper_style():
            fig, axes = new_figure(1, 1, width="one", row_height=2.6)
            ax = axes[0, 0]
            drawn = 0
            for case, f in fronts.items():
                if (case.feedback, case.noise) != setting:
                    continue
                label = PRETTY[case.controller]
                if not len(f):
                    ax.plot([], [], " ", label=f"{label}: no feasible trial")
                    continue
                f = f[np.argsort(f[:, 0])]
                ax.step(
                    f[:, 0],
                    f[:, 1],
                    where="post",
                    color=controller_color(case.controller),
                    marker="o",
                    ms=2.5,
                    lw=1.0,
                    label=label,
                )
                drawn += 1
            if drawn:
                ax.set_xscale("log")
                ax.set_yscale("log")
            if reference is not None:
                ax.plot(*reference, "x", color="0.3", label="hypervolume reference")
            ax.set_xlabel(AXIS["rmse_after"])
            ax.set_ylabel(AXIS["chattering_hf"])
            fb, noise = setting
            ax.set_title(
                f"Pareto fronts ({PRETTY[fb]}, {PRETTY[noise]}), pooled over sampler seeds",
                fontsize="medium",
            )
            legend_below(fig, axes)  # never over the data
            paths += save_figure(fig, folder / f"{PRETTY[fb]}_{noise}.png")
    return paths


def convergence_figures(
    curves: pd.DataFrame, cases: dict, objectives: dict, out: Path, outcomes: dict | None = None
) -> list[Path]:
    """One figure per case: best-so-far score against trial, the median and the min–max band
    over sampler seeds, and the plateau window (:data:`aofstsm.tuning.convergence.PLATEAU_RULE`).
    ``outcomes``: case → (plateau, improvement) as the adaptive budget decided them on the
    scores with their penalties (default: the rule on the drawn median)."""
    from aofstsm.plotting.draw import (
        controller_color,
        legend_below,
        new_figure,
        paper_style,
        save_figure,
    )

    paths = []
    for name, g in curves.groupby("case", sort=False):
        case = cases[name]
        penalty = objectives[case].penalty
        c = g.pivot(index="sampler_seed", columns="trial", values="best").to_numpy(float)
        c = np.where(c < penalty, c, np.nan)  # failure scores are no point on a log axis
        band = cv.curve_band(c)
        trials = np.arange(1, c.shape[1] + 1)
        flat, imp = (outcomes or {}).get(name) or cv.plateau(band["median"])
        color = controller_color(case.controller)
        with paper_style():
            fig, axes = new_figure(1, 1, width="one", row_height=2.2)
            ax = axes[0, 0]
            ax.fill_between(
                trials,
                band["low"],
                band["high"],
                color=color,
                alpha=0.25,
                lw=0,
                label=f"min–max over {c.shape[0]} sampler seeds",
            )
            ax.plot(trials, band["median"], color=color, lw=1.4, label="median")
            tail = trials[-1] - math.ceil(cv.PLATEAU_TAIL * len(trials))
            ax.axvspan(
                tail + 0.5,
                trials[-1],
                color="0.85",
                zorder=0,
                label=f"last {100 * cv.PLATEAU_TAIL:g} %: "
                + (f"{100 * imp:.2g} % better" if math.isfinite(imp) else "no feasible trial"),
            )
            if np.isfinite(band["median"]).any() and np.nanmin(band["low"]) > 0:
                ax.set_yscale("log")
            noisy = case.noise != "none"
            ax.set_xlabel("trial")
            ax.set_ylabel(
                ("mean + k·std over tuning seeds of " if noisy else "")
                + "best RMSE after transient [rad]"
            )
            ax.set_title(
                f"{case.label}: plateau {'reached' if flat else 'not reached'}", fontsize="medium"
            )
            legend_below(fig, axes, ncol=1)
            paths += save_figure(fig, out / "figures" / f"convergence_{name}.png")
    return paths


# ----------------------------------------------------------------------------------------------
# Claims (model §9) on the held-out paired samples
# ----------------------------------------------------------------------------------------------


#: The rules of each claim the comparison checks (the same as conf/experiment/claims.yaml).
CLEAN_RULES = (
    cl.Rule("2", "convergence_time_j1", effect="difference", censored=True),
    cl.Rule("2", "convergence_time_j2", effect="difference", censored=True),
    cl.Rule("2", "chattering_hf", precondition="matched"),
    cl.Rule("C", "rmse_after", precondition="tracks"),
)
NOISY_RULES = (
    cl.Rule("3", "chattering_hf", precondition="matched"),
    cl.Rule("C", "rmse_after", precondition="tracks"),
)
BETA_RULE = cl.Rule("1", "rmse_after", precondition="tracks")


def claim_rows(frame: pd.DataFrame, beta_table: pd.DataFrame, horizon: float) -> pd.DataFrame:
    """The claims table (:data:`aofstsm.study.claims.COLUMNS`, then the detail columns) under
    printed and under tuned gains: AOFSTSM against FONFTSM per feedback and noise, and claim 1's
    β = 0.99 against 0.1 and 0.5, each over the held-out paired samples."""
    rows = []
    # the samples of every split, each split varying one factor (heldout_samples)
    factors = {
        "none": "initial_condition | trajectory | plant, one at a time",
        "paper": "noise | initial_condition | trajectory | plant, one at a time",
    }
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


def _read(out: Path, name: str) -> pd.DataFrame:
    path = out / name
    return pd.read_parquet(path) if path.exists() else pd.DataFrame()


_META_KEYS = (
    "n_trials",
    "max_trials",
    "chattering_cutoff",
    "batch_size",
    "sampler",
    "seed",
    "sampler_seeds",
    "tuning_seeds",
    "heldout_seeds",
    "heldout_splits",
    "aggregate",
    "k",
    "objective",
    "torque_limit",
    "chattering_limit",
    "tau_max",
    "plateau_rule",
    "wall_s",
    "tuning_s",
    "heldout_s",
    "pareto_s",
    "cases",
    "pareto",
    "controllers",
    "noisy_controllers",
    "feedback",
    "noise",
    "T",
    "dt",
    "memory",
)


def _num(v, digits=3) -> str:
    return f"{v:.{digits}g}" if isinstance(v, (int, float)) and math.isfinite(v) else "–"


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
    pareto = _read(out, "pareto.parquet")
    dominance = _read(out, "pareto_dominance.parquet")
    gap = _read(out, "generalisation.parquet")
    meta = {
        k.decode(): v.decode()
        for k, v in (pq.read_schema(out / "tuned.parquet").metadata or {}).items()
    }
    m = {
        k[len("aofstsm.") :]: json.loads(v)
        for k, v in meta.items()
        if k.startswith("aofstsm.") and k[len("aofstsm.") :] in _META_KEYS
    }
    versions = json.loads(meta.get("aofstsm.versions", "{}"))
    if command is None and "aofstsm.command_line" in meta:
        command = json.loads(meta["aofstsm.command_line"])
    elif command is None:  # the process's own command line (provenance)
        command = "python experiments/" + meta.get("aofstsm.command", "tuned_comparison.py")
    obj = m["objective"]
    seeds = m.get("sampler_seeds") or [m["seed"]]
    tau = m.get("tau_max")
    rule = m.get("torque_limit") or {}
    noisy = [PRETTY[c] for c in m.get("noisy_controllers", m["controllers"])]
    lines = [
        "# Tuned comparison: every controller tuned with the same budget",
        "",
        f"Generated by `{command}` (all numbers below are read from the Parquet files it wrote "
        f"in this folder; rerun it to regenerate this page). aofstsm {versions.get('aofstsm', '?')}"
        f", numba {versions.get('numba', '?')}.",
        "",
        f"- **Budget:** adaptive, per case: {m['n_trials']} trials per sampler seed, then "
        f"{m['batch_size']} more per seed at a time until the plateau rule below holds, up to "
        f"{m.get('max_trials') or m['n_trials']} trials per seed; {len(seeds)} sampler "
        f"seeds {seeds} ({m['cases']} cases: {' / '.join(PRETTY[c] for c in m['controllers'])} × "
        f"{' / '.join(PRETTY[c] for c in m['feedback'])} without noise"
        + (f", {' / '.join(noisy)} also with the paper's noise" if "paper" in m["noise"] else "")
        + f"), {SAMPLERS.get(m['sampler'], m['sampler'])} sampler, every seed's batch of "
        f"{m['batch_size']} trials in one kernel call. Wall time {m['wall_s']:.0f} s in all: "
        f"tuning {m['tuning_s']:.0f} s, held-out evaluation {m['heldout_s']:.1f} s, Pareto "
        f"studies {m['pareto_s']:.0f} s. The trials per dimension differ between controllers "
        "(the table of tuning runs gives them). The trade-off that keeps the study within 15 min "
        "on a 2-core machine: the baselines are tuned without noise only, noisy cases are scored "
        f"over {len(m['tuning_seeds'])} tuning seeds, and the cap is "
        f"{m.get('max_trials') or m['n_trials']} trials per seed (raise `study.max_trials` where "
        "a case stops at the cap without a plateau).",
        f"- **Objective:** `{obj['metric']}` (RMSE after the transient, overall), minimised. "
        f"Failures score a penalty (p = {obj['penalty']:.0e}: diverged (2p, 3p], refused 3p; "
        f"`aofstsm/tuning/objective.py`). Noisy cases score {m['aggregate']} (k = {m['k']}) over "
        f"tuning seeds {m['tuning_seeds']}."
        + (
            f" Chattering bound: a run whose `chattering_hf` (RMS torque above "
            f"{_num(m.get('chattering_cutoff'))} Hz) exceeds {obj['chattering_limit']:.3g} N·m "
            f"({(m.get('chattering_limit') or {}).get('fraction', '?')} × the largest joint's "
            "saturation) scores a penalty in (p, 2p], so the tuned gains are the best tracking "
            "among gains that do not chatter above it."
            if obj.get("chattering_limit")
            else " Chattering does not enter this score (the Pareto fronts weigh it)."
        ),
    ]
    if tau:
        lines.append(
            "- **Torque limit:** a saturation in the loop (`actuator=limited`, model §12), "
            f"tau_max = ({', '.join(f'{t:.3g}' for t in tau)}) N·m per joint: "
            f"{rule.get('factor', '?')} × the largest |M(q_d) q̈_d + C(q_d, q̇_d) q̇_d + G(q_d)| "
            "along the paper's trajectory on the nominal plant, per joint "
            "(`aofstsm.tuning.convergence.torque_limits`), the same for every run."
        )
    else:
        lines.append(f"- **Torque limit:** objective penalty above {obj['torque_limit']} N·m.")
    lines += [
        f"- **Held out:** printed and tuned gains re-run on each split of "
        f"{len(m['heldout_seeds'])} samples ({', '.join(m.get('heldout_splits', []))}; each split "
        "varies one factor of model §9, drawn from the study's seed; the noise split only for "
        "noisy cases, where a seed changes the run), and the tuned gains once more on the tuning "
        "condition (the tuned set). Metrics are mean ± std over the runs that did not diverge; "
        "`diverged` counts the others.",
        f"- T = {_num(m.get('T'))} s, dt = {_num(1e3 * m['dt']) if 'dt' in m else '–'} ms, RK4, "
        f"`memory={m.get('memory', '?')}` (model §5), the paper's plant.",
        "",
        "## Convergence of the tuning",
        "",
        f"Plateau rule: {m.get('plateau_rule', cv.PLATEAU_RULE)}. "
        "`convergence.parquet` holds every trial's score and best-so-far per sampler seed; the "
        "figures show the median and the min–max band over the seeds.",
        "",
        "| case | parameters | trials per seed | trials per dimension | best (all seeds) | "
        "seeds' best: median [min, max] | improvement in the last quarter | plateau | best at a "
        "bound | wall [s] |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for _, r in tuning.iterrows():
        edge = json.loads(r["at_bound"]) if "at_bound" in r else []
        lines.append(
            f"| {r['label']} | {r['dimensions']} | {r['trials']}"
            + (" (cap)" if r.get("capped", False) else "")
            + f" | {r['trials_per_dimension']:.0f} | "
            f"{r['best_value']:.4g} | {r['seed_best_median']:.4g} [{r['seed_best_min']:.4g}, "
            f"{r['seed_best_max']:.4g}] | {_num(100 * r['plateau_improvement'], 2)} % | "
            f"{'yes' if r['plateau'] else '**no**'} | "
            f"{', '.join(k.removeprefix('controller.') for k in edge) or '–'} | "
            f"{r['wall_s']:.1f} |"
        )
    n_flat = int(tuning["plateau"].sum())
    reached = (
        f"All {n_flat} cases reach the plateau within the budget."
        if n_flat == len(tuning)
        else f"{n_flat} of {len(tuning)} cases reach the plateau within the budget; the others "
        "stopped at the cap ('(cap)' in the table)."
    )
    lines += [
        "",
        f"{reached} A case without a plateau is a lower bound "
        "on what its controller can do: its verdicts under tuned gains could change with more "
        "trials. The rule reads the median over the seeds only: a plateau says the median "
        "stopped improving, not that the seeds agree; the seeds' best [min, max] column says "
        "how far apart they ended. Trial 0 of every seed is the case's printed gains (each "
        "clipped into its range), so the tuned gains score at least as well as the printed "
        "ones on the tuning condition. "
        "'Best at a bound' lists the parameters of the best trial within 2 % of an end of their "
        "range (log coordinates for a log range), where the optimum may lie outside the search "
        "space.",
        "",
        *[f"![{r['case']}](figures/convergence_{r['case']}.png)" for _, r in tuning.iterrows()],
        "",
        "## Verdicts on the paper's claims (model §9): printed vs tuned gains",
        "",
        "From `claims.parquet` (the rules of model §9 over the held-out paired samples of every "
        "split; "
        + ", ".join(f"{int((claims['verdict'] == v).sum())} {v}" for v in cl.VERDICTS)
        + "):",
        "",
    ]
    if "effect_kind" in claims:
        from aofstsm.study.compare import claims_markdown

        lines.append(claims_markdown(claims))
    lines += [
        "",
        (
            "Claims 2–3 under tuned gains are verdicts on each controller's best-tracking gains "
            "among those within the chattering bound (the saturation bounds the torque); the "
            "Pareto fronts below show the whole trade-off."
            if obj.get("chattering_limit")
            else "Claims 2–3 under tuned gains are verdicts on the RMSE-optimal gains of each "
            "controller: the single-objective tuning does not weigh chattering (the saturation "
            "bounds the torque); the Pareto fronts below show the whole trade-off."
        ),
        "",
        "## Tuned gains and held-out metrics (mean ± std over every held-out split)",
        "",
    ]
    cols = [
        "rmse_after",
        "rmse_after_j1",
        "rmse_after_j2",
        "max_abs_e_after",
        "convergence_time",
        "chattering",
        "chattering_hf",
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
    lines += ["", "Every searched parameter of each row (`tuned.parquet`, `gains_config`):", ""]
    lines += ["| case | gains | parameters |", "|---|---|---|"]
    for _, r in table.iterrows():
        gc = json.loads(r["gains_config"])
        cells = ", ".join(f"{k.removeprefix('controller.')} = {_g(v)}" for k, v in gc.items())
        lines.append(f"| {r['label']} | {r['gains']} | {cells} |")
    if len(gap):
        lines += [
            "",
            "## Generalisation gap of the tuned gains",
            "",
            "mean RMSE after the transient on a held-out split / on the tuned set (the tuning "
            "condition: one run without noise, the tuning seeds with noise), with its 95 % "
            "percentile bootstrap CI (`generalisation.parquet`; a gap > 1 is worse held out). "
            "Diverged runs are counted, not averaged.",
            "",
            "| case | split | tuned set | held out | gap [95 % CI] | n | diverged held out |",
            "|---|---|---|---|---|---|---|",
        ]
        for _, r in gap.iterrows():
            lines.append(
                f"| {r['label']} | {r['split']} | {_num(r['tuned_mean'])} | "
                f"{_num(r['heldout_mean'])} | {_num(r['gap'])} [{_num(r['ci_low'])}, "
                f"{_num(r['ci_high'])}] | {r['n_heldout'] + r['failed_heldout']} | "
                f"{r['failed_heldout']} |"
            )
    if len(pareto):
        ref = (m.get("pareto") or {}).get("reference", [0.1, 100.0])
        fc = m.get("chattering_cutoff")
        lines += [
            "",
            "## Pareto fronts: RMSE after the transient vs chattering",
            "",
            f"NSGA-II, {pareto['trials'].iloc[0]} trials per sampler seed and controller, on "
            "(RMSE after the transient [rad], `chattering_hf` [N·m]: the RMS of the applied "
            f"torque through a 2nd-order Butterworth high-pass at {_num(fc)} Hz after the "
            "transient, model §8). Hypervolume on log10 axes (decades², larger is better) up to "
            f"the reference point RMSE = {ref[0]:g} rad, chattering_hf = {ref[1]:g} N·m, mean "
            f"over the {pareto['sampler_seeds'].iloc[0]} sampler seeds with its 95 % bootstrap "
            "CI; fronts pooled over the seeds. A noisy setting's trials run on one noise seed "
            "(the base config's).",
            "",
            "| case | hypervolume [95 % CI] | front size | min RMSE after [rad] | "
            "min chattering_hf [N·m] |",
            "|---|---|---|---|---|",
        ]
        for _, r in pareto.iterrows():
            lines.append(
                f"| {r['label']} | {_num(r['hypervolume'])} [{_num(r['hv_ci_low'])}, "
                f"{_num(r['hv_ci_high'])}] | {r['front']} | {_num(r['min_rmse_after'])} | "
                f"{_num(r.get('min_chattering_hf', math.nan))} |"
            )
        if len(dominance):
            lines += [
                "",
                "Dominance: the share of b's pooled front that a's pooled front dominates, and "
                "the same share per sampler seed (seed i's fronts) as a mean with its 95 % "
                "bootstrap CI (`pareto_dominance.parquet`); rows with AOFSTSM as a or b.",
                "",
                "| setting | a | b | share of b dominated (pooled) | per seed [95 % CI] | "
                "b's front |",
                "|---|---|---|---|---|---|",
            ]
            mine = dominance["a"].str.startswith("aofstsm_") | dominance["b"].str.startswith(
                "aofstsm_"
            )
            for _, r in dominance[mine].iterrows():
                lines.append(
                    f"| {r['setting']} | {r['a']} | {r['b']} | "
                    f"{_num(100 * r['share_of_b_dominated'], 2)} % | "
                    f"{_num(100 * r['per_seed_mean'], 2)} % [{_num(100 * r['per_seed_ci_low'], 2)}"
                    f", {_num(100 * r['per_seed_ci_high'], 2)}] | {r['b_front']} |"
                )
        lines += [""] + [
            f"![Pareto fronts {s}](pareto/{s}.png)" for s in dict.fromkeys(pareto["setting"])
        ]
    lines.append("")
    return "\n".join(lines)


def _pm(row, col, digits=3):
    m, s = row.get(col, math.nan), row.get(f"{col}_std", math.nan)
    if not (isinstance(m, float) and math.isfinite(m)):
        return "–"
    return f"{m:.{digits}g} ± {s:.2g}"


def _g(v):
    if isinstance(v, list):
        return "(" + ", ".join(_g(x) for x in v) + ")"
    return "–" if v is None else (f"{v:.3g}" if isinstance(v, float) else str(v))
