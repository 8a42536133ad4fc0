"""Evidence that a tuning budget suffices and that tuned gains generalise.

The functions the tuned comparison (:mod:`aofstsm.study.comparison`) reports with, each small
enough to check against a closed form (``tests/test_tuning_convergence.py``):

- :func:`best_so_far` and :func:`curve_band`: the best score after each trial, per sampler seed,
  and its median and band over the seeds;
- :func:`plateau`: the budget's stopping rule, stated once (:data:`PLATEAU_RULE`), and
  :func:`until_plateau`: the adaptive budget it drives (batches added until it holds or a cap);
- :func:`hypervolume_2d` and :func:`dominance`: two-objective Pareto fronts, both minimised;
- :func:`torque_limits`: the in-loop saturation of each joint from the arm and its trajectory;
- :func:`generalisation_gap`: tuned set against a held-out split, with a bootstrap CI.
"""

from __future__ import annotations

import importlib
import math
from collections.abc import Sequence

import numpy as np

#: Fraction of the budget the plateau looks back over, and the relative improvement it allows.
PLATEAU_TAIL = 0.25
PLATEAU_TOL = 0.01
PLATEAU_RULE = (
    "the median best-so-far score over sampler seeds improves by less than "
    f"{100 * PLATEAU_TOL:g} % (relative) over the last {100 * PLATEAU_TAIL:g} % of the trials"
)


def best_so_far(values: Sequence[float], direction: str = "minimize") -> np.ndarray:
    """Best score after each trial, in trial order (``values[i]`` is trial i's score).

    A non-finite score (a refused or unscored trial) never becomes the best; before the first
    finite score the curve is NaN.
    """
    v = np.asarray(values, dtype=float)
    if direction not in ("minimize", "maximize"):
        raise ValueError(f"direction {direction!r}: 'minimize' or 'maximize'")
    sign = 1.0 if direction == "minimize" else -1.0
    w = np.where(np.isfinite(v), sign * v, np.inf)
    out = np.minimum.accumulate(w) if len(w) else w
    out = np.where(np.isfinite(out), sign * out, np.nan)
    return out


def curve_band(curves: np.ndarray, q: tuple[float, float] = (0.0, 1.0)) -> dict:
    """Median and band (quantiles ``q``, default min–max) over sampler seeds of best-so-far
    curves, ``curves`` of shape (seeds, trials)."""
    c = np.asarray(curves, dtype=float)
    return {
        "median": np.nanmedian(c, axis=0),
        "low": np.nanquantile(c, q[0], axis=0),
        "high": np.nanquantile(c, q[1], axis=0),
    }


def plateau(
    curve: Sequence[float], tail: float = PLATEAU_TAIL, tol: float = PLATEAU_TOL
) -> tuple[bool, float]:
    """Whether a (median) best-so-far curve of a minimised score has reached a plateau.

    The relative improvement over the last ``tail`` of the trials is
    ``(b[k] − b[−1]) / |b[k]|`` with ``k = n − ceil(tail · n) − 1`` (the best before the tail
    began); the plateau holds when it is below ``tol``. Returns (plateau, improvement); a
    curve with no finite value before the tail has no plateau (improvement NaN).
    """
    b = np.asarray(curve, dtype=float)
    n = len(b)
    k = n - math.ceil(tail * n) - 1
    if n < 2 or k < 0 or not (math.isfinite(b[k]) and math.isfinite(b[-1])):
        return False, math.nan
    if b[k] == 0.0:
        return bool(b[-1] == 0.0), 0.0 if b[-1] == 0.0 else math.inf
    improvement = float((b[k] - b[-1]) / abs(b[k]))
    return bool(improvement < tol), improvement


