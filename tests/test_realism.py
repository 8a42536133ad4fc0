"""The realism study (aofstsm/study/realism.py, conf/experiment/realism.yaml): its computations
against closed forms and an independent NumPy inverse dynamics, and the study end to end."""

import math

import numpy as np
import pandas as pd
import pytest

from aofstsm.config.tree import RunConfig, TrajectoryConfig
from aofstsm.study import claims as cl
from aofstsm.study import realism

# ----------------------------------------------------------------------------------------------
# The slope fit
# ----------------------------------------------------------------------------------------------

H = np.array([1e-4, 2e-4, 5e-4, 1e-3, 2e-3, 5e-3])


def test_slope_of_an_exact_power_law_is_its_exponent():
    for p in (1.0, 2.0, 0.5):
        fit = realism.fit_slope(H, 3.7 * H**p)
        assert fit["slope"] == pytest.approx(p, abs=1e-10)
        assert fit["intercept"] == pytest.approx(math.log(3.7), abs=1e-8)
        assert fit["ci_low"] == pytest.approx(p, abs=1e-6)
        assert fit["ci_high"] == pytest.approx(p, abs=1e-6)
        assert fit["r2"] == pytest.approx(1.0)


def test_slope_and_interval_match_the_textbook_least_squares():
    rng = np.random.default_rng(3)
    y = 2.0 * H**2 * np.exp(rng.normal(0.0, 0.2, H.size))
    fit = realism.fit_slope(H, y)
    x, ly = np.log(H), np.log(y)
    sxx = np.sum((x - x.mean()) ** 2)
    slope = np.sum((x - x.mean()) * (ly - ly.mean())) / sxx
    resid = ly - (ly.mean() + slope * (x - x.mean()))
    stderr = math.sqrt(np.sum(resid**2) / (H.size - 2) / sxx)
    t975 = 2.7764451051977987  # Student t, 4 degrees of freedom, 0.975 quantile (tables)
    assert fit["slope"] == pytest.approx(slope, rel=1e-10)
    assert fit["ci_high"] - fit["slope"] == pytest.approx(t975 * stderr, rel=1e-8)
    assert fit["slope"] - fit["ci_low"] == pytest.approx(t975 * stderr, rel=1e-8)
    assert fit["ci_low"] < 2.0 < fit["ci_high"]


def test_slope_leaves_out_points_without_a_logarithm():
    y = 5.0 * H**1.5
    y[2] = 0.0
    y[4] = np.nan
    fit = realism.fit_slope(H, y)
    assert fit["n"] == 4 and fit["slope"] == pytest.approx(1.5, abs=1e-10)
    assert math.isnan(realism.fit_slope(H[:2], y[:2])["slope"])


# ----------------------------------------------------------------------------------------------
# Steady-state amplitudes and recovery time
# ----------------------------------------------------------------------------------------------


def test_amplitudes_of_a_held_ramp():
    # s_k = a k h_c held over m = 5 steps of dt: |ds/dt| = |a| exactly, max |s| its last value.
    dt, m, a = 1e-4, 5, -0.3
    t = np.arange(20001) * dt
    k = np.floor(np.arange(t.size) / m)
    s = np.stack([a * k * m * dt, 2.0 * a * k * m * dt], axis=1)
    s_amp, sdot_amp = realism.steady_amplitudes(t, s, m * dt, dt, window=0.5)
    assert sdot_amp == pytest.approx([abs(a), 2 * abs(a)], rel=1e-9)
    assert s_amp == pytest.approx(np.abs(s[-1]), rel=1e-12)


def test_amplitude_of_a_held_sine():
    # Differences of sin over h: max |Δs| / h = 2 A sin(ω h / 2) / h (at a sample where the
    # difference straddles a zero crossing of cos), within the grid's resolution.
    dt, m, A, w = 1e-4, 10, 0.02, 2 * math.pi * 5.0
    h = m * dt
    t = np.arange(40001) * dt
    tk = np.floor(np.arange(t.size) / m) * h
    s = (A * np.sin(w * tk))[:, None]
    s_amp, sdot_amp = realism.steady_amplitudes(t, s, h, dt, window=1.0)
    assert s_amp[0] == pytest.approx(A, rel=1e-3)
    assert sdot_amp[0] == pytest.approx(2 * A * math.sin(w * h / 2) / h, rel=1e-3)


