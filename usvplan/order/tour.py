"""An open generalised travelling salesman path over the search clusters.

A cluster (a boustrophedon cell, a coast pass) is sailed in one of a few
*variants*, each an (entry endpoint, exit endpoint) pair: a cell entered at
one of its four corners, a pass sailed either way. Between clusters the
vehicle transits, at ``cost[exit, entry]`` metres. :func:`solve` chooses the
order of the clusters and one variant each so that the transits, from the
start to the first entry and from each exit to the next entry, add up to
little: a generalised TSP path (no return to the start).

The solver is deterministic (no randomness, no clock):

1. *construction*: greedy nearest (the unvisited cluster and variant whose
   entry is cheapest from the current exit), from the start or, without
   one, the best of the greedy tours begun at cluster 0 and at the two ends
   of a double sweep of the cluster distances;
2. *improvement*, in rounds until a round changes nothing or
   ``max_rounds``: first the variants are re-selected for the fixed order
   by dynamic programming over the layered graph of the variants (optimal
   for the order, O(n v^2)); then a descent by Or-opt (a block of 1 to 3
   clusters moved, perhaps reversed, into a gap next to one of the
   ``neighbours`` nearest clusters of its ends, or to either end) and 2-opt
   (a run of 3 or more reversed so that it ends next to one of a cluster's
   nearest, or at an end of the path).

Each move is costed with the variants re-selected, by the same dynamic
programme, in short windows around the transits it changes (the block, and
two clusters on either side of the gap and of the hole it leaves). A
reversed run sails each cluster inside it the other way when the cluster
has that variant; the variants of clusters that have not are re-selected
over the run once it is made. A lower bound (cheapest transits between the
clusters, with the slack of the kept ones) screens the candidates first.
The descent evaluates the moves from all the clusters queued at once
(vectorised), makes the best of each that do not meet, best first, and
queues the clusters around those made (a "don't look" bit), until no move
from any queued cluster improves.

Moves are taken only when they shorten the tour by more than
:data:`REL_TOL` of it, so the search ends. Unreachable pairs (``np.inf``)
are costed as a penalty larger than any tour without one, so a tour with
fewer of them is always preferred; a tour is returned even when none
without them is found (its cost is then ``inf``). A local search, it is
not exact: see ``tests/test_order_tour.py`` for how often it misses the
optimum of small instances.
"""

from __future__ import annotations

import math
import operator
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
import numpy.typing as npt

from usvplan.errors import ParameterError

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.intp]
BoolArray = npt.NDArray[np.bool_]
Step = tuple[int, int]

#: A move is taken only when it shortens the tour by more than this share of its cost.
REL_TOL = 1e-9
#: Longest block of consecutive clusters that Or-opt moves.
MAX_BLOCK = 3
#: Float64 elements gathered at once when measuring cluster distances (16 MB).
_CHUNK = 1 << 21

_SHIFT, _REVERSE = range(2)  # Or-opt, 2-opt


# ------------------------------------------------------------------ problem


@dataclass(frozen=True, eq=False)
class TourProblem:
    """Clusters to order, their variants, and the transit costs between endpoints.

    Compared by identity (``eq=False``): a cost matrix has no single truth value.

    Attributes
    ----------
    cost
        (m, m) transit cost between endpoints, metres: ``cost[a, b]`` from
        endpoint ``a`` to endpoint ``b``; may be asymmetric; ``np.inf`` where
        there is no way. Held as float64 (not copied when it already is).
    variants
        Per cluster, its allowed (entry endpoint, exit endpoint) pairs.
    start
        Endpoint where the vehicle starts (one of no cluster), or ``None`` to
        start at any cluster for free.

    Raises
    ------
    ParameterError
        The matrix is not square, has NaN or a negative cost; an endpoint is
        out of range; a cluster has no variant.
    """

    cost: FloatArray
    variants: tuple[tuple[tuple[int, int], ...], ...]
    start: int | None = None

    def __post_init__(self) -> None:
        cost = _checked_cost(self.cost)
        m = cost.shape[0]
        object.__setattr__(self, "cost", cost)
        object.__setattr__(self, "variants", _checked_variants(self.variants, m))
        if self.start is not None:
            object.__setattr__(self, "start", _checked_endpoint(self.start, m, "start", "must be"))


@dataclass(frozen=True)
class Tour:
    """A solution of a :class:`TourProblem`.

    Attributes
    ----------
    order
        (cluster index, variant index) in sailing order, every cluster once.
    cost
        Total transit cost, metres: start to the first entry (when there is
        a start), then each exit to the next entry; ``inf`` when the tour
        needs a pair with no way.
    """

    order: tuple[tuple[int, int], ...]
    cost: float


def tour_cost(problem: TourProblem, order: Iterable[tuple[int, int]]) -> float:
    """Total transit cost of sailing the clusters in ``order``, metres.

    Parameters
    ----------
    problem
        The clusters and costs.
    order
        (cluster index, variant index) pairs in sailing order, every cluster
        exactly once.

    Returns
    -------
    float
        Start to the first entry (when the problem has a start), plus each
        exit to the next entry; ``inf`` when a transit has no way.

    Raises
    ------
    ParameterError
        ``order`` misses or repeats a cluster, or names one or a variant
        that does not exist.
    """
    steps = _checked_order(problem, order)
    if not steps:
        return 0.0
    ends = np.array([problem.variants[c][k] for c, k in steps], dtype=np.intp)
    legs = problem.cost[ends[:-1, 1], ends[1:, 0]].tolist()
    if problem.start is not None:
        legs.append(float(problem.cost[problem.start, ends[0, 0]]))
    return math.fsum(legs)


