"""The route's tight stretches sailed by a vehicle that turns no tighter than its radius (usvplan.sailed)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from shapely.geometry import LineString, box

from usvplan.grid.spec import grid_spec_for
from usvplan.metrics import clearances
from usvplan.params import GridParams
from usvplan.sailed import (
    FollowParams,
    along_waypoints,
    sail_tight_stretches,
    tight_corners,
)
from usvplan.world import ObstacleSet

from .conftest import LOCAL_CRS

R = 17.7


def _arc(cx: float, cy: float, radius: float, a0: float, a1: float, step_deg: float = 7.5) -> np.ndarray:
    a = np.radians(np.arange(a0, a1 + 1e-9, step_deg))
    return np.column_stack([cx + radius * np.cos(a), cy + radius * np.sin(a)])


def _curvature_times_radius(track: np.ndarray, step: float) -> float:
    d = np.diff(track, axis=0)
    h = np.arctan2(d[:, 1], d[:, 0])
    return float(np.max(np.abs((np.diff(h) + math.pi) % (2 * math.pi) - math.pi)) / step * R)


def test_an_arc_of_the_radius_is_not_tight_and_one_of_half_is() -> None:
    # A right-angle corner turned on an arc of radius R, between straight legs.
    wide = np.vstack([[-100.0, -R], _arc(0.0, 0.0, R, -90.0, 0.0), [R, 100.0]])
    assert len(tight_corners(wide, R)) == 0
    narrow = np.vstack([[-100.0, -R / 2], _arc(0.0, 0.0, R / 2, -90.0, 0.0), [R / 2, 100.0]])
    assert len(tight_corners(narrow, R)) > 0
    # A corner left sharp between long legs is one the vehicle cannot follow either.
    assert tight_corners(np.array([[0.0, 0.0], [300.0, 0.0], [300.0, 300.0]]), R).tolist() == [1]


def test_a_straight_route_is_not_sailed() -> None:
    sailed = sail_tight_stretches(np.array([[0.0, 0.0], [500.0, 0.0]]), FollowParams(R))
    assert sailed.tracks == () and sailed.max_deviation_m == 0.0 and sailed.at is None


def test_a_sharp_corner_is_sailed_within_the_radius_and_rejoins_the_route() -> None:
    params = FollowParams(R)
    route = np.array([[0.0, 0.0], [300.0, 0.0], [300.0, 300.0]])
    sailed = sail_tight_stretches(route, params)
    (track,) = sailed.tracks
    assert _curvature_times_radius(track, params.step) <= 1.0 + 1e-9
    # It cuts the corner: off the route, but by less than the radius.
    assert 0.5 < sailed.max_deviation_m < R
    # Back on the northbound leg by the window's end, eight radii past the corner.
    assert abs(track[-1, 0] - 300.0) < 0.5
    assert track[-1, 1] == pytest.approx(8.0 * R, abs=params.lookahead + params.step)


def test_a_turn_back_on_the_spot_takes_a_loop_of_the_turning_diameter() -> None:
    params = FollowParams(R)
    route = np.array([[0.0, 0.0], [200.0, 0.0], [0.0, 0.0]])
    sailed = sail_tight_stretches(route, params)
    (track,) = sailed.tracks
    assert _curvature_times_radius(track, params.step) <= 1.0 + 1e-9
    # A vehicle that cannot pivot strays by about its turning diameter to come back.
    assert 1.5 * R <= sailed.max_deviation_m <= 2.5 * R
    assert sailed.at is not None and abs(sailed.at[1]) == pytest.approx(sailed.max_deviation_m, abs=1.0)


def test_a_point_it_cannot_reach_is_passed_by_not_circled() -> None:
    # A spike of 5 m off a straight route: inside the turning circle at every approach.
    params = FollowParams(R)
    route = np.array([[0.0, 0.0], [100.0, 0.0], [102.0, 5.0], [104.0, 0.0], [300.0, 0.0]])
    sailed = sail_tight_stretches(route, params)
    (track,) = sailed.tracks
    (s0, s1) = sailed.windows[0]
    # Never more steps than half-step progress allows, and it ends on the route past the spike.
    assert len(track) <= 2.0 * (s1 - s0) / params.step + 2
    assert track[-1, 0] > 104.0 and abs(track[-1, 1]) < 1.0


def test_positions_along_the_waypoints_follow_their_points() -> None:
    route = np.array([[0.0, 0.0], [100.0, 0.0], [200.0, 1.0], [300.0, 0.0], [300.0, 100.0]])
    waypoints = route[[0, 1, 3, 4]]
    s = along_waypoints(route, waypoints, np.array([1, 3, 4]))
    chords = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(waypoints, axis=0).T))])
    assert s.tolist() == pytest.approx([chords[1], chords[2], chords[3]])
    # Waypoints not made from the route's points: where the point projects onto them.
    assert along_waypoints(route, np.array([[0.0, 10.0], [150.0, 10.0]]), np.array([1])).tolist() == pytest.approx([100.0])


def test_each_tracks_clearance_is_its_distance_to_the_obstacles() -> None:
    land = [box(0.0, 50.0, 100.0, 80.0), box(200.0, -80.0, 260.0, -30.0)]
    spec = grid_spec_for(box(-50, -100, 300, 100), GridParams(resolution_m=5.0, margin_m=10.0), LOCAL_CRS)
    obstacles = ObstacleSet(polygons=np.array(land, dtype=object), walls=np.array([], dtype=object), mask=None)
    lines = [np.array([[0.0, 0.0], [100.0, 30.0]]), np.array([[180.0, 0.0], [280.0, 0.0]])]
    got = clearances(lines, obstacles, None, spec)
    for line, c in zip(lines, got):
        want = min(LineString(line).distance(g) for g in land)
        assert c.min_m == pytest.approx(want, abs=1e-6)
        assert c.at is not None
    assert [round(c.min_m, 6) for c in got] == [20.0, 30.0]
