"""The fleet's split (usvplan.fleet): shares in proportion to the vehicles' effort, a partition of the area, cuts on the lane lattice."""

from __future__ import annotations

import math

import numpy as np
import pytest
from shapely.geometry import Point, box
from shapely.ops import unary_union

from tests.conftest import WorldFactory
from usvplan.errors import ParameterError, PlanningError
from usvplan.fleet import (
    FleetVehicle,
    assigned,
    check_fleet,
    cut_off_warnings,
    effort_rate_m2_h,
    frame_of,
    reweighted,
    split_water,
    unreachable_water,
    without,
)


def _shares(world, parts) -> list[float]:  # type: ignore[no-untyped-def]
    water = world.navigable & world.area_mask
    counts = [int(np.count_nonzero(world.spec.rasterize(p) & water)) for p in parts]
    return [c / sum(counts) for c in counts]


@pytest.mark.parametrize("weights", [[1, 1], [1, 1, 1, 1], [1, 2, 3], [5, 1, 1, 1, 1, 1, 1, 1]])
def test_the_water_is_shared_in_proportion_to_the_weights(tiny_world: WorldFactory, weights: list[float]) -> None:
    area = box(0, 0, 400, 300)
    world = tiny_world(area, obstacles=[Point(120, 150).buffer(40), box(300, 0, 330, 120)], resolution=2.0, margin=10.0)
    parts = split_water(world.navigable & world.area_mask, world.spec, area, weights, frame_of(area, 0.0, None))
    wanted = [w / sum(weights) for w in weights]
    for got, want in zip(_shares(world, parts), wanted):
        # A cut falls between two cells' coordinates: a column of cells at most.
        assert got == pytest.approx(want, abs=0.02)


def test_the_sub_areas_partition_the_area(tiny_world: WorldFactory) -> None:
    area = Point(200, 150).buffer(140)
    world = tiny_world(area, obstacles=[box(150, 100, 200, 180)], resolution=2.0)
    parts = split_water(world.navigable & world.area_mask, world.spec, area, [1, 1, 1, 1, 1], frame_of(area, 30.0, None))
    assert unary_union(parts).symmetric_difference(area).area < 1e-6 * area.area
    for i in range(len(parts)):
        for j in range(i + 1, len(parts)):
            assert parts[i].intersection(parts[j]).area < 1e-6 * area.area


def test_cuts_along_the_lanes_fall_on_the_lane_lattice(tiny_world: WorldFactory) -> None:
    # Wider across the lanes (north-south lanes, the area 600 m east-west): the cut is along them, on a multiple of S.
    area = box(0, 0, 600, 200)
    world = tiny_world(area, resolution=2.0)
    s = 50.0
    frame = frame_of(area, 0.0, s)
    parts = split_water(world.navigable & world.area_mask, world.spec, area, [1, 2], frame)
    west_edge = parts[1].bounds[0]
    assert west_edge == pytest.approx(parts[0].bounds[2])
    k = west_edge / s
    assert abs(k - round(k)) < 1e-3
    # The lattice costs the shares at most half a lane of water.
    assert _shares(world, parts)[0] == pytest.approx(1 / 3, abs=s / 2 / 600)


def test_a_long_piece_is_cut_across_the_lanes(tiny_world: WorldFactory) -> None:
    # North-south lanes over a tall area: the cut runs east-west, so both pieces stay compact.
    area = box(0, 0, 100, 800)
    world = tiny_world(area, resolution=4.0)
    parts = split_water(world.navigable & world.area_mask, world.spec, area, [1, 1], frame_of(area, 0.0, 25.0))
    heights = [p.bounds[3] - p.bounds[1] for p in parts]
    assert heights == pytest.approx([400, 400], abs=8)


def test_costs_move_the_cut(tiny_world: WorldFactory) -> None:
    # Its cells are now 4/3 against 2/3: equal costs where 4/3 x = (4/3 * 300 + 2/3 * 300) / 2.
    area = box(0, 0, 600, 200)
    world = tiny_world(area, resolution=2.0)
    water = world.navigable & world.area_mask
    halves = [water & world.spec.rasterize(box(-50, -50, 300, 250)), water & world.spec.rasterize(box(300, -50, 650, 250))]
    # The west half took twice the east half's time for the same water.
    cost = reweighted(np.ones(world.spec.shape), halves, [2.0, 1.0])
    parts = split_water(water, world.spec, area, [1, 1], frame_of(area, 0.0, None), cost=cost)
    assert parts[0].bounds[2] == pytest.approx(225.0, abs=4.0)


def test_vehicles_of_equal_weight_take_the_parts_nearest_their_launch() -> None:
    parts = [box(0, 0, 10, 10), box(10, 0, 20, 10), box(20, 0, 30, 10)]
    # a and c swap; b, heavier, keeps the part cut for it.
    assert assigned(parts, [1, 2, 1], [(29.0, 5.0), (1.0, 5.0), (1.0, 5.0)]) == [2, 1, 0]
    assert assigned(parts, [1, 1, 1], [None, None, None]) == [0, 1, 2]
    assert assigned(parts, [1, 1, 1], [None, (25.0, 5.0), None]) in ([0, 2, 1], [1, 2, 0])


def test_water_cut_off_from_the_sea_is_left_out_and_warned_of(tiny_world: WorldFactory) -> None:
    # A closed ring of land round a lagoon of 40 x 40 m in a 200 x 100 m area.
    area = box(0, 0, 200, 100)
    ring = box(130, 20, 190, 80).difference(box(140, 30, 180, 70))
    world = tiny_world(area, obstacles=[ring], resolution=2.0)
    lagoon = unreachable_water(world)
    assert lagoon is not None and lagoon.area == pytest.approx(40 * 40 + 4 * 40 * 2 + 4 * 4, rel=0.1)
    parts = without([area], lagoon)
    assert parts[0].area == pytest.approx(area.area - lagoon.area)
    (line,) = cut_off_warnings(world)
    assert "cut off from its sea" in line and "km2" in line
    assert unreachable_water(tiny_world(area, resolution=2.0)) is None
    assert cut_off_warnings(tiny_world(area, resolution=2.0)) == ()


def test_no_water_to_share_is_a_planning_error(tiny_world: WorldFactory) -> None:
    area = box(0, 0, 100, 100)
    world = tiny_world(area, resolution=2.0)
    with pytest.raises(PlanningError):
        split_water(np.zeros(world.spec.shape, dtype=bool), world.spec, area, [1, 1], frame_of(area, 0.0, None))


def test_effort_rate_is_speed_times_sweep_width() -> None:
    v = FleetVehicle("a", 6.0)
    assert effort_rate_m2_h(v, 283.0) == pytest.approx(6 * 1852.0 * 283.0)


@pytest.mark.parametrize(
    "make, text",
    [
        (lambda: FleetVehicle("a b", 6.0), "letters"),
        (lambda: FleetVehicle("", 6.0), "letters"),
        (lambda: FleetVehicle("a", 0.0), "greater than 0"),
        (lambda: FleetVehicle("a", math.nan), "finite"),
        (lambda: FleetVehicle("a", 6.0, -5.0), "greater than 0"),
        (lambda: check_fleet([FleetVehicle("a", 6.0), FleetVehicle("a", 5.0)]), "must differ"),
        (lambda: check_fleet([]), "from 1 to 64"),
    ],
)
def test_bad_vehicles_are_refused(make, text: str) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(ParameterError, match=text):
        make()
