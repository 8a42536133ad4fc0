"""The engine under a realistic rig (conf/experiment/realism.yaml, aofstsm/study/realism.py).

    python experiments/realism.py [--out DIR] [hydra overrides]

Chattering against the control period with the fitted slopes, the claims on a rig (torque
limits from the arm, a 14-bit encoder, a one-sample delay) and the events' recovery, into
``experiments/results/realism/`` (``slopes.parquet``, ``claims.parquet``, ``REPORT.md``,
figures). With ``--out`` nothing committed is touched.
"""

import sys
from pathlib import Path

from aofstsm.study.runner import main

HERE = Path(__file__).resolve().parent

if __name__ == "__main__":
    main("realism", sys.argv[1:], default_output=HERE / "results" / "realism")
