"""The frame of a parallel track pattern: the lanes' direction and their offsets across the area.

Frames: metres in the local CRS; bearings in degrees clockwise from grid
north unless named *true*.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from shapely.geometry.base import BaseGeometry

from usvplan.errors import PlanningError
from usvplan.geometry import XY, unit
from usvplan.grid.spec import GridSpec
from usvplan.sweep.base import SweepParams


def min_width_bearing(area: BaseGeometry, spacing_m: float) -> float:
    """Grid bearing in [0, 180) of the lanes needing the fewest tracks.

    Rotating calipers over the convex hull: the polygon's width across a
    direction is least across one of the hull's edges, so the candidate lane
    directions are the hull's edge directions. The fewest lanes
    (ceil(width / S)) wins, then the smaller width, then the smaller bearing.
    """
    hull = area.convex_hull
    if hull.geom_type != "Polygon":
        raise PlanningError("the search area has no extent to sweep")
    pts = np.asarray(hull.exterior.coords)[:-1]
    best: tuple[int, float, float] | None = None
    for i in range(len(pts)):
        e = pts[(i + 1) % len(pts)] - pts[i]
        length = math.hypot(e[0], e[1])
        if length == 0:
            continue
        ux, uy = e / length
        across = (pts[:, 0] - pts[i, 0]) * uy - (pts[:, 1] - pts[i, 1]) * ux
        width = float(across.max() - across.min())
        bearing = math.degrees(math.atan2(ux, uy)) % 180.0
        key = (math.ceil(width / spacing_m - 1e-9), round(width, 6), round(bearing, 6))
        if best is None or key < best:
            best = key
    assert best is not None
    return best[2]


def lane_offsets(width_m: float, spacing_m: float) -> list[float]:
    """Offsets of the lanes across a pattern ``width_m`` wide, from its first side.

    The first lane is S/2 inside; the others follow S apart. When the far
    side is more than S/2 beyond the last of them, one more lane is put S/2
    inside it, so both outer lanes are within S/2 of their sides and the
    swaths cover the whole width (that last pair is closer than S). An area
    narrower than S gets one lane down its middle.
    """
    s = spacing_m
    if width_m <= s:
        return [width_m / 2.0]
    out = []
    o = s / 2.0
    while o < width_m - 1e-9:
        out.append(o)
        o += s
    if out[-1] + s / 2.0 < width_m - 1e-6:
        out.append(width_m - s / 2.0)
    return out


@dataclass(frozen=True)
class Frame:
    """The pattern's frame: lanes along ``u`` (grid bearing ``base_bearing`` in [0, 180)), offsets along ``n`` from ``s_min``."""

    base_bearing: float
    u: XY
    n: XY
    s_min: float
    t_lo: float
    t_hi: float
    offsets: tuple[float, ...]

    def point(self, s: float, t: float) -> XY:
        """The point at offset ``s`` across and ``t`` along, metres."""
        return (s * self.n[0] + t * self.u[0], s * self.n[1] + t * self.u[1])


def frame_for(area: BaseGeometry, params: SweepParams) -> Frame:
    """The lanes' frame over ``area``: their direction (fewest lanes, or ``--angle`` true) and offsets."""
    if params.angle_deg is None:
        grid_bearing = min_width_bearing(area, params.spacing_m)
    else:
        grid_bearing = (params.angle_deg + params.grid_north_deg) % 360.0
    # Lanes are undirected until ordered: fold the direction into [0, 180).
    base_bearing = grid_bearing % 180.0
    ux, uy = unit(base_bearing)
    nx, ny = uy, -ux  # to the right of u
    hull = np.asarray(area.convex_hull.exterior.coords)
    across = hull[:, 0] * nx + hull[:, 1] * ny
    along = hull[:, 0] * ux + hull[:, 1] * uy
    s_min, s_max = float(across.min()), float(across.max())
    return Frame(
        base_bearing=base_bearing,
        u=(ux, uy),
        n=(nx, ny),
        s_min=s_min,
        t_lo=float(along.min()) - 1.0,
        t_hi=float(along.max()) + 1.0,
        offsets=tuple(lane_offsets(s_max - s_min, params.spacing_m)),
    )


def off_grid_line(s: float, nx: float, ny: float, spec: GridSpec) -> float:
    """Move an axis-aligned lane off a grid line by two millionths of a cell.

    A lane running exactly along a cell boundary is in two rows at once, and
    rounding decides which one each computation sees.
    """
    x, y = s * nx, s * ny
    res = spec.resolution
    fx = ((x - spec.west) / res) % 1.0
    fy = ((spec.north - y) / res) % 1.0
    on_x = abs(nx) > 0.5 and min(fx, 1.0 - fx) < 1e-6
    on_y = abs(ny) > 0.5 and min(fy, 1.0 - fy) < 1e-6
    return s + 2e-6 * res if on_x or on_y else s
