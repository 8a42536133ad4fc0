"""Study `figs6_8_noise` (conf/experiment/figs6_8_noise.yaml):
runs, Parquet results, figures, metrics table.

python experiments/figs6_8_noise.py [--out DIR] [hydra overrides, e.g. T=2]
aofstsm experiment=figs6_8_noise                     # the same, into Hydra's run folder
aofstsm --multirun experiment=figs6_8_noise          # its runs as separate jobs
"""

from aofstsm.study.runner import main

if __name__ == "__main__":
    main("figs6_8_noise")
