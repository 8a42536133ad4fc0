"""PUMA 560: AOFSTSM against the comparison controllers, SF and OF, with and without noise.

Issue 6 (the model-free claim beyond two joints). Composes ``conf/`` with ``+experiment=puma560``
and runs every controller kind in :data:`CONTROLLERS` (those this checkout has) × feedback
{state, output} × noise {none, paper}, then writes a Markdown table of computed metrics and
figures::

    python experiments/puma560.py                      # writes experiments/results/puma560/
    python experiments/puma560.py --out /tmp/p560 controller.k2_bar=60   # extra overrides

FONFTSM (the paper's comparison) is one more entry of :data:`CONTROLLERS`: it is picked up as
soon as ``aofstsm.controllers.CONTROLLER_KINDS`` knows it.
"""

from __future__ import annotations

import argparse
import itertools
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from hydra import compose, initialize_config_dir  # noqa: E402

import aofstsm  # noqa: E402
from aofstsm.cli import CONF_DIR, to_run_config  # noqa: E402
from aofstsm.controllers import CONTROLLER_KINDS  # noqa: E402
from aofstsm.kernels.layout import SIGNAL_NAMES  # noqa: E402

#: Controllers compared, in table order; kinds missing from this checkout are skipped.
CONTROLLERS = [k for k in ("aofstsm", "fonftsm", "ofstsm") if k in CONTROLLER_KINDS]
FEEDBACK = ("state", "output")
NOISE = ("none", "paper")
METRICS = (
    "rmse_after",
    "max_abs_e_after",
    "convergence_time",
    "chattering",
    "peak_torque",
    "control_effort",
)


def configs(overrides=()):
    """One RunConfig per (controller, feedback, noise) case, from the real ``conf/``."""
    cases = []
    with initialize_config_dir(config_dir=CONF_DIR, version_base=None):
        for kind, fb, nz in itertools.product(CONTROLLERS, FEEDBACK, NOISE):
            cfg = compose(
                config_name="config",
                overrides=[
                    "+experiment=puma560",
                    f"controller={kind}",
                    f"observer={fb}",
                    f"noise={nz}",
                    *overrides,
                ],
            )
            cases.append(((kind, fb, nz), to_run_config(cfg)))
    return cases


def _fmt(x):
    return "–" if not np.isfinite(x) else f"{x:.3g}"


def table(cases, batch) -> str:
    """Markdown table: overall metrics per case (joints combined, aofstsm.metrics.overall)."""
    head = "| controller | feedback | noise | status | " + " | ".join(METRICS) + " |"
    lines = [head, "|" + "---|" * (4 + len(METRICS))]
    for (kind, fb, nz), r in zip((c[0] for c in cases), batch, strict=True):
        status = r.status if not r.diverged else f"diverged at {r.t_stop:.3g} s"
        values = " | ".join(_fmt(r.overall[m]) for m in METRICS)
        lines.append(f"| {kind} | {fb} | {nz} | {status} | {values} |")
    return "\n".join(lines)


def joint_table(cases, batch, metric="rmse_after") -> str:
    n = batch[0].metrics.shape[0]
    head = "| controller | feedback | noise | " + " | ".join(f"joint {i + 1}" for i in range(n))
    lines = [head + " |", "|" + "---|" * (3 + n)]
    for (kind, fb, nz), r in zip((c[0] for c in cases), batch, strict=True):
        vals = " | ".join(_fmt(r.metric(metric, i)) for i in range(n))
        lines.append(f"| {kind} | {fb} | {nz} | {vals} |")
    return "\n".join(lines)


def figures(cases, batch, out: Path):
    e, tau = SIGNAL_NAMES.index("e"), SIGNAL_NAMES.index("tau")
    fig, axes = plt.subplots(2, 2, figsize=(11, 7), sharex=True, sharey=True)
    for ax, (fb, nz) in zip(axes.flat, itertools.product(FEEDBACK, NOISE), strict=True):
        for (key, _), r in zip(cases, batch, strict=True):
            if key[1:] == (fb, nz) and r.timeseries is not None:
                ax.semilogy(
                    r.t, np.linalg.norm(r.timeseries[:, :, e], axis=1) + 1e-12, lw=0.7, label=key[0]
                )
        ax.set_ylim(1e-4, 1.0)
        ax.set_title(f"{fb} feedback, noise: {nz}")
        ax.set_ylabel("‖q − q_d‖ [rad]")
        ax.legend()
    for ax in axes[1]:
        ax.set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(out / "tracking_error.png", dpi=110)
    plt.close(fig)
    fig, axes = plt.subplots(
        len(CONTROLLERS), 2, figsize=(11, 3.2 * len(CONTROLLERS)), squeeze=False, sharex=True
    )
    for row, kind in enumerate(CONTROLLERS):
        for col, nz in enumerate(NOISE):
            ax = axes[row, col]
            for (key, _), r in zip(cases, batch, strict=True):
                if key == (kind, "output", nz) and r.timeseries is not None:
                    for j in range(r.timeseries.shape[1]):
                        ax.plot(r.t, r.timeseries[:, j, tau], lw=0.6, label=f"τ{j + 1}")
            ax.set_title(f"{kind}, OF, noise: {nz}")
            ax.set_ylabel("τ [N m]")
            ax.legend(ncol=3, fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(out / "torques_of.png", dpi=110)
    plt.close(fig)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=str(Path(__file__).parent / "results" / "puma560"))
    parser.add_argument("overrides", nargs="*", help="extra Hydra overrides, e.g. T=5")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    cases = configs(args.overrides)
    batch = aofstsm.simulate_batch([c for _, c in cases])
    command = "python experiments/puma560.py" + "".join(f" {o}" for o in args.overrides)
    first = cases[0][1]
    text = "\n\n".join(
        [
            "# PUMA 560: sum-of-sines tracking (issue 6)",
            f"Generated by `{command}` (conf/experiment/puma560.yaml). T = {first.T} s, "
            f"dt = {first.dt} s, memory = {first.memory.kind}; metrics after "
            f"t >= {first.metrics.transient} s; joints combined (aofstsm.metrics.overall). "
            f"Controllers in this checkout: {', '.join(CONTROLLERS)}.",
            table(cases, batch),
            "RMSE after the transient per joint [rad]:",
            joint_table(cases, batch),
            "Figures: `tracking_error.png` (‖q − q_d‖ per case), `torques_of.png` (OF torques).",
        ]
    )
    (out / "README.md").write_text(text + "\n")
    batch.to_pandas().to_csv(out / "summary.csv", index=False)
    figures(cases, batch, out)
    print(text)
    return batch


if __name__ == "__main__":
    main()
