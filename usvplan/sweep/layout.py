"""The chart-aware layout: lanes laid in the navigable water, their order a tour through it.

The chart is global information, so the global plan uses it. Each lane
line of the pattern is cut into stretches of the area's navigable water
(charted obstacles expanded by the safety distance; :mod:`usvplan.sweep.cells`),
all on the same lines S apart, so that nothing overlaps and no strip is
left between neighbouring stretches. The stretches are then ordered as a
generalised TSP (:func:`usvplan.order.best_tour`: the shorter of the local
search's tour and LKH's): each stretch is a cluster sailed one way or the
other, the cost between two ends the distance through the navigable water
(:func:`usvplan.grid.paths.geodesic_distances`). The solver finds the
boustrophedon where the water allows it (neighbouring stretches joined by a
turn of about S) and the short transits where it does not. Decomposing the
water into boustrophedon cells first and ordering the cells
(:func:`usvplan.sweep.cells.decompose`, ``tour="cells"``) was measured
against this and gives longer routes: a cell's corners fix where it can be
left, where the stretch tour chooses freely (``docs/benchmarks.md``).

Lanes end, and gap-filling points lie, only where a U-turn of the
vehicle's turning radius fits in the navigable water
(:func:`usvplan.grid.dilate.turnable`; ``SweepParams.turn_radius_m``), so
that a vehicle that cannot pivot is never sent where it cannot turn back.
Where the water is nowhere (or, for what the lanes would search, hardly
anywhere) that wide, the route is one pass through it
(:mod:`usvplan.sweep.through`); where the way on from a lane's end first
turns back along it, the lane is cut back (:func:`_cut_turn_backs`).

Every way between stretches (turn, transit) is the shortest through the
navigable water, simplified without crossing a cell the vehicle may not
enter. Whatever the chart does not show is left to the vehicle's sensor and
avoider, as in the paper. The report calls a run of stretches joined by
turns a *cell*: a block swept boustrophedon.

Frames: metres in the local CRS; bearings in degrees clockwise from grid north.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import numpy as np
import numpy.typing as npt
import shapely
from shapely.geometry.base import BaseGeometry

from usvplan.coverage import (
    ROUGH,
    Coverage,
    CoverageMeter,
    band_counts,
    bands,
    box_of,
    cell_box,
)
from usvplan.errors import PlanningError
from usvplan.fill import gap_targets
from usvplan.forked import SharedLeast, side_by_side
from usvplan.geometry import XY, Mask, Points, as_points, length
from usvplan.grid.dilate import near_within, turnable
from usvplan.grid.follow import FollowGrid
from usvplan.grid.paths import PathFinder, geodesic_distances
from usvplan.order import Tour, TourProblem, best_tour, extend
from usvplan.sweep.base import Lane, Leg, LegKind, SweepParams, SweepPlan
from usvplan.sweep.cells import Cell, Stretch, decompose, stretches
from usvplan.sweep.frame import Frame, frame_for
from usvplan.sweep.through import Pass, through_pass
from usvplan.world import GridWorld

#: What the tour orders: each stretch alone, or the boustrophedon cells (the alternative measured).
TourUnit = Literal["stretches", "cells"]

#: The route as the vehicle will sail it, from the route as laid (``(n, 2)`` metres each way) and the free
#: cells its curves keep to: the corners smoothed as the pipeline smooths them; where it turns back on
#: the spot, no U-turn of the turning radius being clear there; and where a vehicle of the radius sailing
#: its tight stretches strays nearer an obstacle than the safety distance (metres).
AsSailed = Callable[[Points, FollowGrid], tuple[Points, tuple[XY, ...], tuple[XY, ...]]]


@dataclass
class Part:
    """One part of the planned route, in sailing order.

    Attributes
    ----------
    kind
        ``"lane"`` (a stretch, perhaps with detours), ``"way"`` (a turn,
        transit or gap-filling leg between them: ``way_kind`` says which)
        or ``"point"`` (a gap-filling point, where a way ends).
    points
        The part's points, metres.
    stretch
        The lane's stretch.
    way_kind
        For ways.
    """

    kind: str
    points: Points
    stretch: Stretch | None = None
    way_kind: LegKind = "transit"


@dataclass(frozen=True)
class _Piece:
    """One thing the tour orders, sailed one of its ways: ``(kind, stretch, points)`` parts."""

    entries: tuple[XY, ...]
    ways: tuple[tuple[tuple[str, Stretch | None, Points], ...], ...]

    @property
    def kind(self) -> str:
        """What its first way begins with: ``"gap"`` for a gap point, ``"lane"`` for a stretch or a cell."""
        return self.ways[0][0][0]


def cell_layout(
    area: BaseGeometry,
    world: GridWorld,
    params: SweepParams,
    footprint_radius_m: float | None = None,
    tour: TourUnit = "stretches",
    gaps: bool = True,
    as_sailed: AsSailed | None = None,
) -> SweepPlan:
    """Lay the chart-aware search over ``area`` on the grid world (see the module's description).

    Parameters
    ----------
    area
        The search area, metres (local CRS).
    world
        The grid world.
    params
        Spacing, direction, launch position. Without a direction, the best
        of several is chosen (:func:`_directions`).
    footprint_radius_m
        The radius of the band the route searches, metres (``None``: S/2).
    tour
        Order the stretches (the default) or boustrophedon cells.
    gaps
        Visit, in the same tour, the patches of water the lanes and their
        turns leave unsearched (see :func:`_gap_pieces`).
    as_sailed
        The route as the vehicle will sail it, from the route as laid (the
        pipeline's smoothing), or ``None`` (sailed as laid): more gaps are
        visited where the route as sailed searches less than
        :data:`SAILED_FLOOR_PCT` of the water (:func:`_floor_rounds`).
    """
    finder = PathFinder(FollowGrid(world.spec, world.navigable, edge_band_m=world.safety_m), distance_block_m=world.safety_m)
    start = params.start if params.start is not None and finder.grid.free_at(*params.start) else None
    radius = footprint_radius_m if footprint_radius_m is not None else params.spacing_m / 2.0
    # The water the route is to search: within its footprint of the navigable water.
    target = near_within(world.navigable, world.searchable, radius, world.spec.resolution) if gaps else world.searchable
    # Where the vehicle can turn back: lanes end, and gap points lie, only there.
    turn = turnable(world.navigable, params.turn_radius_m, world.spec.resolution) if params.turn_radius_m is not None else None
    aim = near_within(turn, target, radius, world.spec.resolution) if turn is not None else None
    reach = _Reach(target, turn, aim, params.turn_radius_m)
    # The shortest route laid so far, in whichever process: a direction whose route grows past it stops.
    shortest = SharedLeast()
    tasks = [
        functools.partial(_lay, world, frame, lines, finder, start, radius, reach, params.spacing_m, tour, gaps, shortest, as_sailed)
        for frame, lines in _directions(area, world, params, finder, turn)
    ]
    if not tasks:
        return _without_lanes(area, world, params, finder, reach, radius, start)
    # The directions are independent and each takes seconds: laid at once where there are cores for
    # it, sharing the coarse grids built once here (in a child they would be built again).
    _ = finder.coarse, finder.distance_coarse
    best = min((one for one in side_by_side(tasks) if one is not None), key=lambda one: one.length_m)
    if reach.turn is not None and best.coverage_pct is not None and best.coverage_pct < ONE_PASS_BELOW_PCT:
        # Room to turn in a few places only (a river with pools): one pass through it may search more.
        one = through_pass(world, finder, target, radius, start)
        if one is not None and one.searched_pct > best.coverage_pct:
            return _one_pass_plan(one, params)
    return _plan_of(best, world, reach, params, start)


#: A plan whose lanes search less than this share of the water (percent) is set against one pass through it.
ONE_PASS_BELOW_PCT = 95.0


def _without_lanes(
    area: BaseGeometry, world: GridWorld, params: SweepParams, finder: PathFinder, reach: _Reach, radius: float, start: XY | None,
) -> SweepPlan:
    """The plan where no lane can be laid: one pass through water nowhere wide enough to turn back in, else an error."""
    if reach.turn is not None:
        one = through_pass(world, finder, reach.target, radius, start)
        if one is not None:
            return _one_pass_plan(one, params)
    why = _no_lanes(area, world, params, finder, reach.turn)
    raise PlanningError(why + ("; nor is it searched by one pass through the area" if reach.turn is not None else ""))


def _plan_of(best: _Laid, world: GridWorld, reach: _Reach, params: SweepParams, start: XY | None) -> SweepPlan:
    """The plan of the direction laid best."""
    frame, lines = best.frame, best.lines
    lanes, legs, cells = _legs(best.parts, frame, params.spacing_m)
    # The search begins where the route does, or, from a launch position, where its first transit ends.
    begins = best.parts[1] if start is not None and len(best.parts) > 1 else best.parts[0]
    csp = (float(begins.points[0, 0]), float(begins.points[0, 1]))
    first = next(leg for leg in legs if leg.kind == "lane")
    first_dir = frame.base_bearing if _along(frame, first) else (frame.base_bearing + 180.0) % 360.0
    return SweepPlan.laid(
        lanes,
        legs,
        first_dir,
        params,
        csp,
        bridged=sum(len(st.detours) for line in lines for st in line),
        split=sum(max(len(line) - 1, 0) for line in lines),
        layout="cells",
        cells=cells,
        tour_estimate_m=best.estimate,
        planned_coverage_pct=best.coverage_pct,
        narrow_m2=_narrow_m2(world, reach),
        left_out=best.left_out,
    )


def _one_pass_plan(one: Pass, params: SweepParams) -> SweepPlan:
    """The plan of one pass: each straight leg a lane (:mod:`usvplan.sweep.through`)."""
    way = one.way
    lanes, legs = [], []
    for k, (a, b) in enumerate(zip(way[:-1], way[1:]), start=1):
        pa, pb = (float(a[0]), float(a[1])), (float(b[0]), float(b[1]))
        lanes.append(Lane(number=k, line=k, offset_m=0.0, start=pa, end=pb, clipped_start=pa, clipped_end=pb))
        legs.append(Leg(kind="lane", start=pa, end=pb, lane=k, cell=1))
    first = math.degrees(math.atan2(way[1, 0] - way[0, 0], way[1, 1] - way[0, 1])) % 360.0
    return SweepPlan.laid(lanes, legs, first, params, legs[0].start, layout="cells", cells=1, planned_coverage_pct=one.searched_pct,
                          one_pass=True)


def _no_lanes(area: BaseGeometry, world: GridWorld, params: SweepParams, finder: PathFinder, turn: Mask | None) -> str:
    """Why no lane is laid: no navigable water on the lanes, or none where the vehicle can turn back."""
    if turn is not None and params.turn_radius_m is not None and _directions(area, world, params, finder, None):
        return (
            f"no lane can end where a vehicle turning on a radius of {params.turn_radius_m:.1f} m can turn back: "
            "the navigable water in the search area is everywhere narrower than its U-turn "
            "(--turns-on-the-spot for a vehicle that can pivot, or a smaller --turn-radius)"
        )
    return "no lane of the pattern has navigable water inside the search area"


def _narrow_m2(world: GridWorld, reach: _Reach) -> float:
    """The water to search beyond the footprint of every cell where the vehicle can turn back, square metres."""
    if reach.aim is None:
        return 0.0
    return float(np.count_nonzero(reach.target & ~reach.aim)) * world.spec.cell_area_m2


@dataclass(frozen=True, eq=False)
class _Laid:
    """The route laid in one direction: its parts and their length."""

    frame: Frame
    lines: list[list[Stretch]]
    parts: list[Part]
    estimate: float | None
    coverage_pct: float | None = None
    left_out: int = 0

    @property
    def length_m(self) -> float:
        return _length(self.parts)


def _length(parts: list[Part]) -> float:
    """The length of a route's parts, metres."""
    return float(sum(length(p.points) for p in parts))


@dataclass(frozen=True, eq=False)
class _Reach:
    """The water the route is to search, and where the vehicle can turn back (``None``: anywhere it may be).

    ``aim`` is the part of ``target`` within the footprint of where it can
    turn back (``None``: all of it): the gap rounds' aim is measured on it,
    since no gap point can search the rest. ``turn_radius_m`` is the
    vehicle's turning radius that ``turn`` is for, metres.
    """

    target: Mask
    turn: Mask | None
    aim: Mask | None = None
    turn_radius_m: float | None = None


def _lay(
    world: GridWorld,
    frame: Frame,
    lines: list[list[Stretch]],
    finder: PathFinder,
    start: XY | None,
    radius: float,
    reach: _Reach,
    spacing_m: float,
    tour: TourUnit,
    gaps: bool,
    shortest: SharedLeast | None = None,
    as_sailed: AsSailed | None = None,
) -> _Laid | None:
    """The stretches (or cells) of one direction toured with the gaps they leave (:func:`_toured`).

    ``None`` where its route, part laid, is already longer than the
    shortest route laid in full (``shortest``; :data:`ABANDON_MARGIN`). The
    route laid is offered to ``shortest``.
    """
    pieces = _stretch_pieces(lines, frame) if tour == "stretches" else _cell_pieces(decompose(lines, frame, finder, spacing_m), frame)
    toured = _toured(
        world, pieces, finder, start, radius, reach.target if gaps else None, reach.turn, reach.aim, reach.turn_radius_m, shortest,
        as_sailed,
    )
    if toured is None:
        return None
    parts, estimate, coverage_pct, left_out = toured
    laid = _Laid(frame=frame, lines=lines, parts=parts, estimate=estimate, coverage_pct=coverage_pct, left_out=left_out)
    if shortest is not None:
        shortest.offer(laid.length_m)
    return laid


@dataclass(frozen=True, eq=False)
class _Tour:
    """What every round of one direction's tour shares (see :func:`_toured`)."""

    world: GridWorld
    finder: PathFinder
    start: XY | None
    radius: float
    target: Mask
    turn: Mask | None
    aim: Mask | None
    cut_m: float | None
    shortest: SharedLeast | None
    as_sailed: AsSailed | None
    #: The last route sailed, with its parts: the turns on the spot and the floor ask for the same one.
    last_sailed: list[tuple[list[Part], tuple[Points, tuple[XY, ...], tuple[XY, ...]]]] = dataclasses.field(default_factory=list)

    def sailed(self, parts: list[Part]) -> tuple[Points, tuple[XY, ...], tuple[XY, ...]]:
        """The route of ``parts`` as the vehicle will sail it (``as_sailed``), where it turns back on the spot, and where it strays near land."""
        assert self.as_sailed is not None
        if self.last_sailed and self.last_sailed[0][0] is parts:
            return self.last_sailed[0][1]
        got = self.as_sailed(_route_points(parts), self.finder.grid)
        self.last_sailed[:] = [(parts, got)]
        return got

    def round(self, pieces: list[_Piece], previous: _Order | None = None) -> _Round:
        """The pieces toured (from ``previous``, a tour of some of them: :func:`_order`) as a round."""
        order, estimate = _order(pieces, self.finder, self.start, previous)
        return pieces, _parts(pieces, order, self.finder, self.start, self.cut_m), estimate, order

    @property
    def spike_m(self) -> float | None:
        """How near a visit a turn back on the spot, or a stray near land, counts as the visit's, metres
        (:data:`SPIKE_RADII` turning radii, or cells if more); ``None`` where the route is not sailed at a radius."""
        if self.as_sailed is None or self.cut_m is None:
            return None
        return SPIKE_RADII * max(self.world.spec.resolution, self.cut_m)

    def laid_pct(self, parts: list[Part]) -> float:
        """The share of the target the route of ``parts`` searches as laid, percent."""
        return self.meter().add(_route_points(parts)).percent

    def meter(self, least_m2: float | None = None) -> CoverageMeter:
        """A meter of the route's footprint over the target, counting patches of ``least_m2`` (``None``: the meter's own least)."""
        r = self.radius
        return CoverageMeter(self.world, 2.0 * r, r, "swath", min_missed_m2=least_m2, target=self.target, sweep_width_m=2.0 * r,
                             precision=ROUGH)


def _toured(
    world: GridWorld, pieces: list[_Piece], finder: PathFinder, start: XY | None, radius: float, target: Mask | None,
    turn: Mask | None = None, aim: Mask | None = None, cut_m: float | None = None, shortest: SharedLeast | None = None,
    as_sailed: AsSailed | None = None,
) -> tuple[list[Part], float | None, float | None, int] | None:
    """The pieces toured, then, towards ``target`` (``None``: no gap visits), the gaps they leave visited.

    Gap points lie where the vehicle can turn back (``turn``; ``None``:
    anywhere in the navigable water).

    The tour is solved again with each round of gap points: rounds are
    added while patches are missed, :data:`GAP_ROUNDS` of them, and more up
    to :data:`MAX_GAP_ROUNDS` while the route searches less than
    :data:`GAP_AIM_PCT` of ``aim`` (``None``: the target), the water gap
    points can search. The visits whose water the rounds' later ways came
    to search anyway are then left out (:func:`_unneeded`; for a turning
    radius ``cut_m`` of up to :data:`UNNEEDED_MAX_TURN` footprint radii).
    With ``as_sailed`` (and a turning radius), the gap points and short lanes where the route as sailed would turn back on the
    spot, or stray nearer land than the safety distance, are then left out
    (:func:`_without_turns_on_the_spot`); and where the laid route
    searches less than :data:`SAILED_LOSS_PCT` over :data:`SAILED_FLOOR_PCT`
    of the target, up to :data:`FLOOR_ROUNDS` more while the route as the
    vehicle will sail it searches less than the floor (:func:`_floor_rounds`),
    their points checked for turns on the spot in turn. Lanes
    are cut back by up to :data:`CUT_RADII` times ``cut_m`` (the turning radius) where a way turns back along them
    (:func:`_cut_turn_backs`; ``None``: never), and, at the end, by as much where the route as sailed
    still strays near land by a lane's end (:func:`_eased`).

    Each round only adds to the route, so once the route is longer than
    the shortest laid in full (``shortest``) by more than
    :data:`ABANDON_MARGIN`, it would not be chosen: the laying stops there.

    Returns
    -------
    (parts, estimate, coverage_pct, left_out) or None
        The route's parts in sailing order, the tour's estimated transit
        length (metres), the laid route's coverage of ``target`` (percent;
        ``None`` without one) and how many visits were left out as the
        vehicle could not sail them; ``None`` where the laying stopped.
    """
    if target is None:
        order, estimate = _order(pieces, finder, start)
        return _parts(pieces, order, finder, start, cut_m), estimate, None, 0
    tour = _Tour(world, finder, start, radius, target, turn, aim, cut_m, shortest, as_sailed)
    rounds = _gap_rounds(tour, pieces)
    if rounds is None:
        return None
    now, laid = rounds
    pruned = _unneeded(tour, now) if cut_m is None or cut_m <= UNNEEDED_MAX_TURN * radius else now
    if pruned is not now:
        now, laid = pruned, tour.laid_pct(pruned[1])
    spared, left_out = _without_turns_on_the_spot(tour, now)
    if spared is not now:
        now, laid = spared, tour.laid_pct(spared[1])
    if as_sailed is not None and laid < SAILED_FLOOR_PCT + SAILED_LOSS_PCT:
        floored = _floor_rounds(tour, now)
        if floored is None:
            return None
        if floored is not now:
            # The floor's points, and the tour extended to them, are checked in turn.
            now, more = _without_turns_on_the_spot(tour, floored)
            left_out, laid = left_out + more, tour.laid_pct(now[1])
    eased = _eased(tour, now[1])
    if eased is not now[1]:
        laid = tour.laid_pct(eased)
    return eased, now[2], laid, left_out


def _eased(tour: _Tour, parts: list[Part]) -> list[Part]:
    """The parts with the lane end nearest each place where a vehicle of the radius strays near land cut back.

    A lane runs to the edge of the navigable water, and the way on from
    its end may turn round a point of the coast there: a vehicle of the
    turning radius (``tour.cut_m``) swings inside the turn, towards the
    land. The end of the lane nearest such a place (within
    :data:`SPIKE_RADII` radii) is cut back by :data:`CUT_RADII` radii and
    its way laid again from there, so that the turn begins farther off.
    Kept where the route so cut strays near land in fewer places; else
    ``parts`` as they are (and where nothing strays, or there is no
    turning radius).
    """
    reach = tour.spike_m
    if reach is None or tour.cut_m is None:
        return parts
    _, _, strays = tour.sailed(parts)
    if not strays:
        return parts
    cut = CUT_RADII * tour.cut_m
    new = [dataclasses.replace(p, points=p.points.copy()) for p in parts]
    ends = [(k, at_end) for k, p in enumerate(new) if p.kind == "lane" and len(p.points) >= 2 for at_end in (True, False)]
    done: set[tuple[int, bool]] = set()
    for q in strays:
        near = [(math.dist(new[k].points[-1 if at_end else 0], q), k, at_end) for k, at_end in ends]
        d, k, at_end = min(near, default=(math.inf, -1, True))
        way_k = k + 1 if at_end else k - 1
        if d > reach or (k, at_end) in done or not 0 <= way_k < len(new) or new[way_k].kind != "way":
            continue
        if _cut_end(new, k, way_k, at_end, cut, tour):
            done.add((k, at_end))
    if not done:
        return parts
    _, _, after = tour.sailed(new)
    return new if len(after) < len(strays) else parts


def _cut_end(parts: list[Part], k: int, way_k: int, at_end: bool, cut: float, tour: _Tour) -> bool:
    """Cut lane ``k`` back by ``cut`` metres at its end (or start) and lay its way ``way_k`` again from there; whether it was."""
    pts = parts[k].points if at_end else parts[k].points[::-1]
    seg = pts[-1] - pts[-2]
    seg_len = float(np.hypot(*seg))
    if seg_len <= cut + tour.world.spec.resolution:
        return False
    end = pts[-1] - cut * seg / seg_len
    far = parts[way_k].points[-1] if at_end else parts[way_k].points[0]
    way = _way_points(tour.finder, (float(end[0]), float(end[1])), (float(far[0]), float(far[1])))
    lane = np.vstack([pts[:-1], end])
    parts[k].points = lane if at_end else lane[::-1].copy()
    parts[way_k].points = way if at_end else way[::-1].copy()
    return True


#: A tour's order: (piece index, way index) in sailing order.
_Order = list[tuple[int, int]]
#: The tour's pieces, parts in sailing order, estimated transit length (metres) and order, as a round leaves them.
_Round = tuple[list[_Piece], list[Part], float | None, _Order]


def _gap_rounds(tour: _Tour, pieces: list[_Piece]) -> tuple[_Round, float] | None:
    """The gap rounds on the route as laid (see :func:`_toured`), and the share of the target it then searches, percent."""
    now = tour.round(pieces)
    for k in range(MAX_GAP_ROUNDS):
        if _beaten(now[1], tour.shortest):
            return None
        # The rounds past the first ones, for what is left below the aim, take smaller patches too
        # (the first ones: the meter's own least patch; the share searched is the same either way).
        meter = tour.meter(None if k < GAP_ROUNDS else tour.radius**2 * LATE_PATCH_RADII2)
        cov = meter.add(_route_points(now[1]))
        if k >= GAP_ROUNDS and _percent_of(cov, tour.aim) >= GAP_AIM_PCT:
            return now, cov.percent
        more = _next_round(tour, now, cov, meter)
        if more is None:
            return None
        if more is now:
            return now, cov.percent
        now = more
    return now, tour.laid_pct(now[1])


def _next_round(tour: _Tour, now: _Round, cov: Coverage, meter: CoverageMeter) -> _Round | None:
    """``now`` with gap points in the patches ``cov`` misses, toured again: ``now`` itself when there are none, ``None`` once beaten."""
    pieces, parts, _, order = now
    extra = _gap_pieces(tour.world, cov, meter, parts, tour.start, tour.turn)
    if not extra:
        return now
    if _beaten(parts, tour.shortest):
        # Again before the tour, the round's longest step: another direction may have finished meanwhile.
        return None
    return tour.round(pieces + extra, order)


def _floor_rounds(tour: _Tour, now: _Round) -> _Round | None:
    """More gap rounds while the route as sailed (``tour.as_sailed``) searches less than :data:`SAILED_FLOOR_PCT` of the target.

    The vehicle turns on arcs: each corner of the laid route is cut, and
    where the laid route turns back at the edge of the water, the arcs can
    leave the patch it turned there for. Most worlds keep the floor as
    laid; on the dense ones these rounds visit what the arcs leave, the
    patches of the route as sailed, down to the late rounds' size.
    """
    assert tour.as_sailed is not None
    for _ in range(FLOOR_ROUNDS):
        meter = tour.meter(tour.radius**2 * LATE_PATCH_RADII2)
        sailed = meter.add(tour.sailed(now[1])[0])
        if sailed.percent >= SAILED_FLOOR_PCT:
            break
        more = _next_round(tour, now, sailed, meter)
        if more is None or more is now:
            return more
        now = more
    return now


def _without_turns_on_the_spot(tour: _Tour, now: _Round) -> tuple[_Round, int]:
    """The tour without the short visits where the route as sailed turns back on the spot or strays near land, and how many.

    Checked again, up to :data:`SPARE_CHECKS` times in all, while a check
    leaves some out: the tour without them may come back the same way to
    another visit (:func:`_spared`).
    """
    left_out = 0
    for _ in range(SPARE_CHECKS):
        spared = _spared(tour, now)
        if spared is now:
            break
        left_out += len(now[0]) - len(spared[0])
        now = spared
    return now, left_out


#: A gap visit is left out where the water it alone searches is less than this share of what a lane as
#: long as the way it adds would search (:func:`_unneeded`). Over the 29 benchmark worlds 0.05 made the
#: routes 0.24 % shorter in all, coverage at most 0.19 of a point lower (0.02: 0.11 % shorter; ``docs/benchmarks.md``).
UNNEEDED_SHARE = 0.05
#: ...where the vehicle's turning radius is at most this share of the footprint's (the default's 17.7 m
#: against 141 m: 0.13). The rule judges the route as laid, and a wider turn's arcs cut the corners at
#: which the ways past would search: with 40 m (0.28), three of nine plans searched up to 0.92 of a
#: point less as sailed (Stockholm 98.59 to 97.67 %) or grew 3.4 % (Turku).
UNNEEDED_MAX_TURN = 0.2


def _unneeded(tour: _Tour, now: _Round) -> _Round:
    """The round without the gap visits that search almost nothing the rest of the route does not.

    A round's points lie in the patches the route before it missed; the
    tour is then solved again, and its new ways, or the next round's
    visits, often pass through those patches themselves. A visit is left
    out, its ways in and out replaced by the shortest way past it, where
    the water only its ways search is less than :data:`UNNEEDED_SHARE` of
    what a lane as long as the way it saves would search. The visits are
    taken from the route's end back, each against the route as the ones
    after it left it. ``now`` itself where none is left out.
    """
    pieces, parts, estimate, order = now
    gaps = _gap_index(pieces)
    if not gaps:
        return now
    drawn = bands(tour.world, [p.points for p in parts], tour.radius, ROUGH)
    # Signed: a band drawn again in another box may, at a cell's edge, burn one cell differently.
    count = band_counts(tour.world, drawn).astype(np.int32)
    new, drop, saved_all = list(parts), set(), 0.0
    for j in range(len(new) - 2, 0, -1):
        k = gaps.get((float(new[j].points[0, 0]), float(new[j].points[0, 1]))) if new[j].kind == "point" else None
        if k is None or new[j - 1].kind != "way" or new[j + 1].kind != "way":
            continue
        past = _way_past(tour, new, drawn, count, j)
        if past is not None:
            new[j - 1 : j + 2] = [Part("way", past[0], way_kind=new[j + 1].way_kind)]
            drawn[j - 1 : j + 2] = [past[1]]
            drop.add(k)
            saved_all += past[2]
    if not drop:
        return now
    kept, kept_order = _without_pieces(pieces, order, drop)
    # A way past may turn back along the lane it joins, as any way the tour lays: cut as :func:`_parts` cuts
    # (on copies: the round's parts stay as they are).
    ways = [dataclasses.replace(p, points=p.points.copy()) for p in new]
    ways = _cut_turn_backs(ways, tour.finder.grid, None if tour.cut_m is None else CUT_RADII * tour.cut_m)
    return kept, ways, None if estimate is None else estimate - saved_all, kept_order


def _way_past(
    tour: _Tour, parts: list[Part], drawn: list[BaseGeometry], count: npt.NDArray[np.int32], j: int
) -> tuple[Points, BaseGeometry, float] | None:
    """The way past the visit of point part ``j``, its band and the metres it saves, where the visit is not needed; else ``None``.

    ``drawn`` are the parts' bands and ``count`` how many of them search each
    cell: where the visit is left out, ``count`` is updated (its bands
    taken off, the way past's put on).
    """
    world, width = tour.world, 2.0 * tour.radius
    a, b = parts[j - 1].points[0], parts[j + 1].points[-1]
    there = length(parts[j - 1].points) + length(parts[j + 1].points)
    # First without drawing: the way past is no shorter than straight, and round the point all three of
    # the visit's bands search. Where what only they search there is worth more than straight would save, it stays.
    most = there - math.dist(a, b)
    if _alone_round(world, count, tour.target, parts[j].points[0], (a, b), tour.radius) >= UNNEEDED_SHARE * width * most:
        return None
    direct = _way_points(tour.finder, (float(a[0]), float(a[1])), (float(b[0]), float(b[1])))
    saved = there - length(direct)
    if saved <= 0.0 or _turns_back_at_lane(parts, j, direct):
        return None
    (past,) = bands(world, [direct], tour.radius, ROUGH)
    # The visit's three bands weigh one each, the way past's four: in the sum, below 4 is the visit's own count.
    near = drawn[j - 1 : j + 2] + [past]
    box = box_of(world, near)
    both = band_counts(world, near, box, [1, 1, 1, 4])
    mine = both & 3
    alone = (mine > 0) & (count[box] == mine) & (both < 4) & tour.target[box]
    if float(np.count_nonzero(alone)) * world.spec.cell_area_m2 >= UNNEEDED_SHARE * width * saved:
        return None
    count[box] += (both >= 4).astype(np.int32) - mine
    return direct, past, saved


def _turns_back_at_lane(parts: list[Part], j: int, way: Points) -> bool:
    """Whether ``way``, in place of the visit of part ``j`` and its ways, turns back along the lane it leaves or joins.

    Such a way runs along the lane's own line to its end and reverses there
    (a loop of the turning radius, which the vehicle sails off the route):
    the visit's point, to one side, had made the lane's end a corner.
    """
    def back(u: Points, v: Points) -> bool:
        nu, nv = float(np.hypot(*u)), float(np.hypot(*v))
        return nu > 1e-9 and nv > 1e-9 and float(u @ v) / (nu * nv) < TURN_BACK_COS

    before = parts[j - 2] if j >= 2 else None
    after = parts[j + 2] if j + 2 < len(parts) else None
    if before is not None and before.kind == "lane" and len(before.points) >= 2 and back(before.points[-1] - before.points[-2], way[1] - way[0]):
        return True
    return after is not None and after.kind == "lane" and len(after.points) >= 2 and back(way[-1] - way[-2], after.points[1] - after.points[0])


def _alone_round(
    world: GridWorld, count: npt.NDArray[np.int32], target: Mask, p: Points, past: tuple[Points, Points], radius: float
) -> float:
    """The water of ``target`` within ``radius`` of gap point ``p`` that only its visit's three bands search (by ``count``),
    nor the straight line ``past`` would, square metres."""
    spec = world.spec
    box = cell_box(world, (p[0] - radius, p[1] - radius, p[0] + radius, p[1] + radius))
    (r0, r1), (c0, c1) = (box[0].start, box[0].stop), (box[1].start, box[1].stop)
    rows, cols = np.mgrid[r0:r1, c0:c1]
    x, y = spec.xy(rows, cols)
    near = (x - p[0]) ** 2 + (y - p[1]) ** 2 <= radius * radius
    a, b = past
    ab = b - a
    t = np.clip(((x - a[0]) * ab[0] + (y - a[1]) * ab[1]) / max(float(ab @ ab), 1e-12), 0.0, 1.0)
    near &= (x - a[0] - t * ab[0]) ** 2 + (y - a[1] - t * ab[1]) ** 2 > radius * radius
    return float(np.count_nonzero(near & (count[box] == 3) & target[box])) * spec.cell_area_m2


#: How many times the route as sailed is checked for visits to leave out (:func:`_without_turns_on_the_spot`).
SPARE_CHECKS = 3


def _spared(tour: _Tour, now: _Round) -> _Round:
    """The tour without the short visits where the route as sailed turns back on the spot or strays near land, toured again.

    A gap point lies where a U-turn of the turning radius fits, but the way
    in may come along the coast with no room beside it (the tip of a
    headland, a spur of water a cell wide): the smoother then turns back on
    the spot, at the point or on the ways next to it, and a vehicle of the
    radius would cut over the land. The same holds for a lane shorter than
    the reach of such a turn that is a piece of the tour by itself (at the
    head of a creek). Such a visit is not made (:func:`_short_visits`); what
    it was for is left, and reported, rather than sailed over land.
    ``now`` itself where none is left out, or without a turning radius
    (``tour.as_sailed`` or ``tour.cut_m`` ``None``).
    """
    reach = tour.spike_m
    if reach is None:
        return now
    pieces, parts, _, order = now
    res = tour.world.spec.resolution
    visits = _short_visits(pieces, parts, reach)
    if not visits:
        return now
    _, back_at, strays_at = tour.sailed(parts)
    if not back_at and not strays_at:
        return now
    backs = shapely.points(np.asarray(back_at, dtype=np.float64).reshape(-1, 2))
    strays = shapely.points(np.asarray(strays_at, dtype=np.float64).reshape(-1, 2))
    drop = set()
    for j, k, centre in visits:
        # The way in, the visit and the way out, as far as a turn there reaches.
        spike = np.vstack([parts[i].points for i in range(max(j - 1, 0), min(j + 2, len(parts)))])
        near = np.hypot(*(spike - centre).T) <= reach
        if np.count_nonzero(near) < 2:
            continue
        line, point = shapely.LineString(spike[near]), shapely.Point(centre)
        if np.any(shapely.dwithin(backs, line, res) & shapely.dwithin(backs, point, reach)) or np.any(shapely.dwithin(strays, point, reach)):
            drop.add(k)
    if all(k in drop or pieces[k].kind == "gap" for k in range(len(pieces))):
        # Not every lane: a route that searches nothing is no plan (a creek only a pivot could turn in).
        drop = {k for k in drop if pieces[k].kind == "gap"}
    if not drop:
        return now
    return tour.round(*_without_pieces(pieces, order, drop))


def _without_pieces(pieces: list[_Piece], order: _Order, drop: set[int]) -> tuple[list[_Piece], _Order]:
    """The pieces but those in ``drop``, and ``order`` without them, in the kept pieces' indices."""
    index = np.cumsum([k not in drop for k in range(len(pieces))]) - 1
    return [p for k, p in enumerate(pieces) if k not in drop], [(int(index[k]), v) for k, v in order if k not in drop]


def _gap_index(pieces: list[_Piece]) -> dict[XY, int]:
    """Each gap piece's index, by its point (metres): how a route's point parts are told as the tour's pieces."""
    return {(float(p.ways[0][0][2][0, 0]), float(p.ways[0][0][2][0, 1])): k for k, p in enumerate(pieces) if p.kind == "gap"}


def _short_visits(pieces: list[_Piece], parts: list[Part], reach_m: float) -> list[tuple[int, int, Points]]:
    """The parts that visit a piece of the tour briefly: its gap points, and the lanes no longer than ``reach_m``
    that are pieces by themselves; each with its piece and its middle (metres)."""
    gaps = _gap_index(pieces)
    lanes = {id(p.ways[0][0][1]): k for k, p in enumerate(pieces) if p.kind == "lane" and len(p.ways[0]) == 1}
    out = []
    for j, part in enumerate(parts):
        if part.kind == "point":
            k = gaps.get((float(part.points[0, 0]), float(part.points[0, 1])))
        elif part.kind == "lane" and part.stretch is not None and length(part.points) <= reach_m:
            k = lanes.get(id(part.stretch))
        else:
            k = None
        if k is not None:
            out.append((j, k, 0.5 * (part.points[0] + part.points[-1])))
    return out


#: A turn back on the spot this many turning radii (or cells, if more) from a gap point, on the ways
#: to and from it, is the gap point's (:func:`_without_turns_on_the_spot`).
SPIKE_RADII = 4.0


def _route_points(parts: list[Part]) -> Points:
    """The route of the parts as one polyline, ``(n, 2)`` metres (each part begins where the one before ends)."""
    return as_points(np.vstack([p.points for p in parts]))


def _beaten(parts: list[Part], shortest: SharedLeast | None) -> bool:
    """Whether the route so far is longer than the shortest laid in full by more than :data:`ABANDON_MARGIN`."""
    return shortest is not None and _length(parts) > (1.0 + ABANDON_MARGIN) * shortest.get()


def _percent_of(cov: Coverage, aim: Mask | None) -> float:
    """The share of ``aim`` (``None``: the coverage's own target) searched, percent."""
    if aim is None:
        return cov.percent
    total = np.count_nonzero(aim)
    return 100.0 * np.count_nonzero(cov.covered & aim) / total if total else 100.0


#: Rounds of gap visits: the tour through the first points can leave patches of its own.
GAP_ROUNDS = 2
#: More rounds, up to this many, while the laid route searches less than :data:`GAP_AIM_PCT`...
#: (four: the skerry's sailed route searched 98.87 % with three and 99.03 % with four, 1.1 % longer;
#: no other test world reaches the fourth)
MAX_GAP_ROUNDS = 4
#: ...of the water gap points can search (within the footprint of where the vehicle can turn back:
#: water beyond it would keep the rounds going for nothing): the sailed route loses up to about 0.6
#: of a point to turning on arcs at coarse cells (and to slivers between lanes where S is a hair over
#: the sweep width), and is to keep 99 %.
GAP_AIM_PCT = 99.7
#: Those later rounds visit patches down to this many squared footprint radii (the first ones: 1/4,
#: the coverage meter's default): by then the large patches are visited.
LATE_PATCH_RADII2 = 0.125
#: Then, up to this many rounds more while the route as the vehicle will sail it (its corners on arcs)
#: searches less than :data:`SAILED_FLOOR_PCT` of the target (a second round gained at most 0.15 of a
#: point on five plans that needed a first, and on the skerry laid a longer route that searched less)...
FLOOR_ROUNDS = 1
#: ...the least coverage a plan is to give where gap points can give it (issue 9's floor). A route laid
#: to search :data:`SAILED_LOSS_PCT` more than that is not sailed to be measured: on the test worlds
#: the arcs took 0.24 to 0.45 of a point off the laid route's coverage.
SAILED_FLOOR_PCT = 99.0
SAILED_LOSS_PCT = 0.75

#: A direction is no longer laid once its route is this share longer than one laid in full. A round
#: of gap visits lengthens a route (19 test worlds, 2 directions each: never shortened by more than
#: 0.4 %), so the one stopped would not have been chosen.
ABANDON_MARGIN = 0.01

#: Lane directions tried when none is given, degrees apart (on the grid).
DIRECTION_STEP_DEG = 10.0
#: How many directions are laid in full: the fewest-lanes one and the best of the others by the cheap estimate.
DIRECTIONS_TOURED = 2
#: Above this many cells only one direction is laid in full (each costs seconds there).
ONE_DIRECTION_CELLS = 10_000_000


def _directions(
    area: BaseGeometry, world: GridWorld, params: SweepParams, finder: PathFinder, turn: Mask | None = None
) -> list[tuple[Frame, list[list[Stretch]]]]:
    """The lane directions to lay: ``--angle``'s, or the best few of many by a cheap estimate.

    Without ``--angle``, the fewest-lanes direction and one every
    :data:`DIRECTION_STEP_DEG` are ranked by the stretches' length plus
    1.5 S for each stretch (its turn or transit), plus what their ends at
    the area's slantwise edges leave (:func:`edge_estimate`); the
    fewest-lanes one and the best of the others are laid in full, and the
    shorter route wins.
    """
    candidates = [params]
    if params.angle_deg is None:
        candidates += [
            dataclasses.replace(params, angle_deg=float((a - params.grid_north_deg) % 360.0))
            for a in np.arange(0.0, 180.0, DIRECTION_STEP_DEG)
        ]
    ranked: list[tuple[float, int, Frame, list[list[Stretch]]]] = []
    for cand in candidates:
        frame = frame_for(area, cand)
        lines = stretches(world, frame, finder, params.spacing_m, turn)
        if any(lines):
            edge = edge_estimate(lines, frame, area, params.spacing_m, world.spec.resolution)
            ranked.append((lay_estimate(lines, params.spacing_m) + edge, len(ranked), frame, lines))
    if not ranked:
        return []
    given = [r for r in ranked if r[1] == 0]
    others = sorted((r for r in ranked if r[1] != 0), key=lambda r: (r[0], r[1]))
    # The fewest-lanes (or given) direction is always laid: the estimate is rough. On a big grid
    # the best of the others by the estimate alone, where it beats it by a clear margin.
    if params.angle_deg is not None:
        chosen = given
    elif world.spec.cells > ONE_DIRECTION_CELLS:
        chosen = others[:1] if others and given and others[0][0] < 0.97 * given[0][0] else given
    else:
        chosen = given + others[: DIRECTIONS_TOURED - len(given)]
    return [(frame, lines) for _, _, frame, lines in chosen]


def edge_estimate(lines: list[list[Stretch]], frame: Frame, area: BaseGeometry, spacing_m: float, res: float) -> float:
    """What the stretches' ends at the area's own edge add to the cheap estimate, metres.

    Where the edge runs slantwise to the lanes, at an angle a, the half disc
    of the band at every other end (the ends no turn joins along the edge)
    leaves a triangle S/2 wide and S/2 cot(a) long between itself and the
    edge: a gap visit, or the lane carried on, costs about that. Each end
    within two cells of the edge counts S/4 cot(a) (cot(a) at most 4), the
    edge's direction taken a cell either side of its nearest point. At a
    coast an end counts nothing: coasts run every way, whatever the lanes'
    direction, while an area's edges are few and straight. Metres, local
    CRS; ``res`` the grid's cell.
    """
    ends = [st.end(frame, e) for line in lines for st in line for e in (False, True)]
    if not ends:
        return 0.0
    pts = shapely.points(np.asarray(ends, dtype=np.float64))
    edge = area.boundary
    at = shapely.distance(pts, edge) <= 2.0 * res
    if not at.any():
        return 0.0
    where = shapely.line_locate_point(edge, pts[at])
    a = shapely.get_coordinates(shapely.line_interpolate_point(edge, np.maximum(where - res, 0.0)))
    b = shapely.get_coordinates(shapely.line_interpolate_point(edge, where + res))
    t = b - a
    n = np.hypot(t[:, 0], t[:, 1])
    ok = n > 1e-9
    cos = np.abs(t[ok, 0] * frame.u[0] + t[ok, 1] * frame.u[1]) / n[ok]
    cot = cos / np.sqrt(np.maximum(1.0 - cos**2, 1e-12))
    return float(0.5 * 0.5 * spacing_m * np.minimum(cot, 4.0).sum())


def lay_estimate(lines: list[list[Stretch]], spacing_m: float) -> float:
    """The cheap estimate of a direction's route, metres: its stretches' length plus 1.5 S for each (its turn or transit)."""
    sts = [st for line in lines for st in line]
    return sum(st.t1 - st.t0 for st in sts) + 1.5 * spacing_m * len(sts)


def _stretch_pieces(lines: list[list[Stretch]], frame: Frame) -> list[_Piece]:
    out = []
    for line in lines:
        for st in line:
            fwd = (("lane", st, st.points(frame, True)),)
            back = (("lane", st, st.points(frame, False)),)
            out.append(_Piece(entries=(st.end(frame, False), st.end(frame, True)), ways=(fwd, back)))
    return out


def _cell_pieces(cells: list[Cell], frame: Frame) -> list[_Piece]:
    out = []
    for cell in cells:
        corners = cell.corners(frame)
        n = 2 if cell.lanes == 1 else 4
        ways = []
        for c in range(n):
            parts = cell.sweep(frame, from_last=c >= 2, at_t1=c % 2 == 1)
            ways.append(tuple((kind, cell.stretches[i] if kind == "lane" else None, pts) for kind, i, pts in parts))
        out.append(_Piece(entries=corners[:n], ways=tuple(ways)))
    return out


#: A round that adds at most this share of the tour's pieces extends the tour (:func:`_order`);
#: more (the first gap round, often), and it is solved afresh.
EXTEND_SHARE = 0.25
#: Below this many pieces LKH takes a tenth to a third of a second a tour: a round then also solves
#: afresh and keeps the shorter tour (:func:`_order`).
EXTEND_MIN_PIECES = 300


def _order(pieces: list[_Piece], finder: PathFinder, start: XY | None, previous: _Order | None = None) -> tuple[_Order, float | None]:
    """The tour: the pieces in order and the way each is sailed; and its estimated transit length, metres.

    Solved afresh (:func:`usvplan.order.best_tour`), or, where the pieces
    are those of ``previous`` (a tour of the first of them, in its own
    indices) with at most :data:`EXTEND_SHARE` more, or fewer, extended
    from ``previous`` (:func:`usvplan.order.extend`), and below
    :data:`EXTEND_MIN_PIECES` pieces solved afresh too, the shorter kept.
    On the skerry's later rounds (360 to 510 pieces) LKH afresh finds
    transits 1.3 to 3.6 % shorter, for 5 to 30 times the time; on smaller
    tours it costs little, and is shorter or longer by up to 8 %
    (``docs/benchmarks.md``).
    """
    ends: list[XY] = []
    variants = []
    for piece in pieces:
        pairs = []
        for way in piece.ways:
            first, last = way[0][2][0], way[-1][2][-1]
            pairs.append((len(ends), len(ends) + 1))
            ends += [(float(first[0]), float(first[1])), (float(last[0]), float(last[1]))]
        variants.append(tuple(pairs))
    start_index = None
    if start is not None and finder.grid.free_at(*start):
        start_index = len(ends)
        ends.append(start)
    cost = geodesic_distances(finder, ends)
    found = _solved(TourProblem(cost=cost, variants=tuple(variants), start=start_index), previous)
    return list(found.order), float(found.cost) if math.isfinite(found.cost) else None


def _solved(problem: TourProblem, previous: _Order | None) -> Tour:
    """The tour of :func:`_order`: afresh, extended from ``previous``, or the shorter of the two."""
    n = len(problem.variants)
    if previous is None or n - len(previous) > EXTEND_SHARE * len(previous):
        return best_tour(problem)
    extended = extend(problem, previous)
    if n >= EXTEND_MIN_PIECES:
        return extended
    fresh = best_tour(problem)
    return fresh if fresh.cost < extended.cost else extended


def _parts(
    pieces: list[_Piece], order: list[tuple[int, int]], finder: PathFinder, start: XY | None, cut_m: float | None = None
) -> list[Part]:
    """The tour as route parts: lanes and gap points, joined by the shortest ways through the water
    (lanes cut back where a way turns back along them: :func:`_cut_turn_backs`)."""
    parts: list[Part] = []
    pos = start
    for k, v in order:
        for kind, st, pts in pieces[k].ways[v]:
            here = (float(pts[0, 0]), float(pts[0, 1]))
            if pos is not None and kind != "turn":
                parts.append(Part("way", _way_points(finder, pos, here), way_kind="fill" if kind == "gap" else "transit"))
            if kind == "gap":
                parts.append(Part("point", pts))
            elif kind == "lane":
                parts.append(Part("lane", pts, stretch=st))
            else:
                parts.append(Part("way", pts, way_kind="turn"))
            pos = (float(pts[-1, 0]), float(pts[-1, 1]))
    return _cut_turn_backs(parts, finder.grid, None if cut_m is None else CUT_RADII * cut_m)


def _cut_turn_backs(parts: list[Part], grid: FollowGrid, max_m: float | None) -> list[Part]:
    """The parts with each lane cut back to where a way next to it turns back along it, by up to ``max_m``.

    A lane runs to the edge of the navigable water; the shortest way on from
    its end often first heads back along it, round a point of the coast.
    Sailed as planned, that is a reversal a few metres long that no vehicle
    of the turning radius can make: it loops, and a vehicle following the
    waypoints cuts the loop towards the coast. Where the way's first leg
    (or, into a lane, its last) turns back by more than 120 degrees, the
    lane ends (or begins) level with that leg's far end instead, if the
    cut is at most ``max_m`` (:data:`CUT_RADII` turning radii: a way that
    comes along the coast level with the lane's end, one radius or a little
    more from it, still loops there) and the new leg is clear. The lane's
    band loses at most that much, beside water the way searches.
    ``None``: no cut (a vehicle that turns on the spot).
    """
    if max_m is None:
        return parts
    for k, part in enumerate(parts):
        if part.kind != "way":
            continue
        if k > 0 and parts[k - 1].kind == "lane":
            cut = _cut_tail(parts[k - 1].points, part.points, grid, max_m)
            if cut is not None:
                parts[k - 1].points, part.points = cut
        if k + 1 < len(parts) and parts[k + 1].kind == "lane":
            cut = _cut_tail(parts[k + 1].points[::-1], part.points[::-1], grid, max_m)
            if cut is not None:
                parts[k + 1].points, part.points = cut[0][::-1].copy(), cut[1][::-1].copy()
    return parts


#: Lanes are cut back by up to this many turning radii where a way turns back along them (:func:`_cut_turn_backs`).
CUT_RADII = 1.5
#: A way's first leg turns back along the lane when the cosine of its angle with the lane is below this (120 degrees).
TURN_BACK_COS = -0.5


def _cut_tail(lane: Points, way: Points, grid: FollowGrid, max_m: float) -> tuple[Points, Points] | None:
    """The lane cut back level with a turning point of the way near its end, and the way from there; ``None``: no cut.

    ``way`` starts at the lane's end. The turning point is the way's last
    vertex within twice ``max_m`` of the lane's end that lies back along
    the lane (:data:`TURN_BACK_COS`), level with a point of its last
    segment at most ``max_m`` back, and in sight of that point (a grid way
    can start with a jog of a cell).
    """
    if len(lane) < 2 or len(way) < 2:
        return None
    end = lane[-1]
    seg = end - lane[-2]
    seg_len = float(np.hypot(*seg))
    if seg_len < 1e-6:
        return None
    u = seg / seg_len
    for j in range(len(way) - 1, 0, -1):
        w = way[j]
        out_len = math.dist(end, w)
        if out_len > 2.0 * max_m or out_len < 1e-6:
            continue
        back = -float((w - end) @ u)
        if back < -TURN_BACK_COS * out_len or back > min(max_m, seg_len - 1e-3):
            continue
        q = end - back * u
        if grid.clear((float(q[0]), float(q[1])), (float(w[0]), float(w[1]))):
            rest = way[j:] if math.dist(q, w) > 1e-6 else way[j + 1 :]
            return np.vstack([lane[:-1], q]), np.vstack([q, rest])
    return None


def _way_points(finder: PathFinder, a: XY, b: XY) -> Points:
    """The shortest way from ``a`` to ``b`` (straight when there is none: the sensor finds out)."""
    way = finder.long_path(a, b) if math.dist(a, b) > 1e-9 else None
    return way if way is not None else np.array([a, b], dtype=np.float64)


def _legs(parts: list[Part], frame: Frame, spacing_m: float) -> tuple[list[Lane], list[Leg], int]:
    """The lanes in sailing order, the legs (lanes, detours, turns, transits, fills) and the number of boustrophedon blocks.

    A way between lanes on neighbouring lines, no longer than 1.5 S, is a
    turn; the lanes it joins are in one block.
    """
    lanes: list[Lane] = []
    legs: list[Leg] = []
    blocks = 0
    prev: Stretch | None = None
    for k, part in enumerate(parts):
        if part.kind == "lane":
            st = part.stretch
            assert st is not None
            joined = k > 0 and parts[k - 1].kind == "way" and parts[k - 1].way_kind == "turn"
            blocks += 0 if joined and blocks else 1
            lanes.append(_lane(len(lanes) + 1, st, part.points, frame))
            _lane_legs(legs, part.points, frame, lane=len(lanes), cell=blocks)
            prev = st
        elif part.kind == "way":
            nxt = parts[k + 1] if k + 1 < len(parts) else None
            if part.way_kind == "transit" and prev is not None and nxt is not None and nxt.kind == "lane":
                assert nxt.stretch is not None
                if abs(prev.line - nxt.stretch.line) == 1 and length(part.points) <= 1.5 * spacing_m:
                    part.way_kind = "turn"
            _polyline_legs(legs, part.points, part.way_kind, cell=max(blocks, 1))
    return lanes, legs, blocks


def _gap_pieces(
    world: GridWorld, cov: Coverage, meter: CoverageMeter, parts: list[Part], start: XY | None, turn: Mask | None = None
) -> list[_Piece]:
    """Points to visit in the missed patches the legs leave (each a piece of the tour, sailed to and on from).

    The legs' footprint is measured on the grid (:class:`usvplan.coverage.CoverageMeter`)
    against the water the vehicle can reach from the navigable water, and
    the missed patches get gap-filling points (:func:`usvplan.fill.gap_targets`,
    offshore: a patch one point can search is visited from as far off the
    coast as that allows). Ordered with the lanes, a row of them along a coast is sailed as a pass
    along it, each joined to its neighbours by the shortest way.
    """
    if not cov.missed_count:
        return []
    first = start if start is not None else (float(parts[0].points[0, 0]), float(parts[0].points[0, 1]))
    # ``turn`` lies in the navigable water (:func:`usvplan.grid.dilate.turnable`).
    reach = world.navigable if turn is None else turn
    targets = gap_targets(world, reach, cov.patches, meter.radius_m, meter.min_missed_m2, first, offshore=True)
    return [_Piece(entries=(p,), ways=((("gap", None, np.array([p], dtype=np.float64)),),)) for p in targets]


def _lane(number: int, st: Stretch, pts: Points, frame: Frame) -> Lane:
    a = (float(pts[0, 0]), float(pts[0, 1]))
    b = (float(pts[-1, 0]), float(pts[-1, 1]))
    return Lane(number=number, line=st.line, offset_m=st.s - frame.s_min, start=a, end=b, clipped_start=a, clipped_end=b)


def _along(frame: Frame, leg: Leg) -> bool:
    """Whether a leg runs along +u."""
    return (leg.end[0] - leg.start[0]) * frame.u[0] + (leg.end[1] - leg.start[1]) * frame.u[1] >= 0.0


def _lane_legs(legs: list[Leg], pts: Points, frame: Frame, lane: int, cell: int) -> None:
    """A lane's legs: straight along its line, ``detour`` where it goes round what lies across it."""
    d = (pts[:, 0] - pts[0, 0]) * frame.n[0] + (pts[:, 1] - pts[0, 1]) * frame.n[1]
    on_line = np.abs(d) < 1e-6
    for a, b, la, lb in zip(pts[:-1], pts[1:], on_line[:-1], on_line[1:]):
        kind: LegKind = "lane" if la and lb else "detour"
        legs.append(Leg(kind=kind, start=(float(a[0]), float(a[1])), end=(float(b[0]), float(b[1])), lane=lane, cell=cell))


def _polyline_legs(legs: list[Leg], pts: Points, kind: LegKind, cell: int | None) -> None:
    for a, b in zip(pts[:-1], pts[1:]):
        if float(np.hypot(*(b - a))) > 1e-9:
            legs.append(Leg(kind=kind, start=(float(a[0]), float(a[1])), end=(float(b[0]), float(b[1])), cell=cell))


