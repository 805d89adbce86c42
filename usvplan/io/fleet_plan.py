"""A fleet's plan: the area split between the vehicles, each sub-area planned as a task, the fleet measured.

1. The area's world is loaded once at a coarse resolution (at most
   :data:`SPLIT_CELLS` cells): the split needs where the navigable water
   is, not its every cell.
2. :func:`usvplan.fleet.split_water` cuts it into sub-areas of equal
   search time for their vehicles.
3. Each sub-area is a :class:`~usvplan.io.tasks.PlanTask` at the asked
   resolution, in the area's CRS, run by :func:`~usvplan.io.tasks.run_tasks`
   (here, in a process pool, or on Dask).
4. While the slowest vehicle needs more than :data:`REBALANCE_ABOVE` times
   the fastest one's time, the split is made again (at most
   :data:`MAX_ROUNDS` splits in all), each coarse cell's cost scaled by
   its last sub-area's time over the fleet's mean, and the plan with the
   earliest completion is kept.
5. The fleet's coverage is measured again over the union of the routes,
   on every sub-area's own grid.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt
from shapely.geometry.base import BaseGeometry

from usvplan.coverage import sweep_width
from usvplan.crs import WGS84, grid_bearing_of_true_north, to_crs, transformer
from usvplan.fleet import (
    FleetVehicle,
    SplitFrame,
    UnionCoverage,
    assigned,
    cut_off_warnings,
    effort_rate_m2_h,
    fleet_union,
    frame_of,
    reweighted,
    split_water,
    unreachable_water,
    without,
)
from usvplan.geometry import XY, Mask
from usvplan.grid.spec import coarser_to_fit
from usvplan.io.inputs import (
    LoadedWorld,
    WorldRequest,
    land_question,
    load_world,
    local_crs_for,
    read_area_of,
)
from usvplan.io.tasks import PlanOutcome, PlanTask, run_tasks
from usvplan.io.vector import AreaInput
from usvplan.mission import MissionParams
from usvplan.sweep.base import SweepParams
from usvplan.sweep.frame import min_width_bearing

#: Cells of the coarse grid the split is made on.
SPLIT_CELLS = 1_000_000
#: Imbalance (slowest / fastest vehicle) above which the split is made again.
REBALANCE_ABOVE = 1.1
#: Most splits made (the first and its rebalancings).
MAX_ROUNDS = 4


@dataclass(frozen=True)
class FleetJob:
    """A fleet's plan to make.

    Attributes
    ----------
    vehicles
        The fleet.
    requests
        The world each vehicle's plan loads (its margin follows its sensor); the area is the whole one.
    params
        Each vehicle's mission parameters.
    unknown
        File of obstacles on no chart, or ``None``.
    start_lonlat
        Common launch position, WGS 84 degrees: each vehicle's tour begins
        at its sub-area's lane end nearest it.
    jobs, scheduler
        Where the tasks run (:func:`usvplan.io.tasks.run_tasks`).
    rebalance
        Make the split again when the first is out of balance.
    """

    vehicles: tuple[FleetVehicle, ...]
    requests: tuple[WorldRequest, ...]
    params: tuple[MissionParams, ...]
    unknown: Path | None = None
    start_lonlat: XY | None = None
    jobs: int = 1
    scheduler: str | None = None
    rebalance: bool = True


@dataclass(frozen=True, eq=False)
class FleetResult:
    """The fleet's plan.

    Attributes
    ----------
    vehicles
        The fleet.
    parts
        Each vehicle's sub-area, metres (the area's local CRS).
    outcomes
        Each vehicle's plan.
    split_world
        The coarse world the split was made on.
    union
        Coverage of the union of the routes.
    history
        The imbalance of each split made, in order (the first, then each rebalancing).
    bearing_deg
        The cuts' lane direction, grid degrees.
    """

    vehicles: tuple[FleetVehicle, ...]
    parts: tuple[BaseGeometry, ...]
    outcomes: tuple[PlanOutcome, ...]
    split_world: LoadedWorld
    union: UnionCoverage
    history: tuple[float, ...]
    bearing_deg: float

    @property
    def rounds(self) -> int:
        """Splits made."""
        return len(self.history)

    @property
    def first_imbalance(self) -> float:
        """The first split's imbalance."""
        return self.history[0]

    @property
    def durations_s(self) -> list[float]:
        """Each vehicle's search time, seconds."""
        return [o.mission.metrics.duration_s for o in self.outcomes]

    @property
    def completion_s(self) -> float:
        """When the last vehicle is done, seconds after they start."""
        return max(self.durations_s)

    @property
    def imbalance(self) -> float:
        """Longest search time over the shortest."""
        return imbalance(self.durations_s)


def imbalance(durations: Sequence[float]) -> float:
    """Longest over shortest (infinite when one vehicle has nothing to do)."""
    low = min(durations)
    return max(durations) / low if low > 0 else math.inf


def split_world_for(req: WorldRequest) -> LoadedWorld:
    """The whole area's world on a grid of at most :data:`SPLIT_CELLS` cells, in the CRS every sub-area plans in."""
    area_input = read_area_of(req)
    crs = local_crs_for(area_input, req.crs)
    grid = dataclasses.replace(coarser_to_fit(area_input.to(crs), req.grid, crs, SPLIT_CELLS), max_cells=4 * SPLIT_CELLS)
    return load_world(dataclasses.replace(req, area_given=area_input, crs=crs.to_wkt(), grid=grid))


