"""The parallel track search: lane geometry, direction, order and trimming, on tiny worlds and Dalian bay."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest
from pyproj import Geod
from shapely import affinity
from shapely.geometry import LineString, Polygon, box
from shapely.geometry.base import BaseGeometry

from usvplan.crs import WGS84, grid_bearing_of_true_north, transformer
from usvplan.io.inputs import LoadedWorld
from usvplan.sweep import Lane, SweepParams, SweepPlan, parallel_track
from usvplan.sweep.frame import lane_offsets, min_width_bearing
from usvplan.world import GridWorld

XY = tuple[float, float]
GEOD = Geod(ellps="WGS84")

#: The tiny rectangle of the brief: 2000 m by 900 m.
RECT = box(0.0, 0.0, 2000.0, 900.0)
S_RECT = 200.0


# ---------------------------------------------------------------- helpers




def convergence(lw: LoadedWorld) -> float:
    """Grid bearing of true north at the area's centroid, as ``usvplan plan`` computes it."""
    c = lw.area_input.lonlat().centroid
    return grid_bearing_of_true_north(lw.crs, c.x, c.y)


def rect_world(tiny_world: Callable[..., GridWorld], obstacles: list[BaseGeometry] | None = None) -> GridWorld:
    return tiny_world(RECT, obstacles=obstacles or [], resolution=5.0, margin=50.0, safety=5.0)


def lane_ends(lane: Lane) -> tuple[XY, XY]:
    """Sailed ends, or the clipped line's ends for a skipped lane."""
    if lane.skipped is None:
        assert lane.start is not None and lane.end is not None
        return lane.start, lane.end
    return lane.clipped_start, lane.clipped_end


def direction(a: XY, b: XY) -> np.ndarray:
    v = np.subtract(b, a)
    return v / np.hypot(*v)


def line_positions(plan: SweepPlan) -> tuple[np.ndarray, dict[int, float]]:
    """The unit normal of the lanes and each line's position along it, from the lanes' own points.

    Checks on the way that all lanes are parallel and that both ends (and
    all lanes of a line) lie on one line.
    """
    a, b = lane_ends(plan.lanes[0])
    u = direction(a, b)
    n = np.array([u[1], -u[0]])
    pos: dict[int, float] = {}
    for lane in plan.lanes:
        p, q = lane_ends(lane)
        d = direction(p, q)
        assert abs(d[0] * u[1] - d[1] * u[0]) < 1e-9, f"lane {lane.number} is not parallel to lane 1"
        sp, sq = float(np.dot(p, n)), float(np.dot(q, n))
        assert sp == pytest.approx(sq, abs=1e-6)
        if lane.line in pos:
            assert pos[lane.line] == pytest.approx(sp, abs=1e-6), f"line {lane.line} has lanes on two lines"
        pos[lane.line] = sp
    return n, pos


def grid_bearing(a: XY, b: XY) -> float:
    return math.degrees(math.atan2(b[0] - a[0], b[1] - a[1])) % 360.0


def axial_difference(b1: float, b2: float) -> float:
    """Angle between two undirected lines given by bearings, degrees in [0, 90]."""
    d = abs(b1 - b2) % 180.0
    return min(d, 180.0 - d)


def in_mask(world: GridWorld, mask: np.ndarray, p: XY) -> bool:
    r, c = world.spec.rowcol(p[0], p[1])
    return bool(world.spec.contains_rc(r, c)) and bool(mask[int(r), int(c)])


