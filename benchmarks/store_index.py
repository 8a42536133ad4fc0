"""Time what a resume reads before its first run.

    python benchmarks/store_index.py 1000000            # the job index of N finished rows
    python benchmarks/store_index.py --resume 1000000   # a real resume command over them

The first: a directory of N finished summary rows (parts of 10,000 rows, every column of the
summary schema), timed through ``read_index``, ``superseded`` and ``JobIndex``.

The second: the grid ``aofstsm -m seed=range(0,N+1) T=0.01 output=summary``, whose first N jobs
are finished. One job runs for real (its row is the template); the N rows are its copies with
the seed, run id (the engine's own hash, checked against ``store.run_id`` on a sample), job
number and overrides of each job. Then ``... resume=true`` is started and the seconds from its
start to each line are printed: the last ``Launching`` line is the batch holding the one new
job, whose kernel call follows at once. The directory is removed afterwards.
"""

import json
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pyarrow as pa

from aofstsm.results import store

PER = 10_000  # rows per part, as the writer's default flush


def index_timing(n: int, per: int = PER) -> None:
    root = Path(tempfile.mkdtemp(prefix="aofstsm-index-"))
    schema = store.summary_schema()
    for start in range(0, n, per):
        k = min(per, n - start)
        cols = {f.name: pa.nulls(k, f.type) for f in schema}
        cols["run_id"] = pa.array([f"{i:016x}" for i in range(start, start + k)])
        cols["job"] = pa.array(np.arange(start, start + k))
        cols["status"] = pa.array(["ok"] * k)
        stamp = np.full(k, 1_700_000_000_000)
        cols["finished_at"] = pa.array(stamp, pa.timestamp("ms", tz="UTC"))
        cols["overrides"] = pa.array([f"controller.beta={i}" for i in range(start, start + k)])
        table = pa.table(cols, schema=schema)
        store.write_part(table, root / "summary", f"part-{start:06d}-x.parquet")
    t0 = time.perf_counter()
    tables = store.read_index(root)
    t1 = time.perf_counter()
    store.superseded(tables)
    t2 = time.perf_counter()
    store.JobIndex(root)
    t3 = time.perf_counter()
    print(
        f"{n} rows: read_index {t1 - t0:.2f} s, superseded {t2 - t1:.2f} s, "
        f"JobIndex (all of it) {t3 - t2:.2f} s"
    )
    shutil.rmtree(root)


GRID = ["T=0.01", "output=summary"]


def resume_timing(n: int, per: int = PER) -> None:
    from aofstsm.config import tree as cfg

    root = Path(tempfile.mkdtemp(prefix="aofstsm-resume-"))
    cli = [sys.executable, "-m", "aofstsm", "-m"]
    tail = [*GRID, f"hydra.sweep.dir={root}", "hydra.launcher.progress=off"]
    subprocess.run([*cli, "seed=range(0,1)", *tail], check=True, capture_output=True)
    (part,) = store.part_files(root)
    template = store.pq.read_table(part)
    part.unlink()
    text = template.column("overrides")[0].as_py()
    assert text == " ".join(["seed=0", *GRID]), text
    config_text = template.column("config")[0].as_py()
    assert '"seed": 0' in config_text, config_text[:200]
    config = cfg.from_dict(json.loads(config_text))
    payload = cfg.to_dict(config)

    def rid(seed):  # store.run_id without rebuilding the config: the same hash
        payload["seed"] = seed
        return store._hash(payload)

    for s in (0, 1, 12345):
        assert rid(s) == store.run_id(config.replace(seed=s))
    t0 = time.perf_counter()
    for start in range(0, n, per):
        seeds = np.arange(start, min(n, start + per))
        table = template.take(pa.array(np.zeros(len(seeds), dtype=np.int64)))
        text_seeds = [str(s) for s in seeds]
        columns = {
            "run_id": pa.array([rid(int(s)) for s in seeds]),
            "job": pa.array(seeds),
            "seed": pa.array(seeds),
            "overrides": pa.array([text.replace("seed=0", f"seed={s}", 1) for s in text_seeds]),
            "config": pa.array(
                [config_text.replace('"seed": 0', f'"seed": {s}') for s in text_seeds]
            ),
        }
        for name, column in columns.items():
            i = table.schema.get_field_index(name)
            table = table.set_column(i, table.schema.field(i), column.cast(table.schema[i].type))
        store.write_part(table, root / "summary", f"part-{start:06d}-{start:08x}.parquet")
    print(f"wrote {n} finished rows in {time.perf_counter() - t0:.0f} s", flush=True)
    start = time.monotonic()
    proc = subprocess.Popen(
        [*cli, f"seed=range(0,{n + 1})", *tail, "resume=true"],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    for line in proc.stdout:
        print(f"{time.monotonic() - start:7.2f} s  {line.rstrip()[:160]}", flush=True)
    proc.wait()
    print(f"resume of {n} finished jobs and 1 new: exit {proc.returncode}")
    shutil.rmtree(root)


if __name__ == "__main__":
    args = sys.argv[1:]
    if args and args[0] == "--resume":
        resume_timing(int(args[1]) if len(args) > 1 else 100_000)
    else:
        index_timing(int(args[0]) if args else 100_000)
