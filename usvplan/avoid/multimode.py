"""The multi-mode bypass decision (the paper's section 3.2.2, figure 9) and its three ways of sailing.

At a hit point the sensor measures L_r and L_l, how far the visible border of
the obstacle met reaches to starboard and to port of the track (along the
hull's Y axis), and compares them with D/2, half the track spacing:

* mode 1, L_r > L_l and L_r > D/2: the obstacle reaches far to starboard;
  go round it to port (turn left, obstacle on the right) and leave on
  meeting the M-line again;
* mode 2, L_l > L_r and L_l > D/2: the mirror image, round to starboard;
* mode 3, both below D/2: a small obstacle; go right round it back to the
  hit point, noting the border length before and after the M-line crossing
  on its far side, then sail the shorter way to that crossing and leave, so
  that the water behind the obstacle is searched too.

Choices where the paper is silent (``docs/design.md``):

* L is the lateral extent, ``|hull y|``, of the ray hits that land on the
  obstacle met (the 8-connected true obstacle the ray nearest the bow hits),
  not the arc length of the border;
* the view is the one the sensor had on the way in, half its range back
  along the M-line from the hit point (no farther back than where the
  straight run began), so every planner, on contact or not, decides on
  the same view;
* a side whose visible border reaches the sensor's range at a bearing 45
  degrees or more off the bow runs out of range sideways: its length is
  unknown and counts as infinite (longer than D/2). A border running out of
  range ahead, within 45 degrees of the bow, does not: the obstacle is long,
  not wide;
* ties (L_r == L_l, both at least D/2, infinite ones included) go to mode 1,
  the paper's first case;
* "meets the M-line again" is where the M-line comes out of the obstacle
  met, its first point beyond it in water the vehicle can reach: a crossing
  farther on would skip a stretch of the track (the classic Bug2 leaves at
  any crossing closer to the goal, and can);
* mode 3 first goes round to port, like mode 1; when the loop cannot be
  closed (the follower meets the grid's edge or its budget) mode 3 falls
  back to mode 1.

The three planners of the paper's comparison (tables 3 and 5) share the
decision and differ in how they sail it: ``traditional`` follows the border
on contact, astern and turning on the spot allowed; ``expanded`` follows it
beyond the safety distance; ``improved`` also sails only forward, within its
turn rate (:func:`forward_only`), and is smoothed by the pipeline.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from scipy import ndimage

from usvplan.avoid.base import (
    XY,
    Bypass,
    FollowGrid,
    Hand,
    Hit,
    follow,
    follow_turning_back,
    path_length,
)
from usvplan.gridline import reentry, segment_clear_cells
from usvplan.sensor import RangeSensor

_EIGHT = ndimage.generate_binary_structure(2, 2)

#: Bearing off the bow beyond which a border reaching the range limit runs out of range sideways.
SIDEWAYS_DEG = 45.0


@dataclass(frozen=True)
class BorderLengths:
    """What the sensor saw of the obstacle met.

    Attributes
    ----------
    l_r, l_l
        Lateral extent of its visible border to starboard and to port,
        metres (``inf`` when the border runs out of range sideways).
    hits
        Rays that landed on it.
    """

    l_r: float
    l_l: float
    hits: int


def measure_borders(sensor: RangeSensor, at: XY, bearing_deg: float) -> BorderLengths:
    """Scan from ``at`` heading ``bearing_deg`` and measure L_r and L_l of the obstacle ahead."""
    scan = sensor.scan(at[0], at[1], bearing_deg)
    hit = scan.hit
    if not hit.any():
        return BorderLengths(0.0, 0.0, 0)
    theta = np.angle(np.exp(1j * scan.theta1))  # (-pi, pi]
    ahead = hit & (np.abs(theta) <= math.radians(SIDEWAYS_DEG))
    pick = np.flatnonzero(ahead) if ahead.any() else np.flatnonzero(hit)
    first = int(pick[np.argmin(np.abs(theta[pick]) if ahead.any() else scan.ranges[pick])])
    spec = sensor.spec
    r_m = sensor.params.range_m
    pad = int(math.ceil(r_m / spec.resolution)) + 2
    r0c, c0c = spec.rowcol(at[0], at[1])
    r0, r1 = max(int(r0c) - pad, 0), min(int(r0c) + pad + 1, spec.rows)
    c0, c1 = max(int(c0c) - pad, 0), min(int(c0c) + pad + 1, spec.cols)
    labels, _ = ndimage.label(sensor.obstacle[r0:r1, c0:c1], structure=_EIGHT)
    target_r, target_c = int(scan.rows[first]) - r0, int(scan.cols[first]) - c0
    if not (0 <= target_r < labels.shape[0] and 0 <= target_c < labels.shape[1]) or labels[target_r, target_c] == 0:
        # The ray left the grid: the grid's edge is what it met.
        return BorderLengths(math.inf, math.inf, 1)
    target = labels[target_r, target_c]
    rows_ok = (scan.rows - r0 >= 0) & (scan.rows - r0 < labels.shape[0])
    cols_ok = (scan.cols - c0 >= 0) & (scan.cols - c0 < labels.shape[1])
    on = hit & rows_ok & cols_ok
    on_target = np.zeros_like(hit)
    idx = np.flatnonzero(on)
    on_target[idx] = labels[scan.rows[idx] - r0, scan.cols[idx] - c0] == target
    y = scan.hull_y
    port = on_target & (y > 0)
    stbd = on_target & (y < 0)
    l_l = float(y[port].max()) if port.any() else 0.0
    l_r = float((-y[stbd]).max()) if stbd.any() else 0.0
    # Does the obstacle's visible border run out of range sideways?
    far = on_target & (scan.ranges >= r_m - 1.5 * spec.resolution) & (np.abs(theta) >= math.radians(SIDEWAYS_DEG))
    if (far & (y > 0)).any():
        l_l = math.inf
    if (far & (y < 0)).any():
        l_r = math.inf
    return BorderLengths(l_r=l_r, l_l=l_l, hits=int(on_target.sum()))


def observation_point(hit: Hit, range_m: float) -> XY:
    """Where the decision's view is taken: half the sensor range back along the M-line from the hit.

    The sensor has been looking ahead all the way in; at the hit point
    itself a vehicle hugging a jagged border sees little of it. The view is
    taken no farther back than where this straight run began.
    """
    length = hit.mline.length
    if length <= 0:
        return hit.point
    t = max(hit.t - 0.5 * range_m / length, hit.t_from, 0.0)
    return hit.mline.point(t) if t < hit.t else hit.point


def decide_mode(lengths: BorderLengths, spacing_m: float) -> Literal["1", "2", "3"]:
    """The paper's mode from L_r, L_l and the track spacing D (ties go to mode 1)."""
    half = spacing_m / 2.0
    if lengths.l_r < half and lengths.l_l < half:
        return "3"
    if lengths.l_r >= lengths.l_l:
        return "1"
    return "2"


