"""The simulation: the vehicle sails the legs of a pattern and hands obstacles to the avoider.

The vehicle sails each leg's M-line straight. A straight move is checked at
once against the planner's free cells over the whole remaining line (the
supercover of the segment, a few vectorised array lookups), so open water
costs the same whether it is 100 m or 50 km long: the cost grows with the
obstacle border met, not with track length. Where the line is blocked the
vehicle stops at the hit point, in the last free cell, and the avoider
takes it round to the leave point, from where it sails on.

The simulation knows the true world (charted and unknown obstacles); the
avoider sees only what its sensor and its follow grid give it. Water the
vehicle cannot reach (cut off by land, or by an unknown obstacle) is found
by labelling the follow grid once; lanes and lane parts in it are skipped
and reported, never looped on.

Frames: metres in the local CRS; bearings clockwise from grid north.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from usvplan.avoid.base import Avoider, Bypass
from usvplan.errors import PlanningError, SimulationFault
from usvplan.geometry import XY, Mask, bearing_deg, path_length
from usvplan.grid.components import ObstacleLabels, component_in
from usvplan.grid.follow import FollowGrid, Hit, MLine, first_block, into_cell
from usvplan.grid.line import reentry, segment_cells
from usvplan.sensor import RangeSensor
from usvplan.sweep.base import Leg, LegKind, SweepPlan


@dataclass(frozen=True, eq=False)
class SimWorld:
    """What the simulation sails on.

    Attributes
    ----------
    grid
        The planner's free cells (contact or safe), frame blocked.
    sensor
        The range sensor on the true world.
    reachable
        Follow-grid cells 4-connected to the vehicle's water.
    """

    grid: FollowGrid
    sensor: RangeSensor
    reachable: Mask
    _obstacles: list[ObstacleLabels] = field(default_factory=list, repr=False)

    def budget_for(self, blocked_cell: int) -> int:
        """Follower steps allowed round the obstacle containing ``blocked_cell``.

        Proportional to the obstacle's perimeter (its cell edges facing free
        water): one loop round it needs at most one move per edge and one
        turn per edge; mode 3 sails a loop and up to half of one more.
        """
        if not self._obstacles:
            # Labelled on the first hit only: a plan that meets nothing never pays for it.
            self._obstacles.append(ObstacleLabels(self.grid.mask))
        r, c = divmod(blocked_cell, self.grid.cols)
        return 4 * self._obstacles[0].perimeter_at(r, c) + 64


def make_sim_world(grid: FollowGrid, sensor: RangeSensor, area_mask: Mask) -> SimWorld:
    """The simulation's world: the follow grid's component with most cells in the area is what the vehicle reaches."""
    reachable = component_in(grid.mask, area_mask)
    if not reachable.any():
        if not grid.mask.any():
            raise PlanningError("no water the vehicle can sail, at this safety distance, on the grid")
        raise PlanningError("no water the vehicle can sail inside the search area at this safety distance")
    return SimWorld(grid=grid, sensor=sensor, reachable=reachable)


@dataclass(frozen=True)
class BypassEvent:
    """One obstacle met and gone round."""

    leg: int
    lane: int | None
    hit: XY
    bypass: Bypass
    bypass_bearing_deg: float = 0.0


@dataclass(frozen=True)
class LegRecord:
    """How one leg went.

    Attributes
    ----------
    index
        Leg index in the pattern.
    kind
        What the leg is for (:data:`usvplan.sweep.base.LegKind`).
    lane
        Lane number, for lanes.
    status
        ``"sailed"``, ``"partial"`` (part of it could not be reached),
        ``"skipped"`` (none of it could), ``"stopped"`` (the avoider gave up).
    reason
        Why not all of it was sailed.
    """

    index: int
    kind: LegKind
    lane: int | None
    status: Literal["sailed", "partial", "skipped", "stopped"]
    reason: str | None = None


@dataclass(frozen=True)
class SimResult:
    """The simulated search.

    Attributes
    ----------
    path
        Every position the vehicle steered for, in order, metres: straight
        between consecutive points.
    bypass_spans
        ``(first, last)`` indices in ``path`` of each bypass.
    bypasses
        The obstacles met.
    legs
        One record per leg.
    start
        Where the vehicle started.
    """

    path: list[XY]
    bypass_spans: list[tuple[int, int]]
    bypasses: list[BypassEvent]
    legs: list[LegRecord]
    start: XY

    @property
    def length_m(self) -> float:
        """Length of the path, metres."""
        return path_length(self.path)

    @property
    def bypass_length_m(self) -> float:
        """Length sailed going round obstacles, metres."""
        return float(sum(e.bypass.length_m for e in self.bypasses))

    def since(self, points: int, bypasses: int) -> SimResult:
        """What was sailed after the first ``points`` path points and ``bypasses`` bypasses.

        The result starts at the last of those points, and its bypass spans
        index its own path.
        """
        shift = points - 1
        return SimResult(
            path=self.path[shift:],
            bypass_spans=[(a - shift, b - shift) for a, b in self.bypass_spans[bypasses:]],
            bypasses=self.bypasses[bypasses:],
            legs=[],
            start=self.path[shift],
        )


def _exit_t(sw: SimWorld, mline: MLine, hit: Hit) -> float:
    """Parameter of the first reachable point of the M-line beyond the obstacle at ``hit``."""
    _, t = reentry(sw.grid.spec, sw.reachable, hit.point, mline.b)
    if t is None:
        return 1.0
    return mline.t(MLine(hit.point, mline.b).point(t))


def _reachable_span(sw: SimWorld, a: XY, b: XY) -> tuple[XY, XY] | None:
    """The first and last points of ``a -> b`` in reachable follow-grid cells."""
    spec = sw.grid.spec
    sc = segment_cells(spec, a, b)
    inside = spec.contains_rc(sc.rows, sc.cols)
    rr = np.clip(sc.rows, 0, spec.rows - 1)
    cc = np.clip(sc.cols, 0, spec.cols - 1)
    ok = inside & sw.reachable[rr, cc]
    if not ok.any():
        return None
    i0 = int(np.argmax(ok))
    i1 = int(ok.size - 1 - np.argmax(ok[::-1]))
    seg = MLine(a, b)
    p0 = a if i0 == 0 else seg.point(float((sc.t0[i0] + sc.t1[i0]) / 2.0))
    p1 = b if i1 == ok.size - 1 else seg.point(float((sc.t0[i1] + sc.t1[i1]) / 2.0))
    g = sw.grid
    if i0 > 0:
        p0 = into_cell(g, p0, g.index(int(sc.rows[i0]), int(sc.cols[i0])))
    if i1 < ok.size - 1:
        p1 = into_cell(g, p1, g.index(int(sc.rows[i1]), int(sc.cols[i1])))
    return p0, p1


def _in_reachable(sw: SimWorld, p: XY) -> bool:
    s = sw.grid.spec
    r, c = s.rowcol(p[0], p[1])
    return bool(s.contains_rc(r, c)) and bool(sw.reachable[int(r), int(c)])


def simulate(
    plan: SweepPlan, sw: SimWorld, avoider: Avoider, progress: Callable[[int, int], None] | None = None
) -> SimResult:
    """Sail the pattern's legs with ``avoider`` going round what lies across them.

    Lanes are sailed on their own line between their first and last points
    in water the vehicle can reach; transits run from wherever the vehicle
    is to the next lane's start. ``progress(done, total)`` is called after
    each leg.
    """
    legs = list(plan.legs)
    records: list[LegRecord] = []
    # The reachable span of every lane, on the lane's own line.
    spans: dict[int, tuple[XY, XY] | None] = {}
    for k, leg in enumerate(legs):
        if leg.kind == "lane":
            spans[k] = _reachable_span(sw, leg.start, leg.end)
    first_lane = next((k for k in spans if spans[k] is not None), None)
    if first_lane is None:
        raise PlanningError("no lane of the pattern lies in water the vehicle can reach")
    start: XY
    if legs[0].kind != "lane" and _in_reachable(sw, legs[0].start):
        start = legs[0].start
    else:
        span = spans[first_lane]
        assert span is not None
        start = span[0]
    pos = start
    path: list[XY] = [pos]
    bypass_spans: list[tuple[int, int]] = []
    events: list[BypassEvent] = []
    for k, leg in enumerate(legs):
        if progress is not None:
            progress(k, len(legs))
        if leg.kind == "lane":
            span = spans[k]
            if span is None:
                records.append(LegRecord(k, "lane", leg.lane, "skipped", "no part of the lane is in water the vehicle can reach"))
                continue
            a, b = span
            lane_line = MLine(a, b)
            on_lane = abs(lane_line.side(pos)) < 1e-6 * sw.grid.spec.resolution + 1e-9 and 0.0 <= lane_line.t(pos) <= 1.0
            if math.dist(pos, a) > 1e-6 and not on_lane:
                # The previous transit could not end on the lane: get there first.
                status, pos = _sail(sw, avoider, MLine(pos, a), pos, k, None, path, bypass_spans, events, bearing_deg(a, b))
                if status is not None:
                    records.append(LegRecord(k, "lane", leg.lane, "stopped", status))
                    continue
            nxt = _transit_target(legs, spans, k + 1) if k + 1 < len(legs) else None
            status, pos = _sail(
                sw, avoider, lane_line, pos, k, leg.lane, path, bypass_spans, events, None if nxt is None else bearing_deg(b, nxt)
            )
            partial = math.dist(a, leg.start) > 1e-6 or math.dist(b, leg.end) > 1e-6
            if status is not None:
                records.append(LegRecord(k, "lane", leg.lane, "stopped", status))
            elif partial:
                records.append(LegRecord(k, "lane", leg.lane, "partial", "part of the lane is in water the vehicle cannot reach"))
            else:
                records.append(LegRecord(k, "lane", leg.lane, "sailed"))
        else:
            target = _leg_target(sw, legs, spans, k)
            if target is None:
                records.append(LegRecord(k, leg.kind, None, "skipped", "no reachable lane follows"))
                continue
            nxt_lane = next((j for j in range(k + 1, len(legs)) if legs[j].kind == "lane" and spans.get(j) is not None), None)
            lane_bearing = None
            if nxt_lane is not None:
                span2 = spans[nxt_lane]
                assert span2 is not None
                lane_bearing = bearing_deg(span2[0], span2[1])
            status, pos = _sail(sw, avoider, MLine(pos, target), pos, k, leg.lane, path, bypass_spans, events, lane_bearing)
            records.append(LegRecord(k, leg.kind, leg.lane, "sailed" if status is None else "stopped", status))
    return SimResult(path=path, bypass_spans=bypass_spans, bypasses=events, legs=records, start=start)


def _leg_target(sw: SimWorld, legs: list[Leg], spans: dict[int, tuple[XY, XY] | None], k: int) -> XY | None:
    """Where a leg that is not a lane should end; ``None`` when nothing reachable follows.

    A leg leading to a lane's start ends where the vehicle can take that
    lane up (or the next lane it can). Any other (a transit's waypoint, a
    turn, a detour) ends at its own end, or, when that cannot be reached
    (an unknown obstacle lies on it), where the next reachable lane begins.
    """
    leg = legs[k]
    nxt = legs[k + 1] if k + 1 < len(legs) else None
    if nxt is not None and nxt.kind == "lane" and math.dist(leg.end, nxt.start) < 1e-6:
        return _transit_target(legs, spans, k)
    if _in_reachable(sw, leg.end):
        return leg.end
    return _transit_target(legs, spans, k)


def _transit_target(legs: list[Leg], spans: dict[int, tuple[XY, XY] | None], k: int) -> XY | None:
    """Where a transit should end: the start of the next lane's reachable span."""
    for j in range(k + 1, len(legs)):
        if legs[j].kind == "lane":
            span = spans[j]
            if span is not None:
                return span[0]
    return None


