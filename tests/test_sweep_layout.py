"""The chart-aware layout: stretches, cells and the tour on hand-made worlds whose answer is known, and on the bay."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import shapely
from shapely.geometry import LineString, box

from usvplan.coverage import CoverageMeter
from usvplan.errors import PlanningError
from usvplan.fill import gap_targets
from usvplan.forked import fork_available
from usvplan.geometry import as_points, length
from usvplan.grid.dilate import near_within, turnable
from usvplan.grid.follow import FollowGrid
from usvplan.grid.paths import PathFinder
from usvplan.io.inputs import LoadedWorld
from usvplan.mission import MissionParams
from usvplan.pipeline import plan_mission
from usvplan.report import mission_warnings
from usvplan.sweep import SweepParams, cell_layout, layout, through
from usvplan.sweep.cells import decompose, stretches
from usvplan.sweep.frame import frame_for
from usvplan.sweep.layout import _percent_of

from .conftest import patch_of, single_threaded

AREA = box(0.0, 0.0, 1000.0, 600.0)
ISLAND = box(450.0, 250.0, 550.0, 350.0)
S = 100.0
# Lanes along x (course 090 on a grid whose north is true north): lines at y = 50, 150, ..., 550.
PARAMS = SweepParams(spacing_m=S, angle_deg=90.0)


def world_of(tiny_world, obstacles):  # type: ignore[no-untyped-def]
    return tiny_world(area=AREA, obstacles=obstacles, resolution=5.0, margin=120.0, safety=5.0)


def lines_of(world):  # type: ignore[no-untyped-def]
    frame = frame_for(AREA, PARAMS)
    finder = PathFinder(FollowGrid(world.spec, world.navigable))
    return frame, finder, stretches(world, frame, finder, S)


def route_length(plan) -> float:  # type: ignore[no-untyped-def]
    return float(sum(math.dist(leg.start, leg.end) for leg in plan.legs))


def test_an_open_rectangle_is_one_boustrophedon_of_known_length(tiny_world) -> None:  # type: ignore[no-untyped-def]
    world = world_of(tiny_world, [])
    frame, _, lines = lines_of(world)
    assert [len(line) for line in lines] == [1] * 6
    plan = cell_layout(AREA, world, PARAMS)
    # Six lanes of the area's whole length and five turns of S: the optimum, by hand.
    lanes = sum(st.t1 - st.t0 for line in lines for st in line)
    assert lanes == pytest.approx(6 * 1000.0, abs=1e-3)
    assert route_length(plan) == pytest.approx(lanes + 5 * S, abs=1e-3)
    assert plan.cells == 1 and len(plan.lanes) == 6
    assert {leg.kind for leg in plan.legs} == {"lane", "turn"}
    # Lanes alternate direction, line after line.
    ys = [round(lane.start[1]) for lane in plan.lanes]  # type: ignore[index]
    assert ys == sorted(ys) or ys == sorted(ys, reverse=True)


def test_an_island_cuts_two_lines_into_four_cells(tiny_world) -> None:  # type: ignore[no-untyped-def]
    world = world_of(tiny_world, [ISLAND])
    frame, finder, lines = lines_of(world)
    # The island spans y 250..350: the lines at 250 and 350 are cut in two, the others not.
    assert [len(line) for line in lines] == [1, 1, 2, 2, 1, 1]
    for line in lines[2:4]:
        left, right = line
        assert left.t1 < 450.0 - 5.0 and right.t0 > 550.0 + 5.0
    cells = decompose(lines, frame, finder, S)
    # Boustrophedon cells: below the island, left of it, right of it, above it.
    assert sorted(c.lanes for c in cells) == [2, 2, 2, 2]
    assert len(cells) == 4


def test_the_tour_round_an_island_is_within_the_hand_optimum(tiny_world) -> None:  # type: ignore[no-untyped-def]
    world = world_of(tiny_world, [ISLAND])
    _, _, lines = lines_of(world)
    lanes = sum(st.t1 - st.t0 for line in lines for st in line)
    plan = cell_layout(AREA, world, PARAMS, gaps=False)
    # By hand: lines 1, 2, 3 left, 4 left, 5 across, down to 4 right and 3 right, then up 300 m to
    # line 6: six turns of S and one transit of 3 S. Each of the 8 stretches once, every way at least S.
    assert lanes + 7 * S - 1e-6 <= route_length(plan) <= lanes + 9 * S + 1.0
    assert len(plan.lanes) == 8
    nav = FollowGrid(world.spec, world.navigable)
    assert all(nav.clear(leg.start, leg.end) for leg in plan.legs)
    for a, b in zip(plan.legs[:-1], plan.legs[1:]):
        assert a.end == b.start


def test_the_layout_keeps_its_distance_from_the_true_island(tiny_world) -> None:  # type: ignore[no-untyped-def]
    world = world_of(tiny_world, [ISLAND])
    plan = cell_layout(AREA, world, PARAMS)
    route = LineString([plan.legs[0].start] + [leg.end for leg in plan.legs])
    assert route.distance(ISLAND) >= 5.0 - 1e-6


def test_the_bay_is_searched_near_its_lower_bound_without_meeting_the_chart(dalian: LoadedWorld) -> None:
    m = plan_mission(dalian.world, dalian.area_local, MissionParams(sweep=SweepParams(spacing_m=283.0)))
    assert m.plan.layout == "cells"
    assert m.coverage.percent >= 99.0
    # Charted land is gone round by the plan: the avoider meets nothing.
    assert m.metrics.hit_points == 0
    # Clearance to the chart's own geometry, recomputed here.
    land = shapely.union_all(list(dalian.world.obstacles.polygons) + list(dalian.world.obstacles.walls))
    assert LineString(m.route).distance(land) >= 20.0 - 1e-6
    bound = m.coverage.reachable_water_m2 / 283.0
    assert m.metrics.length_m <= 1.12 * bound
    assert m.metrics.length_m >= bound * 0.98
    # Turns, transits, lanes, gap visits: the plan's legs add up to about the route (smoothing cuts corners).
    planned = sum(m.plan.length_by_kind().values())
    assert m.metrics.length_m == pytest.approx(planned, rel=0.02)
    # Whole-area lanes on the same world: longer, and the avoider meets the islets.
    lanes = plan_mission(dalian.world, dalian.area_local, MissionParams(sweep=SweepParams(spacing_m=283.0, layout="lanes")))
    assert lanes.metrics.hit_points > 0
    assert lanes.metrics.length_m > m.metrics.length_m
    assert np.isfinite(m.metrics.clearance.min_m) and m.metrics.clearance.min_m >= 20.0 - 1e-6
    assert length(m.route) == pytest.approx(m.metrics.length_m)


def test_gap_rounds_go_on_until_the_laid_route_searches_the_aim(dalian: LoadedWorld, monkeypatch: pytest.MonkeyPatch) -> None:
    import usvplan.sweep.layout as layout

    params = SweepParams(spacing_m=283.0, angle_deg=0.0)
    monkeypatch.setattr(layout, "GAP_ROUNDS", 0)
    monkeypatch.setattr(layout, "GAP_AIM_PCT", 0.0)
    bare = cell_layout(dalian.area_local, dalian.world, params, 141.5)
    monkeypatch.setattr(layout, "GAP_AIM_PCT", 99.5)
    aimed = cell_layout(dalian.area_local, dalian.world, params, 141.5)
    assert bare.planned_coverage_pct is not None and aimed.planned_coverage_pct is not None
    # Lanes alone miss the aim; the rounds of gap points reach it, and cost length.
    assert bare.planned_coverage_pct < 99.5 <= aimed.planned_coverage_pct
    assert route_length(aimed) > route_length(bare)
    assert not any(leg.kind == "fill" for leg in bare.legs) and any(leg.kind == "fill" for leg in aimed.legs)


def test_late_gap_rounds_take_smaller_patches(dalian: LoadedWorld, monkeypatch: pytest.MonkeyPatch) -> None:
    import usvplan.sweep.layout as layout

    params = SweepParams(spacing_m=283.0, angle_deg=0.0)
    # Every round a late one, and never at the aim: the rounds differ only in the patches they take.
    monkeypatch.setattr(layout, "GAP_ROUNDS", 0)
    monkeypatch.setattr(layout, "GAP_AIM_PCT", 100.0)
    late = layout.LATE_PATCH_RADII2
    got = {}
    for share in (0.25, late):
        monkeypatch.setattr(layout, "LATE_PATCH_RADII2", share)
        plan = cell_layout(dalian.area_local, dalian.world, params, 141.5)
        assert plan.planned_coverage_pct is not None
        got[share] = (sum(leg.kind == "fill" for leg in plan.legs), plan.planned_coverage_pct)
    coarse, fine = got[0.25], got[late]
    # Smaller patches: more of them visited, more of the water searched.
    assert fine[0] > coarse[0]
    assert fine[1] > coarse[1]


def _sailed_pct(plan, world, as_sailed) -> float:  # type: ignore[no-untyped-def]
    """The share of the footprint's water (S/2 from the navigable water) that the plan searches as sailed, percent."""
    pts = as_points([plan.legs[0].start] + [leg.end for leg in plan.legs])
    target = near_within(world.navigable, world.searchable, 141.5, world.spec.resolution)
    grid = FollowGrid(world.spec, world.navigable, edge_band_m=world.safety_m)
    return CoverageMeter(world, 283.0, 141.5, "swath", target=target, sweep_width_m=283.0).add(as_sailed(pts, grid)[0]).percent


