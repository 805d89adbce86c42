"""Plans as tasks: one area (or sub-area) read, planned and returned, run here, in a process pool or on Dask.

A :class:`PlanTask` holds everything one plan needs (the world to load, the
parameters, the unknown obstacles' file) and nothing else, so it runs the
same in this process, in a worker of a :class:`concurrent.futures.ProcessPoolExecutor`
(``--jobs N``) or on a ``dask.distributed`` cluster (``--scheduler``). The
task reads its own charts, plans, and returns the typed results; files are
written by the caller, once every task is back. Warnings raised in a task
travel back in its :class:`usvplan.report.RunInfo`; an error of the user's
(exit 2) or a planning failure (exit 1) travels back as a
:class:`TaskFailed` with its message, since exceptions with their own
arguments do not all survive pickling.
"""

from __future__ import annotations

import concurrent.futures
import dataclasses
import logging
import multiprocessing
import time
import warnings
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from shapely.geometry import Point

from usvplan.crs import WGS84, grid_bearing_of_true_north, to_crs
from usvplan.errors import (
    FileInputError,
    ParameterError,
    UnknownCoversAreaError,
    UsvplanError,
    UsvplanWarning,
)
from usvplan.forked import share_cores
from usvplan.geometry import XY
from usvplan.io.inputs import LoadedWorld, WorldRequest, load_world
from usvplan.io.vector import read_obstacle_polygons
from usvplan.mission import Mission, MissionParams
from usvplan.pipeline import Progress, plan_mission
from usvplan.report import RunInfo, mission_warnings

#: ``--scheduler`` for a ``LocalCluster`` of ``--jobs`` worker processes.
LOCAL_CLUSTER = "local"


@dataclass(frozen=True)
class PlanTask:
    """One plan to make.

    Attributes
    ----------
    name
        What the plan is for (a vehicle's name, an area's): its results carry it back.
    request
        The world to load.
    params
        The mission's parameters (launch position and true north are
        placed on the loaded world).
    unknown
        File of obstacles on no chart, or ``None``.
    start_lonlat
        Launch position, WGS 84 degrees, or ``None``.
    """

    name: str
    request: WorldRequest
    params: MissionParams
    unknown: Path | None = None
    start_lonlat: XY | None = None


@dataclass(frozen=True, eq=False)
class PlanOutcome:
    """A plan made: the loaded world, the mission, what the report says of its inputs, its seconds."""

    name: str
    loaded: LoadedWorld
    mission: Mission
    info: RunInfo
    seconds: float


class TaskFailed(UsvplanError):
    """A task stopped with an error; its message and exit code, brought back from the worker."""

    def __init__(self, message: str, exit_code: int) -> None:
        super().__init__(message)
        self.exit_code = exit_code

    def __reduce__(self) -> tuple[type[TaskFailed], tuple[str, int]]:
        return (TaskFailed, (str(self), self.exit_code))


def placed(params: MissionParams, loaded: LoadedWorld, start_lonlat: XY | None) -> MissionParams:
    """The parameters with the launch position and true north on the loaded world's grid."""
    start_xy: XY | None = None
    if start_lonlat is not None:
        p = to_crs(Point(*start_lonlat), WGS84, loaded.crs)
        start_xy = (p.x, p.y)
    c = loaded.area_input.lonlat().centroid
    sweep = dataclasses.replace(params.sweep, start=start_xy, grid_north_deg=grid_bearing_of_true_north(loaded.crs, c.x, c.y))
    return dataclasses.replace(params, sweep=sweep)


def plan_one(task: PlanTask, progress: Progress | None = None) -> PlanOutcome:
    """Load the task's world and plan its mission; the warnings raised on the way go into its :class:`RunInfo`."""
    t0 = time.perf_counter()
    with recorded_warnings() as notes:
        loaded = load_world(task.request)
        load_s = time.perf_counter() - t0
        req = task.request
        unknown_geom = (
            read_obstacle_polygons(task.unknown, loaded.crs, loaded.spec.bounds, req.chart_options.enc.hazard_radius_m)
            if task.unknown is not None
            else None
        )
        params = placed(task.params, loaded, task.start_lonlat)
        try:
            mission = plan_mission(loaded.world, loaded.area_local, params, unknown_geom, progress=progress)
        except UnknownCoversAreaError as exc:
            raise FileInputError(str(task.unknown), f"these obstacles {exc}") from None
    info = RunInfo(
        area=loaded.area_input.source,
        charts=req.charts,
        unknown=None if task.unknown is None else str(task.unknown),
        crs=loaded.crs,
        chart_descriptions=tuple(f"{ch.source}: {ch.description}" for ch in loaded.charts) + loaded.notes,
        warnings=tuple(notes) + loaded.warnings() + mission_warnings(mission),
        load_s=load_s,
    )
    return PlanOutcome(task.name, loaded, mission, info, time.perf_counter() - t0)


