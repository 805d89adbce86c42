"""An area beyond one grid: planned in tiles, in parallel, joined into one route, and written.

When the area's grid at the asked resolution would exceed ``--max-cells``
(or with ``--tile-km``), the area is cut into tiles of equal area
(:func:`usvplan.fleet.split_water` on the area's cells, cuts along the
lanes on the lane lattice), as many as make every tile's grid fit the
budget; each tile is a plan of its own
(:mod:`usvplan.io.tasks`, here, in a pool or on Dask), written into
``DIR/tile-NN`` as soon as it is back and then let go, so the parent holds
one tile at a time. The tiles' routes are joined by
:func:`usvplan.join.join_routes`, each transit found on a grid at the asked
resolution round its two ends, and the
whole route is written in ``DIR`` (``route.geojson``, ``route.gpx``,
``report.json``, ``report.md``, ``map.png``).

Coverage is reported as each tile's own route over its own water, added
up: a lower bound, since a route also sweeps a little of its neighbour's
water, and the transits some more.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from shapely.geometry import LineString
from shapely.geometry.base import BaseGeometry

from usvplan import __version__
from usvplan.crs import WGS84, to_crs, transformer
from usvplan.errors import GridTooLargeError, UsvplanError
from usvplan.fleet import (
    SplitFrame,
    cut_off_m2,
    split_water,
    unreachable_water,
    without,
)
from usvplan.geometry import XY, Points
from usvplan.grid.spec import cells_for, coarser_to_fit, fitting_resolution
from usvplan.io.atomic import OutputSet
from usvplan.io.fleet_files import write_parts_map
from usvplan.io.fleet_plan import cut_frame, sub_request, whole_area_warnings
from usvplan.io.geojson import STYLE, dumps, feature_collection
from usvplan.io.gpx import GpxPlan, write_gpx
from usvplan.io.inputs import (
    LoadedWorld,
    WorldRequest,
    load_world,
)
from usvplan.io.tasks import PlanOutcome, PlanTask, TaskFailed, each_outcome
from usvplan.join import JoinedRoute, join_routes, transit_in
from usvplan.mission import MissionParams
from usvplan.report import rounded
from usvplan.world import GridWorld

#: Share of the cell budget a tile aims for: its grid has a margin, and a tile of much land has a larger box than its water.
TILE_SHARE = 0.5
#: The most tiles an area is cut into; beyond, the area is refused as too large for the budget.
MAX_TILES = 16


@dataclass(frozen=True)
class TileFigures:
    """What is kept of a tile once written: its route and figures."""

    name: str
    route: Points
    length_m: float
    duration_s: float
    covered_m2: float
    water_m2: float
    clearance_m: float
    warnings: tuple[str, ...]
    area_m2: float


@dataclass(frozen=True, eq=False)
class TiledResult:
    """An area planned in tiles and joined."""

    split_world: LoadedWorld
    parts: tuple[Any, ...]
    tiles: tuple[TileFigures, ...]
    joined: JoinedRoute
    params: MissionParams

    @property
    def coverage_pct(self) -> float:
        """Each tile's covered water over all the tiles' water, percent (a lower bound)."""
        water = sum(t.water_m2 for t in self.tiles)
        return 100.0 * sum(t.covered_m2 for t in self.tiles) / water if water else 100.0

    @property
    def clearance_m(self) -> float:
        """The least clearance of any tile's route and of the joins, metres."""
        return min([t.clearance_m for t in self.tiles] + [self.joined.join_clearance_m])


def tile_count(split: LoadedWorld, req: WorldRequest, tile_km: float | None) -> int:
    """Tiles the area of ``split`` needs at ``req``'s resolution: for the cell budget, and for ``tile_km`` when given;
    refused beyond :data:`MAX_TILES`."""
    area = split.area_local
    cells = cells_for(area, req.grid, split.crs)
    n = math.ceil(cells / (TILE_SHARE * req.grid.max_cells))
    if tile_km is not None:
        n = max(n, math.ceil(area.area / (tile_km * 1000.0) ** 2))
    if n > MAX_TILES:
        raise GridTooLargeError(cells, req.grid.max_cells, req.grid.resolution_m, fitting_resolution(area, req.grid, split.crs))
    return max(n, 1)


def tiles_within_budget(split: LoadedWorld, req: WorldRequest, count: int, frame: SplitFrame) -> list[BaseGeometry]:
    """The area cut into ``count`` tiles of equal area, or more until every tile's grid is within the budget.

    Tiles share the area, not its water: a grid is as large as its tile's
    box, land and all.
    """
    w = split.world
    for n in range(count, MAX_TILES + 1):
        parts = split_water(w.area_mask, w.spec, split.area_local, [1.0] * n, frame)
        cells = [cells_for(p, req.grid, split.crs) for p in parts]
        if max(cells) <= req.grid.max_cells:
            # A tile with none of the sea's water (all land, or water cut off from the area's sea) has nothing to search.
            kept = without(parts, unreachable_water(w))
            return [p for p in kept if not p.is_empty and (w.spec.rasterize(p) & w.navigable).any()]
    raise GridTooLargeError(max(cells), req.grid.max_cells, req.grid.resolution_m, req.grid.resolution_m * 2)


