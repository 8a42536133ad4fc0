"""Gain tuning at batch-kernel speed: Optuna's ask/tell, one kernel call per batch of trials.

:func:`tune` is the Python form of ``aofstsm -m hparams_search=...`` (Hydra's Optuna sweeper
with the batch launcher): ask ``batch_size`` trials, simulate all of them (times the objective's
seeds) in one :func:`aofstsm.simulate_batch` call, tell the scores
(:mod:`aofstsm.tuning.objective`), repeat. Both forms score trials identically.

The helpers below are shared with the task function (``hydra/launcher=basic``), the batch
launcher and the comparison study: :func:`run_trial` (one robust trial), :func:`expand_seeds`
and :func:`job_return` (the launcher's trials and return values), :func:`pareto_mask`,
:func:`write_pareto` (a multi-objective front as Parquet and a figure).
"""

from __future__ import annotations

import dataclasses
import math
import re
import time
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from aofstsm.config.tree import ConfigError, RunConfig, validate
from aofstsm.metrics import METRIC_NAMES
from aofstsm.results import store as dataset
from aofstsm.tuning import objective as objective_mod
from aofstsm.tuning.objective import ObjectiveConfig

_INDEXED = re.compile(r"^(?P<key>[\w.]+)\[(?P<index>\d+)\]$")


# --------------------------------------------------------------------------------------------
# Trials of the Hydra launchers
# --------------------------------------------------------------------------------------------


def run_trial(
    config: RunConfig,
    obj: ObjectiveConfig,
    *,
    root=None,
    job=0,
    overrides=(),
    metadata=None,
    threads=None,
):
    """Simulate one trial once per objective seed (one kernel call), write every run's row to
    ``root``'s dataset (job = the trial), and return its score."""
    from aofstsm.engine.run import simulate_batch

    seeds = objective_mod.seeds_of(obj, config.seed)
    configs = [config.replace(seed=s) for s in seeds]
    batch = simulate_batch(configs, threads=threads)
    if root is not None:
        writer = dataset.DatasetWriter(root, metadata)
        now = time.time()
        for c, r in zip(configs, batch, strict=True):
            ov = [*overrides, f"seed={c.seed}"] if obj.seeds is not None else list(overrides)
            writer.add(dataset.Record(job, dataset.run_id(c), ov, c, r, None, now))
        writer.close()
    return objective_mod.score([r.summary() for r in batch], obj, config.T)


def expand_seeds(jobs, objectives):
    """Jobs of a launcher batch → run jobs: a job whose objective has ``seeds`` becomes one job
    per seed (same job number, ``key = (num, seed)``, overrides + ``seed=<s>``)."""
    out = []
    for job, obj in zip(jobs, objectives, strict=True):
        if job.config is None or obj is None or not obj.active or obj.seeds is None:
            out.append(job)
            continue
        for s in obj.seeds:
            out.append(
                dataclasses.replace(
                    job,
                    overrides=[*job.overrides, f"seed={s}"],
                    config=job.config.replace(seed=int(s)),
                    key=(job.num, int(s)),
                )
            )
    return out


def job_return(job, obj: ObjectiveConfig | None, rows: Mapping):
    """A launcher job's return value: its score when the objective is active (the invalid
    score for a refused job), else its summary row as before."""
    if obj is None or not obj.active:
        return rows.get(job.num)
    if job.config is None:
        return objective_mod.invalid_score(obj)
    keys = [job.num] if obj.seeds is None else [(job.num, int(s)) for s in obj.seeds]
    found = [rows[k] for k in keys if k in rows and rows[k].get("status") != "skipped"]
    if not found:  # every run already written (resume): nothing new to score
        return None
    return objective_mod.score(found, obj, job.config.T)


# --------------------------------------------------------------------------------------------
# Search spaces
# --------------------------------------------------------------------------------------------


