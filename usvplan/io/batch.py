"""``usvplan batch``'s files: the areas file (one plan per feature, options from its attributes) and ``summary.csv``.

Attribute columns a feature may carry, each overriding the command's option
for that area: :data:`COLUMNS`. A feature's name (column ``name``, made safe
for a folder name) names its folder; without one it is ``area-001`` and on
in the file's order. A folder that already holds a ``report.json`` is an
area done before: the batch skips it and reads its figures back, so a batch
stopped half-way goes on where it stopped.
"""

from __future__ import annotations

import csv
import json
import math
import os
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from usvplan.errors import FileInputError, UsvplanError
from usvplan.io.vector import AreaInput, area_of, read_areas


def flag(raw: Any) -> bool:
    """A yes-or-no attribute: a boolean, 0 or 1, or true/false/yes/no (any case)."""
    if isinstance(raw, (bool, np.bool_)):
        return bool(raw)
    if isinstance(raw, (int, float, np.integer, np.floating)) and float(raw) in (0.0, 1.0):
        return bool(raw)
    if isinstance(raw, str) and raw.strip().lower() in _FLAGS:
        return _FLAGS[raw.strip().lower()]
    raise ValueError(f"{raw!r} is not true or false")


_FLAGS = {"true": True, "yes": True, "1": True, "false": False, "no": False, "0": False}

#: Attribute columns read as per-area options, and how each is read.
COLUMNS: dict[str, Callable[[Any], Any]] = {
    "spacing": float,
    "angle": float,
    "speed": float,
    "sensor_range": float,
    "safety": float,
    "resolution": float,
    "planner": str,
    "sweep": str,
    "start": str,
    "turns_on_the_spot": flag,
}
#: The summary's columns.
SUMMARY_COLUMNS = ("name", "status", "folder", "length_km", "duration_h", "coverage_pct", "warnings", "error")


@dataclass(frozen=True)
class BatchArea:
    """One feature of the areas file.

    Attributes
    ----------
    name
        Its folder's name.
    area
        The area, or ``None`` when the feature is not one (see ``error``).
    options
        Its per-area options (:data:`COLUMNS`), values as given.
    error
        Why it cannot be planned, or ``None``.
    """

    name: str
    area: AreaInput | None
    options: dict[str, Any] = field(default_factory=dict)
    error: str | None = None


def _safe(name: str) -> str:
    s = re.sub(r"[^A-Za-z0-9_.-]+", "_", name.strip()).strip("._")
    return s[:64]


def _value(raw: Any, kind: Callable[[Any], Any]) -> Any:
    if raw is None or (isinstance(raw, float) and math.isnan(raw)) or (isinstance(raw, str) and not raw.strip()):
        return None
    return kind(raw)


def read_batch(path: str, area_crs: str | None = None) -> list[BatchArea]:
    """The areas of ``path``, one per feature, in the file's order; names made unique."""
    geoms, attrs, crs = read_areas(path, area_crs=area_crs)
    out: list[BatchArea] = []
    seen: set[str] = set()
    for k, g in enumerate(geoms):
        given = attrs.get("name")
        name = _safe(str(given[k])) if given is not None and given[k] is not None else ""
        name = name or f"area-{k + 1:03d}"
        base, n = name, 2
        while name in seen:
            name, n = f"{base}-{n}", n + 1
        seen.add(name)
        label = f"{path} [{name}]"
        try:
            options = {c: _value(attrs[c][k], t) for c, t in COLUMNS.items() if c in attrs}
            options = {c: v for c, v in options.items() if v is not None}
        except (TypeError, ValueError) as exc:
            out.append(BatchArea(name, None, error=f"{label}: an attribute is not of its type ({exc})"))
            continue
        try:
            out.append(BatchArea(name, area_of(label, [g], crs), options))
        except FileInputError as exc:
            out.append(BatchArea(name, None, options, error=str(exc)))
    return out


def done_before(folder: Path) -> dict[str, Any] | None:
    """The report of an area planned before (its folder holds a readable ``report.json``), or ``None``."""
    try:
        report = json.loads((folder / "report.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return report if isinstance(report, dict) and "path" in report and "coverage" in report else None


@dataclass(frozen=True)
class AreaFigures:
    """An area's figures for the summary: route length (m), duration (s), coverage (%), warnings."""

    length_m: float
    duration_s: float
    coverage_pct: float
    warnings: int


def figures_of(report: dict[str, Any]) -> AreaFigures:
    """The figures of an area's ``report.json``."""
    return AreaFigures(
        report["path"]["length_m"], report["path"]["duration_s"], report["coverage"]["percent"], len(report.get("warnings", []))
    )


def summary_row(name: str, status: str, figures: AreaFigures | None, error: str | None) -> dict[str, Any]:
    """A summary line (the area's folder is its name)."""
    row: dict[str, Any] = dict.fromkeys(SUMMARY_COLUMNS, "")
    row.update(name=name, status=status, folder=name, error=error or "")
    if figures is not None:
        row.update(
            length_km=f"{figures.length_m / 1000:.3f}",
            duration_h=f"{figures.duration_s / 3600:.3f}",
            coverage_pct=f"{figures.coverage_pct:.2f}",
            warnings=figures.warnings,
        )
    return row


def write_summary(path: str | os.PathLike[str], rows: Sequence[dict[str, Any]]) -> None:
    """``summary.csv``: one line per area, in the file's order."""
    with open(path, "w", encoding="utf-8", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(SUMMARY_COLUMNS), lineterminator="\n")
        w.writeheader()
        w.writerows(rows)


def failure_code(errors: Sequence[UsvplanError | int]) -> int:
    """The batch's exit status: the highest of its failures' (2 a bad area or attribute, 1 a planning failure), 0 for none."""
    codes = [e if isinstance(e, int) else e.exit_code for e in errors]
    return max(codes, default=0)
