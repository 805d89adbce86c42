"""The mission pipeline: grid world in, planned and simulated search out. No I/O.

Stages, each a function returning a typed value (:mod:`usvplan.mission`):

1. **sweep** (:func:`usvplan.sweep.parallel_track`): lanes over the area,
   trimmed to the chart's navigable water, ordered boustrophedon from the
   commence search point;
2. **true world** (:func:`true_world`, :func:`vehicle_world`): the chart
   plus the unknown obstacles, the planner's follow grid (true free water
   for a point vehicle, true safe water for one keeping the safety
   distance), the range sensor;
3. **simulation** (:func:`usvplan.sim.simulate`): the vehicle sails the legs
   and the avoider takes it round what lies across them;
4. **route** (:func:`route_of`): the simulated path reduced to turn points,
   never crossing a cell the vehicle may not enter; the **track** is the
   path itself, thinned to a quarter cell;
5. **smoothing** (:func:`usvplan.smooth.smooth_spans`) of the bypasses;
6. **coverage** and **gap-filling** (:func:`fill_gaps`): what the route
   searched, then legs to what it missed;
7. **metrics** (:func:`measure_route`): length, bypasses, turns, duration
   at speed, measured clearance, excursions outside the area.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import GeometryCollection, LineString
from shapely.geometry.base import BaseGeometry

from usvplan.avoid import SMOOTHED, AvoidContext, Avoider, make_avoider
from usvplan.coverage import Coverage, CoverageMeter
from usvplan.errors import UnknownCoversAreaError
from usvplan.fill import gap_targets
from usvplan.geometry import XY, Mask, Points, as_points, bearing_deg
from usvplan.grid.dilate import edge_band
from usvplan.grid.follow import FollowGrid
from usvplan.grid.paths import PathFinder, simplify_clear
from usvplan.metrics import clearance, clearances, excursion, smoothness, turns
from usvplan.mission import (
    GapFill,
    Measured,
    Mission,
    MissionParams,
    PathMetrics,
    Route,
    SailedCheck,
)
from usvplan.sailed import (
    FollowParams,
    along_waypoints,
    sail_tight_stretches,
    tight_corners,
)
from usvplan.sensor import RangeSensor
from usvplan.sim import SimResult, SimWorld, make_sim_world, sail_on, simulate
from usvplan.smooth import SmoothStats, smooth_spans
from usvplan.sweep import AsSailed, Lane, Leg, SweepPlan, lay
from usvplan.timing import StageTimes
from usvplan.world import GridWorld, ObstacleSet

__all__ = ["Mission", "MissionParams", "plan_mission", "sail_line", "true_world"]

Progress = Callable[[str, int, int], None]


@dataclass(frozen=True, eq=False)
class TrueWorld:
    """Obstacles as they really are: the chart's and the unknown ones.

    Attributes
    ----------
    obstacle
        True obstacle cells.
    safe
        Cells beyond the safety distance of every true obstacle and the grid edge.
    near
        Cells within sensor range of an obstacle or the grid edge.
    unknown
        The unknown obstacles as an obstacle set.
    """

    obstacle: Mask
    safe: Mask
    near: Mask
    unknown: ObstacleSet


def true_world(world: GridWorld, unknown: BaseGeometry | None, sensor_range_m: float) -> TrueWorld:
    """The chart plus the unknown obstacles, on the grid."""
    spec = world.spec
    parts = [] if unknown is None else [g for g in shapely.get_parts(unknown) if not g.is_empty]
    polys = [g for g in parts if g.geom_type in ("Polygon", "MultiPolygon")]
    lines = [g for g in parts if g.geom_type not in ("Polygon", "MultiPolygon")]
    unknown_set = ObstacleSet(
        polygons=np.asarray(polys, dtype=object), walls=np.asarray(lines, dtype=object), mask=None
    )
    # Unknown obstacles are burnt in every cell they touch: the vehicle is a
    # point in a cell, and part of that cell may be rock.
    unknown_cells = unknown_set.within(spec, 0.0) | spec.rasterize(GeometryCollection(polys), all_touched=True)
    obstacle = ~world.free | unknown_cells
    safe = world.safe.copy()
    near = world.obstacles.within(spec, sensor_range_m) | edge_band(spec, sensor_range_m)
    if parts:
        safe &= ~unknown_set.within(spec, world.safety_m, whole_cells=world.clearance == "cells") & ~unknown_cells
        near |= unknown_set.within(spec, sensor_range_m)
        if (world.safe & world.area_mask).any() and not (safe & world.area_mask).any():
            raise UnknownCoversAreaError("cover all the search area's water: none is left to sail at the safety distance")
    return TrueWorld(obstacle=obstacle, safe=safe, near=near, unknown=unknown_set)


def vehicle_world(world: GridWorld, truth: TrueWorld, params: MissionParams) -> tuple[Avoider, SimWorld]:
    """The avoider, and the world it sails: its follow grid, its sensor, the water it reaches."""
    sensor = RangeSensor(world.spec, truth.obstacle, params.sensor, near=truth.near)
    ctx = AvoidContext(
        sensor=sensor,
        spacing_m=params.sweep.spacing_m,
        safety_m=world.safety_m,
        turn_radius_m=params.vehicle.turn_radius_m,
        patience=params.sweep.bridge_factor,
        seed=params.seed,
    )
    avoider = make_avoider(params.planner, ctx)
    follow_mask = ~truth.obstacle if avoider.clearance == "contact" else truth.safe
    grid = FollowGrid(world.spec, follow_mask, edge_band_m=world.safety_m)
    return avoider, make_sim_world(grid, sensor, world.area_mask)


def sail_line(world: GridWorld, start: XY, end: XY, params: MissionParams, unknown: BaseGeometry | None = None) -> Mission:
    """Sail one M-line from ``start`` to ``end`` through the mission's stages (the paper's section 4.1 set-up).

    The sweep is a single lane; everything else (true world, sensor,
    avoider, route, smoothing, metrics) is as in :func:`plan_mission`.
    """
    lane = Lane(number=1, line=1, offset_m=0.0, start=start, end=end, clipped_start=start, clipped_end=end)
    bearing = bearing_deg(start, end)
    plan = SweepPlan(
        lanes=(lane,),
        legs=(Leg(kind="lane", start=start, end=end, lane=1),),
        bearing_deg=bearing,
        grid_bearing_deg=bearing,
        spacing_m=params.sweep.spacing_m,
        csp=start,
    )
    return plan_mission(world, world.area, params, unknown, plan=plan)


def plan_mission(
    world: GridWorld,
    area: BaseGeometry,
    params: MissionParams,
    unknown: BaseGeometry | None = None,
    plan: SweepPlan | None = None,
    progress: Progress | None = None,
) -> Mission:
    """Plan the sweep, sail it in simulation and measure the route.

    Parameters
    ----------
    world
        The chart's grid world (safety expansion included).
    area
        The search area, metres (local CRS).
    params
        Mission parameters.
    unknown
        Obstacles on no chart, that only the sensor sees, metres.
    plan
        A pattern already laid, instead of the parallel track search.
    progress
        Called as ``progress(stage, done, total)`` while the simulation runs.
    """
    times = StageTimes()
    with times.stage("sweep"):
        # The layout plans its own lanes' band, S/2: a wider spacing than the sweep width is the user's choice.
        plan = plan if plan is not None else lay(area, world, params.layout_sweep, params.sweep.spacing_m / 2.0, _as_sailed(params, world))
    with times.stage("true_world"):
        avoider, sw = vehicle_world(world, true_world(world, unknown, params.sensor.range_m), params)
    with times.stage("simulate"):
        sim = simulate(plan, sw, avoider, None if progress is None else (lambda d, n: progress("simulating", d, n)))
    with times.stage("route"):
        raw = route_of(sim, sw.grid)
    smoother = _Smoother(sw.grid, params.aimed_turn_radius_m, params.smooth and params.planner in SMOOTHED, plan.layout == "cells")
    with times.stage("smooth"):
        final = smoother.smooth(raw)
    with times.stage("coverage"):
        meter = CoverageMeter(
            world, params.sweep.spacing_m, params.sensor.range_m, params.footprint, params.min_missed_m2,
            vehicle_water=sw.reachable, sweep_width_m=params.sweep_width_m,
        )
        cov = meter.add(final.points)
    fill = GapFill()
    with times.stage("fill"):
        planned = plan.layout == "cells"
        filled = None
        if params.fill and cov.missed_count and not _as_planned(plan, sim):
            filled = fill_gaps(world, sw, avoider, meter, cov, sim, smoother, planned)
    if filled is not None:
        sim, raw, final = filled.sim, raw.extend(filled.raw), final.extend(filled.final)
        with times.stage("coverage"):
            # Measuring the gap-filling legs is coverage time, not filling time.
            fill, cov = GapFill(before=cov, points=filled.points), meter.add(filled.final.points)
    with times.stage("metrics"):
        unknown_geom = unknown if unknown is not None else GeometryCollection()
        smoothed = smoother.stats is not None
        gpx_route = waypoints(final.points, sw.grid) if smoothed else final.points
        raw_m = Measured(raw, measure_route(raw, sim, world, area, unknown_geom, params))
        final_m = Measured(final, measure_route(final, sim, world, area, unknown_geom, params)) if smoothed else raw_m
        sailed = sail_check(final.points, gpx_route, world, unknown_geom, params.aimed_turn_radius_m) if smoothed else None
    return Mission(
        world=world,
        params=params,
        plan=plan,
        sim=sim,
        raw=raw_m,
        final=final_m,
        smoothing=smoother.stats,
        gpx_route=gpx_route,
        track=thin(as_points(sim.path), world.spec.resolution / 4.0),
        coverage=cov,
        fill=fill,
        unknown=unknown_geom,
        timings_s=times.seconds,
        sailed=sailed,
    )


def waypoints(smoothed: Points, grid: FollowGrid) -> Points:
    """The waypoints a vehicle is given for a smoothed route: its arcs' points thinned within a quarter cell, on free cells."""
    return simplify_clear(smoothed, grid.spec.resolution / 4.0, grid)


