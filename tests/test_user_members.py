"""Members written outside the package (``tests/user_members/``): a controller, a trajectory, a
plant and an observer run through the Python API, the CLI, a ``--multirun`` (the batch
launcher), load from Numba's cache in a second process, and recompile when their file changes;
the plant and the observer match a NumPy reference of the same closed loop."""

import math
import os
import pathlib
import shutil
import subprocess
import sys

import numpy as np
import pytest

import aofstsm
from aofstsm import RunConfig, family
from aofstsm.config.tree import ConfigError
from aofstsm.results.read import load

TESTS = pathlib.Path(__file__).parent
MEMBERS = TESTS / "user_members"
KP, KD, N = 400.0, 40.0, (0.5, 5.0)
OFFSET, AMP, OMEGA = (0.0, 0.2), 0.3, 2.0


def user_config(**changes):
    return RunConfig(T=0.5).replace(
        **{
            "controller.kind": "user_members.pd_joint",
            "controller.params": {"kp": KP, "kd": KD, "N": N},
            "trajectory.kind": "user_members.wave",
            "trajectory.params": {"offset": OFFSET, "amplitude": AMP, "omega": OMEGA},
            **changes,
        }
    )


@pytest.fixture
def on_path(monkeypatch):
    monkeypatch.syspath_prepend(str(TESTS))


def test_user_members_through_the_api_match_their_closed_form(on_path):
    r = aofstsm.simulate(user_config(T=1.5))
    assert r.status == "ok"
    t = r.t[:, None]
    offset = np.array(OFFSET)
    np.testing.assert_allclose(r.signal("q_d"), offset + AMP * np.sin(OMEGA * t), atol=1e-14)
    qd_dot = AMP * OMEGA * np.cos(OMEGA * t)
    qd_ddot = -AMP * OMEGA**2 * np.sin(OMEGA * t)
    e = r.signal("q") - r.signal("q_d")
    edot = r.signal("qdot") - qd_dot
    np.testing.assert_allclose(
        r.signal("tau"), np.array(N) * (qd_ddot - KP * e - KD * edot), rtol=1e-9, atol=1e-9
    )
    assert r.metric("rmse_after", joint=1) < 0.02  # PD with feedforward tracks


def test_user_members_in_a_batch_and_registered_names(on_path):
    family.register("controller", "pd_joint", "user_members.pd_joint")
    batch = aofstsm.simulate_batch(
        [
            user_config(**{"controller.kind": "pd_joint", "controller.params": {"kp": kp}})
            for kp in (100.0, 400.0)
        ]
    )
    assert [r.status for r in batch] == ["ok", "ok"]
    # a stiffer loop tracks tighter
    assert batch[1].metric("rmse") < batch[0].metric("rmse")


def test_user_member_parameters_are_validated_from_their_declaration(on_path):
    with pytest.raises(ConfigError, match=r"controller.params.kp = -1.0 is not allowed"):
        aofstsm.validate(user_config(**{"controller.params": {"kp": -1.0}}))
    with pytest.raises(ConfigError, match=r"controller.params.kq .*unknown parameter"):
        aofstsm.validate(user_config(**{"controller.params": {"kq": 1.0}}))
    with pytest.raises(ConfigError, match=r"controller.kind = 'user_members.nope'"):
        aofstsm.validate(user_config(**{"controller.kind": "user_members.nope"}))
    with pytest.raises(ConfigError, match=r"controller.params.kp .*unknown parameter"):
        aofstsm.validate(RunConfig().replace(**{"controller.params": {"kp": 1.0}}))


def _cli(args, src, cache, cwd):
    env = dict(
        os.environ,
        PYTHONPATH=os.pathsep.join([str(src), os.environ.get("PYTHONPATH", "")]),
        NUMBA_CACHE_DIR=str(cache),
        AOFSTSM_KERNEL_DIR=str(cache / "kernels"),
        MPLBACKEND="Agg",
    )
    search = f"hydra.searchpath=[file://{src / 'user_members' / 'conf'}]"
    out = subprocess.run(
        [sys.executable, "-m", "aofstsm", *args, search],
        capture_output=True,
        text=True,
        env=env,
        cwd=cwd,
        timeout=900,
    )
    assert out.returncode == 0, out.stdout + out.stderr
    return out.stdout


