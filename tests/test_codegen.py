"""The kernel cache (aofstsm.kernels.codegen, aofstsm.kernels.cache): a kernel's key covers all
the code it can reach, so that no edit and no upgrade runs old code; kernels live in a private
directory; damaged cache files are recompiled; ``aofstsm-kernels`` lists, shows and clears.

The tests that compile run in fresh processes sharing one pair of cache directories (as two
invocations of ``aofstsm`` would), never touching the developer's caches.
"""

import json
import os
import pathlib
import stat
import subprocess
import sys

import numpy as np
import pyarrow.parquet as pq
import pytest

from aofstsm import RunConfig, simulate_batch
from aofstsm.engine import run as engine
from aofstsm.kernels import cache, codegen
from aofstsm.sweep import runner
from aofstsm.sweep.runner import Job, run_sweep

PACKAGE = pathlib.Path(cache.__file__).resolve().parents[1]

# --------------------------------------------------------------------------------------------
# Helpers: a fresh process with given caches
# --------------------------------------------------------------------------------------------

RUN = r"""
import json, sys
sys.path.insert(0, sys.argv[1])
from aofstsm import RunConfig, simulate
from aofstsm.engine import run as engine
changes = json.loads(sys.argv[2])
r = simulate(RunConfig(T=0.2).replace(**changes))
info = next(iter(engine._compile_info.values()))
print(json.dumps(dict(status=r.status, metrics=r.metrics.tolist(), code=r.code,
                      from_cache=info.from_cache)))
"""


def _env(caches: pathlib.Path, **extra) -> dict:
    env = dict(
        os.environ,
        NUMBA_CACHE_DIR=str(caches / "numba"),
        AOFSTSM_KERNEL_DIR=str(caches / "kernels"),
        AOFSTSM_PRECOMPILE="0",
        PYTHONDONTWRITEBYTECODE="1",
    )
    env.update(extra)
    return env


def _run(caches, path, changes=None, **extra):
    """Simulate in a new process; returns (its JSON line, its stderr)."""
    proc = subprocess.run(
        [sys.executable, "-c", RUN, str(path), json.dumps(changes or {})],
        env=_env(caches, **extra),
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout.strip().splitlines()[-1]), proc.stderr


# A user controller in a package of its own whose law lives in a helper module of another file.
CONTROLLER = """
from aofstsm.family import Param
from mylab.helper import law

PARAMS = (Param("kp", 400.0), Param("kd", 40.0), Param("N", 1.0))
STATE = ()
MEMORY = ()
from numba import njit


@njit
def init(p, state):
    pass


@njit(inline="always")
def step(p, state, e, edot, q_hat, qdot_hat, qddot_hat, qd_ddot, d_int, d_der, i, n, tau_prev, h):
    return law(p, e, edot, qd_ddot), edot
"""
HELPER = """
from numba import njit


@njit(inline="always")
def law(p, e, edot, qd_ddot):
    return p[2] * (qd_ddot - p[0] * e - p[1] * edot)
"""
# The edited law: a different gain structure (and a different file size).
HELPER_EDITED = HELPER.replace("p[2] * (", "0.25 * p[2] * (")
USER = {"controller.kind": "mylab.ctl", "controller.params": {"kp": 400.0, "kd": 40.0, "N": 5.0}}


def _user_package(root: pathlib.Path, helper: str) -> pathlib.Path:
    (root / "mylab").mkdir(parents=True, exist_ok=True)
    (root / "mylab" / "__init__.py").write_text("")
    (root / "mylab" / "ctl.py").write_text(CONTROLLER)
    (root / "mylab" / "helper.py").write_text(helper)
    return root


# --------------------------------------------------------------------------------------------
# 1. The key covers everything the kernel's code can reach
# --------------------------------------------------------------------------------------------


def test_editing_a_user_members_helper_module_gives_the_fresh_cache_result(tmp_path):
    src = _user_package(tmp_path / "src", HELPER)
    first, _ = _run(tmp_path / "shared", src, USER)
    (src / "mylab" / "helper.py").write_text(HELPER_EDITED)
    again, _ = _run(tmp_path / "shared", src, USER)  # same caches, a new process
    fresh, _ = _run(tmp_path / "fresh", src, USER)  # empty caches
    assert first["status"] == again["status"] == fresh["status"] == "ok"
    assert again["from_cache"] is False  # the edit is seen: compiled, not loaded
    assert again["metrics"] == fresh["metrics"]  # bit for bit the edited law's
    assert not np.allclose(again["metrics"], first["metrics"])
    assert again["code"] == fresh["code"] != first["code"]
    # And an unchanged member set loads from the cache in the next process.
    third, _ = _run(tmp_path / "shared", src, USER)
    assert third["from_cache"] is True and third["metrics"] == again["metrics"]


