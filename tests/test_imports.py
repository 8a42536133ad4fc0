"""The package's import graph has no cycle, and every module imports alone in a fresh
interpreter (a cycle shows up as a half-initialised module, depending on which comes first).

The graph counts every ``import`` of an aofstsm module, at module level and inside functions
(a deferred import still ties the two modules together); only ``if TYPE_CHECKING:`` blocks,
which never run, are left out.
"""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("aofstsm", "hydra_plugins")


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


MODULES = {
    _module_name(p): p
    for package in PACKAGES
    for p in sorted((ROOT / package).rglob("*.py"))
    if "__pycache__" not in p.parts
}


def _type_checking_lines(tree) -> set[int]:
    lines = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            for child in node.body:
                lines.update(range(child.lineno, (child.end_lineno or child.lineno) + 1))
    return lines


def imports_of(name: str) -> set[str]:
    """The aofstsm modules that module ``name`` imports (submodules resolved)."""
    path = MODULES[name]
    tree = ast.parse(path.read_text())
    skip = _type_checking_lines(tree)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(tree):
        if getattr(node, "lineno", None) in skip:
            continue
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*up, base] if base else up)
            targets = []
            for alias in node.names:
                sub = f"{base}.{alias.name}"
                targets.append(sub if sub in MODULES else base)
        else:
            continue
        found.update(t for t in targets if t in MODULES and t != name)
    return found


GRAPH = {name: imports_of(name) for name in MODULES}


def _cycles(graph) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on_stack, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in graph:
        if v not in index:
            visit(v)
    return out


def test_graph_sees_imports():
    # The checker itself: it must see a deferred import and resolve a submodule import.
    assert "aofstsm.engine.run" in GRAPH["aofstsm.cli"]
    assert "aofstsm.app.compose" in GRAPH["aofstsm.study.definitions"]
    assert _cycles({"a": {"b"}, "b": {"a"}, "c": set()}) == [["a", "b"]]


def test_import_graph_has_no_cycle():
    assert _cycles(GRAPH) == []


#: The floors of the package (docs: STYLE's "house"), bottom up; a module imports only from its
#: own floor or below. Keys are the top-level names under ``aofstsm``.
FLOORS = {
    # 1. maths and the parts (members and their contracts)
    **dict.fromkeys(
        (
            "_jit",
            "_lazy",
            "_version",
            "values",
            "family",
            "maths",
            "metrics",
            "noise",
            "plants",
            "observers",
            "fractional",
            "controllers",
            "trajectories",
            "actuators",
            "sensors",
        ),
        1,
    ),
    # 2. configuration beside the kernels
    "config": 2,
    "kernels": 2,
    # 3. the engine, and the NumPy diagnostics of a config
    "engine": 3,
    "diagnostics": 3,
    # 4. results; 5. work; 6. faces
    "results": 4,
    **dict.fromkeys(("sweep", "tuning", "plotting"), 5),
    **dict.fromkeys(("app", "study", "cli", "__main__", "dataset"), 6),
}

#: Imports that point up on purpose: none (``Result.to_pandas()``'s builder is registered by the
#: results floor, not imported by the engine).
UPWARD_ALLOWED: set[tuple[str, str]] = set()


def _floor(module: str) -> int:
    parts = module.split(".")
    if parts[0] == "hydra_plugins" or len(parts) == 1:
        return 6  # the Hydra plugin and the package's own face (aofstsm/__init__.py)
    return FLOORS[parts[1]]


def test_every_module_has_a_floor():
    unplaced = [m for m in MODULES if m.startswith("aofstsm.") and m.split(".")[1] not in FLOORS]
    assert unplaced == []


def test_no_import_points_up():
    upward = sorted(
        (m, d)
        for m, deps in GRAPH.items()
        for d in deps
        if _floor(d) > _floor(m) and (m, d) not in UPWARD_ALLOWED
    )
    assert upward == []