def distribution(spec):
    """An Optuna distribution from a compact spec: ``(low, high)`` (float), ``(low, high,
    "log")``, ``(low, high, "int")``, a list (categorical) or an Optuna distribution."""
    import optuna.distributions as d

    if isinstance(spec, d.BaseDistribution):
        return spec
    if isinstance(spec, list):
        return d.CategoricalDistribution(spec)
    if isinstance(spec, tuple) and len(spec) in (2, 3):
        low, high, *kind = spec
        kind = kind[0] if kind else "float"
        if kind == "log":
            return d.LogUniformDistribution(float(low), float(high))
        if kind == "int":
            return d.IntUniformDistribution(int(low), int(high))
        if kind == "float":
            return d.UniformDistribution(float(low), float(high))
    raise ConfigError(
        "space",
        spec,
        "(low, high), (low, high, 'log'|'int'), a list of choices, or an optuna distribution",
    )


_MEMBER_PARAMS = re.compile(r"^(?P<group>\w+)\.params\.(?P<name>\w+)$")


def _current(base: RunConfig, name: str):
    m = _MEMBER_PARAMS.match(name)
    if m is not None:  # a member's own parameter: controller.params.phi
        return getattr(base, m["group"]).params.get(m["name"], base_default(base, m))
    current = base
    for part in name.split("."):
        current = getattr(current, part)
    return current


def base_default(base: RunConfig, m) -> float:
    """The declared default of a member parameter the config leaves unset."""
    from aofstsm import family

    group = getattr(base, m["group"])
    for p in getattr(family.resolve(m["group"], group.kind), "PARAMS", ()):
        if p.name == m["name"]:
            return p.default
    raise ConfigError(f"{m['group']}.params.{m['name']}", None, f"a parameter of {group.kind}")


def apply_params(base: RunConfig, params: Mapping) -> RunConfig:
    """``base`` with dotted-key values set; ``key[i]`` sets joint i of a per-joint field, and
    ``<group>.params.<name>`` (``controller.params.phi``) a member's own parameter."""
    changes: dict = {}
    for key, value in params.items():
        m = _INDEXED.match(key)
        name, i = (key, None) if m is None else (m["key"], int(m["index"]))
        if i is None:
            changes[name] = value
        else:
            if name not in changes:
                current = _current(base, name)
                n = base.n_joints
                changes[name] = (
                    [float(current)] * n if np.isscalar(current) else [float(v) for v in current]
                )
            changes[name][i] = value
    member: dict = {}
    for name in [k for k in changes if _MEMBER_PARAMS.match(k)]:
        g = _MEMBER_PARAMS.match(name)
        params_of = member.setdefault(g["group"], dict(getattr(base, g["group"]).params))
        v = changes.pop(name)
        params_of[g["name"]] = tuple(v) if isinstance(v, list) else v
    changes.update({f"{group}.params": p for group, p in member.items()})
    return base.replace(**{k: (tuple(v) if isinstance(v, list) else v) for k, v in changes.items()})


def make_sampler(sampler, seed: int | None, batch_size: int = 50):
    """An Optuna sampler: a name (``tpe``, ``tpe_multivariate``: TPE over the joint space,
    ``cmaes``, ``random``, ``nsga2``: one generation of ``batch_size`` per batch) or an
    instance. For two or more metrics prefer ``nsga2``: optuna 2.10's multi-objective TPE costs
    time quadratic in the trials."""
    import optuna

    if not isinstance(sampler, str):
        return sampler
    if sampler == "tpe":  # Optuna's TPE, its estimators fitted once per batch (same samples)
        from aofstsm.tuning.samplers import BatchTPESampler

        return BatchTPESampler(seed=seed)
    if sampler == "tpe_multivariate":  # one joint Parzen estimator over every parameter
        from aofstsm.tuning.samplers import BatchTPESampler

        with warnings.catch_warnings():  # optuna 2.10 marks multivariate experimental
            warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
            return BatchTPESampler(seed=seed, multivariate=True)
    if sampler == "cmaes":
        return optuna.samplers.CmaEsSampler(seed=seed)
    if sampler == "random":
        return optuna.samplers.RandomSampler(seed=seed)
    if sampler == "nsga2":
        return optuna.samplers.NSGAIISampler(seed=seed, population_size=max(2, batch_size))
    raise ConfigError(
        "sampler", sampler, "tpe, tpe_multivariate, cmaes, random, nsga2 or an optuna sampler"
    )


# --------------------------------------------------------------------------------------------
# The Python API
# --------------------------------------------------------------------------------------------