def test_editing_a_user_plants_helper_module_gives_the_fresh_cache_result(tmp_path):
    # The user plant of tests/user_members: its friction law lives in friction_law.py.
    import shutil

    src = tmp_path / "src"
    members = pathlib.Path(__file__).parent / "user_members"
    shutil.copytree(members, src / "user_members", ignore=shutil.ignore_patterns("__pycache__"))
    plant = {"plant.kind": "user_members.friction_arm", "plant.params": {"fc": 0.5}}
    first, _ = _run(tmp_path / "shared", src, plant)
    helper = src / "user_members" / "friction_law.py"
    helper.write_text(helper.read_text().replace("fc * math.tanh", "2.0 * fc * math.tanh"))
    again, _ = _run(tmp_path / "shared", src, plant)  # same caches, a new process
    fresh, _ = _run(tmp_path / "fresh", src, plant)  # empty caches
    assert first["status"] == again["status"] == fresh["status"] == "ok"
    assert again["from_cache"] is False
    assert again["metrics"] == fresh["metrics"]
    assert not np.allclose(again["metrics"], first["metrics"])
    assert again["code"] == fresh["code"] != first["code"]


OFSTSM = codegen.Members(("ofstsm",), ("state",), "paper", "two_link", 0)


def test_the_helper_ofstsm_imports_from_another_file_is_keyed():
    text = codegen.source(OFSTSM)
    files = cache.reachable(text)
    assert files["aofstsm.controllers.ofstsm"] == PACKAGE / "controllers" / "ofstsm.py"
    # ofstsm's step calls super_twisting, which lives in the aofstsm controller's file.
    assert files["aofstsm.controllers.aofstsm"] == PACKAGE / "controllers" / "aofstsm.py"
    # And everything the template imports, transitively (gl imports values, say).
    for name in ("aofstsm.fractional.gl", "aofstsm.maths", "aofstsm._jit", "aofstsm.noise"):
        assert name in files
    # Standard library and site-packages are not walked (their versions are keyed instead).
    assert not [n for n in files if not n.startswith("aofstsm.")]


def test_changing_the_bytes_of_a_helper_file_changes_the_key_and_code(monkeypatch):
    text = codegen.source(OFSTSM)
    before_key, before_code = codegen.key(OFSTSM, text), cache.code_digest(text)
    target = PACKAGE / "controllers" / "aofstsm.py"
    real = cache._read

    def edited(path):
        data = real(path)
        if pathlib.Path(path) == target:
            assert b"tau = p[N_GAIN] * u" in data
            return data.replace(b"tau = p[N_GAIN] * u", b"tau = 2.0 * p[N_GAIN] * u")
        return data

    monkeypatch.setattr(cache, "_save_disk_cache", lambda: None)
    monkeypatch.setattr(cache, "_read", edited)
    monkeypatch.setattr(cache, "_parsed", {})
    monkeypatch.setattr(codegen, "_by_text", {})
    assert codegen.key(OFSTSM, text) != before_key
    assert cache.code_digest(text) != before_code
    # A file no kernel of this set reaches does not enter its key.
    monkeypatch.setattr(cache, "_read", real)
    monkeypatch.setattr(cache, "_parsed", {})
    monkeypatch.setattr(codegen, "_by_text", {})
    assert codegen.key(OFSTSM, text) == before_key


@pytest.mark.parametrize("tool", ["aofstsm", "numba", "llvmlite", "numpy", "python"])
def test_each_toolchain_version_enters_the_key(monkeypatch, tool):
    text = codegen.source(OFSTSM)
    before_key, before_code = codegen.key(OFSTSM, text), cache.code_digest(text)
    real = cache.toolchain()
    assert set(real) == {"aofstsm", "numba", "llvmlite", "numpy", "python"}
    monkeypatch.setattr(cache, "toolchain", lambda: {**real, tool: real[tool] + ".post1"})
    monkeypatch.setattr(codegen, "_by_text", {})
    assert codegen.key(OFSTSM, text) != before_key
    assert cache.code_digest(text) != before_code


def test_imports_resolve_relative_submodule_and_function_level_forms():
    source = (
        "from . import gl\nfrom .soe import soe_fit\nimport numpy\n"
        "def f():\n    if True:\n        from aofstsm import maths\n"
    )
    found = cache.imports(source, "aofstsm.fractional", True)
    assert set(found) == {
        "aofstsm.fractional.gl",
        "aofstsm.fractional.soe",
        "numpy",
        "aofstsm.maths",
    }


