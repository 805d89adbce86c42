"""The simulated search with the classic Bug2: obstacles gone round, cut-off water, budgets, the sensor."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
import shapely
from scipy import ndimage
from shapely.geometry import LineString, MultiPolygon, Point, Polygon, box
from shapely.geometry.base import BaseGeometry

from usvplan.avoid import PLANNERS
from usvplan.avoid.base import Bypass
from usvplan.avoid.bug2 import Bug2
from usvplan.crs import grid_bearing_of_true_north
from usvplan.grid.follow import FollowGrid, Hit, MLine
from usvplan.grid.line import segment_clear
from usvplan.grid.spec import grid_spec_for
from usvplan.io.inputs import LoadedWorld
from usvplan.params import GridParams
from usvplan.pipeline import Mission, MissionParams, plan_mission
from usvplan.sensor import (
    RangeSensor,
    SensorParams,
    heading_to_au,
    hull_to_global,
    sensor_to_hull,
)
from usvplan.sweep import SweepParams
from usvplan.world import GridWorld

from .conftest import LOCAL_CRS

XY = tuple[float, float]

#: A 1000 m by 600 m area at 5 m: lanes east-west at y = 525, 375, 225 and 75 m with S = 150 m.
AREA = box(0.0, 0.0, 1000.0, 600.0)
SPACING = 150.0
RANGE = 100.0




def small_world(tiny_world: Callable[..., GridWorld], obstacles: list[BaseGeometry] | None = None) -> GridWorld:
    return tiny_world(AREA, obstacles=obstacles or [], resolution=5.0, margin=60.0, safety=5.0)


def mission(world: GridWorld, unknown: BaseGeometry | None = None, planner: str = "bug2", area: BaseGeometry = AREA,
            spacing: float = SPACING, sensor_range: float = RANGE, **sweep: Any) -> Mission:
    # These tests are of the simulation and the avoiders meeting what lies across
    # whole-area lanes (the paper's set-up); the chart-aware layout has its own.
    sweep.setdefault("layout", "lanes")
    params = MissionParams(
        sweep=SweepParams(spacing_m=spacing, **sweep), sensor=SensorParams(range_m=sensor_range), planner=planner
    )
    return plan_mission(world, area, params, unknown=unknown)


def cells_of(world: GridWorld, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    r, c = world.spec.rowcol(pts[:, 0], pts[:, 1])
    assert world.spec.contains_rc(r, c).all()
    return r, c


def assert_never_in_an_obstacle(m: Mission, obstacle: np.ndarray) -> None:
    """Every track and route point in a free cell; every route segment over free cells only."""
    w = m.world
    assert len(m.track) >= 2 and len(m.route) >= 2
    for name, pts in (("track", m.track), ("route", m.route), ("path", np.asarray(m.sim.path))):
        r, c = cells_of(w, pts)
        bad = np.flatnonzero(obstacle[r, c])
        assert not bad.size, f"{name} point {pts[bad[0]]} is in an obstacle cell"
    free = ~obstacle
    for i in range(len(m.route) - 1):
        p, q = (float(m.route[i, 0]), float(m.route[i, 1])), (float(m.route[i + 1, 0]), float(m.route[i + 1, 1]))
        assert segment_clear(w.spec, free, p, q), f"route segment {i} {p} -> {q} crosses an obstacle cell"


def lane_by_number(m: Mission, number: int) -> Any:
    return next(lane for lane in m.plan.lanes if lane.number == number)


def off_line(a: XY, b: XY, p: XY) -> float:
    """Distance of ``p`` from the infinite line through ``a`` and ``b``."""
    return abs(MLine(a, b).side(p))


# ---------------------------------------------------------------- charted island


def test_charted_island_across_a_lane_is_gone_round(tiny_world) -> None:  # type: ignore[no-untyped-def]
    island = Point(500.0, 375.0).buffer(40.0)
    world = small_world(tiny_world, [island])
    m = mission(world)
    assert m.plan.bridged == 1  # kept in its lane by the sweep
    lane_events = [e for e in m.sim.bypasses if e.lane is not None]
    assert lane_events, "the island across lane 2 was not met"
    for ev in lane_events:
        bp = ev.bypass
        assert bp.outcome == "left" and bp.leave is not None
        lane = lane_by_number(m, ev.lane)
        a, b = lane.start, lane.end
        # Hit and leave points are on the lane's line, between its ends, the leave nearer the goal.
        for p in (ev.hit, bp.leave):
            assert off_line(a, b, p) < 1e-4  # points are nudged micrometres into their cell
            assert 0.0 <= MLine(a, b).t(p) <= 1.0
        assert math.dist(bp.leave, b) < math.dist(ev.hit, b)
        # The hit is at the island's edge (within a cell and a half), the leave on its far side.
        assert island.exterior.distance(Point(ev.hit)) <= 7.5
        assert island.exterior.distance(Point(bp.leave)) <= 7.5
        assert math.dist(ev.hit, bp.leave) > 70.0
        # Bug2 turns to port: the obstacle on its right, the way round on the left of the lane.
        assert bp.side == "port"
        # (The first and last cells' centres may be half a cell to the other side.)
        assert min(MLine(a, b).side(p) for p in bp.path) >= -world.spec.resolution / 2.0 - 1e-3  # lanes on a grid line move 0.1 mm/m off it
        assert max(MLine(a, b).side(p) for p in bp.path) > 30.0
    assert_never_in_an_obstacle(m, ~world.free)
    assert LineString(m.route).intersection(island).length == pytest.approx(0.0, abs=1e-6)
    # Every leg was sailed in full.
    assert {r.status for r in m.sim.legs} == {"sailed"}
    assert m.metrics.hit_points == len(m.sim.bypasses)
    assert m.metrics.clearance.min_m > 0


def test_the_dalian_bay_mission_never_enters_an_obstacle_cell(dalian: LoadedWorld) -> None:
    lw = dalian
    c = lw.area_input.lonlat().centroid
    m = mission(
        lw.world, area=lw.area_local, spacing=283.0, sensor_range=200.0,
        grid_north_deg=grid_bearing_of_true_north(lw.crs, c.x, c.y),
    )
    assert len(m.sim.bypasses) >= 5
    assert all(e.bypass.outcome == "left" for e in m.sim.bypasses)
    assert_never_in_an_obstacle(m, ~lw.world.free)
    for ev in m.sim.bypasses:
        if ev.lane is not None:
            lane = lane_by_number(m, ev.lane)
            assert off_line(lane.start, lane.end, ev.hit) < 1e-4
            assert off_line(lane.start, lane.end, ev.bypass.leave) < 1e-4
    # The route sails every lane: at least their length, and the bypasses are in it.
    assert m.metrics.length_m >= sum(lane.length_m for lane in m.plan.sailed_lanes)
    assert 0 < m.metrics.bypass_length_m < m.metrics.length_m


# ---------------------------------------------------------------- unknown obstacle


def test_unknown_obstacle_on_a_lane_is_avoided(tiny_world) -> None:  # type: ignore[no-untyped-def]
    world = small_world(tiny_world)
    rock = Point(300.0, 225.0).buffer(30.0)
    m = mission(world, unknown=rock)
    # The chart does not show it: the sweep laid lane 3 straight through.
    assert m.plan.bridged == 0 and m.plan.split == 0
    lane3 = next(lane for lane in m.plan.lanes if abs(lane.start[1] - 225.0) < 1e-3)
    assert LineString([lane3.start, lane3.end]).intersects(rock)
    events = [e for e in m.sim.bypasses if e.lane == lane3.number]
    assert len(events) == 1
    ev = events[0]
    assert ev.bypass.outcome == "left"
    assert off_line(lane3.start, lane3.end, ev.hit) < 1e-4 and off_line(lane3.start, lane3.end, ev.bypass.leave) < 1e-4
    assert rock.exterior.distance(Point(ev.hit)) <= 7.5
    # No position inside it, no stretch of the route across it.
    for pts in (m.track, m.route, np.asarray(m.sim.path)):
        assert not shapely.contains_xy(rock, pts[:, 0], pts[:, 1]).any()
    assert not LineString(m.route).intersects(rock.buffer(-1e-6))
    assert not LineString(m.track).intersects(rock.buffer(-1e-6))
    # Nor in a cell it touches (the point vehicle stays out of part-rock cells).
    touched = world.spec.rasterize(rock, all_touched=True)
    assert_never_in_an_obstacle(m, ~world.free | touched)
    assert m.metrics.clearance.min_m > 0
    assert {r.status for r in m.sim.legs} == {"sailed"}


# ---------------------------------------------------------------- cut-off water


def test_charted_lake_is_skipped_not_looped_on(tiny_world) -> None:  # type: ignore[no-untyped-def]
    # An island ring across the area, its lake under lane 2 (y = 375); the sea goes round
    # it through the grid's margin.
    ring = Polygon(
        [(-30.0, 300.0), (1030.0, 300.0), (1030.0, 450.0), (-30.0, 450.0)],
        [[(10.0, 330.0), (990.0, 330.0), (990.0, 420.0), (10.0, 420.0)]],
    )
    world = small_world(tiny_world, [ring])
    m = mission(world)
    lake_lanes = [lane for lane in m.plan.lanes if abs(lane.clipped_start[1] - 375.0) < 1e-3]
    assert len(lake_lanes) == 1
    assert lake_lanes[0].skipped is not None and "unreachable" in lake_lanes[0].skipped
    assert len(m.plan.sailed_lanes) == 3
    assert all(e.bypass.outcome == "left" for e in m.sim.bypasses)
    assert not any(r.status == "stopped" for r in m.sim.legs)
    assert {r.lane for r in m.sim.legs if r.kind == "lane"} == {lane.number for lane in m.plan.sailed_lanes}
    lake = Polygon(ring.interiors[0])
    assert not shapely.contains_xy(lake, m.track[:, 0], m.track[:, 1]).any()
    assert_never_in_an_obstacle(m, ~world.free)


def test_lake_behind_unknown_obstacles_is_skipped_or_partial(tiny_world) -> None:  # type: ignore[no-untyped-def]
    world = small_world(tiny_world)
    # Two rings the chart does not show: one round lane 2 (y = 375) over its whole length,
    # one round the western half of lane 4 (y = 75).
    whole = Polygon(
        [(-30.0, 300.0), (1030.0, 300.0), (1030.0, 450.0), (-30.0, 450.0)],
        [[(-10.0, 320.0), (1010.0, 320.0), (1010.0, 430.0), (-10.0, 430.0)]],
    )
    half = Polygon(
        [(-30.0, 20.0), (500.0, 20.0), (500.0, 130.0), (-30.0, 130.0)],
        [[(-10.0, 40.0), (480.0, 40.0), (480.0, 110.0), (-10.0, 110.0)]],
    )
    unknown = MultiPolygon([whole, half])
    m = mission(world, unknown=unknown)
    # The sweep planned all four lanes: on the chart it is all open water.
    assert len(m.plan.sailed_lanes) == 4
    by_y = {round(lane.start[1]): lane.number for lane in m.plan.lanes}
    status = {r.lane: r for r in m.sim.legs if r.kind == "lane"}
    assert status[by_y[375]].status == "skipped" and status[by_y[375]].reason
    assert status[by_y[75]].status == "partial" and status[by_y[75]].reason
    assert status[by_y[525]].status == "sailed" and status[by_y[225]].status == "sailed"
    assert not any(r.status == "stopped" for r in m.sim.legs)
    # Nothing was tried on the lakes: no bypass came back unreachable.
    assert m.sim.bypasses and all(e.bypass.outcome == "left" for e in m.sim.bypasses)
    for lake in (Polygon(whole.interiors[0]), Polygon(half.interiors[0])):
        for pts in (m.track, m.route):
            assert not shapely.contains_xy(lake, pts[:, 0], pts[:, 1]).any()
    # The partial lane was sailed up to the ring and no further.
    x_west = min(p[0] for p in m.route if abs(p[1] - 75.0) < 1e-4)
    assert 500.0 < x_west <= 510.0
    touched = world.spec.rasterize(unknown, all_touched=True)
    assert_never_in_an_obstacle(m, ~world.free | touched)


# ---------------------------------------------------------------- budget


class RecordingBug2(Bug2):
    """Bug2 that keeps every call: the hit, the budget it was given, what it returned."""

    name = "recording"
    calls: list[tuple[Hit, FollowGrid, int, Bypass]] = []

    def bypass(self, hit: Hit, grid: FollowGrid, budget: int) -> Bypass:
        bp = super().bypass(hit, grid, budget)
        RecordingBug2.calls.append((hit, grid, budget, bp))
        return bp


def recording_factory(ctx: object = None) -> RecordingBug2:
    """What ``PLANNERS`` holds: a factory of the avoider (given the planning context, if any)."""
    return RecordingBug2()


def perimeter_of_obstacle(grid: FollowGrid, cell: int) -> int:
    """Cell edges between the (8-connected) blocked region holding ``cell`` and the rest."""
    labels, _ = ndimage.label(~grid.mask, structure=np.ones((3, 3), dtype=bool))
    r, c = divmod(cell, grid.cols)
    region = np.pad(labels == labels[r, c], 1)
    return int(np.count_nonzero(region[1:, :] != region[:-1, :]) + np.count_nonzero(region[:, 1:] != region[:, :-1]))


@pytest.mark.parametrize("case", ["square-island", "unknown-rock", "charted-and-unknown"])
def test_every_bypass_stays_within_its_budget(case: str, tiny_world, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    monkeypatch.setitem(PLANNERS, "recording", recording_factory)
    monkeypatch.setattr(RecordingBug2, "calls", [])
    square = box(450.0, 350.0, 550.0, 410.0)  # 20 x 12 cells at 5 m: 64 cell edges round it
    rock = Point(300.0, 225.0).buffer(30.0)
    obstacles = {"square-island": [square], "unknown-rock": [], "charted-and-unknown": [square]}[case]
    unknown = {"square-island": None, "unknown-rock": rock, "charted-and-unknown": MultiPolygon([rock, box(700, 40, 760, 110)])}[case]
    m = mission(small_world(tiny_world, obstacles), unknown=unknown, planner="recording")
    calls = RecordingBug2.calls
    assert len(calls) == len(m.sim.bypasses) >= 1
    for hit, grid, budget, bp in calls:
        assert budget == 4 * perimeter_of_obstacle(grid, hit.blocked) + 64
        assert 0 < bp.steps <= budget
        assert bp.outcome == "left"
    if case == "square-island":
        assert calls[0][2] == 4 * 64 + 64
    # What the mission records is what the avoider returned.
    assert [e.bypass for e in m.sim.bypasses] == [bp for *_, bp in calls]


def test_bypass_steps_within_budget_on_dalian_bay(dalian: LoadedWorld, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    lw = dalian
    monkeypatch.setitem(PLANNERS, "recording", recording_factory)
    monkeypatch.setattr(RecordingBug2, "calls", [])
    m = mission(lw.world, area=lw.area_local, spacing=283.0, sensor_range=200.0, planner="recording", angle_deg=0.0)
    assert len(RecordingBug2.calls) >= 3
    for hit, grid, budget, bp in RecordingBug2.calls:
        assert budget == 4 * perimeter_of_obstacle(grid, hit.blocked) + 64
        assert bp.steps <= budget
    assert all(e.bypass.outcome == "left" for e in m.sim.bypasses)


# ---------------------------------------------------------------- the sensor


def sensor_world(obstacle: BaseGeometry, sensor_range: float = 80.0, offset: float = 0.0) -> RangeSensor:
    spec = grid_spec_for(box(0.0, 0.0, 200.0, 200.0), GridParams(resolution_m=1.0, margin_m=100.0), LOCAL_CRS)
    return RangeSensor(spec, spec.rasterize(obstacle), SensorParams(range_m=sensor_range, offset_m=offset, rays=720))


def ray(scan_theta: np.ndarray, theta_deg: float) -> int:
    diff = np.abs((scan_theta - math.radians(theta_deg) + math.pi) % (2 * math.pi) - math.pi)
    k = int(np.argmin(diff))
    assert diff[k] < 1e-9, "no ray at that bearing"
    return k


@pytest.mark.parametrize(
    ("heading", "wall", "distance"),
    [
        (90.0, box(150.0, -50.0, 300.0, 250.0), 50.0),  # heading east, a wall 50 m east
        (0.0, box(-50.0, 170.0, 250.0, 300.0), 70.0),  # heading north, a wall 70 m north
        (225.0, box(-100.0, -100.0, 60.0, 60.0), math.hypot(40.0, 40.0)),  # south-west, a corner
    ],
)
def test_scan_finds_an_obstacle_dead_ahead_at_its_range(heading: float, wall: BaseGeometry, distance: float) -> None:
    sensor = sensor_world(wall, sensor_range=150.0)
    x, y = 100.0, 100.0
    scan = sensor.scan(x, y, heading)
    k = ray(scan.theta1, 0.0)
    res = sensor.spec.resolution
    assert scan.hit[k]
    assert abs(scan.ranges[k] - distance) <= res
    # The detection is dead ahead, in the global frame, in an obstacle cell.
    b = math.radians(heading)
    ahead = (x + distance * math.sin(b), y + distance * math.cos(b))
    assert math.dist((scan.x[k], scan.y[k]), ahead) <= res * 1.5
    assert sensor.obstacle[scan.rows[k], scan.cols[k]]
    # In the hull frame it is on the bow's axis.
    assert abs(scan.hull_y[k]) < 1e-9 and abs(scan.hull_x[k] - scan.ranges[k]) < 1e-9
    # Every detection is in an obstacle cell, at its ray's range.
    hits = np.flatnonzero(scan.hit)
    assert sensor.obstacle[scan.rows[hits], scan.cols[hits]].all()
    np.testing.assert_allclose(np.hypot(scan.x[hits] - x, scan.y[hits] - y), scan.ranges[hits], atol=1e-9)


def test_scan_sees_nothing_beyond_its_range() -> None:
    sensor = sensor_world(box(150.0, -50.0, 300.0, 250.0), sensor_range=40.0)
    scan = sensor.scan(100.0, 100.0, 90.0)  # the wall is 50 m ahead, beyond the 40 m range
    assert not scan.hit.any()
    assert np.isinf(scan.ranges).all()
    near = sensor.scan(115.0, 100.0, 90.0)  # now 35 m
    k = ray(near.theta1, 0.0)
    assert near.hit[k] and abs(near.ranges[k] - 35.0) <= 1.0


@pytest.mark.parametrize("heading", [0.0, 90.0, 180.0, 270.0, 33.0])
def test_plus_ninety_degrees_is_to_port(heading: float) -> None:
    x_u, y_u, d = 1000.0, 2000.0, 25.0
    a_u = heading_to_au(heading)
    b = math.radians(heading)
    fwd = (math.sin(b), math.cos(b))
    left = (-fwd[1], fwd[0])  # the heading turned 90 deg anticlockwise
    for x_r in (0.0, 3.0):
        # Equation (1): +90 deg is positive hull y, at the sensor's x.
        hx, hy = sensor_to_hull(d, math.pi / 2.0, x_r)
        assert float(hx) == pytest.approx(x_r) and float(hy) == pytest.approx(d)
        # Equation (2): the detection is d to the left of the sensor, which is x_r ahead.
        gx, gy = hull_to_global(x_u, y_u, a_u, x_r, d, math.pi / 2.0)
        want = (x_u + x_r * fwd[0] + d * left[0], y_u + x_r * fwd[1] + d * left[1])
        assert (float(gx), float(gy)) == pytest.approx(want, abs=1e-9)
        cross = fwd[0] * (float(gy) - y_u) - fwd[1] * (float(gx) - x_u)
        assert cross > 0  # left of the heading
        # Dead ahead is x_r + d along the heading; -90 deg is to starboard.
        ax_, ay_ = hull_to_global(x_u, y_u, a_u, x_r, d, 0.0)
        assert (float(ax_), float(ay_)) == pytest.approx((x_u + (x_r + d) * fwd[0], y_u + (x_r + d) * fwd[1]), abs=1e-9)
        sx, sy = hull_to_global(x_u, y_u, a_u, x_r, d, -math.pi / 2.0)
        assert fwd[0] * (float(sy) - y_u) - fwd[1] * (float(sx) - x_u) < 0


def test_scan_puts_an_obstacle_to_port_at_plus_ninety_degrees() -> None:
    # Heading north with a wall 30 m to the west (port) and open water to the east.
    sensor = sensor_world(box(-100.0, -100.0, 70.0, 300.0), sensor_range=60.0)
    scan = sensor.scan(100.0, 100.0, 0.0)
    port, starboard = ray(scan.theta1, 90.0), ray(scan.theta1, -90.0)
    assert scan.hit[port] and abs(scan.ranges[port] - 30.0) <= 1.0
    assert scan.hull_y[port] > 0 and abs(scan.hull_x[port]) < 1.0
    assert scan.x[port] == pytest.approx(70.0, abs=1.5) and scan.y[port] == pytest.approx(100.0, abs=1.0)
    assert not scan.hit[starboard]
    # Every detection is on the port side: positive hull y, west of the vehicle.
    hits = scan.hit
    assert hits.sum() > 10
    assert (scan.hull_y[hits] > 0).all() and (scan.x[hits] <= 71.0).all()
    # Heading south the same wall is to starboard.
    south = sensor.scan(100.0, 100.0, 180.0)
    assert south.hit[ray(south.theta1, -90.0)] and not south.hit[ray(south.theta1, 90.0)]
    assert (south.hull_y[south.hit] < 0).all()