def test_floor_rounds_visit_what_the_route_as_sailed_leaves(dalian: LoadedWorld, monkeypatch: pytest.MonkeyPatch) -> None:
    from usvplan.pipeline import _as_sailed

    mission = MissionParams(sweep=SweepParams(spacing_m=283.0, angle_deg=0.0))
    params, smoothed = mission.layout_sweep, _as_sailed(mission, dalian.world)
    assert smoothed is not None
    # No gap rounds on the route as laid: what is visited is for the route as sailed alone.
    monkeypatch.setattr(layout, "GAP_ROUNDS", 0)
    monkeypatch.setattr(layout, "GAP_AIM_PCT", 0.0)
    bare = cell_layout(dalian.area_local, dalian.world, params, 141.5)
    monkeypatch.setattr(layout, "SAILED_FLOOR_PCT", 0.0)
    kept = cell_layout(dalian.area_local, dalian.world, params, 141.5, as_sailed=smoothed)
    # A floor the route keeps changes nothing.
    assert [(leg.kind, leg.start, leg.end) for leg in kept.legs] == [(leg.kind, leg.start, leg.end) for leg in bare.legs]
    monkeypatch.setattr(layout, "SAILED_FLOOR_PCT", 100.0)
    floored = cell_layout(dalian.area_local, dalian.world, params, 141.5, as_sailed=smoothed)
    before, after = _sailed_pct(bare, dalian.world, smoothed), _sailed_pct(floored, dalian.world, smoothed)
    assert not any(leg.kind == "fill" for leg in bare.legs) and any(leg.kind == "fill" for leg in floored.legs)
    # The visits are for the route as sailed: it searches more (0.48 of a point; the floor's points where a
    # vehicle of the radius would stray near land are left out again), and its laid route is no shorter.
    assert after > before + 0.25
    assert route_length(floored) > route_length(bare)


