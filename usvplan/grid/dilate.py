"""Dilations on the grid: exact disks round cells, and the band along the grid's edge."""

from __future__ import annotations

import math

import numpy as np
from scipy import ndimage
from scipy.spatial import cKDTree

from usvplan.geometry import Mask
from usvplan.grid.spec import GridSpec


def dilate_mask(mask: Mask, distance_m: float, resolution_m: float) -> Mask:
    """Cells whose centre is within ``distance_m`` of the centre of a ``mask`` cell.

    The Euclidean distance transform runs only over the bounding box of
    ``mask`` grown by the distance, so a few obstacle cells cost little.
    """
    if distance_m <= 0 or not mask.any():
        return mask.copy()
    pad = int(math.ceil(distance_m / resolution_m)) + 1
    rows = np.flatnonzero(mask.any(axis=1))
    cols = np.flatnonzero(mask.any(axis=0))
    r0, r1 = max(int(rows[0]) - pad, 0), min(int(rows[-1]) + pad + 1, mask.shape[0])
    c0, c1 = max(int(cols[0]) - pad, 0), min(int(cols[-1]) + pad + 1, mask.shape[1])
    crop = mask[r0:r1, c0:c1]
    dist = ndimage.distance_transform_edt(~crop, sampling=resolution_m)
    out = np.zeros_like(mask)
    out[r0:r1, c0:c1] = dist <= distance_m
    return out


def edge_band(spec: GridSpec, distance_m: float) -> Mask:
    """Cells whose centre is within ``distance_m`` of the grid's outer edge."""
    out = np.zeros(spec.shape, dtype=bool)
    k = int(math.floor(distance_m / spec.resolution + 0.5))
    k = max(k, 1) if distance_m > 0 else 0
    if k:
        out[:k, :] = True
        out[-k:, :] = True
        out[:, :k] = True
        out[:, -k:] = True
    return out


#: Above this many cells, :func:`near` measures on blocks of cells (an EDT of the whole grid costs seconds).
NEAR_EXACT_CELLS = 12_000_000


def near(mask: Mask, distance_m: float, resolution_m: float) -> Mask:
    """Cells whose centre is within ``distance_m`` of a ``mask`` cell's centre (``mask`` included).

    Exact (a Euclidean distance transform) up to :data:`NEAR_EXACT_CELLS`
    cells; beyond, on blocks of ``f x f`` cells that hold a ``mask`` cell,
    the distance grown by a block's diagonal, so that nothing within the
    distance is left out (a little beyond it may be counted in).
    """
    if not mask.any():
        return mask.copy()
    if mask.size <= NEAR_EXACT_CELLS:
        return np.asarray(ndimage.distance_transform_edt(~mask, sampling=resolution_m) <= distance_m)
    f = int(math.ceil(math.sqrt(mask.size / NEAR_EXACT_CELLS)))
    rows, cols = -(-mask.shape[0] // f), -(-mask.shape[1] // f)
    padded = np.zeros((rows * f, cols * f), dtype=bool)
    padded[: mask.shape[0], : mask.shape[1]] = mask
    blocks = padded.reshape(rows, f, cols, f).any(axis=(1, 3))
    close = ndimage.distance_transform_edt(~blocks, sampling=f * resolution_m) <= distance_m + f * resolution_m * math.sqrt(2.0)
    out = np.repeat(np.repeat(close, f, axis=0), f, axis=1)[: mask.shape[0], : mask.shape[1]]
    return np.asarray(out | mask)


#: Above this many cells to decide, :func:`near_within` leaves it to :func:`near` (the candidates' indices cost memory).
NEAR_WITHIN_MAX_CANDIDATES = 5_000_000


def near_within(mask: Mask, among: Mask, distance_m: float, resolution_m: float) -> Mask:
    """The cells of ``among`` whose centre is within ``distance_m`` of a ``mask`` cell's centre.

    ``among & near(mask, ...)``, exact at any grid size, and cheap where
    ``among`` lies mostly in ``mask`` (the water to search, against where the
    vehicle can be): only the cells of ``among`` outside ``mask`` are
    decided, each by its nearest cell of ``mask``'s rim (a KD-tree). The
    nearest ``mask`` cell of any cell outside it is on that rim: a cell whose
    eight neighbours are all in ``mask`` has one nearer still.
    """
    out = among & mask
    rows, cols = np.nonzero(among & ~mask)
    if not len(rows) or not mask.any():
        return out
    if len(rows) > NEAR_WITHIN_MAX_CANDIDATES:
        return among & near(mask, distance_m, resolution_m)
    rim_r, rim_c = np.nonzero(mask & ~_eroded(mask))
    tree = cKDTree(np.column_stack([rim_r, rim_c]))
    reach = distance_m / resolution_m
    _, nearest = tree.query(np.column_stack([rows, cols]), distance_upper_bound=reach * (1.0 + 1e-9) + 1e-9)
    found = nearest < len(rim_r)
    k = nearest[found]
    # Decided on the exact squared distance, as the distance transform decides it.
    dr = (rows[found] - rim_r[k]) * resolution_m
    dc = (cols[found] - rim_c[k]) * resolution_m
    close = np.sqrt(dr * dr + dc * dc) <= distance_m
    out[rows[found][close], cols[found][close]] = True
    return out


def _eroded(mask: Mask) -> Mask:
    """Cells whose eight neighbours are all in ``mask`` (beyond the grid counts as in it): a separable 3 x 3 minimum."""
    rows_min = mask.copy()
    rows_min[1:] &= mask[:-1]
    rows_min[:-1] &= mask[1:]
    out = rows_min.copy()
    out[:, 1:] &= rows_min[:, :-1]
    out[:, :-1] &= rows_min[:, 1:]
    return out


def turnable(navigable: Mask, radius_m: float, resolution_m: float) -> Mask:
    """The navigable cells on a circle of radius ``radius_m`` that lies wholly in the navigable water.

    Where a vehicle with that turning radius can turn back (a U-turn is two
    such half circles, a loop one whole): its track may end there and come
    back. A circle is centred on a cell whose centre is at least
    ``radius_m`` plus half a cell from every cell that is not navigable (so
    the circle stays in navigable cells); the cells within ``radius_m`` of
    such a centre are on one. An opening of the mask by a disk, in cells:
    exact to a cell, and on the cautious side (a circle centred between
    cells is not tried).

    Parameters
    ----------
    navigable
        Where the vehicle may be.
    radius_m
        The turning radius, metres.
    resolution_m
        The cell size, metres.
    """
    centres = ndimage.binary_erosion(navigable, structure=_disk(radius_m + resolution_m / 2.0, resolution_m, strict=True), border_value=1)
    return np.asarray(ndimage.binary_dilation(centres, structure=_disk(radius_m, resolution_m, strict=False)) & navigable)


def _disk(radius_m: float, resolution_m: float, strict: bool) -> Mask:
    """Cell offsets whose centres are within ``radius_m`` (``strict``: nearer than it) of the middle cell's."""
    k = int(math.ceil(radius_m / resolution_m))
    r, c = np.mgrid[-k : k + 1, -k : k + 1]
    d = np.hypot(r, c) * resolution_m
    return np.asarray(d < radius_m if strict else d <= radius_m)