def whole_area_warnings(split: LoadedWorld) -> tuple[str, ...]:
    """What is asked of the whole area split into parts, not of each part: mostly land (the files swapped?),
    water cut off from its sea."""
    return land_question(split) + cut_off_warnings(split.world)


def sub_request(req: WorldRequest, split: LoadedWorld, part: BaseGeometry, label: str) -> WorldRequest:
    """``req`` for a piece of the area (metres, the area's CRS): planned in that CRS, named ``area [label]``."""
    sub = AreaInput(source=f"{split.area_input.source} [{label}]", geometry=to_crs(part, split.crs, WGS84), crs=WGS84)
    return dataclasses.replace(req, area_given=sub, crs=split.crs.to_wkt(), part=True, outer_bounds=split.spec.bounds)


def cut_frame(split: LoadedWorld, sweeps: Sequence[SweepParams]) -> SplitFrame:
    """The frame of the cuts: ``--angle`` (true, turned to the grid at the area's centroid) or the fewest lanes over
    the area; on the lane lattice when every sweep has the same spacing."""
    spacings = {s.spacing_m for s in sweeps}
    lattice = spacings.pop() if len(spacings) == 1 else None
    if sweeps[0].angle_deg is not None:
        c = split.area_input.lonlat().centroid
        bearing = sweeps[0].angle_deg + grid_bearing_of_true_north(split.crs, c.x, c.y)
    else:
        bearing = min_width_bearing(split.area_local, min(s.spacing_m for s in sweeps))
    return frame_of(split.area_local, bearing, lattice)


def plan_fleet(job: FleetJob) -> FleetResult:
    """Split the area, plan every sub-area, rebalance while out of balance, measure the union."""
    split = split_world_for(job.requests[0])
    w = split.world
    water = w.navigable & w.area_mask
    frame = cut_frame(split, [p.sweep for p in job.params])
    weights = [effort_rate_m2_h(v, sweep_width(p.footprint, p.sensor.range_m, p.sweep_width_m)) for v, p in zip(job.vehicles, job.params)]
    cost = np.ones(w.spec.shape)
    parts = _split(job, split, water, weights, frame)
    outcomes = _plan_parts(job, split, parts)
    first = best = imbalance(_hours(outcomes))
    rounds = 1
    history = [first]
    latest = (parts, outcomes)
    while job.rebalance and len(parts) > 1 and best > REBALANCE_ABOVE and rounds < MAX_ROUNDS:
        # Each cell's cost is scaled by how much slower (or faster) than the fleet's mean its sub-area was.
        cost = reweighted(cost, [w.spec.rasterize(p) & water for p in latest[0]], _hours(latest[1]))
        again = _split(job, split, water, weights, frame, cost=cost)
        latest = (again, _plan_parts(job, split, again))
        rounds += 1
        history.append(imbalance(_hours(latest[1])))
        if max(_hours(latest[1])) < max(_hours(outcomes)):
            parts, outcomes = latest
            best = imbalance(_hours(outcomes))
    union = fleet_union(
        [o.mission.world for o in outcomes],
        [o.mission.coverage.covered | o.mission.coverage.missed for o in outcomes],
        [o.mission.route for o in outcomes],
        [o.mission.coverage.radius_m for o in outcomes],
    )
    return FleetResult(job.vehicles, tuple(parts), tuple(outcomes), split, union, tuple(history), frame.grid_bearing_deg)


def _hours(outcomes: Sequence[PlanOutcome]) -> list[float]:
    return [o.mission.metrics.duration_s / 3600.0 for o in outcomes]


def _starts_local(job: FleetJob, split: LoadedWorld) -> list[XY | None]:
    """Each vehicle's launch position in the area's CRS (its own, else the fleet's), or ``None``."""
    to_local = transformer(WGS84, split.crs)
    out: list[XY | None] = []
    for v in job.vehicles:
        ll = v.start_lonlat or job.start_lonlat
        if ll is None:
            out.append(None)
        else:
            x, y = to_local.transform(*ll)
            out.append((float(x), float(y)))
    return out


def _split(
    job: FleetJob, split: LoadedWorld, water: Mask, weights: list[float], frame: SplitFrame, cost: npt.NDArray[np.float64] | None = None
) -> list[BaseGeometry]:
    """The sub-areas, each given to the vehicle of its weight whose launch position is nearest."""
    w = split.world
    parts = without(split_water(water, w.spec, split.area_local, weights, frame, cost=cost), unreachable_water(w))
    order = assigned(parts, weights, [s if v.start_lonlat is not None else None for v, s in zip(job.vehicles, _starts_local(job, split))])
    return [parts[k] for k in order]


def _plan_parts(job: FleetJob, split: LoadedWorld, parts: Sequence[BaseGeometry]) -> list[PlanOutcome]:
    """Every vehicle's sub-area planned, in the area's CRS."""
    tasks = [
        PlanTask(v.name, sub_request(req, split, part, v.name), params, job.unknown, v.start_lonlat or job.start_lonlat)
        for v, req, params, part in zip(job.vehicles, job.requests, job.params, parts)
    ]
    return run_tasks(tasks, job.jobs, job.scheduler)