def sail_check(smoothed: Points, waypoints: Points, world: GridWorld, unknown: BaseGeometry, radius_m: float) -> SailedCheck:
    """The tight stretches of the ``smoothed`` route, sailed on its ``waypoints`` by a vehicle of ``radius_m`` (:mod:`usvplan.sailed`), and their clearance."""
    follow = FollowParams(radius_m=radius_m)
    sailed = sail_tight_stretches(waypoints, follow, along_waypoints(smoothed, waypoints, tight_corners(smoothed, radius_m)))
    return SailedCheck(follow=follow, sailed=sailed, clearances=tuple(clearances(list(sailed.tracks), world.obstacles, unknown, world.spec)))


def _as_sailed(params: MissionParams, world: GridWorld) -> AsSailed | None:
    """The chart-aware layout's route as it will be sailed: every corner smoothed as :class:`_Smoother` does,
    and its tight stretches sailed as the report sails them (:func:`sail_check`; ``None``: not smoothed)."""
    if not (params.smooth and params.planner in SMOOTHED):
        return None
    radius = params.aimed_turn_radius_m

    def sailed(points: Points, grid: FollowGrid) -> tuple[Points, tuple[XY, ...], tuple[XY, ...]]:
        smoothed, _, stats = smooth_spans(points, [], grid, radius, every_corner=True)
        check = sail_check(smoothed, waypoints(smoothed, grid), world, GeometryCollection(), radius)
        strays = tuple(c.at for c in check.clearances if c.at is not None and c.min_m < world.safety_m)
        return smoothed, stats.turned_back_at, strays

    return sailed


