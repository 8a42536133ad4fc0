"""The engine under a realistic rig (``conf/experiment/realism.yaml``, ``study.kind: realism``).

Three parts, each from the ``study`` node of the preset (docs/model.md §13):

1. **Chattering against the control period.** Each controller of ``study.chattering`` runs at
   every h_c of ``control_dt`` (plant at ``dt``, state feedback, no noise). Over the last
   ``window`` seconds it measures, per joint, the steady-state amplitude of s (max |s| over the
   recorded s, which is held between control samples) and of ṡ (max |s_k − s_{k−1}| / h_c over
   the control samples s_k = s(k h_c)), and takes the chattering index (model §8) of the run.
   :func:`fit_slope` fits log amplitude = p log h_c + c by least squares
   (``scipy.stats.linregress``) with the t-interval of p. Levant (2003) bounds the
   discrete-time super-twisting's accuracy by s = O(h²) and ṡ = O(h) (:data:`LEVANT_ORDER`).
2. **The claims under a rig.** A limited actuator whose ``tau_max`` per joint is
   ``torque_factor`` × the largest inverse-dynamics torque the paper's trajectory asks of the arm
   (:func:`torque_limits`, from the plant member's own terms), an encoder of ``counts_per_rev``
   counts and a ``delay`` of control samples, plus ``rig.extra``. The comparisons and rules of
   the preset are decided by the claims' machinery (:mod:`aofstsm.study.compare`): the same
   paired samples, bootstrap CIs, Wilcoxon with Holm, the same ``claims.parquet`` columns.
3. **Robustness to events** (``study.events.cases``: name → overrides that make an event happen
   at ``time``): per controller of part 1, on the rig, the error before the event, its peak
   after and the recovery time (:func:`recovery_time`).
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
import pandas as pd

#: The discrete-time orders of the super-twisting's accuracy in the sampling period h (Levant
#: 2003, "Higher-order sliding modes, differentiation and output-feedback control"): |s| <= a h²,
#: |ṡ| <= b h.
LEVANT_ORDER = {"s": 2.0, "sdot": 1.0}
#: A measured order "agrees" with the theory when it lies within this distance of it (the
#: tolerance convergence-order tests use for a method's observed order).
ORDER_TOLERANCE = 0.3


# ----------------------------------------------------------------------------------------------
# Pure computations (tested against closed forms)
# ----------------------------------------------------------------------------------------------


def fit_slope(h, y, confidence: float = 0.95) -> dict:
    """Least-squares fit of log y = p log h + c (``scipy.stats.linregress``).

    Returns ``slope`` p, its ``confidence`` t-interval (``ci_low``, ``ci_high``: p ± t_{n−2}
    stderr), ``intercept`` c, ``r2`` and ``n``. Non-positive or non-finite points are left out
    (they have no logarithm); fewer than three points left give NaN (no interval).
    """
    from scipy import stats

    h = np.asarray(h, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    keep = np.isfinite(h) & np.isfinite(y) & (h > 0) & (y > 0)
    n = int(keep.sum())
    nan = {"slope": math.nan, "ci_low": math.nan, "ci_high": math.nan}
    if n < 3:
        return {**nan, "intercept": math.nan, "r2": math.nan, "n": n}
    fit = stats.linregress(np.log(h[keep]), np.log(y[keep]))
    half = stats.t.ppf(0.5 + confidence / 2, n - 2) * fit.stderr
    return {
        "slope": float(fit.slope),
        "ci_low": float(fit.slope - half),
        "ci_high": float(fit.slope + half),
        "intercept": float(fit.intercept),
        "r2": float(fit.rvalue**2),
        "n": n,
    }


def steady_amplitudes(t, s, h_c: float, dt: float, window: float) -> tuple[np.ndarray, ...]:
    """Per joint: max |s| and max |ṡ| over the last ``window`` seconds of a run.

    ``t`` (K,) and ``s`` (K, n) are the time series at every ``dt`` step (s held between control
    samples, model §13). ṡ is the difference of the control samples s_k = s(k h_c) over h_c.
    """
    t = np.asarray(t)
    s = np.asarray(s)
    m = int(round(h_c / dt))
    start = t[-1] - window
    tail = t >= start - 1e-12 * max(1.0, abs(start))
    s_amp = np.max(np.abs(s[tail]), axis=0)
    sk, tk = s[::m], t[::m]
    rate = np.diff(sk, axis=0) / h_c
    rate_tail = tk[1:] >= start
    sdot_amp = np.max(np.abs(rate[rate_tail]), axis=0)
    return s_amp, sdot_amp


def recovery_time(t, e, t_event: float, bound: float) -> float:
    """Time after ``t_event`` until |e| enters the band ``bound`` for good.

    The first sample time t_r >= t_event after which every later |e| <= ``bound``, minus
    t_event: 0 when |e| never leaves the band after the event, NaN when it is outside the band
    at the last sample (it has not recovered by the end of the run).
    """
    t = np.asarray(t, dtype=np.float64)
    e = np.abs(np.asarray(e, dtype=np.float64))
    after = t >= t_event
    ta, ea = t[after], e[after]
    if ta.size == 0 or ea[-1] > bound:
        return math.nan
    outside = np.flatnonzero(ea > bound)
    if outside.size == 0:
        return 0.0
    return float(ta[outside[-1] + 1] - t_event)


def event_metrics(t, e, t_event: float, window: float, band: float) -> dict:
    """The error around an event, per joint (``e`` (K, n)): ``before`` max |e| over
    [t_event − window, t_event), ``peak`` max |e| after it, and ``recovery`` (s): the
    :func:`recovery_time` into ``band`` × the level before."""
    t = np.asarray(t)
    e = np.asarray(e)
    pre = (t >= t_event - window) & (t < t_event)
    post = t >= t_event
    out = {"before": [], "peak": [], "recovery": []}
    for j in range(e.shape[1]):
        level = float(np.max(np.abs(e[pre, j])))
        out["before"].append(level)
        out["peak"].append(float(np.max(np.abs(e[post, j]))))
        out["recovery"].append(recovery_time(t, e[:, j], t_event, band * level))
    return out


def inverse_dynamics(config, t) -> np.ndarray:
    """τ(t) = M(q_d) q̈_d + C(q_d, q̇_d) q̇_d + G(q_d) + d(q_d, q̇_d) along the run's desired
    trajectory (model §1, eq. 41), shape (len(t), n): the torque that keeps the arm on q_d.

    Evaluated with the plant family's own terms (M and the bias forces,
    :func:`aofstsm.kernels.dynamics.plant_terms`) on the config's parameter row, so every term
    of the plant (its disturbance, its friction) is in it.
    """
    from aofstsm.engine.run import plant_row, trajectory_rows
    from aofstsm.kernels.dynamics import plant_terms, plant_work_length
    from aofstsm.plants import PLANT_KINDS
    from aofstsm.trajectories import desired_trajectory

    n = config.n_joints
    qd, qd_dot, qd_ddot = desired_trajectory(t, config.trajectory.kind, trajectory_rows(config))
    kind = PLANT_KINDS[config.plant.kind]
    p = plant_row(config.plant)
    M = np.empty((n, n))
    bias = np.empty(n)
    work = np.empty(plant_work_length(kind, n))
    tau = np.empty_like(qd)
    for k in range(qd.shape[0]):
        plant_terms(kind, p, qd[k], qd_dot[k], M, bias, work)
        tau[k] = M @ qd_ddot[k] + bias
    return tau


def torque_limits(config, factor: float = 2.0) -> np.ndarray:
    """``factor`` × max over t ∈ [0, T] of |τ_j(t)| (:func:`inverse_dynamics`), per joint, on
    the config's plant and trajectory, sampled every ``dt``."""
    t = np.arange(int(round(config.T / config.dt)) + 1) * config.dt
    return factor * np.max(np.abs(inverse_dynamics(config, t)), axis=0)