def plan_tiled(
    split: LoadedWorld, req: WorldRequest, params: MissionParams, count: int, on_tile: Callable[[PlanOutcome], None],
    unknown: Path | None = None, start_lonlat: XY | None = None, jobs: int = 1, scheduler: str | None = None,
) -> TiledResult:
    """Cut the area of ``split`` (:func:`~usvplan.io.fleet_plan.split_world_for`) into ``count`` tiles or more, plan
    them (``on_tile`` writes each as it comes), join their routes."""
    parts = tiles_within_budget(split, req, count, cut_frame(split, [params.sweep]))
    tasks = [
        PlanTask(f"tile-{k:02d}", sub_request(req, split, part, f"tile {k}"), params, unknown, start_lonlat)
        for k, part in enumerate(parts, start=1)
    ]
    tiles = []
    for part, done in zip(parts, each_outcome(tasks, jobs, scheduler)):
        if isinstance(done, TaskFailed):
            raise done
        on_tile(done)
        m = done.mission
        tiles.append(TileFigures(done.name, np.asarray(m.route), m.metrics.length_m, m.metrics.duration_s, m.coverage.covered_m2,
                                 m.coverage.reachable_water_m2, m.metrics.clearance.min_m, done.info.warnings, part.area))
    start_xy = None
    if start_lonlat is not None:
        p = transformer(WGS84, split.crs).transform(*start_lonlat)
        start_xy = (float(p[0]), float(p[1]))
    joined = join_routes([t.route for t in tiles], lambda a, b: _transit(req, split, a, b), start_xy)
    return TiledResult(split, tuple(parts), tuple(tiles), joined, params)


#: Windows round a transit's two ends tried in turn: (at least, metres; times the ends' distance).
TRANSIT_WINDOWS = ((2000.0, 0.5), (10000.0, 1.5), (30000.0, 3.0))


def _transit(req: WorldRequest, split: LoadedWorld, a: XY, b: XY) -> tuple[Points | None, float]:
    """A transit between tiles: on a grid at the asked resolution round its two ends (coarser where that is over
    the budget), wider if it finds no way, and last on the whole area's coarse grid from the safe cells nearest the ends."""
    d = math.hypot(b[0] - a[0], b[1] - a[1])
    for least, times in TRANSIT_WINDOWS:
        around = LineString([a, b]).buffer(max(least, times * d), cap_style="square")
        world = _window_world(req, split, around)
        if world is not None:
            way, gap = transit_in(world, a, b)
            if way is not None:
                return way, gap
    # Last, the whole area's coarse grid (its ends moved to the nearest safe cells); else the straight line, measured.
    return transit_in(split.world, a, b)


def _window_world(req: WorldRequest, split: LoadedWorld, around: BaseGeometry) -> GridWorld | None:
    """The world of the charts over ``around`` at the asked resolution, or as fine as the budget allows; ``None`` if it cannot be built."""
    grid = coarser_to_fit(around, req.grid, split.crs, req.grid.max_cells)
    try:
        return load_world(dataclasses.replace(sub_request(req, split, around, "transit"), grid=grid), widen=False).world
    except UsvplanError:
        return None


def tiled_warnings(r: TiledResult) -> tuple[str, ...]:
    """Where the joined plan falls short: clearance at the joins, straight joins, coverage under 99 %, water cut off."""
    out = [f"{t.name}: {w}" for t in r.tiles for w in t.warnings] + list(whole_area_warnings(r.split_world))
    safety = r.split_world.world.safety_m
    if r.joined.join_clearance_m < safety:
        out.append(f"a transit between tiles comes {r.joined.join_clearance_m:.1f} m from charted obstacles, under --safety {safety:g} m")
    if r.joined.straight_joins:
        out.append(f"{r.joined.straight_joins} transit(s) between tiles found no way through the water and are straight lines")
    if r.coverage_pct < 99.0:
        out.append(f"the tiles' routes cover {r.coverage_pct:.2f} % of their water, under 99 %")
    return tuple(out)


def tiled_report(r: TiledResult, runtime_s: float) -> dict[str, Any]:
    """``report.json`` of a tiled plan."""
    speed = r.params.vehicle.speed_m_s
    return {
        "usvplan": __version__,
        "kind": "tiled",
        "area": r.split_world.area_input.source,
        "path": {
            "length_m": rounded(r.joined.length_m),
            "duration_s": rounded(r.joined.length_m / speed),
            "join_length_m": rounded(r.joined.join_length_m),
            "join_clearance_m": rounded(r.joined.join_clearance_m) if math.isfinite(r.joined.join_clearance_m) else None,
            "clearance_min_m": rounded(r.clearance_m) if math.isfinite(r.clearance_m) else None,
        },
        "coverage": {"percent": rounded(r.coverage_pct, 2), "water_m2": rounded(sum(t.water_m2 for t in r.tiles)),
                     "covered_m2": rounded(sum(t.covered_m2 for t in r.tiles)), "kind": "lower bound: each tile's route over its own water",
                     "unreachable_water_m2": rounded(cut_off_m2(r.split_world.world))},
        "tiles": [{"name": t.name, "area_m2": rounded(t.area_m2), "length_m": rounded(t.length_m), "water_m2": rounded(t.water_m2),
                   "coverage_pct": rounded(100 * t.covered_m2 / t.water_m2 if t.water_m2 else 100.0, 2),
                   "clearance_m": rounded(t.clearance_m) if math.isfinite(t.clearance_m) else None}
                  for t in r.tiles],
        "order": [r.tiles[k].name for k in r.joined.order],
        "warnings": list(tiled_warnings(r)),
        "runtime_s": rounded(runtime_s, 2),
    }


