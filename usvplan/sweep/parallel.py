"""Parallel track search (IAMSAR; the paper's section 3.1).

Lanes run parallel to one direction, ``S`` apart, the first half a spacing
inside the area's first side; they are clipped to the search area and
trimmed at their ends to navigable water (water connected to the area's sea
and beyond the safety distance, on the *chart*: obstacles the chart does
not show are met by the vehicle's sensor). Whatever lies across a lane
between its ends (an island, a peninsula) stays in the plan: the vehicle
meets it and the avoider takes it round.

Frames: metres in the local CRS; bearings in degrees clockwise from grid
north unless named *true*.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from shapely.geometry import LineString
from shapely.geometry.base import BaseGeometry

from usvplan.errors import PlanningError
from usvplan.sweep.base import XY, Lane, Leg, SweepParams, SweepPlan
from usvplan.world import GridWorld


def unit(bearing_deg: float) -> tuple[float, float]:
    """Unit vector of a grid bearing (clockwise from grid north)."""
    b = math.radians(bearing_deg)
    return (math.sin(b), math.cos(b))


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


def parallel_track(area: BaseGeometry, world: GridWorld, params: SweepParams) -> SweepPlan:
    """Lay a parallel track search over ``area`` on the grid world.

    Parameters
    ----------
    area
        Search area, metres (local CRS).
    world
        The grid world; lanes are trimmed to its navigable water.
    params
        Spacing, direction (degrees true), launch position.
    """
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
    t_lo, t_hi = float(along.min()) - 1.0, float(along.max()) + 1.0
    offsets = lane_offsets(s_max - s_min, params.spacing_m)

    raw: list[tuple[float, XY, XY, XY | None, XY | None, str | None]] = []
    for off in offsets:
        s = s_min + off
        line = LineString([(s * nx + t_lo * ux, s * ny + t_lo * uy), (s * nx + t_hi * ux, s * ny + t_hi * uy)])
        pieces = line.intersection(area)
        coords = shapely.get_coordinates(pieces)
        if len(coords) < 2:
            continue
        t = coords[:, 0] * ux + coords[:, 1] * uy
        a = (s * nx + float(t.min()) * ux, s * ny + float(t.min()) * uy)
        b = (s * nx + float(t.max()) * ux, s * ny + float(t.max()) * uy)
        start, end, reason = _trim(world, a, b)
        raw.append((off, a, b, start, end, reason))
    if not raw:
        raise PlanningError("no lane of the pattern meets the search area")

    order, forward_first = _choose_csp(raw, params.start)
    lanes: list[Lane] = []
    legs: list[Leg] = []
    forward = forward_first
    previous_end: XY | None = None
    for number, k in enumerate(order, start=1):
        off, a, b, start, end, reason = raw[k]
        if not forward:
            a, b = b, a
            start, end = end, start
        lanes.append(
            Lane(number=number, offset_m=off, start=start, end=end, clipped_start=a, clipped_end=b, skipped=reason)
        )
        if reason is not None or start is None or end is None:
            continue
        if previous_end is not None:
            legs.append(Leg(kind="transit", start=previous_end, end=start))
        legs.append(Leg(kind="lane", start=start, end=end, lane=number))
        previous_end = end
        forward = not forward
    csp = next((lane.start for lane in lanes if lane.skipped is None), None)
    if params.start is not None and csp is not None:
        legs.insert(0, Leg(kind="transit", start=params.start, end=csp))
    first_dir = base_bearing if forward_first else (base_bearing + 180.0) % 360.0
    return SweepPlan(
        lanes=tuple(lanes),
        legs=tuple(legs),
        bearing_deg=(first_dir - params.grid_north_deg) % 360.0,
        grid_bearing_deg=first_dir,
        spacing_m=params.spacing_m,
        csp=csp,
    )


def _trim(world: GridWorld, a: XY, b: XY) -> tuple[XY | None, XY | None, str | None]:
    """Trim ``a -> b`` to its first and last navigable points (half-cell samples)."""
    spec = world.spec
    length = math.dist(a, b)
    n = max(2, int(math.ceil(length / (spec.resolution / 2.0))) + 1)
    f = np.linspace(0.0, 1.0, n)
    x = a[0] + f * (b[0] - a[0])
    y = a[1] + f * (b[1] - a[1])
    r, c = spec.rowcol(x, y)
    on = spec.contains_rc(r, c)
    r, c = np.clip(r, 0, spec.rows - 1), np.clip(c, 0, spec.cols - 1)
    nav = world.navigable[r, c] & on
    if not nav.any():
        if not (world.free[r, c] & on).any():
            return None, None, "on land or obstacles"
        if not (world.sea[r, c] & on).any():
            return None, None, "unreachable: its water is cut off from the search area's sea"
        return None, None, "no water beyond the safety distance"
    i0 = int(np.argmax(nav))
    i1 = int(n - 1 - np.argmax(nav[::-1]))
    start = (float(x[i0]), float(y[i0]))
    end = (float(x[i1]), float(y[i1]))
    if math.dist(start, end) < spec.resolution:
        return None, None, "shorter than a cell in navigable water"
    return start, end, None


def _choose_csp(
    raw: list[tuple[float, XY, XY, XY | None, XY | None, str | None]], start: XY | None
) -> tuple[list[int], bool]:
    """Lane order and the first lane's direction: the CSP nearest ``start``.

    Without a launch position the pattern begins at the first lane (the
    left-most, looking along the lanes) at its rear end.
    """
    idx = list(range(len(raw)))
    sailed = [k for k in idx if raw[k][5] is None]
    if start is None or not sailed:
        return idx, True
    best: tuple[float, int] | None = None
    choice = (idx, True)
    for option, (order, forward) in enumerate(((idx, True), (idx, False), (idx[::-1], True), (idx[::-1], False))):
        first = next(k for k in order if raw[k][5] is None)
        csp = raw[first][3] if forward else raw[first][4]
        assert csp is not None
        d = math.dist(csp, start)
        if best is None or (d, option) < best:
            best = (d, option)
            choice = (order, forward)
    return choice