@dataclass(frozen=True)
class AvoidContext:
    """What the avoiders need besides the hit and the grid.

    Attributes
    ----------
    sensor
        The range sensor on the true world.
    spacing_m
        Track spacing D, metres.
    safety_m
        Safety distance, metres.
    turn_radius_m
        The vehicle's smallest turning radius, metres.
    patience
        A bypass to one side that has sailed more than ``patience`` times the
        obstacle's depth along the M-line, plus two spacings, without
        rejoining it turns back and goes round the other side (the price the
        global plan used to keep the obstacle in the lane).
    """

    sensor: RangeSensor
    spacing_m: float
    safety_m: float = 0.0
    turn_radius_m: float = 0.0
    patience: float = 3.0


@dataclass
class MultiMode:
    """The paper's multi-mode Bug, one class for its three ways of sailing.

    Attributes
    ----------
    name
        ``traditional``, ``expanded`` or ``improved``.
    clearance
        ``"contact"`` for ``traditional``, ``"safe"`` otherwise.
    ctx
        Sensor, spacing and vehicle.
    forward
        Sail only forward within the turn rate (``improved``).
    """

    name: str
    clearance: Literal["contact", "safe"]
    ctx: AvoidContext
    forward: bool = False
    turn_rate_violations: int = field(default=0)

    def bypass(self, hit: Hit, grid: FollowGrid, budget: int) -> Bypass:
        """Decide the mode at the hit and go round accordingly.

        ``budget`` is the follower steps for one loop round the obstacle;
        turning back and trying the other side, or mode 3's loop and a half,
        may use three of them.
        """
        budget = 3 * budget
        bearing = hit.mline.bearing_deg
        lengths = measure_borders(self.ctx.sensor, observation_point(hit, self.ctx.sensor.params.range_m), bearing)
        mode = decide_mode(lengths, self.ctx.spacing_m)
        notes: list[str] = []
        cells: list[int]
        leave: XY | None
        hand: Hand
        if mode == "3":
            looped = _mode3(grid, hit, budget, turn_back=not self.forward)
            if looped is None:
                notes.append("mode 3 could not close its loop round the obstacle: went round as mode 1")
                mode = "1"
            else:
                cells, leave, hand = looped
        if mode != "3":
            hand = "right" if mode == "1" else "left"
            limit = self.ctx.patience * obstacle_depth(grid, hit) + 2.0 * self.ctx.spacing_m
            patience = int(2.0 * limit / grid.spec.resolution) + 16
            cells, tr, hand = follow_turning_back(grid, hit, hand, budget, patience=patience, first_exit=True)
            if tr.outcome == "unreachable":
                # The M-line's exit beyond the obstacle is not on this border
                # (the obstacle only dips into the track's band there): leave
                # at any crossing closer to the goal, as Bug2 does.
                cells, tr, hand = follow_turning_back(grid, hit, hand, budget, patience=patience)
                notes.append("the M-line's exit was not on the border followed: left at the next crossing")
            leave = tr.leave_point
            if len(cells) > len(tr.cells):
                notes.append("turned back (grid edge or long border) and went round the other side")
            outcome = tr.outcome
        else:
            outcome = "left"
        path: list[XY] = [hit.point] + [grid.centre(i) for i in cells]
        if leave is not None:
            path.append(leave)
        resume: XY | None = None
        violations = 0
        if self.forward and leave is not None:
            # Rejoin the track heading along it: aim a window past the leave
            # point on the M-line, so the last leg turns onto the track.
            ml = hit.mline
            w_ = self.window_m(grid)
            s_ = grid.spec

            def clear(a: XY, b: XY) -> bool:
                return segment_clear_cells(grid.cells, s_.rows, s_.cols, s_.west, s_.north, s_.resolution, a, b)

            t_ahead = ml.t(leave) + w_ / max(ml.length, 1e-9)
            tail: list[XY] = []
            if t_ahead < 1.0:
                tail = [ml.point(t_ahead)]
            else:
                # The window reaches the goal: on to it, and turn onto the
                # next leg for what is left of the window.
                tail = [ml.b]
                if hit.next_bearing_deg is not None:
                    nb = math.radians(hit.next_bearing_deg)
                    rest = max((t_ahead - 1.0) * ml.length, 0.5 * w_)
                    tail.append((ml.b[0] + rest * math.sin(nb), ml.b[1] + rest * math.cos(nb)))
            prev = leave
            for q in tail:
                if math.dist(prev, q) > 1e-6 and clear(prev, q):
                    path = path + [q]
                    resume = q
                    prev = q
                else:
                    break
            arriving = hit.heading_deg if hit.heading_deg is not None else bearing
            path, violations = forward_only(path, grid, arriving, self.window_m(grid), self.ctx.turn_radius_m)
            self.turn_rate_violations += violations
            if violations:
                notes.append(f"{violations} turn(s) beyond the turn rate where no forward way within it was clear")
        return Bypass(
            path=path,
            leave=leave,
            outcome=outcome,
            mode=mode,
            side="port" if hand == "right" else "starboard",
            l_r_m=lengths.l_r,
            l_l_m=lengths.l_l,
            steps=len(cells),
            notes=tuple(notes),
            resume=resume,
            violations=violations,
            turn_points=self.forward and leave is not None,
        )

    def window_m(self, grid: FollowGrid) -> float:
        """How far ahead, straight, the improved vehicle looks for a forward way: its sensor sees it."""
        res = grid.spec.resolution
        return max(2.0 * self.ctx.safety_m, 2.0 * self.ctx.turn_radius_m, 3.0 * res)