# ----------------------------------------------------------------------------------------------
# The study
# ----------------------------------------------------------------------------------------------


def _config(overrides):
    from aofstsm.app.compose import compose, to_run_config
    from aofstsm.config.tree import validate

    return validate(to_run_config(compose(list(overrides))))


def _vector(values) -> str:
    return "[" + ",".join(f"{x:.6g}" for x in values) + "]"


def friction_values(config, rule: dict, peak=None) -> dict[str, object]:
    """Joint friction by a rule of fractions (``study.rig.friction``), per joint j:

    - Coulomb F_c,j = ``coulomb`` × τpeak_j, the peak inverse-dynamics torque
      (:func:`inverse_dynamics` along the config's trajectory);
    - viscous F_v,j = ``viscous`` × τpeak_j / max |q̇_d,j| (the viscous torque at the trajectory's
      top speed is that fraction of the peak);
    - Stribeck F_s,j = ``stribeck`` × F_c,j at the velocity ``v_s`` [rad/s].

    Returns the ``plant.friction_*`` values (docs/model.md §14's friction model).
    """
    from aofstsm.engine.run import trajectory_rows
    from aofstsm.trajectories import desired_trajectory

    t = np.arange(int(round(config.T / config.dt)) + 1) * config.dt
    if peak is None:
        peak = np.max(np.abs(inverse_dynamics(config, t)), axis=0)
    _, qd_dot, _ = desired_trajectory(t, config.trajectory.kind, trajectory_rows(config))
    speed = np.max(np.abs(qd_dot), axis=0)
    coulomb = float(rule.get("coulomb", 0.0)) * peak
    out: dict[str, object] = {
        "friction_coulomb": coulomb,
        "friction_viscous": float(rule.get("viscous", 0.0)) * peak / np.maximum(speed, 1e-12),
    }
    if rule.get("stribeck"):
        v_s = float(rule.get("v_s", 0.1))
        out["friction_stribeck"] = [[float(rule["stribeck"]) * f, v_s] for f in coulomb]
    return out