def _checked_cost(cost: Any) -> FloatArray:
    try:
        matrix = np.asarray(cost, dtype=np.float64)
    except (TypeError, ValueError):
        raise ParameterError("cost", "must be a square matrix of numbers (metres)") from None
    if matrix.ndim != 2 or matrix.shape[0] != matrix.shape[1]:
        raise ParameterError("cost", f"must be a square (m, m) matrix, not of shape {matrix.shape}")
    if matrix.size:
        # One pass finds both: min() is NaN when any entry is.
        low = float(matrix.min())
        if math.isnan(low):
            a, b = np.argwhere(np.isnan(matrix))[0]
            raise ParameterError("cost", f"has NaN at [{a}, {b}]; give np.inf where there is no way")
        if low < 0:
            a, b = np.argwhere(matrix < 0)[0]
            raise ParameterError("cost", f"has {matrix[a, b]:g} at [{a}, {b}]; transit costs are metres, 0 or more")
    return matrix


def _checked_variants(variants: Any, m: int) -> tuple[tuple[Step, ...], ...]:
    try:
        clusters = [list(ways) for ways in variants]
    except TypeError:
        raise ParameterError(
            "variants", "must be a sequence of clusters, each a sequence of (entry, exit) pairs"
        ) from None
    checked = []
    for c, ways in enumerate(clusters):
        if not ways:
            raise ParameterError("variants", f"of cluster {c} are none; give at least one (entry, exit) pair")
        checked.append(tuple(_checked_pair(pair, m, c, k) for k, pair in enumerate(ways)))
    return tuple(checked)


def _checked_pair(pair: Any, m: int, c: int, k: int) -> Step:
    try:
        entry, exit_ = pair
    except (TypeError, ValueError):
        raise ParameterError(
            "variants", f"of cluster {c}: variant {k} is {pair!r}, not an (entry, exit) pair"
        ) from None
    where = f"of cluster {c}: variant {k} has an endpoint that must be"
    return _checked_endpoint(entry, m, "variants", where), _checked_endpoint(exit_, m, "variants", where)


def _checked_endpoint(value: Any, m: int, param: str, lead: str) -> int:
    if isinstance(value, bool | np.bool_) or not isinstance(value, int | np.integer):
        raise ParameterError(param, f"{lead} an endpoint index (an integer), not {value!r}")
    if not 0 <= value < m:
        span = f"in 0..{m - 1}" if m else "of the cost matrix, which has none"
        raise ParameterError(param, f"{lead} an endpoint index {span}, not {value}")
    return int(value)


def _checked_order(problem: TourProblem, order: Iterable[tuple[int, int]], complete: bool = True) -> list[Step]:
    n = len(problem.variants)
    steps: list[Step] = []
    seen = np.zeros(n, dtype=bool)
    for item in order:
        try:
            c, k = (_as_int(v) for v in item)
        except (TypeError, ValueError):
            raise ParameterError("order", f"has {item!r}, not a (cluster, variant) pair of integers") from None
        if not 0 <= c < n or not 0 <= k < len(problem.variants[c]):
            raise ParameterError("order", f"has {(c, k)}, which is no cluster and variant of the problem")
        if seen[c]:
            raise ParameterError("order", f"sails cluster {c} twice")
        seen[c] = True
        steps.append((c, k))
    if complete and len(steps) != n:
        raise ParameterError("order", f"misses cluster {int(np.flatnonzero(~seen)[0])}; every cluster is sailed once")
    return steps


def _as_int(value: Any) -> int:
    # A bool is an int to Python, but never a count or an index here.
    if isinstance(value, bool | np.bool_):
        raise TypeError("a bool is not an integer here")
    return operator.index(value)


def _checked_count(value: Any, param: str, minimum: int) -> int:
    try:
        count = _as_int(value)
    except TypeError:
        raise ParameterError(param, f"must be an integer, not {value!r}") from None
    if count < minimum:
        raise ParameterError(param, f"must be {minimum} or more, not {count}")
    return count


# ------------------------------------------------------------------- solver


def solve(problem: TourProblem, *, max_rounds: int = 50, neighbours: int = 12) -> Tour:
    """Order the clusters and choose their variants for short transits.

    Parameters
    ----------
    problem
        The clusters, their variants and the transit costs.
    max_rounds
        Most improvement rounds (each: every variant re-selected for the
        order, then Or-opt and 2-opt until none improves); 0 returns the
        greedy construction.
    neighbours
        How many nearest clusters (by the cheapest transit between their
        endpoints, either way) each cluster's moves look next to.

    Returns
    -------
    Tour
        The order, and its cost in metres as :func:`tour_cost` gives it.

    Raises
    ------
    ParameterError
        ``max_rounds`` below 0, or ``neighbours`` below 1.
    """
    model, rounds = _checked_model(problem, max_rounds, neighbours)
    if model is None:
        return Tour((), 0.0)
    return _improved(problem, model, *_construct(model), rounds)


def _checked_model(problem: TourProblem, max_rounds: int, neighbours: int) -> tuple[_Model | None, int]:
    """The search's model of ``problem`` (``None`` where it has no cluster) and its rounds, the counts checked as :func:`solve` says."""
    rounds = _checked_count(max_rounds, "max_rounds", 0)
    near = _checked_count(neighbours, "neighbours", 1)
    return (_model(problem, near) if problem.variants else None), rounds