class _Smoother:
    """Smooths the routes of one mission, adding up what it did."""

    def __init__(self, grid: FollowGrid, radius_m: float, enabled: bool, every_corner: bool = False) -> None:
        self.grid = grid
        self.radius_m = radius_m
        self.enabled = enabled
        self.every_corner = every_corner
        self.stats: SmoothStats | None = None

    def smooth(self, route: Route) -> Route:
        """``route`` with its bypasses smoothed (unchanged when smoothing is off)."""
        if not self.enabled:
            return route
        points, spans, more = smooth_spans(route.points, list(route.spans), self.grid, self.radius_m, self.every_corner)
        self.stats = more if self.stats is None else self.stats.merged(more)
        return Route(points, tuple(spans))


@dataclass(frozen=True, eq=False)
class Filled:
    """The gap-filling legs: the whole simulation, the legs' own routes, the points sailed to."""

    sim: SimResult
    raw: Route
    final: Route
    points: list[XY]


def fill_gaps(
    world: GridWorld,
    sw: SimWorld,
    avoider: Avoider,
    meter: CoverageMeter,
    cov: Coverage,
    sim: SimResult,
    smoother: _Smoother,
    planned: bool = False,
) -> Filled | None:
    """Sail on from the end of ``sim`` to points in the patches ``cov`` missed; ``None`` when there are none to sail to.

    With ``planned`` (the chart-aware layout) each point is reached by the
    shortest way through the water the vehicle can sail, so the avoider
    only meets what the chart does not show; else by a straight transit,
    the avoider going round whatever lies across it.
    """
    end = sim.path[-1]
    points = gap_targets(world, sw.reachable, cov.patches, meter.radius_m, meter.min_missed_m2, end)
    if not points:
        return None
    before = len(sim.path), len(sim.bypass_spans)
    waypoints = _planned_ways(sw, end, points) if planned else points
    sim = sail_on(sim, sw, avoider, waypoints)
    raw = route_of(sim.since(*before), sw.grid)
    return Filled(sim=sim, raw=raw, final=smoother.smooth(raw), points=points)


