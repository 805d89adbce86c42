"""Gap-filling: points to sail to so that water the pattern missed is searched.

Bypasses can leave pockets unsearched: behind a long obstacle, up a narrow
bay, between a coast and the lane trimmed short of it. For each missed
patch of reachable water at least a minimum size, nearest first from where
the vehicle is, this picks the patch's deepest point (the farthest from
searched water), then the nearest cell the vehicle can reach within the
footprint's radius of it, and takes that as a point to sail to; the disk of
the footprint round it counts as searched, and the patch is visited again
until what is left of it is smaller than the minimum or out of reach.

The points are sailed as transits by the mission's avoider
(:func:`usvplan.sim.sail_on`), and coverage is measured again on the route
actually sailed, transits included.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from scipy import ndimage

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
        while left.any() and left.sum() * cell >= min_area_m2 and len(out) < max_points:
            depth = ndimage.distance_transform_edt(left, sampling=res)
            m = int(np.argmax(depth))
            mr, mc = divmod(m, left.shape[1])
            tr, tc = int(ir[mr, mc]), int(ic[mr, mc])
            x, y = spec.xy(r0 + tr, c0 + tc)
            out.append((float(x), float(y)))
            pos = out[-1]
            disk = np.hypot((rr - tr) * res, (cc - tc) * res) <= radius_m
            before = int(left.sum())
            left &= ~disk
            if int(left.sum()) == before:
                break
    return out
