"""Turn a study's table into a figure: a metric against β, one line per case.

python experiments/sweep_figure.py results/claim1_search/table.parquet rmse_after
"""

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

if __name__ == "__main__":
    path, metric = Path(sys.argv[1]), (sys.argv[2] if len(sys.argv) > 2 else "rmse_after")
    table = pd.read_parquet(path)
    pivot = table.pivot_table(index="beta", columns=["N", "k1_bar"], values=metric)
    ax = pivot.plot(marker="o", logy=True)
    ax.set_xlabel("β")
    ax.set_ylabel(metric)
    ax.grid(alpha=0.3, which="both")
    target = path.with_name(f"{metric}_vs_beta.png")
    plt.savefig(target, dpi=120, bbox_inches="tight")
    print(f"wrote {target}")
