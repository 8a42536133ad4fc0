"""The fair comparison study (conf/experiment/tuned_comparison.yaml, aofstsm/study/comparison.py).

    python experiments/tuned_comparison.py [--out DIR] [hydra overrides]
    python experiments/tuned_comparison.py [--out DIR] --report-only   # REPORT.md from Parquet

Tunes AOFSTSM, OFSTSM, FONFTSM (SF/OF x no noise/paper noise) and the baselines STA, BL-SMC and
CT-PD (SF/OF, no noise) with the same budget rule over several sampler seeds (batches added until
the plateau rule holds, up to a cap), under an in-loop torque saturation from the arm and a
chattering bound; re-runs printed and tuned gains on held-out splits, checks the paper's claims
under both, draws each controller's Pareto fronts (three settings) and the best-so-far curves,
and writes everything (Parquet, PNG, REPORT.md) into ``experiments/results/tuned_comparison/``;
then regenerates ``experiments/TUNED.md`` from that report. With ``--out`` nothing committed is
touched.
"""

import sys
from pathlib import Path

from aofstsm.study.runner import main

HERE = Path(__file__).resolve().parent

if __name__ == "__main__":
    argv = sys.argv[1:]
    publish = not any(a == "--out" or a.startswith("--out=") for a in argv)
    if "--report-only" in argv:  # rewrite REPORT.md (and TUNED.md) from the Parquet files
        from aofstsm.study.comparison import report
        from aofstsm.study.outputs import write_text

        folder = HERE / "results" / "tuned_comparison"
        if not publish:
            folder = Path(argv[argv.index("--out") + 1])
        write_text(report(folder), folder / "REPORT.md")
    else:
        main("tuned_comparison", argv, default_output=HERE / "results" / "tuned_comparison")
    if publish:
        report = (HERE / "results" / "tuned_comparison" / "REPORT.md").read_text()
        # Figures are linked relative to results/tuned_comparison/; TUNED.md sits two up.
        for sub in ("pareto", "figures"):
            report = report.replace(f"]({sub}/", f"](results/tuned_comparison/{sub}/")
        (HERE / "TUNED.md").write_text(report)
        print(f"wrote {HERE / 'TUNED.md'}")
