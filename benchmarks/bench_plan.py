"""Benchmark: ``usvplan plan`` end to end, and how its time grows.

Measures, in one run (medians of ``--repeats``, ratios within the run):

* ``bay``: ``usvplan plan`` on the Dalian bay sample (45 km2, 10 m cells,
  S = 283 m), as a user runs it (a fresh process: imports, reading,
  planning, writing), for the default planner;
* ``region``: the whole Dalian region as one area (about 2,290 km2 of
  water, 10 m cells), end to end, with its peak memory, for ``improved``
  and ``traditional``: the ratio of their times, and the share of the
  improved plan spent smoothing (from its report);
* growth with track length: quarter, half and whole region boxes at 10 m;
* growth with grid cells: the bay at 20, 10 and 5 m.

Run: ``python benchmarks/bench_plan.py [--repeats 3]``.
Targets: bay <= 3 s; region <= 20 s and <= 3 GB (issue 3); improved <= 1.5 x
traditional and smoothing <= 20 % of the plan (issue 4); coverage <= 10 % of
the region plan (issue 5; both measures, before and after gap-filling).
"""

from __future__ import annotations

import argparse
import json
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BAY_AREA = ROOT / "sample_data/dalian/dalian_bay_search.geojson"
BAY_CHART = ROOT / "sample_data/dalian/dalian_bay_gshhs_f.gpkg"
REGION_CHART = ROOT / "sample_data/dalian/dalian_gshhs_f_land.geojson"


def usvplan_cmd() -> list[str]:
    exe = shutil.which("usvplan") or str(Path(sys.executable).parent / "usvplan")
    return [exe]


def run_plan(area: Path, chart: Path, extra: list[str], workdir: Path) -> tuple[float, float, dict]:  # type: ignore[type-arg]
    """One ``usvplan plan`` in a fresh process: wall seconds, peak MB, report."""
    out = workdir / f"plan-{time.monotonic_ns()}"
    cmd = usvplan_cmd() + ["plan", str(area), "--chart", str(chart), "--spacing", "283", "--out", str(out), *extra]
    before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    t = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    if proc.returncode not in (0, 3):
        raise SystemExit(f"usvplan failed ({proc.returncode}): {proc.stderr.strip()}")
    report = json.loads((out / "report.json").read_text())
    shutil.rmtree(out, ignore_errors=True)
    return wall, max(after, before) / 1024.0, report


def box_area(workdir: Path, lon0: float, lat0: float, lon1: float, lat1: float) -> Path:
    p = workdir / f"box-{lon0}-{lat0}-{lon1}-{lat1}.geojson"
    p.write_text(
        json.dumps(
            {
                "type": "FeatureCollection",
                "features": [
                    {
                        "type": "Feature",
                        "properties": {},
                        "geometry": {
                            "type": "Polygon",
                            "coordinates": [[[lon0, lat0], [lon1, lat0], [lon1, lat1], [lon0, lat1], [lon0, lat0]]],
                        },
                    }
                ],
            }
        )
    )
    return p


def median(xs: list[float]) -> float:
    return statistics.median(xs)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    results: dict[str, object] = {"repeats": args.repeats}
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        # Bay, default planner.
        bay = [run_plan(BAY_AREA, BAY_CHART, [], work) for _ in range(args.repeats)]
        results["bay_s"] = median([b[0] for b in bay])
        results["bay_route_km"] = bay[0][2]["path"]["length_m"] / 1000.0

        # Region: improved against traditional, interleaved so that load on
        # the machine falls on both alike.
        region = box_area(work, 121.2, 38.6, 121.9, 39.1)
        imp, trad = [], []
        for _ in range(args.repeats):
            imp.append(run_plan(region, REGION_CHART, ["--planner", "improved"], work))
            trad.append(run_plan(region, REGION_CHART, ["--planner", "traditional"], work))
        results["region_improved_s"] = median([r[0] for r in imp])
        results["region_improved_peak_mb"] = max(r[1] for r in imp)
        results["region_traditional_s"] = median([r[0] for r in trad])
        results["improved_over_traditional"] = results["region_improved_s"] / results["region_traditional_s"]  # type: ignore[operator]
        rt = imp[0][2]["runtime_s"]
        results["region_improved_stages_s"] = rt
        results["smoothing_share"] = median([r[2]["runtime_s"]["smooth"] / r[2]["runtime_s"]["total"] for r in imp])
        results["coverage_share"] = median([r[2]["runtime_s"]["coverage"] / r[2]["runtime_s"]["total"] for r in imp])
        results["coverage_share_of_wall"] = median([r[2]["runtime_s"]["coverage"] / r[0] for r in imp])
        results["region_coverage_percent"] = imp[0][2]["coverage"]["percent"]
        results["region_route_km"] = imp[0][2]["path"]["length_m"] / 1000.0
        results["region_lanes_km"] = imp[0][2]["lanes"]["planned_length_m"] / 1000.0
        results["region_bypass_km"] = imp[0][2]["path"]["bypass_length_m"] / 1000.0

        # Growth with track length at 10 m: quarter, half, whole region.
        growth = []
        for frac in (0.25, 0.5, 1.0):
            lon1 = 121.2 + 0.7 * frac
            area = box_area(work, 121.2, 38.6, lon1, 39.1)
            r = [run_plan(area, REGION_CHART, [], work) for _ in range(max(1, args.repeats - 1))]
            growth.append(
                {
                    "fraction": frac,
                    "lanes_km": r[0][2]["lanes"]["planned_length_m"] / 1000.0,
                    "cells": r[0][2]["grid"]["cells"],
                    "s": median([x[0] for x in r]),
                    "simulate_s": median([x[2]["runtime_s"]["simulate"] for x in r]),
                }
            )
        results["growth_track"] = growth

        # Growth with grid cells: the bay at 20, 10, 5 m.
        cells = []
        for res in (20.0, 10.0, 5.0):
            r = [run_plan(BAY_AREA, BAY_CHART, ["--resolution", str(res)], work) for _ in range(args.repeats)]
            cells.append({"resolution_m": res, "cells": r[0][2]["grid"]["cells"], "s": median([x[0] for x in r])})
        results["growth_cells"] = cells
    print(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
