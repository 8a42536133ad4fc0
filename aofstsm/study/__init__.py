"""Studies: the paper's experiments as runnable bundles (faces floor).

A study is a preset in ``conf/experiment/``: its ``hydra.sweeper.params`` grid (or its
``study.cases`` × ``study.axes``) names the runs; :func:`run_study` runs them as one batch,
writes Parquet results, figures, the metrics table and a report. ``study.include`` bundles
several studies (``paper``).
"""

from aofstsm.study.definitions import StudyRun, expand_study
from aofstsm.study.runner import run_study

__all__ = ["StudyRun", "expand_study", "run_study"]