def until_plateau(
    advance,
    *,
    start: int,
    step: int,
    cap: int,
    tail: float = PLATEAU_TAIL,
    tol: float = PLATEAU_TOL,
) -> dict:
    """The adaptive budget: trials are added until the plateau rule holds or the cap is reached.

    ``advance(n)`` runs ``n`` more trials of every sampler seed and returns each seed's scores so
    far, in trial order (a minimised score, one list per seed, all of the same length). Every
    seed first runs ``start`` trials; then, while :func:`plateau` does not hold on the median
    over seeds of their best-so-far curves (:func:`best_so_far`, :func:`curve_band`) and fewer
    than ``cap`` trials ran, ``step`` more (fewer at the cap). The rule is checked only after a
    whole step, so it never stops mid-batch.

    Returns ``trials`` (per seed), ``plateau`` (whether the rule held when it stopped),
    ``improvement`` (the rule's relative improvement then), ``capped`` (stopped by the cap
    without a plateau), ``steps`` (calls of ``advance``) and ``values`` (the last scores).
    """
    for name, v in (("start", start), ("step", step), ("cap", cap)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
            raise ValueError(f"{name} {v!r}: an int >= 1")
    if cap < start:
        raise ValueError(f"cap {cap!r}: at least start ({start})")
    done, steps = int(start), 1
    values = advance(done)
    while True:
        lengths = {len(v) for v in values}
        if lengths != {done}:
            raise ValueError(f"advance returned {sorted(lengths)} scores per seed, not {done}")
        median = curve_band(np.array([best_so_far(v) for v in values]))["median"]
        flat, improvement = plateau(median, tail, tol)
        if flat or done >= cap:
            break
        n = min(int(step), int(cap) - done)
        values = advance(n)
        done, steps = done + n, steps + 1
    return {
        "trials": done,
        "plateau": flat,
        "improvement": improvement,
        "capped": not flat,
        "steps": steps,
        "values": values,
    }


def hypervolume_2d(points: np.ndarray, reference: Sequence[float]) -> float:
    """Area dominated by ``points`` (n, 2), both objectives minimised, bounded by ``reference``.

    Points that do not strictly dominate the reference, or are not finite, add nothing. Sorted
    by the first objective, each non-dominated point adds the rectangle between it, the next
    point's first coordinate (or the reference) and the reference's second.
    """
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    r = np.asarray(reference, dtype=float)
    p = p[np.all(np.isfinite(p), axis=1) & np.all(p < r, axis=1)]
    if not len(p):
        return 0.0
    p = p[np.lexsort((p[:, 1], p[:, 0]))]
    area, best_y = 0.0, r[1]
    for x, y in p:
        if y < best_y:
            area += (r[0] - x) * (best_y - y)
            best_y = y
    return float(area)


def dominated_share(a: np.ndarray, b: np.ndarray) -> float:
    """Share of the points of front ``b`` (n, 2) that some point of ``a`` dominates (minimise);
    NaN for an empty ``b``."""
    a = np.asarray(a, dtype=float).reshape(-1, 2)
    b = np.asarray(b, dtype=float).reshape(-1, 2)
    if not len(b):
        return math.nan
    if not len(a):
        return 0.0
    hit = [bool(np.any(np.all(a <= p, axis=1) & np.any(a < p, axis=1))) for p in b]
    return float(np.mean(hit))


def torque_limits(config, factor: float = 2.0, samples: int = 2001) -> tuple[float, ...]:
    """Per-joint saturation from the arm: ``factor`` × max over the trajectory of
    |M(q_d) q̈_d + C(q_d, q̇_d) q̇_d + G(q_d)| (docs/model.md §1, the torque that tracks q_d
    exactly on the nominal plant, without disturbance or friction), at ``samples`` instants
    evenly over [0, T].

    ``config`` is a :class:`~aofstsm.config.tree.RunConfig`; its plant and trajectory set the
    answer, so a perturbed plant or another trajectory gets its own limits.
    """
    from aofstsm.engine import plant_api
    from aofstsm.trajectories import TRAJECTORY_KINDS, desired

    if not (isinstance(factor, (int, float)) and math.isfinite(factor) and factor > 0):
        raise ValueError(f"factor {factor!r}: a finite number > 0")
    n = config.n_joints
    kind = config.trajectory.kind
    module = importlib.import_module(f"aofstsm.trajectories.{kind}")
    params = np.ascontiguousarray(module.pack(config.trajectory, n), dtype=np.float64)
    qd, qd_dot, qd_ddot = np.empty(n), np.empty(n), np.empty(n)
    peak = np.zeros(n)
    for t in np.linspace(0.0, float(config.T), int(samples)):
        desired(TRAJECTORY_KINDS[kind], float(t), params, qd, qd_dot, qd_ddot)
        tau = (
            plant_api.mass_matrix(qd, config.plant) @ qd_ddot
            + plant_api.coriolis_times_qdot(qd, qd_dot, config.plant)
            + plant_api.gravity(qd, config.plant)
        )
        peak = np.maximum(peak, np.abs(tau))
    return tuple(float(factor * x) for x in peak)


def generalisation_gap(
    tuned: Sequence[float],
    heldout: Sequence[float],
    *,
    confidence: float = 0.95,
    n_resamples: int = 2000,
    seed: int = 0,
) -> dict:
    """The generalisation gap of a minimised metric: ``mean(heldout) / mean(tuned)`` (> 1: worse
    on the held-out split), with a percentile bootstrap CI over both samples resampled
    independently (``scipy.stats.bootstrap``; they are different runs, not pairs).

    With one tuned value (a noise-free case, whose tuning condition is one run) only the
    held-out sample is resampled. Non-finite values (diverged runs) are dropped and counted in
    ``failed_tuned`` / ``failed_heldout``; a side with no finite value gives a NaN gap.
    """
    from scipy import stats

    a = np.asarray(tuned, dtype=float)
    b = np.asarray(heldout, dtype=float)
    fa, fb = int(np.sum(~np.isfinite(a))), int(np.sum(~np.isfinite(b)))
    a, b = a[np.isfinite(a)], b[np.isfinite(b)]
    out = {
        "gap": math.nan,
        "ci_low": math.nan,
        "ci_high": math.nan,
        "n_tuned": len(a),
        "n_heldout": len(b),
        "failed_tuned": fa,
        "failed_heldout": fb,
    }
    if not (len(a) and len(b)) or np.mean(a) == 0.0:
        return out
    out["gap"] = float(np.mean(b) / np.mean(a))
    if len(b) < 2 or (np.ptp(a) == 0.0 and np.ptp(b) == 0.0):
        out["ci_low"] = out["ci_high"] = out["gap"]  # no spread: the CI is the point
        return out
    rng = np.random.default_rng(seed)
    kw = dict(
        vectorized=True,
        confidence_level=confidence,
        n_resamples=n_resamples,
        method="percentile",
        random_state=rng,
    )
    if len(a) < 2:  # one tuned run (a noise-free case): only the held-out side varies
        a0 = float(a[0])
        res = stats.bootstrap((b,), lambda y, axis=-1: np.mean(y, axis=axis) / a0, **kw)
    else:

        def ratio(x, y, axis=-1):
            return np.mean(y, axis=axis) / np.mean(x, axis=axis)

        res = stats.bootstrap((a, b), ratio, paired=False, **kw)
    out["ci_low"] = float(res.confidence_interval.low)
    out["ci_high"] = float(res.confidence_interval.high)
    return out


def mean_ci(
    values: Sequence[float], *, confidence: float = 0.95, n_resamples: int = 2000, seed: int = 0
) -> tuple[float, float, float]:
    """Mean of ``values`` (e.g. one hypervolume per sampler seed) and its percentile bootstrap
    CI; NaN without a finite value, the point itself without spread."""
    from scipy import stats

    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if not len(v):
        return math.nan, math.nan, math.nan
    m = float(np.mean(v))
    if len(v) < 2 or np.ptp(v) == 0.0:
        return m, m, m
    res = stats.bootstrap(
        (v,),
        np.mean,
        confidence_level=confidence,
        n_resamples=n_resamples,
        method="percentile",
        random_state=np.random.default_rng(seed),
    )
    return m, float(res.confidence_interval.low), float(res.confidence_interval.high)
