"""Bezier smoothing: the paper's equations 4-6, de Casteljau, and the corner curves."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
import shapely
from shapely.geometry import box

from usvplan.grid.follow import FollowGrid
from usvplan.report import _turn_warnings
from usvplan.smooth import (
    apex_radius,
    bezier_bernstein,
    cut_for_radius,
    de_casteljau,
    quadratic_bezier,
    smooth_spans,
)


def test_de_casteljau_equals_the_bernstein_sum() -> None:
    rng = np.random.default_rng(4)
    for degree in (1, 2, 3, 5, 8):
        ctrl = rng.uniform(-50, 50, (degree + 1, 2))
        k = np.linspace(0, 1, 33)
        assert np.allclose(de_casteljau(ctrl, k), bezier_bernstein(ctrl, k), atol=1e-9)
        # A Bezier curve starts and ends at its end control points.
        assert np.allclose(de_casteljau(ctrl, [0.0, 1.0]), ctrl[[0, -1]])


def test_de_casteljau_is_stable_at_high_degree() -> None:
    # 60 collinear, evenly spaced control points: the curve is the segment.
    ctrl = np.column_stack([np.linspace(0, 59, 60), np.zeros(60)])
    pts = de_casteljau(ctrl, np.linspace(0, 1, 101))
    assert np.allclose(pts[:, 1], 0.0, atol=1e-9)
    assert np.allclose(pts[:, 0], np.linspace(0, 59, 101), atol=1e-6)


@pytest.mark.parametrize("turn_deg", [10.0, 45.0, 90.0])
def test_apex_radius_formula_matches_the_curve(turn_deg: float) -> None:
    th = math.radians(turn_deg)
    cut = 10.0
    v = np.array([0.0, 0.0])
    a = v - cut * np.array([1.0, 0.0])
    b = v + cut * np.array([math.cos(th), math.sin(th)])
    pts = de_casteljau(np.stack([a, v, b]), np.linspace(0.45, 0.55, 3))
    # Radius of the circle through three points near the apex.
    p1, p2, p3 = pts
    area2 = abs((p2[0] - p1[0]) * (p3[1] - p1[1]) - (p3[0] - p1[0]) * (p2[1] - p1[1]))
    r = math.dist(p1, p2) * math.dist(p2, p3) * math.dist(p1, p3) / (2 * area2)
    assert r == pytest.approx(apex_radius(cut, th), rel=0.01)
    assert apex_radius(cut_for_radius(7.0, th), th) == pytest.approx(7.0)


def test_smoothing_keeps_to_free_cells_and_continuous_heading(tiny_world) -> None:  # type: ignore[no-untyped-def]
    w = tiny_world(area=box(0, 0, 100, 60), obstacles=[box(40, 20, 60, 40)], safety=2.0, resolution=1.0)
    grid = FollowGrid(w.spec, w.safe)
    # Round the box, clear of its safe band by more than the cut: four right angles, joined to a straight track.
    route = np.array([[0.5, 30.5], [33.5, 30.5], [33.5, 46.5], [66.5, 46.5], [66.5, 30.5], [99.5, 30.5]])
    out, spans, stats = smooth_spans(route, [(1, 4)], grid, radius_m=3.0)
    assert stats.corners == 4 and stats.sharp == 0
    # Ends are kept; the curve never leaves the free cells.
    assert np.allclose(out[0], route[0]) and np.allclose(out[-1], route[-1])
    r, c = w.spec.rowcol(out[:, 0], out[:, 1])
    assert grid.mask[r, c].all()
    # No heading jump anywhere larger than a sampling step.
    d = np.diff(out, axis=0)
    courses = np.degrees(np.arctan2(d[:, 0], d[:, 1]))
    jumps = np.abs((np.diff(courses) + 180) % 360 - 180)
    assert jumps.max() <= 30.0
    assert stats.min_radius_m >= 3.0 - 1e-6
    # The span now covers the curves.
    a, b = spans[0]
    assert 0 < a < b < len(out) - 1


def test_smoothing_relaxes_a_corner_that_would_hit_an_obstacle(tiny_world) -> None:  # type: ignore[no-untyped-def]
    # An L-shaped channel one cell wide at its corner: a big curve would cut into the wall.
    w = tiny_world(area=box(0, 0, 60, 60), obstacles=[box(11, -20, 80, 49), box(-20, 51, 80, 80)], safety=0.0)
    grid = FollowGrid(w.spec, w.free)
    route = np.array([[10.5, 0.5], [10.5, 50.5], [59.5, 50.5]])
    out, _, stats = smooth_spans(route, [(1, 1)], grid, radius_m=20.0)
    r, c = w.spec.rowcol(out[:, 0], out[:, 1])
    assert grid.mask[r, c].all()
    assert stats.relaxed + stats.sharp == 1


def test_the_corner_formula_in_use_is_the_quadratic_bernstein_curve() -> None:
    rng = np.random.default_rng(11)
    for n in (2, 3, 7, 25):
        a, v, b = (tuple(p) for p in rng.uniform(-20, 20, (3, 2)))
        pts = np.asarray(quadratic_bezier(a, v, b, n))  # type: ignore[arg-type]
        k = np.linspace(0, 1, n)
        assert np.allclose(pts, bezier_bernstein(np.array([a, v, b]), k), atol=1e-9)
        assert np.allclose(pts, de_casteljau(np.array([a, v, b]), k), atol=1e-9)


def test_a_smoothed_corner_is_that_curve_with_the_cut_for_the_radius(tiny_world) -> None:  # type: ignore[no-untyped-def]
    # One right-angle corner in open water: the curve is the quadratic of the cut that gives the radius.
    w = tiny_world(area=box(0, 0, 100, 100), safety=0.0)
    grid = FollowGrid(w.spec, w.free)
    route = np.array([[10.5, 50.5], [50.5, 50.5], [50.5, 90.5]])
    out, _, stats = smooth_spans(route, [(1, 1)], grid, radius_m=8.0)
    cut = cut_for_radius(8.0, math.pi / 2)
    n = int(math.ceil(90.0 / 7.5)) + 1
    expected = quadratic_bezier((50.5 - cut, 50.5), (50.5, 50.5), (50.5, 50.5 + cut), n)
    assert np.allclose(out[1:-1], expected, atol=1e-9)
    assert stats.min_radius_m == pytest.approx(8.0)


def _turn_radii(route: np.ndarray) -> np.ndarray:
    """Radius of the circle through each three consecutive points, metres (inf on a straight)."""
    a, b, c = route[:-2], route[1:-1], route[2:]
    ab, bc, ca = (np.hypot(*(q - p).T) for p, q in ((a, b), (b, c), (c, a)))
    cross = np.abs((b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0])
    with np.errstate(divide="ignore"):
        return np.where(cross > 1e-9, ab * bc * ca / (2.0 * cross), np.inf)


def test_a_hook_of_a_cell_at_a_lane_end_is_joined_and_turned_within_the_radius(tiny_world) -> None:  # type: ignore[no-untyped-def]
    # A lane east, a 6 m hook where the transit arrives, and on north: with the
    # hook each corner is turned on the spot; joined, one fillet of the radius.
    w = tiny_world(area=box(0, 0, 400, 400), safety=0.0, margin=20.0)
    grid = FollowGrid(w.spec, w.free)
    route = np.array([[20.5, 100.5], [300.5, 100.5], [304.5, 104.5], [304.5, 380.5]])
    kept, _, kept_stats = smooth_spans(route, [], grid, radius_m=15.0)  # bypasses only: nothing merged
    out, _, stats = smooth_spans(route, [], grid, radius_m=15.0, every_corner=True)
    assert stats.tight == 0 and stats.sharp == 0
    assert _turn_radii(out).min() >= 15.0 - 0.5
    # The joined corner is where the lane's line meets the leg north: the lane keeps its line.
    assert np.allclose(out[:, 1][out[:, 0] < 280], 100.5)
    assert np.hypot(*(out[1:] - out[:-1]).T).sum() == pytest.approx(280 + 280 + 4 + 15 * (math.pi / 2 - 2), abs=1.0)
    assert kept_stats.tight == 0  # not asked to smooth those corners at all
    assert np.array_equal(kept, route)


def test_on_cells_coarser_than_the_radius_the_arc_is_of_the_vehicles_radius(tiny_world) -> None:  # type: ignore[no-untyped-def]
    # 20 m cells, a radius of 17.7 m: a right angle between legs of 38 m takes an arc of 17.7 m
    # (it needs 17.7 m of each leg, at most half of it), where one of the cell's 20 m would not fit.
    w = tiny_world(area=box(0, 0, 800, 800), safety=0.0, margin=40.0, resolution=20.0)
    grid = FollowGrid(w.spec, w.free)
    r = 17.7
    route = np.array([[110.0, 410.0], [410.0, 410.0], [410.0, 448.0], [110.0, 448.0]])
    out, _, stats = smooth_spans(route, [], grid, radius_m=r, every_corner=True)
    assert stats.tight == 0 and stats.sharp == 0
    assert stats.min_radius_m == pytest.approx(r)
    radii = _turn_radii(out)
    assert radii.min() == pytest.approx(r, rel=0.01)
    # Each arc is tangent to its legs a radius before and after the corner: the legs keep their lines.
    left = out[out[:, 0] < 410.0 - r - 1e-6]
    assert np.all(np.isclose(left[:, 1], 410.0) | np.isclose(left[:, 1], 448.0))


def test_a_hook_is_kept_where_joining_it_would_cut_through_an_obstacle(tiny_world) -> None:  # type: ignore[no-untyped-def]
    # The lane's end reaches round a rock: joining the hook would cross it.
    w = tiny_world(area=box(0, 0, 400, 400), obstacles=[box(296, 92, 303, 99)], safety=0.0, margin=20.0)
    grid = FollowGrid(w.spec, w.free)
    route = np.array([[20.5, 100.5], [300.5, 100.5], [305.5, 94.5], [305.5, 20.5]])
    assert not grid.clear((300.5, 100.5), (305.5, 20.5))
    out, _, stats = smooth_spans(route, [], grid, radius_m=15.0, every_corner=True)
    assert all(grid.clear(tuple(p), tuple(q)) for p, q in zip(out[:-1], out[1:]))
    assert stats.tight >= 1  # the route says so: it could not turn within the radius there
    # Both corners are still sailed round (within a cut of a metre or so), the lane to its end.
    assert min(np.hypot(*(out - [300.5, 100.5]).T)) < 1.0
    assert min(np.hypot(*(out - [305.5, 94.5]).T)) < 1.0


def test_a_turn_back_at_the_waters_edge_is_a_u_turn_to_the_open_side(tiny_world) -> None:  # type: ignore[no-untyped-def]
    # A lane east to a wall ahead, with the coast 6 m to starboard all along it, then back west:
    # a half circle centred on the lane does not fit, one turned wholly to port does.
    w = tiny_world(area=box(0, 0, 400, 400), obstacles=[box(0, 80, 400, 94.5), box(305, 0, 400, 400)], safety=0.0, margin=20.0)
    grid = FollowGrid(w.spec, w.free)
    v, q = (300.5, 100.5), (20.5, 140.5)
    route = np.array([[20.5, 100.5], v, q])
    out, _, stats = smooth_spans(route, [], grid, radius_m=15.0, every_corner=True)
    assert stats.sharp == 0 and stats.tight == 0
    assert all(grid.clear(tuple(p), tuple(n)) for p, n in zip(out[:-1], out[1:]))
    # No turn on the spot: the course changes little at every point, and no turn is tighter than the radius.
    courses = np.degrees(np.arctan2(*np.diff(out, axis=0).T[::-1]))
    assert np.abs((np.diff(courses) + 180.0) % 360.0 - 180.0).max() < 20.0
    assert _turn_radii(out).min() >= 15.0 - 0.5
    # The lane keeps its line to the turn, which reaches as far east as the lane's end, to port.
    turn = out[:, 0] > 20.5 + 1.0
    assert out[:, 0].max() == pytest.approx(v[0], abs=0.01)
    before = out[: int(np.argmax(out[:, 1] > 100.5 + 1e-6))]
    assert np.allclose(before[:, 1], 100.5) and out[turn, 1].min() >= 100.5 - 1e-6
    # The way out is back on its own line five radii past the turn, and stays on it to q.
    line = np.array(q) - np.array(v)
    after = out[int(np.argmax(out[:, 0])) :]
    unit, rel = line / np.hypot(*line), after - np.array(v)
    off = np.abs(unit[0] * rel[:, 1] - unit[1] * rel[:, 0])
    along = (after - np.array(v)) @ (line / np.hypot(*line))
    assert off[along > 5 * 15.0 + 1e-6].max() < 1e-6 and off.max() <= 2 * 15.0 + 1e-6


def test_without_room_to_turn_at_the_point_the_u_turn_is_made_short_of_it(tiny_world) -> None:  # type: ignore[no-untyped-def]
    # A creek 20 m wide for its last 25 m, 60 m wide before: the vehicle turns where it is wide.
    creek = [box(0, 80, 400, 70 + 0.5), box(0, 130.5, 400, 140), box(280, 70, 400, 90.5), box(280, 110.5, 400, 140), box(305, 70, 400, 140)]
    w = tiny_world(area=box(0, 0, 400, 400), obstacles=creek, safety=0.0, margin=20.0)
    grid = FollowGrid(w.spec, w.free)
    v, q = (300.5, 100.5), (20.5, 110.5)
    out, _, stats = smooth_spans(np.array([[20.5, 100.5], v, q]), [], grid, radius_m=15.0, every_corner=True)
    assert stats.sharp == 0 and stats.tight == 0
    assert all(grid.clear(tuple(p), tuple(n)) for p, n in zip(out[:-1], out[1:]))
    assert _turn_radii(out).min() >= 15.0 - 0.5
    # Short of the creek's narrow end, by whole half radii, and no more than three radii.
    reach = out[:, 0].max()
    assert v[0] - 3 * 15.0 - 1e-6 <= reach <= 280.0
    assert ((v[0] - reach) / 7.5) == pytest.approx(round((v[0] - reach) / 7.5), abs=1e-6)


def test_without_room_to_turn_at_the_point_the_u_turn_is_made_beyond_it_where_there_is(tiny_world) -> None:  # type: ignore[no-untyped-def]
    # A channel 24 m wide opens at x = 280 into open water; the route turns back 10 m past its mouth,
    # where a half circle of 15 m would reach back into the channel and short of it none fits.
    walls = [box(0, 60, 280, 88.5), box(0, 112.5, 280, 140)]
    w = tiny_world(area=box(0, 0, 400, 400), obstacles=walls, safety=0.0, margin=20.0)
    grid = FollowGrid(w.spec, w.free)
    v, q = (290.5, 100.5), (20.5, 101.5)
    out, _, stats = smooth_spans(np.array([[20.5, 100.5], v, q]), [], grid, radius_m=15.0, every_corner=True)
    assert stats.sharp == 0 and stats.turned_back == 0 and stats.tight == 0
    assert all(grid.clear(tuple(p), tuple(n)) for p, n in zip(out[:-1], out[1:]))
    assert _turn_radii(out).min() >= 15.0 - 0.5
    # The turn is made in the open water past the point, by whole half radii and at most two radii.
    reach = out[:, 0].max()
    assert v[0] < reach <= v[0] + 2 * 15.0 + 1e-6
    assert ((reach - v[0]) / 7.5) == pytest.approx(round((reach - v[0]) / 7.5), abs=1e-6)
    assert np.all(out[out[:, 0] < 280.0, 1] > 88.5) and np.all(out[out[:, 0] < 280.0, 1] < 112.5)


def test_a_u_turn_is_made_to_the_side_the_way_out_leaves_on(tiny_world) -> None:  # type: ignore[no-untyped-def]
    # In open water, east to (300.5, 100.5), then back west and a little south: a U-turn to starboard,
    # so the route does not cross its own way in (a U-turn to port would, rejoining the way out).
    w = tiny_world(area=box(0, 0, 400, 400), obstacles=[], safety=0.0, margin=20.0)
    grid = FollowGrid(w.spec, w.free)
    v, q = (300.5, 100.5), (20.5, 60.5)
    out, _, stats = smooth_spans(np.array([[20.5, 100.5], v, q]), [], grid, radius_m=15.0, every_corner=True)
    assert stats.tight == 0 and stats.turned_back == 0
    assert _turn_radii(out).min() >= 15.0 - 0.5
    assert out[:, 1].max() <= 100.5 + 1e-6
    assert shapely.LineString(out).is_simple


def test_a_turn_back_with_no_room_for_any_u_turn_is_counted_and_reported(tiny_world) -> None:  # type: ignore[no-untyped-def]
    # A creek 16 m wide and 200 m long: no half circle of 15 m fits anywhere in it.
    walls = [box(100, 60, 400, 92.5), box(100, 108.5, 400, 140), box(305, 60, 400, 140)]
    w = tiny_world(area=box(0, 0, 400, 400), obstacles=walls, safety=0.0, margin=20.0)
    grid = FollowGrid(w.spec, w.free)
    route = np.array([[20.5, 100.5], [300.5, 100.5], [20.5, 103.5]])
    out, _, stats = smooth_spans(route, [], grid, radius_m=15.0, every_corner=True)
    assert stats.turned_back == 1 and stats.tight == 1
    assert all(grid.clear(tuple(p), tuple(n)) for p, n in zip(out[:-1], out[1:]))
    # The creek's end is still reached (the corner turned tight there, not cut by half a leg).
    assert out[:, 0].max() >= 300.5 - 15.0
    mission = SimpleNamespace(route=out, smoothing=stats, turn_radius_m=15.0)
    (warning,) = _turn_warnings(mission)  # type: ignore[arg-type]
    assert "1 of them turn back on the spot" in warning
    # Where every turn back has its U-turn, the warning says nothing of the kind.
    fine = smooth_spans(np.array([[20.5, 200.5], [300.5, 200.5], [20.5, 240.5]]), [], grid, radius_m=15.0, every_corner=True)[2]
    assert fine.turned_back == 0
