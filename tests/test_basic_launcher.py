"""The task function under Hydra's stock launchers (``hydra/launcher=basic``): each job writes
its own row (:func:`aofstsm.results.store.write_job`). What it must share with the batch
launcher: the grid identity check, the member columns of a refused row; and what it must not
cost: reading every part at every job."""

import collections
import os
import subprocess
import sys

import numpy as np
import pytest

import aofstsm
from aofstsm.engine.result import Result
from aofstsm.results import store
from aofstsm.results.read import load


def cli(*args):
    return subprocess.run(
        [sys.executable, "-m", "aofstsm", *args],
        capture_output=True,
        text=True,
        timeout=600,
        env={**os.environ, "MPLBACKEND": "Agg"},
    )


SHORT = ["T=0.1", "metrics.transient=0.05", "output=summary"]


def _refusal(proc) -> str:
    lines = [line for line in proc.stderr.splitlines() if "holds another grid" in line]
    assert proc.returncode == 1 and len(lines) == 1, proc.stdout + proc.stderr
    return lines[0]


@pytest.mark.parametrize("sweeper", ["batch", "basic"])
def test_the_basic_launcher_refuses_a_mixed_grid_with_the_batch_launchers_line(tmp_path, sweeper):
    first = cli("-m", "controller.beta=0.3,0.5", *SHORT, f"hydra.sweep.dir={tmp_path / 'd'}")
    assert first.returncode == 0, first.stderr
    mixed = [
        "-m",
        "controller.beta=0.3,0.5",
        "T=0.2",
        *SHORT[1:],
        f"hydra.sweep.dir={tmp_path / 'd'}",
    ]
    batch = _refusal(cli(*mixed))
    basic = _refusal(cli(*mixed, "hydra/launcher=basic", f"hydra/sweeper={sweeper}"))
    assert basic == batch
    assert "T = 0.1 there, 0.2 here" in basic
    assert len(load(tmp_path / "d")) == 2  # nothing of the refused launch was written
    # The same grid is no mixed grid, whichever launcher writes it.
    again = cli(
        "-m", "controller.beta=0.7,0.9", *SHORT, "hydra/launcher=basic", f"hydra/sweeper={sweeper}",
        f"hydra.sweep.dir={tmp_path / 'd'}",
    )  # fmt: skip
    assert again.returncode == 0, again.stderr
    assert sorted(load(tmp_path / "d")["controller.beta"]) == [0.3, 0.5, 0.7, 0.9]


def test_a_refused_job_under_the_basic_launcher_names_its_members(tmp_path):
    args = ["controller=ofstsm", "observer.feedback=state", "controller.beta=0.5,1.5", *SHORT]
    basic = cli("-m", *args, "hydra/launcher=basic", f"hydra.sweep.dir={tmp_path / 'basic'}")
    batch = cli("-m", *args, f"hydra.sweep.dir={tmp_path / 'batch'}")
    assert basic.returncode != 0 and batch.returncode != 0
    rows = {}
    for name in ("basic", "batch"):
        df = load(tmp_path / name).set_index("status")
        rows[name] = df.loc["invalid"]
    row = rows["basic"]
    assert "controller.beta" in row["message"]
    assert row["controller.kind"] == "ofstsm" and row["observer.feedback"] == "state"
    assert row["controller.beta"] == 1.5 and row["T"] == 0.1
    for column in ("controller.kind", "observer.feedback", "memory.kind", "plant.kind"):
        assert row[column] == rows["batch"][column]


def _reads(monkeypatch) -> list:
    calls = []
    read = store.pq.read_table

    def counting(path, *args, **kwargs):
        calls.append(str(path))
        return read(path, *args, **kwargs)

    monkeypatch.setattr(store.pq, "read_table", counting)
    return calls


def test_one_job_at_a_time_reads_each_part_once(tmp_path, monkeypatch):
    calls = _reads(monkeypatch)
    n = 40
    for k in range(n):
        assert store.write_job(tmp_path, k, f"invalid-{k}", [f"x={k}"], error="refused") == k
    # A new index at every job would read the first part n - 1 times, all parts n (n - 1) / 2
    # times; here each part is read once (read_index reads its columns, then its code).
    per_part = collections.Counter(calls)
    assert len(per_part) <= n and max(per_part.values()) <= 2
    assert sorted(load(tmp_path)["job"]) == list(range(n))