# --------------------------------------------------------------------------------------------
# 3. Every row records its code; resume re-runs a row of other code
# --------------------------------------------------------------------------------------------


def test_results_and_frames_carry_the_code():
    configs = [RunConfig(T=0.02), RunConfig(T=0.02, seed=3)]
    batch = simulate_batch(configs)
    expected = codegen.code(engine.members(configs[0]))
    assert len(expected) == 64 and int(expected, 16) >= 0
    assert [r.code for r in batch] == [expected, expected]
    assert list(batch.to_pandas()["code"]) == [expected, expected]


def _sweep(root, resume):
    configs = [RunConfig(T=0.02, seed=s) for s in range(3)]
    jobs = [Job(i, [f"seed={i}"], config=c, resume=resume) for i, c in enumerate(configs)]
    return run_sweep(jobs, root, progress="off")


def _summary(root):
    return pq.ParquetDataset(str(root / "summary")).read().to_pandas()


def test_resume_reruns_jobs_whose_stored_code_differs(tmp_path, monkeypatch):
    root = tmp_path / "sweep"
    first = _sweep(root, resume=False)
    assert first.ok == 3
    code = codegen.code(engine.members(RunConfig()))
    assert set(_summary(root)["code"]) == {code}
    assert _sweep(root, resume=True).skipped == 3  # same code: already written

    monkeypatch.setattr(runner, "code_of", lambda config: "f" * 64)  # the code changed
    again = _sweep(root, resume=True)
    assert again.skipped == 0 and again.ok == 3
    rows = _summary(root)
    assert len(rows) == 3 and sorted(rows["job"]) == [0, 1, 2]  # replaced, not added


def test_a_single_runs_resume_counts_only_rows_of_the_same_code(tmp_path):
    from aofstsm.results import store

    root = tmp_path / "sweep"
    _sweep(root, resume=False)
    code = engine.code_of(RunConfig(T=0.02))
    ids = set(_summary(root)["run_id"])
    assert store.written_run_ids(root, code) == ids
    assert store.written_run_ids(root, "0" * 64) == set()


def test_resume_reruns_rows_written_before_the_code_column(tmp_path):
    root = tmp_path / "sweep"
    _sweep(root, resume=False)
    for part in (root / "summary").glob("part-*.parquet"):
        table = pq.read_table(part)
        pq.write_table(table.drop_columns(["code"]), part)
    again = _sweep(root, resume=True)
    assert again.skipped == 0 and again.ok == 3
    rows = _summary(root)
    assert len(rows) == 3 and rows["code"].notna().all()


# --------------------------------------------------------------------------------------------
# 4. A private kernel directory, or none
# --------------------------------------------------------------------------------------------


def test_the_kernel_directory_is_created_0700_whatever_the_umask(tmp_path, monkeypatch):
    monkeypatch.setenv("AOFSTSM_KERNEL_DIR", str(tmp_path / "a" / "kernels"))
    old = os.umask(0)
    try:
        path = cache.kernel_dir()
    finally:
        os.umask(old)
    assert path == tmp_path / "a" / "kernels"
    assert stat.S_IMODE(os.stat(path).st_mode) == 0o700


def test_kernel_directory_candidates_in_order(tmp_path, monkeypatch):
    monkeypatch.delenv("AOFSTSM_KERNEL_DIR", raising=False)
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "nb"))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert cache.candidates() == [
        tmp_path / "nb" / "aofstsm_kernels",
        tmp_path / "xdg" / "aofstsm" / "kernels",
    ]
    # An unusable first candidate (its parent is a file) falls through to the next.
    (tmp_path / "nb").write_text("")
    assert cache.kernel_dir() == tmp_path / "xdg" / "aofstsm" / "kernels"


def _refused(tmp_path, monkeypatch, caplog, path):
    monkeypatch.setenv("AOFSTSM_KERNEL_DIR", str(path))
    monkeypatch.setattr(cache, "_said", set())
    with caplog.at_level("WARNING", logger="aofstsm"):
        assert cache.kernel_dir() is None
    lines = [r.getMessage() for r in caplog.records]
    assert len(lines) == 1 and "\n" not in lines[0]
    return lines[0]


def test_a_symlinked_kernel_directory_is_refused(tmp_path, monkeypatch, caplog):
    (tmp_path / "real").mkdir(mode=0o700)
    (tmp_path / "link").symlink_to(tmp_path / "real")
    line = _refused(tmp_path, monkeypatch, caplog, tmp_path / "link")
    assert str(tmp_path / "link") in line and "symlink" in line