def test_no_gap_point_is_visited_where_a_vehicle_of_the_radius_strays_near_land(dalian: LoadedWorld, monkeypatch: pytest.MonkeyPatch) -> None:
    # The route as sailed, with every vertex of the laid route called a place where the vehicle strays
    # nearer land than the safety distance: no gap point is kept, though the floor asks for them.
    mission = MissionParams(sweep=SweepParams(spacing_m=283.0, angle_deg=0.0))
    params = mission.layout_sweep
    assert params.turn_radius_m is not None

    def calm(points, grid):  # type: ignore[no-untyped-def]
        return points, (), ()

    def stray(points, grid):  # type: ignore[no-untyped-def]
        return points, (), tuple((float(x), float(y)) for x, y in points)

    kept = cell_layout(dalian.area_local, dalian.world, params, 141.5, as_sailed=calm)
    dropped = cell_layout(dalian.area_local, dalian.world, params, 141.5, as_sailed=stray)
    assert any(leg.kind == "fill" for leg in kept.legs)
    assert not any(leg.kind == "fill" for leg in dropped.legs)
    assert route_length(dropped) < route_length(kept)
    # What is left out is counted, and the report's warning of the missed water says why.
    assert kept.left_out == 0 < dropped.left_out
    import usvplan.pipeline

    monkeypatch.setattr(usvplan.pipeline, "_as_sailed", lambda params, world: stray)
    m = plan_mission(dalian.world, dalian.area_local, mission)
    assert m.plan.left_out == dropped.left_out
    missed = [w for w in mission_warnings(m) if "is not searched by the route" in w]
    assert len(missed) == 1 and f"; {dropped.left_out} gap visit(s) or short lane(s) left out" in missed[0]


@pytest.mark.skipif(not fork_available(), reason="forking needs two cores and the fork start method")
@single_threaded
def test_directions_laid_side_by_side_give_the_sequential_route(tiny_world, monkeypatch: pytest.MonkeyPatch) -> None:  # type: ignore[no-untyped-def]
    import os

    import usvplan.forked as forked
    import usvplan.sweep.layout as layout

    world = world_of(tiny_world, [ISLAND])
    # No direction given: the fewest-lanes one and the best of the others are both laid.
    params = SweepParams(spacing_m=S)
    pids: list[int] = []
    lay = layout._lay

    def laying(*args, **kwargs):  # type: ignore[no-untyped-def]
        pids.append(os.getpid())
        return lay(*args, **kwargs)

    monkeypatch.setattr(layout, "_lay", laying)
    assert forked.can_fork()
    side = cell_layout(AREA, world, params)
    # The child's call is not seen here: only this process's direction.
    assert pids == [os.getpid()]
    monkeypatch.setattr(forked, "can_fork", lambda: False)
    alone = cell_layout(AREA, world, params)
    assert len(pids) == 3
    assert [(leg.kind, leg.start, leg.end) for leg in side.legs] == [(leg.kind, leg.start, leg.end) for leg in alone.legs]


def test_a_direction_longer_than_one_laid_in_full_is_stopped_without_changing_the_route(  # type: ignore[no-untyped-def]
    tiny_world, monkeypatch: pytest.MonkeyPatch
) -> None:
    import usvplan.forked as forked

    # Two islands across the long lanes: the lanes along y (10 of them, 0 deg) are laid after those
    # along x (the fewest lanes) and are longer from their first tour on.
    world = world_of(tiny_world, [box(300.0, 100.0, 330.0, 500.0), box(650.0, 100.0, 680.0, 500.0)])
    params = SweepParams(spacing_m=S)
    # One after the other, so that the first is laid in full before the second.
    monkeypatch.setattr(forked, "can_fork", lambda: False)
    laid: list[float | None] = []
    lay = layout._lay

    def laying(*args, **kwargs):  # type: ignore[no-untyped-def]
        one = lay(*args, **kwargs)
        laid.append(None if one is None else one.length_m)
        return one

    monkeypatch.setattr(layout, "_lay", laying)
    stopped = cell_layout(AREA, world, params)
    margin = layout.ABANDON_MARGIN
    monkeypatch.setattr(layout, "ABANDON_MARGIN", math.inf)
    full = cell_layout(AREA, world, params)
    first, second, first_again, second_in_full = laid
    assert first is not None and second is None
    assert first_again == first and second_in_full is not None
    assert second_in_full > (1.0 + margin) * first
    assert [(leg.kind, leg.start, leg.end) for leg in stopped.legs] == [(leg.kind, leg.start, leg.end) for leg in full.legs]


