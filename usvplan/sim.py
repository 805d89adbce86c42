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
    # The reachable span of every lane, on the lane's own line.
    spans: dict[int, tuple[XY, XY] | None] = {
        k: _reachable_span(sw, leg.start, leg.end) for k, leg in enumerate(legs) if leg.kind == "lane"
    }
    start = _start_of(sw, legs, spans)
    voyage = _Voyage(sw, avoider, [start], [], [])
    records: list[LegRecord] = []
    pos = start
    for k, leg in enumerate(legs):
        if progress is not None:
            progress(k, len(legs))
        record, pos = (_sail_lane if leg.kind == "lane" else _sail_other)(voyage, legs, spans, k, pos)
        records.append(record)
    return SimResult(path=voyage.path, bypass_spans=voyage.bypass_spans, bypasses=voyage.events, legs=records, start=start)


def _start_of(sw: SimWorld, legs: list[Leg], spans: dict[int, tuple[XY, XY] | None]) -> XY:
    """Where the vehicle starts: the first leg's start if it is a transit from reachable water, else the first lane's."""
    first_lane = next((k for k in spans if spans[k] is not None), None)
    if first_lane is None:
        raise PlanningError("no lane of the pattern lies in water the vehicle can reach")
    if legs[0].kind != "lane" and _in_reachable(sw, legs[0].start):
        return legs[0].start
    span = spans[first_lane]
    assert span is not None
    return span[0]


def _sail_lane(voyage: _Voyage, legs: list[Leg], spans: dict[int, tuple[XY, XY] | None], k: int, pos: XY) -> tuple[LegRecord, XY]:
    """Sail lane ``k`` from ``pos`` (getting onto it first where the transit before could not): its record, and where the vehicle is."""
    leg = legs[k]
    span = spans[k]
    if span is None:
        return LegRecord(k, "lane", leg.lane, "skipped", "no part of the lane is in water the vehicle can reach"), pos
    a, b = span
    lane_line = MLine(a, b)
    on_lane = abs(lane_line.side(pos)) < 1e-6 * voyage.sw.grid.spec.resolution + 1e-9 and 0.0 <= lane_line.t(pos) <= 1.0
    if math.dist(pos, a) > 1e-6 and not on_lane:
        # The previous transit could not end on the lane: get there first.
        status, pos = voyage.sail(MLine(pos, a), pos, k, None, bearing_deg(a, b))
        if status is not None:
            return LegRecord(k, "lane", leg.lane, "stopped", status), pos
    nxt = _transit_target(legs, spans, k + 1) if k + 1 < len(legs) else None
    status, pos = voyage.sail(lane_line, pos, k, leg.lane, None if nxt is None else bearing_deg(b, nxt))
    if status is not None:
        return LegRecord(k, "lane", leg.lane, "stopped", status), pos
    if math.dist(a, leg.start) > 1e-6 or math.dist(b, leg.end) > 1e-6:
        return LegRecord(k, "lane", leg.lane, "partial", "part of the lane is in water the vehicle cannot reach"), pos
    return LegRecord(k, "lane", leg.lane, "sailed"), pos


def _sail_other(voyage: _Voyage, legs: list[Leg], spans: dict[int, tuple[XY, XY] | None], k: int, pos: XY) -> tuple[LegRecord, XY]:
    """Sail leg ``k`` (a turn, transit, detour or fill) from ``pos``: its record, and where the vehicle is."""
    leg = legs[k]
    target = _leg_target(voyage.sw, legs, spans, k)
    if target is None:
        return LegRecord(k, leg.kind, None, "skipped", "no reachable lane follows"), pos
    nxt_lane = next((j for j in range(k + 1, len(legs)) if legs[j].kind == "lane" and spans.get(j) is not None), None)
    lane_bearing = None
    if nxt_lane is not None:
        span = spans[nxt_lane]
        assert span is not None
        lane_bearing = bearing_deg(span[0], span[1])
    status, pos = voyage.sail(MLine(pos, target), pos, k, leg.lane, lane_bearing)
    return LegRecord(k, leg.kind, leg.lane, "sailed" if status is None else "stopped", status), pos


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


