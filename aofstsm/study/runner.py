"""Run a study: one batch, Parquet results, figures, the metrics table."""

from __future__ import annotations

import json
import time
from pathlib import Path

import pandas as pd

from aofstsm._version import __version__
from aofstsm.config.tree import validate
from aofstsm.engine.run import foresee_kernels, plan_kernels, simulate_batch
from aofstsm.results import store as dataset
from aofstsm.study import drawing
from aofstsm.study.definitions import expand_study, study_settings
from aofstsm.study.outputs import StudyOutcome, write_parquet, write_text
from aofstsm.study.tables import (  # noqa: F401 - TABLE_METRICS re-exported
    MD_COLUMNS,
    TABLE_METRICS,
    markdown_table,
    metrics_table,
)


class DirectoryTaken(ValueError):
    """A study pointed at a directory that holds results it did not write."""


def _own_parts(name: str, output_dir: Path) -> list[Path]:
    """The parts in ``output_dir`` that an earlier run of study ``name`` wrote (its summary
    parts carry ``aofstsm.study`` in their schema metadata), which a rerun replaces.

    Raises :class:`DirectoryTaken` when any other part is there (a sweep's, another
    study's, one that cannot be read): a study owns its directory and never deletes rows it
    did not write.
    """
    import pyarrow.parquet as pq

    mine = json.dumps(name).encode()
    own, foreign = [], []
    for part in dataset.part_files(output_dir, dataset.SUMMARY):
        try:
            study = (pq.read_schema(part).metadata or {}).get(b"aofstsm.study")
        except (OSError, ValueError):
            study = None
        (own if study == mine else foreign).append(part)
    if foreign:
        raise DirectoryTaken(
            f"{output_dir} holds results that study {name} did not write ({len(foreign)} "
            f"summary parts, e.g. {foreign[0].name}): give the study an empty directory or "
            "one of its own"
        )
    series = {p.name: p for p in dataset.part_files(output_dir, dataset.TIMESERIES)}
    return own + [series[p.name] for p in own if p.name in series]


def _check_directories(name: str, overrides, output_dir: Path) -> None:
    """Every leaf study of ``name`` (its parts, recursively) may write its directory."""
    settings = study_settings(name, overrides)
    if settings.get("include"):
        for sub in settings["include"]:
            _check_directories(sub, overrides, output_dir / sub)
    elif settings.get("kind") != "tuned_comparison":
        _own_parts(name, output_dir)


def _progress_line(name: str, done: list, total: int, elapsed: float) -> str:
    """``paper: 3/11 parts, 41 runs, 20 s elapsed, about 53 s to go`` (the rest at the mean
    pace of the parts so far; the first parts compile, so the estimate errs long)."""
    runs = sum(len(c.table) for c in done)
    left = total - len(done)
    eta = f", about {elapsed / len(done) * left:.0f} s to go" if left else ", done"
    return f"{name}: {len(done)}/{total} parts, {runs} runs, {elapsed:.0f} s elapsed{eta}"


def _split_keys(split, figure: str) -> list[str]:
    """The keys ``study.figure_split`` splits ``figure`` by (:func:`figures.split_runs`): a list
    for every figure, or a mapping figure → list (a figure it does not name is drawn whole)."""
    if isinstance(split, dict):
        return list(split.get(figure) or [])
    return list(split or [])


def _part_overrides(settings: dict, overrides) -> tuple[str, ...]:
    """The overrides a study without parts expands its runs with: without time series where no
    figure of it needs them (robustness and stability draw from the table)."""
    if settings.get("kind") == "claims":
        from aofstsm.study.claims_study import run_overrides

        return run_overrides(overrides)
    if settings.get("kind") or settings.get("include"):
        return tuple(overrides)
    needs_series = any(f not in ("robustness", "stability") for f in settings.get("figures", []))
    return tuple(overrides) if needs_series else (*overrides, "output.timeseries=false")


