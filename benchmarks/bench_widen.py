"""The grid's widening (issue 9, deliverable 5): what each world's grid joins beyond the area, and what it costs.

For each world of ``bench_global``, loaded as ``usvplan plan`` loads it (its
resolution and safety; margin sensor range + safety), in one process:

* the grid as given (``load_world(widen=False)``) and as widened: cells,
  the world's note (how it was widened), and the area's water and safe
  water joined (km²);
* the median time of ``load_world`` over ``--repeats`` runs, with and
  without the widening;
* ``--every-side``: also the grid widened on every side to the kept grid's
  widest reach, as before stop 27 cut the sides back, for its cells.

Usage::

    python benchmarks/bench_widen.py                          # the worlds whose grid is widened
    python benchmarks/bench_widen.py --worlds skerry,adriatic --repeats 5 --every-side

The NOAA chart worlds are skipped, saying so, when the shared data are absent.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import sys
import time
from pathlib import Path

import numpy as np
from bench_global import WORLDS

from usvplan.grid.spec import cells_for
from usvplan.io.inputs import LoadedWorld, WorldRequest, load_world
from usvplan.params import GridParams
from usvplan.sensor import SensorParams

#: The worlds whose grid is widened at stop 27 (the others load as given).
WIDENED = ("skerry", "adriatic", "builtin-aland", "builtin-stockholm-inner", "dalian-region-builtin")


def request(name: str) -> WorldRequest:
    """The world's request as ``usvplan plan`` builds it from bench_global's options."""
    area, chart, opts = WORLDS[name]
    res = float(opts[opts.index("-r") + 1])
    safety = float(opts[opts.index("--safety") + 1]) if "--safety" in opts else 20.0
    if "--min-depth" in opts:
        raise SystemExit(f"{name}: an ENC world; this benchmark reads coastline and raster charts only")
    grid = GridParams(resolution_m=res, margin_m=SensorParams().range_m + safety)
    return WorldRequest(area=str(area), charts=(str(chart),), grid=grid, safety_m=safety)


def joined_km2(loaded: LoadedWorld) -> tuple[float, float]:
    """The area's water joined to its sea and the safe water the vehicle reaches, km²."""
    w = loaded.world
    cell = loaded.spec.cell_area_m2 / 1e6
    return w.water_cells[1] * cell, int(np.count_nonzero(w.navigable_in_area)) * cell


def median_load(req: WorldRequest, widen: bool, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        load_world(req, widen=widen)
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def every_side_cells(req: WorldRequest, loaded: LoadedWorld) -> int:
    """Cells of the grid reaching as far on every side as the widened one does on its farthest."""
    west, south, east, north = loaded.spec.bounds
    minx, miny, maxx, maxy = loaded.area_local.bounds
    far = max(minx - west, miny - south, east - maxx, north - maxy)
    return cells_for(loaded.area_local, dataclasses.replace(req.grid, margin_m=far), loaded.crs)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worlds", default=",".join(WIDENED))
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--every-side", action="store_true")
    args = ap.parse_args()
    print("| world | cells as given | cells widened | every side | water km² joined | safe km² reached | load s (as given) | load s (widened) | how |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---|")
    for name in args.worlds.split(","):
        chart = WORLDS[name][1]
        if isinstance(chart, Path) and not chart.exists():
            print(f"skipping {name}: {chart} not found (set USVPLAN_SHARED_DATA)", file=sys.stderr)
            continue
        req = request(name)
        given, widened = load_world(req, widen=False), load_world(req)
        (w0, s0), (w1, s1) = joined_km2(given), joined_km2(widened)
        side = f"{every_side_cells(req, widened):,}" if args.every_side and widened.notes else "-"
        how = widened.notes[0].split(":")[0] if widened.notes else "as given"
        t0, t1 = median_load(req, False, args.repeats), median_load(req, True, args.repeats)
        print(f"| {name} | {given.spec.cells:,} | {widened.spec.cells:,} | {side} | {w1 - w0:.3f} | {s1 - s0:.3f} | "
              f"{t0:.2f} | {t1:.2f} | {how} |", flush=True)


if __name__ == "__main__":
    main()