def _improved(problem: TourProblem, model: _Model, clusters: IntArray, variants: IntArray, rounds: int) -> Tour:
    """The tour from ``clusters`` and ``variants``, after up to ``rounds`` improvement rounds."""
    if rounds:
        path = _Path(model, clusters, variants)
        _improve(path, rounds)
        clusters, variants = path.clu[1:-1], path.var[1:-1]
    order = tuple(zip(clusters.tolist(), variants.tolist(), strict=True))
    return Tour(order, tour_cost(problem, order))


def extend(problem: TourProblem, order: Iterable[tuple[int, int]], *, max_rounds: int = 50, neighbours: int = 12) -> Tour:
    """A tour of all the clusters from a tour of some of them: the others inserted, then improved.

    The layout's later rounds add a few clusters (gap points) to a tour
    already solved, or take some out: started from that tour, the local
    search keeps what the earlier solve found (by LKH, often shorter than
    the local search finds from scratch) and costs a fraction of a new solve.

    Parameters
    ----------
    problem
        The clusters, their variants and the transit costs.
    order
        (cluster index, variant index) pairs of some of the clusters, each
        at most once, in sailing order. Every other cluster is inserted, in
        the order of its index, in the gap and variant where it adds least
        to the transits.
    max_rounds, neighbours
        As for :func:`solve`, which returns the same kind of :class:`Tour`
        and raises the same errors for them; ``order`` raises
        :class:`ParameterError` too where it repeats a cluster or names one,
        or a variant, that does not exist.
    """
    steps = _checked_order(problem, order, complete=False)
    model, rounds = _checked_model(problem, max_rounds, neighbours)
    if model is None:
        return Tour((), 0.0)
    clusters = np.array([c for c, _ in steps], dtype=np.intp)
    variants = np.array([k for _, k in steps], dtype=np.intp)
    seen = np.zeros(len(problem.variants), dtype=bool)
    seen[clusters] = True
    for c in np.flatnonzero(~seen):
        clusters, variants = _inserted(model, clusters, variants, int(c))
    return _improved(problem, model, clusters, variants, rounds)


def _inserted(model: _Model, clusters: IntArray, variants: IntArray, c: int) -> tuple[IntArray, IntArray]:
    """The path with cluster ``c`` inserted in the gap, and the variant, that add least to its transits (penalised)."""
    get = model.costs.get
    m = clusters.size
    ent, ext = model.ent[c], model.ext[c]
    into = np.zeros((m + 1, ent.size))  # from the cluster before gap g into c
    out = np.zeros((m + 1, ent.size))  # from c into the cluster after gap g
    old = np.zeros(m + 1)  # the transit that gap g replaces
    if m:
        exits, entries = model.ext[clusters, variants], model.ent[clusters, variants]
        into[1:] = get(exits[:, None], ent[None, :])
        out[:-1] = get(ext[None, :], entries[:, None])
        old[1:-1] = get(exits[:-1], entries[1:])
    if model.start is not None:
        into[0] = get(model.start, ent)
        if m:
            old[0] = get(model.start, entries[0])
    g, k = divmod(int(np.argmin(into + out - old[:, None])), ent.size)
    return np.insert(clusters, g, c), np.insert(variants, g, k)


@dataclass(frozen=True, eq=False)
class _Costs:
    """The problem's matrix as the solver reads it: ``inf`` read as a penalty."""

    matrix: FloatArray
    penalty: float
    has_inf: bool

    @classmethod
    def of(cls, matrix: FloatArray, n: int) -> _Costs:
        top = float(matrix.max())
        has_inf = math.isinf(top)
        if has_inf:
            top = float(matrix.max(initial=0.0, where=np.isfinite(matrix)))
        # A tour has n transits of at most `top` each, so one penalty outweighs
        # every tour without one: fewer unreachable transits always win.
        return cls(matrix, (n + 1) * max(top, 1.0), has_inf)

    def get(self, a: Any, b: Any) -> Any:
        """Costs from endpoints ``a`` to endpoints ``b`` (broadcast), metres."""
        values = self.matrix[a, b]
        # Clamping each read is cheaper than a penalised copy of a large matrix.
        return np.minimum(values, self.penalty) if self.has_inf else values


@dataclass(frozen=True, eq=False)
class _Model:
    """The problem as arrays. Clusters with fewer variants repeat variant 0 to fill ``v``."""

    costs: _Costs
    ent: IntArray  # (n, v) entry endpoint of each variant
    ext: IntArray  # (n, v) exit endpoint of each variant
    swap: IntArray  # (n, v) the variant sailing the other way, or the variant itself if there is none
    refit: BoolArray  # (n,) reversing the cluster may call for another variant than its swap
    near: IntArray  # (n, k) nearest clusters, nearest first
    bound: FloatArray  # (n + 2, n + 2) cheapest transit between nodes (0 start, c + 1 cluster c, n + 1 end)
    start: int | None
    firsts: tuple[int, ...]  # clusters to begin the greedy with, when there is no start


