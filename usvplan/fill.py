"""Gap-filling: points to sail to so that water the pattern missed is searched.

Bypasses can leave pockets unsearched: behind a long obstacle, up a narrow
bay, between a coast and the lane trimmed short of it. For each missed
patch of reachable water at least a minimum size, nearest first from where
the vehicle is, this picks the patch's deepest point (the farthest from
searched water), then the nearest cell the vehicle can reach within the
footprint's radius of it, and takes that as a point to sail to; the disk of
the footprint round it counts as searched, and the patch is visited again
until what is left of it is smaller than the minimum or out of reach.

Offshore (``offshore=True``, the chart-aware layout's gap rounds): where
one point can search all that is left of the patch, the point is instead
the reachable cell within the footprint's radius of every cell of it that
lies farthest off the edge of the reachable water (up to the radius;
among equals, the one nearest the farthest cell of the patch). Most patches lie against a
coast, and their deepest point's nearest reachable cell is at the safety
distance from the land: the visit went in to the coast and turned back
there. From offshore it goes only as far as the patch needs and turns in
open water (``docs/design.md``, Coverage and gap-filling).

The points are sailed as transits by the mission's avoider
(:func:`usvplan.sim.sail_on`), and coverage is measured again on the route
actually sailed, transits included.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt
from scipy import ndimage
from scipy.spatial import ConvexHull, QhullError

from usvplan.coverage import MissedPatch
from usvplan.geometry import XY, Mask
from usvplan.world import GridWorld


def gap_targets(
    world: GridWorld,
    reachable: Mask,
    patches: Sequence[MissedPatch],
    radius_m: float,
    min_area_m2: float,
    start: XY,
    max_points: int = 400,
    offshore: bool = False,
) -> list[XY]:
    """Points to sail to, in order, to search the missed patches.

    Parameters
    ----------
    world
        The grid world.
    reachable
        Cells the vehicle can reach (its follow grid's component).
    patches
        The missed patches, in order (:attr:`usvplan.coverage.Coverage.patches`).
    radius_m
        The footprint's radius, metres.
    min_area_m2
        Patches (and leftovers) smaller than this are let be.
    start
        Where the vehicle is, metres.
    max_points
        At most this many points.
    offshore
        Visit a patch one point can search from the farthest such point off
        the edge of the reachable water (see the module's description).
    """
    spec = world.spec
    res = spec.resolution
    cell = spec.cell_area_m2
    todo = [k for k, p in enumerate(patches) if np.count_nonzero(p.mask) * cell >= min_area_m2]
    pad = int(math.ceil(radius_m / res)) + 2
    out: list[XY] = []
    pos = start
    while todo and len(out) < max_points:
        # The nearest patch to where the vehicle is.
        def dist(k: int) -> float:
            p = patches[k]
            x, y = spec.xy((p.rows.start + p.rows.stop) / 2.0, (p.cols.start + p.cols.stop) / 2.0)
            return math.hypot(float(x) - pos[0], float(y) - pos[1])

        k = min(todo, key=lambda j: (dist(j), j))
        todo.remove(k)
        p = patches[k]
        r0, r1 = max(p.rows.start - pad, 0), min(p.rows.stop + pad, spec.rows)
        c0, c1 = max(p.cols.start - pad, 0), min(p.cols.stop + pad, spec.cols)
        left = np.zeros((r1 - r0, c1 - c0), dtype=bool)
        left[p.rows.start - r0 : p.rows.stop - r0, p.cols.start - c0 : p.cols.stop - c0] = p.mask
        reach = reachable[r0:r1, c0:c1]
        if not reach.any():
            continue
        # Nearest reachable cell to every cell of the crop.
        dreach, (ir, ic) = ndimage.distance_transform_edt(~reach, sampling=res, return_indices=True)
        rr, cc = np.indices(left.shape)
        # What lies beyond the footprint of every reachable cell cannot be searched from there: the
        # rest of the patch can (a patch up a narrow creek is searched as far as the footprint reaches).
        left &= dreach <= radius_m
        # How far each cell lies off the edge of the reachable water, for offshore points.
        off = ndimage.distance_transform_edt(reach, sampling=res) if offshore else None
        while left.any() and left.sum() * cell >= min_area_m2 and len(out) < max_points:
            depth = ndimage.distance_transform_edt(left, sampling=res)
            m = int(np.argmax(depth))
            mr, mc = divmod(m, left.shape[1])
            tr, tc = int(ir[mr, mc]), int(ic[mr, mc])
            if off is not None:
                tr, tc = _offshore(left, reach, off, res, radius_m, (mr, mc)) or (tr, tc)
            x, y = spec.xy(r0 + tr, c0 + tc)
            out.append((float(x), float(y)))
            pos = out[-1]
            disk = np.hypot((rr - tr) * res, (cc - tc) * res) <= radius_m
            before = int(left.sum())
            left &= ~disk
            if int(left.sum()) == before:
                break
    return out


def _offshore(
    left: Mask, reach: Mask, off: npt.NDArray[np.float64], res: float, radius_m: float, deepest: tuple[int, int]
) -> tuple[int, int] | None:
    """The cell of ``reach`` within ``radius_m`` of every cell of ``left`` that lies farthest off the edge of ``reach``.

    ``off`` is each cell's distance off that edge, metres; distances count
    up to ``radius_m`` (farther off is no better); among equals, the cell
    whose farthest cell of ``left`` is the nearest. ``None`` where no cell of
    ``reach`` is within the radius of all of ``left``. ``deepest`` is a cell
    of ``left``; cells are ``(row, col)`` of the crop, ``res`` metres.
    """
    pr, pc = np.nonzero(left)
    if max(int(pr.max() - pr.min()), int(pc.max() - pc.min())) * res > 2.0 * radius_m:
        return None  # wider than the footprint: no one point searches it
    if len(pr) >= 3:
        # The farthest cell of a set from any point is a corner of its hull.
        try:
            hull = ConvexHull(np.column_stack([pr, pc]).astype(np.float64)).vertices
            pr, pc = pr[hull], pc[hull]
        except QhullError:  # in a line: every cell is kept
            pass
    qr, qc = np.nonzero(reach)
    # A cell that searches all of ``left`` is within the radius of its deepest cell, to begin with.
    near = np.hypot(qr - deepest[0], qc - deepest[1]) * res <= radius_m
    qr, qc = qr[near], qc[near]
    if not len(qr):
        return None
    far = np.sqrt(((qr[:, None] - pr[None, :]) ** 2 + (qc[:, None] - pc[None, :]) ** 2).max(axis=1)) * res
    ok = np.flatnonzero(far <= radius_m)
    if not len(ok):
        return None
    # Off the edge up to the radius; then the least reach to the patch's far side (in metres, a hair's weight).
    best = ok[int(np.argmax(np.minimum(off[qr[ok], qc[ok]], radius_m) - 1e-3 * far[ok]))]
    return int(qr[best]), int(qc[best])
