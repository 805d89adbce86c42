"""The route as a vehicle that turns no tighter than its radius sails it, at the corners where the route turns tighter.

The smoother turns every corner it can on an arc of the vehicle's radius;
the corners left tighter (short legs at lane ends and gap points, turns back
with no room for a U-turn) are counted in the report, but a count does not
say how far the vehicle strays there, or how near land it then comes. This
sails those corners with a model vehicle: constant speed, curvature at most
``1 / radius``, steered by pure pursuit of the point one look-ahead further
along the route (the geometric law of many autopilots' waypoint followers),
from well before each tight stretch until well after it. Its track there is
what the report measures: how far it strays from the route, and its
clearance from the true obstacles.

A model, not a particular autopilot: an autopilot that slows down to turn
tighter strays less; one with a longer look-ahead cuts corners more.

Frames: metres in the local CRS.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import shapely

from usvplan.geometry import XY, Points
from usvplan.params import require_positive

#: A corner sampled on an arc turns this many degrees a point at most (the smoother's 7.5, with room).
UNSMOOTHED_DEG = 20.0
#: A tight stretch is sailed from this many radii before its first tight corner...
LEAD_RADII = 3.0
#: ...to this many after its last (the vehicle is back on the route well within it).
TRAIL_RADII = 8.0
#: Tight corners closer than this many radii along the route are sailed as one stretch.
JOIN_RADII = 4.0
#: The point the vehicle pursues moves on by at least this fraction of each of its steps.
PROGRESS = 0.5


@dataclass(frozen=True)
class FollowParams:
    """How the model vehicle sails.

    Attributes
    ----------
    radius_m
        Its turning radius, metres.
    lookahead_m
        Pure pursuit's look-ahead along the route, metres (``None``: the radius).
    step_m
        The integration step, metres (``None``: a fifth of the radius).
    """

    radius_m: float
    lookahead_m: float | None = None
    step_m: float | None = None

    def __post_init__(self) -> None:
        require_positive(self.radius_m, "radius_m")
        if self.lookahead_m is not None:
            require_positive(self.lookahead_m, "lookahead_m")
        if self.step_m is not None:
            require_positive(self.step_m, "step_m")

    @property
    def lookahead(self) -> float:
        return self.lookahead_m if self.lookahead_m is not None else self.radius_m

    @property
    def step(self) -> float:
        return self.step_m if self.step_m is not None else self.radius_m / 5.0


@dataclass(frozen=True, eq=False)
class Sailed:
    """The model vehicle's tracks at the route's tight stretches.

    Attributes
    ----------
    tracks
        One track for each tight stretch, metres, in route order.
    windows
        Each track's start and end along the route, metres from its start.
    max_deviation_m
        The farthest any track strays from the route, metres (0 with none).
    at
        The track point where that happens, or ``None``.
    """

    tracks: tuple[Points, ...]
    windows: tuple[tuple[float, float], ...]
    max_deviation_m: float
    at: XY | None


def tight_corners(route: Points, radius_m: float) -> npt.NDArray[np.int64]:
    """Indices of the route's points where it turns tighter than ``radius_m``.

    At a point turning by ``theta`` between legs ``l1`` and ``l2``, the
    route's radius is taken as ``min(l1, l2) / (2 sin(theta / 2))``: exact
    on an arc sampled evenly. A point turning by more than an arc's sample
    (:data:`UNSMOOTHED_DEG`) is a corner the smoother left as it was.
    """
    pts = np.asarray(route, dtype=np.float64)
    if len(pts) < 3:
        return np.zeros(0, dtype=np.int64)
    d = np.diff(pts, axis=0)
    leg = np.hypot(d[:, 0], d[:, 1])
    ok = leg > 1e-9
    heading = np.arctan2(d[:, 1], d[:, 0])
    turn = np.abs((heading[1:] - heading[:-1] + math.pi) % (2.0 * math.pi) - math.pi)
    short = np.minimum(leg[:-1], leg[1:])
    with np.errstate(divide="ignore"):
        local = np.where(turn > 1e-9, short / (2.0 * np.sin(turn / 2.0)), np.inf)
    tight = ((local < radius_m * (1.0 - 1e-3)) | (turn > math.radians(UNSMOOTHED_DEG))) & ok[:-1] & ok[1:]
    return np.flatnonzero(tight) + 1


def sail_tight_stretches(route: Points, params: FollowParams, tight_s: npt.NDArray[np.float64] | None = None) -> Sailed:
    """The model vehicle's tracks over every tight stretch of ``route`` (see the module's description).

    Parameters
    ----------
    route
        The route as the vehicle is given it, metres.
    params
        The model vehicle.
    tight_s
        Where the route turns tighter than the radius, metres along it
        (``None``: at its own :func:`tight_corners`). The plan finds them on
        the smoothed route, whose arcs are sampled evenly, and sails the
        waypoints made from it (:func:`along_waypoints`).
    """
    pts = np.asarray(route, dtype=np.float64)
    path = _Path(pts)
    along = _along(pts)[tight_corners(pts, params.radius_m)] if tight_s is None else np.asarray(tight_s, dtype=np.float64)
    if not len(along) or path.length <= 0.0:
        return Sailed(tracks=(), windows=(), max_deviation_m=0.0, at=None)
    r = params.radius_m
    tracks: list[Points] = []
    windows: list[tuple[float, float]] = []
    worst: tuple[float, XY | None] = (0.0, None)
    for first, last in _stretches(along, JOIN_RADII * r):
        window = (max(first - LEAD_RADII * r, 0.0), min(last + TRAIL_RADII * r, path.length))
        track, dev = _pursue(path, window, params)
        k = int(np.argmax(dev))
        if dev[k] > worst[0]:
            worst = (float(dev[k]), (float(track[k, 0]), float(track[k, 1])))
        tracks.append(track)
        windows.append(window)
    return Sailed(tracks=tuple(tracks), windows=tuple(windows), max_deviation_m=worst[0], at=worst[1])


def along_waypoints(route: Points, waypoints: Points, indices: npt.NDArray[np.int64]) -> npt.NDArray[np.float64]:
    """Where points ``indices`` of ``route`` lie along ``waypoints``, metres.

    Waypoints made from the route's own points (the plan's, simplified) place
    a route point between two of them in proportion to its distance along
    the route (their chords are within a fraction of a cell of it); other
    waypoints, where the point projects onto them.
    """
    wp = np.asarray(waypoints, dtype=np.float64)
    if len(wp) < 2:
        return np.zeros(len(indices))
    kept = _subsequence(route, wp)
    if kept is None:
        return np.asarray(shapely.line_locate_point(shapely.LineString(wp), shapely.points(route[indices])), dtype=np.float64)
    s = _along(route)
    return np.interp(s[indices], s[kept], _along(wp))


def _subsequence(route: Points, waypoints: Points) -> list[int] | None:
    """The indices of ``waypoints`` among ``route``'s points, in order, or ``None`` where they are not a subsequence of them."""
    kept = []
    i = 0
    for v in waypoints:
        while i < len(route) and not (route[i, 0] == v[0] and route[i, 1] == v[1]):
            i += 1
        if i == len(route):
            return None
        kept.append(i)
    return kept


