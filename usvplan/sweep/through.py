"""One pass through water too narrow to turn back in.

A vehicle that cannot pivot turns back only where a U-turn of its radius
fits (:func:`usvplan.grid.dilate.turnable`). Where the search area's
navigable water is nowhere that wide (a river, a canal, a channel between
islands), no lane can end inside it; yet the vehicle can search it by
sailing through: in where the water enters the area, out where it leaves
it, never turning back. This lays that pass: the shortest way through the
navigable water between two of the places where it crosses the area's
edge (or from the launch position to one of them), the one that searches
most of the water. Each straight leg of the way is a lane of the plan.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations

import numpy as np
from scipy import ndimage

from usvplan.coverage import ROUGH, searched_mask
from usvplan.geometry import XY, Mask, Points, as_points, length
from usvplan.grid.paths import PathFinder, simplify_clear
from usvplan.metrics import course_changes_deg
from usvplan.smooth import REVERSAL_DEG
from usvplan.world import GridWorld

#: The openings tried, the largest first: a pass joins two of them.
MAX_OPENINGS = 8


@dataclass(frozen=True)
class Pass:
    """One pass through the water.

    Attributes
    ----------
    way
        Its points, metres (local CRS), no two consecutive ones the same.
    searched_pct
        The share of the water to search within its footprint, percent.
    """

    way: Points
    searched_pct: float


def through_pass(world: GridWorld, finder: PathFinder, target: Mask, radius_m: float, start: XY | None) -> Pass | None:
    """The pass that searches most of ``target`` and never turns back; ``None``: no such pass.

    Parameters
    ----------
    world
        The grid world.
    finder
        Ways through its navigable water.
    target
        The water to search.
    radius_m
        The footprint's radius, metres: the route searches within it.
    start
        The launch position (the pass begins there), or ``None``: the pass
        begins where the water enters the area.
    """
    ends = openings(world)
    pairs = [(start, b) for b in ends] if start is not None else list(combinations(ends, 2))
    best: tuple[int, float, Points] | None = None
    for a, b in pairs:
        way = finder.long_path(a, b)
        if way is None:
            continue
        # Fewer, longer legs (lanes), still clear: the finder's way keeps bends of half a cell.
        way = as_points(simplify_clear(way, world.spec.resolution, finder.grid))
        if turns_back(way):
            continue
        # The most water searched, then the shortest.
        key = (int(np.count_nonzero(target & searched_mask(world, way, radius_m, ROUGH))), -length(way))
        if best is None or key > best[:2]:
            best = (*key, way)
    if best is None:
        return None
    total = np.count_nonzero(target)
    return Pass(way=best[2], searched_pct=100.0 * best[0] / total if total else 100.0)


def openings(world: GridWorld) -> list[XY]:
    """Where the navigable water crosses the area's edge: a navigable cell just outside it for each crossing, metres."""
    nav = world.navigable
    inside = nav & world.area_mask
    outside = nav & ~world.area_mask
    edge = outside & ndimage.binary_dilation(inside)
    labels, n = ndimage.label(edge, structure=np.ones((3, 3), dtype=bool))
    if n == 0:
        return []
    sizes = np.bincount(labels.ravel(), minlength=n + 1)[1:]
    out: list[XY] = []
    boxes = ndimage.find_objects(labels)
    for k in np.argsort(-sizes, kind="stable")[:MAX_OPENINGS]:
        box = boxes[k]
        rows, cols = np.nonzero(labels[box] == k + 1)
        rows, cols = rows + box[0].start, cols + box[1].start
        # The crossing's middle cell: the one nearest its centroid.
        i = int(np.argmin((rows - rows.mean()) ** 2 + (cols - cols.mean()) ** 2))
        x, y = world.spec.xy(rows[i], cols[i])
        out.append((float(x), float(y)))
    return out


def turns_back(way: Points) -> bool:
    """Whether ``way`` turns back anywhere (a corner the smoother would make a U-turn: :data:`usvplan.smooth.REVERSAL_DEG` or more)."""
    return bool((course_changes_deg(as_points(way)) >= REVERSAL_DEG - 1e-9).any())
