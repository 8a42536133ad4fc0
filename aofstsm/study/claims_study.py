"""The claims study (``study.kind: claims``): ``conf/experiment/claims.yaml`` (a part of
``experiment=paper``), ``claims_sensitivity.yaml`` and ``compare.yaml``.

Every side's paired samples run as one batch (:func:`aofstsm.study.compare.claim_runs` names
them); the claims table is decided from the metrics table (:func:`aofstsm.study.compare.evaluate`).
"""

from __future__ import annotations

import time
from pathlib import Path

from aofstsm.study import claims as cl
from aofstsm.study.compare import (
    N_SAMPLES,
    claims_markdown,
    draw_claims,
    evaluate,
    sensitivity,
    with_horizon,
    write_claims,
)
from aofstsm.study.tables import metrics_table


def run_overrides(overrides) -> tuple[str, ...]:
    """The overrides a claims study expands its runs with (the user's, without time series):
    a study with parts plans its kernels over the same expansion, so it is made once."""
    return (*overrides, "output.timeseries=false")


def run(
    name: str,
    settings: dict,
    overrides=(),
    output_dir="results",
    threads=None,
    log=print,
    before_compile=None,
    memory_budget=None,
):
    """Run a claims study: every side's paired samples in one batch, then ``table.parquet``,
    ``claims.parquet``, ``claims_detail.parquet``, ``sensitivity.parquet`` and figures."""
    from aofstsm.config.tree import validate
    from aofstsm.engine.run import simulate_batch
    from aofstsm.study.definitions import expand_study
    from aofstsm.study.outputs import StudyOutcome, write_parquet, write_text

    out = Path(output_dir)
    overrides = run_overrides(overrides)
    runs = expand_study(name, overrides)
    configs = [validate(r.config) for r in runs]
    if before_compile is not None:
        before_compile(configs)
    start = time.perf_counter()
    batch = simulate_batch(configs, threads=threads, memory_budget=memory_budget)
    wall = time.perf_counter() - start
    log(f"{name}: {len(runs)} runs in {wall:.2f} s ({sum(r.diverged for r in batch)} diverged)")
    table = metrics_table(name, runs, batch, sliding=False)
    settings = with_horizon(settings, runs)
    frame = evaluate(table, settings, name)
    sens = sensitivity(table, settings, name, frame)
    meta = {
        "study": name,
        "overrides": list(overrides),
        "samples": int(settings.get("samples", N_SAMPLES)),
        "seed": int(settings.get("seed", 0)),
        "alpha": float(settings.get("alpha", cl.ALPHA)),
        "bound": float(settings.get("bound", 1.0e-2)),
        "band": float(settings.get("band", 2.0)),
    }
    files = [
        write_parquet(table, out / "table.parquet", meta),
        *write_claims(frame, out, meta),
        write_parquet(sens, out / "sensitivity.parquet", meta),
        write_text(claims_markdown(frame), out / "claims.md"),
    ]
    files += draw_claims(frame, sens, out, name)
    outcome = StudyOutcome(name, table, files)
    frame.attrs["sensitivity"] = sens
    outcome.claims = frame  # read by a bundle (paper) to write its own claims table
    return outcome
