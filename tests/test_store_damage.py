"""A damaged part file in a results directory is moved out of every reader's way.

A garbage summary part makes ``pd.read_parquet(D/summary)`` (and pyarrow.dataset, DuckDB,
polars) fail on the whole directory. The next write or load that holds the directory's lock
moves it, and its time-series partner, to ``D/_damaged/`` with a one-line warning naming it;
then every raw reader reads the directory again and sees the rows ``results.load`` gives.
"""

import os
import subprocess
import sys
import warnings

import pandas as pd
import pyarrow as pa
import pyarrow.dataset as pads
import pyarrow.parquet as pq
import pytest

import aofstsm
from aofstsm.results import store as dataset
from aofstsm.results.read import load
from aofstsm.sweep.runner import Job, run_sweep

GARBAGE = b"PAR1 not a parquet file"


def jobs(betas, first=0, resume=False, series=True):
    base = aofstsm.RunConfig(T=0.05).replace(**{"output.timeseries": series})
    return [
        Job(
            first + i,
            [f"controller.beta={b}"],
            base.replace(**{"controller.beta": b}),
            resume=resume,
        )
        for i, b in enumerate(betas)
    ]


def two_parts(root):
    """Two launches of two jobs each: two summary parts and their series; the first garbled."""
    assert run_sweep(jobs((0.3, 0.5)), root, progress="off").ok == 2
    first = dataset.part_files(root)[0]
    assert run_sweep(jobs((0.7, 0.9), first=2), root, progress="off").ok == 2
    first.write_bytes(GARBAGE)
    return first


def raw_readers(folder):
    """The rows of ``folder`` as each reader a user reaches for sees them (job numbers)."""
    out = {
        "pandas": sorted(pd.read_parquet(folder)["job"]),
        "pyarrow.dataset": sorted(
            pads.dataset(folder, format="parquet").to_table()["job"].to_pylist()
        ),
    }
    try:
        import duckdb
    except ImportError:  # pragma: no cover - a test extra
        pass
    else:
        glob = str(folder / "*.parquet")
        rows = duckdb.sql(f"select job from read_parquet('{glob}', union_by_name=true)").fetchall()
        out["duckdb"] = sorted(j for (j,) in rows)
    try:
        import polars as pl
    except ImportError:  # pragma: no cover - a test extra
        pass
    else:
        out["polars"] = sorted(pl.read_parquet(folder / "*.parquet")["job"].to_list())
    return out


def test_the_premise_a_garbage_part_breaks_every_raw_reader(tmp_path, compiled):
    two_parts(tmp_path)
    with pytest.raises(pa.ArrowException):
        pd.read_parquet(tmp_path / "summary")
    duckdb = pytest.importorskip("duckdb")
    with pytest.raises(duckdb.Error):
        duckdb.sql(f"select * from read_parquet('{tmp_path / 'summary' / '*.parquet'}')").fetchall()


def test_load_moves_a_garbage_part_out_and_raw_readers_read_again(tmp_path, compiled):
    top, tmp_path = tmp_path, tmp_path / "sweep"
    bad = two_parts(tmp_path)
    moved = tmp_path / "_damaged" / "summary" / bad.name
    with pytest.warns(UserWarning) as caught:
        df = load(tmp_path)
    (message,) = [str(w.message) for w in caught]
    assert message.startswith(f"cannot read {bad}: ")
    assert message.endswith(f"; moved to {moved}; its rows are left out")
    assert sorted(df["job"]) == [2, 3]
    assert not bad.exists() and moved.read_bytes() == GARBAGE  # kept, for whoever looks
    # Its time-series partner went with it: the pair stays a pair.
    assert (tmp_path / "_damaged" / "timeseries" / bad.name).is_file()
    assert not (tmp_path / "timeseries" / bad.name).exists()
    for reader, rows in raw_readers(tmp_path / "summary").items():
        assert rows == [2, 3], reader
    assert sorted(pd.read_parquet(tmp_path / "timeseries")["run_id"].unique()) == sorted(
        df["run_id"]
    )
    # The whole directory too: pyarrow's discovery skips the _damaged folder.
    whole = pads.dataset(tmp_path / "summary", format="parquet").count_rows()
    assert whole == 2
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # nothing left to warn about
        again = load(tmp_path)
        assert sorted(again["job"]) == [2, 3]
        # A folder above finds one results root, not the quarantine's summary/ as another.
        assert sorted(load(top)["job"]) == [2, 3]


