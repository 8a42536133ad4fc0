"""Results that are true: run status, interrupts, write errors, sweep directories, one schema.

Real ``aofstsm --multirun`` subprocesses are signalled, locked out, size-limited and resumed;
the Parquet results are read by pandas, pyarrow.dataset, DuckDB and polars.
"""

import json
import os
import resource
import shlex
import signal
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pyarrow.dataset as pads
import pyarrow.parquet as pq
import pytest

import aofstsm
from aofstsm.engine import stop
from aofstsm.engine.run import check_slots, kernel_args
from aofstsm.kernels import layout as L
from aofstsm.results import store as dataset
from aofstsm.results.read import load

ENV = {**os.environ, "MPLBACKEND": "Agg"}


def cli(*args, cwd=None, **options):
    return subprocess.run(
        [sys.executable, "-m", "aofstsm", *args],
        capture_output=True,
        text=True,
        timeout=600,
        env=ENV,
        cwd=cwd,
        **options,
    )


def start(*args):
    return subprocess.Popen(
        [sys.executable, "-m", "aofstsm", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env=ENV,
    )


def wait_for(proc, text: bytes, timeout=300, stream="stderr") -> bytes:
    """Read the process's stderr (or stdout) until ``text`` appears (the progress bar has no
    newlines)."""
    pipe = getattr(proc, stream)
    seen = b""
    os.set_blocking(pipe.fileno(), False)
    deadline = time.monotonic() + timeout
    while text not in seen:
        assert proc.poll() is None, seen.decode(errors="replace")
        assert time.monotonic() < deadline, seen.decode(errors="replace")
        chunk = pipe.read()
        if chunk:
            seen += chunk
        time.sleep(0.05)
    os.set_blocking(pipe.fileno(), True)
    return seen


# --------------------------------------------------------------------------------------------
# Status: nothing reads as ok that did not run to T
# --------------------------------------------------------------------------------------------


def window(length):
    return aofstsm.RunConfig(T=0.5).replace(
        **{"memory.kind": "window", "memory.window_length": length, "output.timeseries": False}
    )


def huge_history():
    """A full-memory run whose history (2 joints x 1e11 steps x 8 bytes, 1.5 TB) cannot be
    allocated."""
    return aofstsm.RunConfig(T=1e8).replace(**{"memory.kind": "full", "output.timeseries": False})


def test_a_run_that_cannot_allocate_fails_and_the_others_run(compiled, monkeypatch):
    # A budget that believes the machine has memory it has not: the kernel meets the failure.
    monkeypatch.setattr(aofstsm.engine.budget, "default_budget", lambda: 2**62)
    batch = aofstsm.simulate_batch([window(1000), huge_history(), window(2000)])
    assert [r.status for r in batch] == ["ok", "failed", "ok"]
    assert "GiB" in batch[1].message
    assert np.isnan(batch[1].t_stop) and np.isnan(batch[1].metrics).all()
    assert batch[0].t_stop == 0.5 and np.isfinite(batch[2].overall["rmse"])
    # Alone (Numba raises the worker's error as SystemError): a failed result, no exception.
    (alone,) = aofstsm.simulate_batch([huge_history()])
    assert alone.status == "failed" and "GiB" in alone.message


def test_every_slot_is_checked_after_the_kernel():
    configs = [aofstsm.RunConfig(T=0.5, output=aofstsm.config.tree.OutputConfig(False))] * 5
    args = kernel_args(configs)
    status = np.array(
        [L.STATUS_OK, L.STATUS_OK, L.STATUS_NOT_RUN, L.STATUS_INTERRUPTED, L.STATUS_DIVERGED]
    )
    t_stop = np.array([0.5, 0.25, np.nan, 0.1, 0.3])
    names = [name for name, _ in check_slots(args, configs, status, t_stop, stopped=False)]
    assert names == ["ok", "failed", "failed", "interrupted", "diverged"]
    names = [name for name, _ in check_slots(args, configs, status, t_stop, stopped=True)]
    assert names[2] == "interrupted"
    assert args.allocate_outputs()[1].tolist() == [L.STATUS_NOT_RUN] * 5
    assert np.isnan(args.allocate_outputs()[2]).all()


def test_the_kernel_honours_the_stop_flag(compiled):
    config = aofstsm.RunConfig(T=0.5, output=aofstsm.config.tree.OutputConfig(False))
    args = kernel_args([config, config])
    flag = np.ones(1, dtype=np.int64)
    from aofstsm.engine.run import call_kernel

    _, status, t_stop, _ = call_kernel(args, flag)
    assert status.tolist() == [L.STATUS_NOT_RUN] * 2 and np.isnan(t_stop).all()
    # Set from another thread while the kernel runs (nogil): it stops at a poll point.
    # 3e6 steps of the default O(1) memory: about 2 s at 1.4e6 steps/s, so 0.5 s is mid-run.
    long = aofstsm.RunConfig(T=3000.0, output=aofstsm.config.tree.OutputConfig(False))
    args = kernel_args([long])
    outputs = args.allocate_outputs()
    stop.request()
    try:
        with stop.signals():  # clears the flag, as a new batch does
            import threading

            threading.Timer(0.5, stop.request).start()
            stop.run_in_thread(call_kernel, args, stop.FLAG, outputs, 1)
    finally:
        stop.FLAG[0] = 0
    _, status, t_stop, _ = outputs
    assert status[0] == L.STATUS_INTERRUPTED
    assert 0 < t_stop[0] < 3000.0
    assert round(t_stop[0] / 1e-3) % L.STOP_POLL_STEPS == 0


def test_one_bad_job_gets_its_row_and_never_aborts_the_sweep(tmp_path):
    proc = cli("-m", "T=0.2,1e9", "output=summary", f"hydra.sweep.dir={tmp_path}")
    assert proc.returncode != 0, proc.stdout + proc.stderr
    assert "Traceback" not in proc.stderr
    df = load(tmp_path).set_index("job")
    assert list(df.index) == [0, 1]
    assert df.loc[0, "status"] == "ok" and np.isfinite(df.loc[0, "rmse"])
    assert df.loc[1, "status"] in ("failed", "invalid") and df.loc[1, "T"] == 1e9
    assert df.loc[1, "message"]


# --------------------------------------------------------------------------------------------
# Interrupts: SIGINT / SIGTERM on a real sweep, then resume
# --------------------------------------------------------------------------------------------

# Four 3-s runs (full memory, T = 60 s), one per kernel call, on one thread; LONG[:4] is the
# grid itself (without the launcher options).
LONG = [
    "controller.beta=0.3,0.5,0.7,0.9",
    "T=60",
    "memory=full",
    "output=summary",
    "hydra.launcher.chunk_size=1",
    "hydra.launcher.threads=1",
    "hydra.launcher.progress=bar",
]


def test_sigint_keeps_finished_runs_and_resume_completes(tmp_path):
    proc = start("-m", *LONG, f"hydra.sweep.dir={tmp_path}")
    try:
        wait_for(proc, b"1/4 runs")
        time.sleep(1.0)  # well inside the second 3-s run
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    err = err.decode()
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    (line,) = [x for x in err.splitlines() if "stopped by SIGINT" in x]
    assert "kept 1 finished runs" in line and "3 interrupted" in line
    assert "resume=true" in line and f"hydra.sweep.dir={tmp_path}" in line
    df = load(tmp_path).set_index("job")
    assert list(df["status"]) == ["ok", "interrupted", "interrupted", "interrupted"]
    assert df.loc[0, "t_stop"] == 60.0
    assert 0 < df.loc[1, "t_stop"] < 60.0  # the kernel stopped inside the run
    assert np.isnan(df.loc[2, "t_stop"])  # never started
    # Resume: the same command with resume=true, exactly one row per job afterwards.
    resume = line.split("resume with: ", 1)[1].split()[1:]
    proc = cli(*[a for a in resume if "progress" not in a])
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "1 already written (resume)" in proc.stdout
    raw = pd.read_parquet(tmp_path / "summary")
    assert sorted(raw["job"]) == [0, 1, 2, 3] and (raw["status"] == "ok").all()
    assert len(dataset.launches(tmp_path)) == 2


def test_sigterm_and_a_second_grid_is_refused_while_the_first_writes(tmp_path):
    proc = start("-m", *LONG, f"hydra.sweep.dir={tmp_path}")
    try:
        wait_for(proc, b"1/4 runs")
        multirun_yaml = (tmp_path / "multirun.yaml").read_text()
        # Another grid (T = 30) into the live directory: refused before any work, in one line.
        second = cli(
            "-m", LONG[0], "T=30", *LONG[2:4], "resume=true", f"hydra.sweep.dir={tmp_path}"
        )
        assert proc.poll() is None
        proc.send_signal(signal.SIGTERM)
        out, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert second.returncode == 1
    (line,) = second.stderr.strip().splitlines()
    assert line == (
        f"aofstsm: {tmp_path} holds another grid (T = 60.0 there, 30.0 here): give this sweep "
        "another hydra.sweep.dir, or launch it with the same fixed config"
    )
    assert proc.returncode == 143, err.decode()
    assert "stopped by SIGTERM" in err.decode()
    df = load(tmp_path)
    assert df.loc[0, "status"] == "ok" and len(df) == 4
    assert len(dataset.launches(tmp_path)) == 1  # the refused writer recorded nothing
    assert (tmp_path / "multirun.yaml").read_text() == multirun_yaml


def test_sigint_under_the_basic_launcher_records_the_run_as_interrupted(tmp_path):
    args = ["-m", "hydra/launcher=basic", *LONG[:4], f"hydra.sweep.dir={tmp_path}"]
    args[2] = "controller.beta=0.3,0.5"
    args[3] = "T=120"  # about 4x the 3 s of T = 60: still running 2 s after it started
    proc = start(*args)
    try:
        wait_for(proc, b"#1 : controller.beta=0.5", stream="stdout")
        time.sleep(2.0)
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, err.decode()
    assert f"stopped by SIGINT; the run is recorded as interrupted in {tmp_path}" in err.decode()
    df = load(tmp_path).set_index("job")
    assert list(df["status"]) == ["ok", "interrupted"] and 0 < df.loc[1, "t_stop"] < 120.0
    proc = cli(*args, "resume=true")
    assert proc.returncode == 0, proc.stderr
    raw = pd.read_parquet(tmp_path / "summary")
    assert sorted(raw["job"]) == [0, 1] and (raw["status"] == "ok").all()


# --------------------------------------------------------------------------------------------
# Write errors: one line, what was written is kept
# --------------------------------------------------------------------------------------------


def _limit_file_size():
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # EFBIG instead of a kill
    resource.setrlimit(resource.RLIMIT_FSIZE, (64 << 10, 64 << 10))


def test_file_size_limit_is_one_line_and_keeps_what_was_written(tmp_path):
    grid = ["-m", "controller.beta=0.5", "T=2"]
    first = cli(*grid, "output=summary", f"hydra.sweep.dir={tmp_path}")
    assert first.returncode == 0, first.stderr
    before = dataset.part_files(tmp_path, "summary")
    # The same grid with its time series: 2 s is about 1 MB per run, over the 64 KiB limit.
    proc = cli(
        *grid,
        f"hydra.sweep.dir={tmp_path}",
        preexec_fn=_limit_file_size,
    )
    assert proc.returncode == 1
    assert "Traceback" not in proc.stderr
    (line,) = [x for x in proc.stderr.splitlines() if "cannot write" in x]
    assert "EFBIG" in line and str(tmp_path / "timeseries") in line and "kept" in line
    assert dataset.part_files(tmp_path, "summary") == before
    assert not list(tmp_path.glob("*/.part-*.tmp"))
    assert list(load(tmp_path)["controller.beta"]) == [0.5]


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only directories")
def test_read_only_directory_is_one_line(tmp_path):
    (tmp_path / "summary").mkdir()
    (tmp_path / "summary").chmod(0o555)
    try:
        proc = cli("-m", "T=0.1", "output=summary", f"hydra.sweep.dir={tmp_path}")
    finally:
        (tmp_path / "summary").chmod(0o755)
    assert proc.returncode == 1 and "Traceback" not in proc.stderr
    assert "cannot write" in proc.stderr and "EACCES" in proc.stderr


def test_a_sweep_dir_that_cannot_be_made_is_one_line(tmp_path):
    (tmp_path / "file").write_text("x")
    proc = cli("-m", "T=0.1", "output=summary", f"hydra.sweep.dir={tmp_path}/file/sweep")
    assert proc.returncode == 1 and "Traceback" not in proc.stderr
    (line,) = proc.stderr.strip().splitlines()
    assert line.startswith(f"aofstsm: cannot write {tmp_path}/file/sweep")
    assert "ENOTDIR" in line or "EEXIST" in line


def test_write_part_fsyncs_and_reports_os_errors(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    table = dataset.summary_table([])
    with pytest.raises(dataset.DatasetWriteError, match=r"cannot write .*file/summary/p: .*"):
        dataset.write_part(table, blocker / "summary", "p")


# --------------------------------------------------------------------------------------------
# Sweep directories: identity, launches, one row per job, dead writers' temporaries
# --------------------------------------------------------------------------------------------


def test_clean_removes_only_dead_writers_temporaries(tmp_path):
    (tmp_path / "summary").mkdir()
    live = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    host = dataset._HOST
    keep = tmp_path / "summary" / f".part-000000-a.parquet.{host}.{live.pid}.tmp"
    gone = tmp_path / "summary" / f".part-000001-b.parquet.{host}.{dead.pid}.tmp"
    keep.write_bytes(b"x")
    gone.write_bytes(b"x")
    try:
        assert dataset.clean(tmp_path) == [gone]
        assert keep.exists() and not gone.exists()
    finally:
        live.kill()
        live.wait()


def test_job_numbers_never_collide_and_every_launch_is_kept(tmp_path):
    common = ["T=0.2", "output=decimated", f"hydra.sweep.dir={tmp_path}"]
    assert cli("-m", "controller.beta=0.1,0.5", *common).returncode == 0
    proc = cli("-m", "controller.beta=0.3,0.1", *common, "resume=true")
    assert proc.returncode == 0, proc.stderr
    df = load(tmp_path)
    assert dict(zip(df["controller.beta"], df["job"], strict=True)) == {0.1: 0, 0.5: 1, 0.3: 2}
    assert df["job"].is_unique and df["run_id"].is_unique
    ts = load(tmp_path, "timeseries", job=0)
    assert set(ts["run_id"]) == {df.set_index("job").loc[0, "run_id"]}
    launched = dataset.launches(tmp_path)
    assert [x["overrides"] for x in launched] == [
        ["controller.beta=0.1,0.5", *common[:2]],
        ["controller.beta=0.3,0.1", *common[:2], "resume=true"],
    ]
    assert all(common[2] in x["command"] for x in launched)
    assert list(df.set_index("job")["launch"]) == [0, 0, 1]


@pytest.mark.parametrize("launcher", ["batch", "basic"])
def test_resume_never_repeats_an_invalid_row(tmp_path, launcher):
    args = ["-m", f"hydra/launcher={launcher}", "controller.beta=0.5,1.5", "T=0.2"]
    args += ["output=summary", f"hydra.sweep.dir={tmp_path}"]
    assert cli(*args).returncode == 1
    assert cli(*args, "resume=true").returncode == 1
    raw = pd.read_parquet(tmp_path / "summary")
    assert sorted(raw["status"]) == ["invalid", "ok"] and sorted(raw["job"]) == [0, 1]


def test_the_grid_streams_through_the_launcher_in_batches(tmp_path):
    proc = cli(
        "-m",
        "controller.beta=0.1,0.2,0.3,0.4,0.5",
        "T=0.1",
        "output=summary",
        "hydra.sweeper.max_batch_size=2",
        f"hydra.sweep.dir={tmp_path}",
    )
    assert proc.returncode == 0, proc.stderr
    (line,) = [x for x in proc.stdout.splitlines() if x.startswith("aofstsm: ")]
    assert "5 runs: 5 ok" in line and "3 kernel calls" in line
    # One progress bar over the whole grid, not one per batch.
    assert "5/5 runs" in proc.stderr and "2/2 runs" not in proc.stderr
    df = load(tmp_path)
    assert list(df["job"]) == [0, 1, 2, 3, 4] and len(dataset.launches(tmp_path)) == 1
    assert len(dataset.part_files(tmp_path)) == 3  # one part per batch: nothing accumulates


# --------------------------------------------------------------------------------------------
# One schema that every reader reads
# --------------------------------------------------------------------------------------------


def test_every_reader_reads_a_mixed_sweep_dir_whole(tmp_path):
    duckdb = pytest.importorskip("duckdb")
    polars = pytest.importorskip("polars")
    common = ["T=0.2", "output=summary", f"hydra.sweep.dir={tmp_path}"]
    # Basic launcher: an invalid job and a valid one; then a 3-joint grid and a composition
    # error into it. Both launchers now record the grid's identity and refuse another grid, so
    # the mixed directory is one from before grids were recorded: grid.json removed.
    cli("-m", "hydra/launcher=basic", "controller.beta=1.5,0.5", *common)
    three = ["plant=planar3", "trajectory=sines", "controller.N=[1.99,0.398,0.035]"]
    (tmp_path / dataset.GRID).unlink()
    cli("-m", *three, "controller.beta=0.5,0.6", *common, "resume=true")
    cli("-m", *three, "controller.beta=abc,0.7", *common, "resume=true")
    parts = dataset.part_files(tmp_path)
    assert len(parts) >= 4
    schemas = {pq.read_schema(p).remove_metadata() for p in parts}
    assert len(schemas) == 1
    (schema,) = schemas
    assert schema == dataset.summary_schema().remove_metadata()
    n_rows = 6
    frames = {
        "pandas": pd.read_parquet(tmp_path / "summary"),
        "pyarrow": pads.dataset(tmp_path / "summary", format="parquet").to_table().to_pandas(),
        "duckdb": duckdb.sql(f"SELECT * FROM read_parquet('{tmp_path}/summary/*.parquet')").df(),
        "polars": polars.read_parquet(f"{tmp_path}/summary/*.parquet").to_pandas(),
    }
    for name, df in frames.items():
        assert len(df) == n_rows and list(df.columns) == schema.names, name
    df = frames["pandas"].set_index("job").sort_index()
    assert sorted(df["status"]) == ["invalid", "invalid", "ok", "ok", "ok", "ok"]
    three = df[df["n_joints"] == 3]
    assert len(three) == 3 and three["rmse_j3"].notna().all()
    two = df[(df["n_joints"] == 2) & (df["status"] == "ok")]
    assert len(two) == 1 and two["rmse_j2"].notna().all() and two["rmse_j3"].isna().all()
    assert df[df["status"] == "invalid"]["rmse"].isna().all()
    # SQL on dotted names: quoted.
    sql = (
        f"SELECT \"controller.beta\", rmse FROM read_parquet('{tmp_path}/summary/*.parquet') "
        "WHERE status = 'ok' AND n_joints = 3 ORDER BY 1"
    )
    assert [row[0] for row in duckdb.sql(sql).fetchall()] == [0.5, 0.6, 0.7]


def test_timeseries_parts_have_one_schema(tmp_path):
    results = aofstsm.simulate_batch([aofstsm.RunConfig(T=0.05)])
    table = dataset.timeseries_table([("x", results[0])])
    assert table.schema.remove_metadata() == dataset.TIMESERIES_SCHEMA


# --------------------------------------------------------------------------------------------
# Hydra behaviour
# --------------------------------------------------------------------------------------------


def test_chdir_with_the_basic_launcher_writes_to_the_sweep_dir(tmp_path):
    proc = cli(
        "-m",
        "hydra/launcher=basic",
        "hydra.job.chdir=true",
        "hydra.sweep.dir=rel/sweep",
        "controller.beta=0.5",
        "T=0.1",
        "output=summary",
        cwd=tmp_path,
    )
    assert proc.returncode == 0, proc.stderr
    assert len(load(tmp_path / "rel" / "sweep")) == 1
    assert not (tmp_path / "rel" / "sweep" / "0" / "rel").exists()
    assert f"results: {tmp_path / 'rel' / 'sweep'} (summary/)" in proc.stdout


def test_output_summary_names_only_what_was_written(tmp_path):
    proc = cli("-m", "T=0.1", "output=summary", f"hydra.sweep.dir={tmp_path}")
    assert proc.returncode == 0
    assert f"results: {tmp_path} (summary/)" in proc.stdout
    assert not (tmp_path / "timeseries").exists()


@pytest.mark.parametrize(
    "option",
    [
        "executor=bogus",
        "progress=loud",
        "threads=0",
        "chunk_size=0",
        "chunk_size=-3",
        "max_chunk_bytes=-1",
    ],
)
def test_launcher_options_are_validated(tmp_path, option):
    proc = cli("-m", "T=0.1", f"hydra.launcher.{option}", f"hydra.sweep.dir={tmp_path}")
    key = option.split("=")[0]
    assert proc.returncode == 2, proc.stderr
    assert f"hydra.launcher.{key} = " in proc.stderr and "Traceback" not in proc.stderr
    assert not (tmp_path / "summary").exists()


def test_json_of_the_config_round_trips(tmp_path):
    from aofstsm.sweep.runner import Job, run_sweep

    config = aofstsm.RunConfig(T=0.05)
    run_sweep([Job(0, [], config=config)], tmp_path, progress="off")
    row = load(tmp_path).iloc[0]
    assert aofstsm.config.tree.from_dict(json.loads(row["config"])) == config


def test_the_batch_driver_runs_every_run_once_and_keeps_a_failing_run_to_itself():
    from aofstsm.kernels.batch import run_batch

    calls = []
    out = np.zeros(7)

    def step_loop(r, target):
        calls.append(r)
        if r == 3:
            raise MemoryError("no room for run 3")
        target[r] = r + 1.0

    for threads in (1, 2, 16):
        calls.clear()
        out[:] = 0.0
        errors = run_batch(step_loop, 7, (out,), threads)
        assert sorted(calls) == list(range(7))
        assert list(errors) == [3] and isinstance(errors[3], MemoryError)
        assert out.tolist() == [1.0, 2.0, 3.0, 0.0, 5.0, 6.0, 7.0]


# --------------------------------------------------------------------------------------------
# A study owns its directory
# --------------------------------------------------------------------------------------------


def test_a_study_refuses_a_directory_holding_a_sweeps_rows(tmp_path):
    sweep = ["-m", "controller.beta=0.3,0.5", "T=0.2", "output=summary"]
    assert cli(*sweep, f"hydra.sweep.dir={tmp_path}").returncode == 0
    before = load(tmp_path)
    proc = cli("experiment=fig2_beta", "T=0.2", f"hydra.run.dir={tmp_path}")
    assert proc.returncode == 1
    (line,) = proc.stderr.strip().splitlines()
    assert line.startswith(f"aofstsm: {tmp_path} holds results that study fig2_beta did not")
    pd.testing.assert_frame_equal(load(tmp_path), before)  # nothing deleted, nothing added


def test_a_study_rerun_replaces_only_its_own_rows(tmp_path):
    from aofstsm.study.runner import DirectoryTaken, run_study

    first = run_study("fig2_beta", ["T=0.2"], tmp_path, log=lambda *_: None)
    run_study("fig2_beta", ["T=0.2"], tmp_path, log=lambda *_: None)
    df = load(tmp_path)
    assert len(df) == 3 and sorted(df["controller.beta"]) == [0.1, 0.5, 0.99]
    assert not any(p.exists() for p in first.files if p.parent.name == "summary")
    # Another study into the same directory: refused before any run, the first one's rows kept.
    with pytest.raises(DirectoryTaken, match="study figs3_5_clean did not write"):
        run_study("figs3_5_clean", ["T=0.2"], tmp_path, log=lambda *_: None)
    pd.testing.assert_frame_equal(load(tmp_path), df)


# --------------------------------------------------------------------------------------------
# Raw readers see one row per job; a missing series is not "already written"
# --------------------------------------------------------------------------------------------


def _rows(df):
    return sorted(zip(df["job"], df["run_id"], df["status"], strict=True))


def _raw_rows(root) -> int:
    return sum(pq.ParquetFile(p).metadata.num_rows for p in dataset.part_files(root))


def test_a_killed_resume_is_compacted_by_the_next_launch(tmp_path):
    args = ["-m", *LONG, f"hydra.sweep.dir={tmp_path}"]
    proc = start(*args)
    try:
        wait_for(proc, b"1/4 runs")
        proc.send_signal(signal.SIGINT)  # job 0 ok, jobs 1-3 interrupted
        proc.communicate(timeout=120)
        assert proc.returncode == 130
        # One job per batch, so each batch's row is on disk when the batch ends.
        proc = start(*args, "resume=true", "hydra.sweeper.max_batch_size=1")
        deadline = time.monotonic() + 300
        while _raw_rows(tmp_path) <= 4:  # job 1's ok row beside its interrupted one
            assert proc.poll() is None and time.monotonic() < deadline
            time.sleep(0.05)
        proc.send_signal(signal.SIGKILL)  # inside job 2's 3-s run: no compaction
        proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert len(pd.read_parquet(tmp_path / "summary")) > 4  # the killed launch left them
    done = cli(*args, "resume=true")
    assert done.returncode == 0, done.stderr
    assert "2 already written (resume)" in done.stdout
    raw = pd.read_parquet(tmp_path / "summary")
    assert _rows(raw) == _rows(load(tmp_path)) and len(raw) == 4
    assert (raw["status"] == "ok").all() and sorted(raw["job"]) == [0, 1, 2, 3]


def test_resume_reruns_a_job_whose_series_part_is_gone(tmp_path):
    args = ["-m", "controller.beta=0.3,0.5", "T=0.2", "output=decimated"]
    args.append(f"hydra.sweep.dir={tmp_path}")
    assert cli(*args).returncode == 0
    for part in dataset.part_files(tmp_path, "timeseries"):
        part.unlink()
    proc = cli(*args, "resume=true")
    assert proc.returncode == 0, proc.stderr
    assert "already written" not in proc.stdout and "2 runs: 2 ok" in proc.stdout
    df = load(tmp_path)
    assert len(pd.read_parquet(tmp_path / "summary")) == 2 and sorted(df["job"]) == [0, 1]
    assert set(load(tmp_path, "timeseries")["run_id"]) == set(df["run_id"])


@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="figure workers need two cores")
def test_a_killed_figure_worker_costs_no_figure(tmp_path):
    from aofstsm.engine.run import simulate_batch
    from aofstsm.study import drawing
    from aofstsm.study.definitions import expand_study

    runs = expand_study("fig2_beta", ["T=0.2"])
    results = simulate_batch([r.config for r in runs])
    lines = []
    with drawing.figure_worker(1, log=lines.append):
        pool = drawing._state["pool"]
        first = drawing.draw("position", runs, results, tmp_path / "a", "a", path=tmp_path / "a")
        for proc in list(pool._processes.values()):  # as the OOM killer would
            os.kill(proc.pid, signal.SIGKILL)
            proc.join(timeout=60)
        second = drawing.draw("position", runs, results, tmp_path / "b", "b", path=tmp_path / "b")
    assert all(p.is_file() and p.stat().st_size > 0 for p in first + second)
    (line,) = lines
    assert line.startswith("figure worker died (pid ") and "killed by SIGKILL" in line
    assert sorted(line.split("drawn in this process instead: ")[1].split(", ")) == ["a", "b"]
    assert not list(tmp_path.glob(".*.tmp")) and not list(tmp_path.glob("*.tmp"))


def test_sigint_between_kernel_calls_keeps_rows_and_names_the_resume_command(tmp_path):
    # 30 batches of one short job: most of the time goes to composing and writing, outside
    # any kernel call, where a SIGINT used to end with a bare "stopped by SIGINT".
    grid = ["-m", "controller.beta=range(0.1,0.99,0.03)", "T=0.05", "output=summary"]
    args = [*grid, "hydra.sweeper.max_batch_size=1", f"hydra.sweep.dir={tmp_path}"]
    proc = start(*args)
    try:
        deadline = time.monotonic() + 300
        while _raw_rows(tmp_path) < 2:
            assert proc.poll() is None and time.monotonic() < deadline
            time.sleep(0.02)
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    err = err.decode()
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    (line,) = [x for x in err.splitlines() if "stopped by SIGINT" in x]
    assert "kept " in line and f"hydra.sweep.dir={tmp_path}" in line
    kept = int(line.split("kept ")[1].split()[0])
    assert kept == (load(tmp_path)["status"] == "ok").sum() >= 2
    resume = shlex.split(line.split("resume with: ", 1)[1])  # a shell command, quoted
    assert resume[0] == "aofstsm" and resume[-1] == "resume=true"
    done = cli(*resume[1:])
    assert done.returncode == 0, done.stderr
    raw = pd.read_parquet(tmp_path / "summary")
    assert len(raw) == 30 and raw["job"].is_unique and (raw["status"] == "ok").all()


def test_trials_of_a_stopped_tuning_launch_are_marked_fail_on_resume(tmp_path):
    optuna = pytest.importorskip("optuna")
    pytest.importorskip("hydra_plugins.hydra_optuna_sweeper")
    db = f"sqlite:///{tmp_path / 'study.db'}"
    args = ["--multirun", "hydra/sweeper=aofstsm_optuna", "hydra.sweeper.sampler.seed=7"]
    args += ["controller.k1=interval(1,50)", f"hydra.sweeper.storage={db}"]
    args += ["hydra.sweeper.study_name=stopped", f"hydra.sweep.dir={tmp_path / 'sweep'}"]
    args += ["T=120", "memory=full", "output=summary", "hydra.launcher.progress=bar"]
    proc = start(*args, "hydra.sweeper.n_trials=2", "hydra.sweeper.n_jobs=2")
    try:
        wait_for(proc, b"Launching 2 jobs", stream="stdout")  # 2 trials asked
        time.sleep(2.0)  # inside their kernel call (T = 120 s of full memory: several seconds)
        proc.send_signal(signal.SIGINT)
        proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130
    study = optuna.load_study(study_name="stopped", storage=db)
    assert [t.state.name for t in study.trials] == ["RUNNING", "RUNNING"]
    done = cli(*args, "T=120", "hydra.sweeper.n_trials=1", "hydra.sweeper.n_jobs=1")
    assert done.returncode == 0, done.stderr
    assert "Trials #0, #1 of an interrupted launch were still RUNNING" in done.stdout + done.stderr
    study = optuna.load_study(study_name="stopped", storage=db)
    assert [t.state.name for t in study.trials] == ["FAIL", "FAIL", "COMPLETE"]