def test_cli_multirun_and_a_second_process_loads_from_the_cache(tmp_path):
    src = tmp_path / "src"
    shutil.copytree(MEMBERS, src / "user_members", ignore=shutil.ignore_patterns("__pycache__"))
    cache = tmp_path / "cache"
    run = ["controller=pd_joint", "trajectory=wave", "T=0.3"]
    first = _cli([*run, f"hydra.run.dir={tmp_path / 'r1'}"], src, cache, tmp_path)
    assert "(compiled)" in first and "user_members.pd_joint" in first
    second = _cli([*run, f"hydra.run.dir={tmp_path / 'r2'}"], src, cache, tmp_path)
    assert "(cache)" in second  # a new process: no compilation
    sweep = tmp_path / "sweep"
    _cli(
        ["-m", *run, "controller.params.kp=100,400", f"hydra.sweep.dir={sweep}"],
        src,
        cache,
        tmp_path,
    )
    df = load(sweep).sort_values("controller.params.kp")
    assert list(df["status"]) == ["ok", "ok"]
    assert list(df["controller.params.kp"]) == [100.0, 400.0]
    assert df["rmse"].iloc[1] < df["rmse"].iloc[0]

    # An edit to the member's file is noticed: a new kernel, compiled, with the new law.
    path = src / "user_members" / "pd_joint.py"
    path.write_text(path.read_text().replace("return p[2] * (", "return 0.5 * p[2] * ("))
    edited = _cli([*run, f"hydra.run.dir={tmp_path / 'r3'}"], src, cache, tmp_path)
    assert "(compiled)" in edited
    rmse = [
        float(line.split()[-1])
        for text in (second, edited)
        for line in text.splitlines()
        if line.startswith("rmse ")
    ]
    assert len(rmse) == 2 and not math.isclose(rmse[0], rmse[1])


def test_readme_example_is_the_tested_member():
    readme = (TESTS.parent / "README.md").read_text()
    assert (MEMBERS / "pd_joint.py").read_text() in readme
    assert (MEMBERS / "conf" / "controller" / "pd_joint.yaml").read_text() in readme
    assert (MEMBERS / "hgo.py").read_text() in readme


# --------------------------------------------------------------------------------------------
# A user plant (the 2-link arm with friction) and a user observer (a high-gain observer)
# --------------------------------------------------------------------------------------------

FV, FC, VC = (0.8, 0.3), 0.4, 0.05
EPS = 0.02
ARM = (0.1, 0.1, 0.1, 5.0, 1.0, 0.85, 9.81)  # m1, m2, I1, I2, l1, l2, g: the paper's Table 1


def friction_config(**changes):
    return user_config(
        **{
            "plant.kind": "user_members.friction_arm",
            "plant.params": {"fv": list(FV), "fc": FC, "vc": VC},
            **changes,
        }
    )


def hgo_config(**changes):
    return user_config(
        **{"observer.feedback": "user_members.hgo", "observer.params": {"eps": EPS}, **changes}
    )


def _qddot(q, qdot, tau, friction):
    """The 2-link arm of docs/model.md §1 (textbook gravity, the paper's d), plus friction
    (fv_i q̇_i + fc tanh(q̇_i / vc)) when given: q̈ = M⁻¹ (τ − C q̇ − G − d − F)."""
    m1, m2, I1, I2, l1, l2, g = ARM
    c2, s2 = np.cos(q[1]), np.sin(q[1])
    c12 = np.cos(q[0] + q[1])
    M = np.array(
        [
            [
                (m1 + m2) * l1**2 + m2 * l2**2 + 2 * m2 * l1 * l2 * c2 + I1,
                m2 * l2**2 + m2 * l1 * l2 * c2,
            ],
            [m2 * l2**2 + m2 * l1 * l2 * c2, m2 * l2**2 + I2],
        ]
    )
    h = m2 * l1 * l2 * s2
    bias = np.array(
        [
            -h * (2 * qdot[0] * qdot[1] + qdot[1] ** 2)
            + (m1 + m2) * g * l1 * np.cos(q[0])
            + m2 * g * l2 * c12
            + 0.5 * qdot[0]
            + np.sin(3 * q[0]),
            h * qdot[0] ** 2 + m2 * g * l2 * c12 + 1.3 * qdot[1] - np.sin(2 * q[1]),
        ]
    )
    if friction:
        bias += np.array(FV) * qdot + FC * np.tanh(qdot / VC)
    return np.linalg.solve(M, tau - bias)