def rig_values(name: str, settings: dict, overrides=()) -> dict:
    """The numbers of the rig of ``study.rig`` for the paper's run with the study's
    ``overrides``: ``tau_max`` (:func:`torque_limits`), the friction (:func:`friction_values`,
    when ``rig.friction`` is set) and the payload's mass (``rig.payload_ratio`` × the last link's
    mass, when set)."""
    rig = settings.get("rig") or {}
    base = _config([f"experiment={name}", *overrides])
    factor = float(rig.get("torque_factor", 2.0))
    tau_max = torque_limits(base, factor)
    values: dict = {"tau_max": tau_max}
    if rig.get("friction"):
        values["friction"] = friction_values(base, rig["friction"], tau_max / factor)
    if rig.get("payload_ratio"):
        values["payload_mass"] = float(rig["payload_ratio"]) * float(base.plant.m2)
    return values


def _payload(values: dict, at: float) -> list[str]:
    m = values.get("payload_mass")
    return [] if not m else [f"plant.payload_mass={m:.6g}", f"plant.payload_time={at!r}"]


def rig_overrides(name: str, settings: dict, overrides=(), payload: bool = True) -> list[str]:
    """The overrides that make the rig of ``study.rig`` (:func:`rig_values`): the limited
    actuator at ``tau_max``, the encoder of ``counts_per_rev`` with its ``delay``, the friction,
    the payload picked up at ``payload_time`` (unless ``payload`` is false) and ``rig.extra``."""
    rig = settings.get("rig") or {}
    values = rig_values(name, settings, overrides)
    out = [
        "actuator=limited",
        f"actuator.tau_max={_vector(values['tau_max'])}",
        "sensor=encoder",
        f"sensor.counts_per_rev={int(rig.get('counts_per_rev', 2**14))}",
        f"sensor.delay={int(rig.get('delay', 1))}",
    ]
    for key, value in (values.get("friction") or {}).items():
        text = (
            "[" + ",".join(_vector(pair) for pair in value) + "]"
            if key == "friction_stribeck"
            else _vector(value)
        )
        out.append(f"plant.{key}={text}")
    if payload:
        out += _payload(values, float(rig.get("payload_time", 5.0)))
    return [*out, *rig.get("extra", [])]


def event_overrides(event: dict, values: dict, at: float) -> list[str]:
    """The overrides of one event of ``study.events.cases`` at time ``at``: ``{payload: true}``
    picks up the rig's payload; ``{pulse: f, duration: d}`` adds a torque pulse of f × tau_max
    per joint over [at, at + d); ``overrides`` adds its own."""
    out = []
    if event.get("payload"):
        out += _payload(values, at)
    if event.get("pulse"):
        amp = float(event["pulse"]) * np.asarray(values["tau_max"])
        out += [
            f"plant.pulse_amplitude={_vector(amp)}",
            f"plant.pulse_start={at!r}",
            f"plant.pulse_duration={float(event.get('duration', 0.1))!r}",
        ]
    return [*out, *event.get("overrides", [])]


