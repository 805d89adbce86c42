"""The chart-aware layout against whole-area lanes on real coastlines: length against the lower bound, coverage, clearance, time.

Each run is a fresh ``usvplan plan`` process (imports, reading, planning,
writing every file); figures are read from its ``report.json``. The
lower bound of any route that searches the water is A / S (A the water
the vehicle can search, S the track spacing); the ratio is the route's
length over it.

Usage::

    python benchmarks/bench_global.py                 # every world, both layouts, once
    python benchmarks/bench_global.py --worlds skerry,harbour --repeats 3

Writes ``benchmarks/results/global.json`` and prints a Markdown table,
with each run's peak resident memory (the process's own ``ru_maxrss``). The
NOAA chart worlds are skipped, saying so, when the shared data are absent.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
SHARED = Path(os.environ.get("USVPLAN_SHARED_DATA", str(ROOT.parent / "shared" / "data")))
WORLDS_DIR = ROOT / "tests/data/worlds"

#: name -> (area, chart, extra options)
WORLDS: dict[str, tuple[Path, Path | str, list[str]]] = {
    **{
        name: (WORLDS_DIR / name / "area.geojson", WORLDS_DIR / name / "land.gpkg", ["-r", "20", "--safety", "20"])
        for name in ("skerry", "harbour", "fjord", "adriatic", "cyclades", "turku", "lismore")
    },
    "dalian-bay": (ROOT / "sample_data/dalian/dalian_bay_search.geojson", ROOT / "sample_data/dalian/dalian_bay_gshhs_f.gpkg", ["-r", "10"]),
    "annapolis-enc": (
        ROOT / "sample_data/areas/annapolis_search.geojson",
        SHARED / "enc/US5MD1MC/US5MD1MC.000",
        ["-r", "10", "--min-depth", "2", "--safety", "15"],
    ),
    # Held out too: an ENC of open coast, planned as it comes (the ENC's own safety default of 20 m).
    "maalaea-enc": (ROOT / "sample_data/areas/maalaea_bay_area.geojson", SHARED / "enc/US4HA23M/US4HA23M.000", ["-r", "10", "--min-depth", "2"]),
    # The same water on NOAA's raster sheet 19350 (BSB, georeferenced by GCPs only).
    "maalaea-rnc": (ROOT / "sample_data/areas/maalaea_bay_area.geojson", SHARED / "rnc/noaa_19350/19350_1.KAP", ["-r", "10"]),
    # Held out, drawn at stop 25 after every constant was set: areas alone, on the built-in coastline.
    **{
        f"builtin-{path.stem}": (path, "builtin:gshhg", ["-r", "20", "--safety", "20"])
        for path in sorted((ROOT / "tests/data/builtin_worlds").glob("*.geojson"))
    },
    "dalian-region": (ROOT / "sample_data/dalian/dalian_region_box.geojson", ROOT / "sample_data/dalian/dalian_gshhs_f_land.geojson", ["-r", "10"]),
    # The same box on the built-in coastline, which shows the way round the peninsula's tip.
    "dalian-region-builtin": (ROOT / "sample_data/dalian/dalian_region_box.geojson", "builtin:gshhg", ["-r", "10"]),
}


def run(name: str, layout: str) -> dict[str, Any]:
    area, chart, extra = WORLDS[name]
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, "-m", "usvplan", "plan", str(area), "--chart", str(chart), "--spacing", "283", "--sweep", layout, *extra,
               "--out", tmp, "--no-map", "-q"]
        t = time.perf_counter()
        with tempfile.TemporaryFile("w+") as err:
            proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=err, text=True)
            # wait4 gives this child's own peak resident set (ru_maxrss, KiB on Linux).
            _, status, usage = os.wait4(proc.pid, 0)
            wall = time.perf_counter() - t
            code = os.waitstatus_to_exitcode(status)
            if code not in (0, 3):
                err.seek(0)
                raise SystemExit(f"{name} {layout}: usvplan failed ({code}): {err.read().strip()}")
        rep = json.loads((Path(tmp) / "report.json").read_text())
    path, cov, grid = rep["path"], rep["coverage"], rep["grid"]
    return {
        "world": name,
        "layout": layout,
        "lower_bound_km": path["lower_bound_m"] / 1000.0,
        "length_km": path["length_m"] / 1000.0,
        "ratio": path["length_m"] / path["lower_bound_m"],
        "coverage_pct": cov["percent"],
        "water_km2": grid["water_m2"] / 1e6,
        "searched_water_share_pct": 100.0 * cov["reachable_water_m2"] / grid["water_m2"] if grid["water_m2"] else None,
        "min_clearance_m": rep["safety"]["min_clearance_m"],
        "safety_m": rep["safety"]["safety_m"],
        "hit_points": path["hit_points"],
        "bypass_km": path["bypass_length_m"] / 1000.0,
        "cells": rep["cells"]["count"],
        "runtime_s": rep["runtime_s"]["total"],
        "wall_s": wall,
        "peak_rss_mb": usage.ru_maxrss / 1024.0,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worlds", default=",".join(WORLDS))
    ap.add_argument("--layouts", default="cells,lanes")
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks/results/global.json")
    args = ap.parse_args()
    rows = []
    for name in args.worlds.split(","):
        chart = WORLDS[name][1]
        if isinstance(chart, Path) and not chart.exists():
            print(f"skipping {name}: {WORLDS[name][1]} not found (set USVPLAN_SHARED_DATA)", file=sys.stderr)
            continue
        for layout in args.layouts.split(","):
            runs = [run(name, layout) for _ in range(args.repeats)]
            row = dict(runs[0])
            row["wall_s"] = statistics.median(r["wall_s"] for r in runs)
            row["runtime_s"] = statistics.median(r["runtime_s"] for r in runs)
            row["peak_rss_mb"] = max(r["peak_rss_mb"] for r in runs)
            rows.append(row)
            print(f"{name} {layout}: ratio {row['ratio']:.2f}, coverage {row['coverage_pct']:.2f} %, "
                  f"clearance {row['min_clearance_m']} m, {row['wall_s']:.1f} s", file=sys.stderr, flush=True)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({"machine": os.uname().machine, "cpus": os.cpu_count(), "rows": rows}, indent=2) + "\n")
    print("| world | layout | A/S km | route km | ratio | coverage % | water searched % | clearance m (safety) | obstacles met | time s | peak MB |")
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        share = "-" if r["searched_water_share_pct"] is None else f"{r['searched_water_share_pct']:.1f}"
        print(f"| {r['world']} | {r['layout']} | {r['lower_bound_km']:.1f} | {r['length_km']:.1f} | {r['ratio']:.2f} | "
              f"{r['coverage_pct']:.2f} | {share} | {r['min_clearance_m']} ({r['safety_m']:g}) | {r['hit_points']} | {r['wall_s']:.1f} | {r['peak_rss_mb']:.0f} |")


if __name__ == "__main__":
    main()
