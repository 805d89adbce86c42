"""The mission pipeline: grid world in, planned and simulated search out. No I/O.

Stages, each with typed values between them:

1. **sweep** (:func:`usvplan.sweep.parallel_track`): lanes over the area,
   trimmed to the chart's navigable water, ordered boustrophedon from the
   commence search point;
2. **true world**: the chart plus the unknown obstacles, the planner's
   follow grid (true free water for a point vehicle, true safe water for one
   keeping the safety distance), the range sensor;
3. **simulation** (:func:`usvplan.sim.simulate`): the vehicle sails the legs
   and the avoider takes it round what lies across them;
4. **route**: the simulated path reduced to turn points, never crossing a
   cell the vehicle may not enter; the **track** is the path itself, thinned
   to a quarter cell;
5. **metrics**: length, bypasses, turns, duration at speed, measured
   clearance, excursions outside the area.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import shapely
from shapely.geometry import GeometryCollection, LineString
from shapely.geometry.base import BaseGeometry

from usvplan.avoid import SMOOTHED, AvoidContext, make_avoider
from usvplan.avoid.base import FollowGrid
from usvplan.metrics import (
    Clearance,
    Excursion,
    Points,
    as_points,
    clearance,
    excursion,
    length,
    Smoothness,
    simplify_clear,
    smoothness,
    span_polylines,
    turns,
)
from usvplan.params import require_positive
from usvplan.sensor import RangeSensor, SensorParams
from usvplan.coverage import Coverage, CoverageMeter, Footprint
from usvplan.fill import gap_targets
from usvplan.sim import SimResult, Vehicle, make_sim_world, sail_on, simulate
from usvplan.smooth import SmoothStats, smooth_spans
from usvplan.sweep import Lane, Leg, SweepParams, SweepPlan, parallel_track
from usvplan.world import GridWorld, ObstacleSet, edge_band


@dataclass(frozen=True)
class MissionParams:
    """Everything a mission needs besides the world.

    Attributes
    ----------
    sweep
        Spacing, direction, launch position.
    sensor
        The range sensor.
    vehicle
        Speed and turn rate.
    planner
        Avoider name (``--planner``).
    smooth
        Smooth the improved planner's bypasses with Bezier curves.
    fill
        Sail gap-filling legs to missed patches of reachable water.
    footprint
        Coverage footprint: ``swath`` (D/2 either side of the route) or
        ``disk`` (the sensor's range).
    min_missed_m2
        Missed patches smaller than this are neither filled nor drawn;
        ``None`` for a quarter of a footprint-wide square.
    turn_radius_m
        Turning radius the smoothing aims for and the report checks,
        metres; ``None`` for the vehicle's (speed over turn rate).
    seed
        Seed for planners that draw random numbers (recorded in the report
        even when unused, so a run can be repeated exactly).
    """

    sweep: SweepParams
    sensor: SensorParams = field(default_factory=SensorParams)
    vehicle: Vehicle = field(default_factory=Vehicle)
    planner: str = "improved"
    smooth: bool = True
    fill: bool = True
    footprint: Footprint = "swath"
    min_missed_m2: float | None = None
    turn_radius_m: float | None = None
    seed: int = 0


@dataclass(frozen=True)
class PathMetrics:
    """Figures of the route to sail.

    Attributes
    ----------
    length_m
        Route length, metres.
    bypass_length_m
        Length sailed going round obstacles, metres.
    hit_points
        Obstacles met (bypasses).
    turns
        Route points with a course change over 30 degrees.
    duration_s
        Time to sail the route at the vehicle's speed, seconds.
    clearance
        Closest approach to a true obstacle.
    outside
        Excursions outside the search area.
    smoothness
        The paper's smoothness figures over the bypasses.
    """

    length_m: float
    bypass_length_m: float
    hit_points: int
    turns: int
    duration_s: float
    clearance: Clearance
    outside: Excursion
    smoothness: Smoothness


@dataclass(frozen=True, eq=False)
class Mission:
    """A planned and simulated search.

    Attributes
    ----------
    world
        The chart's grid world.
    params
        The mission parameters.
    plan
        The lanes and legs.
    sim
        The simulated sailing.
    route
        The route to sail, ``(n, 2)`` metres: smoothed when smoothing applies.
    track
        The simulated positions, thinned, ``(m, 2)`` metres.
    spans
        ``(first, last)`` indices of each bypass in ``route``.
    metrics
        Figures of the route.
    raw_route, raw_spans, raw_metrics
        The same before smoothing (identical when there was none).
    smoothing
        What smoothing did, or ``None``.
    gpx_route
        The route reduced to turn points for a chartplotter: within a
        quarter cell of ``route``, never over a cell the vehicle may not
        enter.
    coverage
        Coverage of the final route.
    coverage_before_fill
        Coverage before gap-filling (``None`` when there was none).
    fill_points
        Gap-filling points sailed to.
    unknown
        Unknown obstacles, metres (empty when none).
    timings_s
        Seconds spent in each stage.
    """

    world: GridWorld
    params: MissionParams
    plan: SweepPlan
    sim: SimResult
    route: Points
    track: Points
    spans: list[tuple[int, int]]
    metrics: PathMetrics
    raw_route: Points
    raw_spans: list[tuple[int, int]]
    raw_metrics: PathMetrics
    smoothing: SmoothStats | None
    gpx_route: Points
    coverage: Coverage
    coverage_before_fill: Coverage | None
    fill_points: list[tuple[float, float]]
    turn_radius_m: float
    unknown: BaseGeometry
    timings_s: dict[str, float]


def true_world(world: GridWorld, unknown: BaseGeometry | None, sensor_range_m: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, ObstacleSet]:
    """Obstacles as they really are: the chart's and the unknown ones.

    Returns
    -------
    obstacle, safe, near, unknown_set
        True obstacle cells; cells beyond the safety distance of every true
        obstacle and the grid edge; cells within sensor range of an obstacle
        or the grid edge; the unknown obstacles as an obstacle set.
    """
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
        safe &= ~unknown_set.within(spec, world.safety_m) & ~unknown_cells
        near |= unknown_set.within(spec, sensor_range_m)
    return obstacle, safe, near, unknown_set


def sail_line(
    world: GridWorld, start: tuple[float, float], end: tuple[float, float], params: MissionParams, unknown: BaseGeometry | None = None
) -> Mission:
    """Sail one M-line from ``start`` to ``end`` through the mission's stages (the paper's section 4.1 set-up).

    The sweep is a single lane; everything else (true world, sensor,
    avoider, route, smoothing, metrics) is as in :func:`plan_mission`.
    """
    lane = Lane(number=1, line=1, offset_m=0.0, start=start, end=end, clipped_start=start, clipped_end=end)
    bearing = math.degrees(math.atan2(end[0] - start[0], end[1] - start[1])) % 360.0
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
    progress: Callable[[str, int, int], None] | None = None,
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
    require_positive(params.sweep.spacing_m, "--spacing")
    timings: dict[str, float] = {}
    t = time.perf_counter()
    if plan is None:
        plan = parallel_track(area, world, params.sweep)
    timings["sweep"] = time.perf_counter() - t

    t = time.perf_counter()
    obstacle, safe, near, unknown_set = true_world(world, unknown, params.sensor.range_m)
    sensor = RangeSensor(world.spec, obstacle, params.sensor, near=near)
    ctx = AvoidContext(
        sensor=sensor,
        spacing_m=params.sweep.spacing_m,
        safety_m=world.safety_m,
        turn_radius_m=params.vehicle.turn_radius_m,
        patience=params.sweep.bridge_factor,
    )
    avoider = make_avoider(params.planner, ctx)
    follow_mask = ~obstacle if avoider.clearance == "contact" else safe
    grid = FollowGrid(world.spec, follow_mask, edge_band_m=world.safety_m)
    sw = make_sim_world(grid, sensor, world.area_mask)
    timings["true_world"] = time.perf_counter() - t

    t = time.perf_counter()
    sim = simulate(plan, sw, avoider, None if progress is None else (lambda d, n: progress("simulating", d, n)))
    timings["simulate"] = time.perf_counter() - t

    t = time.perf_counter()
    raw_route, raw_spans = _route(sim, grid)
    track = _thin(as_points(sim.path), world.spec.resolution / 4.0)
    timings["route"] = time.perf_counter() - t

    radius_turn = params.turn_radius_m if params.turn_radius_m is not None else params.vehicle.turn_radius_m
    t = time.perf_counter()
    route, spans, stats = raw_route, raw_spans, None
    if params.smooth and params.planner in SMOOTHED:
        route, spans, stats = smooth_spans(raw_route, raw_spans, grid, radius_turn)
    timings["smooth"] = time.perf_counter() - t

    t = time.perf_counter()
    meter = CoverageMeter(world, params.sweep.spacing_m, params.sensor.range_m, params.footprint, params.min_missed_m2)
    cov = meter.add(route)
    timings["coverage"] = time.perf_counter() - t

    t = time.perf_counter()
    cov_before: Coverage | None = None
    remeasure = 0.0
    fill_points: list[tuple[float, float]] = []
    if params.fill and cov.missed_count:
        end = (float(route[-1, 0]), float(route[-1, 1]))
        fill_points = gap_targets(world, sw.reachable, cov.patches, meter.radius_m, meter.min_missed_m2, end)
        if fill_points:
            cov_before = cov
            n_old, spans_old = len(sim.path), len(sim.bypass_spans)
            sim = sail_on(sim, sw, avoider, fill_points)
            extra = SimResult(
                path=sim.path[n_old - 1 :],
                bypass_spans=[(a - n_old + 1, b - n_old + 1) for a, b in sim.bypass_spans[spans_old:]],
                bypasses=sim.bypasses[spans_old:],
                legs=[],
                start=sim.path[n_old - 1],
            )
            extra_raw, extra_spans = _route(extra, grid)
            extra_route, extra_sm_spans = extra_raw, extra_spans
            if stats is not None:
                extra_route, extra_sm_spans, more = smooth_spans(extra_raw, extra_spans, grid, radius_turn)
                stats = SmoothStats(
                    corners=stats.corners + more.corners,
                    relaxed=stats.relaxed + more.relaxed,
                    sharp=stats.sharp + more.sharp,
                    min_radius_m=min(stats.min_radius_m, more.min_radius_m),
                )
            raw_spans = raw_spans + [(a + len(raw_route) - 1, b + len(raw_route) - 1) for a, b in extra_spans]
            raw_route = np.vstack([raw_route, extra_raw[1:]])
            spans = spans + [(a + len(route) - 1, b + len(route) - 1) for a, b in extra_sm_spans]
            route = np.vstack([route, extra_route[1:]])
            track = _thin(as_points(sim.path), world.spec.resolution / 4.0)
            t_cov = time.perf_counter()
            cov = meter.add(extra_route)
            remeasure = time.perf_counter() - t_cov
    # Measuring again after filling is coverage time, not filling time.
    timings["coverage"] += remeasure
    timings["fill"] = time.perf_counter() - t - remeasure

    t = time.perf_counter()
    gpx_route = simplify_clear(route, world.spec.resolution / 4.0, grid) if stats is not None else route
    unknown_geom = unknown if unknown is not None else GeometryCollection()
    raw_metrics = _metrics(raw_route, raw_spans, sim, world, area, unknown_geom, params)
    metrics = raw_metrics if stats is None else _metrics(route, spans, sim, world, area, unknown_geom, params)
    timings["metrics"] = time.perf_counter() - t
    return Mission(
        world=world,
        params=params,
        plan=plan,
        sim=sim,
        route=route,
        track=track,
        spans=spans,
        metrics=metrics,
        raw_route=raw_route,
        raw_spans=raw_spans,
        raw_metrics=raw_metrics,
        smoothing=stats,
        gpx_route=gpx_route,
        coverage=cov,
        coverage_before_fill=cov_before,
        fill_points=fill_points,
        turn_radius_m=radius_turn,
        unknown=unknown_geom,
        timings_s=timings,
    )


def _metrics(
    route: Points,
    spans: list[tuple[int, int]],
    sim: SimResult,
    world: GridWorld,
    area: BaseGeometry,
    unknown: BaseGeometry,
    params: MissionParams,
) -> PathMetrics:
    return PathMetrics(
        length_m=length(route),
        bypass_length_m=float(sum(length(route[a : b + 1]) for a, b in spans)),
        hit_points=len(sim.bypasses),
        turns=turns(route),
        duration_s=length(route) / params.vehicle.speed_m_s,
        clearance=clearance(route, world.obstacles, unknown, world.spec),
        outside=excursion(route, area, world.spec.resolution),
        smoothness=smoothness(span_polylines(route, spans), [e.bypass_bearing_deg for e in sim.bypasses]),
    )


def _route(sim: SimResult, grid: FollowGrid) -> tuple[Points, list[tuple[int, int]]]:
    """Turn points of the simulated path, and where each bypass is in them.

    Straight stretches between bypasses are already single segments; each
    bypass is simplified on its own (tolerance half a cell, no chord over a
    cell the vehicle may not enter), so the hit and leave points stay route
    points.
    """
    path = np.asarray(sim.path, dtype=np.float64)
    spec = grid.spec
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
        b = simplify_clear(b, spec.resolution / (8.0 if ev.bypass.turn_points else 2.0), grid)
        start = count - 1 if pieces and np.allclose(pieces[-1][-1], b[0]) else count
        add(b)
        spans.append((start, count - 1))
        cursor = last + 1
    if cursor < len(path):
        add(path[cursor:])
    route = np.concatenate(pieces) if pieces else path
    return route, spans


def _thin(points: Points, tolerance: float) -> Points:
    """The path within ``tolerance`` metres, fewer points (GEOS Douglas-Peucker)."""
    if len(points) < 3:
        return points
    return np.asarray(LineString(points).simplify(tolerance, preserve_topology=False).coords)