def check_spacing(plan: SweepPlan, area: BaseGeometry, spacing: float) -> None:
    """Adjacent lines S apart (within 1 %), but the extra last one; line 1 S/2 inside the first side."""
    n, pos = line_positions(plan)
    lines = sorted(pos)
    assert lines == list(range(lines[0], lines[0] + len(lines))), "a line of the pattern is missing"
    s = np.array([pos[k] for k in lines])
    gaps = np.diff(s)
    sign = math.copysign(1.0, gaps[0])
    assert np.all(gaps * sign > 0), "lines do not follow each other across the pattern"
    regular = np.abs(gaps[:-1])
    np.testing.assert_allclose(regular, spacing, rtol=0.01)
    # The last gap is S too, or the extra lane lane_offsets documents (closer than S).
    assert 0 < abs(gaps[-1]) <= spacing * 1.01
    hull = np.asarray(area.convex_hull.exterior.coords)
    across = sign * (hull @ n)
    first_side = float(across.min())
    far_side = float(across.max())
    assert sign * s[0] - first_side == pytest.approx(spacing / 2.0, rel=0.01)
    # The last line's swath reaches the far side.
    assert far_side - sign * s[-1] <= spacing / 2.0 * 1.01 + 1e-6
    if abs(abs(gaps[-1]) - spacing) > 0.01 * spacing:
        # The extra lane is S/2 inside the far side.
        assert far_side - sign * s[-1] == pytest.approx(spacing / 2.0, rel=0.01)


# ---------------------------------------------------------------- lane_offsets


@pytest.mark.parametrize(
    ("width", "spacing"),
    [(900.0, 200.0), (1000.0, 200.0), (1000.0, 300.0), (5274.0, 283.0), (283.0, 283.0), (100.0, 283.0), (301.0, 300.0)],
)
def test_lane_offsets_cover_the_width(width: float, spacing: float) -> None:
    off = lane_offsets(width, spacing)
    if width <= spacing:
        assert off == [pytest.approx(width / 2.0)]
        return
    assert off[0] == pytest.approx(spacing / 2.0)
    assert len(off) in (math.ceil(width / spacing), math.ceil(width / spacing) + 1)
    gaps = np.diff(off)
    np.testing.assert_allclose(gaps[:-1], spacing)
    assert 0 < gaps[-1] <= spacing + 1e-9
    assert width - off[-1] <= spacing / 2.0 + 1e-9
    assert all(0 < o < width for o in off)


# ---------------------------------------------------------------- spacing and first side


@pytest.mark.parametrize("case", ["rectangle", "rectangle-angle-30", "dalian", "dalian-angle-0"])
def test_adjacent_lanes_are_one_spacing_apart(case: str, tiny_world, dalian: LoadedWorld) -> None:  # type: ignore[no-untyped-def]
    if case.startswith("rectangle"):
        area, world, spacing, gn = RECT, rect_world(tiny_world), S_RECT, 0.0
    else:
        area, world, spacing, gn = dalian.area_local, dalian.world, 283.0, convergence(dalian)
    angle = {"rectangle-angle-30": 30.0, "dalian-angle-0": 0.0}.get(case)
    plan = parallel_track(area, world, SweepParams(spacing_m=spacing, angle_deg=angle, grid_north_deg=gn))
    assert len(plan.sailed_lanes) >= 4
    check_spacing(plan, area, spacing)


def test_rectangle_lanes_are_where_lane_offsets_puts_them(tiny_world) -> None:  # type: ignore[no-untyped-def]
    plan = parallel_track(RECT, rect_world(tiny_world), SweepParams(spacing_m=S_RECT))
    # East-west lanes; the first side is the north one (left of east), 100 m in, then 200 m apart
    # and the extra last lane 100 m inside the south side.
    ys = sorted({round(lane_ends(lane)[0][1], 6) for lane in plan.lanes}, reverse=True)
    assert ys == pytest.approx([800.0, 600.0, 400.0, 200.0, 100.0], abs=1e-3)  # on grid lines: moved 2e-6 cells
    assert len(plan.lanes) == len(plan.sailed_lanes) == 5
    for lane in plan.lanes:
        xs = sorted(p[0] for p in lane_ends(lane))
        assert xs == pytest.approx([0.0, 2000.0])
        assert lane.length_m == pytest.approx(2000.0)


