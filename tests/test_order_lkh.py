"""LKH's tours (usvplan.order.lkh): against brute force, the local search, fixed pairs, starts and unreachable pairs."""

from __future__ import annotations

import math

import numpy as np
import pytest

from usvplan.order import TourProblem, best_tour, lkh_tour, solve, tour_cost
from usvplan.order.lkh import _fixed_width, _places

from .test_order_tour import brute_force, euclidean


def layout_problem(rng: np.random.Generator, stretches: int, points: int, start: bool) -> TourProblem:
    """The layout's form: stretches sailed either way (4 endpoint indices, 2 places) and points (2 indices, 1 place)."""
    pts: list[np.ndarray] = []
    variants: list[tuple[tuple[int, int], ...]] = []
    for _ in range(stretches):
        a = rng.uniform(0.0, 2000.0, 2)
        b = a + rng.uniform(-400.0, 400.0, 2)
        base = len(pts)
        pts += [a, b, b, a]
        variants.append(((base, base + 1), (base + 2, base + 3)))
    for _ in range(points):
        p = rng.uniform(0.0, 2000.0, 2)
        pts += [p, p]
        variants.append(((len(pts) - 2, len(pts) - 1),))
    s = None
    if start:
        s = len(pts)
        pts.append(rng.uniform(0.0, 2000.0, 2))
    return TourProblem(euclidean(np.array(pts)), tuple(variants), s)


def lattice_problem(rows: int, cols: int, seed: int) -> TourProblem:
    """Lanes of a lattice 283 m apart, cut where random islands lie across them, with points along the cuts."""
    rng = np.random.default_rng(seed)
    pts: list[tuple[float, float]] = []
    variants: list[tuple[tuple[int, int], ...]] = []
    for c in range(cols):
        cuts = np.sort(rng.choice(np.arange(1, rows), size=int(rng.integers(0, 3)), replace=False))
        bounds = [0, *cuts.tolist(), rows]
        for lo, hi in zip(bounds[:-1], bounds[1:]):
            a, b = (283.0 * c, 500.0 * lo + 60.0), (283.0 * c, 500.0 * hi - 60.0)
            base = len(pts)
            pts += [a, b, b, a]
            variants.append(((base, base + 1), (base + 2, base + 3)))
            if hi < rows and rng.random() < 0.5:
                p = (283.0 * c + 141.0, 500.0 * hi)
                pts += [p, p]
                variants.append(((len(pts) - 2, len(pts) - 1),))
    return TourProblem(euclidean(np.array(pts)), tuple(variants), None)


def legs(problem: TourProblem, order: tuple[tuple[int, int], ...]) -> list[float]:
    ends = [problem.variants[c][k] for c, k in order]
    out = [float(problem.cost[x[1], y[0]]) for x, y in zip(ends[:-1], ends[1:])]
    if problem.start is not None:
        out.insert(0, float(problem.cost[problem.start, ends[0][0]]))
    return out


@pytest.mark.parametrize("seed", range(12))
def test_lkh_finds_the_optimum_of_small_layout_problems(seed: int) -> None:
    rng = np.random.default_rng(seed)
    problem = layout_problem(rng, stretches=int(rng.integers(3, 6)), points=int(rng.integers(0, 3)), start=bool(seed % 2))
    found = lkh_tour(problem)
    assert found is not None
    assert sorted(c for c, _ in found.order) == list(range(len(problem.variants)))
    assert found.cost == pytest.approx(tour_cost(problem, found.order))
    # LKH works in whole metres: within a metre a transit of the optimum.
    assert found.cost <= brute_force(problem) + len(problem.variants)


@pytest.mark.parametrize("seed", range(8))
def test_best_tour_is_never_longer_than_the_local_search(seed: int) -> None:
    rng = np.random.default_rng(100 + seed)
    problem = layout_problem(rng, stretches=40, points=15, start=seed % 2 == 0)
    own, best = solve(problem), best_tour(problem)
    assert best.cost <= own.cost
    assert sorted(c for c, _ in best.order) == list(range(len(problem.variants)))


def test_fixed_width_costs_read_back_as_the_matrix() -> None:
    w = np.array([[0, 7, 123456], [7, 0, 10], [123456, 10, 0]], dtype=np.int32)
    text = _fixed_width(w)
    assert [int(x) for x in text.split()] == w.ravel().tolist()
    assert text.split()[1] == "000007"


def test_lkh_is_shorter_than_the_local_search_on_lanes_cut_by_islands() -> None:
    """Why the layout asks LKH: on lattice lanes cut by islands it finds much shorter tours (as on the real worlds)."""
    problem = lattice_problem(rows=8, cols=30, seed=3)
    own = solve(problem)
    lkh = lkh_tour(problem)
    assert lkh is not None
    assert lkh.cost < 0.97 * own.cost


def test_a_start_begins_the_tour() -> None:
    rng = np.random.default_rng(7)
    problem = layout_problem(rng, stretches=5, points=2, start=True)
    found = lkh_tour(problem)
    assert found is not None
    assert found.cost == pytest.approx(brute_force(problem), abs=len(problem.variants))
    # The tour's cost includes the way out from the start.
    assert found.cost == pytest.approx(sum(legs(problem, found.order)))


def test_unreachable_pairs_are_crossed_once_between_two_groups() -> None:
    rng = np.random.default_rng(11)
    problem = layout_problem(rng, stretches=12, points=4, start=False)
    cost = problem.cost.copy()
    # Two groups of clusters, no way between them.
    group = np.zeros(cost.shape[0], dtype=bool)
    for c, vs in enumerate(problem.variants):
        for a, b in vs:
            group[[a, b]] = c < 6
    cost[np.ix_(group, ~group)] = np.inf
    cost[np.ix_(~group, group)] = np.inf
    split = TourProblem(cost, problem.variants, None)
    found = lkh_tour(split)
    assert found is not None
    assert sum(math.isinf(x) for x in legs(split, found.order)) == 1
    assert math.isinf(found.cost)


def test_only_places_and_reversible_pairs_go_to_lkh() -> None:
    pts = np.array([[0.0, 0.0], [100.0, 0.0], [100.0, 100.0], [0.0, 100.0]] * 3) + np.repeat(np.arange(3) * 500.0, 4)[:, None]
    # Cells entered at any of four corners: not a symmetric TSP over places.
    cells = tuple(tuple((4 * c + a, 4 * c + b) for a, b in ((0, 2), (2, 0), (1, 3), (3, 1))) for c in range(3))
    problem = TourProblem(euclidean(pts), cells, None)
    assert _places(problem) is None
    assert lkh_tour(problem) is None
    assert best_tour(problem).cost == solve(problem).cost
    # A one-way piece (entered at one end, left at the other) is not a place either.
    one_way = TourProblem(euclidean(pts), tuple(((4 * c, 4 * c + 2),) for c in range(3)), None)
    assert _places(one_way) is None
    # Fewer than three clusters: the local search alone.
    rng = np.random.default_rng(1)
    assert lkh_tour(layout_problem(rng, stretches=2, points=0, start=False)) is None
