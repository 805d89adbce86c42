"""A rapidly-exploring random tree (LaValle) as a local avoider: a baseline for the paper's section 4.3.

From the hit point the tree grows towards a goal on the M-line beyond the
obstacle (:func:`usvplan.avoid.apf.exit_goal`, the exit the wall-following
avoiders leave at) through water the vehicle knows:

* what it knows: the cells its sensor's rays have crossed short of their
  first return, from the hit point and from every node added to the tree,
  as if the vehicle had swept there (a tree node is a place it would sail
  to; the sensor sees all round, to its range); of those, the cells of the
  safe mask (the vehicle's own clearance check, as the wall follower's);
  never the map;
* a sample is the goal with probability ``goal_bias``, else a point drawn
  uniformly over the box of the cells known so far (so the tree reaches
  out as its knowledge grows);
* the nearest node steps ``step_m`` towards it; the new edge is kept only
  if every cell it touches (corners included) is known and safe; a goal
  sample tries the eight nearest nodes, nearest first (the nearest is
  often the one behind the obstacle);
* on a node within a step of the goal with the way clear, the tree joins
  the goal; at ``max_iter`` samples (three times the simulation's budget
  unless given) without that it gives up (``"budget"``: an RRT cannot tell
  a goal cut off from one not yet found);
* the path back to the root is then shortened: ``shortcut_passes`` greedy
  passes, each going from every point to the farthest later point in line
  of sight over known safe cells.

Draws come from a generator seeded with the mission's seed and the hit's
cells (:func:`usvplan.avoid.apf.hit_rng`): the same seed gives the same
tree, whatever was gone round before. It is a baseline, not tuned to win:
the route is as random as the tree, and a goal cut off from the known water
costs the whole iteration budget.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import numpy.typing as npt

from usvplan.avoid.apf import exit_goal, gave_up, hit_rng, require_count, side_of
from usvplan.avoid.base import AvoidContext, Bypass
from usvplan.errors import ParameterError
from usvplan.geometry import XY
from usvplan.grid.follow import FollowGrid, Hit
from usvplan.grid.line import segment_clear_cells
from usvplan.params import require_non_negative, require_positive
from usvplan.sensor import RangeSensor, heading_to_au, hull_to_global


@dataclass(frozen=True)
class RrtParams:
    """The tree's parameters.

    Attributes
    ----------
    step_m
        Most length of a new edge, metres; ``None`` for three grid cells.
    goal_bias
        Share of samples that are the goal itself, 0 to 1.
    max_iter
        Most samples drawn; ``None`` for the simulation's step budget for
        the obstacle (four times its perimeter in cells, plus 64).
    shortcut_passes
        Greedy line-of-sight shortening passes over the path found (0: the
        tree's own path).
    """

    step_m: float | None = None
    goal_bias: float = 0.1
    max_iter: int | None = None
    shortcut_passes: int = 2

    def __post_init__(self) -> None:
        if self.step_m is not None:
            require_positive(self.step_m, "step_m")
        require_non_negative(self.goal_bias, "goal_bias")
        if self.goal_bias > 1.0:
            raise ParameterError("goal_bias", f"must be at most 1, not {self.goal_bias:g}")
        if self.max_iter is not None:
            require_count(self.max_iter, "max_iter", 1)
        require_count(self.shortcut_passes, "shortcut_passes", 0)


@dataclass(frozen=True)
class Rrt:
    """The RRT avoider (``--planner rrt``), keeping the safety distance.

    Attributes
    ----------
    ctx
        Sensor and seed.
    params
        The tree's parameters.
    """

    ctx: AvoidContext
    params: RrtParams = field(default_factory=RrtParams)

    @property
    def name(self) -> str:
        """``"rrt"``."""
        return "rrt"

    @property
    def clearance(self) -> Literal["contact", "safe"]:
        """``"safe"``: the vehicle keeps the safety distance."""
        return "safe"

    def bypass(self, hit: Hit, grid: FollowGrid, budget: int) -> Bypass:
        """Grow a tree from the hit to the M-line past the obstacle, then shorten its path.

        Without ``max_iter`` the tree may draw three times ``budget``
        samples: the allowance the wall followers have for turning back
        and trying the other side.
        """
        goal = exit_goal(grid, hit)
        if goal is None:
            return gave_up(hit, "rrt", "unreachable", "no point of the M-line past the obstacle is free")
        res = grid.spec.resolution
        step = self.params.step_m if self.params.step_m is not None else 3.0 * res
        max_iter = self.params.max_iter if self.params.max_iter is not None else 3 * budget
        known = Known(grid, self.ctx.sensor)
        known.sense(hit.point)
        tree = _Tree(hit.point)
        end, it = _grow(tree, known, goal, step, max_iter, self.params.goal_bias, hit_rng(self.ctx.seed, hit))
        if end is None:
            return Bypass(
                path=[hit.point], leave=None, outcome="budget", mode="rrt", side="port", steps=it,
                notes=(f"no way to the M-line past the obstacle in {it} samples ({tree.n} nodes, {known.scans} scans)",),
            )
        raw = tree.path_to(end)
        path = shortcut(raw, known.clear, self.params.shortcut_passes)
        return Bypass(
            path=path,
            leave=goal,
            outcome="left",
            mode="rrt",
            side=side_of(hit.mline, path),
            steps=it,
            notes=(f"tree of {tree.n} nodes in {it} samples, {known.scans} scans; path of {len(raw)} points shortened to {len(path)}",),
        )


#: Nodes a goal sample may extend from, nearest first: the nearest is often behind the obstacle.
_GOAL_TRIES = 8


def _grow(
    tree: _Tree, known: Known, goal: XY, step: float, max_iter: int, goal_bias: float, rng: np.random.Generator
) -> tuple[int | None, int]:
    """Grow ``tree`` until it joins ``goal`` or ``max_iter`` samples are drawn.

    Returns the index of the goal's node (``None`` when not joined) and the
    samples drawn. A goal sample extends the nearest of the
    :data:`_GOAL_TRIES` nearest nodes whose step towards it is clear; any
    other sample extends the nearest node only. No node is added within a
    quarter cell of another. Every node added is sensed from.
    """
    if known.clear(tree.point(0), goal):
        return tree.add(goal, 0), 0
    twin = 0.25 * known.grid.spec.resolution
    it = 0
    while it < max_iter:
        it += 1
        to_goal = rng.random() < goal_bias
        q = goal if to_goal else known.sample(rng)
        for j in tree.nearest(q, _GOAL_TRIES if to_goal else 1):
            at = tree.point(j)
            new = _steer(at, q, step)
            # A node where there is one already adds nothing (a goal sample
            # blocked from its nearest nodes would add the same one again).
            if known.clear(at, new) and math.dist(new, tree.point(tree.nearest(new)[0])) > twin:
                break
        else:
            continue
        k = tree.add(new, j)
        known.sense(new)
        if math.dist(new, goal) <= 1e-9:
            return k, it
        if math.dist(new, goal) <= step and known.clear(new, goal):
            return tree.add(goal, k), it
    return None, it


class _Tree:
    """Nodes and their parents (-1 for the root), in arrays grown by doubling.

    Parameters
    ----------
    root
        The first node, metres.
    """

    def __init__(self, root: XY) -> None:
        self.xy: npt.NDArray[np.float64] = np.zeros((64, 2))
        self.parent: list[int] = [-1]
        self.xy[0] = root
        self.n = 1

    def point(self, i: int) -> XY:
        """Node ``i``, metres."""
        return (float(self.xy[i, 0]), float(self.xy[i, 1]))

    def add(self, p: XY, parent: int) -> int:
        """Add a node; its index."""
        if self.n == self.xy.shape[0]:
            self.xy = np.concatenate([self.xy, np.zeros_like(self.xy)])
        self.xy[self.n] = p
        self.parent.append(parent)
        self.n += 1
        return self.n - 1

    def nearest(self, q: XY, k: int = 1) -> list[int]:
        """Indices of the ``k`` nodes nearest ``q``, nearest first."""
        d = (self.xy[: self.n, 0] - q[0]) ** 2 + (self.xy[: self.n, 1] - q[1]) ** 2
        if k == 1 or self.n <= k:
            return [int(np.argmin(d))] if k == 1 else [int(i) for i in np.argsort(d, kind="stable")]
        part = np.argpartition(d, k - 1)[:k]
        return [int(i) for i in part[np.argsort(d[part], kind="stable")]]

    def path_to(self, i: int) -> list[XY]:
        """The nodes from the root to node ``i``."""
        out: list[XY] = []
        while i >= 0:
            out.append(self.point(i))
            i = self.parent[i]
        return out[::-1]


def _steer(a: XY, q: XY, step: float) -> XY:
    """``q`` if within ``step`` of ``a``, else the point ``step`` from ``a`` towards it."""
    d = math.dist(a, q)
    if d <= step:
        return q
    return (a[0] + step * (q[0] - a[0]) / d, a[1] + step * (q[1] - a[1]) / d)


class Known:
    """The safe cells the vehicle's sensor has seen: free along a ray short of its first return.

    Parameters
    ----------
    grid
        The vehicle's follow grid (the safe mask): a seen cell is known
        safe if it is free in it.
    sensor
        The range sensor.
    """

    def __init__(self, grid: FollowGrid, sensor: RangeSensor) -> None:
        self.grid = grid
        self.sensor = sensor
        spec = grid.spec
        self.cells = bytearray(spec.rows * spec.cols)
        self._flat = np.frombuffer(self.cells, dtype=np.uint8)
        self._safe = grid.mask.ravel()
        step = spec.resolution / 2.0
        self._dist = np.arange(step, sensor.params.range_m + step / 2.0, step)
        self.box = [math.inf, math.inf, -math.inf, -math.inf]  # west, south, east, north, metres
        self.scans = 0
        self._off: tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]] | None = None

    def sense(self, p: XY) -> None:
        """Scan from ``p`` and learn the cells the rays crossed short of their first return."""
        scan = self.sensor.scan(p[0], p[1], 0.0)
        self.scans += 1
        if self._off is None:
            # Where each ray's samples lie from the vehicle: the sensor's geometry, equation (2).
            self._off = hull_to_global(0.0, 0.0, heading_to_au(0.0), self.sensor.params.offset_m, self._dist[None, :], scan.theta1[:, None])
        ox, oy = self._off
        seen = self._dist[None, :] < scan.ranges[:, None]
        xs, ys = np.append(ox[seen] + p[0], p[0]), np.append(oy[seen] + p[1], p[1])
        spec = self.grid.spec
        cols = np.floor((xs - spec.west) / spec.resolution).astype(np.int64)
        rows = np.floor((spec.north - ys) / spec.resolution).astype(np.int64)
        inside = (rows >= 0) & (rows < spec.rows) & (cols >= 0) & (cols < spec.cols)
        flat = rows[inside] * spec.cols + cols[inside]
        self._flat[flat] = self._safe[flat]
        w, s, e, n = self.box
        self.box = [min(w, float(xs.min())), min(s, float(ys.min())), max(e, float(xs.max())), max(n, float(ys.max()))]

    def clear(self, a: XY, b: XY) -> bool:
        """Whether every cell the segment ``a -> b`` touches is known and safe."""
        s = self.grid.spec
        return segment_clear_cells(self.cells, s.rows, s.cols, s.west, s.north, s.resolution, a, b)

    def sample(self, rng: np.random.Generator) -> XY:
        """A point drawn uniformly over the box of what has been seen."""
        w, s, e, n = self.box
        return (float(rng.uniform(w, e)), float(rng.uniform(s, n)))


def shortcut(path: list[XY], clear: Callable[[XY, XY], bool], passes: int) -> list[XY]:
    """``path`` shortened by greedy line-of-sight passes.

    A pass goes from each point to the farthest later one in sight; passes
    alternate forwards and backwards along the path (a second pass the same
    way would change nothing), and stop early once neither way changes it.
    """
    out = list(path)
    unchanged = 0
    for k in range(passes):
        forward = k % 2 == 0
        seq = out if forward else out[::-1]
        short = [seq[0]]
        i = 0
        while i < len(seq) - 1:
            j = len(seq) - 1
            # Always checked in the direction the vehicle sails.
            while j > i + 1 and not (clear(seq[i], seq[j]) if forward else clear(seq[j], seq[i])):
                j -= 1
            short.append(seq[j])
            i = j
        unchanged = unchanged + 1 if len(short) == len(seq) else 0
        out = short if forward else short[::-1]
        if unchanged >= 2:
            break
    return out
