"""Values the search patterns produce."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal

from usvplan.geometry import XY
from usvplan.params import (
    MAX_DISTANCE_M,
    require_at_most,
    require_choice,
    require_finite,
    require_positive,
)

Layout = Literal["cells", "lanes"]
#: The layouts a sweep can take (``--sweep``).
LAYOUTS: tuple[Layout, ...] = ("cells", "lanes")

#: What a leg is for: a lane, a planned way round what lies across it, a turn to the next lane, a transit, a visit to water the lanes miss.
LegKind = Literal["lane", "detour", "turn", "transit", "fill"]


def default_spacing(sensor_range_m: float) -> float:
    """Track spacing for a sensor of range R, metres: R sqrt(2), the side of its inner square (the paper's figure 6)."""
    return sensor_range_m * math.sqrt(2.0)


@dataclass(frozen=True)
class SweepParams:
    """Parameters of a parallel track search.

    Attributes
    ----------
    spacing_m
        Track spacing S, metres: the width of the sensor's inner square
        (S = R * sqrt(2) for a sensor of range R, the paper's section 3.1).
    angle_deg
        Track direction in degrees true (clockwise from north, as a course);
        ``None`` for the direction needing the fewest tracks.
    start
        Launch position, metres (local CRS): the commence search point is the
        lane end nearest to it. ``None`` for a corner of the pattern.
    grid_north_deg
        Bearing of true north on the local grid, degrees (the meridian
        convergence at the area): a true course C is grid bearing C + this.
    bridge_factor
        With whole-area lanes: a charted obstacle across a lane stays in the
        lane (the vehicle goes round it) when going round it on the chart
        costs at most this many times the crossing plus two spacings;
        otherwise the lane is split there and its parts are sailed as
        separate lanes.
    layout
        ``"cells"`` (the default): the chart-aware layout, lanes laid cell by
        cell in the navigable water and ordered as a tour
        (:mod:`usvplan.sweep.layout`); ``"lanes"``: whole-area lanes, every
        charted obstacle across them met by the sensor (the paper's set-up,
        :mod:`usvplan.sweep.parallel`).
    turn_radius_m
        With the chart-aware layout: the vehicle's turning radius, metres.
        Lanes end, and gap-filling points lie, only where a U-turn of it
        fits in the navigable water (:func:`usvplan.grid.dilate.turnable`).
        ``None``: anywhere (a vehicle that turns on the spot).
    """

    spacing_m: float
    angle_deg: float | None = None
    start: XY | None = None
    grid_north_deg: float = 0.0
    bridge_factor: float = 3.0
    layout: Layout = "cells"
    turn_radius_m: float | None = None

    def __post_init__(self) -> None:
        require_positive(self.spacing_m, "spacing_m")
        require_at_most(self.spacing_m, MAX_DISTANCE_M, "spacing_m")
        require_positive(self.bridge_factor, "bridge_factor")
        require_choice(self.layout, LAYOUTS, "layout")
        if self.turn_radius_m is not None:
            require_positive(self.turn_radius_m, "turn_radius_m")
        if self.angle_deg is not None:
            require_finite(self.angle_deg, "angle_deg")
        require_finite(self.grid_north_deg, "grid_north_deg")
        if self.start is not None:
            require_finite(self.start[0], "start")
            require_finite(self.start[1], "start")


@dataclass(frozen=True)
class Lane:
    """One track of the pattern.

    Attributes
    ----------
    number
        1-based number in sailing order; skipped lanes come after the
        sailed ones, in order across the pattern.
    line
        1-based number of the lane's line across the pattern (a line split
        by land gives several lanes).
    offset_m
        Distance of the lane's line from the first side of the pattern,
        metres, across the tracks.
    start, end
        Ends in sailing direction, metres, after trimming to navigable water
        (``None`` when skipped).
    clipped_start, clipped_end
        Ends of the lane's line clipped to the search area, before trimming.
    skipped
        Why the lane is not sailed, or ``None``.
    """

    number: int
    line: int
    offset_m: float
    start: XY | None
    end: XY | None
    clipped_start: XY
    clipped_end: XY
    skipped: str | None = None

    @property
    def length_m(self) -> float:
        """Trimmed length, metres (0 when skipped)."""
        if self.start is None or self.end is None:
            return 0.0
        return math.dist(self.start, self.end)


@dataclass(frozen=True)
class Leg:
    """A straight M-line the vehicle sails (see :data:`LegKind`).

    Attributes
    ----------
    kind
        What it is for.
    start, end
        Its ends, metres.
    lane
        The lane it sails (or goes round an islet on), or ``None``.
    cell
        The cell it belongs to (chart-aware layout), or ``None``.
    """

    kind: LegKind
    start: XY
    end: XY
    lane: int | None = None
    cell: int | None = None


@dataclass(frozen=True)
class SweepPlan:
    """An ordered search pattern.

    Attributes
    ----------
    lanes
        Every lane in sailing order, skipped ones last.
    legs
        The legs to sail: lanes that are not skipped, joined by transits.
    bearing_deg
        Track direction of the first lane, degrees true.
    grid_bearing_deg
        The same on the local grid, degrees clockwise from grid north.
    spacing_m
        Track spacing S, metres.
    csp
        Commence search point, metres.
    bridged, split
        Charted obstacles across lanes kept in the lane (gone round: by the
        avoider with whole-area lanes, by a planned detour with cells) and
        those where the lane was split.
    layout
        The layout that made it.
    cells
        Cells of the chart-aware layout (0 with whole-area lanes).
    tour_estimate_m
        The tour solver's estimate of the transits between cells, metres.
    planned_coverage_pct
        The coverage the chart-aware layout expects of itself, percent
        (measured on its own legs), or ``None``.
    narrow_m2
        The water to search that lies beyond the footprint of everywhere the
        vehicle can turn back (up channels too narrow for a U-turn of its
        turning radius: :attr:`SweepParams.turn_radius_m`), square metres:
        the route searches it only where it passes through.
    left_out
        Gap points and short lanes the chart-aware layout left out, where a
        vehicle of the turning radius would turn back on the spot or come
        nearer an obstacle than the safety distance to make them.
    one_pass
        Laid as one pass through the area that never turns back, ending at
        its far side: for a vehicle that can turn back nowhere in the
        navigable water (everywhere narrower than its U-turn), or in too
        few places for lanes to search as much (:mod:`usvplan.sweep.through`).
    """

    lanes: tuple[Lane, ...]
    legs: tuple[Leg, ...]
    bearing_deg: float
    grid_bearing_deg: float
    spacing_m: float
    csp: XY | None
    bridged: int = 0
    split: int = 0
    layout: Layout = "lanes"
    cells: int = 0
    tour_estimate_m: float | None = None
    planned_coverage_pct: float | None = None
    narrow_m2: float = 0.0
    left_out: int = 0
    one_pass: bool = False

    @classmethod
    def laid(
        cls, lanes: Sequence[Lane], legs: Sequence[Leg], first_grid_bearing_deg: float, params: SweepParams, csp: XY | None,
        **figures: Any,
    ) -> SweepPlan:
        """The plan whose first lane heads ``first_grid_bearing_deg`` (degrees from grid north); its true bearing from ``params``."""
        return cls(
            lanes=tuple(lanes),
            legs=tuple(legs),
            bearing_deg=(first_grid_bearing_deg - params.grid_north_deg) % 360.0,
            grid_bearing_deg=first_grid_bearing_deg,
            spacing_m=params.spacing_m,
            csp=csp,
            **figures,
        )

    def length_by_kind(self) -> dict[str, float]:
        """Planned length of the legs of each kind, metres."""
        out: dict[str, float] = {}
        for leg in self.legs:
            out[leg.kind] = out.get(leg.kind, 0.0) + math.dist(leg.start, leg.end)
        return out

    @property
    def sailed_lanes(self) -> tuple[Lane, ...]:
        """Lanes that are not skipped."""
        return tuple(lane for lane in self.lanes if lane.skipped is None)