def tune(
    base_config: RunConfig | None,
    space: Mapping,
    objective="rmse_after",
    n_trials: int = 100,
    *,
    batch_size: int = 64,
    sampler="tpe",
    seed: int | None = 0,
    storage: str | None = None,
    study_name: str | None = None,
    threads: int | None = None,
    root=None,
):
    """Tune ``space`` of ``base_config`` on ``objective``: Optuna ask/tell in batches, one
    :func:`aofstsm.simulate_batch` call per batch (times the objective's seeds).

    Parameters
    ----------
    base_config : RunConfig or None
        The fixed part (None: the paper defaults). Runs keep no time series.
    space : mapping
        Dotted key (``controller.k1``, ``controller.N[1]`` for joint 2) → spec, see
        :func:`distribution`.
    objective : str, list, dict or ObjectiveConfig
        A metric name, a list (multi-objective), or an ``objective`` block
        (:mod:`aofstsm.tuning.objective`: direction, seeds, aggregate, torque_limit, penalty).
    n_trials, batch_size : int
        Trials in all, and per kernel call (the last batch may be smaller).
    sampler : str or optuna sampler
        ``tpe`` (default: :class:`aofstsm.tuning.samplers.BatchTPESampler`, Optuna's TPE fitted once
        per batch), ``cmaes``, ``random``, ``nsga2``; seeded with ``seed``.
    storage, study_name : str, optional
        Optuna storage (``sqlite:///study.db``): an existing study of that name is resumed.
    root : path-like, optional
        Also write every run's row to this results dataset (job = trial number).

    Returns
    -------
    (study, trials) : the Optuna study and a DataFrame with one row per run: a sweep summary's
        columns (``job`` is the trial number) plus ``trial`` and ``value`` (``value_0``, … for
        several metrics). ``trials.attrs["timing"]``: seconds in the sampler (ask, suggest,
        tell), in kernel calls, and in all.
    """
    import optuna

    from aofstsm.engine.run import simulate_batch

    if isinstance(objective, (str, list, tuple)):
        objective = {"metric": objective if isinstance(objective, str) else list(objective)}
    obj = objective_mod.from_app(objective)
    if not obj.active:
        raise ConfigError("objective.metric", None, "a metric name (tune needs an objective)")
    if int(n_trials) < 1 or int(batch_size) < 1:
        raise ConfigError("n_trials/batch_size", (n_trials, batch_size), "both >= 1")
    base = validate(base_config or RunConfig())
    base = base.replace(**{"output.timeseries": False})
    dists = {k: distribution(v) for k, v in space.items()}
    verbosity = optuna.logging.get_verbosity()
    optuna.logging.set_verbosity(optuna.logging.WARNING)  # no line per trial
    try:
        return _tune(
            optuna,
            simulate_batch,
            base,
            dists,
            obj,
            int(n_trials),
            int(batch_size),
            sampler,
            seed,
            storage,
            study_name,
            threads,
            root,
        )
    finally:
        optuna.logging.set_verbosity(verbosity)


def _tune(
    optuna,
    simulate_batch,
    base,
    dists,
    obj,
    n_trials,
    batch_size,
    sampler,
    seed,
    storage,
    study_name,
    threads,
    root,
):
    session = TuningSession(
        base, dists, obj, sampler, seed, batch_size, storage, study_name, root, optuna=optuna
    )
    done = 0
    while done < n_trials:
        size = min(int(batch_size), n_trials - done)
        session.run(size, threads, simulate_batch)
        done += size
    session.close()
    return session.study, session.frame()