def run_study(
    name: str,
    overrides=(),
    output_dir: str | Path = "results",
    threads=None,
    log=print,
    before_compile=None,
    memory_budget: int | None = None,
    figure_workers: int = 0,
) -> StudyOutcome:
    """Run study ``name`` (a ``conf/experiment/`` preset) and write its files under
    ``output_dir``: the runs as a Parquet dataset (``summary/``, and ``timeseries/`` when figures
    need it; :mod:`aofstsm.results.store`), ``table.parquet``, ``table.md`` and figures as PNG +
    PDF.

    ``overrides`` (Hydra grammar, e.g. ``["T=2"]``) apply to every run. ``figure_workers``: a
    study with parts draws its figures in that many worker processes while the next part runs
    (:mod:`aofstsm.study.drawing`; the calling script must then guard its top level with
    ``if __name__ == "__main__":``); the CLI uses 2, 0 draws in this process.
    """
    drawing.check_workers(figure_workers)
    output_dir = Path(output_dir)
    settings = study_settings(name, overrides)
    if (
        settings.get("kind") == "tuned_comparison"
    ):  # tunes, then compares (aofstsm.study.comparison)
        from aofstsm.study import comparison

        return comparison.run(name, settings, overrides, output_dir, log)
    if settings.get("kind") == "claims":  # paired comparisons decided by rules (study.compare)
        from aofstsm.study import claims_study

        return claims_study.run(
            name, settings, overrides, output_dir, threads, log, before_compile, memory_budget
        )
    if settings.get("kind") == "realism":  # control period, rig, events (aofstsm.study.realism)
        from aofstsm.study import realism

        return realism.run(
            name, settings, overrides, output_dir, threads, log, before_compile, memory_budget
        )
    if settings.get("include"):
        _check_directories(name, overrides, output_dir)  # before any run
        start = time.perf_counter()
        # Figures drawn while the next part runs; a dead worker's are drawn here at the end.
        # The workers start first: they import matplotlib while the parts are read.
        with drawing.figure_worker(figure_workers, log=log):
            # One kernel per (trajectory, plant, memory) for all parts, not one per part's mix.
            # Each part expanded with the overrides it will run with (expand_study keeps it).
            parts_settings = {s: study_settings(s, overrides) for s in settings["include"]}
            leaves = [s for s, st in parts_settings.items() if not st.get("include")]
            configs: list = []
            covers: dict = {}
            for sub in leaves:
                expanded = expand_study(sub, _part_overrides(parts_settings[sub], overrides))
                configs += [r.config for r in expanded]
                # A kernel the parts so far agree on compiles while the rest expands.
                covers = foresee_kernels(configs, covers)
            plan_kernels(configs)
            children = []
            parts = settings["include"]
            for sub in parts:
                part = run_study(
                    sub, overrides, output_dir / sub, threads, log, before_compile, memory_budget
                )
                children.append(part)
                log(_progress_line(name, children, len(parts), time.perf_counter() - start))
        table = pd.concat([c.table for c in children], ignore_index=True)
        files = [
            write_parquet(table, output_dir / "table.parquet", {"study": name}),
            write_text(markdown_table(table, MD_COLUMNS), output_dir / "table.md"),
        ]
        from aofstsm.study.compare import outcome_claims, write_claims

        claims = outcome_claims(children)  # every part's claims, Holm-adjusted together
        if claims is not None:
            files += write_claims(claims, output_dir, {"study": name})
        if settings.get("report"):
            from aofstsm.study.report import paper_report

            pngs = {
                p.stem: p.relative_to(output_dir).as_posix()
                for c in children
                for p in c.files
                if p.suffix == ".png"
            }
            command = " ".join(["aofstsm", f"experiment={name}", *overrides])
            text = paper_report(table, command, time.perf_counter() - start, pngs, claims)
            files.append(write_text(text, output_dir / "REPORT.md"))
        return StudyOutcome(name, table, files, children)

    overrides = _part_overrides(settings, overrides)
    runs = expand_study(name, overrides)
    configs = [validate(r.config) for r in runs]
    earlier = _own_parts(name, output_dir)  # refuses a directory holding others' rows
    if before_compile is not None:
        before_compile(configs)
    start = time.perf_counter()
    batch = simulate_batch(configs, threads=threads, memory_budget=memory_budget)
    wall = time.perf_counter() - start
    n_div = sum(r.diverged for r in batch)
    log(f"{name}: {len(runs)} runs in {wall:.2f} s ({n_div} diverged) -> {output_dir}")
    meta = {"study": name, "overrides": list(overrides), "version": __version__}
    # Runs go into the same Parquet dataset layout as a sweep (summary/, timeseries/), so
    # aofstsm.results.read.load(output_dir) reads a study's runs like any sweep's.
    writer = dataset.DatasetWriter(
        output_dir, {f"aofstsm.{k}": json.dumps(v, default=str) for k, v in meta.items()}
    )
    for job, (run, res) in enumerate(zip(runs, batch, strict=True)):
        writer.add(
            dataset.Record(
                job,
                dataset.run_id(run.config),
                list(run.overrides),
                run.config,
                res,
                finished_at=time.time(),
            )
        )
    writer.close()
    files = list(writer.parts)
    # A study is rerun whole: the parts of its earlier run are stale, so they go (after the new
    # ones are in place, so a killed rerun still leaves a complete dataset). Only those: a part
    # it did not write was refused above.
    for part in earlier:
        part.unlink(missing_ok=True)
    table = metrics_table(name, runs, batch)
    files.append(write_parquet(table, output_dir / "table.parquet", meta))
    files.append(write_text(markdown_table(table, MD_COLUMNS), output_dir / "table.md"))
    title = settings.get("title", name)
    for fig in settings.get("figures", []):
        path = output_dir / f"{name}_{fig}"
        if fig == "robustness":
            from aofstsm.study.robustness import METRICS

            spec = (settings["axes"], path, title, METRICS, settings.get("omitted"))
            files += drawing.draw(fig, table, *spec, path=path)
        elif fig == "stability":  # heat maps from the table (aofstsm.study.stability)
            files += drawing.draw(fig, table, settings["maps"], path, title, path=path)
        elif _split_keys(settings.get("figure_split"), fig):  # one figure per setting
            from aofstsm.study.figures import split_runs

            keys = _split_keys(settings["figure_split"], fig)
            for (suffix, what), idx in split_runs(runs, keys).items():
                sub = output_dir / f"{name}_{fig}_{suffix}"
                args = ([runs[i] for i in idx], [batch[i] for i in idx], sub, f"{title}: {what}")
                files += drawing.draw(fig, *args, path=sub)
        else:
            files += drawing.draw(fig, runs, list(batch), path, title, path=path)
    return StudyOutcome(name, table, files)