def reference_loop(config, friction=False, hgo=False):
    """The closed loop of ``config`` in plain NumPy: the wave trajectory, the PD law, state
    feedback or the high-gain observer (Euler, a1, a2, a3 = 3, 3, 1) and the plant by RK4 with
    τ held, in the kernel's step order (measure, estimate, control, advance the observer, record,
    advance the plant). Returns q and τ per step."""
    h, steps = config.dt, config.n_steps
    q = np.array(config.plant.q0, dtype=float)
    qdot = np.zeros(2)
    z = np.array([q, np.zeros(2), np.zeros(2)])  # the observer's (q̂, q̂̇, q̂̈) per joint
    offset = np.array(OFFSET)
    qs, taus = np.empty((steps, 2)), np.empty((steps, 2))
    for k in range(steps):
        t = k * h
        y = q.copy()
        q_hat, qdot_hat = (z[0].copy(), z[1].copy()) if hgo else (y, qdot.copy())
        qd = offset + AMP * np.sin(OMEGA * t)
        qd_dot = AMP * OMEGA * np.cos(OMEGA * t)
        qd_ddot = -AMP * OMEGA**2 * np.sin(OMEGA * t)
        tau = np.array(N) * (qd_ddot - KP * (q_hat - qd) - KD * (qdot_hat - qd_dot))
        if hgo:
            e = y - z[0]
            z = z + h * np.array([z[1] + 3.0 / EPS * e, z[2] + 3.0 / EPS**2 * e, 1.0 / EPS**3 * e])
        qs[k], taus[k] = q, tau
        k1q, k1v = qdot, _qddot(q, qdot, tau, friction)
        k2q, k2v = qdot + h / 2 * k1v, _qddot(q + h / 2 * k1q, qdot + h / 2 * k1v, tau, friction)
        k3q, k3v = qdot + h / 2 * k2v, _qddot(q + h / 2 * k2q, qdot + h / 2 * k2v, tau, friction)
        k4q, k4v = qdot + h * k3v, _qddot(q + h * k3q, qdot + h * k3v, tau, friction)
        q = q + h / 6 * (k1q + 2 * k2q + 2 * k3q + k4q)
        qdot = qdot + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
    return qs, taus


def test_a_user_plant_matches_a_numpy_reference_of_its_closed_loop(on_path):
    config = friction_config(T=1.0)
    r = aofstsm.simulate(config)
    assert r.status == "ok"
    q, tau = reference_loop(config, friction=True)
    np.testing.assert_allclose(r.signal("q"), q, rtol=1e-9, atol=1e-11)
    np.testing.assert_allclose(r.signal("tau"), tau, rtol=1e-9, atol=1e-9)
    # the friction is in the loop: the same run on the built-in arm differs
    plain = aofstsm.simulate(user_config(T=1.0))
    assert np.abs(plain.signal("q") - r.signal("q")).max() > 1e-4


def test_a_user_observer_matches_a_numpy_reference_of_its_closed_loop(on_path):
    config = hgo_config(T=1.0)
    r = aofstsm.simulate(config)
    assert r.status == "ok"
    q, tau = reference_loop(config, hgo=True)
    np.testing.assert_allclose(r.signal("q"), q, rtol=1e-9, atol=1e-11)
    np.testing.assert_allclose(r.signal("tau"), tau, rtol=1e-8, atol=1e-8)
    # the observer's estimates are recorded: q̂ closes on q, and it is not state feedback
    late = r.t > 0.8
    assert np.abs(r.signal("q_hat")[late] - r.signal("q")[late]).max() < 1e-3
    assert np.abs(r.signal("qdot_hat")[:5] - r.signal("qdot")[:5]).max() > 1e-3