def _as_planned(plan: SweepPlan, sim: SimResult) -> bool:
    """Whether the vehicle sailed the chart-aware plan as laid (it already visits the gaps it leaves).

    Gap-filling after the simulation is then only for what the plan could
    not know: obstacles met that sent the vehicle elsewhere, legs it could
    not sail.
    """
    return plan.layout == "cells" and not sim.bypasses and all(r.status == "sailed" for r in sim.legs)


def _planned_ways(sw: SimWorld, start: XY, points: list[XY]) -> list[XY]:
    """The waypoints of the shortest ways from ``start`` through ``points`` in turn, over the vehicle's free cells."""
    finder = PathFinder(sw.grid)
    out: list[XY] = []
    pos = start
    for p in points:
        way = finder.path(pos, p)
        out += [(float(x), float(y)) for x, y in way[1:]] if way is not None else [p]
        pos = p
    return out


def measure_route(
    route: Route, sim: SimResult, world: GridWorld, area: BaseGeometry, unknown: BaseGeometry, params: MissionParams
) -> PathMetrics:
    """The figures of a route as sailed."""
    pts = route.points
    return PathMetrics(
        length_m=route.length_m,
        bypass_length_m=route.bypass_length_m,
        hit_points=len(sim.bypasses),
        turns=turns(pts),
        duration_s=route.length_m / params.vehicle.speed_m_s,
        clearance=clearance(pts, world.obstacles, unknown, world.spec),
        outside=excursion(pts, area, world.spec.resolution),
        smoothness=smoothness(route.span_polylines(), [e.bypass_bearing_deg for e in sim.bypasses]),
    )


def route_of(sim: SimResult, grid: FollowGrid) -> Route:
    """Turn points of the simulated path, and where each bypass is in them.

    Straight stretches between bypasses are already single segments; each
    bypass is simplified on its own (tolerance half a cell, no chord over a
    cell the vehicle may not enter), so the hit and leave points stay route
    points.
    """
    path = np.asarray(sim.path, dtype=np.float64)
    res = grid.spec.resolution
    pieces: list[Points] = []
    spans: list[tuple[int, int]] = []
    count = 0
    cursor = 0

    def add(piece: Points) -> None:
        nonlocal count
        if len(piece) and pieces and np.allclose(pieces[-1][-1], piece[0]):
            piece = piece[1:]
        if len(piece):
            pieces.append(piece)
            count += len(piece)

    for (first, last), ev in zip(sim.bypass_spans, sim.bypasses):
        if first > cursor:
            add(path[cursor:first])
        b = as_points(path[first : last + 1])
        # Cell steps are simplified at half a cell; turn points (the forward
        # path of the improved planner) only merged where nearly straight.
        b = simplify_clear(b, res / (8.0 if ev.bypass.turn_points else 2.0), grid)
        start = count - 1 if pieces and np.allclose(pieces[-1][-1], b[0]) else count
        add(b)
        spans.append((start, count - 1))
        cursor = last + 1
    if cursor < len(path):
        add(path[cursor:])
    return Route(np.concatenate(pieces) if pieces else path, tuple(spans))


def thin(points: Points, tolerance: float) -> Points:
    """The path within ``tolerance`` metres, fewer points (GEOS Douglas-Peucker)."""
    if len(points) < 3:
        return points
    return np.asarray(LineString(points).simplify(tolerance, preserve_topology=False).coords)
