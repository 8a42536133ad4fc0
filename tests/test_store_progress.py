"""A resume says what it does while it indexes the rows already written: a start line, a running
count of parts and rows in the progress bar's style, and an end line."""

import re
import time

import numpy as np
import pyarrow as pa

from aofstsm.results import store as dataset
from aofstsm.sweep.progress import Progress
from aofstsm.sweep.runner import SweepState


def synthetic_parts(root, sizes):
    """Summary parts of finished rows (every column of the schema), ``sizes`` rows each."""
    schema = dataset.summary_schema()
    start = 0
    for k in sizes:
        cols = {f.name: pa.nulls(k, f.type) for f in schema}
        cols["run_id"] = pa.array([f"{i:016x}" for i in range(start, start + k)])
        cols["job"] = pa.array(np.arange(start, start + k))
        cols["status"] = pa.array(["ok"] * k)
        cols["finished_at"] = pa.array(np.full(k, 1_700_000_000_000), pa.timestamp("ms", tz="UTC"))
        cols["overrides"] = pa.array([f"seed={i}" for i in range(start, start + k)])
        dataset.write_part(
            pa.table(cols, schema=schema), root / "summary", f"part-{start:06d}-x.parquet"
        )
        start += k


def test_indexing_shows_a_running_count_of_parts_and_rows(tmp_path, capsys, monkeypatch):
    synthetic_parts(tmp_path, [3, 5, 7])
    read = dataset.pq.read_table

    def slow(*args, **kwargs):  # each part takes longer than the bar's redraw interval
        time.sleep(0.25)
        return read(*args, **kwargs)

    monkeypatch.setattr(dataset.pq, "read_table", slow)
    lines = []
    state = SweepState(tmp_path, {"jobs": 1}, log=lines.append, progress="bar")
    err = capsys.readouterr().err
    counts = re.findall(r"\] (\d+)/3 parts  (\d+) rows  ", err)
    assert counts == [("1", "3"), ("2", "8"), ("3", "15")]
    assert err.startswith("\r[") and err.endswith("\n")  # one redrawn line, ended
    assert lines[0] == f"indexing the 3 summary parts in {tmp_path} ..."
    assert re.fullmatch(r"indexed 15 rows in \d+\.\d s", lines[1])
    assert state.index.rows == 15


def test_a_fresh_directory_says_nothing(tmp_path, capsys):
    lines = []
    SweepState(tmp_path, {"jobs": 1}, log=lines.append, progress="bar")
    assert lines == [] and capsys.readouterr().err == ""


def test_the_count_in_a_log_prints_lines_not_redraws(tmp_path, capsys):
    synthetic_parts(tmp_path, [2, 2])
    SweepState(tmp_path, {"jobs": 1}, log=lambda line: None, progress="auto")  # not a terminal
    err = capsys.readouterr().err
    assert "\r" not in err
    assert err.splitlines()[-1].startswith("[########################] 2/2 parts  4 rows  ")


def test_progress_names_its_unit():
    class Sink:
        text = ""

        def write(self, s):
            self.text += s

        def flush(self):
            pass

    sink = Sink()
    bar = Progress(4, "bar", stream=sink, unit="parts")
    bar.note = "10 rows"
    bar.update(4)
    assert "] 4/4 parts  10 rows  " in sink.text and "parts/s" in sink.text
    runs = Progress(2, "bar", stream=sink)
    assert "] 0/2 runs  0.0 runs/s" in runs.text()
