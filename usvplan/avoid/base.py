"""What every avoider shares: the protocol, its context and its result.

An avoider is called by the simulation (:mod:`usvplan.sim`) when the vehicle,
sailing an M-line, meets an obstacle: the :class:`~usvplan.grid.follow.Hit`.
It returns a :class:`Bypass`, the path round the obstacle to the point where
the vehicle rejoins the M-line (the leave point), or the reason it could not.
The wall follower the avoiders sail with is shared with the other stages in
:mod:`usvplan.grid.follow`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal, Protocol

from usvplan.geometry import XY, path_length
from usvplan.grid.follow import FollowGrid, Hit, Outcome
from usvplan.sensor import RangeSensor


@dataclass(frozen=True)
class Bypass:
    """The way round an obstacle.

    Attributes
    ----------
    path
        Points from the hit point to the leave point (both included), metres.
    leave
        Where the vehicle rejoins the M-line, or ``None`` when it did not.
    outcome
        ``"left"`` (rejoined), ``"unreachable"`` (went right round without
        a way on: the goal is cut off), ``"budget"`` (stopped by the step
        budget), ``"trapped"`` (no free neighbour at all).
    mode
        How the bypass was decided: ``"bug2"`` or the paper's mode ``"1"``,
        ``"2"``, ``"3"``.
    side
        ``"port"`` (obstacle to starboard, the vehicle turns left) or
        ``"starboard"``.
    l_r_m, l_l_m
        Border lengths the sensor measured to starboard and to port at the
        hit point, metres (``inf``: the border runs out of range), or
        ``None`` where the avoider does not measure them.
    steps
        Follower iterations used.
    notes
        Remarks for the report.
    resume
        Where the vehicle takes up the M-line again when that is past the
        leave point (the improved planner turns onto the track along it).
    violations
        Turns sharper than the vehicle's turn rate allows, where no way
        within it was clear.
    turn_points
        The path is already the turn points to sail (not cell steps to
        simplify).
    """

    path: list[XY]
    leave: XY | None
    outcome: Outcome
    mode: str
    side: Literal["port", "starboard"]
    l_r_m: float | None = None
    l_l_m: float | None = None
    steps: int = 0
    notes: tuple[str, ...] = field(default=())
    resume: XY | None = None
    violations: int = 0
    turn_points: bool = False

    @property
    def resume_at(self) -> XY | None:
        """Where the straight run along the M-line resumes (the path's end)."""
        return self.resume if self.resume is not None else self.leave

    @property
    def length_m(self) -> float:
        """Length of the bypass path, metres."""
        return path_length(self.path)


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
    seed
        The mission's seed (``--seed``), for avoiders that draw random
        numbers (``apf``, ``rrt``); each draws from a generator seeded with
        it and the hit, so a bypass does not depend on the ones before it.
    """

    sensor: RangeSensor
    spacing_m: float
    safety_m: float = 0.0
    turn_radius_m: float = 0.0
    patience: float = 3.0
    seed: int = 0


class Avoider(Protocol):
    """A way of going round obstacles: one module per avoider in :mod:`usvplan.avoid`."""

    @property
    def name(self) -> str:
        """The planner's name (``--planner``)."""
        ...

    @property
    def clearance(self) -> Literal["contact", "safe"]:
        """Which free mask the vehicle follows: ``"contact"`` (a point vehicle on
        the true free water) or ``"safe"`` (keeping the safety distance)."""
        ...

    def bypass(self, hit: Hit, grid: FollowGrid, budget: int) -> Bypass:
        """Go round the obstacle met at ``hit`` within ``budget`` follower steps."""
        ...
