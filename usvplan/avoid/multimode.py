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
from dataclasses import dataclass
from typing import Literal

from usvplan.avoid.base import AvoidContext, Bypass
from usvplan.avoid.decision import decide_mode, measure_borders, observation_point
from usvplan.avoid.forward import forward_only
from usvplan.geometry import XY, path_length
from usvplan.grid.follow import (
    FollowGrid,
    Hand,
    Hit,
    Outcome,
    follow,
    follow_turning_back,
)
from usvplan.grid.line import reentry


@dataclass(frozen=True)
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

    def bypass(self, hit: Hit, grid: FollowGrid, budget: int) -> Bypass:
        """Decide the mode at the hit and go round accordingly.

        ``budget`` is the follower steps for one loop round the obstacle;
        turning back and trying the other side, or mode 3's loop and a half,
        may use three of them.
        """
        budget = 3 * budget
        lengths = measure_borders(self.ctx.sensor, observation_point(hit, self.ctx.sensor.params.range_m), hit.mline.bearing_deg)
        mode = decide_mode(lengths, self.ctx.spacing_m)
        notes: list[str] = []
        way: _Way | None = None
        if mode == "3":
            way = _mode3(grid, hit, budget, turn_back=not self.forward)
            if way is None:
                notes.append("mode 3 could not close its loop round the obstacle: went round as mode 1")
                mode = "1"
        if way is None:
            way = self._round_one_side(grid, hit, budget, "right" if mode == "1" else "left", notes)
        path: list[XY] = [hit.point] + [grid.centre(i) for i in way.cells]
        if way.leave is not None:
            path.append(way.leave)
        resume: XY | None = None
        violations = 0
        if self.forward:
            # A way round that finds no leave point is sailed too: it keeps to the turn rate like any other.
            if way.leave is not None:
                path, resume = self._onto_track(path, grid, hit, way.leave)
            arriving = hit.heading_deg if hit.heading_deg is not None else hit.mline.bearing_deg
            path, violations = forward_only(path, grid, arriving, self.window_m(grid), self.ctx.turn_radius_m)
            if violations:
                notes.append(f"{violations} turn(s) beyond the turn rate where no forward way within it was clear")
        return Bypass(
            path=path,
            leave=way.leave,
            outcome=way.outcome,
            mode=mode,
            side="port" if way.hand == "right" else "starboard",
            l_r_m=lengths.l_r,
            l_l_m=lengths.l_l,
            steps=len(way.cells),
            notes=tuple(notes),
            resume=resume,
            violations=violations,
            turn_points=self.forward and way.leave is not None,
        )

    def _round_one_side(self, grid: FollowGrid, hit: Hit, budget: int, hand: Hand, notes: list[str]) -> _Way:
        """Modes 1 and 2: follow the border with ``hand`` on it, turning back from a long border or the grid's edge."""
        limit = self.ctx.patience * obstacle_depth(grid, hit) + 2.0 * self.ctx.spacing_m
        patience = int(2.0 * limit / grid.spec.resolution) + 16
        cells, tr, hand = follow_turning_back(grid, hit, hand, budget, patience=patience, first_exit=True)
        if tr.outcome == "unreachable":
            # The M-line's exit beyond the obstacle is not on this border
            # (the obstacle only dips into the track's band there): leave
            # at any crossing closer to the goal, as Bug2 does.
            cells, tr, hand = follow_turning_back(grid, hit, hand, budget, patience=patience)
            notes.append("the M-line's exit was not on the border followed: left at the next crossing")
        if len(cells) > len(tr.cells):
            notes.append("turned back (grid edge or long border) and went round the other side")
        return _Way(cells=cells, leave=tr.leave_point, hand=hand, outcome=tr.outcome)

    def _onto_track(self, path: list[XY], grid: FollowGrid, hit: Hit, leave: XY) -> tuple[list[XY], XY | None]:
        """The path on past the leave point, so that its last leg turns onto the track; and where it resumes.

        Aims a window past the leave point on the M-line; when the window
        reaches the goal, on to it and onto the next leg for what is left.
        """
        ml = hit.mline
        w_ = self.window_m(grid)
        t_ahead = ml.t(leave) + w_ / max(ml.length, 1e-9)
        tail: list[XY] = [ml.point(t_ahead)] if t_ahead < 1.0 else [ml.b]
        if t_ahead >= 1.0 and hit.next_bearing_deg is not None:
            nb = math.radians(hit.next_bearing_deg)
            rest = max((t_ahead - 1.0) * ml.length, 0.5 * w_)
            tail.append((ml.b[0] + rest * math.sin(nb), ml.b[1] + rest * math.cos(nb)))
        resume: XY | None = None
        prev = leave
        for q in tail:
            if not (math.dist(prev, q) > 1e-6 and grid.clear(prev, q)):
                break
            path = path + [q]
            resume = prev = q
        return path, resume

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


@dataclass(frozen=True)
class _Way:
    """The way round decided: cells followed, where it leaves the border, the hand on it, how it ended."""

    cells: list[int]
    leave: XY | None
    hand: Hand
    outcome: Outcome


def _mode3(grid: FollowGrid, hit: Hit, budget: int, turn_back: bool = True) -> _Way | None:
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
    return _Way(cells=tr.cells + again[1:], leave=x, hand=hand, outcome="left")