def test_a_group_or_world_writable_kernel_directory_is_refused(tmp_path, monkeypatch, caplog):
    path = tmp_path / "open"
    path.mkdir()
    os.chmod(path, 0o770)
    line = _refused(tmp_path, monkeypatch, caplog, path)
    assert "writable by others" in line and "770" in line


def test_a_kernel_directory_of_another_user_is_refused(tmp_path, monkeypatch, caplog):
    path = tmp_path / "theirs"
    path.mkdir(mode=0o700)
    me = os.getuid()
    monkeypatch.setattr(cache.os, "getuid", lambda: me + 1)  # as if another user owned it
    line = _refused(tmp_path, monkeypatch, caplog, path)
    assert f"owned by uid {me}" in line


def test_without_a_usable_directory_no_child_precompiles(tmp_path, monkeypatch):
    from aofstsm.kernels import precompile

    (tmp_path / "file").write_text("")
    monkeypatch.setenv("AOFSTSM_KERNEL_DIR", str(tmp_path / "file" / "kernels"))
    monkeypatch.setenv("AOFSTSM_PRECOMPILE", "1")
    monkeypatch.setattr(cache, "_said", set())
    assert precompile.enabled() is False


def test_without_a_usable_directory_the_run_goes_on_uncached(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    out, err = _run(tmp_path, tmp_path, AOFSTSM_KERNEL_DIR=str(blocker / "kernels"))
    assert out["status"] == "ok" and out["from_cache"] is False
    notices = [line for line in err.splitlines() if "kernel" in line]
    assert len(notices) == 2, err  # not usable; compiling in memory
    assert "uncached" in notices[-1]
    assert not list(tmp_path.rglob("aofstsm_kernel_*"))  # nothing written anywhere


# --------------------------------------------------------------------------------------------
# 5. A damaged kernel is discarded and recompiled
# --------------------------------------------------------------------------------------------


def _numba_files(caches, suffix):
    found = sorted((caches / "numba").rglob(f"aofstsm_kernel_*{suffix}"))
    assert found, f"no {suffix} file"
    return found


def test_damaged_kernel_files_are_discarded_and_recompiled(tmp_path):
    caches = tmp_path
    good, _ = _run(caches, tmp_path)
    assert good["status"] == "ok"

    for p in _numba_files(caches, ".nbi"):
        p.write_bytes(os.urandom(64))  # garbage index
    out, err = _run(caches, tmp_path)
    assert out["metrics"] == good["metrics"] and out["from_cache"] is False
    assert "damaged Numba cache" in err and err.count("\n") <= 2, err

    for p in _numba_files(caches, ".nbc"):
        p.write_bytes(p.read_bytes()[: p.stat().st_size // 2])  # truncated data
    out, err = _run(caches, tmp_path)
    assert out["metrics"] == good["metrics"] and out["from_cache"] is False
    assert "damaged Numba cache" in err, err

    (kernel,) = (caches / "kernels").glob("aofstsm_kernel_*.py")
    kernel.write_bytes(b"\xff\xfe\x00garbage" + os.urandom(256))  # binary garbage
    out, err = _run(caches, tmp_path)
    assert out["metrics"] == good["metrics"]
    assert "damaged kernel file" in err, err

    out, err = _run(caches, tmp_path)  # and the next process loads the good entry again
    assert out["from_cache"] is True and out["metrics"] == good["metrics"]
    assert "damaged" not in err


# --------------------------------------------------------------------------------------------
# 6. aofstsm-kernels list | show | clear
# --------------------------------------------------------------------------------------------

WRITE = (
    "from aofstsm.kernels import codegen; "
    "m = codegen.Members(('ofstsm',), ('state',), 'paper', 'two_link', 0); "
    "print(codegen.write_source(m)[0])"
)


def _kernels_cli(caches, *args):
    return subprocess.run(
        [sys.executable, "-m", "aofstsm.kernels.cli", *args],
        env=_env(caches),
        capture_output=True,
        text=True,
        timeout=120,
        stdin=subprocess.DEVNULL,
    )


def test_kernels_list_show_and_clear(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-c", WRITE], env=_env(tmp_path), capture_output=True, text=True
    )
    assert proc.returncode == 0, proc.stderr
    name = proc.stdout.strip()
    key = name.removeprefix("aofstsm_kernel_")
    kernels = tmp_path / "kernels"
    # A Numba entry of it, another of a kernel since removed, and a file that is not ours.
    pycache = kernels / "__pycache__"
    pycache.mkdir()
    (pycache / f"{name}.simulate_run-144.py311.nbi").write_bytes(b"x" * 10)
    (pycache / "aofstsm_kernel_0000.simulate_run-144.py311.nbc").write_bytes(b"x")
    (kernels / "notes.txt").write_text("mine")

    listed = _kernels_cli(tmp_path, "list")
    assert listed.returncode == 0, listed.stderr
    assert f"1 kernels in {kernels}" in listed.stdout
    (line,) = [ln for ln in listed.stdout.splitlines() if ln.startswith(key)]
    assert "controller=ofstsm observer=state trajectory=paper plant=two_link memory=0" in line

    shown = _kernels_cli(tmp_path, "show", key[:8])
    assert shown.returncode == 0, shown.stderr
    assert shown.stdout == (kernels / f"{name}.py").read_text()
    assert "from aofstsm.controllers.ofstsm import step as controller_step_0" in shown.stdout
    by_file = _kernels_cli(tmp_path, "show", f"{kernels}/{name}.py")
    assert by_file.stdout == shown.stdout
    unknown = _kernels_cli(tmp_path, "show", "zzzz")
    assert unknown.returncode == 2 and key in unknown.stderr

    refused = _kernels_cli(tmp_path, "clear")  # no --yes, no terminal: nothing removed
    assert refused.returncode == 1 and "--yes" in refused.stderr
    assert (kernels / f"{name}.py").exists()
    cleared = _kernels_cli(tmp_path, "clear", "--yes")
    assert cleared.returncode == 0, cleared.stderr
    # The kernel, its two Numba entries and the imports cache; not notes.txt.
    assert "removed 4 files" in cleared.stdout
    assert sorted(p.name for p in kernels.rglob("*") if p.is_file()) == ["notes.txt"]


# --------------------------------------------------------------------------------------------
# 7. The Numba internals the cache relies on
# --------------------------------------------------------------------------------------------

PROBE = r"""
import json, pathlib, sys, types
import numba
from numba import njit
from aofstsm.kernels import cache
path = pathlib.Path(sys.argv[1]) / "aofstsm_kernel_probe.py"
path.write_text("from numba import njit\n\n@njit(cache=True)\ndef f(x):\n    return x + 1\n")
module = types.ModuleType(path.stem)
module.__file__ = str(path)
sys.modules[path.stem] = module
exec(compile(path.read_text(), str(path), "exec"), module.__dict__)
d = module.f
c = d._cache
miss = c.load_overload(numba.float64(numba.float64), d.targetctx)
d(1.0)
print(json.dumps(dict(
    miss=miss is None,
    cache_path=str(c._cache_path),
    index=str(c._cache_file._index_name),
    index_exists=(pathlib.Path(c._cache_path) / c._cache_file._index_name).exists(),
    loaded_index=len(c._cache_file._load_index()),
    expected=[str(p) for p in cache.numba_dirs(path.parent)],
    files=[str(p) for p in cache.module_files(path)],
)))
"""


def test_numba_cache_internals_behave_as_the_kernel_cache_expects(tmp_path):
    (tmp_path / "src").mkdir()
    proc = subprocess.run(
        [sys.executable, "-c", PROBE, str(tmp_path / "src")],
        env=_env(tmp_path),
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    assert out["miss"]  # a miss is None (guard returns None to make Numba compile)
    assert out["cache_path"] == out["expected"][1]  # where numba_dirs looks
    assert out["index"].startswith("aofstsm_kernel_probe.") and out["index"].endswith(".nbi")
    assert out["index_exists"] and out["loaded_index"] == 1  # is_cached reads this
    names = [pathlib.Path(p).name for p in out["files"]]
    assert "aofstsm_kernel_probe.py" in names
    assert any(n.endswith(".nbi") for n in names) and any(n.endswith(".nbc") for n in names)


def test_the_imports_cache_on_disk_is_only_a_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("AOFSTSM_KERNEL_DIR", str(tmp_path))
    monkeypatch.setattr(cache, "_parsed", {})
    monkeypatch.setattr(cache, "_disk", None)
    text = codegen.source(OFSTSM)
    files = cache.reachable(text)
    saved = json.loads((tmp_path / cache._IMPORTS_FILE).read_text())
    assert len(saved) == len(files) + 1  # every walked file and the generated source
    # Damaged: ignored, parsed again, the same walk, and rewritten whole.
    (tmp_path / cache._IMPORTS_FILE).write_bytes(b"\x00garbage{")
    monkeypatch.setattr(cache, "_parsed", {})
    monkeypatch.setattr(cache, "_disk", None)
    assert cache.reachable(text) == files
    assert json.loads((tmp_path / cache._IMPORTS_FILE).read_text()) == saved
