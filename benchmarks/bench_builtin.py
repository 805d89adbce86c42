"""The built-in coastline: which provider agrees best with real charts, what the cache costs, how fast a warm plan is.

1. Agreement: each world's grid built from the built-in coastline
   (``builtin:gshhg``, ``builtin:osm``) and from a reference chart on the
   same grid (same CRS, origin and cells); inside the search area, the share
   of cells where they disagree (land against water) and the water each
   gives. References: the shipped Dalian GSHHG extract and the NOAA
   Annapolis ENC (land only: ``--min-depth 0``), the ENC being a
   surveyed chart.
2. Cache build: seconds to extract each provider into a fresh cache folder
   (skipped with ``--no-build``, which uses the user's cache).
3. Warm plan: ``usvplan plan`` of the Dalian bay sample with the warm cache
   against the shipped chart, fresh processes, alternating, medians of
   ``--repeats`` (target: built-in within 1.3 x).

Usage::

    python benchmarks/bench_builtin.py [--repeats 5] [--no-build]

Writes ``benchmarks/results/builtin.json`` and prints Markdown tables.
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

import numpy as np

from usvplan.io import builtin
from usvplan.io.inputs import WorldRequest, load_world
from usvplan.params import GridParams

ROOT = Path(__file__).resolve().parent.parent
SHARED = Path(os.environ.get("USVPLAN_SHARED_DATA", str(ROOT.parent / "shared" / "data")))
BAY = ROOT / "sample_data/dalian/dalian_bay_search.geojson"

#: name -> (area, reference chart, resolution m)
WORLDS = {
    "dalian-bay": (BAY, ROOT / "sample_data/dalian/dalian_bay_gshhs_f.gpkg", 10.0),
    "dalian-region": (ROOT / "sample_data/dalian/dalian_region_box.geojson", ROOT / "sample_data/dalian/dalian_gshhs_f_land.geojson", 20.0),
    "annapolis": (ROOT / "sample_data/areas/annapolis_search.geojson", SHARED / "enc/US5MD1MC/US5MD1MC.000", 10.0),
}


def _free(area: Path, chart: str, resolution: float, crs: str | None) -> tuple[np.ndarray, np.ndarray, float, str]:
    req = WorldRequest(area=str(area), charts=(chart,), grid=GridParams(resolution_m=resolution, margin_m=0.0), safety_m=0.0, crs=crs)
    loaded = load_world(req, widen=False)
    w = loaded.world
    return w.free, w.area_mask, loaded.spec.cell_area_m2, loaded.crs.to_string()


def agreement(name: str) -> list[dict[str, Any]]:
    area, ref, res = WORLDS[name]
    if not ref.exists():
        print(f"{name}: skipped, {ref} is absent", file=sys.stderr)
        return []
    ref_free, mask, cell, crs = _free(area, str(ref), res, None)
    rows = []
    for provider in builtin.PROVIDERS:
        free, mask2, _, _ = _free(area, f"builtin:{provider}", res, crs)
        assert free.shape == ref_free.shape and np.array_equal(mask, mask2)
        differ = (free != ref_free) & mask
        rows.append({
            "world": name,
            "provider": provider,
            "reference": ref.name,
            "resolution_m": res,
            "area_km2": mask.sum() * cell / 1e6,
            "ref_water_km2": (ref_free & mask).sum() * cell / 1e6,
            "builtin_water_km2": (free & mask).sum() * cell / 1e6,
            "disagree_pct": 100.0 * differ.sum() / mask.sum(),
            "land_as_water_km2": (free & ~ref_free & mask).sum() * cell / 1e6,
            "water_as_land_km2": (~free & ref_free & mask).sum() * cell / 1e6,
        })
    return rows


def build_times() -> dict[str, float]:
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        os.environ["USVPLAN_CACHE_DIR"] = tmp
        for provider in builtin.PROVIDERS.values():
            out[provider.name] = builtin.build_cache(provider)
        os.environ.pop("USVPLAN_CACHE_DIR")
    return out


def _plan_seconds(chart: str) -> float:
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, "-m", "usvplan", "plan", str(BAY), "--chart", chart, "--spacing", "283", "--out", tmp, "-q"]
        t = time.perf_counter()
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
        return time.perf_counter() - t


def warm_plans(repeats: int) -> dict[str, Any]:
    charts = {"shipped": str(WORLDS["dalian-bay"][1]), **{p: f"builtin:{p}" for p in builtin.PROVIDERS}}
    for chart in charts.values():  # warm the cache and the OS's file cache
        _plan_seconds(chart)
    times: dict[str, list[float]] = {k: [] for k in charts}
    for _ in range(repeats):
        for key, chart in charts.items():
            times[key].append(_plan_seconds(chart))
    med = {k: statistics.median(v) for k, v in times.items()}
    return {"median_s": med, "ratio_to_shipped": {k: med[k] / med["shipped"] for k in med}, "runs": times}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--no-build", action="store_true")
    args = ap.parse_args()
    result: dict[str, Any] = {"machine": os.uname().nodename, "cpus": os.cpu_count(), "date": time.strftime("%Y-%m-%d")}
    if not args.no_build:
        result["build_s"] = build_times()
    for p in builtin.PROVIDERS.values():
        if not builtin.is_cached(p):
            builtin.build_cache(p)
    result["agreement"] = [row for name in WORLDS for row in agreement(name)]
    result["warm_plan"] = warm_plans(args.repeats)
    out = ROOT / "benchmarks/results/builtin.json"
    out.write_text(json.dumps(result, indent=2) + "\n")
    print("| world | provider | reference | water ref / builtin km2 | cells disagreeing % | land as water / water as land km2 |")
    print("|---|---|---|---|---|---|")
    for r in result["agreement"]:
        print(f"| {r['world']} | {r['provider']} | {r['reference']} | {r['ref_water_km2']:.2f} / {r['builtin_water_km2']:.2f} "
              f"| {r['disagree_pct']:.2f} | {r['land_as_water_km2']:.3f} / {r['water_as_land_km2']:.3f} |")
    if "build_s" in result:
        print("cache build s:", {k: round(v, 1) for k, v in result["build_s"].items()})
    w = result["warm_plan"]
    print("warm plan median s:", {k: round(v, 2) for k, v in w["median_s"].items()},
          "ratio:", {k: round(v, 2) for k, v in w["ratio_to_shipped"].items()})


if __name__ == "__main__":
    main()
