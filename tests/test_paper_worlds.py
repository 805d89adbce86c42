"""The paper's two worlds (section 4.1, tables 3 and 5), rebuilt in usvplan.scenarios.

The obstacles are drawn from what the paper gives (hit points, "far to
starboard, little to port", "narrower than D/2"); these tests check that
the planners behave as the paper reports on them.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from shapely.geometry import Point

from usvplan import scenarios
from usvplan.pipeline import Mission, sail_line

PLANNERS = ("bug2", "traditional", "expanded", "improved")


@pytest.fixture(scope="module")
def runs() -> dict[tuple[str, str], Mission]:
    out = {}
    for make in (scenarios.mode1, scenarios.mode3):
        pw = make()
        for planner in PLANNERS:
            out[(pw.name, planner)] = sail_line(pw.world, pw.start, pw.end, pw.params(planner))
    return out


def test_mode1_goes_round_to_port(runs) -> None:  # type: ignore[no-untyped-def]
    for planner in ("traditional", "expanded", "improved"):
        (ev,) = runs[("mode1", planner)].sim.bypasses
        assert ev.bypass.mode == "1"
        assert ev.bypass.side == "port"
        assert ev.bypass.l_r_m is not None and ev.bypass.l_l_m is not None
        assert ev.bypass.l_r_m > scenarios.SPACING / 2 > ev.bypass.l_l_m
        # Heading south, port is east: the whole bypass is east of the M-line.
        route = runs[("mode1", planner)].route
        assert route[:, 0].min() >= 31.0 - 1e-6


def test_mode3_goes_right_round(runs) -> None:  # type: ignore[no-untyped-def]
    pw = scenarios.mode3()
    for planner in ("traditional", "expanded", "improved"):
        (ev,) = runs[("mode3", planner)].sim.bypasses
        assert ev.bypass.mode == "3"
        assert max(ev.bypass.l_r_m or 0.0, ev.bypass.l_l_m or 0.0) < scenarios.SPACING / 2
        # Right round: the route passes both sides of the obstacle and behind it.
        route = runs[("mode3", planner)].route
        minx, miny, maxx, maxy = pw.obstacle.bounds
        assert route[:, 0].min() < minx and route[:, 0].max() > maxx


@pytest.mark.parametrize(("world", "paper"), [("mode1", 130.5685), ("mode3", 489.8600)])
def test_improved_bypass_within_ten_percent_of_the_paper(runs, world: str, paper: float) -> None:  # type: ignore[no-untyped-def]
    got = runs[(world, "improved")].metrics.bypass_length_m
    assert got == pytest.approx(paper, rel=0.10)


@pytest.mark.parametrize("world", ["mode1", "mode3"])
def test_improved_is_shortest(runs, world: str) -> None:  # type: ignore[no-untyped-def]
    improved = runs[(world, "improved")].metrics.length_m
    assert improved <= runs[(world, "expanded")].metrics.length_m
    assert improved <= runs[(world, "traditional")].metrics.length_m


@pytest.mark.parametrize("world", ["mode1", "mode3"])
def test_hit_points_near_the_papers(runs, world: str) -> None:  # type: ignore[no-untyped-def]
    for planner in ("traditional", "expanded", "improved"):
        (ev,) = runs[(world, planner)].sim.bypasses
        want_hit, want_leave = scenarios.PAPER_TABLES[world][planner]["hits"]
        assert math.dist(ev.hit, want_hit) <= 2.0
        assert ev.bypass.leave is not None and math.dist(ev.bypass.leave, want_leave) <= 2.0


@pytest.mark.parametrize("world", ["mode1", "mode3"])
def test_clearance_before_and_after_smoothing(runs, world: str) -> None:  # type: ignore[no-untyped-def]
    pw = scenarios.mode1() if world == "mode1" else scenarios.mode3()
    for planner in ("expanded", "improved"):
        m = runs[(world, planner)]
        for route in (m.raw.route.points, m.route):
            d = min(pw.obstacle.distance(Point(p)) for p in route)
            assert d >= scenarios.SAFETY - 1.0
        assert m.metrics.clearance.min_m >= scenarios.SAFETY - 1.0
    for planner in ("bug2", "traditional"):
        m = runs[(world, planner)]
        # A point vehicle on contact: never inside the obstacle.
        assert not any(pw.obstacle.contains(Point(p)) for p in m.route)


@pytest.mark.parametrize("world", ["mode1", "mode3"])
def test_smoothing_makes_the_improved_route_smoother(runs, world: str) -> None:  # type: ignore[no-untyped-def]
    m = runs[(world, "improved")]
    before, after = m.raw.metrics.smoothness, m.metrics.smoothness
    assert after.point_angle_std_deg < 0.5 * before.point_angle_std_deg
    assert after.corner_angle_mean_deg > before.corner_angle_mean_deg
    # Every corner of the smoothed improved route turns by 90 degrees or less.
    assert 90.0 <= after.corner_angle_min_deg <= 180.0
    assert m.smoothing is not None and m.smoothing.corners > 0


def test_improved_never_turns_back(runs) -> None:  # type: ignore[no-untyped-def]
    for world in ("mode1", "mode3"):
        route = runs[(world, "improved")].raw.route.points
        d = np.diff(route, axis=0)
        c = np.degrees(np.arctan2(d[:, 0], d[:, 1]))
        turn = np.abs((np.diff(c) + 180.0) % 360.0 - 180.0)
        assert turn.max() <= 90.0 + 1e-6