# Land over the east of the area, with a dead-end creek 34 m wide along the lane line y = 350: a few
# cells of navigable water at safety 5 m, where a vehicle turning on 15 m cannot turn back.
CREEK_LAND = box(600.0, -50.0, 1050.0, 650.0).difference(box(590.0, 333.0, 900.0, 367.0))
TURN_R = 15.0


def _ends_in_the_creek(plan) -> list[tuple[float, float]]:  # type: ignore[no-untyped-def]
    return [p for leg in plan.legs for p in (leg.start, leg.end) if p[0] > 640.0 and 330.0 < p[1] < 370.0]


def test_lanes_end_and_gap_points_lie_where_the_vehicle_can_turn_back(tiny_world) -> None:  # type: ignore[no-untyped-def]
    world = world_of(tiny_world, [CREEK_LAND])
    turn = turnable(world.navigable, TURN_R, world.spec.resolution)
    # The creek is navigable but too narrow to turn in; the open water is not.
    assert world.navigable[world.spec.rowcol(np.array([800.0]), np.array([350.0]))].all()
    assert not turn[world.spec.rowcol(np.array([800.0]), np.array([350.0]))].any()
    assert turn[world.spec.rowcol(np.array([300.0]), np.array([300.0]))].all()
    plan = cell_layout(AREA, world, dataclasses.replace(PARAMS, turn_radius_m=TURN_R))
    for lane in plan.lanes:
        assert lane.start is not None and lane.end is not None
        for p in (lane.start, lane.end):
            assert turn[world.spec.rowcol(np.array([p[0]]), np.array([p[1]]))].all()
    assert _ends_in_the_creek(plan) == []
    # The creek beyond the footprint (S/2 = 50 m) of its mouth is reported, about 250 m of its 34 m.
    assert 0.5 * 250.0 * 34.0 < plan.narrow_m2 < 1.5 * 250.0 * 34.0
    # A vehicle that turns on the spot is sent up the creek (and its lane there turns back at its end).
    pivot = cell_layout(AREA, world, PARAMS)
    assert max(p[0] for p in _ends_in_the_creek(pivot)) > 850.0
    assert pivot.narrow_m2 == 0.0


def test_a_patch_is_searched_as_far_as_the_footprint_reaches(tiny_world) -> None:  # type: ignore[no-untyped-def]
    # The creek ends in a pool, the patch's deepest water, far beyond the footprint from the mouth.
    land = box(600.0, -50.0, 1050.0, 650.0).difference(box(590.0, 333.0, 900.0, 367.0).union(box(840.0, 290.0, 900.0, 410.0)))
    world = world_of(tiny_world, [land])
    spec = world.spec
    rows, cols = np.nonzero(world.searchable)
    x, _ = spec.xy(rows, cols)
    missed = np.zeros_like(world.searchable)
    missed[rows[x > 600.0], cols[x > 600.0]] = True
    patch = patch_of(missed)
    # The vehicle may be only west of x = 620, the creek's mouth.
    reach = world.navigable & (spec.xy(*np.indices(world.navigable.shape))[0] < 620.0)
    points = gap_targets(world, reach, [patch], 50.0, 100.0, (0.0, 0.0))
    # The pool lies 220 m beyond the footprint; the creek's first 50 m are searched from the mouth.
    assert points and all(p[0] < 620.0 for p in points)


def test_the_gap_rounds_aim_is_measured_on_the_water_gap_points_can_search(tiny_world) -> None:  # type: ignore[no-untyped-def]
    world = world_of(tiny_world, [CREEK_LAND])
    res = world.spec.resolution
    radius = S / 2.0
    target = near_within(world.navigable, world.searchable, radius, res)
    aim = near_within(turnable(world.navigable, TURN_R, res), target, radius, res)
    # The creek beyond its mouth's footprint is water to search that no gap point can.
    assert np.count_nonzero(target & ~aim) * world.spec.cell_area_m2 > 0.5 * 250.0 * 34.0
    # One lane along the creek's line, stopping at its mouth, leaves most of the creek beyond the footprint unsearched.
    meter = CoverageMeter(world, 2.0 * radius, radius, "swath", target=target, sweep_width_m=2.0 * radius)
    cov = meter.add(np.array([[0.0, 350.0], [600.0, 350.0]]))
    searched = cov.covered
    assert np.count_nonzero(searched & target & ~aim) < 0.5 * np.count_nonzero(target & ~aim)
    expected = 100.0 * np.count_nonzero(searched & aim) / np.count_nonzero(aim)
    assert _percent_of(cov, aim) == pytest.approx(expected)
    assert _percent_of(cov, None) == pytest.approx(cov.percent)
    # Of the aim water the lane searches a larger share than of all the target: the creek counts in the latter only.
    assert _percent_of(cov, aim) > cov.percent


