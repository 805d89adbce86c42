"""Shortest ways on the grid: around a wall, never through a corner, and the distances between many points."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pyproj import CRS
from scipy.sparse import csgraph

from usvplan.geometry import length
from usvplan.grid.follow import FollowGrid
from usvplan.grid.paths import PathFinder, geodesic_distances, grid_graph
from usvplan.grid.spec import GridSpec


def wall_grid(rows: int = 200, cols: int = 200, res: float = 10.0) -> FollowGrid:
    """Open water with a wall down the middle from the top, leaving a gap at the bottom."""
    free = np.ones((rows, cols), dtype=bool)
    free[: rows - 20, cols // 2 : cols // 2 + 2] = False
    spec = GridSpec(west=0.0, north=rows * res, resolution=res, rows=rows, cols=cols, crs=CRS.from_epsg(32651))
    return FollowGrid(spec, free)


def test_the_way_round_a_wall_is_the_shortest_and_clear() -> None:
    g = wall_grid()
    finder = PathFinder(g)
    a, b = (505.0, 1505.0), (1505.0, 1505.0)
    way = finder.path(a, b)
    assert way is not None
    # By hand: down to the wall's foot (row 180, x 1000..1020) and back up.
    foot = (1000.0, 200.0), (1020.0, 200.0)
    best = math.dist(a, foot[0]) + 20.0 + math.dist(foot[1], b)
    assert best - 1e-6 <= length(way) <= best * 1.03
    assert tuple(way[0]) == a and tuple(way[-1]) == b
    assert all(g.clear(tuple(p), tuple(q)) for p, q in zip(way[:-1], way[1:]))


def test_straight_when_clear_and_none_when_cut_off() -> None:
    g = wall_grid()
    finder = PathFinder(g)
    assert len(finder.path((105.0, 105.0), (905.0, 905.0))) == 2  # type: ignore[arg-type]
    closed = g.mask.copy()
    closed[:, 100:102] = False
    cut = FollowGrid(g.spec, closed)
    assert PathFinder(cut).path((505.0, 1505.0), (1505.0, 1505.0)) is None
    # A way longer than allowed is not looked for.
    assert finder.path((505.0, 1505.0), (1505.0, 1505.0), max_length_m=2000.0) is None


def test_the_graph_never_cuts_a_corner() -> None:
    free = np.ones((3, 3), dtype=bool)
    free[0, 1] = free[1, 0] = False  # cells (0,0) and (1,1) touch only at a corner
    g = grid_graph(free, 1.0)
    d = csgraph.dijkstra(g, indices=0)
    assert np.isinf(d[4])  # (0,0) is cut off: its two neighbours are blocked
    free[1, 0] = True
    d = csgraph.dijkstra(grid_graph(free, 1.0), indices=0)
    assert d[4] == pytest.approx(2.0)  # round by (1,0), not across the corner


@pytest.mark.parametrize("block_m", [None, 20.0, 40.0])
def test_distances_agree_with_the_ways_and_never_beat_a_straight_line(block_m: float | None) -> None:
    g = wall_grid()
    finder = PathFinder(g, distance_block_m=block_m)
    # Blocks of the cells themselves (10 m), or of 2 and 4 cells a side.
    assert finder.distance_coarse.factor == (1 if block_m is None else int(block_m // 10.0))
    rng = np.random.default_rng(3)
    pts = [(float(x), float(y)) for x, y in rng.uniform(50, 1950, (12, 2)) if g.free_at(float(x), float(y))]
    d = geodesic_distances(finder, pts)
    assert d.shape == (len(pts), len(pts)) and np.allclose(np.diag(d), 0.0)
    for i, p in enumerate(pts):
        for j, q in enumerate(pts):
            if i != j:
                assert d[i, j] >= math.dist(p, q) - 1e-6
                way = finder.path(p, q)
                assert way is not None
                # The estimate is an upper bound of the way, not far above it.
                assert length(way) <= d[i, j] * 1.02 + 1.0
                assert d[i, j] <= length(way) * 1.35 + 50.0


@pytest.mark.parametrize("block_m", [None, 20.0])
def test_distances_are_finite_exactly_within_the_graphs_components(block_m: float | None) -> None:
    # Two basins touching only at a corner, and a random fragmented sea: a distance
    # is finite exactly where the grid graph (no corner cutting) joins the two points,
    # also on blocks of 2 cells, which close most of the fragmented sea's channels.
    rng = np.random.default_rng(11)
    corner = np.zeros((60, 60), dtype=bool)
    corner[2:30, 2:30] = True
    corner[30:58, 30:58] = True
    patchy = rng.random((80, 90)) > 0.42
    for free in (corner, patchy):
        rows, cols = free.shape
        spec = GridSpec(west=0.0, north=rows * 10.0, resolution=10.0, rows=rows, cols=cols, crs=CRS.from_epsg(32651))
        g = FollowGrid(spec, free)
        cells = np.flatnonzero(g.mask.ravel())
        picks = rng.choice(cells, size=min(25, len(cells)), replace=False)
        r, c = np.divmod(picks, cols)
        x, y = spec.xy(r, c)
        pts = [(float(a), float(b)) for a, b in zip(x, y)]
        d = geodesic_distances(PathFinder(g, distance_block_m=block_m), pts)
        _, label = csgraph.connected_components(grid_graph(g.mask, 10.0), directed=False)
        joined = label[picks][:, None] == label[picks][None, :]
        assert np.array_equal(np.isfinite(d), joined)
        if free is corner:
            assert not joined.all() and joined.sum() > len(pts)
