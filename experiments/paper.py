"""The paper's whole Section 5 (conf/experiment/paper.yaml), and this folder's README.

    python experiments/paper.py [--out DIR] [hydra overrides]

Runs every study of the ``paper`` preset into ``experiments/results/`` (Parquet results,
figures as PNG + PDF, the metrics table as Parquet + Markdown, REPORT.md) and regenerates
``experiments/README.md`` from that report, so no number in it is typed by hand.
"""

import sys
from pathlib import Path

from aofstsm.study.runner import main

HERE = Path(__file__).resolve().parent

if __name__ == "__main__":
    argv = sys.argv[1:]
    publish = not any(a == "--out" or a.startswith("--out=") for a in argv)
    main("paper", argv, default_output=HERE / "results")
    if publish:
        report = (HERE / "results" / "REPORT.md").read_text()
        # Figures are linked relative to results/; the README sits one folder up.
        (HERE / "README.md").write_text(report.replace("](", "](results/"))
        print(f"wrote {HERE / 'README.md'}")