class TuningSession:
    """One Optuna study asked and told batch by batch: the loop of :func:`tune`, kept open so
    that a caller can add trials until a stopping rule holds (the tuned comparison's adaptive
    budget, :func:`aofstsm.tuning.convergence.until_plateau`), and run the batches of several
    sessions in one kernel call (:func:`run_sessions`).

    ``base`` is validated, ``dists`` are Optuna distributions (:func:`distribution`), ``obj`` a
    validated :class:`~aofstsm.tuning.objective.ObjectiveConfig`; ``enqueue``: parameter dicts
    the first trials take, in order (:func:`start_point`). A batch is :meth:`prepare` (ask,
    build the runs), one kernel call, then :meth:`finish` (score, tell, write).
    """

    def __init__(
        self,
        base,
        dists,
        obj,
        sampler="tpe",
        seed=0,
        batch_size=64,
        storage=None,
        study_name=None,
        root=None,
        *,
        enqueue=(),
        optuna=None,
    ):
        if optuna is None:
            import optuna
        self.base, self.dists, self.obj = base, dists, obj
        self.study = optuna.create_study(
            directions=obj.directions,
            sampler=make_sampler(sampler, seed, batch_size),
            storage=storage,
            study_name=study_name,
            load_if_exists=storage is not None,
        )
        with warnings.catch_warnings():  # optuna 2.10 marks enqueue_trial experimental
            warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
            for params in enqueue:  # the first trials asked (e.g. the printed gains)
                self.study.enqueue_trial(dict(params))
        self.start = time.perf_counter()
        self.t_sampler = self.t_kernel = 0.0
        self.records: list[dataset.Record] = []
        self.writer = dataset.DatasetWriter(root) if root is not None else None
        self.trials_run = 0
        self._pending = None

    def prepare(self, size: int) -> list[RunConfig]:
        """Ask ``size`` trials; returns the configs to simulate (each trial times its seeds)."""
        t0 = time.perf_counter()
        trials = [self.study.ask(self.dists) for _ in range(size)]
        self.t_sampler += time.perf_counter() - t0
        runs: list[tuple[int, RunConfig, list[str]]] = []  # (trial index, config, overrides)
        errors: dict[int, str] = {}
        for i, trial in enumerate(trials):
            overrides = [f"{k}={v}" for k, v in trial.params.items()]
            try:
                config = validate(apply_params(self.base, trial.params))
            except ConfigError as err:
                errors[i] = str(err)
                self.records.append(
                    dataset.Record(
                        trial.number,
                        dataset.invalid_run_id(overrides),
                        overrides,
                        None,
                        None,
                        str(err),
                        time.time(),
                    )
                )
                continue
            for s in objective_mod.seeds_of(self.obj, config.seed):
                c = config.replace(seed=s)
                ov = overrides + ([f"seed={s}"] if self.obj.seeds is not None else [])
                runs.append((i, c, ov))
        self._pending = (trials, runs, errors)
        return [c for _, c, _ in runs]

    def finish(self, batch, kernel_s: float = 0.0) -> list[float]:
        """Score the prepared trials from ``batch`` (the kernel's results, in the order
        :meth:`prepare` gave) and tell them; returns their scores."""
        trials, runs, errors = self._pending
        self._pending = None
        self.t_kernel += kernel_s
        now = time.time()
        rows: dict[int, list[dict]] = {}
        for (i, c, ov), r in zip(runs, batch, strict=True):
            rows.setdefault(i, []).append(r.summary())
            self.records.append(
                dataset.Record(trials[i].number, dataset.run_id(c), ov, c, r, None, now)
            )
        t0 = time.perf_counter()
        values = []
        for i, trial in enumerate(trials):
            if i in errors:
                value = objective_mod.invalid_score(self.obj)
            else:
                value = objective_mod.score(rows[i], self.obj, self.base.T)
            self.study.tell(trial, value)
            values.append(value)
        self.t_sampler += time.perf_counter() - t0
        if self.writer is not None:
            for rec in self.records[-(len(runs) + len(errors)) :]:
                self.writer.add(rec)
        self.trials_run += len(trials)
        return values

    def run(self, size: int, threads=None, simulate_batch=None) -> list[float]:
        """One batch of ``size`` trials in one kernel call; returns their scores."""
        if simulate_batch is None:
            from aofstsm.engine.run import simulate_batch
        configs = self.prepare(size)
        t0 = time.perf_counter()
        batch = simulate_batch(configs, threads=threads) if configs else []
        return self.finish(batch, time.perf_counter() - t0)

    def close(self) -> None:
        if self.writer is not None:
            self.writer.close()
            self.writer = None

    def frame(self):
        """The trials so far (:func:`trials_frame`), with ``attrs["timing"]``."""
        frame = trials_frame(self.records, self.study, self.obj)
        frame.attrs["timing"] = {
            "sampler_s": self.t_sampler,
            "kernel_s": self.t_kernel,
            "total_s": time.perf_counter() - self.start,
            "trials": int(self.trials_run),
            "runs": sum(1 for r in self.records if r.result is not None),
        }
        return frame


