"""Planners side by side on one world: ``usvplan compare``'s core (no I/O).

Every planner sails the same global plan (the same lanes, the same order)
on the same world with the same sensor; only the avoider differs. What is
compared is what the paper compares (tables 3 and 5, and section 4.3 where
area coverage is the first criterion): obstacles met, path and bypass
length, running time, coverage, clearance, the spread of point and course
angles, the sharpest corner, and whether the plan was sailed to its end.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from shapely.geometry.base import BaseGeometry

from usvplan.avoid import PLANNERS
from usvplan.errors import ParameterError
from usvplan.mission import Mission, MissionParams
from usvplan.pipeline import plan_mission, sail_line
from usvplan.scenarios import PaperWorld
from usvplan.sweep.base import SweepPlan
from usvplan.world import GridWorld

#: The planners ``compare`` runs unless told otherwise: the paper's three and its baselines.
DEFAULT_PLANNERS = ("improved", "expanded", "traditional", "bug2", "apf", "rrt")


@dataclass(frozen=True, eq=False)
class PlannerRun:
    """One planner's mission and the seconds it took (global plan to metrics)."""

    planner: str
    mission: Mission
    seconds: float


@dataclass(frozen=True)
class Row:
    """One planner's figures.

    Attributes
    ----------
    planner
        ``--planner`` name.
    hit_points
        Obstacles met.
    length_m, bypass_length_m
        Route length and the part of it going round obstacles, metres.
    seconds
        Running time of the whole mission, seconds.
    coverage_pct
        Water searched, percent of the water to search.
    min_clearance_m
        Closest approach to an obstacle, metres.
    point_angle_std_deg, course_angle_std_deg
        The paper's spreads of point and course angles over the bypasses, degrees.
    sharpest_corner_deg
        The smallest corner angle of the bypasses (180 is straight on), degrees.
    completed
        Every leg sailed and every obstacle left on the way on.
    failures
        What went wrong where not completed ("2 bypasses: budget").
    """

    planner: str
    hit_points: int
    length_m: float
    bypass_length_m: float
    seconds: float
    coverage_pct: float
    min_clearance_m: float
    point_angle_std_deg: float
    course_angle_std_deg: float
    sharpest_corner_deg: float
    completed: bool
    failures: str


def check_planners(names: Sequence[str]) -> tuple[str, ...]:
    """The planners asked for, checked against the registry (duplicates dropped, order kept)."""
    out: list[str] = []
    for name in names:
        if name not in PLANNERS:
            raise ParameterError("planners", f"{name!r} is not a planner; choose from {','.join(sorted(PLANNERS))}")
        if name not in out:
            out.append(name)
    if not out:
        raise ParameterError("planners", "must name at least one planner")
    return tuple(out)


def compare(
    world: GridWorld,
    area: BaseGeometry,
    params: MissionParams,
    planners: Sequence[str],
    unknown: BaseGeometry | None = None,
    plan: SweepPlan | None = None,
    clock: Callable[[], float] = time.perf_counter,
) -> list[PlannerRun]:
    """Plan and sail the same mission with each planner.

    The first planner's global plan (lanes, order) is laid once and given
    to the others, so that only the avoider differs.
    """
    runs: list[PlannerRun] = []
    shared = plan
    for name in check_planners(planners):
        t0 = clock()
        m = plan_mission(world, area, dataclasses.replace(params, planner=name), unknown, plan=shared)
        runs.append(PlannerRun(name, m, clock() - t0))
        shared = m.plan
    return runs


def compare_line(pw: PaperWorld, planners: Sequence[str], repeats: int = 1,
                 clock: Callable[[], float] = time.perf_counter) -> list[PlannerRun]:
    """The paper's section 4.1 set-up: each planner sails the world's one M-line; time the median of ``repeats``."""
    runs = []
    for name in check_planners(planners):
        times, m = [], None
        for _ in range(max(1, repeats)):
            t0 = clock()
            m = sail_line(pw.world, pw.start, pw.end, pw.params(name))
            times.append(clock() - t0)
        assert m is not None
        runs.append(PlannerRun(name, m, sorted(times)[len(times) // 2]))
    return runs


def row_of(run: PlannerRun) -> Row:
    """The figures of one run."""
    m = run.mission
    mt = m.metrics
    sm = mt.smoothness
    bad_legs = [leg for leg in m.sim.legs if leg.status != "sailed"]
    bad_bypasses = [e.bypass.outcome for e in m.sim.bypasses if e.bypass.outcome != "left"]
    failures = []
    if bad_bypasses:
        kinds = sorted(set(bad_bypasses))
        failures.append(f"{len(bad_bypasses)} bypass{'es' if len(bad_bypasses) > 1 else ''}: {', '.join(kinds)}")
    if bad_legs:
        failures.append(f"{len(bad_legs)} leg{'s' if len(bad_legs) > 1 else ''} not sailed whole")
    return Row(
        planner=run.planner,
        hit_points=mt.hit_points,
        length_m=mt.length_m,
        bypass_length_m=mt.bypass_length_m,
        seconds=run.seconds,
        coverage_pct=m.coverage.percent,
        min_clearance_m=mt.clearance.min_m,
        point_angle_std_deg=sm.point_angle_std_deg,
        course_angle_std_deg=sm.course_angle_std_deg,
        sharpest_corner_deg=sm.corner_angle_min_deg if sm.points else math.nan,
        completed=not failures,
        failures="; ".join(failures),
    )