# A river 80 m wide winding through the area from west to east: 70 m of navigable water at safety 5 m.
RIVER = LineString([(-200.0, 300.0), (300.0, 300.0), (500.0, 150.0), (700.0, 450.0), (1200.0, 300.0)]).buffer(40.0)
RIVER_LAND = box(-200.0, -200.0, 1200.0, 800.0).difference(RIVER)
#: No U-turn of this radius fits in the river.
RIVER_TURN_R = 40.0


def test_a_river_narrower_than_a_u_turn_is_searched_in_one_pass_through_it(tiny_world) -> None:  # type: ignore[no-untyped-def]
    world = world_of(tiny_world, [RIVER_LAND])
    assert world.navigable.any() and not turnable(world.navigable, RIVER_TURN_R, world.spec.resolution).any()
    m = plan_mission(world, AREA, MissionParams(sweep=PARAMS, turn_radius_m=RIVER_TURN_R))
    assert m.plan.one_pass
    # In at the west edge, out at the east, never turning back; the direction asked for (course 090) gives way to the river's.
    assert min(m.route[0][0], m.route[-1][0]) < 0.0 and max(m.route[0][0], m.route[-1][0]) > 1000.0
    assert not through.turns_back(m.route)
    assert m.coverage.percent >= 99.0
    assert LineString(m.route).distance(RIVER_LAND) >= 5.0 - 1e-6
    assert any("one pass through the area that never turns back" in w for w in mission_warnings(m))
    # A vehicle that pivots is laid lanes as anywhere else.
    assert not plan_mission(world, AREA, MissionParams(sweep=PARAMS, turn_radius_m=RIVER_TURN_R, turns_on_the_spot=True)).plan.one_pass
    # Launched in the river, it sails out of the area the way that searches more of it, and the rest is missed.
    launched = plan_mission(world, AREA, MissionParams(sweep=dataclasses.replace(PARAMS, start=(500.0, 150.0)), turn_radius_m=RIVER_TURN_R))
    assert launched.plan.one_pass and math.dist(launched.route[0], (500.0, 150.0)) < 10.0
    assert launched.route[-1][0] < 0.0 or launched.route[-1][0] > 1000.0
    assert not through.turns_back(launched.route)
    assert 40.0 < launched.coverage.percent < 80.0
    # A wreck across the river that no chart shows cuts it: the water beyond is out of reach, and the report says why.
    wreck = shapely.Point(500.0, 150.0).buffer(45.0)
    cut = plan_mission(world, AREA, MissionParams(sweep=PARAMS, turn_radius_m=RIVER_TURN_R), unknown=wreck)
    assert cut.plan.one_pass and cut.coverage.out_of_reach_m2 > 0.2 * m.coverage.reachable_water_m2
    assert any("cut off by obstacles on no chart (--unknown)" in w for w in mission_warnings(cut))
    assert not any("on no chart" in w for w in mission_warnings(m))


def test_a_river_with_room_to_turn_in_one_pool_only_is_searched_in_one_pass_too(tiny_world, monkeypatch: pytest.MonkeyPatch) -> None:  # type: ignore[no-untyped-def]
    # A pool 130 m across on the river at x = 400: the only water where a U-turn of the radius fits.
    world = world_of(tiny_world, [RIVER_LAND.difference(shapely.Point(400.0, 225.0).buffer(65.0))])
    turn = turnable(world.navigable, RIVER_TURN_R, world.spec.resolution)
    assert turn.any()
    x, _ = world.spec.xy(*np.nonzero(turn))
    assert (abs(x - 400.0) < 150.0).all()
    # Lanes ending in the pool alone would search it and the river near it; one pass searches the whole river.
    m = plan_mission(world, AREA, MissionParams(sweep=PARAMS, turn_radius_m=RIVER_TURN_R))
    assert m.plan.one_pass and m.coverage.percent >= 99.0
    assert not through.turns_back(m.route)
    # The lanes' own plan, never set against the pass, searches much less: the river far from the pool is up channels too narrow.
    below = layout.ONE_PASS_BELOW_PCT
    monkeypatch.setattr(layout, "ONE_PASS_BELOW_PCT", 0.0)
    laid = cell_layout(AREA, world, dataclasses.replace(PARAMS, turn_radius_m=RIVER_TURN_R))
    assert not laid.one_pass and laid.narrow_m2 > 0.0
    assert laid.planned_coverage_pct is not None and m.plan.planned_coverage_pct is not None
    assert laid.planned_coverage_pct < 0.5 * m.plan.planned_coverage_pct and laid.planned_coverage_pct < below


