"""Benchmark: the Dalian region as one search area at 10 m cells (about 35 M cells).

Measures, in one run and one process, the median of several repeats of:

* ``rasterize``: a bare ``rasterio.features.rasterize`` of the region's land
  polygons (already in the local CRS) onto the same grid: the baseline;
* ``world``: :func:`usvplan.io.inputs.load_world`, i.e. read the files,
  reproject, rasterise, expand by the safety radius and label the reachable
  water; and ``world+navigable``, which also labels the safe water;
* ``expand-buffer`` vs ``expand-edt``: the safety expansion done by
  buffering the polygons and rasterising, against a Euclidean distance
  transform of the whole grid;

and, in a fresh subprocess, the peak resident memory of ``world+navigable``.

Run: ``python benchmarks/bench_world.py [--repeats 5] [--resolution 10]``.
Targets (issue 2): ``world`` <= 3 s and <= 1.5 GB on a 2-core machine.
"""

from __future__ import annotations

import argparse
import json
import resource
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
AREA = ROOT / "sample_data/dalian/dalian_region_box.geojson"
CHART = ROOT / "sample_data/dalian/dalian_gshhs_f_land.geojson"


def median_time(fn: Callable[[], object], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def request(resolution: float):  # type: ignore[no-untyped-def]
    from usvplan.io.inputs import WorldRequest
    from usvplan.params import GridParams

    return WorldRequest(
        area=str(AREA),
        charts=(str(CHART),),
        grid=GridParams(resolution_m=resolution, margin_m=220.0),
        safety_m=20.0,
    )


def peak_memory_child(resolution: float) -> None:
    """Run world+navigable once and print the peak RSS in MB."""
    from usvplan.io.inputs import load_world

    lw = load_world(request(resolution))
    _ = lw.world.navigable
    print(peak_rss_mb())


def peak_rss_mb() -> float:
    """This process's peak resident memory, MB.

    ``VmHWM`` rather than ``getrusage``: after fork and exec, ``ru_maxrss``
    still counts the parent's peak at the time of the fork.
    """
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith("VmHWM:"):
                    return float(line.split()[1]) / 1024.0
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--resolution", type=float, default=10.0)
    ap.add_argument("--memory-child", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.memory_child:
        peak_memory_child(args.resolution)
        return

    import numpy as np
    import rasterio.features
    from scipy import ndimage

    from usvplan.io.inputs import load_world

    req = request(args.resolution)
    lw = load_world(req)  # warm-up, and the inputs of the baselines
    spec = lw.spec
    (chart,) = lw.charts
    import shapely

    polys = [g for g in shapely.get_parts(chart.obstacles)]  # type: ignore[union-attr]

    def bare_rasterize() -> object:
        return rasterio.features.rasterize(
            ((g, 1) for g in polys), out_shape=spec.shape, transform=spec.transform, fill=0, dtype="uint8"
        )

    def world() -> object:
        return load_world(req)

    def world_nav() -> object:
        w = load_world(req).world
        return w.navigable

    def expand_buffer() -> object:
        return lw.world.obstacles.within(spec, 20.0)

    land = ~lw.world.free

    def expand_edt() -> object:
        return ndimage.distance_transform_edt(~land, sampling=spec.resolution) <= 20.0

    results = {
        "cells": spec.cells,
        "grid": f"{spec.cols} x {spec.rows} at {spec.resolution:g} m",
        "repeats": args.repeats,
        "rasterize_s": median_time(bare_rasterize, args.repeats),
        "world_s": median_time(world, args.repeats),
        "world_navigable_s": median_time(world_nav, args.repeats),
        "expand_buffer_s": median_time(expand_buffer, args.repeats),
        "expand_edt_s": median_time(expand_edt, max(1, min(args.repeats, 3))),
    }
    a = expand_buffer()
    b = expand_edt()
    results["expand_cells_differing"] = int(np.count_nonzero(np.asarray(a) != np.asarray(b)))
    results["world_over_rasterize"] = results["world_s"] / results["rasterize_s"]
    results["world_navigable_over_rasterize"] = results["world_navigable_s"] / results["rasterize_s"]
    results["edt_over_buffer"] = results["expand_edt_s"] / results["expand_buffer_s"]
    child = subprocess.run(
        [sys.executable, __file__, "--memory-child", "--resolution", str(args.resolution)],
        capture_output=True,
        text=True,
        check=True,
    )
    results["world_navigable_peak_mb"] = float(child.stdout.strip().splitlines()[-1])
    stats = lw.world.stats()
    results["water_km2"] = stats.water_m2 / 1e6
    for k, v in results.items():
        print(f"{k:32s} {v:.3f}" if isinstance(v, float) else f"{k:32s} {v}")
    print(json.dumps(results))


if __name__ == "__main__":
    main()
