"""The grid world on tiny synthetic worlds whose answers are known exactly."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from shapely.geometry import LineString, Point, Polygon, box
from shapely.ops import split

from usvplan.errors import AreaOnLandError, GridTooLargeError
from usvplan.grid.dilate import dilate_mask, near_within, turnable
from usvplan.grid.spec import grid_spec_for
from usvplan.params import GridParams
from usvplan.world import ObstacleSet, build_world, cropped

from .conftest import LOCAL_CRS, vector_chart


def centres(world):  # type: ignore[no-untyped-def]
    rows, cols = np.indices(world.spec.shape)
    return world.spec.xy(rows, cols)


def test_island_area_matches_geometry(tiny_world) -> None:  # type: ignore[no-untyped-def]
    island = Point(50, 30).buffer(10, quad_segs=64)
    w = tiny_world(obstacles=[island], resolution=0.5)
    s = w.stats()
    assert s.area_m2 == pytest.approx(6000.0)
    assert s.land_m2 == pytest.approx(math.pi * 100, rel=0.01)
    assert s.water_m2 == pytest.approx(6000 - math.pi * 100, rel=0.002)
    assert s.reachable_water_m2 == s.water_m2
    assert s.nodata_m2 == 0.0


def test_safety_expansion_is_an_exact_disk(tiny_world) -> None:  # type: ignore[no-untyped-def]
    centre, radius, safety = (50.0, 30.0), 10.0, 4.0
    w = tiny_world(obstacles=[Point(*centre).buffer(radius, quad_segs=64)], safety=safety, resolution=0.5, clearance="centres")
    x, y = centres(w)
    d_island = np.hypot(x - centre[0], y - centre[1]) - radius
    west, south, east, north = w.spec.bounds
    d_edge = np.minimum.reduce([x - west, east - x, y - south, north - y])
    clear = np.minimum(d_island, d_edge)
    # Away from the boundary of the expansion (buffer polygons are 0.2 %
    # inside the true circle), safe is exactly "farther than the safety distance".
    decided = np.abs(clear - safety) > 0.05
    assert np.array_equal(w.safe[decided], (clear > safety)[decided])
    assert w.safe[clear > safety + 0.05].all()
    assert not w.safe[clear < safety - 0.05].any()


@pytest.mark.parametrize("resolution", [0.5, 2.0, 5.0])
def test_safe_cells_keep_the_safety_distance_at_every_point(tiny_world, resolution: float) -> None:  # type: ignore[no-untyped-def]
    # The default: a cell is safe only when all of it is farther than the safety
    # distance from the obstacle, so any way over safe cells keeps it.
    centre, radius, safety = (50.0, 30.0), 10.0, 4.0
    w = tiny_world(obstacles=[Point(*centre).buffer(radius, quad_segs=64)], safety=safety, resolution=resolution)
    x, y = centres(w)
    half_diagonal = resolution * math.sqrt(2.0) / 2.0
    # A disk's nearest point to a square is at most half its diagonal nearer than to its centre.
    nearest = np.hypot(x - centre[0], y - centre[1]) - radius - half_diagonal
    island = Point(*centre).buffer(radius, quad_segs=256)
    rows, cols = np.nonzero(w.safe & (nearest < safety + resolution))
    for r, c in zip(rows[:: max(1, len(rows) // 200)], cols[:: max(1, len(cols) // 200)]):
        xs, ys = w.spec.xy(r, c)
        cell = box(xs - resolution / 2, ys - resolution / 2, xs + resolution / 2, ys + resolution / 2)
        assert cell.distance(island) >= safety - 1e-6
    # ...and not much more cautious than that: half a cell's diagonal and 0.2 %.
    assert w.safe[(nearest > safety * 1.003 + 1e-3) & (np.minimum.reduce([x - w.spec.bounds[0], w.spec.bounds[2] - x, y - w.spec.bounds[1], w.spec.bounds[3] - y]) > safety + 1e-3)].all()


def test_distance_transform_and_buffer_agree_within_a_cell(tiny_world) -> None:  # type: ignore[no-untyped-def]
    island = Polygon([(30, 20), (70, 15), (65, 45), (40, 40)])
    w = tiny_world(obstacles=[island], safety=0.0, resolution=1.0)
    by_buffer = w.obstacles.within(w.spec, 6.0)
    as_cells = ObstacleSet(
        polygons=np.empty(0, dtype=object), walls=np.empty(0, dtype=object), mask=~w.free & ~w.nodata
    ).within(w.spec, 6.0)
    x, y = centres(w)
    dist = np.asarray([island.exterior.distance(Point(a, b)) if not island.contains(Point(a, b)) else 0.0
                       for a, b in zip(x.ravel(), y.ravel())]).reshape(x.shape)
    differ = by_buffer != as_cells
    assert differ.sum() < 0.05 * by_buffer.sum()
    # Every disagreement is within one cell of the 6 m contour.
    assert np.all(np.abs(dist[differ] - 6.0) <= 1.0)
    # The cell-based expansion is the cautious one: it never frees what the exact one blocks.
    assert not (by_buffer & ~as_cells).any()


def test_dilate_mask_single_cell_is_a_disk() -> None:
    m = np.zeros((41, 41), dtype=bool)
    m[20, 20] = True
    d = dilate_mask(m, 7.0, 1.0)
    rr, cc = np.indices(m.shape)
    assert np.array_equal(d, np.hypot(rr - 20, cc - 20) <= 7.0)


@pytest.mark.parametrize("seed", range(6))
def test_near_within_agrees_with_the_distance_transform(seed: int) -> None:
    from scipy import ndimage

    rng = np.random.default_rng(seed)
    shape = (int(rng.integers(30, 200)), int(rng.integers(30, 200)))
    mask = ndimage.binary_opening(rng.random(shape) > rng.uniform(0.2, 0.45), iterations=1)
    assert mask.any()
    among = rng.random(shape) > 0.2
    for dist in (10.0, 14.142135623730951, 40.0, 141.5):
        exact = among & (ndimage.distance_transform_edt(~mask, sampling=10.0) <= dist)
        got = near_within(mask, among, dist, 10.0)
        assert np.array_equal(got, exact), dist
        # Cells of the mask itself are always near it.
        assert not (among & mask & ~got).any()


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("radius", [17.7, 35.0])
def test_turnable_cells_lie_on_a_circle_wholly_in_the_water(seed: int, radius: float) -> None:
    """Brute force: a cell is turnable iff it is within r of a centre at least r + half a cell from every blocked centre."""
    rng = np.random.default_rng(seed)
    res = 10.0
    nav = rng.random((40, 50)) > rng.uniform(0.05, 0.25)
    got = turnable(nav, radius, res)
    rr, cc = np.indices(nav.shape)
    blocked = np.argwhere(~nav)
    centre = np.array([[nav[r, c] and bool(np.all(np.hypot(blocked[:, 0] - r, blocked[:, 1] - c) * res >= radius + res / 2.0))
                        for c in range(nav.shape[1])] for r in range(nav.shape[0])])
    cr, cc2 = np.nonzero(centre)
    want = np.zeros_like(nav)
    for r, c in zip(cr, cc2):
        want |= np.hypot(rr - r, cc - c) * res <= radius
    assert np.array_equal(got, want & nav)
    assert not (got & ~nav).any()


def test_lake_inside_an_island_is_water_but_unreachable(tiny_world) -> None:  # type: ignore[no-untyped-def]
    ring_island = Polygon(box(30, 10, 70, 50).exterior.coords, [box(40, 20, 60, 40).exterior.coords])
    w = tiny_world(obstacles=[ring_island])
    s = w.stats()
    assert s.unreachable_water_m2 == pytest.approx(400.0)
    assert s.reachable_water_m2 == pytest.approx(6000 - 1600)
    # The lake is not navigable either.
    assert not w.navigable[w.spec.rowcol(50, 30)].any()


def test_coastline_lines_enclose_land(tiny_world) -> None:  # type: ignore[no-untyped-def]
    # An open coastline crossing the grid from north to south: west of it is land.
    coast = LineString([(20, -20), (25, 30), (18, 80)])
    w = tiny_world(walls=[coast], lines_enclose_land=True)
    s = w.stats()
    west_of_coast = min(split(box(0, 0, 100, 60), coast).geoms, key=lambda g: g.centroid.x)
    # Land is the west side plus the wall's own cells (up to two a row).
    assert west_of_coast.area <= s.land_m2 <= west_of_coast.area + 2 * 60
    assert s.unreachable_water_m2 == 0.0
    assert not w.free[w.spec.rowcol(5, 30)].any()
    assert w.free[w.spec.rowcol(60, 30)].all()


def test_diagonal_wall_does_not_leak(tiny_world) -> None:  # type: ignore[no-untyped-def]
    # A closed diamond of thin wall lines (45 degree edges) holds its inside.
    diamond = LineString([(50, 10), (70, 30), (50, 50), (30, 30), (50, 10)])
    w = tiny_world(walls=[diamond])
    inside = w.spec.rowcol(50, 30)
    assert w.free[inside].all()
    assert not w.sea[inside].any()


def test_narrow_channel_splits_navigable_water(tiny_world) -> None:  # type: ignore[no-untyped-def]
    # Two basins joined by a 3 m channel; with 2 m safety the vehicle's
    # centre cannot pass it (it needs a 4 m gap), the water flows through.
    land = box(40, -20, 50, 80).difference(box(40, 28.5, 50, 31.5))
    w = tiny_world(obstacles=[land], area=box(0, 0, 100, 60), safety=2.0)
    assert w.sea[w.spec.rowcol(20, 30)].all() and w.sea[w.spec.rowcol(80, 30)].all()
    east, west = w.navigable[w.spec.rowcol(80, 30)], w.navigable[w.spec.rowcol(20, 30)]
    assert east.all() != west.all()


def test_coverage_outside_is_no_data(tiny_world) -> None:  # type: ignore[no-untyped-def]
    w = tiny_world(coverage=box(-5, -5, 80, 65), safety=3.0)
    s = w.stats()
    assert s.nodata_m2 == pytest.approx(20 * 60)
    assert not w.free[w.nodata].any()
    x, y = centres(w)
    # The vehicle keeps its distance from uncharted water too.
    assert not w.safe[(x > 80 - 3.0) & (x < 80)].any()


def test_area_on_land_is_refused(tiny_world) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(AreaOnLandError):
        tiny_world(obstacles=[box(-50, -50, 150, 110)])


def test_grid_is_aligned_and_has_its_margin() -> None:
    area = box(123.4, 567.8, 901.2, 1234.5)
    spec = grid_spec_for(area, GridParams(resolution_m=10, margin_m=200), LOCAL_CRS)
    west, south, east, north = spec.bounds
    for v in spec.bounds:
        assert v % 10 == pytest.approx(0.0, abs=1e-9)
    assert west <= 123.4 - 200 and south <= 567.8 - 200 and east >= 901.2 + 200 and north >= 1234.5 + 200
    assert west > 123.4 - 210 and north < 1234.5 + 210


def test_grid_budget_names_a_resolution_that_fits() -> None:
    area = box(0, 0, 60_000, 55_000)
    params = GridParams(resolution_m=1.0, margin_m=250, max_cells=10_000_000)
    with pytest.raises(GridTooLargeError) as err:
        grid_spec_for(area, params, LOCAL_CRS)
    fit = err.value.suggested_resolution_m
    assert f"--resolution {fit:g}" in str(err.value)
    assert grid_spec_for(area, GridParams(fit, 250, 10_000_000), LOCAL_CRS).cells <= 10_000_000
    mantissa = fit / 10 ** math.floor(math.log10(fit))
    assert mantissa in (1.0, 2.0, 2.5, 5.0)


def test_grid_values_follow_the_paper(tiny_world) -> None:  # type: ignore[no-untyped-def]
    w = tiny_world(obstacles=[box(10, 10, 20, 20)])
    g = w.grid
    assert g.dtype == np.uint8
    assert set(np.unique(g)) == {0, 1}
    assert g[w.spec.rowcol(15, 15)].item() == 0
    assert g[w.spec.rowcol(50, 30)].item() == 1


@pytest.mark.parametrize("widen", [(30.0, 0.0, 0.0, 0.0), (0.0, 12.0, 40.0, 7.0)])
def test_a_crop_of_a_wider_world_is_the_world_built_on_the_narrower_grid(widen: tuple[float, float, float, float]) -> None:
    # Islands near and across the narrower grid's edges, a wall, and a partial chart coverage:
    # the crop must hold what building on the narrower grid holds, cell for cell.
    area = box(0, 0, 100, 60)
    chart = vector_chart(
        obstacles=[Point(30, 30).buffer(8), box(-14, 20, -6, 28), box(95, 55, 120, 70)],
        walls=[LineString([(50, -20), (50, 10)])],
        coverage=box(-60, -60, 160, 110),
    )
    narrow = GridParams(resolution_m=1.0, margin_m=10.0)
    wide = dataclasses.replace(narrow, widen_m=widen)
    big = build_world(area, [chart], grid_spec_for(area, wide, LOCAL_CRS), 3.0)
    spec = grid_spec_for(area, narrow, LOCAL_CRS)
    expected = build_world(area, [chart], spec, 3.0)
    got = cropped(big, spec)
    assert got.spec == spec
    for name in ("free", "nodata", "area_mask", "sea", "safe", "navigable"):
        assert np.array_equal(getattr(got, name), getattr(expected, name)), name
    with pytest.raises(ValueError):
        cropped(expected, grid_spec_for(area, wide, LOCAL_CRS))
