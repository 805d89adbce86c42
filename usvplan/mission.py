"""The mission's typed values: its parameters, the route with its bypasses, and the result.

These are what :mod:`usvplan.pipeline` produces and what the writers of
:mod:`usvplan.io` and the report (:mod:`usvplan.report`) read; nothing here
computes a plan.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from shapely.geometry.base import BaseGeometry

from usvplan.avoid import PLANNERS
from usvplan.coverage import FOOTPRINTS, Coverage, Footprint, footprint_radius
from usvplan.geometry import XY, Points, length
from usvplan.metrics import Clearance, Excursion, Smoothness
from usvplan.params import (
    MAX_DISTANCE_M,
    Vehicle,
    require_at_most,
    require_choice,
    require_non_negative,
    require_positive,
)
from usvplan.sailed import FollowParams, Sailed
from usvplan.sensor import SensorParams
from usvplan.sim import SimResult
from usvplan.smooth import SmoothStats
from usvplan.sweep import SweepParams, SweepPlan
from usvplan.world import GridWorld


@dataclass(frozen=True)
class MissionParams:
    """Everything a mission needs besides the world, validated on construction.

    Attributes
    ----------
    sweep
        Spacing, direction, launch position.
    sensor
        The range sensor.
    vehicle
        Speed and turn rate.
    planner
        Avoider name (``--planner``), one of :data:`usvplan.avoid.PLANNERS`.
    smooth
        Smooth the improved planner's bypasses with Bezier curves.
    fill
        Sail gap-filling legs to missed patches of reachable water.
    footprint
        Coverage footprint: ``swath`` (D/2 either side of the route) or
        ``disk`` (the sensor's range).
    min_missed_m2
        Missed patches smaller than this, square metres, are neither filled
        nor drawn; ``None`` for a quarter of a footprint-wide square.
    turn_radius_m
        Turning radius the smoothing aims for and the report checks,
        metres; ``None`` for the vehicle's (speed over turn rate).
    seed
        Seed for planners that draw random numbers (recorded in the report
        even when unused, so a run can be repeated exactly).
    sweep_width_m
        IAMSAR's sweep width W, metres: coverage is measured on a band W/2
        either side of the route; ``None`` for what the sensor gives.
    turns_on_the_spot
        The vehicle can turn on the spot (twin thrusters): the chart-aware
        layout may end lanes and visit gap points where a U-turn of the
        turning radius does not fit. Otherwise it does not
        (:attr:`layout_sweep`).
    """

    sweep: SweepParams
    sensor: SensorParams = field(default_factory=SensorParams)
    vehicle: Vehicle = field(default_factory=Vehicle)
    planner: str = "improved"
    smooth: bool = True
    fill: bool = True
    footprint: Footprint = "swath"
    min_missed_m2: float | None = None
    turn_radius_m: float | None = None
    seed: int = 0
    sweep_width_m: float | None = None
    turns_on_the_spot: bool = False

    def __post_init__(self) -> None:
        require_choice(self.planner, frozenset(PLANNERS), "planner")
        require_choice(self.footprint, FOOTPRINTS, "footprint")
        if self.min_missed_m2 is not None:
            require_non_negative(self.min_missed_m2, "min_missed_m2")
        if self.turn_radius_m is not None:
            require_positive(self.turn_radius_m, "turn_radius_m")
            require_at_most(self.turn_radius_m, MAX_DISTANCE_M, "turn_radius_m")
        if self.sweep_width_m is not None:
            require_positive(self.sweep_width_m, "sweep_width_m")
            require_at_most(self.sweep_width_m, MAX_DISTANCE_M, "sweep_width_m")

    @property
    def footprint_radius_m(self) -> float:
        """Half the sweep width, metres: the band either side of the route that coverage counts."""
        return footprint_radius(self.footprint, self.sensor.range_m, self.sweep_width_m)

    @property
    def aimed_turn_radius_m(self) -> float:
        """The turning radius in effect, metres: the one asked for, else the vehicle's."""
        return self.turn_radius_m if self.turn_radius_m is not None else self.vehicle.turn_radius_m

    @property
    def layout_sweep(self) -> SweepParams:
        """The sweep's parameters as the layout takes them: the turning radius it leaves room for, unless the vehicle turns on the spot."""
        if self.turns_on_the_spot:
            return dataclasses.replace(self.sweep, turn_radius_m=None)
        return self.sweep if self.sweep.turn_radius_m is not None else dataclasses.replace(self.sweep, turn_radius_m=self.aimed_turn_radius_m)


@dataclass(frozen=True, eq=False)
class Route:
    """A route to sail and where its bypasses are in it.

    Attributes
    ----------
    points
        ``(n, 2)`` metres, local CRS.
    spans
        ``(first, last)`` indices in ``points`` of each bypass.
    """

    points: Points
    spans: tuple[tuple[int, int], ...] = ()

    def extend(self, more: Route) -> Route:
        """This route followed by ``more``, which starts where this one ends."""
        if not len(self.points):
            return more
        offset = len(self.points) - 1
        return Route(
            points=np.vstack([self.points, more.points[1:]]),
            spans=self.spans + tuple((a + offset, b + offset) for a, b in more.spans),
        )

    @property
    def length_m(self) -> float:
        """Length, metres."""
        return length(self.points)

    @property
    def bypass_length_m(self) -> float:
        """Length sailed going round obstacles, metres."""
        return float(sum(length(self.points[a : b + 1]) for a, b in self.spans))

    def span_polylines(self) -> list[Points]:
        """The bypasses with one route point either side (their joins with the track)."""
        p = self.points
        return [p[max(a - 1, 0) : min(b + 2, len(p))] for a, b in self.spans]


@dataclass(frozen=True)
class PathMetrics:
    """Figures of a route.

    Attributes
    ----------
    length_m
        Route length, metres.
    bypass_length_m
        Length sailed going round obstacles, metres.
    hit_points
        Obstacles met (bypasses).
    turns
        Route points with a course change over 30 degrees.
    duration_s
        Time to sail the route at the vehicle's speed, seconds.
    clearance
        Closest approach to a true obstacle.
    outside
        Excursions outside the search area.
    smoothness
        The paper's smoothness figures over the bypasses.
    """

    length_m: float
    bypass_length_m: float
    hit_points: int
    turns: int
    duration_s: float
    clearance: Clearance
    outside: Excursion
    smoothness: Smoothness


@dataclass(frozen=True, eq=False)
class Measured:
    """A route and its figures."""

    route: Route
    metrics: PathMetrics


@dataclass(frozen=True, eq=False)
class GapFill:
    """What gap-filling did.

    Attributes
    ----------
    before
        Coverage before the gap-filling legs, or ``None`` when none were sailed.
    points
        The points sailed to, metres.
    """

    before: Coverage | None = None
    points: Sequence[XY] = ()


@dataclass(frozen=True, eq=False)
class SailedCheck:
    """The route's tight stretches as a vehicle of the turning radius sails them (:mod:`usvplan.sailed`).

    Attributes
    ----------
    follow
        The model vehicle: its radius and look-ahead.
    sailed
        Its tracks there, and how far they stray from the route.
    clearances
        Each track's closest approach to a true obstacle.
    """

    follow: FollowParams
    sailed: Sailed
    clearances: tuple[Clearance, ...]

    @property
    def clearance(self) -> Clearance:
        """The closest any track comes to a true obstacle (``inf`` with none)."""
        return min(self.clearances, key=lambda c: c.min_m, default=Clearance(math.inf, None))

    def nearer(self, distance_m: float) -> list[tuple[Points, Clearance]]:
        """The tracks that come nearer than ``distance_m`` to a true obstacle, each with its clearance."""
        return [(track, c) for track, c in zip(self.sailed.tracks, self.clearances) if c.min_m < distance_m - 1e-6]

    def nearer_than(self, distance_m: float) -> int:
        """How many tracks come nearer than ``distance_m`` to a true obstacle."""
        return len(self.nearer(distance_m))


@dataclass(frozen=True, eq=False)
class Mission:
    """A planned and simulated search.

    Attributes
    ----------
    world
        The chart's grid world.
    params
        The mission parameters.
    plan
        The lanes and legs.
    sim
        The simulated sailing.
    raw, final
        The route before and after smoothing, with their figures (the same
        value when there was no smoothing).
    smoothing
        What smoothing did, or ``None``.
    gpx_route
        The route reduced to turn points for a chartplotter: within a
        quarter cell of the route, never over a cell the vehicle may not
        enter.
    track
        The simulated positions, thinned to a quarter cell, ``(m, 2)`` metres.
    coverage
        Coverage of the final route.
    fill
        What gap-filling did.
    unknown
        Unknown obstacles, metres (empty when none).
    timings_s
        Seconds spent in each stage.
    sailed
        The tight stretches of :attr:`gpx_route` as the vehicle would sail
        them, or ``None`` where the route is not smoothed.
    """

    world: GridWorld
    params: MissionParams
    plan: SweepPlan
    sim: SimResult
    raw: Measured
    final: Measured
    smoothing: SmoothStats | None
    gpx_route: Points
    track: Points
    coverage: Coverage
    fill: GapFill
    unknown: BaseGeometry
    timings_s: dict[str, float]
    sailed: SailedCheck | None = None

    @property
    def route(self) -> Points:
        """The route to sail, ``(n, 2)`` metres: smoothed when smoothing applies."""
        return self.final.route.points

    @property
    def spans(self) -> tuple[tuple[int, int], ...]:
        """``(first, last)`` indices of each bypass in :attr:`route`."""
        return self.final.route.spans

    @property
    def too_near_at_radius(self) -> list[tuple[Points, Clearance]]:
        """The tight stretches a vehicle that cannot turn on the spot would sail nearer an obstacle than the safety distance.

        Each track with its clearance (:attr:`sailed`); none for a vehicle
        that turns on the spot, which does not sail them on a circle. What
        the report warns of and the map marks.
        """
        if self.sailed is None or self.params.turns_on_the_spot:
            return []
        return self.sailed.nearer(self.world.safety_m)

    @property
    def metrics(self) -> PathMetrics:
        """Figures of the route to sail."""
        return self.final.metrics

    @property
    def turn_radius_m(self) -> float:
        """The turning radius aimed for and checked, metres."""
        return self.params.aimed_turn_radius_m
