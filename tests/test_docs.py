"""The documentation: every ```python example in docs/ runs, the model document keeps its
section numbers, and the site builds in strict mode (when the docs extra is installed)."""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"
PAGES = sorted(p for p in DOCS.rglob("*.md"))
_BLOCK = re.compile(r"^```python\n(.*?)^```", re.S | re.M)
_IMPORT = re.compile(r"^\s*(?:import|from)\s+([A-Za-z_]\w*)", re.M)


def python_blocks(page: Path) -> list[str]:
    return _BLOCK.findall(page.read_text(encoding="utf-8"))


def test_docs_have_examples():
    assert sum(len(python_blocks(p)) for p in PAGES) >= 10


@pytest.mark.parametrize("page", [p for p in PAGES if python_blocks(p)], ids=lambda p: p.stem)
def test_examples_run(page, tmp_path, monkeypatch, compiled):
    """Each page's examples run top to bottom in one namespace, in a fresh folder."""
    blocks = python_blocks(page)
    for module in sorted({m for b in blocks for m in _IMPORT.findall(b)}):
        if importlib.util.find_spec(module) is None:
            pytest.skip(f"{module} not installed (pip install -e '.[docs]')")
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    namespace: dict = {"__name__": f"docs_{page.stem}"}
    for i, block in enumerate(blocks):
        code = compile(block, f"{page.relative_to(ROOT)} [python block {i + 1}]", "exec")
        exec(code, namespace)  # noqa: S102 - the docs' own examples


def test_model_document_keeps_sections_1_to_9():
    """Code, configs and reports cite docs/model.md §1–§9 by number: the numbers must hold."""
    text = (DOCS / "model.md").read_text(encoding="utf-8")
    numbers = [int(n) for n in re.findall(r"^## (\d+)\. ", text, re.M)]
    assert numbers[:9] == list(range(1, 10))
    assert numbers == sorted(numbers)
    topics = re.findall(r"^## \d+\. (.*)$", text, re.M)
    for n, word in enumerate(
        [
            "Plant",
            "Time",
            "noise",
            "differentiator",
            "Fractional",
            "Controllers",
            "parameters",
            "Metrics",
            "claims",
        ]
    ):
        assert word.lower() in topics[n].lower(), (n + 1, topics[n])


def test_site_builds_strictly(tmp_path):
    """mkdocs build --strict: broken links, missing pages or references fail it."""
    pytest.importorskip("mkdocs")
    pytest.importorskip("mkdocstrings")
    import subprocess
    import sys

    proc = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "-q", "-d", str(tmp_path / "site")],
        cwd=ROOT,
        capture_output=True,
        text=True,
        env={**__import__("os").environ, "NO_MKDOCS_2_WARNING": "1"},
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    site = tmp_path / "site"
    assert (site / "model" / "index.html").exists()
    assert (site / "reproduction" / "index.html").exists()
    api = (site / "api" / "index.html").read_text(encoding="utf-8")
    assert "simulate_batch" in api and "timeseries" in api


def test_hook_names_repository_files_and_keeps_broken_links():
    pytest.importorskip("mkdocs")
    import importlib

    spec = importlib.util.spec_from_file_location("docs_hooks", DOCS / "hooks.py")
    hooks = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(hooks)

    class Page:
        class file:  # noqa: N801 - mimics mkdocs' Page.file
            src_uri = "guide/cli.md"

    md = (
        "[report](../../experiments/README.md) [conf](../../conf/plant/puma560.yaml) "
        "[gone](nothere.md) [model](../model.md#5-fractional) [web](https://example.org)"
    )
    out = hooks.on_page_markdown(md, Page, {}, None)
    assert "[report](../reproduction.md)" in out
    assert "conf (`../../conf/plant/puma560.yaml`)" in out
    assert "[gone](nothere.md)" in out  # left for --strict to report
    assert "[model](../model.md#5-fractional)" in out and "(https://example.org)" in out
