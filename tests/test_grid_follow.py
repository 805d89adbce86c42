"""The wall follower and the first blocked cell on hand-drawn grids: every outcome, by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pyproj import CRS

from usvplan.errors import SimulationFault
from usvplan.grid.follow import (
    EAST,
    FollowGrid,
    Hit,
    MLine,
    first_block,
    follow,
    follow_turning_back,
)
from usvplan.grid.spec import GridSpec


def drawn(picture: str, edge_band_m: float = 0.0) -> FollowGrid:
    """A follow grid of 1 m cells from a picture: ``.`` free, ``#`` blocked; row 0 is the top (north).

    Cell (row, col) has its centre at (col + 0.5, rows - row - 0.5).
    """
    lines = [ln.strip() for ln in picture.strip().splitlines()]
    free = np.array([[ch == "." for ch in ln] for ln in lines])
    spec = GridSpec(west=0.0, north=float(len(lines)), resolution=1.0, rows=len(lines), cols=len(lines[0]), crs=CRS.from_epsg(32651))
    return FollowGrid(spec, free, edge_band_m=edge_band_m)


def centre(grid: FollowGrid, row: int, col: int) -> tuple[float, float]:
    return grid.centre(grid.index(row, col))


# An island of 3 x 3 cells in open water, the M-line running east through its middle row.
ISLAND = """
............
............
............
....###.....
....###.....
....###.....
............
............
............
"""


def hit_on(grid: FollowGrid, a: tuple[float, float], b: tuple[float, float]) -> Hit:
    hit = first_block(grid, MLine(a, b), a, leg=0)
    assert hit is not None
    return hit


def test_first_block_stops_in_the_last_free_cell_beside_the_first_blocked_one() -> None:
    g = drawn(ISLAND)
    a, b = centre(g, 4, 1), centre(g, 4, 10)
    hit = hit_on(g, a, b)
    assert g.rc(hit.cell) == (4, 3) and g.rc(hit.blocked) == (4, 4)
    assert hit.direction == EAST
    # The hit point is on the M-line, inside the last free cell.
    assert hit.point[1] == pytest.approx(a[1]) and 3.0 < hit.point[0] < 4.0
    assert g.free_at(*hit.point)
    assert 0.0 < hit.t < 1.0 and hit.t_from == 0.0


def test_first_block_sees_a_clear_way_and_a_corner_between_two_blocks() -> None:
    g = drawn(ISLAND)
    assert first_block(g, MLine(centre(g, 1, 1), centre(g, 1, 10)), centre(g, 1, 1), 0) is None
    # A diagonal through the corner of two blocks touching only there is refused, as the water is stopped.
    corner = drawn("""
    ......
    ......
    ..#...
    ...#..
    ......
    ......
    """)
    a, b = centre(corner, 3, 2), centre(corner, 2, 3)
    hit = first_block(corner, MLine(a, b), a, 0)
    assert hit is not None
    assert corner.rc(hit.cell) == (3, 2)
    assert corner.rc(hit.blocked) in ((2, 2), (3, 3))
    # Corners are never cut: with one of them gone the way is still blocked, with both gone it is clear.
    for r, c in ((2, 2), (3, 3)):
        assert first_block(corner, MLine(a, b), a, 0) is not None
        corner.mask[r, c] = True
        corner.cells[corner.index(r, c)] = 1
    assert first_block(corner, MLine(a, b), a, 0) is None


def test_first_block_from_a_blocked_cell_is_a_fault() -> None:
    g = drawn(ISLAND)
    inside = centre(g, 4, 5)
    with pytest.raises(SimulationFault):
        first_block(g, MLine(inside, centre(g, 4, 10)), inside, 0)


def test_follow_to_port_goes_over_the_top_and_leaves_on_the_far_side() -> None:
    g = drawn(ISLAND)
    a, b = centre(g, 4, 1), centre(g, 4, 10)
    hit = hit_on(g, a, b)
    tr = follow(g, hit, "right", budget=200)
    assert tr.outcome == "left" and not tr.closed
    # Obstacle on the right going east means round the north (top) side.
    rows = [g.rc(c)[0] for c in tr.cells]
    assert min(rows) == 2 and max(rows) == 4
    # Consecutive cells are 4-neighbours; every one is free.
    for p, q in zip(tr.cells[:-1], tr.cells[1:]):
        (r1, c1), (r2, c2) = g.rc(p), g.rc(q)
        assert abs(r1 - r2) + abs(c1 - c2) == 1
    assert all(g.mask[g.rc(c)] for c in tr.cells)
    # The leave point is on the M-line, beyond the island, nearer the goal than the hit.
    lx, ly = tr.leave_point  # type: ignore[misc]
    assert ly == pytest.approx(a[1]) and lx > 7.0 - 1e-9
    assert math.dist(tr.leave_point, b) < math.dist(hit.point, b)  # type: ignore[arg-type]
    # Over the top and down: 3 cells across the top plus the climbs, 9 moves.
    assert len(tr.cells) - 1 == 8


def test_follow_to_starboard_goes_round_the_bottom_the_same_length() -> None:
    g = drawn(ISLAND)
    hit = hit_on(g, centre(g, 4, 1), centre(g, 4, 10))
    port, stbd = follow(g, hit, "right", 200), follow(g, hit, "left", 200)
    assert stbd.outcome == "left"
    assert max(g.rc(c)[0] for c in stbd.cells) == 6
    assert len(stbd.cells) == len(port.cells)


# A wall from the top edge down across the M-line (row 5), ending well above the bottom edge.
WALL = "\n".join(["........#......."] * 9 + ["................"] * 7)


def test_follow_meets_the_grid_edge() -> None:
    # A wall from the top edge down across the M-line: going round the top meets the edge.
    g = drawn(WALL, edge_band_m=1.0)
    hit = hit_on(g, centre(g, 5, 2), centre(g, 5, 13))
    assert hit.direction == EAST
    tr = follow(g, hit, "right", budget=200)
    assert tr.outcome == "edge" and tr.leave_point is None
    # Without stopping at the edge, the other way round finds the way on.
    other = follow(g, hit, "left", budget=200)
    assert other.outcome == "left"


def test_following_turns_back_from_the_edge_and_goes_round_the_other_way() -> None:
    g = drawn(WALL, edge_band_m=1.0)
    hit = hit_on(g, centre(g, 5, 2), centre(g, 5, 13))
    cells, tr, hand = follow_turning_back(g, hit, "right", budget=400)
    assert hand == "left" and tr.outcome == "left"
    # The way out to the edge and back is sailed too: more cells than the final run.
    assert len(cells) > len(tr.cells)
    assert cells[0] == hit.cell


def test_follow_is_trapped_in_a_pocket() -> None:
    g = drawn("""
    #####
    #####
    ##.##
    #####
    #####
    """)
    # A hit made by hand: the vehicle in the only free cell, facing east.
    c = g.index(2, 2)
    hit = Hit(mline=MLine((2.5, 2.5), (4.5, 2.5)), point=(2.5, 2.5), t=0.0, cell=c, blocked=g.index(2, 3), direction=EAST, leg=0)
    tr = follow(g, hit, "right", budget=50)
    assert tr.outcome == "trapped" and tr.cells == [c]


def test_follow_round_a_ring_round_the_goal_finds_it_unreachable() -> None:
    # A closed ring of rock from row 5 to 11 and column 6 to 12, far from the grid's edge.
    rows = []
    for r in range(18):
        row = ["."] * 19
        if r in (5, 11):
            row[6:13] = ["#"] * 7
        elif 5 < r < 11:
            row[6] = row[12] = "#"
        rows.append("".join(row))
    g = drawn("\n".join(rows))
    goal = centre(g, 8, 9)  # inside the ring
    hit = hit_on(g, centre(g, 8, 1), goal)
    assert g.rc(hit.blocked) == (8, 6)
    tr = follow(g, hit, "right", budget=500)
    assert tr.outcome == "unreachable" and tr.closed
    # It went right round the ring: 7 + 2 cells a side and the corners, back to the start.
    assert len(set(tr.cells)) == 32


def test_follow_stops_at_its_budget() -> None:
    g = drawn(ISLAND)
    hit = hit_on(g, centre(g, 4, 1), centre(g, 4, 10))
    tr = follow(g, hit, "right", budget=3)
    assert tr.outcome == "budget" and tr.steps == 3 and tr.leave_point is None


def test_full_loop_records_every_crossing_for_mode_3() -> None:
    g = drawn(ISLAND)
    hit = hit_on(g, centre(g, 4, 1), centre(g, 4, 10))
    tr = follow(g, hit, "right", budget=500, stop_at_leave=False)
    # Right round the island and back: the loop closes at the start state.
    assert tr.outcome == "unreachable" and tr.closed
    assert len(tr.crossings) == 1
    k, t, (x, y) = tr.crossings[0]
    assert x > 7.0 - 1e-9 and t > hit.t


@pytest.mark.parametrize(("hand", "first"), [("right", (3, 3)), ("left", (5, 3))])
def test_the_hand_sets_the_first_move(hand: str, first: tuple[int, int]) -> None:
    # Obstacle on the right hand, heading east: the first move is north (to port), else south.
    g = drawn(ISLAND)
    hit = hit_on(g, centre(g, 4, 1), centre(g, 4, 10))
    tr = follow(g, hit, hand, budget=2)  # type: ignore[arg-type]
    assert g.rc(tr.cells[1]) == first