def start_point(base: RunConfig, space: Mapping) -> dict:
    """The values of ``base`` (e.g. the printed gains) at the searched keys of ``space``, each
    clipped into its range: a first trial that makes the tuned gains at least as good as
    ``base`` on the tuning objective, wherever ``base`` lies inside the space. A key whose
    joints differ in ``base`` but is searched as one number is left to the sampler."""
    out = {}
    for key, spec in space.items():
        m = _INDEXED.match(key)
        v = _current(base, key if m is None else m["key"])
        if m is not None and not np.isscalar(v):
            v = v[int(m["index"])]
        if v is None:  # unset (the member derives it): left to the sampler
            continue
        if not np.isscalar(v):
            if len(set(v)) != 1:
                continue
            v = v[0]
        if isinstance(spec, list):  # categorical: only one of its choices
            if v in spec:
                out[key] = v
            continue
        if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)):
            continue
        if isinstance(spec, tuple) and len(spec) in (2, 3):
            v = min(max(float(v), float(spec[0])), float(spec[1]))
            out[key] = int(round(v)) if spec[2:] == ("int",) else v
    return out


def run_sessions(sessions: Sequence[TuningSession], size: int, threads=None) -> None:
    """One batch of ``size`` trials for each of ``sessions`` (e.g. one per sampler seed), all
    simulated in one kernel call; the call's time is shared among them by their runs."""
    from aofstsm.engine.run import simulate_batch

    configs = [s.prepare(size) for s in sessions]
    every = [c for cs in configs for c in cs]
    t0 = time.perf_counter()
    batch = simulate_batch(every, threads=threads) if every else []
    wall = time.perf_counter() - t0
    k = 0
    for s, cs in zip(sessions, configs, strict=True):
        s.finish(batch[k : k + len(cs)], wall * len(cs) / max(len(every), 1))
        k += len(cs)


def evaluate(configs, seeds=tuple(range(100, 110)), *, threads=None):
    """Re-run tuned settings on held-out noise seeds, all in one kernel call.

    ``configs``: a RunConfig, a list of them, or a mapping label → RunConfig (e.g.
    ``apply_params(base, study.best_params)``). Returns one row per config: ``label``,
    ``runs``, ``diverged`` and every metric's mean (over the runs that did not diverge) with
    ``<metric>_std`` beside it.

    A run's seed draws its measurement noise (docs/model.md §3) and nothing else, so a config
    with ``noise.power = 0`` gives the same result on every seed: a UserWarning says so, once per
    call, naming those configs.
    """
    import pandas as pd

    from aofstsm.engine.run import simulate_batch

    if isinstance(configs, RunConfig):
        configs = {"config": configs}
    elif not isinstance(configs, Mapping):
        configs = {f"config {i}": c for i, c in enumerate(configs)}
    seeds = [int(s) for s in seeds]
    runs = [
        (label, validate(c).replace(seed=s, **{"output.timeseries": False}))
        for label, c in configs.items()
        for s in seeds
    ]
    deterministic = [label for label, c in configs.items() if c.noise.power == 0.0]
    if deterministic and len(seeds) > 1:
        warnings.warn(
            f"evaluate: noise.power = 0 for {', '.join(map(repr, deterministic))}: the seeds "
            "draw only the measurement noise, so they cannot change these results (std 0)",
            UserWarning,
            stacklevel=2,
        )
    batch = simulate_batch([c for _, c in runs], threads=threads)
    frame = pd.DataFrame(
        [{"label": label, **r.summary()} for (label, _), r in zip(runs, batch, strict=True)]
    )
    return mean_std(frame, ["label"])


def trials_frame(records: Sequence[dataset.Record], study, obj: ObjectiveConfig):
    """A sweep summary's columns for ``records`` plus ``trial`` and the trial's ``value``(s)."""
    from aofstsm.results.read import _spread_params

    # The columns results.load gives the same rows, the typed parameter columns included.
    frame = _spread_params(dataset.summary_table(list(records)).to_pandas())
    frame.insert(1, "trial", frame["job"].astype("int64"))
    by_number = {t.number: t for t in study.trials}
    names = ["value"] if not obj.multi else [f"value_{i}" for i in range(len(obj.metrics))]
    for k, name in enumerate(names):
        frame[name] = [
            (by_number[n].values[k] if by_number[n].values is not None else np.nan)
            for n in frame["trial"]
        ]
    return frame


