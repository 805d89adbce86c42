"""Gap-filling points (usvplan.fill): where the route goes to search what it missed."""

from __future__ import annotations

import numpy as np
import pytest
from shapely.geometry import Polygon, box

from usvplan.coverage import MissedPatch
from usvplan.fill import gap_targets
from usvplan.world import GridWorld

from .conftest import patch_of

RADIUS = 50.0
#: A straight coast along y = 200 m: land to the north of it.
COAST_Y = 200.0
AREA = box(0.0, 0.0, 300.0, 260.0)


def _patch(world: GridWorld, where: Polygon) -> MissedPatch:
    """The area's water whose cell centres lie in ``where``, as one missed patch."""
    spec = world.spec
    rows, cols = np.indices(world.searchable.shape)
    x, y = spec.xy(rows, cols)
    inside = (x > where.bounds[0]) & (x < where.bounds[2]) & (y > where.bounds[1]) & (y < where.bounds[3])
    return patch_of(world.searchable & inside)


def _cells_xy(world: GridWorld, patch: MissedPatch) -> np.ndarray:
    r, c = np.nonzero(patch.mask)
    x, y = world.spec.xy(r + patch.rows.start, c + patch.cols.start)
    return np.column_stack([x, y])


@pytest.fixture
def coast(tiny_world) -> GridWorld:  # type: ignore[no-untyped-def]
    return tiny_world(AREA, obstacles=[box(-50.0, COAST_Y, 350.0, 320.0)], resolution=5.0, margin=60.0, safety=5.0)


def test_a_strip_along_the_coast_is_visited_from_offshore(coast: GridWorld) -> None:
    # The strip the lane ends leave: 80 m along the coast, from the shore 20 m out.
    strip = _patch(coast, box(110.0, COAST_Y - 20.0, 190.0, COAST_Y))
    first = gap_targets(coast, coast.navigable, [strip], RADIUS, 100.0, (150.0, 20.0))
    off = gap_targets(coast, coast.navigable, [strip], RADIUS, 100.0, (150.0, 20.0), offshore=True)
    # The deepest points lie in the strip, 10 m from the shore, one at each end of it...
    assert len(first) == 2 and all(COAST_Y - y <= 12.5 for _, y in first)
    assert len(off) == 1
    # ...the offshore one as far out as a point that searches the whole strip can be: the strip's
    # cells by the shore, 37.5 m either side of the middle, within 50 m, so 33.1 m below them
    # (2.5 m from the shore), rounded to a cell centre nearer.
    x, y = off[0]
    assert abs(x - 150.0) <= 2.5
    assert 35.6 - 5.0 <= COAST_Y - y <= 35.6
    assert np.hypot(*(_cells_xy(coast, strip) - off[0]).T).max() <= RADIUS


def test_an_offshore_point_searches_all_of_its_patch_and_is_reachable(coast: GridWorld) -> None:
    rng = np.random.default_rng(7)
    spec = coast.spec
    for _ in range(30):
        x0, w = rng.uniform(20.0, 220.0), rng.uniform(10.0, 70.0)
        depth = rng.uniform(5.0, 40.0)
        patch = _patch(coast, box(x0, COAST_Y - depth, x0 + w, COAST_Y))
        got = gap_targets(coast, coast.navigable, [patch], RADIUS, 10.0, (150.0, 20.0), offshore=True)
        assert len(got) == 1
        r, c = spec.rowcol(np.array([got[0][0]]), np.array([got[0][1]]))
        assert coast.navigable[int(r[0]), int(c[0])]
        assert np.hypot(*(_cells_xy(coast, patch) - got[0]).T).max() <= RADIUS


def test_a_patch_no_point_can_search_whole_is_visited_as_before(coast: GridWorld) -> None:
    # 200 m of coast: wider than the footprint, so no one point searches it: the deepest-point rule.
    strip = _patch(coast, box(40.0, COAST_Y - 20.0, 240.0, COAST_Y))
    first = gap_targets(coast, coast.navigable, [strip], RADIUS, 100.0, (150.0, 20.0))
    off = gap_targets(coast, coast.navigable, [strip], RADIUS, 100.0, (150.0, 20.0), offshore=True)
    assert len(first) >= 2 and len(off) >= 2
    # The first point is the deepest point's either way; later ones, on what is left, may search it whole.
    assert off[0] == first[0]