def _along(pts: Points) -> npt.NDArray[np.float64]:
    """Each point's distance along the polyline from its start, metres."""
    return np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))])


def _stretches(s: npt.NDArray[np.float64], join_m: float) -> list[tuple[float, float]]:
    """Runs of positions along the route no more than ``join_m`` apart: (first, last)."""
    out: list[tuple[float, float]] = []
    for v in np.sort(s).tolist():
        if out and v - out[-1][1] <= join_m:
            out[-1] = (out[-1][0], v)
        else:
            out.append((v, v))
    return out


class _Path:
    """The route as a polyline measured along its length (plain floats: the vehicle steps thousands of times)."""

    def __init__(self, pts: Points) -> None:
        keep = np.concatenate([[True], np.hypot(*np.diff(pts, axis=0).T) > 1e-9])
        p = pts[keep]
        self.p = p
        seg = np.diff(p, axis=0)
        seg_len = np.hypot(seg[:, 0], seg[:, 1])
        self.x, self.y = p[:, 0].tolist(), p[:, 1].tolist()
        self.dx, self.dy, self.n = seg[:, 0].tolist(), seg[:, 1].tolist(), seg_len.tolist()
        self.s = np.concatenate([[0.0], np.cumsum(seg_len)]).tolist()
        self.length = float(self.s[-1])

    def _segment(self, s: float) -> int:
        return min(max(bisect.bisect_right(self.s, s) - 1, 0), len(self.n) - 1)

    def at(self, s: float) -> XY:
        """The point ``s`` metres along."""
        i = self._segment(s)
        t = (s - self.s[i]) / self.n[i]
        return (self.x[i] + t * self.dx[i], self.y[i] + t * self.dy[i])

    def heading(self, s: float) -> float:
        """The route's heading ``s`` metres along, radians counter-clockwise from east."""
        i = self._segment(s)
        return math.atan2(self.dy[i], self.dx[i])

    def project(self, x: float, y: float, lo: float, hi: float) -> tuple[float, float]:
        """The nearest point of the route between ``lo`` and ``hi`` metres along: its position along, and its distance."""
        best = (math.inf, 0.0)
        for i in range(self._segment(lo), self._segment(hi) + 1):
            n = self.n[i]
            t = min(max(((x - self.x[i]) * self.dx[i] + (y - self.y[i]) * self.dy[i]) / (n * n), 0.0), 1.0)
            d = math.hypot(self.x[i] + t * self.dx[i] - x, self.y[i] + t * self.dy[i] - y)
            if d < best[0]:
                best = (d, self.s[i] + t * n)
        return best[1], best[0]


