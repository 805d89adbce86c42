"""Types and formulas every stage shares: points in metres, masks, bearings.

Frames: x east and y north in metres of the local CRS (see :mod:`usvplan.crs`);
a *grid bearing* is degrees clockwise from grid north (the local CRS's y
axis). True bearings differ from grid bearings by the meridian convergence,
which :class:`usvplan.sweep.SweepParams` carries.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

#: A point, metres (local CRS).
XY = tuple[float, float]
#: A polyline or point set, ``(n, 2)`` metres.
Points = npt.NDArray[np.float64]
#: A boolean grid mask, ``(rows, cols)``; row 0 is the north edge.
Mask = npt.NDArray[np.bool_]
#: ``(minx, miny, maxx, maxy)``, in the units of its CRS.
BBox = tuple[float, float, float, float]


def bearing_deg(a: XY, b: XY) -> float:
    """Grid bearing from ``a`` to ``b``, degrees in [0, 360)."""
    return math.degrees(math.atan2(b[0] - a[0], b[1] - a[1])) % 360.0


def unit(bearing: float) -> XY:
    """Unit vector ``(east, north)`` of a grid bearing in degrees."""
    b = math.radians(bearing)
    return (math.sin(b), math.cos(b))


def path_length(path: Sequence[XY]) -> float:
    """Length of a polyline given as a sequence of points, metres."""
    return float(sum(math.dist(path[i], path[i + 1]) for i in range(len(path) - 1)))


def as_points(path: Sequence[XY] | Points) -> Points:
    """A path as an ``(n, 2)`` float array with repeated points removed."""
    p = np.asarray(path, dtype=np.float64).reshape(-1, 2)
    if len(p) < 2:
        return p
    keep = np.concatenate([[True], np.any(np.abs(np.diff(p, axis=0)) > 1e-9, axis=1)])
    return p[keep]


def length(points: Points) -> float:
    """Length of an ``(n, 2)`` polyline, metres."""
    if len(points) < 2:
        return 0.0
    return float(np.hypot(*np.diff(points, axis=0).T).sum())
