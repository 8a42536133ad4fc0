"""Study `robustness` (conf/experiment/robustness.yaml):
runs, Parquet results, figures, metrics table.

python experiments/robustness.py [--out DIR] [hydra overrides, e.g. T=2]
aofstsm experiment=robustness                     # the same, into Hydra's run folder
aofstsm --multirun experiment=robustness          # its runs as separate jobs
"""

from aofstsm.study.runner import main

if __name__ == "__main__":
    main("robustness")