def _pursue(path: _Path, window: tuple[float, float], params: FollowParams) -> tuple[Points, npt.NDArray[np.float64]]:
    """The model vehicle's track from the route's point at ``window[0]`` until it passes ``window[1]``; and its distance from the route at each point."""
    r, look, ds = params.radius_m, params.lookahead, params.step
    s0, s1 = window
    x, y = path.at(s0)
    h = path.heading(s0)
    s = s0
    track, dev = [(x, y)], [0.0]
    # The vehicle never takes longer than this over a window (a circle of the radius for each look-ahead, and more).
    for _ in range(int(4.0 * (s1 - s0 + 2.0 * math.pi * r) / ds) + 10):
        if s >= s1 - 1e-9:
            break
        tx, ty = path.at(min(s + look, path.length))
        lx, ly = tx - x, ty - y
        dist = math.hypot(lx, ly)
        alpha = (math.atan2(ly, lx) - h + math.pi) % (2.0 * math.pi) - math.pi
        if math.cos(alpha) < 0.0:
            # The point is behind: pure pursuit's law would go straight on at a turn back; turn as hard as it can.
            curvature = math.copysign(1.0 / r, alpha)
        else:
            curvature = 2.0 * math.sin(alpha) / dist if dist > 1e-9 else 0.0
        h += max(-1.0 / r, min(1.0 / r, curvature)) * ds
        x, y = x + ds * math.cos(h), y + ds * math.sin(h)
        # Projected on the route near where it was (the route passes the same water again a lane
        # later), and never less than half a step on: a point the vehicle cannot turn onto is passed
        # by, as an autopilot passes a waypoint it cannot reach, rather than circled for ever.
        proj, d = path.project(x, y, s - r, s + look + 2.0 * r)
        s = max(proj, s + PROGRESS * ds)
        track.append((x, y))
        dev.append(d)
    return np.asarray(track, dtype=np.float64), np.asarray(dev, dtype=np.float64)
