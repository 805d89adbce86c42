"""Values the search patterns produce."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from usvplan.geometry import XY
from usvplan.params import require_finite, require_positive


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
        A charted obstacle across a lane stays in the lane (the vehicle goes
        round it) when going round it on the chart costs at most this many
        times the crossing plus two spacings; otherwise the lane is split
        there and its parts are sailed as separate lanes.
    """

    spacing_m: float
    angle_deg: float | None = None
    start: XY | None = None
    grid_north_deg: float = 0.0
    bridge_factor: float = 3.0

    def __post_init__(self) -> None:
        require_positive(self.spacing_m, "spacing_m")
        require_positive(self.bridge_factor, "bridge_factor")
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
    """A straight M-line the vehicle sails: a lane, or a transit between lanes."""

    kind: Literal["lane", "transit"]
    start: XY
    end: XY
    lane: int | None = None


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
        Charted obstacles across lanes kept in the lane (gone round) and
        those where the lane was split.
    """

    lanes: tuple[Lane, ...]
    legs: tuple[Leg, ...]
    bearing_deg: float
    grid_bearing_deg: float
    spacing_m: float
    csp: XY | None
    bridged: int = 0
    split: int = 0

    @property
    def sailed_lanes(self) -> tuple[Lane, ...]:
        """Lanes that are not skipped."""
        return tuple(lane for lane in self.lanes if lane.skipped is None)
