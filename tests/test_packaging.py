"""The wheel carries ``conf/`` (every group and preset) and the ``batch`` launcher, found through
the package, so the CLI composes from an installed copy outside the repository.

The full installed path (a fresh venv, one run, a 2-job sweep, a preset) is ``.ci/wheel-check``,
which ``.ci/run`` runs after the test suite; here the wheel's contents and its composition.
"""

import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

import aofstsm
from aofstsm.app.compose import CONF_PATH, conf_dir

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def wheel(tmp_path_factory):
    out = tmp_path_factory.mktemp("dist")
    proc = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w", str(out), str(ROOT)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    (path,) = out.glob("aofstsm-*.whl")
    return path


def test_wheel_ships_every_config_file_and_the_launcher_plugin(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    conf = {p.relative_to(ROOT / "conf").as_posix() for p in (ROOT / "conf").rglob("*.yaml")}
    assert len(conf) > 30
    assert {f"aofstsm/conf/{c}" for c in conf} <= names
    for module in ("composer", "launcher", "sweeper", "optuna_trials"):
        assert f"hydra_plugins/aofstsm_batch/{module}.py" in names
    meta = zipfile.ZipFile(wheel).read(f"aofstsm-{aofstsm.__version__}.dist-info/METADATA")
    assert b"License-Expression: MIT" in meta and b"pyarrow>=14.0.1" in meta


def test_installed_wheel_composes_from_outside_the_repository(wheel, tmp_path):
    target = tmp_path / "site"
    subprocess.run(
        [sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target", str(target), wheel],
        check=True,
        capture_output=True,
        timeout=600,
    )
    env = dict(os.environ, PYTHONPATH=str(target))
    where = tmp_path / "elsewhere"
    where.mkdir()

    def run(*args):
        return subprocess.run(
            [sys.executable, *args], cwd=where, env=env, capture_output=True, text=True, timeout=300
        )

    probe = run(
        "-c",
        "import aofstsm, aofstsm.app.compose as c, hydra_plugins.aofstsm_batch as p;"
        "print(aofstsm.__file__); print(c.conf_dir()); print(p.__file__)",
    )
    assert probe.returncode == 0, probe.stderr
    assert all(line.startswith(str(target)) for line in probe.stdout.split()), probe.stdout
    # Every group and preset is listed; the batch launcher (a default) and a preset compose.
    helped = run("-m", "aofstsm", "--help")
    assert helped.returncode == 0, helped.stderr
    assert "beta_nu_grid" in helped.stdout and "plant: planar3" in helped.stdout
    shown = run("-m", "aofstsm", "--cfg", "all", "experiment=puma560")
    assert shown.returncode == 0, shown.stderr
    assert "BatchLauncher" in shown.stdout and "name: puma560" in shown.stdout


def test_conf_is_found_through_the_package():
    assert CONF_PATH == "pkg://aofstsm.conf"
    assert (Path(conf_dir()) / "config.yaml").is_file()


def test_version_prints_aofstsms_and_hydra_version_stays_available():
    from importlib.metadata import version

    proc = subprocess.run(
        [sys.executable, "-m", "aofstsm", "--version"], capture_output=True, text=True
    )
    assert proc.returncode == 0 and proc.stdout.startswith(f"aofstsm {aofstsm.__version__}")
    hydra = subprocess.run(
        [sys.executable, "-m", "aofstsm", "--hydra-version"], capture_output=True, text=True
    )
    assert hydra.returncode == 0 and f"Hydra {version('hydra-core')}" in hydra.stdout
    assert aofstsm.__version__ == version("aofstsm")


def test_every_package_of_the_checkout_is_in_the_wheel_list():
    """``[tool.setuptools] packages`` is written out (conf/ maps into the package): a new
    subpackage missing from it would import from the checkout and fail from a wheel."""
    import pathlib
    import tomllib

    root = pathlib.Path(__file__).resolve().parents[1]
    listed = set(
        tomllib.loads((root / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"]
    )
    found = {
        ".".join(p.parent.relative_to(root).parts)
        for top in ("aofstsm", "hydra_plugins")
        for p in (root / top).rglob("__init__.py")
    }
    assert found - {"aofstsm.conf"} <= listed, sorted(found - listed)
