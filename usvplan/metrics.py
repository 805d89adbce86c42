"""Figures of a path: length, turns, duration, clearance, excursions outside the area.

(The route simplification that never lets a straight stretch cross a cell
the vehicle may not enter is :func:`usvplan.grid.paths.simplify_clear`.)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import shapely
from scipy import ndimage
from shapely.geometry import LineString
from shapely.geometry.base import BaseGeometry

from usvplan.geometry import Mask, Points, as_points
from usvplan.grid.spec import GridSpec
from usvplan.world import ObstacleSet

#: A course change larger than this at a route point counts as a turn.
TURN_THRESHOLD_DEG = 30.0


def courses_deg(points: Points) -> npt.NDArray[np.float64]:
    """Grid bearing of every segment, degrees in [0, 360)."""
    d = np.diff(points, axis=0)
    return np.degrees(np.arctan2(d[:, 0], d[:, 1])) % 360.0


def course_changes_deg(points: Points) -> npt.NDArray[np.float64]:
    """Absolute course change at every interior point, degrees in [0, 180]."""
    c = courses_deg(points)
    if len(c) < 2:
        return np.empty(0)
    dc = np.abs((np.diff(c) + 180.0) % 360.0 - 180.0)
    return dc


def turns(points: Points, threshold_deg: float = TURN_THRESHOLD_DEG) -> int:
    """Route points where the course changes by more than ``threshold_deg``."""
    return int(np.count_nonzero(course_changes_deg(points) > threshold_deg))


@dataclass(frozen=True)
class Clearance:
    """The route's closest approach to a true obstacle.

    Attributes
    ----------
    min_m
        Smallest distance, metres (``inf`` with no obstacle on the grid).
    at
        The route point where it happens, metres, or ``None``.
    """

    min_m: float
    at: tuple[float, float] | None


def clearance(route: Points, obstacles: ObstacleSet, unknown: BaseGeometry | None, spec: GridSpec) -> Clearance:
    """Smallest distance from the route to the true obstacles, measured.

    Exact for obstacles known as geometry (charted polygons and walls, and
    unknown obstacles); for obstacles known only as cells (raster charts,
    cells without data) the distance to the cell's square, from route points
    half a cell apart.

    Notes
    -----
    A long route against a long coast is cut down to size on both sides:
    the route into chunks of at most 256 points, the obstacles into tiles of
    about 2 km, so that each exact distance is between small geometries and
    an STR-tree finds, for each chunk, the nearest tile.
    """
    out = clearances([route], obstacles, unknown, spec)
    return out[0] if out else Clearance(math.inf, None)


def clearances(lines: Sequence[Points], obstacles: ObstacleSet, unknown: BaseGeometry | None, spec: GridSpec) -> list[Clearance]:
    """:func:`clearance` of each of several polylines (each measured on its own; none for an empty one)."""
    parts = [g for g in list(obstacles.polygons) + list(obstacles.walls) if g is not None and not g.is_empty]
    if unknown is not None and not unknown.is_empty:
        parts += [g for g in shapely.get_parts(unknown) if not g.is_empty]
    lines = [np.vstack([p, p]) if len(p) == 1 else p for p in lines if len(p)]
    best: list[tuple[float, tuple[float, float] | None]] = [(math.inf, None)] * len(lines)
    if not lines:
        return []
    owner, chunks = zip(*[(k, LineString(p[i : i + 256])) for k, p in enumerate(lines) for i in range(0, max(len(p) - 1, 1), 255)])
    if parts:
        tiles = _tiles(parts, 2000.0)
        tree = shapely.STRtree(tiles)
        (ci, ti), dist = tree.query_nearest(list(chunks), return_distance=True, all_matches=False)
        line_of = np.asarray(owner, dtype=np.int64)[ci]
        # Each line's nearest chunk: the first of its own after sorting by line, then distance.
        order = np.lexsort((dist, line_of))
        _, first = np.unique(line_of[order], return_index=True)
        for j in order[first]:
            x, y = shapely.get_coordinates(shapely.shortest_line(chunks[int(ci[j])], tiles[int(ti[j])]))[0]
            best[int(line_of[j])] = (float(dist[j]), (float(x), float(y)))
    mask = obstacles.mask
    if mask is not None and mask.any():
        for k, (d, at) in enumerate(_mask_clearances([LineString(p) for p in lines], mask, spec)):
            if d < best[k][0]:
                best[k] = (d, at)
    return [Clearance(min_m=d, at=at) for d, at in best]


def _tiles(parts: list[BaseGeometry], size: float) -> list[BaseGeometry]:
    """Geometries cut into pieces no larger than ``size`` metres square."""
    out: list[BaseGeometry] = []
    for g in parts:
        minx, miny, maxx, maxy = g.bounds
        if maxx - minx <= size and maxy - miny <= size:
            out.append(g)
            continue
        xs = np.arange(math.floor(minx / size) * size, maxx + size, size)
        ys = np.arange(math.floor(miny / size) * size, maxy + size, size)
        for x0 in xs[:-1]:
            for y0 in ys[:-1]:
                piece = shapely.clip_by_rect(g, x0, y0, x0 + size, y0 + size)
                if not piece.is_empty:
                    out.append(piece)
    return out


def _mask_clearances(lines: list[LineString], mask: Mask, spec: GridSpec) -> list[tuple[float, tuple[float, float] | None]]:
    """Distance from each line to cells of ``mask`` taken as squares, metres."""
    res = spec.resolution
    each = [shapely.get_coordinates(shapely.segmentize(line, res / 2.0)) for line in lines]
    # The lines' points one after the other: line k's are pts[ends[k] - len(each[k]) : ends[k]].
    ends = np.cumsum([len(p) for p in each]).tolist()
    pts = np.vstack(each) if each else np.zeros((0, 2))
    if not len(pts):
        return [(math.inf, None)] * len(lines)
    r, c = spec.rowcol(pts[:, 0], pts[:, 1])
    r = np.clip(r, 0, spec.rows - 1)
    c = np.clip(c, 0, spec.cols - 1)
    for pad in (8, 64, 512, max(spec.rows, spec.cols)):
        r0, r1 = max(int(r.min()) - pad, 0), min(int(r.max()) + pad + 1, spec.rows)
        c0, c1 = max(int(c.min()) - pad, 0), min(int(c.max()) + pad + 1, spec.cols)
        crop = mask[r0:r1, c0:c1]
        if crop.any():
            break
    d = ndimage.distance_transform_edt(~crop, sampling=res)[r - r0, c - c0]
    out: list[tuple[float, tuple[float, float] | None]] = []
    for a, b in zip([0] + ends[:-1], ends):
        if a == b:
            out.append((math.inf, None))
            continue
        j = a + int(np.argmin(d[a:b]))
        # A square cell's edge is up to half a cell nearer than its centre.
        out.append((max(float(d[j]) - res / 2.0, 0.0), (float(pts[j, 0]), float(pts[j, 1]))))
    return out


@dataclass(frozen=True)
class Excursion:
    """How far the route goes outside the search area.

    Attributes
    ----------
    length_m
        Route length outside the area, metres.
    max_distance_m
        Farthest a route point gets from the area, metres.
    """

    length_m: float
    max_distance_m: float


def excursion(route: Points, area: BaseGeometry, resolution_m: float) -> Excursion:
    """Length and depth of the route's excursions outside the area.

    Only the segments that may leave the area are looked at closely (an end
    outside, or, for an area that is not convex, crossing its boundary):
    they are measured on points a cell apart.
    """
    if len(route) < 2:
        return Excursion(0.0, 0.0)
    shapely.prepare(area)
    # On the boundary counts as inside.
    inside_v = shapely.intersects_xy(area, route[:, 0], route[:, 1])
    suspect = ~inside_v[:-1] | ~inside_v[1:]
    if not area.equals(area.convex_hull):
        candidates = np.flatnonzero(~suspect)
        if len(candidates):
            segs = shapely.linestrings(np.stack([route[candidates], route[candidates + 1]], axis=1))
            suspect[candidates[shapely.intersects(segs, area.boundary)]] = True
    idx = np.flatnonzero(suspect)
    if not len(idx):
        return Excursion(0.0, 0.0)
    length_out = 0.0
    far = 0.0
    for k in idx:
        seg = LineString(route[k : k + 2])
        pts = shapely.get_coordinates(shapely.segmentize(seg, resolution_m))
        inside = shapely.intersects_xy(area, pts[:, 0], pts[:, 1])
        steps = np.hypot(*np.diff(pts, axis=0).T)
        length_out += float(steps[~inside[:-1] & ~inside[1:]].sum())
        if (~inside).any():
            far = max(far, float(shapely.distance(shapely.points(pts[~inside]), area).max()))
    return Excursion(length_m=length_out, max_distance_m=far)


@dataclass(frozen=True)
class Smoothness:
    """The paper's smoothness figures (tables 4 and 6, equations 7 and 8), over the bypasses.

    Attributes
    ----------
    point_angle_std_deg, point_angle_var_deg2
        Population standard deviation and variance of the angles between
        consecutive path points (the corner angle at each point, 180 for
        straight on).
    course_angle_std_deg, course_angle_var_deg2
        The same of the course angles, measured from the Y axis (grid
        north) in a window centred on each bypass's own M-line bearing (so
        a bypass of a track heading north does not wrap at 0/360, and the
        figures of bypasses of tracks heading different ways can be pooled:
        what is measured is the spread of the heading about the track).
    corner_angle_mean_deg, corner_angle_min_deg
        Mean and smallest corner angle (figures 14 and 19).
    points
        Corner points counted.
    """

    point_angle_std_deg: float
    point_angle_var_deg2: float
    course_angle_std_deg: float
    course_angle_var_deg2: float
    corner_angle_mean_deg: float
    corner_angle_min_deg: float
    points: int


def smoothness(polylines: list[Points], bearings_deg: list[float]) -> Smoothness:
    """Smoothness of the bypass polylines (each including the joins with the track).

    ``bearings_deg`` are the M-line bearings of the bypasses, for the course
    angle window.
    """
    corners: list[npt.NDArray[np.float64]] = []
    courses: list[npt.NDArray[np.float64]] = []
    for p, beta in zip(polylines, bearings_deg):
        p = as_points(p)
        if len(p) < 2:
            continue
        c = courses_deg(p)
        courses.append((c - beta + 180.0) % 360.0 - 180.0)
        if len(p) >= 3:
            corners.append(180.0 - course_changes_deg(p))
    if not courses:
        nan = float("nan")
        return Smoothness(nan, nan, nan, nan, nan, nan, 0)
    ca = np.concatenate(courses)
    pa = np.concatenate(corners) if corners else np.array([180.0])
    return Smoothness(
        point_angle_std_deg=float(pa.std()),
        point_angle_var_deg2=float(pa.var()),
        course_angle_std_deg=float(ca.std()),
        course_angle_var_deg2=float(ca.var()),
        corner_angle_mean_deg=float(pa.mean()),
        corner_angle_min_deg=float(pa.min()),
        points=int(pa.size),
    )


def span_polylines(route: Points, spans: list[tuple[int, int]]) -> list[Points]:
    """The route's bypasses with one route point either side (their joins with the track)."""
    return [route[max(a - 1, 0) : min(b + 2, len(route))] for a, b in spans]
