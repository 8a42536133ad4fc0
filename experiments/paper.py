"""The paper's whole Section 5 (conf/experiment/paper.yaml), and this folder's README.

    python experiments/paper.py [--out DIR] [hydra overrides]

Runs every study of the ``paper`` preset into ``experiments/results/`` (Parquet results,
figures as PNG + PDF, the metrics table as Parquet + Markdown, REPORT.md), then the studies of
their own that the report has a section for (the robustness sweep and the stability maps, into
``experiments/results/<name>/``), and regenerates ``experiments/README.md`` from the report
with those sections filled, so no number in it is typed by hand. With ``--out`` only the paper
preset runs (its REPORT.md says how to run the others).
"""

import sys
from pathlib import Path

import pandas as pd

from aofstsm.study.report import STANDALONE, fill_standalone
from aofstsm.study.runner import main

HERE = Path(__file__).resolve().parent

if __name__ == "__main__":
    argv = sys.argv[1:]
    publish = not any(a == "--out" or a.startswith("--out=") for a in argv)
    main("paper", argv, default_output=HERE / "results")
    if publish:
        results = HERE / "results"
        report = (results / "REPORT.md").read_text()
        for name in STANDALONE:
            outcome = main(name, ["--out", str(results / name), *argv])
            figures = {
                p.stem: p.relative_to(results).as_posix()
                for p in outcome.files
                if p.suffix == ".png"
            }
            table = pd.read_parquet(results / name / "table.parquet")
            report = fill_standalone(report, name, table, figures)
        # Figures are linked relative to results/; the README sits one folder up.
        (HERE / "README.md").write_text(report.replace("](", "](results/"))
        print(f"wrote {HERE / 'README.md'}")