#: The member families' packages: the loop template may import none of them.
MEMBER_PACKAGES = (
    "aofstsm.plants",
    "aofstsm.trajectories",
    "aofstsm.controllers",
    "aofstsm.observers",
    "aofstsm.actuators",
    "aofstsm.sensors",
)


def _member_imports(graph_of: set[str]) -> list[str]:
    return sorted(m for m in graph_of if m.startswith(MEMBER_PACKAGES))


def test_the_loop_template_imports_no_member():
    # The code generator supplies every member import (aofstsm/kernels/codegen.py): a member
    # imported by the template would be compiled into, and keyed in, every kernel.
    assert _member_imports(GRAPH["aofstsm.kernels.loop_template"]) == []
    # the check sees a member import where there is one
    assert _member_imports(GRAPH["aofstsm.controllers.ofstsm"]) == ["aofstsm.controllers.aofstsm"]


@pytest.mark.parametrize(
    "module",
    [
        "aofstsm.study",
        "aofstsm.study.runner",
        "aofstsm.study.definitions",
        "aofstsm.cli",
        "aofstsm.app.compose",
        "aofstsm.results.store",
        "aofstsm.engine.result",
        "aofstsm.results.read",
        "aofstsm.results.frames",
        "hydra_plugins.aofstsm_batch.composer",
        "hydra_plugins.aofstsm_batch.launcher",
        "hydra_plugins.aofstsm_batch.sweeper",
    ],
)
def test_module_imports_alone(module):
    proc = subprocess.run(
        [sys.executable, "-c", f"import {module}"], capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 0, proc.stderr


def test_importing_the_study_leaves_matplotlibs_backend_alone():
    code = (
        "import matplotlib; matplotlib.use('svg'); import aofstsm.study, aofstsm.plotting.draw;"
        "print(matplotlib.get_backend())"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "svg"


def test_no_test_module_imports_another():
    # Shared test data lives in plain modules (tests/bad_values.py, tests/naive references),
    # so that a test file can be run, moved or deleted on its own.
    offenders = []
    for path in sorted((ROOT / "tests").glob("test_*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            offenders += [(path.name, n) for n in names if n.split(".")[0].startswith("test_")]
    assert offenders == []


def test_result_to_pandas_works_before_the_results_floor_is_imported():
    # The engine imports nothing above it: Result.to_pandas() is built by the builder that
    # aofstsm/__init__.py registers, which imports the results floor (and pandas) only then.
    code = (
        "import sys, numpy as np\n"
        "import aofstsm\n"
        "from aofstsm.engine.result import Result\n"
        "c = aofstsm.RunConfig()\n"
        "r = Result(c, 'ok', 1.0, np.full((c.n_joints, len(aofstsm.METRIC_NAMES)), 0.5))\n"
        "before = [m for m in ('pandas', 'aofstsm.results.frames') if m in sys.modules]\n"
        "frame = r.to_pandas()\n"
        "print(before, len(frame), frame['status'][0], frame['rmse_after'][0])\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["[]", "1", "ok", "0.5"]


@pytest.mark.parametrize(
    ("package", "target", "name"),
    [
        ("aofstsm.sweep", "aofstsm.sweep.runner", "run_sweep"),
        ("aofstsm.tuning", "aofstsm.tuning.search", "tune"),
        ("aofstsm.plotting", "aofstsm.plotting.draw", "save_figure"),
    ],
)
def test_a_package_forwards_its_names_to_one_submodule_when_asked(package, target, name):
    code = (
        "import importlib, sys\n"
        f"pkg = importlib.import_module({package!r})\n"
        f"print({target!r} in sys.modules)\n"
        f"print(getattr(pkg, {name!r}) is getattr(sys.modules[{target!r}], {name!r}))\n"
        "try:\n"
        "    pkg.no_such_name\n"
        "except AttributeError as err:\n"
        "    print(err)\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.splitlines() == [
        "False",
        "True",
        f"module {package!r} has no attribute 'no_such_name'",
    ]
