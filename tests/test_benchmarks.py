"""The benchmark suite: the NumPy baseline gives the kernel's trajectory; the harness runs."""

import numpy as np
import pytest

import aofstsm
from aofstsm import RunConfig
from benchmarks.numpy_loop import simulate_numpy

OF_NOISE = {"observer.feedback": "output", "noise.power": 4e-8}


@pytest.mark.parametrize(
    "changes",
    [
        {},
        {**OF_NOISE, "memory.kind": "soe"},
        {**OF_NOISE, "controller.beta": 0.5},
        {"memory.kind": "window", "memory.window_length": 100, "controller.kind": "ofstsm"},
        {**OF_NOISE, "observer.discretization": "euler", "memory.kind": "soe", "T": 1.5},
    ],
)
def test_numpy_baseline_gives_the_kernels_trajectory(compiled, changes):
    config = RunConfig(T=1.0).replace(**{"metrics.transient": 0.5, **changes})
    kernel = aofstsm.simulate(config)
    baseline = simulate_numpy(config)
    assert baseline["status"] == kernel.status == "ok"
    assert baseline["n_steps"] == config.n_steps
    # Same arithmetic up to summation order and np.linalg.solve vs Cholesky: roundoff only.
    for name in ("q", "qdot", "tau"):
        ref = kernel.signal(name)
        np.testing.assert_allclose(baseline[name], ref, rtol=0, atol=1e-10 * np.abs(ref).max())


def test_numpy_baseline_notices_a_different_config(compiled):
    # The check above can fail: a changed gain moves the trajectory far beyond roundoff.
    config = RunConfig(T=0.5).replace(**{"metrics.transient": 0.25})
    kernel = aofstsm.simulate(config)
    baseline = simulate_numpy(config.replace(**{"controller.k1": 25.0}))
    assert np.abs(baseline["tau"] - kernel.signal("tau")).max() > 1e-6


def test_harness_smoke_mode_produces_every_table_column(compiled, tmp_path):
    from benchmarks.run import COLUMNS, run

    report = run(smoke=True, out=tmp_path, print_tables=False)
    assert set(report["tables"]) == set(COLUMNS)
    for name, columns in COLUMNS.items():
        rows = report["tables"][name]
        assert rows, name
        for row in rows:
            assert list(row) == columns, name
            for column in columns:
                value = row[column]
                assert value is not None, (name, column)
                if isinstance(value, float):
                    assert np.isfinite(value), (name, column)
        assert (tmp_path / f"{name}.parquet").is_file()
    assert (tmp_path / "results.json").is_file()
    assert (tmp_path / "tables.md").read_text().count("## ") == len(COLUMNS)
    assert (tmp_path / "steps_vs_T.png").stat().st_size > 0
