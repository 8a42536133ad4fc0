"""Study `puma560` (conf/experiment/puma560.yaml): the model-free claim beyond two joints.

AOFSTSM, FONFTSM and OFSTSM on the PUMA 560 tracking a sum of sines, SF and OF, with and
without noise; runs, Parquet results, figures, metrics table::

    python experiments/puma560.py [--out DIR] [hydra overrides, e.g. controller.k2_bar=60]
    aofstsm experiment=puma560                  # the same, into Hydra's run folder
"""

from pathlib import Path

from aofstsm.study.runner import main

if __name__ == "__main__":
    main("puma560", default_output=Path(__file__).resolve().parent / "results" / "puma560")
