"""The app-level tuning objective: which metric(s) a trial scores, and how failures score.

``objective`` is a block of the app config (``conf/config.yaml``), read by the task function,
the batch launcher and :func:`aofstsm.tuning.search.tune`:

``metric``
    A summary column of one run (``docs/model.md §8``): overall (``rmse_after``) or per joint
    (``rmse_after_j2``, 1-based), or a list of them for a multi-objective study.
``direction``
    ``minimize`` / ``maximize``, or a list as long as ``metric``.
``seeds``
    null: the run's own ``seed``. A list of noise seeds: each trial is simulated once per seed
    (in the same kernel call as the rest of its batch) and scored by ``aggregate``.
``aggregate``
    ``mean``, or ``mean_std``: mean + ``k`` · std over the seeds (std with ``ddof = 0``), the
    robust score of a minimised metric (mean − k · std when maximising).
``torque_limit``
    null, or a peak-torque bound [N·m] (the ``peak_torque`` metric, max over joints).
``chattering_limit``
    null, or a bound [N·m] on ``chattering_hf`` (the RMS of the applied torque through a
    2nd-order Butterworth high-pass at ``metrics.chattering_cutoff``, docs/model.md §8, overall):
    a tracking objective that chattering above the bound cannot win.
``penalty``
    The penalty scale p > 0 (default 1e6, above any finite metric of a tracking run).

Scores of one run, for a minimised metric (a maximised one gets the negated penalty):

=========================================  ============================================
run                                        score
=========================================  ============================================
ok, peak torque within the limit           the metric
ok, peak torque P over the limit P_max     p · (1 + min(P / P_max − 1, 1)), in (p, 2p]
ok, chattering_hf C over its limit C_max   p · (1 + min(C / C_max − 1, 1)), in (p, 2p]
                                           (the larger of the two where both are over; a
                                           NaN chattering_hf, dt too coarse, counts as over)
ok but the metric is not finite            2p (e.g. ``convergence_time`` of a run that
                                           never converges)
diverged at t_stop                         p · (3 − t_stop / T), in (2p, 3p]: later is better
invalid (composition or validation)        3p
=========================================  ============================================

so every failure scores worse than every feasible run, and the bands keep an order a sampler
can follow (over the limit < diverged late < diverged early). Optuna is told these numbers;
no trial is reported failed, so a study never stops on a bad trial.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from aofstsm import metrics as met
from aofstsm.config.tree import ConfigError

DIRECTIONS = ("minimize", "maximize")
AGGREGATES = ("mean", "mean_std")


@dataclass
class ObjectiveConfig:
    """The ``objective`` block (see the module docstring); also the Hydra schema node."""

    metric: Any = "rmse_after"
    direction: Any = "minimize"
    seeds: Any = None
    aggregate: str = "mean"
    k: float = 1.0
    torque_limit: Any = None
    penalty: float = 1.0e6
    chattering_limit: Any = None

    @property
    def metrics(self) -> list[str]:
        return [self.metric] if isinstance(self.metric, str) else list(self.metric)

    @property
    def directions(self) -> list[str]:
        if isinstance(self.direction, str):
            return [self.direction] * len(self.metrics)
        return list(self.direction)

    @property
    def multi(self) -> bool:
        return not isinstance(self.metric, str)

    @property
    def active(self) -> bool:
        return self.metric is not None


def _metric_ok(name: str) -> bool:
    if name in met.METRIC_NAMES:
        return True
    base, _, joint = name.rpartition("_j")
    return base in met.METRIC_NAMES and joint.isdigit() and int(joint) >= 1


def from_app(data: Mapping | ObjectiveConfig | None) -> ObjectiveConfig:
    """The validated objective of an app config's ``objective`` node (None: the defaults).

    Raises :class:`aofstsm.config.tree.ConfigError` naming ``objective.<key>``.
    """
    if isinstance(data, ObjectiveConfig):
        obj = data
    else:
        data = dict(data or {})
        unknown = set(data) - set(ObjectiveConfig.__dataclass_fields__)
        if unknown:
            key = sorted(unknown)[0]
            raise ConfigError(f"objective.{key}", data[key], "not a key of objective")
        obj = ObjectiveConfig(**data)
    if obj.metric is None:
        return obj
    names = obj.metrics
    if not names or not all(isinstance(m, str) and _metric_ok(m) for m in names):
        raise ConfigError(
            "objective.metric",
            obj.metric,
            f"a metric name or a list of them: one of {list(met.METRIC_NAMES)}, overall, or "
            "with _j<joint> (1-based) for one joint, e.g. rmse_after_j2",
        )
    dirs = obj.directions
    if len(dirs) != len(names) or any(d not in DIRECTIONS for d in dirs):
        raise ConfigError(
            "objective.direction",
            obj.direction,
            f"one of {list(DIRECTIONS)}, or a list of them as long as objective.metric",
        )
    if obj.seeds is not None:
        seeds = list(obj.seeds) if isinstance(obj.seeds, Sequence) else None
        if not seeds or not all(isinstance(s, int) and not isinstance(s, bool) for s in seeds):
            raise ConfigError("objective.seeds", obj.seeds, "null or a non-empty list of ints")
        if len(set(seeds)) != len(seeds):
            raise ConfigError("objective.seeds", obj.seeds, "distinct seeds")
    if obj.aggregate not in AGGREGATES:
        raise ConfigError("objective.aggregate", obj.aggregate, f"one of {list(AGGREGATES)}")
    if not (isinstance(obj.k, (int, float)) and math.isfinite(obj.k) and obj.k >= 0):
        raise ConfigError("objective.k", obj.k, "a finite number >= 0")
    lim = obj.torque_limit
    if lim is not None and not (
        isinstance(lim, (int, float))
        and not isinstance(lim, bool)
        and math.isfinite(lim)
        and lim > 0
    ):
        raise ConfigError("objective.torque_limit", lim, "null or a finite number > 0 [N·m]")
    lim = obj.chattering_limit
    if lim is not None and not (
        isinstance(lim, (int, float))
        and not isinstance(lim, bool)
        and math.isfinite(lim)
        and lim > 0
    ):
        raise ConfigError(
            "objective.chattering_limit", lim, "null or a finite number > 0 [N·m] (chattering_hf)"
        )
    if not (
        isinstance(obj.penalty, (int, float)) and math.isfinite(obj.penalty) and obj.penalty > 0
    ):
        raise ConfigError("objective.penalty", obj.penalty, "a finite number > 0")
    return obj


def from_app_or_default(data) -> ObjectiveConfig:
    """:func:`from_app`, or the defaults when the block itself is invalid (scoring a refused
    trial must not fail a second time)."""
    try:
        return from_app(data)
    except (ConfigError, TypeError):
        return ObjectiveConfig()


#: Hydra sweepers that only enumerate jobs (an invalid job fails them, exit status 1).
_ENUMERATING = ("BasicSweeper", "BatchSweeper")


def optimizing(sweeper_cfg) -> bool:
    """Whether ``hydra.sweeper`` is an optimising sweeper (Optuna, ...) that needs every job
    to return a score: True unless it is Hydra's basic sweeper or aofstsm's batch sweeper."""
    target = str((sweeper_cfg or {}).get("_target_", ""))
    return bool(target) and not target.endswith(_ENUMERATING)


def seeds_of(obj: ObjectiveConfig, seed: int) -> list[int]:
    """The seeds one trial is simulated with."""
    return [int(seed)] if obj.seeds is None else [int(s) for s in obj.seeds]


def run_score(row: Mapping, obj: ObjectiveConfig, T: float) -> list[float]:
    """Scores of one run's summary row (``status``, ``t_stop``, metrics) per objective."""
    p = float(obj.penalty)
    out = []
    for name, direction in zip(obj.metrics, obj.directions, strict=True):
        sign = 1.0 if direction == "minimize" else -1.0
        status = row.get("status")
        if status == "diverged":
            out.append(sign * p * (3.0 - float(row["t_stop"]) / T))
            continue
        if status != "ok":
            out.append(sign * 3.0 * p)
            continue
        value = row.get(name)
        if value is None:
            raise KeyError(f"objective.metric {name!r}: no such column in the run's row")
        value = float(value)
        peak = float(row.get("peak_torque", 0.0))
        over = 0.0  # how far over its limit the worse bound is (0: within both)
        if obj.torque_limit is not None and peak > obj.torque_limit:
            over = peak / obj.torque_limit - 1.0
        if obj.chattering_limit is not None:
            hf = float(row.get("chattering_hf", math.nan))
            if not hf <= obj.chattering_limit:  # NaN counts as over (1: the band's top)
                over = max(over, hf / obj.chattering_limit - 1.0 if math.isfinite(hf) else 1.0)
        if over > 0.0:
            out.append(sign * p * (1.0 + min(over, 1.0)))
        elif not math.isfinite(value):
            out.append(sign * 2.0 * p)
        else:
            out.append(value)
    return out


def score(rows: Sequence[Mapping], obj: ObjectiveConfig, T: float) -> float | list[float]:
    """One trial's score from the rows of its seeds: a float, or a list (multi-objective)."""
    per_run = np.array([run_score(r, obj, T) for r in rows], dtype=float)
    mean = per_run.mean(axis=0)
    if obj.aggregate == "mean_std" and len(rows) > 1:
        sign = np.array([1.0 if d == "minimize" else -1.0 for d in obj.directions])
        mean = mean + sign * obj.k * per_run.std(axis=0)
    values = [float(v) for v in mean]
    return values if obj.multi else values[0]


def invalid_score(obj: ObjectiveConfig) -> float | list[float]:
    """The score of a trial whose config was refused (3p, signed by direction)."""
    return score([{"status": "invalid"}], obj, 1.0)


def row_of(result) -> dict:
    """A result's scoring row (status, t_stop, overall and per-joint metrics)."""
    return result.summary()