@dataclass(frozen=True, eq=False)
class _Voyage:
    """The vehicle under way: what it sails on and with, and what it has sailed so far (appended to as it goes).

    Attributes
    ----------
    sw, avoider
        The world it sails on and what goes round obstacles.
    path, bypass_spans, events
        As in :class:`SimResult`.
    """

    sw: SimWorld
    avoider: Avoider
    path: list[XY]
    bypass_spans: list[tuple[int, int]]
    events: list[BypassEvent]

    def sail(self, mline: MLine, pos: XY, leg: int, lane: int | None, next_bearing_deg: float | None = None) -> tuple[str | None, XY]:
        """Sail one M-line from ``pos``; return (why it stopped, or None; where it is).

        ``next_bearing_deg`` is the heading of the leg after this one, for an
        avoider that rejoins the track at the goal.
        """
        sw, path = self.sw, self.path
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
            bp = self._go_round(hit, mline, leg, lane, next_bearing_deg)
            if bp.outcome != "left" or bp.resume_at is None:
                return _STOPPED.get(bp.outcome, bp.outcome), path[-1]
            resume = bp.resume_at
            if math.dist(resume, mline.b) > 1e-9 and abs(mline.side(resume)) > 1e-6 * sw.grid.spec.resolution + 1e-9:
                # Resumed off this M-line (on the next leg): this one is done.
                return None, resume
            cur = resume
        return "no progress along the M-line", cur

    def _go_round(self, hit: Hit, mline: MLine, leg: int, lane: int | None, next_bearing_deg: float | None) -> Bypass:
        """Hand the obstacle hit on ``mline`` to the avoider and log its way round."""
        path = self.path
        # The last point before the hit that is not the hit itself (nudges are micrometres).
        prev = next((q for q in reversed(path) if math.dist(q, hit.point) > 1e-3), None)
        heading = bearing_deg(prev, hit.point) if prev is not None else mline.bearing_deg
        hit = dataclasses.replace(hit, t_exit=_exit_t(self.sw, mline, hit), next_bearing_deg=next_bearing_deg, heading_deg=heading)
        path.append(hit.point)
        first = len(path) - 1
        bp = self.avoider.bypass(hit, self.sw.grid, self.sw.budget_for(hit.blocked))
        path.extend(bp.path[1:])
        self.bypass_spans.append((first, len(path) - 1))
        self.events.append(BypassEvent(leg=leg, lane=lane, hit=hit.point, bypass=bp, bypass_bearing_deg=mline.bearing_deg))
        return bp


#: Why a leg stopped, by the avoider's outcome.
_STOPPED = {
    "unreachable": "went right round the obstacle without finding the way on: the goal is cut off",
    "budget": "stopped by the step budget going round an obstacle",
    "trapped": "trapped: no free cell around the vehicle",
}


def sail_on(sim: SimResult, sw: SimWorld, avoider: Avoider, targets: list[XY]) -> SimResult:
    """Sail on from the end of ``sim`` to each of ``targets`` in turn (gap-filling legs).

    Each leg is a transit M-line from wherever the vehicle is; obstacles are
    gone round by ``avoider`` as on the pattern. Targets the vehicle cannot
    reach are skipped.
    """
    voyage = _Voyage(sw, avoider, list(sim.path), list(sim.bypass_spans), list(sim.bypasses))
    records = list(sim.legs)
    pos = voyage.path[-1]
    base = len(records)
    for k, target in enumerate(targets):
        if not _in_reachable(sw, target):
            records.append(LegRecord(base + k, "transit", None, "skipped", "gap-filling point out of reach"))
            continue
        status, pos = voyage.sail(MLine(pos, target), pos, base + k, None)
        records.append(LegRecord(base + k, "transit", None, "sailed" if status is None else "stopped", status))
    return SimResult(path=voyage.path, bypass_spans=voyage.bypass_spans, bypasses=voyage.events, legs=records, start=sim.start)
