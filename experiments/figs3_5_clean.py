"""Study `figs3_5_clean` (conf/experiment/figs3_5_clean.yaml):
runs, Parquet results, figures, metrics table.

python experiments/figs3_5_clean.py [--out DIR] [hydra overrides, e.g. T=2]
aofstsm experiment=figs3_5_clean                     # the same, into Hydra's run folder
aofstsm --multirun experiment=figs3_5_clean          # its runs as separate jobs
"""

from aofstsm.study.runner import main

if __name__ == "__main__":
    main("figs3_5_clean")
