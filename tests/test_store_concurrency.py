"""Several writers of one results directory at once, and damage to it (aofstsm.results.store).

Real processes write at the same moment (they start on a shared go file); real signals stop
them; the rows are then read by pandas, DuckDB and polars as well as by ``results.load``.
"""

import os
import resource
import signal
import subprocess
import sys
import textwrap
import time

import pandas as pd
import pytest

from aofstsm.results import store as dataset
from aofstsm.results.read import load, pivot

ENV = {**os.environ, "MPLBACKEND": "Agg"}

#: One writer process: 50 short jobs (T = 0.05 s, summary only) with its own seed, through
#: run_sweep (parts of 5 rows) or through write_job (one job per call, as the basic launcher
#: writes), starting when the go file appears.
WRITER = textwrap.dedent(
    """
    import os, sys, time
    from pathlib import Path
    import aofstsm
    from aofstsm.results import store as dataset
    from aofstsm.sweep.executors import LocalExecutor
    from aofstsm.sweep.runner import Job, run_sweep

    root, go, seed, mode = Path(sys.argv[1]), Path(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
    base = aofstsm.RunConfig(T=0.05, seed=seed).replace(**{"output.timeseries": False})
    aofstsm.simulate(base)  # the kernel loaded before the start, so that the writes overlap
    configs = [base.replace(**{"controller.beta": 0.1 + 0.01 * i}) for i in range(50)]
    while not go.exists():
        time.sleep(0.01)
    if mode == "sweep":
        jobs = [Job(i, [f"seed={seed}", f"beta#{i}"], c) for i, c in enumerate(configs)]
        report = run_sweep(
            jobs, root, executor=LocalExecutor(1), chunk_size=5, progress="off",
            writer_options={"flush_rows": 5},
        )
        assert report.ok == 50, report.line()
    else:
        for i, c in enumerate(configs):
            r = aofstsm.simulate(c)
            dataset.write_job(root, i, dataset.run_id(c), [f"seed={seed}", f"beta#{i}"], c, r)
    print("done", seed)
    """
)


def test_four_processes_write_fifty_jobs_each_into_one_directory_at_once(tmp_path):
    duckdb = pytest.importorskip("duckdb")
    polars = pytest.importorskip("polars")
    root, go = tmp_path / "sweep", tmp_path / "go"
    procs = [
        subprocess.Popen(
            [sys.executable, "-c", WRITER, str(root), str(go), str(seed), mode],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=ENV,
        )
        for seed, mode in [(1, "sweep"), (2, "sweep"), (3, "jobs"), (4, "jobs")]
    ]
    time.sleep(1.0)
    go.touch()
    outs = [p.communicate(timeout=600) for p in procs]
    for p, (_, err) in zip(procs, outs, strict=True):
        assert p.returncode == 0, err
        assert "Traceback" not in err
    frames = {
        "load": load(root),
        "pandas": pd.read_parquet(root / "summary"),
        "duckdb": duckdb.sql(f"SELECT * FROM read_parquet('{root}/summary/*.parquet')").df(),
        "polars": polars.read_parquet(f"{root}/summary/*.parquet").to_pandas(),
    }
    expected = {(s, round(0.1 + 0.01 * i, 12)) for s in (1, 2, 3, 4) for i in range(50)}
    for name, df in frames.items():
        assert len(df) == 200, name
        assert df["job"].is_unique and df["run_id"].is_unique, name
        assert (df["status"] == "ok").all(), name
        pairs = zip(df["seed"], df["controller.beta"], strict=True)
        got = {(int(s), round(float(b), 12)) for s, b in pairs}
        assert got == expected, name
    assert len(dataset.launches(root)) == 4  # one per process
    # Two sweep launches reserved disjoint job ranges; every number is below the total.
    assert set(frames["load"]["job"]) <= set(range(400))


def test_two_basic_launcher_sweeps_into_one_directory_at_once(tmp_path):
    common = ["-m", "controller.beta=range(0.1,0.99,0.04)", "T=0.2", "output=summary"]
    common += ["hydra/launcher=basic", f"hydra.sweep.dir={tmp_path}"]
    procs = [
        subprocess.Popen(
            [sys.executable, "-m", "aofstsm", *common, f"seed={seed}"],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=ENV,
        )
        for seed in (1, 2)
    ]
    outs = [p.communicate(timeout=600) for p in procs]
    for p, (_, err) in zip(procs, outs, strict=True):
        assert p.returncode == 0, err
    df = pd.read_parquet(tmp_path / "summary")
    assert len(df) == 46 and df["job"].is_unique and (df["status"] == "ok").all()
    assert sorted(df["seed"].value_counts().to_dict().items()) == [(1, 23), (2, 23)]
    # Two seeds per beta: pivot refuses to average them silently, naming the seed.
    with pytest.raises(ValueError, match=r"holds 2 different runs \(seed: 1, 2\)"):
        pivot(load(tmp_path), index="controller.beta", columns="controller.nu")
    table = pivot(load(tmp_path), index="controller.beta", columns="controller.nu", aggfunc="mean")
    assert table.shape == (23, 1)


def test_the_lock_waits_for_its_holder_and_times_out_naming_it(tmp_path):
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import sys, time, pathlib; from aofstsm.results import store as d\n"
            "with d.writer_lock(sys.argv[1]):\n"
            "    print('held', flush=True); time.sleep(2); pathlib.Path(sys.argv[2]).touch()",
            str(tmp_path),
            str(tmp_path / "ending"),
        ],
        stdout=subprocess.PIPE,
        text=True,
        env=ENV,
    )
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(dataset.DirectoryLocked, match=f"pid {holder.pid} on"):
            with dataset.writer_lock(tmp_path, timeout=0.2):
                pass
        with dataset.writer_lock(tmp_path, timeout=60):  # waits for the holder's release
            assert (tmp_path / "ending").exists()  # the holder's last act under the lock
        assert holder.wait(timeout=60) == 0
    finally:
        holder.kill()
        holder.wait()


