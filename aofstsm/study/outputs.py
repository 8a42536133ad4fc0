"""What a study writes: its outcome object, Parquet tables and text files, each atomically.

Kept apart from :mod:`aofstsm.study.runner` so that studies which the runner dispatches to
(the tuned comparison) write the same way without importing the runner.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd
import pyarrow as pa

from aofstsm.results import store as dataset


@dataclass
class StudyOutcome:
    """What a study produced: its table and the files it wrote. ``runs`` and ``diverged``: how
    many runs it simulated and how many of them diverged, where its table does not hold every
    run (the realism study's table holds its claims part's); ``None``: the table's rows."""

    name: str
    table: pd.DataFrame
    files: list[Path] = field(default_factory=list)
    children: list[StudyOutcome] = field(default_factory=list)
    runs: int | None = None
    diverged: int | None = None


def write_parquet(frame: pd.DataFrame, path: Path, metadata: dict | None = None) -> Path:
    """Write a table atomically (:func:`aofstsm.results.store.write_part`), with provenance."""
    table = pa.Table.from_pandas(frame, preserve_index=False)
    extra = {f"aofstsm.{k}": json.dumps(v, default=str) for k, v in (metadata or {}).items()}
    meta = {**(table.schema.metadata or {}), **dataset.provenance(extra)}
    return dataset.write_part(table.replace_schema_metadata(meta), path.parent, path.name)


def write_text(text: str, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)
    return path