def _sail(
    sw: SimWorld,
    avoider: Avoider,
    mline: MLine,
    pos: XY,
    leg: int,
    lane: int | None,
    path: list[XY],
    bypass_spans: list[tuple[int, int]],
    events: list[BypassEvent],
    next_bearing_deg: float | None = None,
) -> tuple[str | None, XY]:
    """Sail one M-line from ``pos``; return (why it stopped, or None; where it is).

    ``next_bearing_deg`` is the heading of the leg after this one, for an
    avoider that rejoins the track at the goal.
    """
    if mline.length < 1e-9:
        return None, pos
    cur = pos
    for _ in range(int(mline.length / (0.5 * sw.grid.spec.resolution)) + 8):
        try:
            if not sw.grid.free_at(*cur):
                raise SimulationFault("the vehicle found itself in a blocked cell")
            hit = first_block(sw.grid, mline, cur, leg)
        except SimulationFault as fault:
            # Recorded as the leg's outcome, so one fault does not lose the whole plan.
            return f"{fault} (a simulation fault: please report it)", cur
        if hit is None:
            path.append(mline.b)
            return None, mline.b
        # The last point before the hit that is not the hit itself (nudges are micrometres).
        prev = next((q for q in reversed(path) if math.dist(q, hit.point) > 1e-3), None)
        heading = bearing_deg(prev, hit.point) if prev is not None else mline.bearing_deg
        hit = dataclasses.replace(hit, t_exit=_exit_t(sw, mline, hit), next_bearing_deg=next_bearing_deg, heading_deg=heading)
        path.append(hit.point)
        first = len(path) - 1
        bp = avoider.bypass(hit, sw.grid, sw.budget_for(hit.blocked))
        path.extend(bp.path[1:])
        bypass_spans.append((first, len(path) - 1))
        events.append(BypassEvent(leg=leg, lane=lane, hit=hit.point, bypass=bp, bypass_bearing_deg=mline.bearing_deg))
        if bp.outcome != "left" or bp.resume_at is None:
            return {
                "unreachable": "went right round the obstacle without finding the way on: the goal is cut off",
                "budget": "stopped by the step budget going round an obstacle",
                "trapped": "trapped: no free cell around the vehicle",
            }.get(bp.outcome, bp.outcome), path[-1]
        resume = bp.resume_at
        assert resume is not None
        if math.dist(resume, mline.b) > 1e-9 and abs(mline.side(resume)) > 1e-6 * sw.grid.spec.resolution + 1e-9:
            # Resumed off this M-line (on the next leg): this one is done.
            return None, resume
        cur = resume
    return "no progress along the M-line", cur


def sail_on(sim: SimResult, sw: SimWorld, avoider: Avoider, targets: list[XY]) -> SimResult:
    """Sail on from the end of ``sim`` to each of ``targets`` in turn (gap-filling legs).

    Each leg is a transit M-line from wherever the vehicle is; obstacles are
    gone round by ``avoider`` as on the pattern. Targets the vehicle cannot
    reach are skipped.
    """
    path = list(sim.path)
    spans = list(sim.bypass_spans)
    events = list(sim.bypasses)
    records = list(sim.legs)
    pos = path[-1]
    base = len(records)
    for k, target in enumerate(targets):
        if not _in_reachable(sw, target):
            records.append(LegRecord(base + k, "transit", None, "skipped", "gap-filling point out of reach"))
            continue
        status, pos = _sail(sw, avoider, MLine(pos, target), pos, base + k, None, path, spans, events)
        records.append(LegRecord(base + k, "transit", None, "sailed" if status is None else "stopped", status))
    return SimResult(path=path, bypass_spans=spans, bypasses=events, legs=records, start=sim.start)