# ---------------------------------------------------------------- direction


@pytest.mark.parametrize("rotation", [0.0, 30.0, 115.0, -62.5])
def test_long_thin_rectangle_is_swept_along_its_long_side(rotation: float, tiny_world) -> None:  # type: ignore[no-untyped-def]
    length, width, spacing = 3000.0, 500.0, 150.0
    area = affinity.rotate(box(0.0, 0.0, length, width), rotation, origin=(0.0, 0.0))
    # The long side runs along (cos r, sin r): its grid bearing is 90 - r.
    long_side = (90.0 - rotation) % 180.0
    assert min_width_bearing(area, spacing) == pytest.approx(long_side, abs=1e-6)
    world = tiny_world(area, resolution=5.0, margin=50.0, safety=5.0)
    plan = parallel_track(area, world, SweepParams(spacing_m=spacing))
    for lane in plan.sailed_lanes:
        assert lane.start is not None and lane.end is not None
        assert axial_difference(grid_bearing(lane.start, lane.end), long_side) < 0.1
    assert axial_difference(plan.grid_bearing_deg, long_side) < 0.1
    lines = {lane.line for lane in plan.lanes}
    assert len(lines) in (math.ceil(width / spacing), math.ceil(width / spacing) + 1)
    check_spacing(plan, area, spacing)


def test_default_direction_needs_the_fewest_lanes(dalian: LoadedWorld) -> None:
    area = dalian.area_local
    hull = np.asarray(area.convex_hull.exterior.coords)

    def lanes_needed(bearing: float, spacing: float) -> int:
        b = math.radians(bearing)
        n = np.array([math.cos(b), -math.sin(b)])
        across = hull @ n
        return math.ceil((across.max() - across.min()) / spacing - 1e-9)

    for spacing in (150.0, 283.0, 1000.0):
        chosen = min_width_bearing(area, spacing)
        assert 0.0 <= chosen < 180.0
        brute = min(lanes_needed(b, spacing) for b in np.arange(0.0, 180.0, 0.05))
        assert lanes_needed(chosen, spacing) <= brute
    plan = parallel_track(area, dalian.world, SweepParams(spacing_m=283.0, grid_north_deg=convergence(dalian)))
    assert len({lane.line for lane in plan.lanes}) == lanes_needed(min_width_bearing(area, 283.0), 283.0)


@pytest.mark.parametrize("angle", [0.0, 90.0, 45.0])
def test_angle_is_degrees_true(angle: float, dalian: LoadedWorld) -> None:
    gn = convergence(dalian)
    assert 0.5 < abs(gn) < 2.0  # Dalian is 1.5 deg east of the zone's central meridian
    to_ll = transformer(dalian.crs, WGS84)

    def true_error(plan: SweepPlan) -> float:
        worst = 0.0
        for lane in plan.sailed_lanes:
            assert lane.start is not None and lane.end is not None
            lon, lat = to_ll.transform([lane.start[0], lane.end[0]], [lane.start[1], lane.end[1]])
            az, _, _ = GEOD.inv(lon[0], lat[0], lon[1], lat[1])
            worst = max(worst, axial_difference(az % 360.0, angle))
        return worst

    plan = parallel_track(dalian.area_local, dalian.world, SweepParams(spacing_m=283.0, angle_deg=angle, grid_north_deg=gn))
    assert len(plan.sailed_lanes) > 10
    assert true_error(plan) < 0.2
    assert axial_difference(plan.bearing_deg, angle) < 1e-6
    assert plan.grid_bearing_deg == pytest.approx((plan.bearing_deg + gn) % 360.0, abs=1e-6)
    # Without the convergence the lanes are off by it: the check above can fail.
    naive = parallel_track(dalian.area_local, dalian.world, SweepParams(spacing_m=283.0, angle_deg=angle))
    assert true_error(naive) > 0.5
    if angle == 0.0:
        for lane in plan.sailed_lanes:
            assert lane.start is not None and lane.end is not None
            lon, _ = to_ll.transform([lane.start[0], lane.end[0]], [lane.start[1], lane.end[1]])
            assert abs(lon[0] - lon[1]) < 5e-5  # about 4 m over lanes of kilometres