def test_the_next_write_moves_it_and_resume_runs_its_jobs_again(tmp_path, compiled):
    bad = two_parts(tmp_path)
    again = jobs((0.3, 0.5, 0.7, 0.9), resume=True)
    with pytest.warns(UserWarning, match=f"cannot read {bad}: .*; moved to "):
        report = run_sweep(again, tmp_path, progress="off")
    assert report.ok == 2 and report.skipped == 2  # the damaged part's two jobs ran again
    assert (tmp_path / "_damaged" / "summary" / bad.name).read_bytes() == GARBAGE
    for reader, rows in raw_readers(tmp_path / "summary").items():
        assert len(rows) == 4 and len(set(rows)) == 4, (reader, rows)
    df = load(tmp_path)
    assert sorted(df["controller.beta"]) == [0.3, 0.5, 0.7, 0.9] and (df["status"] == "ok").all()


def test_a_damaged_series_part_is_moved_and_its_runs_run_again(tmp_path, compiled):
    assert run_sweep(jobs((0.3, 0.5)), tmp_path, progress="off").ok == 2
    (series,) = dataset.part_files(tmp_path, dataset.TIMESERIES)
    series.write_bytes(GARBAGE[:10])
    with pytest.warns(UserWarning, match=f"cannot read {series}: .*; moved to "):
        report = run_sweep(jobs((0.3, 0.5), resume=True), tmp_path, progress="off")
    assert report.ok == 2 and report.skipped == 0
    assert (tmp_path / "_damaged" / "timeseries" / series.name).is_file()
    assert len(pd.read_parquet(tmp_path / "timeseries")) == len(load(tmp_path, "timeseries")) > 0


def test_a_directory_another_process_writes_keeps_the_part_in_place(tmp_path, compiled):
    bad = two_parts(tmp_path)
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import fcntl, os, sys, time; fd = os.open(sys.argv[1], os.O_RDWR); "
            "fcntl.flock(fd, fcntl.LOCK_SH); print('held', flush=True); time.sleep(120)",
            str(tmp_path / dataset.LOCK_NAME),
        ],
        stdout=subprocess.PIPE,
    )
    try:
        assert holder.stdout.readline() == b"held\n"
        with pytest.warns(UserWarning) as caught:
            df = load(tmp_path)
    finally:
        holder.kill()
        holder.wait()
    (message,) = [str(w.message) for w in caught]
    assert message.startswith(f"cannot read {bad}: ")
    assert message.endswith("; its rows are left out") and "moved" not in message
    assert sorted(df["job"]) == [2, 3] and bad.read_bytes() == GARBAGE
    assert not (tmp_path / "_damaged").exists()


def test_a_planted_link_is_moved_as_a_link_never_through_it(tmp_path, compiled):
    assert run_sweep(jobs((0.3,), series=False), tmp_path, progress="off").ok == 1
    (good,) = dataset.part_files(tmp_path)
    victim = tmp_path / "victim.parquet"
    pq.write_table(pa.table({"job": [99]}), victim)
    link = tmp_path / "summary" / "part-000050-planted.parquet"
    os.symlink(victim, link)
    with pytest.warns(UserWarning, match="a symbolic link, which aofstsm never follows"):
        df = load(tmp_path)
    assert list(df["job"]) == [0]
    moved = tmp_path / "_damaged" / "summary" / link.name
    assert moved.is_symlink() and victim.is_file()  # the link moved; its target untouched
    assert sorted(pd.read_parquet(tmp_path / "summary")["job"]) == [0]