def test_recovery_time_of_an_exponential_decay():
    # |e| = e0 before t_event, e0 + A exp(-(t - t_e) / tau) after: it enters band b e0 at
    # t_e + tau ln(A / ((b - 1) e0)).
    dt, t_event, e0, A, tau, b = 1e-3, 5.0, 1e-3, 0.05, 0.2, 2.0
    t = np.arange(10001) * dt
    e = np.where(t < t_event, e0, e0 + A * np.exp(-(t - t_event) / tau))
    expected = tau * math.log(A / ((b - 1) * e0))
    got = realism.recovery_time(t, e, t_event, b * e0)
    assert abs(got - expected) <= dt
    m = realism.event_metrics(t, np.stack([e, -e], axis=1), t_event, 1.0, b)
    assert m["before"] == pytest.approx([e0, e0])
    assert m["peak"] == pytest.approx([e0 + A, e0 + A])
    assert all(abs(r - expected) <= dt for r in m["recovery"])


def test_recovery_time_never_left_and_never_back():
    t = np.linspace(0.0, 10.0, 1001)
    assert realism.recovery_time(t, np.full_like(t, 1e-3), 5.0, 2e-3) == 0.0
    rising = np.where(t < 5.0, 1e-3, 1e-3 + (t - 5.0))
    assert math.isnan(realism.recovery_time(t, rising, 5.0, 2e-3))
    # An excursion that ends: the first sample after the last one outside the band.
    bump = np.where((t >= 6.0) & (t < 7.0), 1.0, 1e-3)
    assert realism.recovery_time(t, bump, 5.0, 2e-3) == pytest.approx(2.0)


# ----------------------------------------------------------------------------------------------
# Torque limits from the arm
# ----------------------------------------------------------------------------------------------


def _numpy_inverse_dynamics(t, m1, m2, I1, I2, l1, l2, g, dist):
    """τ = M q̈ + C q̇ + G + d of the 2-link arm (docs/model.md §1) along the paper's q_d,
    with the trajectory differentiated by hand here."""
    q1 = 0.5 * np.sin(3 * t) + 0.05 * np.sin(6 * t)
    q2 = -0.2 * np.cos(3 * t) - 0.04 * np.sin(6 * t) - 0.2 * np.cos(6 * t) + 0.4
    dq1 = 1.5 * np.cos(3 * t) + 0.3 * np.cos(6 * t)
    dq2 = 0.6 * np.sin(3 * t) - 0.24 * np.cos(6 * t) + 1.2 * np.sin(6 * t)
    ddq1 = -4.5 * np.sin(3 * t) - 1.8 * np.sin(6 * t)
    ddq2 = 1.8 * np.cos(3 * t) + 1.44 * np.sin(6 * t) + 7.2 * np.cos(6 * t)
    M11 = (m1 + m2) * l1**2 + m2 * l2**2 + 2 * m2 * l1 * l2 * np.cos(q2) + I1
    M12 = m2 * l2**2 + m2 * l1 * l2 * np.cos(q2)
    M22 = m2 * l2**2 + I2
    h = m2 * l1 * l2 * np.sin(q2)
    c1 = -h * (2 * dq1 * dq2 + dq2**2)
    c2 = h * dq1**2
    G1 = (m1 + m2) * g * l1 * np.cos(q1) + m2 * g * l2 * np.cos(q1 + q2)
    G2 = m2 * g * l2 * np.cos(q1 + q2)
    d1 = dist * (0.5 * dq1 + np.sin(3 * q1))
    d2 = dist * (1.3 * dq2 - np.sin(2 * q2))
    tau1 = M11 * ddq1 + M12 * ddq2 + c1 + G1 + d1
    tau2 = M12 * ddq1 + M22 * ddq2 + c2 + G2 + d2
    return np.stack([tau1, tau2], axis=1)