# ---------------------------------------------------------------- commence search point


@pytest.mark.parametrize("start", [(2100.0, -40.0), (-30.0, 950.0), (1000.0, 460.0), (1990.0, 610.0), (10.0, 90.0)])
def test_commence_search_point_is_the_lane_end_nearest_the_start(start: XY, tiny_world) -> None:  # type: ignore[no-untyped-def]
    plan = parallel_track(RECT, rect_world(tiny_world), SweepParams(spacing_m=S_RECT, start=start))
    ends = [p for lane in plan.sailed_lanes for p in lane_ends(lane)]
    nearest = min(math.dist(start, p) for p in ends)
    assert plan.csp is not None
    assert math.dist(start, plan.csp) == pytest.approx(nearest, abs=1e-9)
    assert plan.lanes[0].start == plan.csp
    first = plan.legs[0]
    assert first.kind == "transit" and first.start == start and first.end == plan.csp
    assert plan.legs[1].kind == "lane" and plan.legs[1].start == plan.csp


def test_commence_search_point_on_dalian(dalian: LoadedWorld) -> None:
    gn = convergence(dalian)
    bounds = dalian.area_local.bounds
    for start in [(bounds[2] + 300.0, bounds[1] - 200.0), (bounds[0] + 1500.0, bounds[3] + 100.0)]:
        plan = parallel_track(dalian.area_local, dalian.world, SweepParams(spacing_m=283.0, start=start, grid_north_deg=gn))
        ends = [p for lane in plan.sailed_lanes for p in lane_ends(lane)]
        assert plan.csp is not None
        assert math.dist(start, plan.csp) == pytest.approx(min(math.dist(start, p) for p in ends), abs=1e-9)
        assert plan.lanes[0].start == plan.csp


# ---------------------------------------------------------------- order


def island_world(tiny_world: Callable[..., GridWorld]) -> GridWorld:
    # 100 m by 60 m across the middle lane (y = 400).
    return rect_world(tiny_world, [box(950.0, 370.0, 1050.0, 430.0)])


@pytest.mark.parametrize("case", ["rectangle", "island", "dalian", "dalian-angle-0", "dalian-start"])
def test_boustrophedon(case: str, tiny_world, dalian: LoadedWorld) -> None:  # type: ignore[no-untyped-def]
    if case == "rectangle":
        plan = parallel_track(RECT, rect_world(tiny_world), SweepParams(spacing_m=S_RECT))
    elif case == "island":
        plan = parallel_track(RECT, island_world(tiny_world), SweepParams(spacing_m=S_RECT))
    else:
        gn = convergence(dalian)
        b = dalian.area_local.bounds
        params = SweepParams(
            spacing_m=283.0,
            angle_deg=0.0 if case == "dalian-angle-0" else None,
            start=(b[2], b[1]) if case == "dalian-start" else None,
            grid_north_deg=gn,
        )
        plan = parallel_track(dalian.area_local, dalian.world, params)
    sailed = plan.sailed_lanes
    pairs = 0
    for one, two in zip(sailed, sailed[1:]):
        if abs(one.line - two.line) != 1:
            continue
        assert one.start and one.end and two.start and two.end
        d1, d2 = direction(one.start, one.end), direction(two.start, two.end)
        assert float(np.dot(d1, d2)) == pytest.approx(-1.0, abs=1e-9), (one.number, two.number)
        # And the next lane begins at the end where the last one finished.
        assert math.dist(one.end, two.start) < math.dist(one.end, two.end)
        pairs += 1
    assert pairs >= len(sailed) - 3
    # Legs: (a transit from the launch position,) lane, transit, lane, ... each transit
    # joining one lane's end to the next lane's start.
    legs = list(plan.legs)
    if legs[0].kind == "transit":
        assert legs[0].end == plan.csp
        legs = legs[1:]
    assert [leg.kind for leg in legs] == ["lane", "transit"] * (len(sailed) - 1) + ["lane"]
    for k, lane in enumerate(sailed):
        leg = legs[2 * k]
        assert (leg.lane, leg.start, leg.end) == (lane.number, lane.start, lane.end)
        if k:
            assert (legs[2 * k - 1].start, legs[2 * k - 1].end) == (sailed[k - 1].end, lane.start)