def test_user_plant_and_observer_in_a_batch_with_registered_names_and_typed_columns(on_path):
    family.register("plant", "friction_arm", "user_members.friction_arm")
    family.register("observer", "hgo", "user_members.hgo")
    configs = [
        friction_config(**{"plant.kind": "friction_arm", "plant.params": {"fc": fc}})
        for fc in (0.1, 0.5)
    ] + [hgo_config(**{"observer.feedback": "hgo"}), user_config()]
    batch = aofstsm.simulate_batch(configs)
    assert [r.status for r in batch] == ["ok"] * 4
    one = aofstsm.simulate(configs[1])
    np.testing.assert_array_equal(batch[1].signal("q"), one.signal("q"))
    frame = batch.to_pandas()
    assert list(frame["plant.params.fc"][:2]) == [0.1, 0.5]
    # defaults included, per joint where the parameter is per joint
    assert list(frame["plant.params.fv[1]"][:2]) == [0.5, 0.5]
    assert list(frame["plant.params.m2"][:2]) == [0.1, 0.1]
    assert frame["plant.params.vc"][0] == 0.05
    assert frame["observer.params.eps"][2] == 0.02 and frame["observer.params.a3"][2] == 1.0
    assert np.isnan(frame["plant.params.fc"][2]) and np.isnan(frame["observer.params.eps"][0])
    for column in [c for c in frame.columns if c.startswith(("plant.params.", "observer.params."))]:
        assert frame[column].dtype == np.float64, column


def test_a_user_plants_row_is_its_params_block_flattened_by_joint(on_path):
    from aofstsm.engine.run import plant_row

    plant = friction_config().plant
    row = plant_row(plant)
    params = family.resolve("plant", plant.kind).PARAMS
    width, col = family.width(params), family.indices(params)
    assert row.shape == (2 * width,)
    # column c of joint i at i * P + c: fv differs per joint, the rest is the same for both
    assert (row[col["fv"]], row[width + col["fv"]]) == FV
    assert row[col["fc"]] == row[width + col["fc"]] == FC and row[col["vc"]] == VC
    shared = [c for c in range(width) if c != col["fv"]]
    np.testing.assert_array_equal(row[shared], row[[width + c for c in shared]])
    # its first nine columns are the built-in two_link row of the same arm (its defaults)
    np.testing.assert_array_equal(row[:9], plant_row(RunConfig().plant))


def test_the_plant_non_idealities_apply_to_a_user_plant(on_path):
    # Joint friction on top of the member's own (docs/model.md §14) is the member's with fc
    # raised by the same Coulomb level at the same smoothing: tanh terms of one velocity add.
    extra = {"plant.friction_coulomb": 0.3, "plant.friction_smoothing": VC}
    on_top = aofstsm.simulate(friction_config(T=0.5, **extra))
    raised = aofstsm.simulate(
        friction_config(T=0.5, **{"plant.params": {"fv": list(FV), "fc": FC + 0.3, "vc": VC}})
    )
    assert on_top.status == raised.status == "ok"
    np.testing.assert_allclose(on_top.signal("q"), raised.signal("q"), rtol=1e-10, atol=1e-12)
    with pytest.raises(ConfigError, match=r"plant.payload_mass = 0.5 .*has no with_payload"):
        aofstsm.validate(friction_config(**{"plant.payload_mass": 0.5}))