def _model(problem: TourProblem, neighbours: int) -> _Model:
    n = len(problem.variants)
    v = max(len(ways) for ways in problem.variants)
    ent = np.empty((n, v), dtype=np.intp)
    ext = np.empty((n, v), dtype=np.intp)
    swap = np.empty((n, v), dtype=np.intp)
    refit = np.zeros(n, dtype=bool)
    for c, ways in enumerate(problem.variants):
        # Duplicates of variant 0 come after it, so argmin never picks them.
        padded = ways + (ways[0],) * (v - len(ways))
        ent[c], ext[c] = zip(*padded, strict=True)
        first = {pair: k for k, pair in reversed(list(enumerate(ways)))}
        swap[c] = [first.get((b, a), k) for k, (a, b) in enumerate(padded)]
        refit[c] = len(set(ways)) > 1 and any((b, a) not in first for a, b in ways)
    costs = _Costs.of(problem.cost, n)
    hop = _cluster_distance(costs, ent, ext)
    bound = np.zeros((n + 2, n + 2))
    bound[1:-1, 1:-1] = hop
    if problem.start is not None:
        bound[0, 1:-1] = costs.get(problem.start, ent).min(axis=1)
    dist = np.minimum(hop, hop.T)
    # Above every penalty, so that a cluster is never its own neighbour.
    np.fill_diagonal(dist, np.inf)
    near = _nearest(dist, min(neighbours, n - 1))
    firsts = _double_sweep(dist) if problem.start is None else ()
    return _Model(costs, ent, ext, swap, refit, near, bound, problem.start, firsts)