# --------------------------------------------------------------------------------------------
# Pareto fronts
# --------------------------------------------------------------------------------------------


def pareto_mask(values: np.ndarray, directions: Sequence[str]) -> np.ndarray:
    """Non-dominated rows of ``values`` (n, m) for the given directions; non-finite rows never
    belong to the front."""
    v = np.asarray(values, dtype=float).copy()
    for j, d in enumerate(directions):
        if d == "maximize":
            v[:, j] = -v[:, j]
    finite = np.all(np.isfinite(v), axis=1)
    mask = np.zeros(len(v), dtype=bool)
    for i in np.flatnonzero(finite):
        others = v[finite]
        dominated = np.any(np.all(others <= v[i], axis=1) & np.any(others < v[i], axis=1))
        mask[i] = not dominated
    return mask


def write_pareto(
    frame,
    metrics: Sequence[str],
    directions: Sequence[str],
    out_dir,
    *,
    name: str = "pareto",
    label: str = "",
    penalty: float | None = None,
):
    """The Pareto front of ``frame``'s feasible rows (``status`` ok, scores below the penalty)
    over ``metrics``: ``<out_dir>/<name>.parquet`` (every row, with ``pareto``) and
    ``<name>.png``. Returns the written paths and the front."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import pyarrow as pa

    out_dir = Path(out_dir)
    frame = frame.copy()
    ok = frame["status"].eq("ok").to_numpy().copy()
    values = frame[list(metrics)].to_numpy(dtype=float).copy()
    if penalty is not None:
        ok &= np.all(np.abs(values) < penalty, axis=1)
    values[~ok] = np.nan
    frame["pareto"] = pareto_mask(values, directions)
    table = pa.Table.from_pandas(frame, preserve_index=False)
    paths = [dataset.write_part(table, out_dir, f"{name}.parquet")]
    front = frame[frame["pareto"]].sort_values(list(metrics)[0])
    fig, ax = plt.subplots(figsize=(5.5, 4))
    ax.scatter(values[:, 0], values[:, 1], s=8, c="0.7", label="trials (feasible)")
    ax.plot(front[metrics[0]], front[metrics[1]], "o-", c="C3", ms=4, label="Pareto front")
    if len(front) and np.all(values[ok] > 0):
        ax.set_xscale("log")
        ax.set_yscale("log")
    elif not len(front):
        ax.text(0.5, 0.5, "no feasible trial", ha="center", transform=ax.transAxes)
    ax.set_xlabel(metrics[0])
    ax.set_ylabel(metrics[1])
    ax.set_title(label or f"{metrics[0]} vs {metrics[1]}")
    ax.legend(fontsize=8)
    fig.tight_layout()
    png = out_dir / f"{name}.png"
    tmp = png.with_name(f".{png.name}.tmp.png")
    fig.savefig(tmp, dpi=200)
    plt.close(fig)
    tmp.replace(png)
    paths.append(png)
    return paths, front


def mean_std(frame: pd.DataFrame, keys: list[str]) -> pd.DataFrame:
    """Per group: every metric's mean and std over seeds, runs and diverged runs."""
    rows = []
    metric_cols = [
        c
        for c in frame.columns
        if c in METRIC_NAMES
        or any(c == f"{m}_j{j}" for m in METRIC_NAMES for j in (1, 2, 3, 4, 5, 6))
    ]
    for key, g in frame.groupby(keys, sort=False):
        row = dict(zip(keys, key if isinstance(key, tuple) else (key,), strict=True))
        row["runs"] = len(g)
        row["diverged"] = int((g["status"] != "ok").sum())
        ok = g[g["status"] == "ok"]
        for c in metric_cols:
            v = ok[c].to_numpy(dtype=float)
            row[c] = float(np.mean(v)) if len(v) else math.nan
            row[f"{c}_std"] = float(np.std(v)) if len(v) else math.nan
        rows.append(row)
    return pd.DataFrame(rows)