def _plan_in_worker(task: PlanTask) -> PlanOutcome | TaskFailed:
    """:func:`plan_one`, the user's errors and planning failures returned as :class:`TaskFailed` values."""
    try:
        return plan_one(task)
    except UsvplanError as exc:
        return TaskFailed(f"{task.name}: {exc}", exc.exit_code)


@contextmanager
def recorded_warnings() -> Iterator[list[str]]:
    """Collect the :class:`UsvplanWarning` messages raised in the body (printed later, and reported)."""
    notes: list[str] = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", UsvplanWarning)
        try:
            yield notes
        finally:
            notes.extend(str(w.message) for w in caught)


def run_tasks(tasks: Sequence[PlanTask], jobs: int = 1, scheduler: str | None = None) -> list[PlanOutcome]:
    """Run the tasks and return their outcomes in the tasks' order; the first failure raised (see :func:`run_each`)."""
    done = run_each(tasks, jobs, scheduler)
    for d in done:
        if isinstance(d, TaskFailed):
            raise d
    return [d for d in done if isinstance(d, PlanOutcome)]


def run_each(tasks: Sequence[PlanTask], jobs: int = 1, scheduler: str | None = None) -> list[PlanOutcome | TaskFailed]:
    """Run the tasks; each one's outcome, or its failure, in the tasks' order (see :func:`each_outcome`)."""
    return list(each_outcome(tasks, jobs, scheduler))


def each_outcome(tasks: Sequence[PlanTask], jobs: int = 1, scheduler: str | None = None) -> Iterator[PlanOutcome | TaskFailed]:
    """Run the tasks and yield each one's outcome, or its failure, in the tasks' order, as soon as it and those before are done.

    A caller that writes each outcome and lets it go holds one plan at a
    time (beside the ones the workers hold), not all of them.

    Parameters
    ----------
    tasks
        The plans to make (independent: nothing is shared but their inputs).
    jobs
        Worker processes: 1 runs the tasks one after the other in this
        process (no pool); more runs a process pool of that many workers,
        or a ``LocalCluster`` of that many with ``scheduler="local"``.
    scheduler
        ``None`` for this machine; ``"local"`` for a Dask ``LocalCluster``;
        else the address of a running Dask scheduler (``tcp://host:8786``).
    """
    if scheduler is not None:
        yield from _on_dask(tasks, jobs, scheduler)
        return
    if jobs <= 1 or len(tasks) <= 1:
        for t in tasks:
            yield _plan_in_worker(t)
        return
    # forkserver: workers forked from a clean server process, never from
    # this one and its threads (a status spinner, GEOS's buffering threads).
    ctx = multiprocessing.get_context("forkserver")
    workers = min(jobs, len(tasks))
    with concurrent.futures.ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=share_cores, initargs=(workers,)) as pool:
        yield from pool.map(_plan_in_worker, tasks)


def _on_dask(tasks: Sequence[PlanTask], jobs: int, scheduler: str) -> Iterator[PlanOutcome | TaskFailed]:
    """The tasks on a Dask cluster: Dask schedules, retries lost workers' tasks and spills; we only map and gather."""
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise ParameterError("scheduler", "needs dask.distributed, not installed here: pip install 'usvplan[dask]'") from None
    keys = [f"usvplan-plan-{k}-{t.name}" for k, t in enumerate(tasks)]
    if scheduler == LOCAL_CLUSTER:
        with LocalCluster(n_workers=max(1, jobs), threads_per_worker=1, processes=True, dashboard_address=None,
                          silence_logs=logging.ERROR) as cluster, Client(cluster) as client:
            yield from _gathered(client, tasks, keys)
        return
    try:
        client = Client(scheduler, timeout="10s")
    except (OSError, TimeoutError, ValueError) as exc:
        raise ParameterError("scheduler", f"cannot reach a Dask scheduler at {scheduler!r}: {exc}") from None
    with client:
        yield from _gathered(client, tasks, keys)


def _gathered(client: Any, tasks: Sequence[PlanTask], keys: list[str]) -> Iterator[PlanOutcome | TaskFailed]:
    """Each future's result in the tasks' order, released once taken."""
    for future in client.map(_plan_in_worker, tasks, key=keys, pure=False):
        yield future.result()
        future.release()
