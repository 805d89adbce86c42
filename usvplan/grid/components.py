"""Connected components on the grid: the sea of an area, obstacle perimeters.

Water is 4-connected (a wall of cells touching only at corners holds it);
obstacles are 8-connected, the complement's rule.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
from scipy import ndimage

from usvplan.geometry import Mask

FOUR = ndimage.generate_binary_structure(2, 1)
EIGHT = ndimage.generate_binary_structure(2, 2)

#: Above this many cells inside the area, the vote for the largest component is sampled.
_VOTE_CELLS = 1_000_000


def component_in(mask: Mask, area_mask: Mask) -> Mask:
    """The 4-connected component of ``mask`` with the most cells inside ``area_mask``.

    On big areas the cells are counted on a regular lattice of about a
    million of them: labelling is exact, only the vote is sampled, and it
    can differ from the exact count only between components of nearly equal
    size inside the area. Empty if ``mask`` has no cell inside the area.
    """
    labels, n = ndimage.label(mask, structure=FOUR)
    if n == 0:
        return np.zeros(mask.shape, dtype=bool)
    inside = int(np.count_nonzero(area_mask))
    step = max(1, int(math.sqrt(inside / _VOTE_CELLS)))
    sub_labels = labels[::step, ::step]
    sub_area = area_mask[::step, ::step]
    if not sub_area.any():
        sub_labels, sub_area = labels, area_mask
    counts = np.bincount(np.where(sub_area, sub_labels, 0).ravel(), minlength=n + 1)
    counts[0] = 0
    best = int(np.argmax(counts))
    if counts[best] == 0:
        return np.zeros(mask.shape, dtype=bool)
    return np.asarray(labels == best)


def perimeter(labels: npt.NDArray[np.int32], lab: int, box: tuple[slice, slice] | None) -> int:
    """Cell edges between component ``lab`` of ``labels`` and cells not in it.

    ``box`` is the component's bounding box (``ndimage.find_objects``), or
    ``None`` to search the whole grid.
    """
    if box is None:
        box = (slice(0, labels.shape[0]), slice(0, labels.shape[1]))
    r0 = max(box[0].start - 1, 0)
    r1 = min(box[0].stop + 1, labels.shape[0])
    c0 = max(box[1].start - 1, 0)
    c1 = min(box[1].stop + 1, labels.shape[1])
    m = np.pad(labels[r0:r1, c0:c1] == lab, 1)
    return int(np.count_nonzero(m[1:, :] != m[:-1, :]) + np.count_nonzero(m[:, 1:] != m[:, :-1]))


class ObstacleLabels:
    """8-connected obstacles of a free mask, labelled once, with their perimeters on demand.

    Parameters
    ----------
    free
        Free cells; obstacles are the rest.
    """

    def __init__(self, free: Mask) -> None:
        labels, _ = ndimage.label(~free, structure=EIGHT)
        self.labels = labels.astype(np.int32, copy=False)
        self.boxes = ndimage.find_objects(self.labels)
        self._perimeters: dict[int, int] = {}

    def perimeter_at(self, row: int, col: int) -> int:
        """Perimeter, in cell edges, of the obstacle holding cell ``(row, col)``."""
        lab = int(self.labels[row, col])
        if lab not in self._perimeters:
            box = self.boxes[lab - 1] if lab > 0 else None
            self._perimeters[lab] = perimeter(self.labels, lab, box)
        return self._perimeters[lab]


def cut_off_at_edge(free: Mask, sea: Mask, area_mask: Mask) -> int:
    """Cells of the area's water cut off from its sea whose water reaches the grid's edge.

    Only such water can join the sea beyond the grid (round a headland
    outside the margin); water cut off inside the grid (a lagoon, a pond)
    cannot, however wide the margin.
    """
    labels, n = ndimage.label(free & ~sea, structure=FOUR)
    if n == 0:
        return 0
    edge = np.unique(np.concatenate([labels[0], labels[-1], labels[:, 0], labels[:, -1]]))
    edge = edge[edge > 0]
    return int(np.count_nonzero(np.isin(labels, edge) & area_mask))