def obstacle_depth(grid: FollowGrid, hit: Hit) -> float:
    """How far the M-line runs through blocked cells from the hit point, metres.

    The distance from the hit point to the first free cell beyond the
    obstacle on the M-line, or to the goal when the M-line never comes out.
    """
    left, t = reentry(grid.spec, grid.mask, hit.point, hit.mline.b)
    seg_len = math.dist(hit.point, hit.mline.b)
    if not left:
        return 0.0
    return seg_len if t is None else t * seg_len


def _mode3(grid: FollowGrid, hit: Hit, budget: int, turn_back: bool = True) -> tuple[list[int], XY, Hand] | None:
    """Round the obstacle to port back to the hit, then the shorter way to the far-side crossing.

    With ``turn_back`` False (a vehicle that may not go astern) the second
    pass always goes on the same way round.
    """
    tr = follow(grid, hit, "right", budget, stop_at_leave=False, first_exit=True)
    if not tr.closed or not tr.crossings or tr.cells[-1] != tr.cells[0]:
        return None
    k, _, x = max(tr.crossings, key=lambda c: (c[1], -c[0]))
    pts = [grid.centre(i) for i in tr.cells]
    before = path_length(pts[: k + 1]) + math.dist(pts[k], x)
    total = path_length(pts)
    after = total - before
    if before <= after or not turn_back:
        again = tr.cells[: k + 1]
        hand: Hand = "right"
    else:
        again = tr.cells[k:][::-1]
        hand = "left"
    return tr.cells + again[1:], x, hand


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
    s = grid.spec
    cells, rows, cols, west, north, res = grid.cells, s.rows, s.cols, s.west, s.north, s.resolution

    def clear(a: XY, b: XY) -> bool:
        return segment_clear_cells(cells, rows, cols, west, north, res, a, b)

    pts = path
    n = len(pts) - 1
    cum = [0.0]
    for a, b in zip(pts[:-1], pts[1:]):
        cum.append(cum[-1] + math.dist(a, b))
    heading = math.radians(bearing_deg)
    out = [pts[0]]
    pos = pts[0]
    i = 0
    along = 4.0 * window_m
    radius = max(turn_radius_m, res)
    # The path's last leg is the track the vehicle goes on with: arrive at
    # its end on a course that can turn onto it.
    fx, fy = pts[n][0] - pts[n - 1][0], pts[n][1] - pts[n - 1][1]
    final_course = math.atan2(fx, fy) if math.hypot(fx, fy) > 1e-9 else None

    def search(at: XY, head: float, i0: int) -> tuple[int, int]:
        """Farthest path points ahead of ``i0`` reachable from ``at``: within the rate, and forward at all.

        Scans from the far end of the look-ahead back towards ``i0`` and
        stops at the first point within the rate: the farthest forward one
        is met on the way.
        """
        px, py = at
        j_max = i0 + 1
        while j_max + 1 <= n and cum[j_max + 1] - cum[i0] <= along + res:
            j_max += 1
        best_rate = best_fwd = -1
        for j in range(j_max, i0, -1):
            qx, qy = pts[j]
            d = math.hypot(qx - px, qy - py)
            if d <= 1e-9:
                return j, j
            if d > window_m:
                continue
            course = math.atan2(qx - px, qy - py)
            turn = abs((course - head + math.pi) % (2 * math.pi) - math.pi)
            if j == n and final_course is not None:
                onto = abs((final_course - course + math.pi) % (2 * math.pi) - math.pi)
                turn = max(turn, onto)
            if turn > math.pi / 2 + 1e-9:
                continue
            limit = d / turn_radius_m if turn_radius_m > 0 else math.pi
            if best_fwd < 0 or turn <= limit + 1e-9:
                if not clear((px, py), (qx, qy)):
                    continue
                if best_fwd < 0:
                    best_fwd = j
                if turn <= limit + 1e-9:
                    best_rate = j
                    break
        return best_rate, best_fwd

    while i < n:
        best_rate, best_fwd = search(pos, heading, i)
        if best_rate > 0:
            nxt = best_rate
        elif best_fwd > 0:
            nxt = best_fwd
        else:
            # Turn round where the way goes back, if the water allows and the
            # way on is then open.
            turn_pts = _u_turn(pos, heading, radius, clear)
            if turn_pts is not None:
                back = (heading + math.pi) % (2 * math.pi)
                r2, f2 = search(turn_pts[-1], back, i)
                if f2 > 0:
                    out.extend(turn_pts)
                    pos = turn_pts[-1]
                    heading = back
                    continue
            nxt = i + 1
        px, py = pos
        qx, qy = pts[nxt]
        if math.hypot(qx - px, qy - py) > 1e-9:
            heading = math.atan2(qx - px, qy - py)
            out.append(pts[nxt])
        pos = pts[nxt]
        i = nxt
    return out, _rate_violations(out, math.radians(bearing_deg), turn_radius_m)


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
