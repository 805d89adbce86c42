"""The improved Bug's forward-only sailing (the paper's figure 8b): no astern, within the turn rate."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from usvplan.geometry import XY
from usvplan.grid.follow import FollowGrid


def forward_only(
    path: list[XY], grid: FollowGrid, bearing_deg: float, window_m: float, turn_radius_m: float
) -> tuple[list[XY], int]:
    """The improved Bug's forward-only sailing of a wall-following path (figure 8b).

    From where it is, the vehicle steers for the farthest point of the path
    ahead (within ``window_m`` in a straight line and four windows along the
    path) that it can reach straight over free cells, in its forward half
    plane and within its turn rate (a turn of at most ``d / turn_radius``
    radians over a leg of length ``d``). It never reverses or turns on the
    spot. Where nothing ahead fits the turn rate it takes the farthest clear
    forward way and counts a violation. Where the path turns back on itself
    (a dead end, or the way back after a turn-round) it makes a U-turn of
    its turning radius into free water, to whichever side is clear; only
    when neither is does it take the next point of the path, counting a
    violation.

    Every leg is on the grid's free cells. Without U-turns the result joins
    the same hit and leave points through points of the same path, so it is
    never longer than the path (triangle inequality).

    Returns
    -------
    path, violations
        The forward path and the number of its corners that turn more than
        the turn rate allows over the leg after them (or over 90 degrees).
    """
    if len(path) < 3:
        return path, 0
    ahead = _Ahead.of(path, grid, window_m, turn_radius_m)
    radius = max(turn_radius_m, grid.spec.resolution)
    heading = math.radians(bearing_deg)
    out = [path[0]]
    pos = path[0]
    i = 0
    while i < ahead.n:
        best_rate, best_fwd = ahead.search(pos, heading, i)
        if best_rate > 0:
            nxt = best_rate
        elif best_fwd > 0:
            nxt = best_fwd
        else:
            # Turn round where the way goes back, if the water allows and the
            # way on is then open.
            turn_pts = _u_turn(pos, heading, radius, grid.clear)
            if turn_pts is not None:
                back = (heading + math.pi) % (2 * math.pi)
                if ahead.search(turn_pts[-1], back, i)[1] > 0:
                    out.extend(turn_pts)
                    pos = turn_pts[-1]
                    heading = back
                    continue
            nxt = i + 1
        q = path[nxt]
        if math.hypot(q[0] - pos[0], q[1] - pos[1]) > 1e-9:
            heading = math.atan2(q[0] - pos[0], q[1] - pos[1])
            out.append(q)
        pos = q
        i = nxt
    return out, _rate_violations(out, math.radians(bearing_deg), turn_radius_m)


@dataclass(frozen=True)
class _Ahead:
    """The path ahead of the forward-only vehicle, and how far it looks along it.

    Attributes
    ----------
    pts, cum
        The wall-following path and the distance along it to each point, metres.
    n
        Index of the path's last point.
    window_m, along_m
        Farthest straight-line and along-path look-ahead, metres.
    turn_radius_m
        The vehicle's turning radius, metres.
    final_course
        Course of the path's last leg, radians (the track the vehicle goes on with), or ``None``.
    clear
        Whether a straight leg is on free cells.
    """

    pts: list[XY]
    cum: list[float]
    n: int
    window_m: float
    along_m: float
    res: float
    turn_radius_m: float
    final_course: float | None
    clear: Callable[[XY, XY], bool]

    @classmethod
    def of(cls, path: list[XY], grid: FollowGrid, window_m: float, turn_radius_m: float) -> _Ahead:
        cum = [0.0]
        for a, b in zip(path[:-1], path[1:]):
            cum.append(cum[-1] + math.dist(a, b))
        n = len(path) - 1
        # The path's last leg is the track the vehicle goes on with: arrive
        # at its end on a course that can turn onto it.
        fx, fy = path[n][0] - path[n - 1][0], path[n][1] - path[n - 1][1]
        final = math.atan2(fx, fy) if math.hypot(fx, fy) > 1e-9 else None
        return cls(path, cum, n, window_m, 4.0 * window_m, grid.spec.resolution, turn_radius_m, final, grid.clear)

    def search(self, at: XY, head: float, i0: int) -> tuple[int, int]:
        """Farthest path points ahead of ``i0`` reachable from ``at``: within the rate, and forward at all.

        Scans from the far end of the look-ahead back towards ``i0`` and
        stops at the first point within the rate: the farthest forward one
        is met on the way. ``-1`` where there is none.
        """
        px, py = at
        j_max = i0 + 1
        while j_max + 1 <= self.n and self.cum[j_max + 1] - self.cum[i0] <= self.along_m + self.res:
            j_max += 1
        best_fwd = -1
        for j in range(j_max, i0, -1):
            qx, qy = self.pts[j]
            d = math.hypot(qx - px, qy - py)
            if d <= 1e-9:
                return j, j
            if d > self.window_m:
                continue
            course = math.atan2(qx - px, qy - py)
            turn = abs((course - head + math.pi) % (2 * math.pi) - math.pi)
            if j == self.n and self.final_course is not None:
                onto = abs((self.final_course - course + math.pi) % (2 * math.pi) - math.pi)
                turn = max(turn, onto)
            if turn > math.pi / 2 + 1e-9:
                continue
            limit = d / self.turn_radius_m if self.turn_radius_m > 0 else math.pi
            if best_fwd < 0 or turn <= limit + 1e-9:
                if not self.clear((px, py), (qx, qy)):
                    continue
                if best_fwd < 0:
                    best_fwd = j
                if turn <= limit + 1e-9:
                    return j, best_fwd
        return -1, best_fwd


def _rate_violations(path: list[XY], heading: float, turn_radius_m: float) -> int:
    """Corners turning more than the turn rate allows over the leg after them (and never over 90 degrees)."""
    count = 0
    prev = heading
    for a, b in zip(path[:-1], path[1:]):
        d = math.dist(a, b)
        if d <= 1e-9:
            continue
        course = math.atan2(b[0] - a[0], b[1] - a[1])
        turn = abs((course - prev + math.pi) % (2 * math.pi) - math.pi)
        allowed = min(d / turn_radius_m if turn_radius_m > 0 else math.pi, math.pi / 2)
        if turn > allowed + 1e-6:
            count += 1
        prev = course
    return count


def _u_turn(pos: XY, heading: float, radius: float, clear: Callable[[XY, XY], bool]) -> list[XY] | None:
    """A half circle of ``radius`` reversing the heading, to port or starboard, if clear."""
    fx, fy = math.sin(heading), math.cos(heading)
    for side in (1.0, -1.0):  # +1 port (left), -1 starboard
        # Left normal of a bearing (fx, fy) in an east/north frame is (-fy, fx).
        nx, ny = -fy * side, fx * side
        cx, cy = pos[0] + radius * nx, pos[1] + radius * ny
        pts: list[XY] = []
        for k in range(1, 13):
            a = math.pi * k / 12.0
            # From the vehicle (at -n from the centre) round through the forward side.
            ox = -nx * math.cos(a) + fx * math.sin(a)
            oy = -ny * math.cos(a) + fy * math.sin(a)
            pts.append((cx + radius * ox, cy + radius * oy))
        chain = [pos] + pts
        if all(clear(chain[k], chain[k + 1]) for k in range(len(chain) - 1)):
            return pts
    return None