# --------------------------------------------------------------------------------------------
# Planted symbolic links and damaged files
# --------------------------------------------------------------------------------------------

SMALL = ["-m", "controller.beta=0.3", "T=0.05", "output=summary"]


def cli(*args, **options):
    return subprocess.run(
        [sys.executable, "-m", "aofstsm", *args],
        capture_output=True,
        text=True,
        timeout=600,
        env=ENV,
        **options,
    )


@pytest.mark.parametrize("name", [".aofstsm.lock", "launches.jsonl", "grid.json"])
def test_a_planted_symlink_is_refused_and_its_target_untouched(tmp_path, name):
    victim = tmp_path / "victim.txt"
    victim.write_text("precious\n")
    root = tmp_path / "sweep"
    root.mkdir()
    (root / name).symlink_to(victim)
    proc = cli(*SMALL, f"hydra.sweep.dir={root}")
    assert proc.returncode == 1
    (line,) = proc.stderr.strip().splitlines()
    assert str(root / name) in line and "symbolic link" in line
    assert victim.read_text() == "precious\n" and (root / name).is_symlink()
    assert not (root / "summary").exists()  # refused before any run


def test_a_planted_symlink_part_is_not_read(tmp_path):
    other, root = tmp_path / "other", tmp_path / "sweep"
    assert cli(*SMALL, f"hydra.sweep.dir={other}").returncode == 0
    (root / "summary").mkdir(parents=True)
    (root / "summary" / "part-000000-planted.parquet").symlink_to(dataset.part_files(other)[0])
    with pytest.warns(UserWarning, match="symbolic link"):  # a reader without the lock
        assert dataset.written_run_ids(root) == set()
    with pytest.warns(UserWarning, match="symbolic link"):  # takes it, and moves the link out
        assert len(load(root)) == 0
    assert (root / "_damaged" / "summary" / "part-000000-planted.parquet").is_symlink()


def test_damaged_launch_lines_are_skipped_with_a_warning_naming_them(tmp_path):
    dataset.record_launch(tmp_path, {"command": "first"})
    path = tmp_path / "launches.jsonl"
    path.write_bytes(path.read_bytes()[:-9])  # a writer killed mid-line
    with open(path, "ab") as fh:
        fh.write(b"\n\x00\xff\xfe binary\n")
    assert dataset.record_launch(tmp_path, {"command": "second"}) == 2
    with pytest.warns(UserWarning) as caught:
        records = dataset.launches(tmp_path)
    assert [r["command"] for r in records] == ["second"] and records[0]["launch"] == 2
    messages = [str(w.message) for w in caught]
    assert messages == [
        f"{path} line 1 is not a launch record: skipped",
        f"{path} line 2 is not a launch record: skipped",
    ]


def test_launches_jsonl_as_a_directory_does_not_stop_a_sweep(tmp_path):
    (tmp_path / "launches.jsonl").mkdir()
    proc = cli(*SMALL, f"hydra.sweep.dir={tmp_path}")
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr and "launches.jsonl" in proc.stderr
    assert list(load(tmp_path)["status"]) == ["ok"]


def test_an_unreadable_summary_part_is_named_and_its_jobs_run_again(tmp_path):
    import aofstsm
    from aofstsm.sweep.runner import Job, run_sweep

    base = aofstsm.RunConfig(T=0.05).replace(**{"output.timeseries": False})
    jobs = [
        Job(i, [f"#{i}"], base.replace(**{"controller.beta": b})) for i, b in enumerate((0.3, 0.5))
    ]
    assert run_sweep(jobs, tmp_path, progress="off").ok == 2
    (part,) = dataset.part_files(tmp_path)
    part.write_bytes(b"PAR1 not a parquet file")
    again = [Job(j.num, j.overrides, j.config, resume=True) for j in jobs]
    with pytest.warns(UserWarning, match=f"cannot read {part}"):
        report = run_sweep(again, tmp_path, progress="off")
    assert report.ok == 2 and report.skipped == 0
    df = load(tmp_path)  # the launch moved the part out (tests/test_store_damage.py)
    assert sorted(df["controller.beta"]) == [0.3, 0.5] and df["job"].is_unique


def _limit_file_size(limit):
    def limit_it():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # EFBIG instead of a kill
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    return limit_it


def test_a_full_disk_at_the_grid_record_is_one_line_and_leaves_no_temporary(tmp_path):
    proc = cli(*SMALL, f"hydra.sweep.dir={tmp_path}", preexec_fn=_limit_file_size(200))
    assert proc.returncode == 1
    (line,) = proc.stderr.strip().splitlines()
    assert line.startswith(f"aofstsm: cannot write {tmp_path / 'grid.json'}") and "EFBIG" in line
    assert sorted(p.name for p in tmp_path.iterdir()) == [".aofstsm.lock"]


def test_hydras_files_in_a_sweep_dir_replace_a_planted_link_never_write_through(tmp_path):
    victim = tmp_path / "victim.txt"
    victim.write_text("precious\n")
    root = tmp_path / "sweep"
    (root / ".hydra").mkdir(parents=True)
    for name in ("multirun.yaml", ".hydra/config.yaml"):
        (root / name).symlink_to(victim)
    proc = cli(*SMALL, f"hydra.sweep.dir={root}")
    assert proc.returncode == 0, proc.stderr
    assert victim.read_text() == "precious\n"
    for name in ("multirun.yaml", ".hydra/config.yaml"):
        assert not (root / name).is_symlink() and "controller" in (root / name).read_text()