def test_a_creek_narrower_than_a_u_turn_with_one_way_out_fails_saying_so(tiny_world) -> None:  # type: ignore[no-untyped-def]
    # The creek enters from the west and ends inside the area: a vehicle that cannot turn back would be trapped in it.
    creek = box(-200.0, 285.0, 600.0, 315.0)
    world = world_of(tiny_world, [box(-200.0, -200.0, 1200.0, 800.0).difference(creek)])
    assert world.navigable.any() and not turnable(world.navigable, TURN_R, world.spec.resolution).any()
    along = dataclasses.replace(PARAMS, angle_deg=0.0)
    with pytest.raises(PlanningError, match=r"radius of 15\.0 m can turn back: .* narrower than its U-turn .*--turns-on-the-spot.*; "
                                            r"nor is it searched by one pass through the area"):
        cell_layout(AREA, world, dataclasses.replace(along, turn_radius_m=TURN_R))
    # A vehicle that turns on the spot is laid into the creek.
    assert cell_layout(AREA, world, along).lanes


def test_one_pass_joins_two_openings_of_the_water_on_the_area_edge(tiny_world) -> None:  # type: ignore[no-untyped-def]
    world = world_of(tiny_world, [RIVER_LAND])
    ends = through.openings(world)
    # The river crosses the area's west edge once, on its line at y = 300, and the east edge once, at y = 360.
    west, east = sorted(ends)
    assert len(ends) == 2 and abs(west[0]) < 10.0 and abs(east[0] - 1000.0) < 10.0
    assert abs(west[1] - 300.0) < 10.0 and abs(east[1] - 360.0) < 10.0
    # A corner of 150 degrees or more turns back; one of 120 does not.
    assert through.turns_back(np.array([[0.0, 0.0], [100.0, 0.0], [10.0, 20.0]]))
    assert not through.turns_back(np.array([[0.0, 0.0], [100.0, 0.0], [50.0, 86.0]]))


# A lane line ends in a notch of the coast 30 m deep: the way on to the next line first heads back out of it.
NOTCH_LAND = box(900.0, -200.0, 1200.0, 60.0).union(box(875.0, 60.0, 1200.0, 800.0))


def test_a_lane_is_cut_back_where_the_way_on_turns_back_along_it(tiny_world, monkeypatch: pytest.MonkeyPatch) -> None:  # type: ignore[no-untyped-def]
    world = world_of(tiny_world, [NOTCH_LAND])
    east = dataclasses.replace(PARAMS, start=(0.0, 0.0))
    radius = dataclasses.replace(east, turn_radius_m=TURN_R)

    def first_lane_end(params: SweepParams) -> tuple[float, bool]:
        # The first lane runs east along y = 50 into the notch; the way on leaves it for y = 150, round the notch's corner.
        plan = cell_layout(AREA, world, params)
        first = plan.lanes[0]
        assert first.end is not None and abs(first.end[1] - 50.0) < 1e-3
        out = next(leg for leg in plan.legs if leg.kind != "lane" and math.dist(leg.start, first.end) < 1e-6)
        dx, dy = out.end[0] - out.start[0], out.end[1] - out.start[1]
        return first.end[0], dx / math.hypot(dx, dy) < -0.5

    cut, cut_heads_back = first_lane_end(radius)
    # A vehicle that pivots is not cut: it sails to the notch's end and turns back there.
    assert first_lane_end(east)[1]
    with monkeypatch.context() as m:
        m.setattr(layout, "_cut_turn_backs", lambda parts, grid, max_m: parts)
        whole, whole_heads_back = first_lane_end(radius)
    # Uncut, the lane's way on turns back out of the notch; cut, it leaves level with the corner, at most CUT_RADII radii short.
    assert whole_heads_back and not cut_heads_back
    assert whole - layout.CUT_RADII * TURN_R - 1e-6 <= cut < whole


def test_a_lane_is_not_cut_by_more_than_the_radius_nor_where_the_cut_would_cross_land(tiny_world) -> None:  # type: ignore[no-untyped-def]
    grid = FollowGrid(world_of(tiny_world, []).spec, world_of(tiny_world, []).navigable)
    lane = np.array([[100.0, 300.0], [500.0, 300.0]])
    back = layout._cut_tail(lane, np.array([[500.0, 300.0], [490.0, 305.0], [490.0, 400.0]]), grid, TURN_R)
    assert back is not None
    np.testing.assert_allclose(back[0], [[100.0, 300.0], [490.0, 300.0]])
    np.testing.assert_allclose(back[1], [[490.0, 300.0], [490.0, 305.0], [490.0, 400.0]])
    # 20 m back is more than the radius; a way leaving sideways does not turn back; a cut through the islet is refused.
    assert layout._cut_tail(lane, np.array([[500.0, 300.0], [480.0, 305.0], [480.0, 400.0]]), grid, TURN_R) is None
    # The layout allows CUT_RADII radii: a way that comes level with the lane 20 m back (1.33 radii) is cut to.
    wider = layout._cut_tail(lane, np.array([[500.0, 300.0], [480.0, 305.0], [480.0, 400.0]]), grid, layout.CUT_RADII * TURN_R)
    assert wider is not None
    np.testing.assert_allclose(wider[0], [[100.0, 300.0], [480.0, 300.0]])
    assert layout._cut_tail(lane, np.array([[500.0, 300.0], [499.0, 320.0]]), grid, TURN_R) is None
    islet = world_of(tiny_world, [box(486.0, 306.0, 490.0, 310.0)])
    grid2 = FollowGrid(islet.spec, islet.navigable)
    assert layout._cut_tail(lane, np.array([[500.0, 300.0], [488.0, 315.0], [488.0, 400.0]]), grid2, TURN_R) is None


