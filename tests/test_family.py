"""The families' contract (aofstsm/family.py): members that break it are refused in one line
naming their file and line (before compiling where that can be told, else from Numba's error),
through the API, the CLI and ``--multirun``; every declared parameter is a typed column; column
constants agree with the names they stand for."""

import ast
import os
import pathlib
import re
import shutil
import subprocess
import sys

import numpy as np
import pyarrow.parquet as pq
import pytest

import aofstsm
from aofstsm import RunConfig, family
from aofstsm.config.tree import ConfigError
from aofstsm.results import store
from aofstsm.results.read import load

TESTS = pathlib.Path(__file__).parent
MEMBERS = TESTS / "user_members"
PACKAGE = TESTS.parent / "aofstsm"


def _copy_members(dest: pathlib.Path) -> pathlib.Path:
    """The user members in ``dest`` (``broken/`` included), with the file that does not parse
    (kept as ``.py.txt`` so that the linters skip it) under its ``.py`` name."""
    shutil.copytree(MEMBERS, dest, ignore=shutil.ignore_patterns("__pycache__"))
    for text in (dest / "broken").glob("*.py.txt"):
        text.rename(text.with_suffix(""))
    return dest


@pytest.fixture
def on_path(monkeypatch, tmp_path):
    """``broken.*`` importable from a fresh copy (and ``user_members.*`` from the tests)."""
    src = _copy_members(tmp_path / "members")
    for name in [m for m in sys.modules if m == "broken" or m.startswith("broken.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.syspath_prepend(str(src))
    monkeypatch.syspath_prepend(str(TESTS))
    return src / "broken"


def _line_of(path: pathlib.Path, text: str) -> int:
    """1-based line of the first line of ``path`` that contains ``text``."""
    return 1 + next(k for k, t in enumerate(path.read_text().splitlines()) if text in t)


def _bad(name: str, **changes) -> RunConfig:
    return RunConfig(T=0.05).replace(**{"controller.kind": f"broken.{name}", **changes})


# --------------------------------------------------------------------------------------------
# The contract, checked before anything compiles
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("fam", family.FAMILIES)
def test_every_builtin_member_honours_its_contract(fam):
    for name in family.names(fam):
        module = family.resolve(fam, name)
        assert family.check_contract(fam, module) is None, name


#: (member, the line of its file the message must name, what it must say)
BREAKS = [
    (
        "arity",
        "def step(",
        r"step must take 14 arguments \(p, state, e, .*tau_prev, h\), yours takes 13",
    ),
    ("syntax", "PARAMS = (", r"SyntaxError: '\(' was never closed"),
    ("name_error", "PARAMS = (Param", r"NameError: name 'Param' is not defined"),
    ("global_dict", 'GAINS["kp"]', r"step reads the module-level GAINS \(a dict\)"),
]


@pytest.mark.parametrize(("name", "where", "says"), BREAKS)
def test_a_broken_member_is_refused_before_compiling_naming_its_file_and_line(
    on_path, name, where, says
):
    path = on_path / f"{name}.py"
    with pytest.raises(ConfigError) as info:
        aofstsm.validate(_bad(name))
    message = str(info.value)
    assert message.startswith(f"controller.kind = 'broken.{name}' is not allowed: ")
    assert f"{path}:{_line_of(path, where)}" in message
    assert re.search(says, message), message
    assert "\n" not in message


def test_a_missing_module_is_still_named_as_missing(on_path):
    with pytest.raises(ConfigError, match=r"cannot import 'broken.nope' \(No module named"):
        aofstsm.validate(_bad("nope"))


def test_declarations_of_the_wrong_shape_are_named(tmp_path, monkeypatch):
    source = (MEMBERS / "pd_joint.py").read_text()
    cases = {
        "state_text": (source.replace("STATE = ()", 'STATE = "eta"'), "STATE must be a tuple"),
        "params_twice": (
            source.replace('Param("N", 1.0', 'Param("kp", 1.0'),
            r"PARAMS names \['kp'\] more than once",
        ),
        "memory_unknown": (
            source.replace("MEMORY = ()", 'MEMORY = ("nu",)'),
            "MEMORY names 'nu', which is not one of its PARAMS",
        ),
        "not_jitted": (
            source.replace("@njit(cache=True)\ndef init", "def init"),
            r"init must be a Numba function \(@njit\), not a function",
        ),
    }
    (tmp_path / "shapes").mkdir()
    for name, (text, _) in cases.items():
        (tmp_path / "shapes" / f"{name}.py").write_text(text)
    monkeypatch.syspath_prepend(str(tmp_path))
    for name, (_, says) in cases.items():
        with pytest.raises(ConfigError, match=says):
            aofstsm.validate(RunConfig().replace(**{"controller.kind": f"shapes.{name}"}))


#: Plant and observer members that break their contracts: (the key choosing them, member, the
#: line of its file the message must name, what it must say).
OTHER_BREAKS = [
    (
        "plant.kind",
        "plant_arity",
        "def terms(",
        r"terms must take 6 arguments \(p, q, qdot, M, bias, work\), yours takes 5 "
        r"\(the plant contract, aofstsm/family.py\)",
    ),
    (
        "observer.feedback",
        "observer_returns",
        "def estimate(",
        r"estimate must return 3 values \(q_hat, qdot_hat, qddot_hat\).*"
        r"\(the observer contract, aofstsm/family.py\)",
    ),
]


@pytest.mark.parametrize(("key", "name", "where", "says"), OTHER_BREAKS)
def test_a_broken_plant_or_observer_is_refused_naming_its_file_line_and_rule(
    on_path, key, name, where, says
):
    path = on_path / f"{name}.py"
    with pytest.raises(ConfigError) as info:
        aofstsm.simulate(RunConfig(T=0.05).replace(**{key: f"broken.{name}"}))
    message = str(info.value)
    assert message.startswith(f"{key} = 'broken.{name}' is not allowed: ")
    assert f"{path}:{_line_of(path, where)}" in message
    assert re.search(says, message), message
    assert "\n" not in message


def test_plant_and_observer_declarations_of_the_wrong_shape_are_named(tmp_path, monkeypatch):
    plant = (MEMBERS / "friction_arm.py").read_text()
    observer = (MEMBERS / "hgo.py").read_text()
    cases = {
        "joints_text": (
            "plant",
            plant.replace("JOINTS = 2", 'JOINTS = "2"'),
            "JOINTS must be an int",
        ),
        "no_joints": ("plant", plant.replace("JOINTS = 2", ""), r"lacks \['JOINTS'\]"),
        "no_params": (
            "observer",
            observer.replace("PARAMS = (", "_PARAMS = (").replace(
                "indices(PARAMS)", "indices(_PARAMS)"
            ),
            "declares neither PARAMS nor pack",
        ),
        "size_negative": (
            "observer",
            observer.replace("STATE_SIZE = 3", "STATE_SIZE = -1"),
            "STATE_SIZE must be an int >= 0",
        ),
    }
    (tmp_path / "shapes").mkdir()
    for name, (_, text, _) in cases.items():
        (tmp_path / "shapes" / f"{name}.py").write_text(text)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.syspath_prepend(str(TESTS))
    for name, (fam, _, says) in cases.items():
        key = "observer.feedback" if fam == "observer" else "plant.kind"
        with pytest.raises(ConfigError, match=f"{key} = 'shapes.{name}' is not allowed: .*{says}"):
            aofstsm.validate(RunConfig().replace(**{key: f"shapes.{name}"}))


# --------------------------------------------------------------------------------------------
# What only Numba can tell: a typing error, rephrased
# --------------------------------------------------------------------------------------------


def test_a_member_numba_cannot_type_fails_its_runs_only(on_path):
    path = on_path / "one_value.py"
    where = f"{path}:{_line_of(path, 'def step(')}"
    with pytest.raises(ConfigError) as info:
        aofstsm.simulate(_bad("one_value"))
    assert where in str(info.value)
    assert "step must return 2 values (tau_i, s_i)" in str(info.value)
    assert family.DEBUG_HINT in str(info.value)
    # In a batch the bad member's runs are failed rows naming the cause; the others run.
    batch = aofstsm.simulate_batch([_bad("one_value"), RunConfig(T=0.05)])
    assert [r.status for r in batch] == ["failed", "ok"]
    assert where in batch[0].message and batch[1].message == ""


def test_debug_keeps_numbas_own_error(on_path, monkeypatch):
    import numba

    monkeypatch.setenv(family.DEBUG_ENV, "1")
    with pytest.raises(numba.core.errors.TypingError, match="failed to unpack"):
        aofstsm.simulate(_bad("one_value"))


# --------------------------------------------------------------------------------------------
# The CLI: exit 2 in one or two lines; --multirun keeps a row per job
# --------------------------------------------------------------------------------------------


def _cli(args, tmp_path):
    src = tmp_path / "src"
    if not src.exists():
        _copy_members(src)
    cache = tmp_path / "cache"
    env = dict(
        os.environ,
        PYTHONPATH=os.pathsep.join([str(src), os.environ.get("PYTHONPATH", "")]),
        NUMBA_CACHE_DIR=str(cache),
        AOFSTSM_KERNEL_DIR=str(cache / "kernels"),
        MPLBACKEND="Agg",
    )
    env.pop(family.DEBUG_ENV, None)
    env.pop("HYDRA_FULL_ERROR", None)
    out = subprocess.run(
        [sys.executable, "-m", "aofstsm", *args],
        capture_output=True,
        text=True,
        env=env,
        cwd=tmp_path,
        timeout=900,
    )
    return out, src / "broken"


@pytest.mark.parametrize(
    ("name", "where", "says"),
    [*BREAKS[:1], ("one_value", "def step(", "step must return 2 values (tau_i, s_i)")],
)
def test_cli_bad_member_exits_2_in_a_line_naming_file_and_rule(tmp_path, name, where, says):
    out, broken = _cli(
        [f"controller.kind=broken.{name}", "T=0.05", f"hydra.run.dir={tmp_path / 'run'}"],
        tmp_path,
    )
    assert out.returncode == 2, out.stdout + out.stderr
    assert "Traceback" not in out.stderr
    errors = [line for line in out.stderr.splitlines() if line.startswith("aofstsm:")]
    assert len(errors) == 1 and len(out.stderr.splitlines()) <= 3, out.stderr
    path = broken / f"{name}.py"
    assert f"{path}:{_line_of(path, where)}" in errors[0]
    assert re.search(says, errors[0]) or says in errors[0], errors[0]


@pytest.mark.parametrize(("key", "name", "where", "says"), OTHER_BREAKS)
def test_cli_bad_plant_or_observer_exits_2_in_a_line_naming_file_and_rule(
    tmp_path, key, name, where, says
):
    out, broken = _cli(
        [f"{key}=broken.{name}", "T=0.05", f"hydra.run.dir={tmp_path / 'run'}"], tmp_path
    )
    assert out.returncode == 2, out.stdout + out.stderr
    assert "Traceback" not in out.stderr
    errors = [line for line in out.stderr.splitlines() if line.startswith("aofstsm:")]
    assert len(errors) == 1 and len(out.stderr.splitlines()) <= 3, out.stderr
    path = broken / f"{name}.py"
    assert f"{path}:{_line_of(path, where)}" in errors[0]
    assert re.search(says, errors[0]), errors[0]


def test_cli_multirun_gives_every_job_a_row_naming_the_cause(tmp_path):
    sweep = tmp_path / "sweep"
    out, broken = _cli(
        [
            "-m",
            "controller.kind=broken.one_value,broken.arity,sta",
            "T=0.05",
            f"hydra.sweep.dir={sweep}",
        ],
        tmp_path,
    )
    assert "Traceback" not in out.stdout + out.stderr
    df = load(sweep).set_index("job").sort_index()
    assert len(df) == 3, out.stdout + out.stderr
    assert list(df["status"]) == ["failed", "invalid", "ok"]
    one = broken / "one_value.py"
    arity = broken / "arity.py"
    assert f"{one}:{_line_of(one, 'def step(')}" in df.loc[0, "message"]
    assert "yours takes 13" in df.loc[1, "message"]
    assert f"{arity}:{_line_of(arity, 'def step(')}" in df.loc[1, "message"]


# --------------------------------------------------------------------------------------------
# Typed parameter columns
# --------------------------------------------------------------------------------------------


def test_every_declared_parameter_is_a_typed_column_in_memory_and_on_disk(on_path, tmp_path):
    user = RunConfig(T=0.05).replace(
        **{"controller.kind": "user_members.pd_joint", "controller.params": {"N": [0.5, 5.0]}}
    )
    builtin = RunConfig(T=0.05).replace(**{"controller.kind": "boundary_layer"})
    batch = aofstsm.simulate_batch([user, builtin])
    memory = batch.to_pandas()
    # defaults included: kp and kd were not set; N differs per joint
    assert memory.loc[0, "controller.params.kp"] == 400.0
    assert np.isnan(memory.loc[1, "controller.params.kp"])  # not a parameter of that member
    assert memory.loc[0, "controller.params.kd"] == 40.0
    assert np.isnan(memory.loc[0, "controller.params.N"])
    assert memory.loc[0, "controller.params.N[0]"] == 0.5
    assert memory.loc[0, "controller.params.N[1]"] == 5.0
    # a built-in member's declared parameters too, from its fields and params
    assert memory.loc[1, "controller.params.phi"] == 0.05
    assert memory.loc[1, "controller.params.k1"] == builtin.controller.k1
    for column in [c for c in memory.columns if ".params." in c]:
        assert memory[column].dtype == np.float64, column
    assert memory["controller.params"].iloc[0] is not None  # the JSON stays

    for job, (config, result) in enumerate(zip([user, builtin], batch, strict=True)):
        store.write_job(tmp_path, job, store.run_id(config), [], config, result)
    disk = load(tmp_path).sort_values("job").reset_index(drop=True)
    for column in [c for c in memory.columns if ".params." in c]:
        assert disk[column].dtype == np.float64, column
        np.testing.assert_array_equal(disk[column], memory[column], err_msg=column)
    # run_id: the same text in memory, through load and in the Parquet part itself
    assert (
        list(disk["run_id"])
        == list(memory["run_id"])
        == [store.run_id(user), store.run_id(builtin)]
    )
    parts = sorted((tmp_path / store.SUMMARY).rglob("*.parquet"))
    table = pq.read_table(parts[0])
    assert str(table.schema.field("run_id").type) == "string"
    assert table.column("run_id").to_pylist()[0] in set(memory["run_id"])
    series = batch.to_pandas("timeseries")
    assert set(series["run_id"]) == set(memory["run_id"])


# --------------------------------------------------------------------------------------------
# Column indices from names
# --------------------------------------------------------------------------------------------

#: Constants whose name is not their parameter's name in capitals.
ALIASES = {"N_GAIN": "N", "SIGMA0": "sigma_hat0", "SIGMA": "sigma_hat_0"}


def _index_constants(path: pathlib.Path) -> dict[str, int]:
    """Every ``A, B, ... = range(k)`` or ``= 0, 1, ...`` of a module's top level."""
    found = {}
    for node in ast.parse(path.read_text()).body:
        if not (isinstance(node, ast.Assign) and isinstance(node.targets[0], ast.Tuple)):
            continue
        names = [t.id for t in node.targets[0].elts]
        value = node.value
        if isinstance(value, ast.Call) and getattr(value.func, "id", "") == "range":
            numbers = list(range(len(names)))
        elif isinstance(value, ast.Tuple):
            numbers = [ast.literal_eval(v) for v in value.elts]
        else:
            continue
        found.update(zip(names, numbers, strict=True))
    return found


@pytest.mark.parametrize("name", family.names("controller"))
def test_a_controllers_column_constants_agree_with_its_declared_names(name):
    module = family.resolve("controller", name)
    columns = family.indices(module.PARAMS)
    state = family.indices(module.STATE)
    by_name = {k.lower(): v for k, v in {**state, **columns}.items()}
    for constant, value in _index_constants(family.source_file(module)).items():
        declared = ALIASES.get(constant, constant).lower()
        assert declared in by_name, f"{name}.{constant}: no declared name {declared!r}"
        assert value == by_name[declared], (
            f"{name}.{constant} = {value}, its column is {by_name[declared]}"
        )
        assert getattr(module, constant) == by_name[declared]


def test_indices_count_a_sized_parameter_as_its_columns():
    params = (family.Param("a", 1.0), family.Param("b", (1, 2, 3), size=3), family.Param("c", 0))
    assert family.indices(params) == {"a": 0, "b": 1, "c": 4}
    assert family.indices(("eta", "k2_hat")) == {"eta": 0, "k2_hat": 1}
    with pytest.raises(family.MemberError, match="'a' is declared twice"):
        family.indices((family.Param("a", 1.0), family.Param("a", 2.0)))


def test_the_plant_row_constants_agree_with_its_names():
    from aofstsm.plants import two_link

    for constant, value in _index_constants(family.source_file(two_link)).items():
        assert two_link.PARAM_NAMES[value].lower() == constant.lower()


def test_the_templates_memory_column_is_the_default_members_exponent():
    """The template's placeholder ``cp[i, 8]`` (rewritten per member by codegen) is the paper
    controller's ν column, so the template read alone runs the paper's law."""
    from aofstsm.controllers import aofstsm as paper

    text = (PACKAGE / "kernels" / "loop_template.py").read_text()
    used = {int(c) for c in re.findall(r"cp\[i, (\d+)\]", text)}
    assert used == {family.column_index(paper.PARAMS, paper.MEMORY[0])}


# --------------------------------------------------------------------------------------------
# A gain is declared once: the config's defaults and rules are the members' declarations
# --------------------------------------------------------------------------------------------


def test_every_shared_gain_is_declared_alike_by_every_member_and_the_config_uses_it():
    import dataclasses

    from aofstsm.config.tree import ControllerConfig

    defaults = {f.name: f.default for f in dataclasses.fields(ControllerConfig)}
    defaults["sigma_hat0"] = ControllerConfig().sigma_hat0
    declared = {}
    for name in family.names("controller"):
        for p in family.resolve("controller", name).PARAMS:
            first = declared.setdefault(p.name, (name, p))
            assert dataclasses.replace(p, doc="") == dataclasses.replace(first[1], doc=""), (
                f"{name} and {first[0]} declare {p.name} differently"
            )
    shared = [n for n in declared if n in defaults]
    assert {"k1_bar", "k2_bar", "k1", "k2", "N", "nu", "sigma_hat0", "gamma1"} <= set(shared)
    for n in shared:
        assert defaults[n] == declared[n][1].default, n


@pytest.mark.parametrize(
    ("field", "value", "says"),
    [
        ("k1", -1.0, "must be > 0.0"),
        ("zeta", -0.5, "must be >= 0.0"),
        ("gamma2", 1.5, "must be 0.0 < value < 1.0"),
        ("sigma_hat0", [1.0, 2.0], "3 numbers, or 2 rows of 3 numbers"),
    ],
)
def test_a_shared_gain_is_checked_by_its_declared_rule_whatever_the_member(field, value, says):
    # sta declares no zeta, gamma2 or sigma_hat0: the field is checked all the same
    for kind in ("aofstsm", "sta"):
        config = RunConfig().replace(**{"controller.kind": kind, f"controller.{field}": value})
        with pytest.raises(ConfigError, match=rf"controller\.{field} = .* is not allowed: {says}"):
            aofstsm.validate(config)


# --------------------------------------------------------------------------------------------
# Labels and recorded signals, declared by each member
# --------------------------------------------------------------------------------------------


def test_each_member_declares_its_display_label_once():
    assert (
        family.labels("controller").items()
        >= {
            "aofstsm": "AOFSTSM",
            "boundary_layer": "boundary-layer SMC",
            "computed_torque": "computed-torque PD",
            "fonftsm": "FONFTSM",
            "ofstsm": "OFSTSM",
            "sta": "STA",
        }.items()
    )
    assert family.labels("observer") == {"output": "OF", "state": "SF"}
    for name in family.names("trajectory"):  # no LABEL: its name
        module = family.resolve("trajectory", name)
        assert family.label("trajectory", name) == getattr(module, "LABEL", name)


def test_recorded_signals_come_from_each_members_state():
    from aofstsm.kernels.layout import SIGNAL_NAMES

    recorded = {
        name: family.recorded_signals(family.resolve("controller", name), SIGNAL_NAMES)
        for name in family.names("controller")
    }
    assert recorded["aofstsm"] == ("eta", "sigma_hat_0", "sigma_hat_1", "sigma_hat_2")
    assert recorded["fonftsm"] == ("k2_hat", "tde")
    assert recorded["computed_torque"] == ()
    # every signal a built-in member records has its column in the kernel's layout
    assert set().union(*recorded.values()) <= set(SIGNAL_NAMES)


def test_declared_signals_must_be_state_the_kernel_records(tmp_path):
    import types

    module = types.ModuleType("m")
    module.STATE = ("eta", "z")
    module.SIGNALS = ("eta",)
    assert family.recorded_signals(module, ("eta", "tau")) == ("eta",)
    module.SIGNALS = ("z",)
    with pytest.raises(family.MemberError, match=r"SIGNALS names 'z'"):
        family.recorded_signals(module, ("eta", "tau"))


# --------------------------------------------------------------------------------------------
# Hydra: a built-in controller's group option comes from its declaration
# --------------------------------------------------------------------------------------------


def test_a_builtin_controllers_preset_is_generated_from_its_params_and_agrees_with_its_file():
    import yaml

    from aofstsm.app import schema

    assert schema.member_preset("computed_torque") == {
        "kind": "computed_torque",
        "params": {"kp": 400.0, "kd": 40.0},
    }
    assert schema.member_preset("aofstsm")["params"] == {}  # its gains are the schema's fields
    conf = TESTS.parent / "conf" / "controller"
    for kind in family.BUILTIN["controller"]:
        path = conf / f"{kind}.yaml"
        if not path.is_file():
            assert kind in schema.member_presets()
            continue
        assert kind not in schema.member_presets()  # the file is the option
        text = yaml.safe_load(path.read_text())
        # a conf file that lists the member's own parameters lists them at their declaration
        assert text.get("params", {}) in ({}, schema.member_preset(kind)["params"]), kind


def test_a_controller_without_a_conf_file_composes_and_takes_params_overrides(
    monkeypatch, tmp_path
):
    """A built-in controller needs no conf file: ``controller=NAME controller.params.kp=...``
    composes from the generated option (a member in a temporary package stands in for one)."""
    from hydra.core.config_store import ConfigStore

    from aofstsm.app import compose, schema

    pkg = tmp_path / "extra_members"
    pkg.mkdir()
    shutil.copy(MEMBERS / "pd_joint.py", pkg / "pd_ff.py")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setitem(family.BUILTIN["controller"], "pd_ff", "extra_members.pd_ff")
    monkeypatch.setattr(compose, "_by_groups", {})
    try:
        schema.register()
        cfg = compose.compose(["controller=pd_ff", "controller.params.kp=900"])
        config = compose.to_run_config(cfg)
    finally:
        ConfigStore.instance().repo["controller"].pop("pd_ff.yaml", None)
    assert config.controller.kind == "pd_ff"
    # its own parameters; N, a shared gain, is the field controller.N (the schema's default)
    assert dict(config.controller.params) == {"kp": 900, "kd": 40.0}
    assert config.controller.N == RunConfig().controller.N
