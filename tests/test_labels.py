"""Display names come from the members: each declares its ``LABEL`` once (aofstsm/family.py), and
figures, run labels and study tables read it from there, not from maps of their own."""

import importlib
import re
from pathlib import Path

import pytest

from aofstsm import family

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def relabelled(monkeypatch):
    # A member's label changed in its own file only: every reader must follow.
    monkeypatch.setattr(importlib.import_module("aofstsm.controllers.sta"), "LABEL", "STA*")
    monkeypatch.setattr(importlib.import_module("aofstsm.observers.red"), "LABEL", "OF*")


def test_figure_labels_read_the_members_labels(relabelled):
    from aofstsm.plotting.draw import default_label, member_label

    assert family.labels("controller")["sta"] == "STA*"
    assert default_label("sta", "output", True) == "STA* (OF*), noise"
    assert default_label("aofstsm", "state", False) == "AOFSTSM (SF)"
    assert member_label("controller", "my_lab.law") == "my_lab.law"  # no member: its name


def test_study_run_labels_read_the_members_labels(relabelled):
    from aofstsm.study.definitions import _label

    assert _label([("controller", "sta"), ("observer", "output"), ("noise", "none")]) == (
        "STA* (OF*), no noise"
    )


def test_no_label_map_of_controller_names_is_left_in_study_or_plotting():
    # A dict literal that maps a built-in member's name to its label duplicates the LABEL.
    pairs = [
        (kind, label)
        for fam in ("controller", "observer")
        for kind, label in family.labels(fam).items()
        if kind != label
    ]
    found = []
    for path in [*ROOT.glob("aofstsm/study/*.py"), *ROOT.glob("aofstsm/plotting/*.py")]:
        text = path.read_text()
        for kind, label in pairs:
            if re.search(rf"""["']{re.escape(kind)}["']\s*:\s*["']{re.escape(label)}["']""", text):
                found.append(f"{path.relative_to(ROOT)}: {kind!r}: {label!r}")
    assert found == []
