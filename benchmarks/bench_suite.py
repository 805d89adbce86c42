"""The benchmark suite: time and memory of a plan against grid cells and against track length, stage by stage.

Not part of CI's pass or fail. Each run is a fresh ``usvplan plan`` process
on the Dalian region (GSHHG coastline, 2,289 km2 of water) or a generated
archipelago, writing every file; stages come from the report's
``runtime_s`` (``load_world``: read, rasterise, expand and label;
``sweep``: decompose, lay and order; ``true_world``; ``simulate``;
``route``; ``smooth``; ``coverage``; ``fill``; ``metrics``), ``write`` is
the rest of the process's wall time after the plan (writing and imports),
and the peak memory is the child's own ``ru_maxrss``.

Two series:

* cells: the region at resolutions giving about 1, 4, 16 and 64 M cells
  (S = 283 m);
* track length: the region at 20 m cells with spacings giving about 100,
  1,000, 3,000 and 10,000 km of lanes;
* generated: a 40 x 40 km archipelago of 400 seeded random islands at 10 m
  (16 M cells), the worst case for the layout (many small cells).

The issue-12 target is measured against the *floor* in the same run: a
fresh ``benchmarks/floor.py`` process on the same region at 10 m (the
plan's imports, reading the chart, reprojecting and rasterising it; no
files), beside the default plan of that region (``--target``: three of each,
interleaved, medians).

Usage::

    python benchmarks/bench_suite.py            # both series, once each, and the target once
    python benchmarks/bench_suite.py --quick    # 1 and 4 M cells, 100 and 1,000 km
    python benchmarks/bench_suite.py --target   # the region's plan against its floor, 3 each

To profile the region's plan (what ``docs/benchmarks.md`` quotes)::

    py-spy record -r 50 -f raw -o region.txt -- python -m usvplan plan \
        sample_data/dalian/dalian_region_box.geojson --chart sample_data/dalian/dalian_gshhs_f_land.geojson \
        -r 10 --spacing 283 --out /tmp/region -q

Writes ``benchmarks/results/suite.csv`` and ``benchmarks/results/suite.png``
(log-log: time against cells, time against track length).
"""

from __future__ import annotations

import argparse
import csv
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
REGION = ROOT / "sample_data/dalian/dalian_region_box.geojson"
REGION_CHART = ROOT / "sample_data/dalian/dalian_gshhs_f_land.geojson"
RESULTS = ROOT / "benchmarks/results"
STAGES = ("load_world", "sweep", "true_world", "simulate", "route", "smooth", "coverage", "fill", "metrics")

#: Region grid cells at 10 m: 35.3 M; resolution for a target count scales as sqrt.
REGION_CELLS_AT_10M = 35.3e6


def region_runs(quick: bool) -> list[tuple[str, str, list[str]]]:
    cells = (1e6, 4e6) if quick else (1e6, 4e6, 16e6, 64e6)
    out = []
    for n in cells:
        res = 10.0 * (REGION_CELLS_AT_10M / n) ** 0.5
        out.append(("cells", f"region {n / 1e6:g} M cells", ["-r", f"{res:.2f}", "--spacing", "283", "--max-cells", "70000000"]))
    lengths = (100.0, 1000.0) if quick else (100.0, 1000.0, 3000.0, 10000.0)
    for km in lengths:
        # Lanes over the water the vehicle reaches (1,887 km2 at 20 m cells): spacing = A / length.
        spacing = 1887e6 / (km * 1000.0)
        out.append(("track", f"region ~{km:g} km of lanes", ["-r", "20", "--spacing", f"{spacing:.1f}", "--sensor-range", f"{max(200.0, spacing / 2 ** 0.5):.1f}"]))
    return out


def archipelago(folder: Path, seed: int = 7) -> tuple[Path, Path]:
    """A generated archipelago in UTM 51N: area and land files (GeoJSON), seeded."""
    import numpy as np
    import shapely
    from pyproj import Transformer

    rng = np.random.default_rng(seed)
    to_ll = Transformer.from_crs("EPSG:32651", "EPSG:4326", always_xy=True)
    x0, y0, side = 500_000.0, 4_300_000.0, 40_000.0
    islands = []
    for _ in range(400):
        cx, cy = x0 + rng.uniform(0, side), y0 + rng.uniform(0, side)
        r = rng.lognormal(np.log(150.0), 0.8)
        k = int(rng.integers(5, 12))
        ang = np.sort(rng.uniform(0, 2 * np.pi, k))
        rad = r * rng.uniform(0.5, 1.0, k)
        islands.append(shapely.Polygon(np.c_[cx + rad * np.cos(ang), cy + rad * np.sin(ang)]).buffer(0))
    land = shapely.transform(shapely.union_all(islands), lambda c: np.c_[to_ll.transform(c[:, 0], c[:, 1])])
    area = shapely.transform(shapely.box(x0, y0, x0 + side, y0 + side).segmentize(1000.0), lambda c: np.c_[to_ll.transform(c[:, 0], c[:, 1])])
    paths = []
    for name, geom in (("area.geojson", area), ("land.geojson", land)):
        fc = {"type": "FeatureCollection", "features": [{"type": "Feature", "properties": {}, "geometry": json.loads(shapely.to_geojson(geom))}]}
        (folder / name).write_text(json.dumps(fc))
        paths.append(folder / name)
    return paths[0], paths[1]