def run_study_job(
    name: str, overrides, output_dir, out=print, memory_budget: int | None = None
) -> StudyOutcome:
    """Run a ``conf/experiment/`` study (``aofstsm experiment=NAME``) into ``output_dir``,
    printing the compile notice, the kernel's start-up and a one-line summary through ``out``."""
    from aofstsm.app.startup import announce_compile, ready_line
    from aofstsm.engine.run import ensure_compiled

    start = time.perf_counter()
    # Every run is validated before the kernel compiles or a file is written; the compile
    # notice comes between the two (run_study's before_compile), so a bad config says nothing.
    try:
        outcome = run_study(
            name,
            overrides,
            output_dir,
            log=out,
            before_compile=lambda configs: announce_compile(out, configs=configs),
            memory_budget=memory_budget,
            figure_workers=2,
        )
    except DirectoryTaken as err:  # one line, before any run; nothing there is touched
        import sys

        print(f"aofstsm: {err}", file=sys.stderr)
        sys.exit(1)
    out(ready_line(ensure_compiled()))
    table = outcome.table
    runs = len(table) if outcome.runs is None else outcome.runs
    diverged = (
        int((table["status"] != "ok").sum()) if outcome.diverged is None else outcome.diverged
    )
    out(f"study {name}: {runs} runs, {diverged} diverged, {time.perf_counter() - start:.1f} s")
    report = Path(output_dir) / "REPORT.md"
    if report.exists():
        out(f"report: {report}")
    return outcome


def main(name: str, argv=None, default_output: str | Path | None = None) -> StudyOutcome:
    """Command-line entry of ``experiments/<name>.py``: ``[--out DIR] [hydra overrides ...]``."""
    import argparse

    parser = argparse.ArgumentParser(
        prog=f"experiments/{name}.py", description=f"Run the {name!r} study (conf/experiment/)."
    )
    parser.add_argument(
        "--out",
        default=str(default_output or Path("results") / name),
        help="output folder (default: %(default)s)",
    )
    parser.add_argument("overrides", nargs="*", help="Hydra overrides for every run, e.g. T=2")
    args = parser.parse_args(argv)
    import sys

    from aofstsm.config.tree import ConfigError

    try:
        return run_study_job(name, args.overrides, args.out)
    except ConfigError as err:  # refused before any run or write, like the CLI (exit 2)
        print(f"{parser.prog}: invalid config: {err}", file=sys.stderr)
        sys.exit(2)