def test_a_writer_sees_the_parts_another_process_wrote_meanwhile(tmp_path):
    for k in range(3):
        store.write_job(tmp_path, k, f"mine-{k}", [f"x={k}"], error="refused")
    code = (
        "import sys\nfrom aofstsm.results import store\n"
        "for k in range(3):\n"
        "    store.write_job(sys.argv[1], k, f'theirs-{k}', [f'y={k}'], error='refused')\n"
    )
    subprocess.run([sys.executable, "-c", code, str(tmp_path)], check=True, timeout=300)
    store.write_job(tmp_path, 3, "mine-3", ["x=3"], error="refused")
    jobs = load(tmp_path)["job"].tolist()
    assert len(jobs) == 7 and len(set(jobs)) == 7  # no job number handed out twice


def test_resume_does_not_trust_a_row_whose_part_is_gone(tmp_path):
    config = aofstsm.RunConfig(T=0.1).replace(**{"output.timeseries": False})
    rid = store.run_id(config)
    result = Result(config, "ok", 0.1, np.zeros((config.n_joints, len(aofstsm.METRIC_NAMES))))
    store.write_job(tmp_path, 0, rid, ["T=0.1"], config, result)
    assert store.job_finished(tmp_path, rid)
    for part in store.part_files(tmp_path):
        part.unlink()
    assert not store.job_finished(tmp_path, rid)  # the index forgets what is no longer there


def test_a_refreshed_index_knows_the_finished_overrides_a_new_one_would(tmp_path):
    # The resume shortcut finds finished rows by their overrides text (JobIndex.finished_rows):
    # an index brought up to date part by part must know the same texts as one built afresh,
    # and forget the text of a row whose part is gone.
    base = aofstsm.RunConfig(T=0.1).replace(**{"output.timeseries": False})
    texts = [f"seed={k}" for k in range(3)]

    def known(index):
        return [
            None if p < 0 else tuple(index.row([p], c)[0] for c in ("run_id", "code", "part"))
            for p in index.finished_rows(texts)
        ]

    index = store.JobIndex(tmp_path)
    assert known(index) == [None] * 3
    for k in range(3):
        config = base.replace(seed=k)
        metrics = np.zeros((config.n_joints, len(aofstsm.METRIC_NAMES)))
        result = Result(config, "ok", 0.1, metrics)
        store.write_job(tmp_path, k, store.run_id(config), [texts[k]], config, result)
    index.refresh()
    assert None not in known(index) and known(index) == known(store.JobIndex(tmp_path))
    assert [hit[0] for hit in known(index)] == [
        store.run_id(base.replace(seed=k)) for k in range(3)
    ]
    first = store.part_files(tmp_path)[0]
    (gone,) = [t for t, hit in zip(texts, known(index), strict=True) if hit[2] == first.name]
    first.unlink()
    index.refresh()
    after = known(index)
    assert after[texts.index(gone)] is None and sum(hit is not None for hit in after) == 2
    assert after == known(store.JobIndex(tmp_path))


def test_an_optuna_study_under_the_basic_launcher_keeps_one_grid(tmp_path):
    pytest.importorskip("hydra_plugins.hydra_optuna_sweeper")
    d = tmp_path / "d"
    args = [
        "-m",
        "hydra/sweeper=aofstsm_optuna",
        "hydra/launcher=basic",
        "hydra.sweeper.n_trials=2",
        "hydra.sweeper.n_jobs=1",
        "controller.k1=interval(1,50)",  # searched: not part of the grid's identity
        f"hydra.sweeper.storage=sqlite:///{tmp_path / 'study.db'}",
        "hydra.sweeper.study_name=s",
        "output=summary",
        f"hydra.sweep.dir={d}",
    ]
    for _ in range(2):  # the study resumed: new gains, the same grid
        proc = cli(*args, "T=0.1")
        assert proc.returncode == 0, proc.stderr
    assert len(set(load(d)["controller.k1"])) == 4
    assert "T = 0.1 there, 0.2 here" in _refusal(cli(*args, "T=0.2"))
    assert len(load(d)) == 4