def run_one(area: Path, chart: Path, extra: list[str]) -> dict[str, Any]:
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, "-m", "usvplan", "plan", str(area), "--chart", str(chart), *extra, "--out", tmp, "-q"]
        t = time.perf_counter()
        with tempfile.TemporaryFile("w+") as err:
            proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=err, text=True)
            _, status, usage = os.wait4(proc.pid, 0)
            wall = time.perf_counter() - t
            if os.waitstatus_to_exitcode(status) not in (0, 3):
                err.seek(0)
                raise SystemExit(f"usvplan failed: {' '.join(cmd)}: {err.read().strip()}")
        rep = json.loads((Path(tmp) / "report.json").read_text())
    rt = rep["runtime_s"]
    row: dict[str, Any] = {
        "cells": rep["grid"]["cells"],
        "track_km": rep["path"]["length_m"] / 1000.0,
        "wall_s": wall,
        "plan_s": rt["total"],
        "write_s": wall - rt["total"],
        "peak_mb": usage.ru_maxrss / 1024.0,
        "coverage_pct": rep["coverage"]["percent"],
    }
    row.update({f"{s}_s": rt.get(s, 0.0) for s in STAGES})
    return row


def run_floor() -> float:
    """Wall time of ``benchmarks/floor.py`` on the region at 10 m (import, read, reproject, rasterise): the plan's floor, seconds."""
    t = time.perf_counter()
    subprocess.run([sys.executable, str(ROOT / "benchmarks/floor.py"), str(REGION), str(REGION_CHART), "10"], check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - t


def target(repeats: int) -> dict[str, Any]:
    """The region's default plan at 10 m against its floor, interleaved so that load falls on both alike (medians)."""
    floors, plans = [], []
    for _ in range(repeats):
        floors.append(run_floor())
        plans.append(run_one(REGION, REGION_CHART, ["-r", "10", "--spacing", "283"]))
    plan = sorted(plans, key=lambda r: r["wall_s"])[len(plans) // 2]
    floor = statistics.median(floors)
    return {"floor_s": floor, "plan_wall_s": plan["wall_s"], "ratio": plan["wall_s"] / floor, "peak_mb": max(r["peak_mb"] for r in plans),
            "stages": {s: plan[s + "_s"] for s in STAGES}, "write_s": plan["write_s"], "repeats": repeats}


def plot(rows: list[dict[str, Any]], path: Path) -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(12, 5), dpi=100)
    FigureCanvasAgg(fig)
    for k, (series, x, label) in enumerate((("cells", "cells", "grid cells"), ("track", "track_km", "route length (km)"))):
        ax = fig.add_subplot(1, 2, k + 1)
        sel = sorted((r for r in rows if r["series"] == series), key=lambda r: r[x])
        for y, style in (("wall_s", "o-"), ("load_world_s", "s--"), ("sweep_s", "^--"), ("simulate_s", "v--"), ("coverage_s", "d--")):
            ax.loglog([r[x] for r in sel], [max(r[y], 1e-3) for r in sel], style, label=y.removesuffix("_s"))
        ax.set_xlabel(label)
        ax.set_ylabel("seconds")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(f"usvplan plan, Dalian region ({time.strftime('%Y-%m-%d')}, {os.cpu_count()} cores)")
    fig.savefig(path)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--target", action="store_true", help="only the region's plan against its floor, three of each")
    args = ap.parse_args()
    if args.target or not args.quick:
        t = target(3 if args.target else 1)
        RESULTS.mkdir(exist_ok=True)
        (RESULTS / "target.json").write_text(json.dumps(t, indent=1) + "\n")
        print(f"region at 10 m: plan {t['plan_wall_s']:.1f} s, floor {t['floor_s']:.2f} s, ratio {t['ratio']:.1f}, peak {t['peak_mb']:.0f} MB; "
              + ", ".join(f"{k} {v:.1f}" for k, v in t["stages"].items()) + f", write {t['write_s']:.1f}", flush=True)
        if args.target:
            return
    rows = []
    for series, name, extra in region_runs(args.quick):
        row = {"series": series, "world": name, **run_one(REGION, REGION_CHART, extra)}
        rows.append(row)
        print(f"{name}: {row['cells'] / 1e6:.1f} M cells, {row['track_km']:.0f} km, {row['wall_s']:.1f} s, {row['peak_mb']:.0f} MB", flush=True)
    if not args.quick:
        with tempfile.TemporaryDirectory() as gen:
            area, land = archipelago(Path(gen))
            row = {"series": "generated", "world": "generated archipelago, 400 islands", **run_one(area, land, ["-r", "10", "--spacing", "283"])}
        rows.append(row)
        print(f"{row['world']}: {row['cells'] / 1e6:.1f} M cells, {row['track_km']:.0f} km, {row['wall_s']:.1f} s, {row['peak_mb']:.0f} MB", flush=True)
    RESULTS.mkdir(exist_ok=True)
    with open(RESULTS / "suite.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    plot(rows, RESULTS / "suite.png")
    print("| world | cells (M) | route (km) | wall s | " + " | ".join(STAGES) + " | write | peak MB |")
    print("|---|---|---|---|" + "---|" * len(STAGES) + "---|---|")
    for r in rows:
        print(f"| {r['world']} | {r['cells'] / 1e6:.1f} | {r['track_km']:.0f} | {r['wall_s']:.1f} | "
              + " | ".join(f"{r[s + '_s']:.1f}" for s in STAGES) + f" | {r['write_s']:.1f} | {r['peak_mb']:.0f} |")


if __name__ == "__main__":
    main()