def check_settings(settings: dict) -> None:
    """Refuse a ``study`` node of the realism kind that cannot give its tables, naming the field
    (the runs' own values are refused by the config's validation)."""
    from aofstsm.values import ConfigError

    def positive(field, value):
        if isinstance(value, bool) or not isinstance(value, int | float) or not value > 0:
            raise ConfigError(field, value, "a number > 0")

    spec = settings.get("chattering") or {}
    periods = spec.get("control_dt")
    if not isinstance(periods, list) or len(periods) < 3:
        raise ConfigError(
            "study.chattering.control_dt", periods, "a list of at least three periods (a slope)"
        )
    for field in ("dt", "T", "window"):
        positive(f"study.chattering.{field}", spec.get(field))
    if not spec["window"] <= spec["T"]:
        raise ConfigError(
            "study.chattering.window", spec["window"], f"at most study.chattering.T = {spec['T']}"
        )
    if not spec.get("controllers"):
        raise ConfigError("study.chattering.controllers", spec.get("controllers"), "at least one")
    rig = settings.get("rig") or {}
    positive("study.rig.torque_factor", rig.get("torque_factor", 2.0))
    for key, value in (rig.get("friction") or {}).items():
        if isinstance(value, bool) or not isinstance(value, int | float) or value < 0:
            raise ConfigError(f"study.rig.friction.{key}", value, "a number >= 0")
    ratio = rig.get("payload_ratio", 0.0)
    if isinstance(ratio, bool) or not isinstance(ratio, int | float) or ratio < 0:
        raise ConfigError("study.rig.payload_ratio", ratio, "a number >= 0")
    events = settings.get("events") or {}
    for field in ("window", "band"):
        positive(f"study.events.{field}", events.get(field, 1.0))


def _chattering_runs(name, settings, overrides):
    spec = settings["chattering"]
    runs = []
    for label, ov in spec["controllers"].items():
        for h in spec["control_dt"]:
            full = [
                f"experiment={name}",
                *overrides,
                *spec.get("common", []),
                *ov,
                f"dt={spec['dt']!r}",
                f"control_dt={float(h)!r}",
                f"T={spec['T']!r}",
                "output=full",
            ]
            runs.append((label, float(h), _config(full)))
    return runs