def _cluster_distance(costs: _Costs, ent: IntArray, ext: IntArray) -> FloatArray:
    """(n, n) cheapest transit from any exit of a cluster to any entry of another, metres."""
    n, v = ent.shape
    m = costs.matrix.shape[0]
    rows = max(1, min(n, _CHUNK // (v * m)))
    # Reused buffers: fresh large arrays each chunk would be page-faulted anew.
    gathered = np.empty((rows * v, m))
    nearest_exit = np.empty((rows, m))
    hop = np.empty((n, n))
    for lo in range(0, n, rows):
        hi = min(n, lo + rows)
        size = hi - lo
        np.take(costs.matrix, ext[lo:hi].ravel(), axis=0, out=gathered[: size * v])
        np.min(gathered[: size * v].reshape(size, v, m), axis=1, out=nearest_exit[:size])
        hop[lo:hi] = nearest_exit[:size][:, ent.ravel()].reshape(size, n, v).min(axis=2)
    return np.minimum(hop, costs.penalty, out=hop)


def _nearest(dist: FloatArray, k: int) -> IntArray:
    n = dist.shape[0]
    if k == 0:
        return np.empty((n, 0), dtype=np.intp)
    part = np.argpartition(dist, k - 1, axis=1)[:, :k]
    rank = np.argsort(np.take_along_axis(dist, part, axis=1), axis=1, kind="stable")
    return np.take_along_axis(part, rank, axis=1)


def _double_sweep(dist: FloatArray) -> tuple[int, ...]:
    """Cluster 0 and the two ends of a double sweep: open paths tend to start far out."""
    reach = np.where(np.isinf(dist), -1.0, dist)
    far = int(np.argmax(reach[0]))
    farther = int(np.argmax(reach[far]))
    return tuple(dict.fromkeys((0, far, farther)))


# ------------------------------------------------------------- construction


def _construct(model: _Model) -> tuple[IntArray, IntArray]:
    """Greedy nearest from the start, or the best greedy from ``model.firsts``."""
    if model.start is not None:
        clusters, variants, _ = _greedy(model, None)
        return clusters, variants
    tries = [_greedy(model, first) for first in model.firsts]
    best = min(range(len(tries)), key=lambda t: tries[t][2])
    return tries[best][0], tries[best][1]


def _greedy(model: _Model, first: int | None) -> tuple[IntArray, IntArray, float]:
    """Clusters and variants appended cheapest entry first, and their cost (penalised), metres."""
    n, v = model.ent.shape
    get = model.costs.get
    clusters = np.empty(n, dtype=np.intp)
    variants = np.empty(n, dtype=np.intp)
    rest = np.arange(n)
    total = 0.0
    here = model.start
    for t in range(n):
        if here is None:
            # No start: begin at `first`, leaving by the exit nearest another cluster.
            assert first is not None
            c = first
            others = model.ent[rest[rest != c]].ravel()
            k = int(np.argmin(get(model.ext[c][:, None], others[None, :]).min(axis=1))) if others.size else 0
            a = int(np.flatnonzero(rest == c)[0])
        else:
            hop = get(here, model.ent[rest])
            a, k = divmod(int(np.argmin(hop)), v)
            c = int(rest[a])
            total += float(hop[a, k])
        clusters[t], variants[t] = c, k
        here = int(model.ext[c, k])
        rest = np.delete(rest, a)
    return clusters, variants, total


# --------------------------------------------------------------------- path


class _Path:
    """A tour being improved, by position, with the arrays the moves read.

    Positions 1..n hold the clusters; 0 is the start and n + 1 the free end
    of the open path, so that every cluster has a position on either side.
    The ends have ``v`` identical variants, so that a window of free
    variants may take them in; endpoint 0 stands in where they have none,
    and the weights ``f`` and ``t`` zero the transits it stands for.
    """

    def __init__(self, model: _Model, clusters: IntArray, variants: IntArray) -> None:
        n = clusters.size
        v = model.ent.shape[1]
        self.model = model
        self.n = n
        self.clu = np.zeros(n + 2, dtype=np.intp)
        self.var = np.zeros(n + 2, dtype=np.intp)
        self.clu[1:-1], self.var[1:-1] = clusters, variants
        self.node = np.arange(n + 2)  # row of model.bound by position
        self.pos = np.zeros(n, dtype=np.intp)  # position of each cluster
        self.x = np.zeros(n + 2, dtype=np.intp)  # exit endpoint by position
        self.en = np.zeros(n + 2, dtype=np.intp)  # entry endpoint by position
        self.rx = np.zeros(n + 2, dtype=np.intp)  # exit when sailed the other way
        self.rn = np.zeros(n + 2, dtype=np.intp)  # entry when sailed the other way
        self.ox = np.zeros((n + 2, v), dtype=np.intp)  # exits of all the variants by position
        self.on = np.zeros((n + 2, v), dtype=np.intp)  # entries of all the variants by position
        self.x[0] = self.ox[0] = 0 if model.start is None else model.start
        # Weights of the transits from (f) and into (t) each position: nothing
        # is paid into the start, out of the end, or from a start that is not.
        self.f = np.ones(n + 2)
        self.f[0] = 0.0 if model.start is None else 1.0
        self.f[-1] = 0.0
        self.t = np.ones(n + 2)
        self.t[0] = self.t[-1] = 0.0
        self.e = np.zeros(n + 1)  # e[p]: transit from position p to p + 1, metres
        self.eb = np.zeros(n + 1)  # eb[p]: model.bound of that transit, whatever the variants
        self.rb = np.zeros(n + 1)  # rb[p]: model.bound from position p + 1 to p
        self.ebcum = np.zeros(n + 2)
        self.rbcum = np.zeros(n + 2)
        self.scum = np.zeros(n + 2)  # cumulated slack e - eb
        self.r = np.zeros(n + 1)  # r[p]: from p + 1 to p, both sailed the other way
        self.ecum = np.zeros(n + 2)  # ecum[p] = e[:p].sum()
        self.rcum = np.zeros(n + 2)
        self.refresh(1, n)

    @property
    def total(self) -> float:
        """The tour's cost (penalised), metres."""
        return float(self.ecum[-1])

    def link(self, p: Any, q: Any) -> Any:
        """Transits from the exits at positions ``p`` to the entries at ``q``."""
        return self.model.costs.get(self.x[p], self.en[q]) * (self.f[p] * self.t[q])

    def refresh(self, lo: int, hi: int) -> None:
        """Recompute what depends on the clusters and variants at positions lo..hi."""
        m = self.model
        seg = slice(lo, hi + 1)
        c, k = self.clu[seg], self.var[seg]
        back = m.swap[c, k]
        self.en[seg], self.x[seg] = m.ent[c, k], m.ext[c, k]
        self.rn[seg], self.rx[seg] = m.ent[c, back], m.ext[c, back]
        self.on[seg], self.ox[seg] = m.ent[c], m.ext[c]
        self.node[seg] = c + 1
        self.pos[c] = np.arange(lo, hi + 1)
        p = np.arange(lo - 1, hi + 1)
        self.e[p] = self.link(p, p + 1)
        self.eb[p] = m.bound[self.node[p], self.node[p + 1]]
        self.rb[p] = m.bound[self.node[p + 1], self.node[p]]
        self.r[p] = m.costs.get(self.rx[p + 1], self.rn[p])
        # The ends are never inside a reversed run.
        self.r[0] = self.r[-1] = 0.0
        for cum, edge in ((self.ecum, self.e), (self.rcum, self.r), (self.ebcum, self.eb), (self.rbcum, self.rb)):
            cum[lo:] = cum[lo - 1] + np.cumsum(edge[lo - 1 :])
        self.scum[lo:] = self.ecum[lo:] - self.ebcum[lo:]

    def ends(self, lo: int, hi: int) -> tuple[list[float], list[list[list[float]]], list[float]]:
        """The layered graph of the variants at positions lo..hi, as lists for a scalar DP.

        Returns the transits from position lo - 1 into each variant at lo,
        between the variants of consecutive positions, from each variant at
        hi into position hi + 1, metres. Reads only
        ``clu`` and ``var``, so it may follow a reordering before ``refresh``.
        """
        m = self.model
        c = self.clu[lo : hi + 1]
        before = self.x[0] if lo == 1 else m.ext[self.clu[lo - 1], self.var[lo - 1]]
        after = m.ent[self.clu[hi + 1], self.var[hi + 1]] if hi < self.n else 0
        first = m.costs.get(before, m.ent[c[0]]) * self.f[lo - 1]
        hops = m.costs.get(m.ext[c[:-1], :, None], m.ent[c[1:], None, :])
        last = m.costs.get(m.ext[c[-1]], after) * self.t[hi + 1]
        return first.tolist(), hops.tolist(), last.tolist()


def _best_variants(path: _Path, lo: int, hi: int) -> tuple[list[int], float]:
    """Variants at positions lo..hi for the cheapest transits from lo - 1 to hi + 1.

    Dynamic programming over the layered graph of the variants, O(L v^2),
    on lists (a layer is too small for numpy to pay). Returns the variants
    and that cost, metres.
    """
    first, hops, last = path.ends(lo, hi)
    v = len(first)
    best = first
    backs = []
    for hop in hops:
        through, came = [], []
        for b in range(v):
            arg, low = 0, best[0] + hop[0][b]
            for a in range(1, v):
                cost = best[a] + hop[a][b]
                if cost < low:
                    arg, low = a, cost
            through.append(low)
            came.append(arg)
        best = through
        backs.append(came)
    totals = [cost + out for cost, out in zip(best, last, strict=True)]
    k = min(range(v), key=totals.__getitem__)
    chosen = [k]
    for came in reversed(backs):
        k = came[k]
        chosen.append(k)
    chosen.reverse()
    return chosen, totals[chosen[-1]]


# -------------------------------------------------------------------- moves


class _Move(NamedTuple):
    delta: float  # change of the tour's cost, metres (< 0 shortens it)
    kind: int  # _SHIFT (Or-opt) or _REVERSE (2-opt)
    first: int  # cluster at the first position of the block or the reversed run
    last: int  # cluster at its last position
    after: int  # Or-opt: cluster after which the block goes; -1 for the start
    back: bool  # Or-opt: the block is sailed the other way round
    wide: bool  # Or-opt: the gap is 3 or more positions from the block
    span: IntArray  # clusters whose transits or variants the move reads or changes
    focus: int  # cluster the move was found from


class _Candidates(NamedTuple):
    focus: IntArray  # index into the focus positions
    delta: FloatArray
    i: IntArray
    j: IntArray
    p: IntArray
    kind: int
    back: bool
    wide: BoolArray


def _chain(path: _Path, before: tuple[Any, Any], free: IntArray, after: tuple[Any, Any]) -> FloatArray:
    """Cheapest transits through each row of positions ``free``, all of whose variants are free, metres.

    ``before`` and ``after`` are the (endpoints, weights) that each row is
    entered from and left to. Dynamic programming, vectorised over rows.
    """
    get = path.model.costs.get
    v = path.ox.shape[1]
    b = free[:, 0]
    best = get(before[0][:, None], path.on[b]) * (before[1] * path.t[b])[:, None]
    for col in range(1, free.shape[1]):
        a, b = free[:, col - 1], free[:, col]
        through = get(path.ox[a][:, :, None], path.on[b][:, None, :]) * (path.f[a] * path.t[b])[:, None, None]
        through += best[:, :, None]
        best = _smallest([through[:, k] for k in range(v)])
    a = free[:, -1]
    out = get(path.ox[a], after[0][:, None]) * (path.f[a] * after[1])[:, None]
    out += best
    return _smallest([out[:, k] for k in range(v)])


def _smallest(arrays: list[FloatArray]) -> FloatArray:
    # Pairwise minima beat a reduction over a short, strided axis.
    while len(arrays) > 1:
        paired = [np.minimum(a, b) for a, b in zip(arrays[::2], arrays[1::2], strict=False)]
        arrays = paired + arrays[2 * len(paired) :]
    return arrays[0]


def _fixed_ends(path: _Path, cols: IntArray) -> tuple[tuple[Any, Any], IntArray, tuple[Any, Any]]:
    """The window of positions ``cols`` as _chain takes it: its first and last keep their variants."""
    a, b = cols[:, 0], cols[:, -1]
    return (path.x[a], path.f[a]), cols[:, 1:-1], (path.en[b], path.t[b])


def _shift_group(path: _Path, qs: IntArray, size: int, back: bool, tol: float) -> _Candidates | None:
    """Or-opt of the blocks of ``size`` clusters that begin at the focus positions ``qs``.

    Gaps are tried where the block's entry follows, or its exit precedes,
    one of the nearest clusters, and at both ends of the path. The variants
    of the block and of two clusters each side of the gap and of the hole
    it leaves are re-selected (for a gap within two positions of the block,
    one window takes in the whole stretch that moves). Gaps whose bound
    cannot beat ``tol`` are not costed exactly.
    """
    n, near = path.n, path.model.near
    keep = qs + size - 1 <= n
    focus = np.flatnonzero(keep)
    i = qs[keep]
    j = i + size - 1
    head, tail = path.pos[near[path.clu[i]]], path.pos[near[path.clu[j]]]
    lead, trail = (tail, head) if back else (head, tail)
    ends = np.broadcast_to(np.array([0, n]), (i.size, 2))
    gaps = np.hstack((lead, trail - 1, ends))
    row, col = np.nonzero((gaps < (i - 1)[:, None]) | (gaps > j[:, None]))
    if not row.size:
        return None
    focus, i, j, p = focus[row], i[row], j[row], gaps[row, col]
    wide = (p <= i - 4) | (p >= j + 3)
    hope = np.flatnonzero(_shift_bound(path, i, j, p, back, wide) < -tol)
    if not hope.size:
        return None
    focus, i, j, p, wide = focus[hope], i[hope], j[hope], p[hope], wide[hope]
    run = i[:, None] + (np.arange(size - 1, -1, -1) if back else np.arange(size))
    delta = np.empty(p.size)
    close = np.flatnonzero(~wide)
    if close.size:
        cols, lo, last = _close_window(path, i[close], j[close], p[close], run[close])
        delta[close] = _chain(path, *_fixed_ends(path, cols)) - (path.ecum[last] - path.ecum[lo])
    far = np.flatnonzero(wide)
    if far.size:
        ip, ii, jj = p[far], i[far], j[far]
        into = np.column_stack((ip - 1, ip, run[far], ip + 1, ip + 2)).clip(0, n + 1)
        hole = np.column_stack((ii - 2, ii - 1, jj + 1, jj + 2)).clip(0, n + 1)
        old = path.ecum[into[:, -1]] - path.ecum[into[:, 0]] + path.ecum[hole[:, -1]] - path.ecum[hole[:, 0]]
        new = _chain(path, *_fixed_ends(path, into)) + _chain(path, *_fixed_ends(path, hole))
        delta[far] = new - old
    return _Candidates(focus, delta, i, j, p, _SHIFT, back, wide)


def _shift_bound(path: _Path, i: IntArray, j: IntArray, p: IntArray, back: bool, wide: BoolArray) -> FloatArray:
    """A lower bound of the change _shift_group would cost for blocks i..j into the gaps after p, metres.

    The transits made are bounded by ``model.bound``; those kept inside
    the windows can shrink by no more than their slack over their bound.
    """
    n, bound, node = path.n, path.model.bound, path.node
    enter, leave = (j, i) if back else (i, j)
    made = bound[node[i - 1], node[j + 1]] + bound[node[p], node[enter]] + bound[node[leave], node[p + 1]]
    lost = path.eb[i - 1] + path.eb[j] + path.eb[p]
    if back:
        made += path.rbcum[j] - path.rbcum[i]
        lost += path.ebcum[j] - path.ebcum[i]
    passes = np.where(p < i, i - 1 - p, p - j)
    lo, hi = np.minimum(i, p + 1), np.maximum(j, p)
    scum = path.scum
    close = scum[np.minimum(hi + 4 - passes, n + 1)] - scum[np.maximum(lo - 2, 0)]
    far = (
        scum[np.minimum(p + 2, n + 1)]
        - scum[np.maximum(p - 1, 0)]
        + scum[np.minimum(j + 2, n + 1)]
        - scum[np.maximum(i - 2, 0)]
    )
    return np.asarray(made - lost - np.where(wide, far, close))


def _close_window(
    path: _Path, i: IntArray, j: IntArray, p: IntArray, run: IntArray
) -> tuple[IntArray, IntArray, IntArray]:
    """Windows for blocks i..j (sailed as ``run``) moving past the 1 or 2 clusters beside them.

    Each window is the stretch that moves, in its new order, with two
    positions before it and two or three after it (three after a block that
    passes one cluster, so that all windows are equally long), clipped to
    the ends of the path. Returns the windows (positions, the first and
    last keeping their variants) and their first and last positions.
    """
    left = p < i
    lo = np.where(left, p + 1, i)
    hi = np.where(left, j, p)
    passes = np.where(left, i - 1 - p, p - j)
    passed = np.where(left, p + 1, j + 1)[:, None] + np.arange(2)
    cols = np.empty((p.size, run.shape[1] + 6), dtype=np.intp)
    cols[:, 0], cols[:, 1] = lo - 2, lo - 1
    for ahead in (True, False):
        for d in (1, 2):
            rows = (left == ahead) & (passes == d)
            middle = (run[rows], passed[rows, :d]) if ahead else (passed[rows, :d], run[rows])
            cols[rows, 2:] = np.hstack((*middle, hi[rows, None] + np.arange(1, 5 - d)))
    np.clip(cols, 0, path.n + 1, out=cols)
    return cols, cols[:, 0], cols[:, -1]


def _reversal_group(path: _Path, qs: IntArray, tol: float) -> _Candidates | None:
    """2-opt: runs of 3 or more reversed so that the cluster at a focus lands next to one of its nearest, or at an end.

    The inside of the run is sailed the other way (swapped variants); the
    two clusters at each new transit, and one beyond, re-select theirs.
    """
    n = path.n
    near = path.pos[path.model.near[path.clu[qs]]]
    q = np.broadcast_to(qs[:, None], near.shape)
    one, last = np.ones((qs.size, 1), dtype=np.intp), np.full((qs.size, 1), n)
    here = qs[:, None]
    i = np.hstack((q + 1, q, near + 1, near, one, one, here, here + 1))
    j = np.hstack((near, near - 1, q, q - 1, here, here - 1, last, last))
    row, col = np.nonzero(j - i >= 2)
    if not row.size:
        return None
    focus, i, j = row, i[row, col], j[row, col]
    bound, node = path.model.bound, path.node
    inside = path.rcum[j - 1] - path.rcum[i + 1]
    made = bound[node[i - 1], node[j]] + bound[node[i], node[j + 1]] + path.rb[j - 1] + path.rb[i] + inside
    lost = path.eb[i - 1] + path.eb[j] + path.ebcum[j] - path.ebcum[i]
    slack = path.scum[np.minimum(j + 2, n + 1)] - path.scum[np.maximum(i - 2, 0)]
    hope = np.flatnonzero(made - lost - slack < -tol)
    if not hope.size:
        return None
    focus, i, j, inside = focus[hope], i[hope], j[hope], inside[hope]
    left = np.column_stack((i - 2, i - 1, j, j - 1)).clip(0, n + 1)
    right = np.column_stack((i + 1, i, j + 1, j + 2)).clip(0, n + 1)
    new = _chain(path, (path.x[left[:, 0]], path.f[left[:, 0]]), left[:, 1:3], (path.rn[j - 1], 1.0))
    new += _chain(path, (path.rx[i + 1], 1.0), right[:, 1:3], (path.en[right[:, -1]], path.t[right[:, -1]]))
    delta = new + inside - (path.ecum[right[:, -1]] - path.ecum[left[:, 0]])
    return _Candidates(focus, delta, i, j, np.zeros_like(i), _REVERSE, False, np.zeros(i.size, dtype=bool))


def _evaluate(path: _Path, qs: IntArray) -> list[_Move]:
    """The best move from each focus position ``qs`` that shortens the tour, best first."""
    tol = REL_TOL * path.total
    sizes = [(size, back) for size in range(1, MAX_BLOCK + 1) for back in (False, True) if size > 1 or not back]
    groups = [_shift_group(path, qs, size, back, tol) for size, back in sizes]
    found = [g for g in [*groups, _reversal_group(path, qs, tol)] if g is not None]
    if not found:
        return []
    delta = np.concatenate([g.delta for g in found])
    focus = np.concatenate([g.focus for g in found])
    group = np.concatenate([np.full(g.delta.size, k) for k, g in enumerate(found)])
    index = np.concatenate([np.arange(g.delta.size) for g in found])
    good = np.flatnonzero(delta < -tol)
    # Best per focus (ties to the first found), then best first over the foci.
    ranked = good[np.lexsort((delta[good], focus[good]))]
    best = ranked[np.unique(focus[ranked], return_index=True)[1]]
    best = best[np.argsort(delta[best], kind="stable")]
    return [_move(path, found[group[b]], int(index[b]), int(qs[focus[b]])) for b in best]


def _move(path: _Path, found: _Candidates, k: int, q: int) -> _Move:
    """Candidate ``k`` as a move by clusters, with the span of positions it reads or changes."""
    i, j, p = int(found.i[k]), int(found.j[k]), int(found.p[k])
    if found.kind == _REVERSE:
        ranges = [(i - 2, j + 2)]
    elif found.wide[k]:
        ranges = [(p - 1, p + 2), (i - 2, j + 2)]
    else:
        passes = i - 1 - p if p < i else p - j
        ranges = [(min(i, p + 1) - 2, max(j, p) + 4 - passes)]
    span = np.concatenate([path.clu[max(a, 1) : min(b, path.n) + 1] for a, b in ranges])
    after = int(path.clu[p]) if found.kind == _SHIFT and p >= 1 else -1
    first, last = int(path.clu[i]), int(path.clu[j])
    return _Move(
        float(found.delta[k]), found.kind, first, last, after, found.back, bool(found.wide[k]), span, int(path.clu[q])
    )


def _apply_all(path: _Path, moves: list[_Move]) -> list[int]:
    """Make the moves best first, but none that meets one made before it (its gain may be gone).

    Returns the clusters to look from again: around the moves made, and
    the foci of the moves left.
    """
    locked = np.zeros(path.n, dtype=bool)
    again: list[int] = []
    for move in moves:
        if locked[move.span].any():
            again.append(move.focus)
            continue
        i, j = int(path.pos[move.first]), int(path.pos[move.last])
        if move.kind == _REVERSE:
            _apply_reversal(path, i, j)
        else:
            p = 0 if move.after < 0 else int(path.pos[move.after])
            _apply_shift(path, i, j, p, move.back, move.wide)
        locked[move.span] = True
        again += move.span.tolist()
    return again


def _apply_shift(path: _Path, i: int, j: int, p: int, back: bool, wide: bool) -> None:
    """Or-opt: move the block i..j into the gap after position p; re-select the windows' variants."""
    size = j - i + 1
    block = np.arange(j, i - 1, -1) if back else np.arange(i, j + 1)
    if p < i:
        lo, hi = p + 1, j
        order = np.concatenate((block, np.arange(p + 1, i)))
    else:
        lo, hi = i, p
        order = np.concatenate((np.arange(j + 1, p + 1), block))
    path.clu[lo : hi + 1], path.var[lo : hi + 1] = path.clu[order], path.var[order]
    if wide:
        # The windows of _shift_group, numbered after the move.
        windows = [(p, p + size + 1), (j, j + 1)] if p < i else [(p - size, p + 1), (i - 1, i)]
    else:
        passes = i - 1 - p if p < i else p - j
        windows = [(lo - 1, hi + 3 - passes)]
    _reselect(path, windows, lo, hi)


def _apply_reversal(path: _Path, i: int, j: int) -> None:
    """2-opt: reverse the run i..j, sailing each cluster the other way; re-select at its ends."""
    order = np.arange(j, i - 1, -1)
    path.clu[i : j + 1], path.var[i : j + 1] = path.clu[order], path.var[order]
    run = slice(i, j + 1)
    path.var[run] = path.model.swap[path.clu[run], path.var[run]]
    # Clusters without the swapped variant may want another anywhere in the run.
    whole = bool(path.model.refit[path.clu[run]].any())
    _reselect(path, [(i - 1, j + 1)] if whole else [(i - 1, i), (j, j + 1)], i, j)


def _reselect(path: _Path, windows: list[tuple[int, int]], lo: int, hi: int) -> None:
    """Re-select the variants in each window (disjoint), then refresh them and positions lo..hi."""
    for a, b in windows:
        a, b = max(a, 1), min(b, path.n)
        if a <= b:
            path.var[a : b + 1] = _best_variants(path, a, b)[0]
        lo, hi = min(lo, a), max(hi, b)
    path.refresh(lo, hi)


# ------------------------------------------------------------------ rounds


def _improve(path: _Path, max_rounds: int) -> None:
    """Rounds of variant re-selection and descent, until a round changes nothing.

    A descent looks from every cluster, makes the best moves found that do
    not meet, and looks again from around them (a "don't look" bit), until
    no move from any cluster looked at shortens the tour.
    """
    for _ in range(max_rounds):
        changed = _reselect_all(path)
        if not _descend(path) and not changed:
            return
    _reselect_all(path)


def _reselect_all(path: _Path) -> bool:
    """Re-select every variant for the order if that shortens the tour; say if it did."""
    chosen, value = _best_variants(path, 1, path.n)
    if not value < path.total * (1.0 - REL_TOL):
        return False
    path.var[1:-1] = chosen
    path.refresh(1, path.n)
    return True


def _descend(path: _Path) -> bool:
    """Or-opt and 2-opt from every cluster until none shortens the tour; say if any did."""
    queue = path.clu[1:-1]
    moved = False
    while queue.size:
        moves = _evaluate(path, path.pos[queue])
        if not moves:
            break
        queue = np.unique(_apply_all(path, moves))
        moved = True
    return moved
