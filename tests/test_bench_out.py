"""``python -m benchmarks.run`` (``--smoke`` or not) writes to a temporary directory unless
``--out`` is given: a rerun never overwrites the committed ``benchmarks/results/``."""

from pathlib import Path

import benchmarks.run as bench

ROOT = Path(__file__).resolve().parent.parent


def _stub_suite(monkeypatch):
    """The harness around the measurements, with every measurement stubbed out."""
    for name in (
        "bench_single",
        "bench_batch",
        "bench_numpy",
        "bench_startup",
        "bench_default_speed",
        "bench_nonideal",
        "bench_peers",
        "bench_memory_accuracy",
    ):
        monkeypatch.setattr(bench, name, lambda *a, **k: [])
    monkeypatch.setattr(bench, "bench_horizon", lambda *a, **k: ([], []))
    monkeypatch.setattr(bench, "bench_roofline", lambda *a, **k: [])
    monkeypatch.setattr(bench, "ensure_compiled", lambda: None)
    monkeypatch.setattr(bench, "format_table", lambda name, rows: f"## {name}")
    monkeypatch.setattr(bench, "default_memory_summary", lambda tables: "")
    monkeypatch.setattr(bench, "machine", lambda: {"load_average": [0, 0, 0]})
    monkeypatch.setattr(bench, "plot_horizon", lambda rows, path: path.write_bytes(b"png"))


def test_smoke_without_out_leaves_the_committed_results_alone(monkeypatch, capsys):
    _stub_suite(monkeypatch)
    committed = ROOT / "benchmarks" / "results" / "results.json"
    before = committed.read_bytes()
    bench.main(["--smoke"])
    printed = capsys.readouterr().out
    out = Path(printed.strip().splitlines()[-1].removeprefix("results: "))
    assert out.is_dir() and (out / "results.json").is_file()
    assert ROOT not in out.resolve().parents
    assert committed.read_bytes() == before


def test_smoke_with_out_writes_there(monkeypatch, tmp_path, capsys):
    _stub_suite(monkeypatch)
    bench.main(["--smoke", "--out", str(tmp_path / "here")])
    assert (tmp_path / "here" / "results.json").is_file()


def test_a_full_run_without_out_leaves_the_committed_results_alone():
    out = bench.default_out(False)
    assert out.is_dir() and not any(out.iterdir())
    assert ROOT not in out.resolve().parents
