"""The default plan on generated worlds by the hundred (hypothesis, seeded by its database-free derandomised run).

Worlds of 300 x 200 m at 2 m cells, safety 4 m, lanes 40 m apart, drawn
from the shapes that break planners: a maze of walls, one-cell
peninsulas, islands on the area's corners, obstacles exactly on a lane
line, coasts whose safety line is tangent to a lane, a pocket reachable
only through a channel narrower than twice the safety distance, with and
without unknown obstacles on the lanes. For every world the chart-aware
plan with the improved Bug (the default):

* terminates, every leg sailed or said why not, and the report's warnings
  name each lane or leg not sailed;
* keeps the safety distance from the true geometry (charted and unknown);
* never enters the pocket, and reports its water as out of reach;
* measures a coverage that agrees with an independent recomputation:
  the distance from each cell centre of the area's reachable water to the
  route, by shapely, against the footprint's radius.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from shapely.geometry import GeometryCollection, LineString, Point, box
from shapely.geometry.base import BaseGeometry

from usvplan.errors import UsvplanError
from usvplan.grid.spec import grid_spec_for
from usvplan.params import GridParams, Vehicle
from usvplan.pipeline import MissionParams, plan_mission
from usvplan.report import mission_warnings
from usvplan.sensor import SensorParams
from usvplan.sweep import SweepParams
from usvplan.world import build_world

from .conftest import LOCAL_CRS, vector_chart

AREA = box(0.0, 0.0, 300.0, 200.0)
RES, SAFETY, SPACING, SENSOR = 2.0, 4.0, 40.0, 30.0
#: Lane lines of the 90-degree pattern (lanes east-west), the first half a spacing inside the area.
LANE_Y = [SPACING / 2 + k * SPACING for k in range(5)]


@st.composite
def maze(draw: st.DrawFn) -> list[BaseGeometry]:
    walls = []
    for _ in range(draw(st.integers(1, 5))):
        x, y = draw(st.floats(20, 260)), draw(st.floats(20, 170))
        if draw(st.booleans()):
            walls.append(box(x, y, x + draw(st.floats(20, 120)), y + draw(st.floats(1, 4))))
        else:
            walls.append(box(x, y, x + draw(st.floats(1, 4)), y + draw(st.floats(20, 90))))
    return walls


@st.composite
def peninsulas(draw: st.DrawFn) -> list[BaseGeometry]:
    # One cell wide, from the south or north edge of the area inwards.
    out = []
    for _ in range(draw(st.integers(1, 3))):
        x, reach = draw(st.floats(20, 280)), draw(st.floats(20, 120))
        out.append(box(x, -20, x + RES, reach) if draw(st.booleans()) else box(x, 200 - reach, x + RES, 220))
    return out


@st.composite
def corner_islands(draw: st.DrawFn) -> list[BaseGeometry]:
    corners = draw(st.lists(st.sampled_from([(0, 0), (300, 0), (0, 200), (300, 200)]), min_size=1, max_size=4, unique=True))
    return [Point(c).buffer(draw(st.floats(5, 40))) for c in corners]


@st.composite
def on_lanes(draw: st.DrawFn) -> list[BaseGeometry]:
    out = []
    for _ in range(draw(st.integers(1, 3))):
        y = draw(st.sampled_from(LANE_Y))
        x, half = draw(st.floats(30, 260)), draw(st.floats(1, 12))
        if draw(st.booleans()):
            out.append(box(x - half, y - half, x + half, y + half))  # centred on the lane line
        else:
            # Its safety line touches the lane line: the lane is tangent to the expanded coast.
            out.append(box(x - 2 * half, y + SAFETY, x + 2 * half, y + SAFETY + 2 * half))
    return out


def pocket_land(width: float) -> tuple[BaseGeometry, BaseGeometry]:
    """Land with a 60 x 40 m pocket of water inside, joined to the sea by a channel ``width`` wide: (land, pocket)."""
    pocket = box(170, 80, 230, 120)
    channel = box(200 - width / 2, 55, 200 + width / 2, 81)
    return box(150, 60, 250, 140).difference(pocket).difference(channel), pocket


@st.composite
def worlds(draw: st.DrawFn) -> tuple[list[BaseGeometry], list[BaseGeometry], BaseGeometry | None]:
    kinds = draw(st.lists(st.sampled_from(["maze", "peninsulas", "corners", "on_lanes", "pocket"]), min_size=1, max_size=3, unique=True))
    land: list[BaseGeometry] = []
    for kind in kinds:
        if kind != "pocket":
            land += draw({"maze": maze(), "peninsulas": peninsulas(), "corners": corner_islands(), "on_lanes": on_lanes()}[kind])
    pocket = None
    if "pocket" in kinds:
        # Narrower than twice the safety distance: a vessel keeping it cannot go in. Nothing else may
        # open the pocket up or fill it: the other shapes are cleared from round it.
        piece, pocket = pocket_land(draw(st.floats(RES, 2 * SAFETY - RES)))
        land = [g.difference(box(140, 40, 260, 150)) for g in land] + [piece]
    unknown = []
    for _ in range(draw(st.integers(0, 2))):
        y = draw(st.sampled_from(LANE_Y))
        unknown.append(Point(draw(st.floats(30, 270)), y).buffer(draw(st.floats(2, 8))))
    return [g for g in land if not g.is_empty], unknown, pocket


def _plan(land: list[BaseGeometry], unknown: list[BaseGeometry]):  # type: ignore[no-untyped-def]
    spec = grid_spec_for(AREA, GridParams(resolution_m=RES, margin_m=SENSOR + SAFETY), LOCAL_CRS)
    world = build_world(AREA, [vector_chart(land)], spec, SAFETY)
    params = MissionParams(
        sweep=SweepParams(spacing_m=SPACING, angle_deg=90.0),
        sensor=SensorParams(range_m=SENSOR),
        vehicle=Vehicle(speed_kn=4.0, turn_rate_deg_s=20.0),
    )
    return world, plan_mission(world, AREA, params, GeometryCollection(unknown) if unknown else None)


def _check_coverage(world, m) -> None:  # type: ignore[no-untyped-def]
    """The meter's searched cells against shapely distances from the route to the centres of the area's reachable water.

    Any such cell within the footprint's radius of the route is within reach
    of where the vehicle can be, so it is water to search, and searched.
    """
    cov = m.coverage
    assert not (cov.covered & ~world.searchable).any()
    r, c = np.nonzero(world.searchable)
    x, y = world.spec.xy(r, c)
    d = shapely.distance(LineString(m.route), shapely.points(x, y))
    searched = cov.covered[r, c]
    half_diag = RES * math.sqrt(2) / 2
    assert searched[d < cov.radius_m - half_diag].all()
    assert not searched[d > cov.radius_m + half_diag].any()
    fresh_m2 = float(np.count_nonzero(d <= cov.radius_m)) * world.spec.cell_area_m2
    assert abs(fresh_m2 - cov.covered_m2) <= 0.01 * cov.reachable_water_m2, (fresh_m2, cov.covered_m2)


@settings(max_examples=100, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(worlds())
def test_the_default_plan_on_generated_worlds(world_def) -> None:  # type: ignore[no-untyped-def]
    land, unknown, pocket = world_def
    try:
        world, m = _plan(land, unknown)
    except UsvplanError:
        return  # no lane to sail: refused with a clear error, which is termination too
    # Every leg sailed, or why not, and the report says so.
    said = " | ".join(mission_warnings(m))
    for rec in m.sim.legs:
        assert rec.status in ("sailed", "partial", "skipped", "stopped")
        if rec.status != "sailed":
            assert rec.reason
            assert (f"lane {rec.lane} {rec.status}" if rec.lane is not None else f"leg {rec.index} {rec.status}") in said
    for lane in m.plan.lanes:
        if lane.skipped is not None:
            assert f"lane {lane.number} skipped" in said
    # Water the route misses, in patches drawn on the map, is a shortfall the report warns of.
    assert (m.coverage.missed_count > 0) == ("not searched by the route" in said)
    # So is water left out of reach or cut off, from the size of the least patch drawn.
    least = m.coverage.min_missed_m2
    assert (m.coverage.out_of_reach_m2 >= least) == ("out of the vehicle's reach" in said)
    assert (m.coverage.unreachable_water_m2 >= least) == ("cut off from the area's sea" in said)
    # The safety distance, on the true geometry.
    everything = shapely.union_all(land + unknown) if land or unknown else GeometryCollection()
    if not everything.is_empty:
        assert shapely.distance(LineString(m.route), everything) >= SAFETY - 1e-6
    if pocket is not None:
        assert not LineString(m.route).intersects(pocket.buffer(-RES))
        # The pocket's water (less what the footprint reaches from the channel's mouth) is out of reach, not missed.
        assert m.coverage.out_of_reach_m2 + m.coverage.unreachable_water_m2 >= 0.5 * pocket.area
    _check_coverage(world, m)


def test_a_pocket_of_under_one_percent_of_the_water_left_out_is_warned_of() -> None:
    # 20 x 20 m of water behind a channel 2 m wide: under 1 % of the area's water (the old threshold),
    # over the least patch the coverage draws, and beyond the footprint from the channel's mouth.
    pocket = box(190, 90, 210, 110)
    land = box(170, 60, 230, 130).difference(pocket).difference(box(199, 59, 201, 91))
    _, m = _plan([land], [])
    cov = m.coverage
    left = cov.out_of_reach_m2 + cov.unreachable_water_m2
    water = cov.reachable_water_m2 + left
    assert 0.8 * pocket.area <= left < 0.01 * water
    said = " | ".join(mission_warnings(m))
    assert ("out of the vehicle's reach" in said) or ("cut off from the area's sea" in said)
    assert f"{left / 1e6:.3f} km2" in said
