"""Other global patterns against the chart-aware layout (issue 9): contour rings, and a headland ring with lanes.

An experiment, not a feature: each pattern's pieces are toured, joined and
gap-visited with the layout's own machinery (:mod:`usvplan.sweep.layout`),
and measured as laid (before simulation and smoothing) against A/S, with the
layout's coverage meter. S = 283 m, 20 m cells, safety 20 m, on the GSHHG
test worlds of ``tests/data/worlds``.

* ``layout``: :func:`usvplan.sweep.layout.cell_layout`, the default.
* ``rings``: the boundaries of the water eroded by S/2 + kS, k = 0, 1, ...
  (contour-parallel passes), each closed ring a piece entered at one of six
  points either way.
* ``headland``: one ring S/2 off the coast, and the layout's lanes cut to
  the water inside it (lanes that end on the headland pass).

Usage::

    python benchmarks/bench_patterns.py --worlds fjord,harbour

Figures are quoted in ``docs/benchmarks.md`` (issue 9).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import rasterio.features
import shapely
from shapely.geometry import shape
from shapely.geometry.base import BaseGeometry

from usvplan.coverage import CoverageMeter
from usvplan.geometry import Points, length
from usvplan.grid.dilate import near_within
from usvplan.grid.follow import FollowGrid
from usvplan.grid.paths import PathFinder
from usvplan.io.inputs import WorldRequest, load_world
from usvplan.params import GridParams
from usvplan.sweep import SweepParams
from usvplan.sweep import layout as L
from usvplan.world import GridWorld

ROOT = Path(__file__).resolve().parent.parent
S = 283.0


def water_of(world: GridWorld) -> BaseGeometry:
    """The area's reachable water as polygons, metres (local CRS)."""
    shapes = rasterio.features.shapes(world.searchable.view(np.uint8), mask=world.searchable, transform=world.spec.transform)
    return shapely.union_all([shape(g) for g, v in shapes if v == 1])


def ring_pieces(world: GridWorld, water: BaseGeometry, finder: PathFinder, insets: list[float]) -> list[L._Piece]:
    """``water``'s boundary eroded by each inset (metres), as tour pieces; segments not clear on the grid are dropped."""
    spec = world.spec
    out = []
    for inset in insets:
        inner = water.buffer(-inset, quad_segs=4).simplify(spec.resolution / 2.0)
        if inner.is_empty:
            break
        for poly in getattr(inner, "geoms", [inner]):
            for ring in [poly.exterior, *poly.interiors]:
                out += _pieces_of_ring(np.asarray(ring.coords), finder)
    return out


def _pieces_of_ring(pts: Points, finder: PathFinder) -> list[L._Piece]:
    if len(pts) < 4:
        return []
    ok = np.array([finder.grid.clear(tuple(a), tuple(b)) for a, b in zip(pts[:-1], pts[1:])])
    if ok.all():
        ways = []
        for e in np.linspace(0, len(pts) - 1, 6, endpoint=False).astype(int):
            loop = np.vstack([pts[e:-1], pts[: e + 1]])
            ways += [(("ring", None, loop),), (("ring", None, loop[::-1]),)]
        return [L._Piece(entries=tuple((float(w[0][2][0, 0]), float(w[0][2][0, 1])) for w in ways), ways=tuple(ways))]
    out, run = [], [pts[0]]
    for good, nxt in zip(ok, pts[1:]):
        if good:
            run.append(nxt)
            continue
        out.append(np.array(run))
        run = [nxt]
    out.append(np.array(run))
    return [
        L._Piece(entries=(tuple(r[0]), tuple(r[-1])), ways=((("ring", None, r),), (("ring", None, r[::-1]),)))
        for r in out if len(r) > 1 and length(r) >= S
    ]


def toured(world: GridWorld, finder: PathFinder, pieces: list[L._Piece]) -> tuple[float, float]:
    """Length (metres) and coverage (%) of the pieces toured, with the layout's gap rounds."""
    radius = S / 2.0
    target = near_within(world.navigable, world.searchable, radius, world.spec.resolution)

    def measure(parts: list[L.Part]) -> tuple[CoverageMeter, object]:
        meter = CoverageMeter(world, S, radius, "swath", target=target, sweep_width_m=S)
        return meter, meter.add(np.vstack([p.points for p in parts]))

    parts = L._parts(pieces, L._order(pieces, finder, None)[0], finder, None)
    for _ in range(L.GAP_ROUNDS):
        meter, cov = measure(parts)
        extra = L._gap_pieces(world, cov, meter, parts, None)  # type: ignore[arg-type]
        if not extra:
            break
        pieces = pieces + extra
        parts = L._parts(pieces, L._order(pieces, finder, None)[0], finder, None)
    _, cov = measure(parts)
    return float(sum(length(p.points) for p in parts)), float(cov.percent)  # type: ignore[attr-defined]


def run(name: str) -> list[str]:
    folder = ROOT / "tests/data/worlds" / name
    req = WorldRequest(area=str(folder / "area.geojson"), charts=(str(folder / "land.gpkg"),), grid=GridParams(resolution_m=20.0), safety_m=20.0)
    loaded = load_world(req)
    world, area = loaded.world, loaded.area_local
    finder = PathFinder(FollowGrid(world.spec, world.navigable, edge_band_m=world.safety_m))
    bound = np.count_nonzero(world.searchable) * world.spec.cell_area_m2 / S
    params = SweepParams(spacing_m=S)
    rows = []
    t = time.perf_counter()
    plan = L.cell_layout(area, world, params, S / 2.0)
    laid = sum(np.hypot(leg.end[0] - leg.start[0], leg.end[1] - leg.start[1]) for leg in plan.legs)
    rows.append(("layout", laid, plan.planned_coverage_pct or 0.0, time.perf_counter() - t))
    t = time.perf_counter()
    water = water_of(world)
    rings = ring_pieces(world, water, finder, [S / 2.0 + k * S for k in range(200)])
    rows.append(("rings", *toured(world, finder, rings), time.perf_counter() - t))
    t = time.perf_counter()
    head = ring_pieces(world, water, finder, [S / 2.0])
    # The lanes run only inside the headland ring: the navigable water in the area, less the outer band.
    world.__dict__["navigable_in_area"] = world.navigable & world.area_mask & world.spec.rasterize(water.buffer(-S / 2.0 + 1.0))
    best = None
    for frame, lines in L._directions(area, world, params, finder):
        got = toured(world, finder, L._stretch_pieces(lines, frame) + head)
        best = got if best is None or got[0] < best[0] else best
    assert best is not None
    rows.append(("headland", *best, time.perf_counter() - t))
    return [f"| {name} | {p} | {bound / 1000:.1f} | {m / 1000:.1f} | {m / bound:.2f} | {c:.2f} | {s:.1f} |" for p, m, c, s in rows]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worlds", default="fjord,harbour")
    args = ap.parse_args()
    print("| world | pattern | A/S km | laid km | ratio | coverage % | s |")
    print("|---|---|---:|---:|---:|---:|---:|")
    for name in args.worlds.split(","):
        for line in run(name):
            print(line, flush=True)


if __name__ == "__main__":
    main()
