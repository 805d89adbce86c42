"""An area of several cell budgets planned in tiles: time, peak memory, coverage and clearance at the joins, against one grid.

Each run is a fresh ``usvplan plan`` process; its peak memory is the
largest sum of the resident sets of the process and of its worker
processes, sampled every 0.2 s with ``psutil`` (a dependency of Dask).

Usage::

    python benchmarks/bench_tiles.py                      # the Dalian region, 10 m, budget a quarter of its grid
    python benchmarks/bench_tiles.py --budget-share 0.25 --jobs 2

Writes ``benchmarks/results/tiles.json`` and prints a Markdown table.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import psutil

ROOT = Path(__file__).resolve().parent.parent
AREA = ROOT / "sample_data/dalian/dalian_region_box.geojson"
CHART = ROOT / "sample_data/dalian/dalian_gshhs_f_land.geojson"


def _tree_rss_mb(proc: psutil.Process) -> float:
    try:
        procs = [proc, *proc.children(recursive=True)]
        return sum(p.memory_info().rss for p in procs) / 2**20
    except psutil.Error:
        return 0.0


def _run(out: Path, *extra: str) -> tuple[float, float]:
    """Wall seconds and peak resident MB of one plan: the sum over its process and its workers, sampled every 0.2 s."""
    cmd = [sys.executable, "-m", "usvplan", "plan", str(AREA), "--chart", str(CHART), "--spacing", "283", "-r", "10",
           "--formats", "geojson,gpx,report", "--out", str(out), "--overwrite", "-q", *extra]
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd)
    watched = psutil.Process(proc.pid)
    peak = 0.0
    while proc.poll() is None:
        peak = max(peak, _tree_rss_mb(watched))
        time.sleep(0.2)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed ({proc.returncode})")
    return wall, peak


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--budget-share", type=float, default=0.25, help="the cell budget as a share of the area's grid")
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp_s:
        tmp = Path(tmp_s)
        wall1, mem1 = _run(tmp / "one")
        one = json.loads((tmp / "one" / "report.json").read_text())
        cells = one["grid"]["cells"]
        budget = int(cells * args.budget_share)
        wall_t, mem_t = _run(tmp / "tiles", "--max-cells", str(budget), "--jobs", str(args.jobs))
        tiled = json.loads((tmp / "tiles" / "report.json").read_text())
    result: dict[str, Any] = {
        "cells": cells, "budget": budget, "tiles": len(tiled["tiles"]), "jobs": args.jobs,
        "one_grid": {"wall_s": round(wall1, 1), "peak_mb": round(mem1), "length_km": one["path"]["length_m"] / 1000,
                     "coverage_pct": one["coverage"]["percent"], "clearance_m": one["safety"]["min_clearance_m"]},
        "tiled": {"wall_s": round(wall_t, 1), "peak_mb": round(mem_t), "length_km": tiled["path"]["length_m"] / 1000,
                  "join_km": tiled["path"]["join_length_m"] / 1000, "coverage_pct": tiled["coverage"]["percent"],
                  "clearance_m": tiled["path"]["clearance_min_m"], "join_clearance_m": tiled["path"]["join_clearance_m"],
                  "warnings": tiled["warnings"]},
    }
    (ROOT / "benchmarks/results/tiles.json").write_text(json.dumps(result, indent=2) + "\n")
    print("| plan | tiles | wall s | peak MB | route km | of it joins km | coverage % | least clearance m |")
    print("|---|---|---|---|---|---|---|---|")
    o, t = result["one_grid"], result["tiled"]
    print(f"| one grid ({cells:,} cells) | 1 | {o['wall_s']} | {o['peak_mb']} | {o['length_km']:.0f} | - | {o['coverage_pct']:.2f} | {o['clearance_m']} |")
    print(f"| --max-cells {budget:,}, --jobs {args.jobs} | {result['tiles']} | {t['wall_s']} | {t['peak_mb']} | {t['length_km']:.0f} | "
          f"{t['join_km']:.1f} | >= {t['coverage_pct']:.2f} | {t['clearance_m']} (joins {t['join_clearance_m']}) |")


if __name__ == "__main__":
    main()
