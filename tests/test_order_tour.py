"""The cluster-ordering GTSP solver: against brute force, known optima, unreachable pairs, validation."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from usvplan.errors import ParameterError
from usvplan.order import Tour, TourProblem, extend, solve, tour_cost

#: Ways to sail a small random cell, entry and exit corner: the first k are offered.
KINDS = ((0, 2), (2, 0), (1, 3), (3, 1))


# ---------------------------------------------------------------- helpers


def euclidean(points: np.ndarray) -> np.ndarray:
    return np.hypot(points[:, None, 0] - points[None, :, 0], points[:, None, 1] - points[None, :, 1])


def random_problem(rng: np.random.Generator, low: int = 4, high: int = 6) -> TourProblem:
    """low..high clusters of 4 corners about a random centre, 1 to 4 variants each; a start 70 % of the time."""
    n = int(rng.integers(low, high + 1))
    points: list[np.ndarray] = []
    variants = []
    for _ in range(n):
        corners = rng.uniform(0.0, 1000.0, 2) + rng.uniform(-100.0, 100.0, (4, 2))
        base = len(points)
        points.extend(corners)
        variants.append(tuple((base + a, base + b) for a, b in KINDS[: int(rng.integers(1, 5))]))
    start = len(points) if rng.random() < 0.7 else None
    points.append(rng.uniform(0.0, 1000.0, 2))
    return TourProblem(euclidean(np.array(points)), tuple(variants), start)


def brute_force(problem: TourProblem) -> float:
    """The optimum: every order of the clusters, the best variants for each by dynamic programming.

    Vectorised over the orders: ``reach[o, k]`` is the cheapest way along
    order ``o`` so far that leaves its last cluster by variant ``k``.
    """
    n = len(problem.variants)
    v = max(len(ways) for ways in problem.variants)
    # Pad with copies of variant 0: a copy never beats the original.
    padded = [[w[k] if k < len(w) else w[0] for k in range(v)] for w in problem.variants]
    ent = np.array([[a for a, _ in ways] for ways in padded])
    ext = np.array([[b for _, b in ways] for ways in padded])
    orders = np.array(list(itertools.permutations(range(n))))
    first = ent[orders[:, 0]]
    reach = np.zeros(first.shape) if problem.start is None else problem.cost[problem.start, first]
    for step in range(1, n):
        hop = problem.cost[ext[orders[:, step - 1]][:, :, None], ent[orders[:, step]][:, None, :]]
        reach = (reach[:, :, None] + hop).min(axis=1)
    return float(reach.min())


def assert_valid(problem: TourProblem, tour: Tour) -> None:
    """Every cluster once, with a variant it has, and the cost that tour_cost gives."""
    assert sorted(c for c, _ in tour.order) == list(range(len(problem.variants)))
    assert all(0 <= k < len(problem.variants[c]) for c, k in tour.order)
    assert tour.cost == tour_cost(problem, tour.order)


def transits(problem: TourProblem, tour: Tour) -> list[float]:
    ends = [problem.variants[c][k] for c, k in tour.order]
    legs = [problem.cost[problem.start, ends[0][0]]] if problem.start is not None else []
    return legs + [problem.cost[a[1], b[0]] for a, b in itertools.pairwise(ends)]


# ------------------------------------------------------------- optimality


def test_optimal_on_small_random_instances() -> None:
    # Seed 0 is the first seed tried; on it the solver is optimal on all 30.
    # It is a local search, so not on every instance: see the next test.
    rng = np.random.default_rng(0)
    for number in range(30):
        problem = random_problem(rng)
        tour = solve(problem)
        assert_valid(problem, tour)
        optimum = brute_force(problem)
        assert tour.cost == pytest.approx(optimum, rel=1e-9), f"instance {number}"


def test_near_optimal_on_many_small_instances() -> None:
    # On 300 such instances (seed 1) the tour is optimal on all but 9: local
    # optima of the neighbourhood, which sees one Or-opt or 2-opt move at a
    # time and re-selects variants only near it. (Of the two above 5 %, the
    # worst, 14.1 % above, has no single move out even with every variant
    # re-selected; the other has one, whose gain needs variants re-selected
    # beyond the move's windows.) Asserted: the measured figures with a little
    # room, at most 5 % of the instances above the optimum, none by over 15 %.
    rng = np.random.default_rng(1)
    ratios = []
    for _ in range(300):
        problem = random_problem(rng)
        ratios.append(solve(problem).cost / brute_force(problem))
    ratio = np.array(ratios)
    assert ratio.min() >= 1.0 - 1e-9
    assert np.count_nonzero(ratio > 1.0 + 1e-9) <= 15
    assert ratio.max() <= 1.15


def line_problem(n: int = 8) -> tuple[TourProblem, list[int]]:
    """Segment c (labels shuffled) is [10 c, 10 c + 6] on the x axis, either way; the start at x = -4; and the labels."""
    label = [5, 2, 7, 0, 3, 6, 1, 4][:n]
    points = np.zeros((2 * n + 1, 2))
    variants: list[tuple[tuple[int, int], ...]] = [()] * n
    for c in range(n):
        points[2 * c, 0], points[2 * c + 1, 0] = 10.0 * c, 10.0 * c + 6.0
        variants[label[c]] = ((2 * c, 2 * c + 1), (2 * c + 1, 2 * c))
    points[2 * n, 0] = -4.0
    return TourProblem(euclidean(points), tuple(variants), 2 * n), label


def test_clusters_on_a_line() -> None:
    # The one optimum sails the segments left to right, each from its left end: 8 transits of 4 m.
    n = 8
    problem, label = line_problem(n)
    tour = solve(problem)
    assert tour.order == tuple((label[c], 0) for c in range(n))
    assert tour.cost == pytest.approx(4.0 * n)
    # Without a start it may sail either way, but not pay the first 4 m.
    free = solve(TourProblem(problem.cost, problem.variants))
    assert free.cost == pytest.approx(4.0 * (n - 1))
    assert free.order in (tuple((label[c], 0) for c in range(n)), tuple((label[c], 1) for c in reversed(range(n))))


def test_extend_inserts_each_missing_segment_in_its_own_gap() -> None:
    # Every other segment toured left to right: each of the others is cheapest in the gap it
    # belongs to (4 + 4 m for the 14 m it replaces), sailed left to right, the last after the end.
    problem, label = line_problem()
    partial = [(label[c], 0) for c in range(0, 8, 2)]
    tour = extend(problem, partial, max_rounds=0)
    assert tour.order == tuple((label[c], 0) for c in range(8))
    assert tour.cost == pytest.approx(32.0)


def test_extend_from_the_wrong_way_round_is_mended_by_the_local_search() -> None:
    problem, label = line_problem()
    backwards = [(label[c], 1) for c in reversed(range(0, 8, 2))]
    assert extend(problem, backwards, max_rounds=0).cost > 32.0 + 1.0
    assert extend(problem, backwards).cost == pytest.approx(32.0)


def test_extend_never_lengthens_the_tour_it_starts_from() -> None:
    rng = np.random.default_rng(7)
    for _ in range(40):
        problem = random_problem(rng, 5, 9)
        greedy = solve(problem, max_rounds=0)
        tour = extend(problem, greedy.order)
        assert_valid(problem, tour)
        assert tour.cost <= greedy.cost + 1e-9
        # From a tour of some of the clusters, a tour of all of them.
        some = [step for step in greedy.order if step[0] % 3]
        assert_valid(problem, extend(problem, some))
    # From none: every cluster inserted, then improved.
    problem = random_problem(rng, 6, 6)
    assert extend(problem, []).cost <= 1.15 * brute_force(problem)


@pytest.mark.parametrize(("order", "words"), [([(0, 0), (0, 1)], "twice"), ([(0, 2)], "no cluster"), ([(2, 0)], "no cluster")])
def test_extend_validation(order: list[tuple[int, int]], words: str) -> None:
    problem = TourProblem(np.ones((4, 4)), (((0, 1), (1, 0)), ((2, 3), (3, 2))))
    with pytest.raises(ParameterError, match=words):
        extend(problem, order)


def test_asymmetric_costs_against_brute_force() -> None:
    # Currents: a transit one way may cost up to half as much again as the other.
    # Measured: optimal on 19 of the 20, 7.8 % above on one (a local optimum
    # as in the test above); asserted: within 10 % on all, that with room.
    rng = np.random.default_rng(7)
    for number in range(20):
        base = random_problem(rng)
        skewed = base.cost * rng.uniform(1.0, 1.5, base.cost.shape)
        problem = TourProblem(skewed, base.variants, base.start)
        tour = solve(problem)
        assert_valid(problem, tour)
        assert tour.cost <= brute_force(problem) * 1.10, f"instance {number}"


def test_local_search_shortens_the_greedy_tour() -> None:
    rng = np.random.default_rng(3)
    problem = random_problem(rng, 150, 150)
    greedy = solve(problem, max_rounds=0)
    tour = solve(problem)
    assert_valid(problem, greedy)
    assert_valid(problem, tour)
    assert tour.cost < 0.95 * greedy.cost


# ------------------------------------------------------- unreachable pairs


def test_avoids_an_unreachable_pair_that_greedy_takes() -> None:
    # Point clusters S (start), A, B, C: A is nearest the start, but nothing
    # can be reached from A, so a greedy tour that goes there first is stuck.
    points = np.array([[0.0, 0.0], [1.0, 0.0], [3.0, 1.0], [10.0, 0.0]])
    cost = euclidean(points)
    cost[1, 2] = cost[1, 3] = np.inf
    problem = TourProblem(cost, (((1, 1),), ((2, 2),), ((3, 3),)), 0)
    assert math.isinf(solve(problem, max_rounds=0).cost)
    tour = solve(problem)
    assert math.isfinite(tour.cost)
    assert tour.order[-1] == (0, 0)
    assert tour.cost == pytest.approx(brute_force(problem))


def test_unreachable_pairs_in_a_larger_instance_are_avoided() -> None:
    # Forbid half of all transits at random, but keep a finite tour: the
    # clusters in index order, each sailed by variant 0.
    rng = np.random.default_rng(11)
    problem = random_problem(rng, 40, 40)
    cost = problem.cost.copy()
    cost[rng.random(cost.shape) < 0.5] = np.inf
    ends = [ways[0] for ways in problem.variants]
    if problem.start is not None:
        cost[problem.start, ends[0][0]] = problem.cost[problem.start, ends[0][0]]
    for a, b in itertools.pairwise(ends):
        cost[a[1], b[0]] = problem.cost[a[1], b[0]]
    blocked = TourProblem(cost, problem.variants, problem.start)
    tour = solve(blocked)
    assert_valid(blocked, tour)
    assert math.isfinite(tour.cost)


def test_no_finite_tour_gives_inf_with_fewest_unreachable_transits() -> None:
    # Point clusters A, B, C after a start S: nothing reaches C, and A cannot
    # reach B. Every tour has an unreachable transit (into C); the best have
    # only that one (C, B, A or A, C, B...), none the two of C, A, B.
    cost = np.full((4, 4), 10.0)
    cost[:, 3] = np.inf
    cost[1, 2] = np.inf
    problem = TourProblem(cost, (((1, 1),), ((2, 2),), ((3, 3),)), 0)
    tour = solve(problem)
    assert_valid(problem, tour)
    assert math.isinf(tour.cost)
    assert sum(math.isinf(leg) for leg in transits(problem, tour)) == 1


# ------------------------------------------------------------ small cases


def test_one_cluster_takes_its_cheapest_entry() -> None:
    cost = np.array([[0.0, 5.0, 3.0, 9.0], [5.0, 0.0, 1.0, 1.0], [3.0, 1.0, 0.0, 1.0], [9.0, 1.0, 1.0, 0.0]])
    problem = TourProblem(cost, (((1, 2), (2, 1), (3, 3)),), 0)
    assert solve(problem) == Tour(((0, 1),), 3.0)
    assert solve(TourProblem(cost, problem.variants)) == Tour(((0, 0),), 0.0)


def test_no_clusters() -> None:
    assert solve(TourProblem(np.zeros((1, 1)), (), 0)) == Tour((), 0.0)


def test_single_variant_clusters_and_mixed_counts() -> None:
    rng = np.random.default_rng(5)
    points = rng.uniform(0.0, 1000.0, (31, 2))
    variants = tuple(((c, c),) if c % 3 else ((c, c + 1), (c + 1, c)) for c in range(0, 30, 2))
    problem = TourProblem(euclidean(points), variants, 30)
    tour = solve(problem)
    assert_valid(problem, tour)
    assert tour.cost <= solve(problem, max_rounds=0).cost


def test_deterministic() -> None:
    rng = np.random.default_rng(9)
    problem = random_problem(rng, 120, 120)
    again = TourProblem(problem.cost.copy(), problem.variants, problem.start)
    first = solve(problem)
    assert solve(problem) == first
    assert solve(again) == first
    assert_valid(problem, first)


def test_few_neighbours_and_rounds_still_give_a_tour() -> None:
    rng = np.random.default_rng(4)
    problem = random_problem(rng, 60, 60)
    for tour in (solve(problem, neighbours=1), solve(problem, max_rounds=1)):
        assert_valid(problem, tour)
        assert tour.cost <= solve(problem, max_rounds=0).cost


# ------------------------------------------------------------- validation


@pytest.mark.parametrize(
    ("cost", "variants", "start", "words"),
    [
        (np.zeros((2, 3)), (((0, 1),),), None, "square"),
        (np.zeros(4), (((0, 1),),), None, "square"),
        (np.array([[0.0, np.nan], [1.0, 0.0]]), (((0, 1),),), None, "NaN"),
        (np.array([[0.0, -1.0], [1.0, 0.0]]), (((0, 1),),), None, "-1"),
        (np.array([[0.0, -np.inf], [1.0, 0.0]]), (((0, 1),),), None, "-inf"),
        (np.zeros((2, 2)), (((0, 2),),), None, "0..1"),
        (np.zeros((2, 2)), (((0, 1),), ()), None, "cluster 1"),
        (np.zeros((2, 2)), (((0, 1, 1),),), None, "pair"),
        (np.zeros((2, 2)), (((0, 1.5),),), None, "integer"),
        (np.zeros((2, 2)), (((0, 1),),), 2, "start"),
        (np.zeros((2, 2)), (((0, 1),),), True, "start"),
        ([["a", "b"], ["c", "d"]], (((0, 1),),), None, "numbers"),
    ],
)
def test_problem_validation(cost: object, variants: object, start: object, words: str) -> None:
    with pytest.raises(ParameterError, match=words):
        TourProblem(cost, variants, start)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("order", "words"),
    [
        (((0, 0),), "misses cluster 1"),
        (((0, 0), (0, 1)), "twice"),
        (((0, 0), (1, 2)), "no cluster"),
        (((0, 0), (2, 0)), "no cluster"),
        (((0, 0), (1,)), "pair"),
        (((0, 0), (1, True)), "pair"),
    ],
)
def test_tour_cost_validation(order: object, words: str) -> None:
    problem = TourProblem(np.ones((4, 4)), (((0, 1), (1, 0)), ((2, 3), (3, 2))))
    with pytest.raises(ParameterError, match=words):
        tour_cost(problem, order)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("options", "words"),
    [({"max_rounds": -1}, "max_rounds"), ({"neighbours": 0}, "neighbours"), ({"neighbours": 2.5}, "neighbours")],
)
def test_solve_validation(options: dict[str, object], words: str) -> None:
    problem = TourProblem(np.ones((2, 2)), (((0, 1),),))
    with pytest.raises(ParameterError, match=words):
        solve(problem, **options)  # type: ignore[arg-type]


def test_tour_cost_sums_the_transits() -> None:
    cost = np.arange(25, dtype=float).reshape(5, 5)
    problem = TourProblem(cost, (((0, 1),), ((2, 3),)), 4)
    # start 4 -> entry 2, exit 3 -> entry 0
    assert tour_cost(problem, [(1, 0), (0, 0)]) == cost[4, 2] + cost[3, 0]