def test_user_plant_and_observer_parameters_and_fields_are_validated(on_path):
    with pytest.raises(ConfigError, match=r"plant.params.fc = -1.0 is not allowed"):
        aofstsm.validate(friction_config(**{"plant.params": {"fc": -1.0}}))
    with pytest.raises(ConfigError, match=r"plant.params.fw .*unknown parameter"):
        aofstsm.validate(friction_config(**{"plant.params": {"fw": 1.0}}))
    with pytest.raises(ConfigError, match=r"plant.params.fv = \[1.0, 2.0, 3.0\]"):
        aofstsm.validate(friction_config(**{"plant.params": {"fv": [1.0, 2.0, 3.0]}}))
    with pytest.raises(ConfigError, match=r"plant.m1 = 0.5 is not allowed: its default 0.1: "):
        aofstsm.validate(friction_config(**{"plant.m1": 0.5}))
    with pytest.raises(ConfigError, match=r"observer.params.eps = 0.0 is not allowed"):
        aofstsm.validate(hgo_config(**{"observer.params": {"eps": 0.0}}))
    with pytest.raises(ConfigError, match=r"observer.L = 5.0 is not allowed: its default"):
        aofstsm.validate(hgo_config(**{"observer.L": 5.0}))
    with pytest.raises(ConfigError, match=r"observer.params .*empty: 'state' declares none"):
        aofstsm.validate(RunConfig().replace(**{"observer.params": {"eps": 0.1}}))
    with pytest.raises(ConfigError, match=r"plant.kind = 'user_members.nope' is not allowed"):
        aofstsm.validate(RunConfig().replace(**{"plant.kind": "user_members.nope"}))
    with pytest.raises(ConfigError, match=r"observer.feedback = 'nope' is not allowed: one of"):
        aofstsm.validate(RunConfig().replace(**{"observer.feedback": "nope"}))
    # the array-level M, C q̇, G helpers are the built-in arms'; a member gives its terms
    from aofstsm.engine import plant_api

    with pytest.raises(ConfigError, match=r"plant.kind = 'user_members.friction_arm' .*terms"):
        plant_api.mass_matrix([0.0, 0.0], friction_config().plant)


def test_cli_and_multirun_with_a_user_plant_and_observer(tmp_path):
    src = tmp_path / "src"
    shutil.copytree(MEMBERS, src / "user_members", ignore=shutil.ignore_patterns("__pycache__"))
    cache = tmp_path / "cache"
    # by module path, parameters appended (Hydra's "+": the schema does not know their names)
    single = [
        "plant.kind=user_members.friction_arm",
        "observer.feedback=user_members.hgo",
        "+plant.params.fv=0.6",
        "+observer.params.eps=0.03",
        "T=0.3",
    ]
    first = _cli([*single, f"hydra.run.dir={tmp_path / 'r1'}"], src, cache, tmp_path)
    assert "(compiled)" in first and "user_members.hgo-feedback" in first
    row = load(tmp_path / "r1")
    assert list(row["plant.kind"]) == ["user_members.friction_arm"]
    assert list(row["plant.params.fv[1]"]) == [0.6] and list(row["plant.params.fc"]) == [0.2]
    # by conf files (tests/user_members/conf/plant/, observer/), which name the parameters
    run = ["plant=friction_arm", "observer=hgo", "plant.params.fv=0.6", "T=0.3"]
    sweep = tmp_path / "sweep"
    _cli(
        [
            "-m",
            *run,
            "observer.params.eps=0.03,0.04",
            "plant.params.fc=0.1,0.5",
            f"hydra.sweep.dir={sweep}",
        ],
        src,
        cache,
        tmp_path,
    )
    # read back from disk: jobs that differ only in an observer parameter keep their own values
    df = load(sweep).sort_values(["plant.params.fc", "observer.params.eps"])
    assert list(df["status"]) == ["ok"] * 4
    assert list(df["plant.params.fc"]) == [0.1, 0.1, 0.5, 0.5]
    assert list(df["observer.params.eps"]) == [0.03, 0.04, 0.03, 0.04]
    assert list(df["plant.params.fv[0]"]) == [0.6] * 4
    assert list(df["plant.params.vc"]) == [0.05] * 4  # its default
    assert list(df["observer.params.a1"]) == [3.0] * 4  # its default
    assert df["rmse"].nunique() == 4
    # the single run has fc = 0.2, the member's default: more friction, a different rmse
    rmse = float(next(x.split()[-1] for x in first.splitlines() if x.startswith("rmse ")))
    assert rmse not in set(df["rmse"])


def test_a_study_table_names_a_user_observer_by_its_label_not_as_output_feedback(on_path):
    from aofstsm.study.definitions import StudyRun
    from aofstsm.study.tables import metrics_table

    configs = [hgo_config(T=0.2), user_config(T=0.2)]
    runs = [StudyRun(f"run {i}", "case", (), c) for i, c in enumerate(configs)]
    table = metrics_table("user", runs, aofstsm.simulate_batch(configs), sliding=False)
    # the observer's LABEL (user_members/hgo.py), not the "OF" of output feedback
    assert list(table["feedback"]) == ["HGO", "SF"]
