"""What the gap visits cost and buy: the default layout laid with and without them, against A/S.

The chart-aware layout (``usvplan.sweep.cell_layout``) lays the lanes,
tours them, then visits the patches of water the tour leaves unsearched, in
the same tour (``gaps=True``, the default). This lays each world both ways,
as ``usvplan plan`` would (S = 283 m, the footprint S/2, 20 m cells, safety
20 m, the default turning radius), and prints the laid length by kind, its
ratio to A/S (A/S read from ``benchmarks/results/global.json``), and the
share of the water within the footprint of the navigable water that the
laid route searches, with the largest patch it leaves. Laid, not sailed:
no simulation, no smoothing (which takes 1 to 2 % off).

Usage::

    python benchmarks/bench_gaps.py                          # the four worlds over the 1.15 target
    python benchmarks/bench_gaps.py --worlds harbour,skerry

Figures are quoted in ``docs/benchmarks.md``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
from scipy import ndimage

from usvplan.coverage import CoverageMeter
from usvplan.grid.dilate import near_within
from usvplan.io.inputs import WorldRequest, load_world
from usvplan.mission import MissionParams
from usvplan.params import GridParams
from usvplan.sweep import SweepParams, SweepPlan, cell_layout

ROOT = Path(__file__).resolve().parent.parent
S = 283.0


def searched(plan: SweepPlan, world, radius: float) -> tuple[float, float]:  # type: ignore[no-untyped-def]
    """The laid route's coverage of the water within ``radius`` of the navigable water (percent) and its largest missed patch (ha)."""
    target = near_within(world.navigable, world.searchable, radius, world.spec.resolution)
    pts = np.array([plan.legs[0].start] + [leg.end for leg in plan.legs])
    cov = CoverageMeter(world, 2.0 * radius, radius, "swath", target=target, sweep_width_m=2.0 * radius).add(pts)
    labels, n = ndimage.label(target & ~cov.covered, structure=np.ones((3, 3), dtype=bool))
    largest = int(np.bincount(labels.ravel())[1:].max()) if n else 0
    return cov.percent, largest * world.spec.cell_area_m2 / 1e4


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worlds", default="harbour,fjord,adriatic,lismore")
    args = ap.parse_args()
    bounds = {r["world"]: r["lower_bound_km"] for r in json.loads((ROOT / "benchmarks/results/global.json").read_text())["rows"]
              if r["layout"] == "cells"}
    sweep = MissionParams(sweep=SweepParams(spacing_m=S)).layout_sweep
    print("| world | A/S km | gap visits | lanes km | turns km | transits km | gap visits km | laid km | ratio | coverage % | largest patch left ha |")
    print("|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for name in args.worlds.split(","):
        folder = ROOT / "tests/data/worlds" / name
        loaded = load_world(WorldRequest(area=str(folder / "area.geojson"), charts=(str(folder / "land.gpkg"),),
                                         grid=GridParams(20.0), safety_m=20.0))
        for gaps in (False, True):
            plan = cell_layout(loaded.area_local, loaded.world, sweep, S / 2.0, gaps=gaps)
            kinds = {k: v / 1000.0 for k, v in plan.length_by_kind().items()}
            km = sum(kinds.values())
            pct, patch = searched(plan, loaded.world, S / 2.0)
            print(f"| {name} | {bounds[name]:.1f} | {'yes' if gaps else 'no'} | {kinds.get('lane', 0.0):.1f} | {kinds.get('turn', 0.0):.1f} | "
                  f"{kinds.get('transit', 0.0):.1f} | {kinds.get('fill', 0.0):.1f} | {km:.1f} | {km / bounds[name]:.2f} | {pct:.2f} | {patch:.1f} |",
                  flush=True)


if __name__ == "__main__":
    main()
