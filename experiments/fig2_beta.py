"""Study `fig2_beta` (conf/experiment/fig2_beta.yaml):
runs, Parquet results, figures, metrics table.

python experiments/fig2_beta.py [--out DIR] [hydra overrides, e.g. T=2]
aofstsm experiment=fig2_beta                     # the same, into Hydra's run folder
aofstsm --multirun experiment=fig2_beta          # its runs as separate jobs
"""

from aofstsm.study.runner import main

if __name__ == "__main__":
    main("fig2_beta")
