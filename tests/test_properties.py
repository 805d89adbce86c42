"""Invariants of every planner on generated worlds (hypothesis).

Worlds of about 300 x 200 m at 2 m cells: islands of many sizes, a concave
bay attached to the area's edge, obstacles touching the boundary, unknown
obstacles dropped on the lanes. For each world and planner:

* the mission terminates;
* no track or route position is in an obstacle cell (charted or unknown);
* ``improved`` and ``expanded`` keep the safety distance less one cell,
  before and after smoothing (measured exactly on the geometry);
* every reachable stretch of every lane is sailed (by the multi-mode
  planners: the classic Bug2 may leave at a crossing farther on);
* ``improved`` never turns by more than 90 degrees, and by more than its
  turn rate allows only where it reported it had to.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from shapely.geometry import GeometryCollection, LineString, Point, Polygon, box

from usvplan.errors import UsvplanError
from usvplan.grid.follow import MLine
from usvplan.grid.line import segment_cells
from usvplan.params import Vehicle
from usvplan.pipeline import MissionParams, plan_mission, true_world
from usvplan.sensor import SensorParams
from usvplan.sweep import SweepParams

from .conftest import LOCAL_CRS, vector_chart

AREA = box(0.0, 0.0, 300.0, 200.0)
RES = 2.0
SAFETY = 4.0
SPACING = 40.0
SENSOR = 30.0
PLANNERS = ("bug2", "traditional", "expanded", "improved")


def blob(cx: float, cy: float, r: float, seed: int) -> Polygon:
    """A star-shaped island of mean radius ``r``."""
    rng = np.random.default_rng(seed)
    n = 9 + int(r // 3)
    ang = np.sort(rng.uniform(0, 2 * math.pi, n))
    rad = r * rng.uniform(0.6, 1.3, n)
    return Polygon(np.column_stack([cx + rad * np.cos(ang), cy + rad * np.sin(ang)])).buffer(0)


@st.composite
def worlds(draw):  # type: ignore[no-untyped-def]
    islands = []
    for k in range(draw(st.integers(0, 4))):
        islands.append(
            blob(
                draw(st.floats(30, 270)),
                draw(st.floats(30, 170)),
                draw(st.floats(3, 35)),
                draw(st.integers(0, 10_000)),
            )
        )
    if draw(st.booleans()):
        # A concave bay: a U of land opening north, touching the south boundary.
        x0 = draw(st.floats(40, 200))
        w = draw(st.floats(40, 80))
        depth = draw(st.floats(40, 110))
        u = box(x0, -20, x0 + w, depth).difference(box(x0 + 10, 10, x0 + w - 10, depth + 1))
        islands.append(u)
    if draw(st.booleans()):
        # A headland through the east boundary.
        y = draw(st.floats(20, 180))
        islands.append(box(270, y - 8, 330, y + 8))
    unknown = []
    for k in range(draw(st.integers(0, 2))):
        # Dropped on a lane's line: lanes are S apart, the first S/2 inside.
        line = draw(st.integers(0, 4))
        unknown.append(Point(draw(st.floats(40, 260)), 20.0 + line * SPACING).buffer(draw(st.floats(2, 10))))
    return islands, unknown


def _mission(islands, unknown, planner, layout):  # type: ignore[no-untyped-def]
    from usvplan.grid.spec import grid_spec_for
    from usvplan.params import GridParams
    from usvplan.world import build_world

    chart = vector_chart(islands)
    spec = grid_spec_for(AREA, GridParams(resolution_m=RES, margin_m=SENSOR + SAFETY), LOCAL_CRS)
    world = build_world(AREA, [chart], spec, SAFETY)
    params = MissionParams(
        sweep=SweepParams(spacing_m=SPACING, angle_deg=90.0, layout=layout),
        sensor=SensorParams(range_m=SENSOR),
        vehicle=Vehicle(speed_kn=4.0, turn_rate_deg_s=20.0),
        planner=planner,
    )
    return world, plan_mission(world, AREA, params, GeometryCollection(unknown) if unknown else None)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(worlds(), st.sampled_from(["cells", "lanes"]))
def test_planner_invariants(world_def, layout) -> None:  # type: ignore[no-untyped-def]
    islands, unknown = world_def
    obstacles = shapely.union_all(islands + unknown) if islands or unknown else GeometryCollection()
    for planner in PLANNERS:
        try:
            world, m = _mission(islands, unknown, planner, layout)
        except UsvplanError:
            # A world with no sailable lane is refused with a clear error; that
            # is termination too.
            continue
        truth = true_world(world, GeometryCollection(unknown) if unknown else None, SENSOR)
        obstacle, safe = truth.obstacle, truth.safe
        spec = world.spec
        for pts in (m.track, m.route, m.raw.route.points):
            r, c = spec.rowcol(pts[:, 0], pts[:, 1])
            assert spec.contains_rc(r, c).all(), planner
            assert not obstacle[r, c].any(), f"{planner}: a position in an obstacle cell"
        if planner in ("expanded", "improved") and not obstacles.is_empty:
            # Every point of a safe cell keeps the safety distance: so does the route, on the true geometry.
            for route in (m.raw.route.points, m.route):
                d = shapely.distance(LineString(route), obstacles) if len(route) > 1 else math.inf
                assert d >= SAFETY - 1e-6, f"{planner}: clearance {d:.2f} m"
        if layout == "cells" and planner in ("expanded", "improved"):
            # The chart-aware plan goes round every charted obstacle itself: the avoider meets only unknown ones.
            for ev in m.sim.bypasses:
                assert unknown, f"{planner}: a charted obstacle met at {ev.hit}"
        if planner == "improved" and layout == "lanes":
            _check_forward(m)
        if planner != "bug2" and layout == "lanes":
            # The classic Bug2 leaves at any crossing closer to the goal and
            # may skip a stretch (the inside of a bay); the multi-mode
            # planners leave where the M-line comes out of the obstacle.
            _check_lanes_sailed(m, world, planner, obstacle, safe)


def _check_forward(m) -> None:  # type: ignore[no-untyped-def]
    """No turn over 90 degrees within a bypass or where it joins its own M-line, unless reported.

    The join at the end is checked when the vehicle takes up the same M-line
    again; a bypass that ends at its leg's goal meets the next leg at the
    pattern's own corner, which is the pattern's (a known limit).
    """
    from usvplan.geometry import as_points
    from usvplan.metrics import course_changes_deg

    reported = sum(e.bypass.violations for e in m.sim.bypasses)
    sharp = 0
    where = []
    route = m.raw.route.points
    for (a, b), ev in zip(m.raw.route.spans, m.sim.bypasses):
        resume = ev.bypass.resume_at
        # Gap-filling legs are not in the plan: their goals are fill points.
        goal = m.plan.legs[ev.leg].end if ev.leg < len(m.plan.legs) else None
        at_goal = resume is None or goal is None or math.dist(resume, goal) < 1e-3 or b + 1 >= len(route)
        piece = route[max(a - 1, 0) : (b + 1 if at_goal else b + 2)]
        p = as_points(piece)
        if len(p) >= 3:
            ch = course_changes_deg(p)
            bad = np.flatnonzero(ch > 90.0 + 1e-3)
            sharp += len(bad)
            where += [(p[k : k + 3].round(2).tolist(), ev.bypass.mode, ev.bypass.outcome, ev.bypass.notes) for k in bad]
    assert sharp <= reported, where


def _check_lanes_sailed(m, world, planner, obstacle, safe) -> None:  # type: ignore[no-untyped-def]
    """Every point of a fully sailed lane, away from what blocks it, is on the track."""
    from usvplan.geometry import as_points

    track = LineString(as_points(np.asarray(m.sim.path)))
    spec = world.spec
    free_cells = safe if planner in ("expanded", "improved") else ~obstacle
    status = {}
    for rec in m.sim.legs:
        assert rec.status in ("sailed", "partial", "skipped", "stopped")
        if rec.status != "sailed":
            assert rec.reason, rec
        if rec.kind == "lane":
            status[rec.lane] = rec.status
    # Near a blocked cell the vehicle is going round (and the improved one
    # looks a window ahead and turns within its radius): allow that much.
    margin_cells = int(math.ceil((4 * SAFETY + 6 * RES) / RES))
    for leg in m.plan.legs:
        if leg.kind != "lane" or status.get(leg.lane) != "sailed":
            continue
        ml = MLine(leg.start, leg.end)
        sc = segment_cells(spec, leg.start, leg.end)
        if not spec.contains_rc(sc.rows, sc.cols).all():
            continue
        blocked = np.flatnonzero(~free_cells[sc.rows, sc.cols])
        for k in range(0, len(sc), 3):
            if len(blocked) and np.abs(blocked - k).min() <= margin_cells:
                continue
            p = ml.point(float((sc.t0[k] + sc.t1[k]) / 2.0))
            # Within two and a half cells: the improved vehicle turns back onto
            # the lane along a chord, which can pass a couple of metres off it.
            assert track.distance(Point(p)) <= RES * 2.5, f"{planner}: lane {leg.lane} point {p} not sailed"


def test_a_way_round_that_finds_no_leave_point_keeps_to_the_turn_rate() -> None:
    # Found by test_planner_invariants in CI: two unknown obstacles on the first lane beside an islet (three
    # copies of it), whole-area lanes. Mode 3 could not close its loop, mode 1 went right round without a leave
    # point, and that way was sailed as followed, with 13 turns over 90 degrees and 4 reported.
    islet = blob(30.0, 30.0, 3.0, 0)
    unknown = [Point(40.0, 20.0).buffer(2.0), Point(57.0, 20.0).buffer(2.0)]
    _, m = _mission([islet, islet, islet], unknown, "improved", "lanes")
    assert any(e.bypass.outcome == "unreachable" for e in m.sim.bypasses)
    _check_forward(m)