# ---------------------------------------------------------------- trimming


def peninsula_world(tiny_world: Callable[..., GridWorld]) -> GridWorld:
    # 20 m wide, from beyond the grid's south edge to 650 m north: across lanes 100, 200 and 400 m.
    return rect_world(tiny_world, [box(990.0, -100.0, 1010.0, 650.0)])


def lake_world(tiny_world: Callable[..., GridWorld]) -> GridWorld:
    # An island ring across the whole area, its lake under the 600 m lane; the sea goes round
    # it in the grid's margin, west and east.
    ring = Polygon(
        [(-20.0, 500.0), (2020.0, 500.0), (2020.0, 700.0), (-20.0, 700.0)],
        [[(10.0, 540.0), (1990.0, 540.0), (1990.0, 660.0), (10.0, 660.0)]],
    )
    # And a causeway along the 200 m lane, all land.
    causeway = box(-20.0, 180.0, 2020.0, 220.0)
    return rect_world(tiny_world, [ring, causeway])


@pytest.mark.parametrize("case", ["rectangle", "island", "peninsula", "lake", "dalian", "dalian-angle-0"])
def test_sailed_lanes_begin_and_end_in_navigable_water(case: str, tiny_world, dalian: LoadedWorld) -> None:  # type: ignore[no-untyped-def]
    if case.startswith("dalian"):
        world, area, spacing = dalian.world, dalian.area_local, 283.0
        params = SweepParams(spacing_m=spacing, angle_deg=0.0 if case == "dalian-angle-0" else None, grid_north_deg=convergence(dalian))
    else:
        make = {"rectangle": rect_world, "island": island_world, "peninsula": peninsula_world, "lake": lake_world}[case]
        world, area, params = make(tiny_world), RECT, SweepParams(spacing_m=S_RECT)
    plan = parallel_track(area, world, params)
    assert plan.sailed_lanes
    for lane in plan.sailed_lanes:
        assert lane.start is not None and lane.end is not None
        assert in_mask(world, world.navigable, lane.start), (lane.number, lane.start)
        assert in_mask(world, world.navigable, lane.end), (lane.number, lane.end)
        # On the lane's clipped line, inside it.
        clipped = LineString([lane.clipped_start, lane.clipped_end])
        assert clipped.distance(LineString([lane.start, lane.end])) < 1e-6
        assert clipped.buffer(1e-6).contains(LineString([lane.start, lane.end]))
    # Lanes are numbered in sailing order, skipped ones last.
    assert [lane.number for lane in plan.lanes] == list(range(1, len(plan.lanes) + 1))
    flags = [lane.skipped is not None for lane in plan.lanes]
    assert flags == sorted(flags)


