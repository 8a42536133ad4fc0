"""What a Hydra user relies on: each job's ``.log`` file holds the job's lines (Hydra's job
logging) while the terminal shows them as before; ``--info`` prints once; before a compile the
command says so."""

import os
import subprocess
import sys

import pytest

from aofstsm import MetricsConfig, RunConfig
from aofstsm.app import startup


def cli(*args, env=None):
    return subprocess.run(
        [sys.executable, "-m", "aofstsm", *args],
        capture_output=True,
        text=True,
        timeout=300,
        env=dict(os.environ, **(env or {})),
    )


def test_job_log_file_gets_the_lines_the_terminal_shows(tmp_path, compiled):
    proc = cli("T=0.2", "metrics.transient=0.1", "output=summary", f"hydra.run.dir={tmp_path}")
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    # The terminal: the messages alone, as print wrote them (no logging prefix).
    assert any(line.startswith("kernel ready in ") for line in lines), proc.stdout
    assert lines[-1] == f"results: {tmp_path} (summary/)"  # output=summary: no time series
    text = (tmp_path / "aofstsm.log").read_text()
    assert "kernel ready in " in text and f"results: {tmp_path}" in text
    assert "rmse_after" in text and "[INFO]" in text  # the file keeps Hydra's timestamped format


def test_info_prints_each_line_once():
    proc = cli("--info")
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.count("Installed Hydra Plugins") == 1


def test_kernel_cache_is_read_without_compiling(tmp_path, compiled):
    assert startup.kernel_is_cached()
    code = "from aofstsm.app.startup import kernel_is_cached; print(kernel_is_cached())"
    proc = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        env=dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "empty")),
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "False"


@pytest.mark.parametrize("cached", [False, True])
def test_compile_notice_comes_before_the_ready_line_only_when_compiling(monkeypatch, cached):
    from aofstsm import cli as app
    from aofstsm.engine import run as engine

    reason = None if cached else startup.REASONS["empty"]
    monkeypatch.setattr(startup, "compile_reason", lambda *args, **kw: reason)
    monkeypatch.setattr(startup, "_announced", set())
    info = engine.CompileInfo(0.25 if cached else 41.0, cached)
    monkeypatch.setattr(engine, "ensure_compiled", lambda *args, **kw: info)
    lines = []
    app.run_job(RunConfig(T=0.05, metrics=MetricsConfig(transient=0.0)), lines.append)
    ready = next(i for i, line in enumerate(lines) if line.startswith("kernel ready in"))
    notices = [i for i, line in enumerate(lines) if "compiling the simulation kernel" in line]
    assert notices == ([] if cached else [ready - 1])
    if not cached:
        assert "first run on this machine" in lines[ready - 1] and " s" in lines[ready - 1]


def test_compile_reason_tells_empty_new_and_changed(tmp_path, monkeypatch):
    # The reason is read from the kernel directory: none there, another member set there, or
    # this member set's kernel of other code there (its key differs, its header matches).
    from dataclasses import replace

    from aofstsm.engine import run as engine
    from aofstsm.kernels import codegen

    monkeypatch.setenv("AOFSTSM_KERNEL_DIR", str(tmp_path / "kernels"))
    monkeypatch.setattr(codegen, "is_cached", lambda members: False)
    sta = engine.members(RunConfig().replace(**{"controller.kind": "sta"}))
    paper = engine.members(RunConfig())
    assert startup.compile_reason(kernel=paper) == startup.REASONS["empty"]
    assert startup.compile_reason(kernel=sta) == startup.REASONS["new"]  # paper's file is there
    name, path = codegen.write_source(sta)
    older = path.with_name("aofstsm_kernel_0123456789abcdef0123.py")
    older.write_text(path.read_text())  # the same members under an older key
    path.unlink()
    assert startup.compile_reason(kernel=sta) == startup.REASONS["changed"]
    assert startup.compile_reason(kernel=replace(sta, plant="serial")) == startup.REASONS["new"]


def test_a_kernel_is_announced_once_per_process(monkeypatch):
    monkeypatch.setattr(startup, "compile_reason", lambda *a, **kw: startup.REASONS["new"])
    monkeypatch.setattr(startup, "_announced", set())
    lines = []
    configs = [RunConfig(), RunConfig().replace(**{"controller.beta": 0.5})]  # one kernel
    startup.announce_compile(lines.append, configs=configs)
    startup.announce_compile(lines.append, configs=configs)  # the next part: already said
    startup.announce_compile(lines.append, RunConfig().replace(**{"controller.kind": "sta"}))
    assert len(lines) == 2 and all("new member set" in line for line in lines)


def test_the_plugin_has_one_module_per_part_and_hydra_finds_each_there():
    from hydra.core.config_store import ConfigStore
    from hydra.core.plugins import Plugins
    from hydra.plugins.launcher import Launcher
    from hydra.plugins.sweeper import Sweeper

    def names(kind):
        return {f"{c.__module__}.{c.__name__}" for c in Plugins.instance().discover(kind)}

    assert "hydra_plugins.aofstsm_batch.launcher.BatchLauncher" in names(Launcher)
    assert "hydra_plugins.aofstsm_batch.sweeper.BatchSweeper" in names(Sweeper)
    store = ConfigStore.instance()
    for group, target in [
        ("hydra/launcher", "hydra_plugins.aofstsm_batch.launcher.BatchLauncher"),
        ("hydra/sweeper", "hydra_plugins.aofstsm_batch.sweeper.BatchSweeper"),
    ]:
        assert store.load(f"{group}/batch.yaml").node._target_ == target
    # After Hydra's scan (which executes each module again in place), the sweeper still knows
    # the launcher Hydra instantiates as the batch launcher.
    import importlib

    from hydra_plugins.aofstsm_batch import sweeper

    launcher = importlib.import_module("hydra_plugins.aofstsm_batch.launcher").BatchLauncher()
    assert sweeper._batch_launcher(launcher)
    assert not sweeper._batch_launcher(object())