def write_tiled(
    folder: Path, outputs: OutputSet, r: TiledResult, report: dict[str, Any], max_route_points: int, draw_map: bool = True
) -> list[str]:
    """The joined plan's files in ``folder`` (staged in ``outputs``); their names."""
    crs = r.split_world.crs
    to_ll = transformer(crs, WGS84)
    lon, lat = to_ll.transform(r.joined.points[:, 0], r.joined.points[:, 1])
    route_ll = [(float(a), float(b)) for a, b in zip(lon, lat)]
    feats: list[tuple[Any, dict[str, Any]]] = [(to_crs(r.split_world.area_local, crs, WGS84), {"kind": "area", **STYLE["area"]})]
    for t, part in zip(r.tiles, r.parts):
        feats.append((to_crs(part, crs, WGS84), {"kind": "tile", "name": t.name, "area_m2": rounded(part.area)}))
    for j in r.joined.joins:
        jl, jt = to_ll.transform(j[:, 0], j[:, 1])
        feats.append((LineString(np.column_stack([jl, jt])), {"kind": "join", "length_m": rounded(float(np.hypot(*np.diff(j, axis=0).T).sum()))}))
    if len(route_ll) >= 2:
        feats.append((LineString(route_ll), {"kind": "route", "name": "search route", "length_m": report["path"]["length_m"], **STYLE["route"]}))
    names = ["route.geojson", "route.gpx", "report.json", "report.md"] + (["map.png"] if draw_map else [])
    if draw_map:
        labels = [f"{t.name}: {t.length_m / 1000:.0f} km, {100 * t.covered_m2 / t.water_m2 if t.water_m2 else 100:.1f} %" for t in r.tiles]
        write_parts_map(outputs.stage(folder / "map.png"), r.split_world.world, list(r.parts), [t.route for t in r.tiles], labels,
                        f"{os.path.basename(r.split_world.area_input.source)}: {len(r.tiles)} tiles, route "
                        f"{r.joined.length_m / 1000:.0f} km, coverage >= {r.coverage_pct:.2f} %", joins=r.joined.joins)
    with open(outputs.stage(folder / "route.geojson"), "w", encoding="utf-8", newline="\n") as fh:
        fh.write(dumps(feature_collection(feats)))
    write_gpx(outputs.stage(folder / "route.gpx"), GpxPlan(
        waypoints=[], route=route_ll, route_name="USV SRCH", track=[], track_name="", planned_speed_kn=r.params.vehicle.speed_kn,
        guid_seed=hashlib.sha256(r.split_world.area_local.wkt.encode()).hexdigest()[:32], max_route_points=max_route_points,
        time=None, creator=f"usvplan {__version__}",
    ))
    with open(outputs.stage(folder / "report.json"), "w", encoding="utf-8", newline="\n") as fh:
        json.dump(report, fh, indent=2, allow_nan=False)
        fh.write("\n")
    with open(outputs.stage(folder / "report.md"), "w", encoding="utf-8", newline="\n") as fh:
        fh.write(_markdown(report))
    return names


def _markdown(report: dict[str, Any]) -> str:
    p, c = report["path"], report["coverage"]
    lines = [f"# Search plan in {len(report['tiles'])} tiles: {os.path.basename(report['area'])}", "",
             f"Route {p['length_m'] / 1000:.2f} km ({p['duration_s'] / 3600:.2f} h), of it {p['join_length_m'] / 1000:.2f} km of "
             f"transits between tiles; least clearance {p['clearance_min_m']} m (at the joins {p['join_clearance_m']} m); coverage "
             f"at least {c['percent']:.2f} % ({c['kind']}).", "", "| tile | route km | water km2 | coverage % | clearance m |", "|---|---|---|---|---|"]
    for t in report["tiles"]:
        lines.append(f"| {t['name']} | {t['length_m'] / 1000:.2f} | {t['water_m2'] / 1e6:.3f} | {t['coverage_pct']:.2f} | {t['clearance_m']} |")
    lines += ["", f"Sailed in the order {', '.join(report['order'])}; each tile's own files are in its folder.", ""]
    if report["warnings"]:
        lines += ["## Warnings", ""] + [f"- {w}" for w in report["warnings"]] + [""]
    return "\n".join(lines + ["Not for navigation.", ""])