def chattering_tables(runs, results, window: float) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Part 1's tables: one row per controller, h_c and joint (``s_amp``, ``sdot_amp``,
    ``chattering``, ``sliding_violated``: the fraction of the run where super-twisting's
    necessary sliding condition fails, model §6, NaN where it does not apply), and the slopes
    of each quantity against h_c (``slopes``)."""
    from aofstsm.study.tables import sliding_margins

    rows = []
    margins = sliding_margins([config for *_, config in runs])
    for (label, h, config), res, margin in zip(runs, results, margins, strict=True):
        ok = res.status == "ok"
        if ok:
            s_amp, sdot_amp = steady_amplitudes(res.t, res.signal("s"), h, config.dt, window)
        for j in range(config.n_joints):
            rows.append(
                {
                    "controller": label,
                    "kind": config.controller.kind,
                    "control_dt": h,
                    "joint": j + 1,
                    "status": res.status,
                    "s_amp": float(s_amp[j]) if ok else math.nan,
                    "sdot_amp": float(sdot_amp[j]) if ok else math.nan,
                    "chattering": res.metric("chattering", j + 1) if ok else math.nan,
                    "rmse_after": res.metric("rmse_after", j + 1) if ok else math.nan,
                    "sliding_violated": math.nan if margin is None else margin[j],
                }
            )
    table = pd.DataFrame(rows)
    slopes = []
    for (label, joint), g in table.groupby(["controller", "joint"], sort=False):
        for quantity in ("s_amp", "sdot_amp", "chattering"):
            fit = fit_slope(g["control_dt"], g[quantity])
            expected = LEVANT_ORDER.get(quantity.removesuffix("_amp"), math.nan)
            slopes.append(
                {
                    "controller": label,
                    "joint": int(joint),
                    "quantity": quantity,
                    "sliding_violated": float(g["sliding_violated"].max()),
                    **fit,
                    "levant": expected,
                    # Levant's orders are a super-twisting's (a boundary layer has none) and
                    # are of s and ṡ only: elsewhere the question does not arise.
                    "agrees": (
                        bool(abs(fit["slope"] - expected) <= ORDER_TOLERANCE)
                        if math.isfinite(expected) and g["sliding_violated"].notna().all()
                        else None
                    ),
                }
            )
    return table, pd.DataFrame(slopes)


def _claims_part(name, settings, overrides, rig, out, threads, memory_budget, log):
    from aofstsm.config.tree import validate
    from aofstsm.engine.run import simulate_batch
    from aofstsm.study.compare import (
        claim_runs,
        claims_markdown,
        evaluate,
        with_horizon,
        write_claims,
    )
    from aofstsm.study.definitions import StudyRun
    from aofstsm.study.outputs import write_parquet, write_text
    from aofstsm.study.tables import metrics_table

    base = (f"experiment={name}", *overrides, *rig, "output.timeseries=false")
    runs = [StudyRun(*fields) for fields in claim_runs(name, settings, base)]
    configs = [validate(r.config) for r in runs]
    start = time.perf_counter()
    batch = simulate_batch(configs, threads=threads, memory_budget=memory_budget)
    log(
        f"{name}: claims on the rig, {len(runs)} runs in {time.perf_counter() - start:.2f} s "
        f"({sum(r.diverged for r in batch)} diverged)"
    )
    table = metrics_table(name, runs, batch, sliding=False)
    settings = with_horizon(settings, runs)
    frame = evaluate(table, settings, name)
    meta = {"study": name, "overrides": list(overrides), "rig": list(rig)}
    files = [
        write_parquet(table, out / "table.parquet", meta),
        *write_claims(frame, out, meta),
        write_text(claims_markdown(frame), out / "claims.md"),
    ]
    return table, frame, files


def _event_runs(name, settings, overrides):
    spec = settings.get("events") or {}
    if not spec.get("cases"):
        return []
    controllers = settings["chattering"]["controllers"]
    rig = rig_overrides(name, settings, overrides, payload=False)
    values = rig_values(name, settings, overrides)
    at = float(spec.get("time", 5.0))
    runs = []
    for event, case in spec["cases"].items():
        ev = event_overrides(case, values, at)
        for label, ov in controllers.items():
            full = [
                f"experiment={name}",
                *overrides,
                *rig,
                *spec.get("common", []),
                *ov,
                *ev,
                "output=full",
            ]
            runs.append((event, label, _config(full)))
    return runs


def event_table(runs, results, spec: dict) -> pd.DataFrame:
    """Part 3's table: one row per event, controller and joint (``before``, ``peak``,
    ``recovery``)."""
    t_event = float(spec.get("time", 5.0))
    rows = []
    for (event, label, config), res in zip(runs, results, strict=True):
        ok = res.status == "ok"
        if ok:
            m = event_metrics(
                res.t,
                res.signal("e"),
                t_event,
                float(spec.get("window", 1.0)),
                float(spec.get("band", 2.0)),
            )
        for j in range(config.n_joints):
            rows.append(
                {
                    "event": event,
                    "controller": label,
                    "kind": config.controller.kind,
                    "joint": j + 1,
                    "status": res.status,
                    "time": t_event,
                    **{k: (m[k][j] if ok else math.nan) for k in ("before", "peak", "recovery")},
                }
            )
    return pd.DataFrame(rows)


def run(
    name: str,
    settings: dict,
    overrides=(),
    output_dir="results",
    threads=None,
    log=print,
    before_compile=None,
    memory_budget=None,
):
    """Run the realism study into ``output_dir``: ``chattering.parquet``, ``slopes.parquet``,
    the claims' files on the rig (``table.parquet``, ``claims.parquet``,
    ``claims_detail.parquet``, ``claims.md``), ``events.parquet``, the figures and
    ``REPORT.md``. Every run of every part is validated before the first one starts."""
    from aofstsm.engine.run import simulate_batch
    from aofstsm.study import realism_figures as rf
    from aofstsm.study.compare import claim_runs
    from aofstsm.study.outputs import StudyOutcome, write_parquet, write_text

    check_settings(settings)
    out = Path(output_dir)
    start = time.perf_counter()
    chat_runs = _chattering_runs(name, settings, overrides)
    rig = rig_overrides(name, settings, overrides)
    ev_runs = _event_runs(name, settings, overrides)
    claim_configs = [
        f[3] for f in claim_runs(name, settings, (f"experiment={name}", *overrides, *rig))
    ]
    if before_compile is not None:
        before_compile([c for _, _, c in chat_runs] + claim_configs + [c for *_, c in ev_runs])

    spec = settings["chattering"]
    t0 = time.perf_counter()
    chat = simulate_batch([c for *_, c in chat_runs], threads=threads, memory_budget=memory_budget)
    log(f"{name}: chattering, {len(chat_runs)} runs in {time.perf_counter() - t0:.2f} s")
    amplitudes, slopes = chattering_tables(chat_runs, chat, float(spec["window"]))
    meta = {"study": name, "overrides": list(overrides)}
    files = [
        write_parquet(amplitudes, out / "chattering.parquet", meta),
        write_parquet(slopes, out / "slopes.parquet", meta),
    ]
    files += rf.chattering_figure(amplitudes, slopes, out / f"{name}_chattering")

    table, claims, claim_files = _claims_part(
        name, settings, overrides, rig, out, threads, memory_budget, log
    )
    files += claim_files

    events, ev = pd.DataFrame(), []
    if ev_runs:
        t0 = time.perf_counter()
        ev = simulate_batch([c for *_, c in ev_runs], threads=threads, memory_budget=memory_budget)
        log(f"{name}: events, {len(ev_runs)} runs in {time.perf_counter() - t0:.2f} s")
        events = event_table(ev_runs, ev, settings.get("events") or {})
        files.append(write_parquet(events, out / "events.parquet", meta))
        files += rf.events_figure(ev_runs, list(ev), settings["events"], out / f"{name}_events")

    pngs = {p.stem: p.relative_to(out).as_posix() for p in files if p.suffix == ".png"}
    command = " ".join(["aofstsm", f"experiment={name}", *overrides])
    text = report(
        amplitudes, slopes, claims, events, rig, command, time.perf_counter() - start, pngs
    )
    files.append(write_text(text, out / "REPORT.md"))
    diverged = sum(r.diverged for r in (*chat, *ev)) + int((table["status"] != "ok").sum())
    outcome = StudyOutcome(
        name, table, files, runs=len(chat_runs) + len(table) + len(ev_runs), diverged=diverged
    )
    outcome.claims = claims
    return outcome


# ----------------------------------------------------------------------------------------------
# The report
# ----------------------------------------------------------------------------------------------


def report(amplitudes, slopes, claims, events, rig, command, wall, pngs) -> str:
    """The study's ``REPORT.md``: the slopes against Levant's orders, the rig, its claims and
    the events."""
    from aofstsm.study.compare import _g, claims_markdown
    from aofstsm.study.tables import markdown_table

    sl = slopes.copy()
    sl["slope (95 % CI)"] = [
        f"{_g(r.slope)} [{_g(r.ci_low)}, {_g(r.ci_high)}]" for r in sl.itertuples()
    ]
    sl = sl[
        [
            "controller",
            "joint",
            "quantity",
            "slope (95 % CI)",
            "r2",
            "levant",
            "agrees",
            "sliding_violated",
        ]
    ]
    parts = [
        "# The engine under a realistic rig",
        "",
        f"Command: `{command}` ({wall:.0f} s wall).",
        "",
        "## 1. Chattering against the control period",
        "",
        "Steady-state amplitudes over the last seconds of each run (state feedback, no noise): "
        "max |s| of the recorded s, max |s_k − s_{k−1}| / h_c over the control samples for ṡ, "
        "and the chattering index (docs/model.md §8). Slopes are least-squares fits in log-log "
        "with their 95 % t-interval (scipy.stats.linregress). Levant (2003): the discrete-time "
        f"super-twisting keeps s = O(h²), ṡ = O(h); `agrees`: |slope − order| <= "
        f"{ORDER_TOLERANCE}. The orders are those of a super-twisting in its sliding mode: "
        "`sliding_violated` is the fraction of the run where its necessary condition "
        "|dη_eq/dt| <= k2 fails (docs/model.md §6; 0: it can slide throughout; – for the "
        "boundary layer, which is not a super-twisting).",
        "",
        markdown_table(sl),
        "",
    ]
    if "realism_chattering" in pngs:
        parts += [f"![chattering against h_c]({pngs['realism_chattering']})", ""]
    parts += [
        "## 2. The claims on the rig",
        "",
        "Rig overrides: " + ", ".join(f"`{o}`" for o in rig) + ".",
        "",
        claims_markdown(claims),
        "",
    ]
    if len(events):
        parts += [
            "## 3. Robustness to events",
            "",
            "before: max |e| over the window before the event; peak: max |e| after it; "
            "recovery: the time after the event until |e| stays within band × before (NaN: "
            "not by the end of the run).",
            "",
            markdown_table(events.drop(columns=["status", "kind"])),
            "",
        ]
        if "realism_events" in pngs:
            parts += [f"![events]({pngs['realism_events']})", ""]
    return "\n".join(parts)
