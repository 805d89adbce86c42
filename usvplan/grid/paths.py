"""Shortest ways through free cells, and the route simplification that keeps to them.

The grid is a graph of its free cells: 4-neighbours a cell apart, diagonal
neighbours a cell's diagonal apart where both cells beside the diagonal are
free too (a way never cuts a corner, as the follower and the water do not).
scipy's Dijkstra (:func:`scipy.sparse.csgraph.dijkstra`) searches it.

Two scales:

* a **fine** search on the grid itself, over a window round the two ends,
  grown until the way is found, for short ways;
* a **coarse** grid of blocks of ``f x f`` cells (``f = 1``, the grid
  itself, up to :data:`MAX_COARSE_CELLS` cells), a block free only when all
  its cells are (so that a way between block centres is a way on the fine
  grid too), for long ways and for the distances between many points at
  once: one Dijkstra from every point together labels each block with its
  nearest point; where two labels meet, the two points are joined by the
  shortest way through that meeting (a geodesic Delaunay graph), and the
  shortest paths over that graph give every pair's distance.

Ways are simplified by Douglas-Peucker that never takes a chord over a cell
that is not free (:func:`simplify_clear`).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import scipy.sparse as sp
from scipy import ndimage
from scipy.sparse import csgraph
from shapely.geometry import LineString

from usvplan.geometry import XY, Mask, Points, length
from usvplan.grid.follow import FollowGrid
from usvplan.grid.spec import GridSpec

#: Largest fine window searched before the coarse grid takes over, cells.
MAX_FINE_CELLS = 250_000
#: Largest fine window searched where the coarse grid finds no way, cells.
MAX_LONG_FINE_CELLS = 4_000_000
#: The coarse grid has at most this many blocks: up to this many cells, it is the grid itself.
MAX_COARSE_CELLS = 2_500_000


def grid_graph(free: Mask, step_m: float) -> sp.csr_matrix:
    """The free cells of ``free`` as a graph on flat cell indices (blocked cells isolated).

    Edges join 4-neighbours (``step_m``) and diagonal neighbours whose two
    side cells are free (``step_m * sqrt(2)``), both ways. Built straight
    as CSR with eight slots a cell, a slot that is no edge pointing back at
    its own cell with an infinite weight (Dijkstra relaxes it to nothing):
    no sorting, no duplicates to sum.
    """
    rows, cols = free.shape
    n = rows * cols
    idx = np.arange(n, dtype=np.int32).reshape(rows, cols)
    pad = np.zeros((rows + 2, cols + 2), dtype=bool)
    pad[1:-1, 1:-1] = free
    indices = np.empty((n, 8), dtype=np.int32)
    weights = np.empty((n, 8))
    for k, (dr, dc) in enumerate(_OFFSETS):
        ok = free & pad[1 + dr : 1 + dr + rows, 1 + dc : 1 + dc + cols]
        if dr and dc:
            ok &= pad[1 + dr : 1 + dr + rows, 1 : 1 + cols] & pad[1 : 1 + rows, 1 + dc : 1 + dc + cols]
        indices[:, k] = np.where(ok, idx + (dr * cols + dc), idx).ravel()
        weights[:, k] = np.where(ok, step_m * math.hypot(dr, dc), np.inf).ravel()
    return sp.csr_matrix((weights.ravel(), indices.ravel(), np.arange(0, 8 * n + 1, 8)), shape=(n, n))


#: Neighbour offsets (row, column), in increasing order of flat index.
_OFFSETS = ((-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1))


def _trace(pred: npt.NDArray[np.int32], target: int) -> list[int]:
    """Node indices from the search's source to ``target`` (Dijkstra's predecessors)."""
    out = [target]
    while pred[out[-1]] >= 0:
        out.append(int(pred[out[-1]]))
    return out[::-1]


#: A coarse way is first searched within this many times the straight distance between its ends ...
COARSE_SEARCH_STRETCH = 3.0
#: ... plus this many blocks.
COARSE_SEARCH_SLACK_BLOCKS = 50


@dataclass(frozen=True, eq=False)
class Coarse:
    """The coarse grid: blocks of ``factor`` cells a side, free when all their cells are.

    Attributes
    ----------
    factor
        Cells per block side.
    free
        Free blocks, ``(rows, cols)``.
    graph
        Their graph (:func:`grid_graph`).
    spec
        The fine grid.
    """

    factor: int
    free: Mask
    graph: sp.csr_matrix
    spec: GridSpec

    @functools.cached_property
    def nearest_free(self) -> npt.NDArray[np.int64]:
        """For every block, the flat index of the nearest free block (by their centres)."""
        if self.free.all():
            return np.arange(self.free.size)
        _, (ir, ic) = ndimage.distance_transform_edt(~self.free, return_indices=True)
        return np.asarray(ir * self.free.shape[1] + ic).ravel()

    @classmethod
    def of(cls, grid: FollowGrid, factor: int | None = None) -> Coarse:
        """The blocks of ``factor`` cells a side (``None``: the fewest that keep to :data:`MAX_COARSE_CELLS` blocks)."""
        spec = grid.spec
        # Blocks only as big as the grid's size needs: a block of free cells
        # closes a channel narrower than two of it, and the fewer of those, the better.
        f = max(1, int(math.ceil(math.sqrt(spec.cells / MAX_COARSE_CELLS)))) if factor is None else factor
        rows, cols = -(-spec.rows // f), -(-spec.cols // f)
        padded = np.zeros((rows * f, cols * f), dtype=bool)
        padded[: spec.rows, : spec.cols] = grid.mask
        free = np.asarray(padded.reshape(rows, f, cols, f).all(axis=(1, 3)))
        return cls(factor=f, free=free, graph=grid_graph(free, f * spec.resolution), spec=spec)

    def node_of(self, row: int, col: int) -> int:
        """The block holding fine cell ``(row, col)``."""
        return (row // self.factor) * self.free.shape[1] + col // self.factor

    def centre(self, node: int) -> XY:
        """Centre of a block, metres."""
        r, c = divmod(node, self.free.shape[1])
        s, f = self.spec, self.factor
        return (s.west + (c + 0.5) * f * s.resolution, s.north - (r + 0.5) * f * s.resolution)

    def cells_of(self, node: int) -> tuple[slice, slice]:
        """The fine cells of a block."""
        r, c = divmod(node, self.free.shape[1])
        f = self.factor
        return slice(r * f, (r + 1) * f), slice(c * f, (c + 1) * f)


class PathFinder:
    """Shortest ways between points on a follow grid's free cells.

    Parameters
    ----------
    grid
        The free cells (the navigable water, for the global plan).
    distance_block_m
        Blocks of :func:`geodesic_distances` may be this wide, metres
        (``None``: those of the coarse grid). The layout passes the safety
        distance: on 10 m cells with a safety of 20 m that quarters the
        Dijkstra of each tour for the same routes to 0.3 %, where blocks
        twice the cell on 20 m cells (40 m, twice the safety) closed sounds
        and made the adriatic's route 18 % longer (``docs/benchmarks.md``).
    """

    def __init__(self, grid: FollowGrid, distance_block_m: float | None = None) -> None:
        self.grid = grid
        self.distance_block_m = distance_block_m
        self._coarse: Coarse | None = None
        # Ways already found, by their ends: a plan asks for the same ones again.
        self._found: dict[tuple[XY, XY, float | None], Points | None] = {}

    @property
    def coarse(self) -> Coarse:
        """The coarse grid, built on first use."""
        if self._coarse is None:
            self._coarse = Coarse.of(self.grid)
        return self._coarse

    @functools.cached_property
    def _pieces(self) -> npt.NDArray[np.int32]:
        # The grid graph joins two free cells exactly where 4-neighbours do: a diagonal
        # step is taken only where both cells beside it are free.
        label, _ = ndimage.label(self.grid.mask)
        return np.asarray(label, dtype=np.int32)

    def pieces_of(self, points: list[XY]) -> npt.NDArray[np.int64]:
        """The piece of connected free water each point lies in (0: not on a free cell)."""
        g = self.grid
        out = np.zeros(len(points), dtype=np.int64)
        for k, p in enumerate(points):
            if g.free_at(*p):
                out[k] = self._pieces[g.rc(g.cell_of(*p))]
        return out

    @functools.cached_property
    def distance_coarse(self) -> Coarse:
        """The blocks of :func:`geodesic_distances`: the coarse grid's, or larger, up to ``distance_block_m`` a side."""
        co = self.coarse
        res = self.grid.spec.resolution
        f = int(self.distance_block_m // res) if self.distance_block_m is not None else 1
        return co if f <= co.factor else Coarse.of(self.grid, f)

    def path(self, a: XY, b: XY, max_length_m: float | None = None) -> Points | None:
        """A short way from ``a`` to ``b`` over free cells, simplified; ``None`` when there is none.

        Both ends must be in free cells. Straight when the segment is clear;
        else a fine search round the two ends, or, for a long way, the
        coarse grid's way joined to the ends by fine searches. With
        ``max_length_m``, only ways about that long at most are looked for
        (one fine search over the ellipse they can lie in).
        """
        key = (a, b, max_length_m)
        if key not in self._found:
            self._found[key] = self._path(a, b, max_length_m)
        found = self._found[key]
        return None if found is None else found.copy()

    def _path(self, a: XY, b: XY, max_length_m: float | None) -> Points | None:
        if not (self.grid.free_at(*a) and self.grid.free_at(*b)):
            return None
        if self.grid.clear(a, b):
            return np.array([a, b], dtype=np.float64)
        if max_length_m is not None:
            return self._bounded(a, b, max_length_m)
        way = self._fine(a, b, long_ok=False)
        if way is None:
            way = self._via_coarse(a, b)
        if way is None:
            return None
        return shortcut(simplify_clear(way, self.grid.spec.resolution / 2.0, self.grid), self.grid)

    def long_path(self, a: XY, b: XY) -> Points | None:
        """:meth:`path`, then, where the coarse grid finds no way (a channel too narrow for it), a fine search
        over windows up to :data:`MAX_LONG_FINE_CELLS` cells."""
        way = self.path(a, b)
        if way is not None:
            return way
        key = (a, b, -1.0)
        if key not in self._found:
            long = self._fine(a, b, long_ok=True, max_cells=MAX_LONG_FINE_CELLS) if self.grid.free_at(*a) and self.grid.free_at(*b) else None
            self._found[key] = None if long is None else shortcut(simplify_clear(long, self.grid.spec.resolution / 2.0, self.grid), self.grid)
        found = self._found[key]
        return None if found is None else found.copy()

    def _bounded(self, a: XY, b: XY, max_length_m: float) -> Points | None:
        """The way from ``a`` to ``b`` if one of at most ``max_length_m`` exists (before simplifying)."""
        d = math.dist(a, b)
        if max_length_m < d:
            return None
        res = self.grid.spec.resolution
        pad = int(math.ceil(math.sqrt(max_length_m**2 - d * d) / 2.0 / res)) + 2
        way = self._search(a, b, self._window(a, b, pad), limit=max_length_m + 2.0 * res)
        if way is None:
            return None
        return shortcut(simplify_clear(way, res / 2.0, self.grid), self.grid)

    def _window(self, a: XY, b: XY, pad_cells: int) -> tuple[int, int, int, int]:
        s = self.grid.spec
        (ra, ca), (rb, cb) = (self.grid.rc(self.grid.cell_of(*p)) for p in (a, b))
        r0, r1 = max(min(ra, rb) - pad_cells, 0), min(max(ra, rb) + pad_cells + 1, s.rows)
        c0, c1 = max(min(ca, cb) - pad_cells, 0), min(max(ca, cb) + pad_cells + 1, s.cols)
        return r0, r1, c0, c1

    def _fine(self, a: XY, b: XY, long_ok: bool, max_cells: int = MAX_FINE_CELLS) -> Points | None:
        """Fine searches over windows round ``a`` and ``b``, doubling until found or too big."""
        s = self.grid.spec
        pad = max(16, int(0.5 * math.dist(a, b) / s.resolution))
        while True:
            r0, r1, c0, c1 = self._window(a, b, pad)
            cells = (r1 - r0) * (c1 - c0)
            if cells > max_cells and not long_ok:
                return None
            way = self._search(a, b, (r0, r1, c0, c1))
            whole = r0 == 0 and c0 == 0 and r1 == s.rows and c1 == s.cols
            if way is not None or whole or cells > max_cells:
                return way
            pad *= 2

    def _search(self, a: XY, b: XY, window: tuple[int, int, int, int], limit: float = np.inf) -> Points | None:
        r0, r1, c0, c1 = window
        g = self.grid
        sub = g.mask[r0:r1, c0:c1]
        width = c1 - c0
        (ra, ca), (rb, cb) = (g.rc(g.cell_of(*p)) for p in (a, b))
        start, goal = (ra - r0) * width + (ca - c0), (rb - r0) * width + (cb - c0)
        dist, pred = csgraph.dijkstra(grid_graph(sub, g.spec.resolution), indices=start, return_predecessors=True, limit=limit)
        if not np.isfinite(dist[goal]):
            return None
        nodes = _trace(pred, goal)
        rr, cc = np.divmod(np.asarray(nodes), width)
        x, y = g.spec.xy(rr + r0, cc + c0)
        return np.vstack([np.array([a]), np.column_stack([x, y])[1:-1], np.array([b])])

    def _via_coarse(self, a: XY, b: XY) -> Points | None:
        """The coarse way between the blocks nearest ``a`` and ``b``, joined to them by fine ways."""
        co = self.coarse
        end_a, end_b = self._to_block(a), self._to_block(b)
        if end_a is None or end_b is None:
            return None
        (na, wa), (nb, wb) = end_a, end_b
        # A search bounded by a few times the straight distance is exact when
        # it reaches the goal (Dijkstra settles nodes in order of distance),
        # and far cheaper on a big grid; only a way longer than that needs the whole graph.
        bound = COARSE_SEARCH_STRETCH * math.dist(co.centre(na), co.centre(nb)) + COARSE_SEARCH_SLACK_BLOCKS * co.factor * co.spec.resolution
        dist, pred = csgraph.dijkstra(co.graph, indices=na, return_predecessors=True, limit=bound)
        if not np.isfinite(dist[nb]):
            dist, pred = csgraph.dijkstra(co.graph, indices=na, return_predecessors=True)
        if not np.isfinite(dist[nb]):
            return None
        middle = np.array([co.centre(n) for n in _trace(pred, nb)])
        return np.vstack([wa, middle[1:-1], wb[::-1]])

    def _to_block(self, p: XY, co: Coarse | None = None) -> tuple[int, Points] | None:
        """The nearest free block of ``co`` (``None``: the coarse grid) reachable from ``p`` and the fine way to its centre."""
        co = self.coarse if co is None else co
        g = self.grid
        r, c = g.rc(g.cell_of(*p))
        for reach in (2, 4, 8, 16):
            br, bc = r // co.factor, c // co.factor
            rows = range(max(br - reach, 0), min(br + reach + 1, co.free.shape[0]))
            cols = range(max(bc - reach, 0), min(bc + reach + 1, co.free.shape[1]))
            candidates = sorted(
                (math.dist(p, co.centre(i * co.free.shape[1] + j)), i * co.free.shape[1] + j)
                for i in rows for j in cols if co.free[i, j]
            )
            for _, node in candidates[:8]:
                way = self._fine(p, co.centre(node), long_ok=True)
                if way is not None:
                    return node, way
        return None


def shortcut(points: Points, grid: FollowGrid) -> Points:
    """The polyline with every point dropped that a clear chord can skip, scanning forward (string pulling).

    From each kept point the way goes straight to the last point before the
    first one it cannot see; the ends are kept.
    """
    n = len(points)
    if n <= 2:
        return points
    keep = [0]
    i = 0
    while i < n - 1:
        j = i + 1
        while j + 1 < n and grid.clear((float(points[i, 0]), float(points[i, 1])), (float(points[j + 1, 0]), float(points[j + 1, 1]))):
            j += 1
        keep.append(j)
        i = j
    return points[keep]


def simplify_clear(points: Points, tolerance: float, grid: FollowGrid) -> Points:
    """Douglas-Peucker that keeps every straight stretch on the grid's free cells.

    A span is replaced by its chord only when no point strays more than
    ``tolerance`` metres from it *and* every cell the chord touches is free
    (corner cells included).
    GEOS simplifies first (fast, blind to obstacles); every chord it keeps is
    then checked, and the spans whose chord is not clear are simplified again
    by :func:`_rdp_clear`, which checks as it goes.
    """
    n = len(points)
    if n <= 64:
        return _rdp_clear(points, tolerance, grid)
    coarse = np.asarray(LineString(points).simplify(tolerance, preserve_topology=False).coords)
    # The kept vertices are a subsequence of the input: walk to their indices.
    idx = []
    i = 0
    for v in coarse:
        while i < n and not (points[i, 0] == v[0] and points[i, 1] == v[1]):
            i += 1
        if i == n:
            return _rdp_clear(points, tolerance, grid)
        idx.append(i)
    out = [points[idx[0]][None, :]]
    for a, b in zip(idx[:-1], idx[1:]):
        pa = (float(points[a, 0]), float(points[a, 1]))
        pb = (float(points[b, 0]), float(points[b, 1]))
        if b == a + 1 or grid.clear(pa, pb):
            out.append(points[b][None, :])
        else:
            out.append(_rdp_clear(points[a : b + 1], tolerance, grid)[1:])
    return np.concatenate(out)


def _rdp_clear(points: Points, tolerance: float, grid: FollowGrid) -> Points:
    """Ramer-Douglas-Peucker checking each chord against the free cells."""
    n = len(points)
    if n <= 2:
        return points
    keep = np.zeros(n, dtype=bool)
    keep[0] = keep[-1] = True
    stack = [(0, n - 1)]
    while stack:
        i, j = stack.pop()
        if j <= i + 1:
            continue
        a, b = points[i], points[j]
        seg = b - a
        L = math.hypot(seg[0], seg[1])
        mid = points[i + 1 : j]
        if L < 1e-12:
            d = np.hypot(mid[:, 0] - a[0], mid[:, 1] - a[1])
        else:
            d = np.abs((mid[:, 0] - a[0]) * seg[1] - (mid[:, 1] - a[1]) * seg[0]) / L
        k = int(np.argmax(d))
        if d[k] <= tolerance and grid.clear((float(a[0]), float(a[1])), (float(b[0]), float(b[1]))):
            continue
        split = i + 1 + k
        keep[split] = True
        stack.append((i, split))
        stack.append((split, j))
    return points[keep]




def geodesic_distances(finder: PathFinder, points: list[XY]) -> npt.NDArray[np.float64]:
    """Distances over free cells between every pair of ``points``, metres (``inf`` where there is no way).

    Each point is joined to a free coarse block (its own, or the nearest it
    reaches); one Dijkstra from all those blocks at once labels every block
    with its nearest point; each pair of labels that meet gives an edge (the
    way through their meeting); shortest paths over those edges give the
    distances (exact between neighbours, a close upper bound beyond).
    """
    co = finder.distance_coarse
    n = len(points)
    block = np.full(n, -1, dtype=np.int64)
    off = np.zeros(n)
    for i, p in enumerate(points):
        r, c = finder.grid.rc(finder.grid.cell_of(*p))
        own = co.node_of(r, c)
        if co.free.ravel()[own]:
            block[i], off[i] = own, math.dist(p, co.centre(own))
            continue
        near_block = int(co.nearest_free[own])
        if co.free.ravel()[near_block] and finder.grid.clear(p, co.centre(near_block)):
            block[i], off[i] = near_block, math.dist(p, co.centre(near_block))
            continue
        found = finder._to_block(p, co)
        if found is not None:
            node, way = found
            block[i], off[i] = node, float(np.hypot(*np.diff(way, axis=0).T).sum())
    out = np.full((n, n), np.inf)
    np.fill_diagonal(out, 0.0)
    sources, src_of = np.unique(block[block >= 0], return_inverse=True)
    if not len(sources):
        return out
    label_dist = _label_graph_distances(co, sources)
    where = np.flatnonzero(block >= 0)
    d = label_dist[np.ix_(src_of, src_of)] + off[where][:, None] + off[where][None, :]
    same = src_of[:, None] == src_of[None, :]
    pts = np.asarray(points, dtype=np.float64)[where]
    straight = np.hypot(pts[:, None, 0] - pts[None, :, 0], pts[:, None, 1] - pts[None, :, 1])
    # Within one block the way is about straight; anywhere it is never shorter than straight.
    d = np.where(same, np.minimum(d, np.maximum(straight, 0.0)), np.maximum(d, straight))
    out[np.ix_(where, where)] = d
    np.fill_diagonal(out, 0.0)
    return _bridged_groups(finder, points, out)


def _bridged_groups(finder: PathFinder, points: list[XY], d: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """The distances with the groups that the coarse grid keeps apart joined where the fine grid joins them.

    A channel narrower than two coarse blocks is closed on the coarse grid:
    the points on either side of it are at an infinite distance there. Each
    group is joined to the largest by a fine way between their nearest
    points, and the distances through it are filled in. Where a round joins
    none (groups in water the fine grid does not join either, whose nearest
    points are not those of the largest), each piece of the fine grid's
    water is then joined on its own, its groups to its largest.
    """
    pts = np.asarray(points, dtype=np.float64)
    # The pieces' labels are a full grid of them: found only when the first way fails.
    piece: npt.NDArray[np.int64] | None = None
    for _ in range(len(points)):
        groups = _finite_groups(d)
        if len(groups) <= 1:
            break
        joined = False
        for gs in [groups] if piece is None else _groups_by_piece(groups, piece):
            main = max(gs, key=len)
            for group in gs:
                if group is not main:
                    d, ok = _join(finder, points, pts, d, group, main)
                    joined |= ok
        if not joined:
            if piece is not None:
                break
            piece = finder.pieces_of(points)
    return d


def _groups_by_piece(groups: list[npt.NDArray[np.int64]], piece: npt.NDArray[np.int64]) -> list[list[npt.NDArray[np.int64]]]:
    """The groups gathered by the piece of water their points lie in, where a piece holds more than one."""
    by: dict[int, list[npt.NDArray[np.int64]]] = {}
    for group in groups:
        if piece[group[0]] > 0:
            by.setdefault(int(piece[group[0]]), []).append(group)
    return [gs for gs in by.values() if len(gs) > 1]


def _join(
    finder: PathFinder, points: list[XY], pts: npt.NDArray[np.float64], d: npt.NDArray[np.float64],
    group: npt.NDArray[np.int64], main: npt.NDArray[np.int64],
) -> tuple[npt.NDArray[np.float64], bool]:
    """``d`` with ``group`` joined to ``main`` through the fine way between the nearest of their points that has one."""
    gap = np.hypot(pts[group][:, None, 0] - pts[main][None, :, 0], pts[group][:, None, 1] - pts[main][None, :, 1])
    for flat in np.argsort(gap, axis=None)[:3]:
        i, j = group[flat // len(main)], main[flat % len(main)]
        way = finder.long_path(points[i], points[j])
        if way is not None:
            through = d[:, i][:, None] + length(way) + d[j, :][None, :]
            return np.minimum(d, np.minimum(through, through.T)), True
    return d, False


def _finite_groups(d: npt.NDArray[np.float64]) -> list[npt.NDArray[np.int64]]:
    """The groups of points at finite distances from each other.

    Finite distance is an equivalence (the distances are a metric over the
    ways found), so a point's group is named by its first finite neighbour.
    """
    first = np.argmax(np.isfinite(d), axis=1)
    return [np.flatnonzero(first == g) for g in np.unique(first)]


def _label_graph_distances(co: Coarse, sources: npt.NDArray[np.int64]) -> npt.NDArray[np.float64]:
    """Shortest distances between ``sources`` over the geodesic Delaunay graph of their regions."""
    # With min_only and predecessors, scipy also returns each node's nearest source.
    dist, _, nearest = csgraph.dijkstra(co.graph, indices=sources, min_only=True, return_predecessors=True)
    k = len(sources)
    rows, cols = co.free.shape
    label = np.full(co.graph.shape[0], -1, dtype=np.int64)
    reached = nearest >= 0
    label[reached] = np.searchsorted(sources, nearest[reached])
    label, dist = label.reshape(rows, cols), dist.reshape(rows, cols)
    step = co.factor * co.spec.resolution
    keys, costs = [], []
    # Each undirected edge of the block graph once, as a shift of the grid onto itself
    # (no gathers over the graph's slots): right, down, and the two diagonals down.
    for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
        here = (slice(0, rows - dr), slice(max(-dc, 0), cols - max(dc, 0)))
        there = (slice(dr, rows), slice(max(dc, 0), cols + min(dc, 0)))
        la, lb = label[here], label[there]
        meet = (la >= 0) & (lb >= 0) & (la != lb)
        if dr and dc:
            # A diagonal edge exists only where both cells beside it are free.
            side_a = co.free[slice(0, rows - dr), there[1]]
            side_b = co.free[slice(dr, rows), here[1]]
            meet &= side_a & side_b
        a, b = la[meet], lb[meet]
        keys.append(np.minimum(a, b) * k + np.maximum(a, b))
        costs.append(dist[here][meet] + step * math.hypot(dr, dc) + dist[there][meet])
    key, cost = np.concatenate(keys), np.concatenate(costs)
    order = np.lexsort((cost, key))
    first = np.unique(key[order], return_index=True)[1]
    pick = order[first]
    meeting = sp.csr_matrix((cost[pick], (key[pick] // k, key[pick] % k)), shape=(k, k))
    return np.asarray(csgraph.shortest_path(meeting, method="D", directed=False))
