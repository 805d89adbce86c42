"""The tour by LKH (Helsgaun's Lin-Kernighan heuristic, through ``elkai``), where the clusters allow it.

The chart-aware layout's clusters are of two kinds: a lane stretch, sailed
either way (two variants, each the other reversed), and a point (one
variant, entered and left at the same place). Such a problem is a
symmetric TSP over places: a stretch is two places joined by a fixed
edge, a point one place, and a dummy place closes the open path (joined
by a fixed edge to the start, when there is one, and for free to every
other place). The fixed edges are kept by adding ``M`` (six longest ways:
more than a move of LKH's, of up to five edges, could save by breaking
one) to every other edge: every tour that keeps them has the same number
of the others, so the order is unchanged. A tour that breaks one anyway
is not taken. LKH then searches
with k-opt moves that the local search of :mod:`usvplan.order.tour`
does not make; on the layout's own problems it finds tours 10 to 35 %
shorter (``docs/benchmarks.md``).

``elkai`` reads LKH's parameters and problem as text. Its public call
sets only the number of runs; the module calls the function it wraps,
``elkai._elkai.solve_problem``, to fix the seed, the precision and the
trials (the version is pinned in ``pyproject.toml``; ``tests/test_order_lkh.py``
checks the call). LKH's own ``FIXED_EDGES_SECTION`` is not read from
text by that build, hence ``M``.

Deterministic: one run, seed 1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from usvplan.order.tour import FloatArray, Tour, TourProblem, solve, tour_cost

#: LKH's trials per run: more than this gained little on the layout's problems and cost seconds.
LKH_TRIALS = 20
#: LKH's INITIAL_PERIOD (of its subgradient ascent), or ``None`` for LKH's default (half the places,
#: at least 100): 100 keeps the ascent's cost from growing with the places on the largest plans
#: (1,000 places: 1.7 s against 2.7 s a tour) for routes within 0.7 % on the test worlds; 50 made
#: them up to 1.5 % longer.
LKH_INITIAL_PERIOD: int | None = 100
#: Fewer clusters than this are left to the local search (LKH needs three places).
MIN_CLUSTERS = 3
#: What a pair of places with no way between them costs LKH, in longest ways.
NO_WAY_TOPS = 10.0
#: What every edge but the fixed ones costs LKH more, in longest ways (more than the five edges a move changes).
FIXED_TOPS = 6.0


def lkh_tour(problem: TourProblem, max_trials: int = LKH_TRIALS) -> Tour | None:
    """The tour LKH finds, or ``None`` where the problem is not of that form or ``elkai`` is missing.

    Parameters
    ----------
    problem
        The clusters: each one place (one variant whose entry and exit have
        the same costs) or a reversible pair (two variants, each the
        other's reverse, by their costs).
    max_trials
        LKH's ``MAX_TRIALS``.

    Returns
    -------
    Tour or None
        The order and its cost (:func:`usvplan.order.tour.tour_cost`).
    """
    try:
        from elkai import _elkai  # type: ignore[import-untyped]
    except ImportError:
        return None
    places = _places(problem)
    if places is None or len(problem.variants) < MIN_CLUSTERS:
        return None
    text = _problem_text(problem, places)
    if text is None:
        return None
    period = "" if LKH_INITIAL_PERIOD is None else f"INITIAL_PERIOD = {LKH_INITIAL_PERIOD}\n"
    params = f"RUNS = 1\nSEED = 1\nPRECISION = 1\nMAX_TRIALS = {int(max_trials)}\n{period}PROBLEM_FILE = :stdin:\n"
    cycle = [v - 1 for v in _elkai.solve_problem(params, text)]
    order = _order(problem, cycle, places)
    return None if order is None else Tour(order, tour_cost(problem, order))


def _same_place(cost: FloatArray, a: int, b: int) -> bool:
    return a == b or (np.array_equal(cost[a], cost[b]) and np.array_equal(cost[:, a], cost[:, b]))


@dataclass(frozen=True)
class _Places:
    """The TSP's places: an endpoint index each (the start last when there is one; the dummy after them).

    ``partner`` is each pair place's partner, ``cluster`` each place's cluster (the start's: none).
    """

    nodes: list[int]
    partner: dict[int, int]
    cluster: list[int]


def _places(problem: TourProblem) -> _Places | None:
    """The problem's places, or ``None`` when a cluster is neither one place nor a reversible pair."""
    cost = problem.cost
    nodes: list[int] = []
    partner: dict[int, int] = {}
    cluster: list[int] = []
    for c, vs in enumerate(problem.variants):
        (a, b) = vs[0]
        if len(vs) == 1 and _same_place(cost, a, b):
            nodes.append(a)
            cluster.append(c)
        elif len(vs) == 2 and _same_place(cost, vs[1][0], b) and _same_place(cost, vs[1][1], a) and not _same_place(cost, a, b):
            partner[len(nodes)], partner[len(nodes) + 1] = len(nodes) + 1, len(nodes)
            nodes += [a, b]
            cluster += [c, c]
        else:
            return None
    if problem.start is not None:
        nodes.append(problem.start)
    return _Places(nodes, partner, cluster)


def _problem_text(problem: TourProblem, places: _Places) -> str | None:
    """The symmetric TSP over the places and the dummy (the last), in metres, as TSPLIB text.

    ``None`` when its tours could overflow LKH's 32-bit costs (the local search then stands).
    """
    n = len(places.nodes) + 1
    sub = problem.cost[np.ix_(places.nodes, places.nodes)]
    both = np.isfinite(sub) & np.isfinite(sub.T)
    sym = np.where(both, 0.5 * (sub + sub.T), np.inf)
    finite = sym[np.isfinite(sym)]
    top = max(float(finite.max()) if finite.size else 1.0, 1.0)
    # No way between two places: as dear as ten of the longest ways (the tours are compared by their
    # true costs afterwards, where such a pair is infinite).
    sym = np.where(np.isfinite(sym), sym, NO_WAY_TOPS * top)
    w = np.zeros((n, n), dtype=np.int64)
    w[:-1, :-1] = np.rint(sym).astype(np.int64)
    fixed = np.zeros((n, n), dtype=bool)
    for i, j in places.partner.items():
        fixed[i, j] = True
    if problem.start is not None:
        fixed[n - 1, n - 2] = fixed[n - 2, n - 1] = True
    # LKH's moves change up to five edges: breaking a fixed edge then costs more than a move can save.
    big = int(math.ceil(FIXED_TOPS * top)) + 1
    w = np.where(fixed, w, w + big)
    np.fill_diagonal(w, 0)
    if n * int(w.max()) >= 2**31:
        return None
    # elkai reads only full matrices from text: one stream of numbers (TSPLIB needs no line per row).
    rows = _fixed_width(w.astype(np.int32))
    head = f"TYPE : TSP\nDIMENSION : {n}\nEDGE_WEIGHT_TYPE : EXPLICIT\nEDGE_WEIGHT_FORMAT : FULL_MATRIX\nEDGE_WEIGHT_SECTION\n"
    return f"{head}{rows}\nEOF\n"


def _fixed_width(w: npt.NDArray[np.int32]) -> str:
    """Non-negative integers as one line of zero-padded decimals, one space after each.

    LKH reads them as decimal (leading zeros change nothing); written by
    numpy, a matrix of a million costs takes a fraction of the time of
    ``str`` on each.
    """
    flat = w.ravel()
    width = len(str(int(flat.max()))) if flat.size else 1
    out = np.full((flat.size, width + 1), ord(" "), dtype=np.uint8)
    rest = flat.copy()
    for k in range(width - 1, -1, -1):
        rest, digit = np.divmod(rest, 10)
        out[:, k] = digit + ord("0")
    return out.tobytes().decode("ascii")


def _order(problem: TourProblem, cycle: list[int], places: _Places) -> tuple[tuple[int, int], ...] | None:
    """The LKH cycle read as (cluster, variant) steps, ``None`` when it broke a fixed edge."""
    partner = places.partner
    dummy = len(places.nodes)
    k = cycle.index(dummy)
    path = cycle[k + 1 :] + cycle[:k]
    if problem.start is not None:
        start = dummy - 1
        if path[-1] == start:
            path.reverse()
        if path[0] != start:
            return None
        path = path[1:]
    order: list[tuple[int, int]] = []
    i = 0
    while i < len(path):
        node = path[i]
        if node not in partner:
            order.append((places.cluster[node], 0))
            i += 1
            continue
        if i + 1 >= len(path) or path[i + 1] != partner[node]:
            return None
        # The pair's first place is the entry of variant 0.
        order.append((places.cluster[node], 0 if partner[node] > node else 1))
        i += 2
    return tuple(order)


def best_tour(problem: TourProblem) -> Tour:
    """The shorter of the local search's tour (:func:`usvplan.order.tour.solve`) and LKH's (:func:`lkh_tour`).

    Both are run: the local search is cheap next to LKH, and keeping the
    shorter makes the result never worse than it.
    """
    own = solve(problem)
    lkh = lkh_tour(problem)
    return lkh if lkh is not None and lkh.cost < own.cost else own
