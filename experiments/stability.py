"""Study `stability` (conf/experiment/stability.yaml): heat maps of divergence and tracking,
AOFSTSM over L × N (OF) and β × ν (SF); runs, Parquet results, figure, metrics table::

    python experiments/stability.py [--out DIR] [hydra overrides, e.g. study.seeds=5]
    aofstsm experiment=stability                  # the same, into Hydra's run folder
"""

from pathlib import Path

from aofstsm.study.runner import main

if __name__ == "__main__":
    main("stability", default_output=Path(__file__).resolve().parent / "results" / "stability")