def test_a_round_extends_the_tour_before_it_and_on_small_tours_keeps_the_shorter_of_that_and_a_fresh_one(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from usvplan.order import TourProblem, best_tour, extend

    rng = np.random.default_rng(3)
    points = rng.uniform(0.0, 5000.0, (41, 2))
    cost = np.hypot(points[:, None, 0] - points[None, :, 0], points[:, None, 1] - points[None, :, 1])
    # Twenty stretches (two ways each) and a start.
    problem = TourProblem(cost, tuple(((2 * c, 2 * c + 1), (2 * c + 1, 2 * c)) for c in range(20)), 40)
    before = [step for step in best_tour(problem).order if step[0] < 17]
    calls: list[str] = []
    monkeypatch.setattr(layout, "best_tour", lambda p: calls.append("fresh") or best_tour(p))
    monkeypatch.setattr(layout, "extend", lambda p, o: calls.append("extend") or extend(p, o))
    # Three more of seventeen: within EXTEND_SHARE.
    assert 3 <= layout.EXTEND_SHARE * 17
    monkeypatch.setattr(layout, "EXTEND_MIN_PIECES", 10)
    assert layout._solved(problem, before) == extend(problem, before) and calls == ["extend"]
    calls.clear()
    monkeypatch.setattr(layout, "EXTEND_MIN_PIECES", 300)
    small = layout._solved(problem, before)
    assert calls == ["extend", "fresh"]
    assert small.cost == min(extend(problem, before).cost, best_tour(problem).cost)
    # A round that adds more than the share, and the first tour, are solved afresh.
    calls.clear()
    assert layout._solved(problem, before[:10]) == best_tour(problem) and calls == ["fresh"]
    calls.clear()
    assert layout._solved(problem, None) == best_tour(problem) and calls == ["fresh"]


def test_the_short_visits_are_the_gap_points_and_the_short_lanes_that_are_pieces_by_themselves() -> None:
    from usvplan.sweep.cells import Stretch

    def lane_piece(st: Stretch, pts: np.ndarray) -> layout._Piece:
        return layout._Piece(entries=(tuple(pts[0]), tuple(pts[-1])), ways=((("lane", st, pts),), (("lane", st, pts[::-1]),)))

    short, long_ = Stretch(line=1, s=0.0, t0=0.0, t1=50.0), Stretch(line=2, s=283.0, t0=0.0, t1=500.0)
    short_pts, long_pts, gap = np.array([[0.0, 0.0], [50.0, 0.0]]), np.array([[0.0, 283.0], [500.0, 283.0]]), np.array([[300.0, 100.0]])
    pieces = [lane_piece(short, short_pts), lane_piece(long_, long_pts),
              layout._Piece(entries=((300.0, 100.0),), ways=((("gap", None, gap),),))]
    parts = [layout.Part("lane", short_pts, stretch=short), layout.Part("way", np.array([[50.0, 0.0], [300.0, 100.0]])),
             layout.Part("point", gap), layout.Part("way", np.array([[300.0, 100.0], [0.0, 283.0]])),
             layout.Part("lane", long_pts, stretch=long_)]
    visits = layout._short_visits(pieces, parts, reach_m=100.0)
    assert [(j, k) for j, k, _ in visits] == [(0, 0), (2, 2)]
    np.testing.assert_allclose(visits[0][2], [25.0, 0.0])
    np.testing.assert_allclose(visits[1][2], [300.0, 100.0])
    # With a reach over the long lane's length, it is one too.
    assert [(j, k) for j, k, _ in layout._short_visits(pieces, parts, reach_m=600.0)] == [(0, 0), (2, 2), (4, 1)]


def test_lane_ends_at_a_slantwise_edge_of_the_area_add_to_the_estimate(tiny_world) -> None:  # type: ignore[no-untyped-def]
    square = box(0.0, 0.0, 1000.0, 1000.0)
    world = tiny_world(area=square, resolution=10.0, margin=120.0, safety=5.0)
    finder = PathFinder(FollowGrid(world.spec, world.navigable))
    got = {}
    for angle in (0.0, 45.0):
        frame = frame_for(square, SweepParams(spacing_m=S, angle_deg=angle))
        lines = stretches(world, frame, finder, S)
        ends = 2 * sum(len(line) for line in lines)
        got[angle] = (layout.edge_estimate(lines, frame, square, S, world.spec.resolution), ends)
    # Square to the edges nothing; at 45 degrees (cot 1) S/4 for each end, all of them at the edges.
    assert got[0.0][0] == pytest.approx(0.0, abs=1e-6)
    estimate, ends = got[45.0]
    assert ends >= 2 * 13
    assert estimate == pytest.approx(0.25 * S * ends, rel=0.03)



def test_a_lane_end_where_the_vehicle_strays_near_land_is_cut_back(tiny_world) -> None:  # type: ignore[no-untyped-def]
    world = world_of(tiny_world, [])
    params = dataclasses.replace(PARAMS, turn_radius_m=TURN_R)

    def calm(points, grid):  # type: ignore[no-untyped-def]
        return points, (), ()

    first = cell_layout(AREA, world, params, as_sailed=calm)
    lane = first.lanes[1]
    assert lane.end is not None and lane.start is not None
    at = lane.end

    def stray(points, grid):  # type: ignore[no-untyped-def]
        # A vehicle of the radius strays near land at that lane's end while the route goes through it.
        near = np.hypot(points[:, 0] - at[0], points[:, 1] - at[1]) < 1.0
        return points, (), ((at[0], at[1]),) if near.any() else ()

    eased = cell_layout(AREA, world, params, as_sailed=stray)
    ends = [p for leg in eased.legs for p in (leg.start, leg.end)]
    assert min(math.dist(p, at) for p in ends) > 1.0
    # The lane ends 1.5 radii short of where it did, on its own line; every other lane end is as it was.
    back = (at[0] - layout.CUT_RADII * TURN_R * np.sign(at[0] - lane.start[0]), at[1])
    assert min(math.dist(p, back) for p in ends) < 1e-6
    before = {p for ln in first.lanes for p in (ln.start, ln.end)} - {at}
    after = {p for ln in eased.lanes for p in (ln.start, ln.end)}
    assert before <= after
    assert route_length(eased) < route_length(first) + 1e-6



def _point_piece(p: tuple[float, float]) -> layout._Piece:
    return layout._Piece(entries=(p,), ways=((("gap", None, np.array([p], dtype=np.float64)),),))


def _lane_piece(a: tuple[float, float], b: tuple[float, float]) -> layout._Piece:
    pts = np.array([a, b], dtype=np.float64)
    return layout._Piece(entries=(a, b), ways=((("lane", None, pts),), (("lane", None, pts[::-1].copy()),)))


def test_a_gap_visit_the_lanes_already_search_is_left_out(tiny_world) -> None:  # type: ignore[no-untyped-def]
    """Two lanes 200 m apart with footprints 100 m either side; one point inside the first lane's band, one in the
    water the short second lane leaves: the first visit is left out, the second kept, and nothing is searched less."""
    world = tiny_world(area=box(0, 0, 1000, 400), resolution=10.0, margin=20.0)
    finder = PathFinder(FollowGrid(world.spec, world.navigable, edge_band_m=world.safety_m))
    tour = layout._Tour(world, finder, (20.0, 100.0), 100.0, world.searchable, None, None, None, None, None)
    inside, needed = (500.0, 160.0), (860.0, 300.0)
    pieces = [_lane_piece((50.0, 100.0), (950.0, 100.0)), _lane_piece((50.0, 300.0), (600.0, 300.0)), _point_piece(inside), _point_piece(needed)]
    now = tour.round(pieces)
    assert [pt for p in now[1] if p.kind == "point" for pt in map(tuple, p.points)] != []
    pruned = layout._unneeded(tour, now)
    points = {tuple(map(float, p.points[0])) for p in pruned[1] if p.kind == "point"}
    assert points == {needed}
    assert len(pruned[0]) == 3 and sorted(k for k, _ in pruned[3]) == [0, 1, 2]
    # One way, each part beginning where the one before ends, shorter by the visit's detour.
    for before, after in zip(pruned[1][:-1], pruned[1][1:]):
        assert math.dist(before.points[-1], after.points[0]) < 1e-9
    assert layout._length(pruned[1]) < layout._length(now[1]) - 50.0
    assert tour.laid_pct(pruned[1]) >= tour.laid_pct(now[1]) - 1e-9
    # Asked again, nothing more to leave out: the round itself.
    assert layout._unneeded(tour, pruned) is pruned



def test_gap_visits_are_left_out_only_for_a_turning_radius_under_a_fifth_of_the_footprints(tiny_world) -> None:  # type: ignore[no-untyped-def]
    """The same lanes and points toured in full: the visit inside a lane's band is left out for a vehicle that pivots
    or turns on 15 m (0.15 of the 100 m footprint), and kept for one that turns on 30 m (0.3), whose arcs the laid route does not show."""
    world = tiny_world(area=box(0, 0, 1000, 400), resolution=10.0, margin=20.0)
    finder = PathFinder(FollowGrid(world.spec, world.navigable, edge_band_m=world.safety_m))
    inside = (500.0, 160.0)
    pieces = [_lane_piece((50.0, 100.0), (950.0, 100.0)), _lane_piece((50.0, 300.0), (600.0, 300.0)), _point_piece(inside)]
    visited = {}
    for turn in (None, 15.0, 30.0):
        got = layout._toured(world, pieces, finder, (20.0, 100.0), 100.0, world.searchable, cut_m=turn)
        assert got is not None
        visited[turn] = {tuple(map(float, p.points[0])) for p in got[0] if p.kind == "point"}
    # The two radii lie either side of the limit, for this footprint.
    assert 15.0 < layout.UNNEEDED_MAX_TURN * 100.0 < 30.0
    assert inside not in visited[None] and inside not in visited[15.0]
    assert inside in visited[30.0]
