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
from dataclasses import dataclass, field

import numpy as np
import shapely
from shapely.geometry import GeometryCollection, LineString
from shapely.geometry.base import BaseGeometry

from usvplan.avoid import AvoidContext, make_avoider
from usvplan.avoid.base import FollowGrid
from usvplan.metrics import (
    Clearance,
    Excursion,
    Points,
    as_points,
    clearance,
    excursion,
    length,
    simplify_clear,
    turns,
)
from usvplan.params import require_positive
from usvplan.sensor import RangeSensor, SensorParams
from usvplan.sim import SimResult, Vehicle, make_sim_world, simulate
from usvplan.sweep import SweepParams, SweepPlan, parallel_track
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
    seed
        Seed for planners that draw random numbers (recorded in the report
        even when unused, so a run can be repeated exactly).
    """

    sweep: SweepParams
    sensor: SensorParams = field(default_factory=SensorParams)
    vehicle: Vehicle = field(default_factory=Vehicle)
    planner: str = "bug2"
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
    """

    length_m: float
    bypass_length_m: float
    hit_points: int
    turns: int
    duration_s: float
    clearance: Clearance
    outside: Excursion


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
        Turn points to sail, ``(n, 2)`` metres.
    track
        The simulated positions, thinned, ``(m, 2)`` metres.
    bypass_routes
        The route's points of each bypass, for reporting.
    metrics
        Figures of the route.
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
    bypass_routes: list[Points]
    metrics: PathMetrics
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


def plan_mission(world: GridWorld, area: BaseGeometry, params: MissionParams, unknown: BaseGeometry | None = None) -> Mission:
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
    """
    require_positive(params.sweep.spacing_m, "--spacing")
    timings: dict[str, float] = {}
    t = time.perf_counter()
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
    sim = simulate(plan, sw, avoider)
    timings["simulate"] = time.perf_counter() - t

    t = time.perf_counter()
    route, bypass_routes = _route(sim, grid)
    track = _thin(as_points(sim.path), world.spec.resolution / 4.0)
    timings["route"] = time.perf_counter() - t

    t = time.perf_counter()
    unknown_geom = unknown if unknown is not None else GeometryCollection()
    metrics = PathMetrics(
        length_m=length(route),
        bypass_length_m=float(sum(length(b) for b in bypass_routes)),
        hit_points=len(sim.bypasses),
        turns=turns(route),
        duration_s=length(route) / params.vehicle.speed_m_s,
        clearance=clearance(route, world.obstacles, unknown_geom, world.spec),
        outside=excursion(route, area, world.spec.resolution),
    )
    timings["metrics"] = time.perf_counter() - t
    return Mission(
        world=world,
        params=params,
        plan=plan,
        sim=sim,
        route=route,
        track=track,
        bypass_routes=bypass_routes,
        metrics=metrics,
        unknown=unknown_geom,
        timings_s=timings,
    )


def _route(sim: SimResult, grid: FollowGrid) -> tuple[Points, list[Points]]:
    """Turn points of the simulated path, bypass by bypass.

    Straight stretches between bypasses are already single segments; each
    bypass is simplified on its own (tolerance half a cell, no chord over a
    cell the vehicle may not enter), so the hit and leave points stay route
    points.
    """
    path = np.asarray(sim.path, dtype=np.float64)
    spec = grid.spec
    pieces: list[Points] = []
    bypasses: list[Points] = []
    cursor = 0
    for first, last in sim.bypass_spans:
        if first > cursor:
            pieces.append(path[cursor:first])
        b = simplify_clear(as_points(path[first : last + 1]), spec.resolution / 2.0, grid)
        bypasses.append(b)
        pieces.append(b)
        cursor = last + 1
    if cursor < len(path):
        pieces.append(path[cursor:])
    route = as_points(np.concatenate(pieces)) if pieces else path
    return _merge_collinear(route), bypasses


def _merge_collinear(points: Points) -> Points:
    """Drop route points where the course does not change (within 1e-6 rad)."""
    if len(points) < 3:
        return points
    d = np.diff(points, axis=0)
    ang = np.arctan2(d[:, 1], d[:, 0])
    change = np.abs((np.diff(ang) + math.pi) % (2 * math.pi) - math.pi)
    keep = np.concatenate([[True], change > 1e-6, [True]])
    return points[keep]


def _thin(points: Points, tolerance: float) -> Points:
    """The path within ``tolerance`` metres, fewer points (GEOS Douglas-Peucker)."""
    if len(points) < 3:
        return points
    return np.asarray(LineString(points).simplify(tolerance, preserve_topology=False).coords)
