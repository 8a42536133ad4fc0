"""CPU seconds a study spends drawing its figures (PNG + PDF), in this process.

    NUMBA_CACHE_DIR=<warm cache> python benchmarks/figures.py [--studies figs6_8_noise puma560]
        [--repeats 2]

Each study runs once to load its kernel, then ``--repeats`` times with its figures and as many
times with ``study.figures=[]`` (the same runs and tables, no figure), interleaved; the figure
time is the best CPU time (``time.process_time``) with figures minus the best without. A cold
``aofstsm experiment=paper`` spends most of its CPU time on its kernels' compiles and on these
figures (drawn in worker processes while the next part runs), so this is the figure half of it
on its own, free of the machine's drift between whole cold runs. Not a test: nothing is asserted.
"""

from __future__ import annotations

import argparse
import tempfile
import time


def cpu_of(study: str, overrides: list[str]) -> float:
    """CPU seconds of one ``run_study`` of ``study`` into a fresh directory."""
    from aofstsm.study.runner import run_study

    out = tempfile.mkdtemp(prefix="aofstsm-figures-")
    start = time.process_time()
    run_study(study, overrides, output_dir=out, log=lambda *a: None)
    return time.process_time() - start


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--studies", nargs="+", default=["figs6_8_noise", "puma560"])
    parser.add_argument("--repeats", type=int, default=2)
    a = parser.parse_args(argv)
    import matplotlib

    matplotlib.use("Agg")
    out = {}
    for study in a.studies:
        cpu_of(study, ["study.figures=[]"])  # the kernel loaded (or compiled), untimed
        drawn, bare = [], []
        for _ in range(a.repeats):
            drawn.append(cpu_of(study, []))
            bare.append(cpu_of(study, ["study.figures=[]"]))
        out[study] = min(drawn) - min(bare)
        print(
            f"{study}: figures {out[study]:.2f} s CPU (best with {min(drawn):.2f} s, without "
            f"{min(bare):.2f} s, {a.repeats} repeats)",
            flush=True,
        )
    print(f"all: figures {sum(out.values()):.2f} s CPU")
    return out


if __name__ == "__main__":
    main()