@pytest.mark.parametrize(
    "plant",
    [
        {},
        {"m1": 0.7, "m2": 0.4, "I1": 0.2, "I2": 0.05, "l1": 0.6, "l2": 0.5, "g": 9.0},
        {"disturbance_scale": 0.0},
    ],
)
def test_torque_limit_rule_against_numpy_inverse_dynamics(plant):
    c = RunConfig(trajectory=TrajectoryConfig(kind="paper"), T=3.0, dt=1e-3)
    c = c.replace(**{f"plant.{k}": v for k, v in plant.items()})
    t = np.arange(3001) * 1e-3
    p = c.plant
    tau = _numpy_inverse_dynamics(
        t, p.m1, p.m2, p.I1, p.I2, p.l1, p.l2, p.g, float(p.disturbance_scale)
    )
    np.testing.assert_allclose(realism.inverse_dynamics(c, t), tau, rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(
        realism.torque_limits(c, 2.0), 2.0 * np.abs(tau).max(axis=0), rtol=1e-10
    )


def test_friction_rule_is_fractions_of_the_peak_torque():
    c = RunConfig(trajectory=TrajectoryConfig(kind="paper"), T=3.0, dt=1e-3)
    t = np.arange(3001) * 1e-3
    p = c.plant
    peak = np.abs(_numpy_inverse_dynamics(t, p.m1, p.m2, p.I1, p.I2, p.l1, p.l2, p.g, 1.0)).max(
        axis=0
    )
    # The paper's q̇_d by hand: its top speeds on the grid.
    dq1 = 1.5 * np.cos(3 * t) + 0.3 * np.cos(6 * t)
    dq2 = 0.6 * np.sin(3 * t) - 0.24 * np.cos(6 * t) + 1.2 * np.sin(6 * t)
    speed = np.array([np.abs(dq1).max(), np.abs(dq2).max()])
    f = realism.friction_values(c, {"coulomb": 0.05, "viscous": 0.02, "stribeck": 1.5, "v_s": 0.1})
    np.testing.assert_allclose(f["friction_coulomb"], 0.05 * peak, rtol=1e-10)
    np.testing.assert_allclose(f["friction_viscous"] * speed, 0.02 * peak, rtol=1e-10)
    np.testing.assert_allclose(
        f["friction_stribeck"], [[1.5 * 0.05 * peak[0], 0.1], [1.5 * 0.05 * peak[1], 0.1]]
    )


def test_event_overrides_scale_the_pulse_by_the_limits():
    values = {"tau_max": np.array([10.0, 80.0]), "payload_mass": 0.1}
    ov = realism.event_overrides({"pulse": 0.25, "duration": 0.2}, values, 5.0)
    assert ov == [
        "plant.pulse_amplitude=[2.5,20]",
        "plant.pulse_start=5.0",
        "plant.pulse_duration=0.2",
    ]
    assert realism.event_overrides({"payload": True}, values, 4.0) == [
        "plant.payload_mass=0.1",
        "plant.payload_time=4.0",
    ]


def test_rig_overrides_carry_the_limits_the_rule_gives():
    from aofstsm.study.definitions import study_settings

    settings = study_settings("realism", ["T=2"])
    rig = realism.rig_overrides("realism", settings, ["T=2"])
    (tau,) = [o for o in rig if o.startswith("actuator.tau_max=")]
    values = [float(x) for x in tau.split("=")[1].strip("[]").split(",")]
    expected = realism.torque_limits(realism._config(["experiment=realism", "T=2"]), 2.0)
    np.testing.assert_allclose(values, expected, rtol=1e-5)
    assert "sensor.counts_per_rev=16384" in rig and "sensor.delay=1" in rig


# ----------------------------------------------------------------------------------------------
# The study end to end, with tiny settings
# ----------------------------------------------------------------------------------------------

TINY = [
    "T=1.2",
    "study.samples=3",
    "study.chattering.control_dt=[1.0e-4,2.0e-4,5.0e-4]",
    "study.chattering.T=0.6",
    "study.chattering.window=0.2",
    "study.rig.payload_time=0.6",
    "study.events.time=0.6",
    "study.events.window=0.3",
]


def test_realism_study_end_to_end(tmp_path):
    from aofstsm.study.runner import run_study

    lines = []
    outcome = run_study("realism", TINY, tmp_path, log=lines.append)
    claims = pd.read_parquet(tmp_path / "claims.parquet")
    assert tuple(claims.columns) == cl.COLUMNS
    # One row per rule and comparator: 4 rules x 5 comparators, 2 for the anti-windup.
    assert len(claims) == 22 and set(claims["verdict"]) <= {"holds", "does_not_hold", "undecided"}
    table = pd.read_parquet(tmp_path / "table.parquet")
    assert len(table) == 8 * 3  # 6 + 2 sides (per comparison case), three paired samples each
    amplitudes = pd.read_parquet(tmp_path / "chattering.parquet")
    assert len(amplitudes) == 3 * 3 * 2  # controllers x periods x joints
    slopes = pd.read_parquet(tmp_path / "slopes.parquet")
    assert len(slopes) == 3 * 2 * 3  # controllers x joints x quantities
    # The slopes are those of the amplitudes table (the fit, not a copy of anything).
    g = amplitudes[(amplitudes["controller"] == "STA") & (amplitudes["joint"] == 2)]
    row = slopes[
        (slopes["controller"] == "STA") & (slopes["joint"] == 2) & (slopes["quantity"] == "s_amp")
    ].iloc[0]
    assert row["slope"] == pytest.approx(realism.fit_slope(g["control_dt"], g["s_amp"])["slope"])
    # Levant's orders are asked of the super-twisting laws' s and ds/dt only.
    assert slopes.loc[slopes["controller"] == "boundary-layer SMC", "agrees"].isna().all()
    assert slopes.loc[slopes["quantity"] == "chattering", "agrees"].isna().all()
    assert slopes.loc[slopes["controller"] == "STA", "agrees"].notna().sum() == 4
    for name in ("REPORT.md", "claims.md", "realism_chattering.png", "realism_chattering.pdf"):
        assert (tmp_path / name).is_file(), name
    report = (tmp_path / "REPORT.md").read_text()
    assert "Levant" in report and "actuator.tau_max=" in report
    assert outcome.claims is not None and len(outcome.claims) == 22
    # The closing line counts every run: the chattering sweep, the claims and the events.
    from aofstsm.study.definitions import study_settings

    events = realism._event_runs("realism", study_settings("realism", TINY), TINY)
    assert events and outcome.runs == 3 * 3 + len(table) + len(events)
    assert outcome.diverged is not None and 0 <= outcome.diverged <= outcome.runs


def test_realism_study_refuses_a_bad_value_before_any_run(tmp_path):
    from aofstsm.config.tree import ConfigError
    from aofstsm.study.runner import run_study

    with pytest.raises(ConfigError, match="^control_dt = 0.00015"):
        bad = "study.chattering.control_dt=[1.0e-4,1.5e-4,2.0e-4]"
        run_study("realism", [*TINY, bad], tmp_path)
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize(
    "override, field",
    [
        ("study.chattering.control_dt=[1.0e-4,2.0e-4]", "study.chattering.control_dt"),
        ("study.chattering.window=5.0", "study.chattering.window"),
        ("study.rig.torque_factor=0", "study.rig.torque_factor"),
        ("study.rig.payload_ratio=-1", "study.rig.payload_ratio"),
        ("study.events.band=-2", "study.events.band"),
    ],
)
def test_realism_settings_refused_by_name(override, field, tmp_path):
    from aofstsm.config.tree import ConfigError
    from aofstsm.study.runner import run_study

    with pytest.raises(ConfigError, match=field.replace(".", r"\.")):
        run_study("realism", [*TINY, override], tmp_path)
    assert not any(tmp_path.iterdir())