def test_cut_off_water_and_land_lanes_are_skipped_with_their_reason(tiny_world) -> None:  # type: ignore[no-untyped-def]
    world = lake_world(tiny_world)
    # The lake is water, but not reachable: the ring cuts it off.
    assert in_mask(world, world.free, (1000.0, 600.0)) and not in_mask(world, world.sea, (1000.0, 600.0))
    plan = parallel_track(RECT, world, SweepParams(spacing_m=S_RECT))
    by_y = {round(lane.clipped_start[1]): lane for lane in plan.lanes}
    assert sorted(by_y) == [100, 200, 400, 600, 800]
    lake = by_y[600]
    assert lake.skipped is not None and "unreachable" in lake.skipped and "cut off" in lake.skipped
    assert lake.start is None and lake.end is None and lake.length_m == 0.0
    land = by_y[200]
    assert land.skipped is not None and "on land" in land.skipped
    for y in (100, 400, 800):
        assert by_y[y].skipped is None and by_y[y].length_m == pytest.approx(2000.0)
    skipped = [lane for lane in plan.lanes if lane.skipped is not None]
    assert {lane.line for lane in skipped} == {lake.line, land.line}
    # Skipped lanes are not sailed: no leg on their lines.
    assert {leg.lane for leg in plan.legs if leg.kind == "lane"} == {lane.number for lane in plan.sailed_lanes}


def test_small_island_stays_in_its_lane(tiny_world) -> None:  # type: ignore[no-untyped-def]
    world = island_world(tiny_world)
    assert not in_mask(world, world.free, (1000.0, 400.0))
    plan = parallel_track(RECT, world, SweepParams(spacing_m=S_RECT))
    assert plan.bridged >= 1
    assert plan.split == 0
    on_line = [lane for lane in plan.lanes if abs(lane_ends(lane)[0][1] - 400.0) < 1e-3]
    assert len(on_line) == 1
    lane = on_line[0]
    assert lane.skipped is None
    # One lane over the whole width, island and all: the vehicle meets it and goes round.
    assert sorted(p[0] for p in lane_ends(lane)) == pytest.approx([0.0, 2000.0])
    assert len(plan.lanes) == 5


def test_long_peninsula_splits_the_lanes_it_crosses(tiny_world) -> None:  # type: ignore[no-untyped-def]
    world = peninsula_world(tiny_world)
    plan = parallel_track(RECT, world, SweepParams(spacing_m=S_RECT))
    assert plan.split > 0
    lanes_on: dict[int, list[Lane]] = {}
    for lane in plan.lanes:
        lanes_on.setdefault(round(lane_ends(lane)[0][1]), []).append(lane)
    # The lanes at 100, 200 and 400 m cross the peninsula's long body: each is split in two,
    # one part on each side, and no part crosses the land.
    for y in (100, 200, 400):
        parts = lanes_on[y]
        assert len(parts) == 2, y
        spans = sorted(sorted(p[0] for p in lane_ends(part)) for part in parts)
        west, east = spans
        assert west[0] == pytest.approx(0.0) and east[1] == pytest.approx(2000.0)
        assert 970.0 <= west[1] < 990.0 and 1010.0 < east[0] <= 1030.0
    assert plan.split == 3
    # The 600 m lane passes 50 m short of its tip: a short way round, kept whole.
    assert len(lanes_on[600]) == 1 and len(lanes_on[800]) == 1
    assert plan.bridged == 1
    assert sorted(p[0] for p in lane_ends(lanes_on[600][0])) == pytest.approx([0.0, 2000.0])


def test_every_lane_line_is_sailed_or_reported(tiny_world) -> None:  # type: ignore[no-untyped-def]
    # A land bar along the 400 m lane, pierced by a 30 m channel that joins the sea on both
    # sides: at a 5 m safety distance, kept at every point of a cell, one 5 m cell of the
    # channel is navigable.
    bar = box(-20.0, 380.0, 2020.0, 420.0).difference(box(1000.0, 370.0, 1030.0, 430.0))
    world = rect_world(tiny_world, [bar])
    assert in_mask(world, world.navigable, (1012.5, 400.0))
    assert not in_mask(world, world.navigable, (1007.5, 400.0))
    plan = parallel_track(RECT, world, SweepParams(spacing_m=S_RECT))
    lines = {lane.line for lane in plan.lanes}
    assert lines == set(range(1, len(lane_offsets(900.0, S_RECT)) + 1))
