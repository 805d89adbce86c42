"""``usvplan plan --vehicles N`` / ``--vehicle NAME:SPEED[:SENSOR]``: the area shared by a fleet.

Parses the fleet, plans it (:func:`usvplan.io.fleet_plan.plan_fleet`),
writes every vehicle's files in a folder of its name and the fleet's own
files beside them, and prints a line per vehicle.
"""

from __future__ import annotations

import os
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from usvplan.cli.messages import Messages, prepare_builtin
from usvplan.cli.options import parse_lonlat
from usvplan.errors import ParameterError
from usvplan.fleet import FleetVehicle, check_fleet
from usvplan.geometry import XY
from usvplan.io.atomic import OutputSet
from usvplan.io.fleet_files import (
    fleet_report,
    fleet_warnings,
    write_fleet_geojson,
    write_fleet_map,
    write_fleet_report,
    write_fleet_report_md,
)
from usvplan.io.fleet_plan import FleetJob, FleetResult, plan_fleet, split_world_for
from usvplan.io.inputs import WorldRequest
from usvplan.io.plan_files import GpxOptions, PlanFiles, write_plan
from usvplan.io.tasks import PlanOutcome
from usvplan.io.tiles import plan_tiled, tile_count, tiled_report, write_tiled
from usvplan.mission import MissionParams
from usvplan.params import require_at_most, require_positive

#: The most worker processes ``--jobs`` starts.
MAX_JOBS = 256


def parse_vehicle(text: str) -> FleetVehicle:
    """``NAME:SPEED_KN[:SENSOR_M][@LON,LAT]`` as a vehicle (``@`` its own launch position)."""
    spec, at, where = text.partition("@")
    start = parse_lonlat(where, "vehicle") if at else None
    parts = spec.split(":")
    if len(parts) not in (2, 3):
        raise ParameterError("vehicle", f"must be NAME:SPEED_KN[:SENSOR_M][@LON,LAT], not {text!r}")
    try:
        speed = float(parts[1])
        sensor = float(parts[2]) if len(parts) == 3 else None
    except ValueError:
        raise ParameterError("vehicle", f"{text!r}: speed and sensor range must be numbers") from None
    return FleetVehicle(name=parts[0], speed_kn=speed, sensor_range_m=sensor, start_lonlat=start)


def fleet_of(count: int, specs: Sequence[str], speed_kn: float) -> tuple[FleetVehicle, ...] | None:
    """The fleet the options ask for, or ``None`` for one vehicle (a plan without a fleet)."""
    if specs and count != 1:
        raise ParameterError("vehicles", "counts a fleet of like vehicles; with --vehicle the fleet is the vehicles named")
    if specs:
        return check_fleet([parse_vehicle(s) for s in specs])
    if count == 1:
        return None
    if count < 1:
        raise ParameterError("vehicles", f"must be 1 or more, not {count}")
    return check_fleet([FleetVehicle(name=f"usv{k}", speed_kn=speed_kn) for k in range(1, count + 1)])


def check_jobs(jobs: int) -> int:
    """``--jobs``: 1 to :data:`MAX_JOBS`; 0 for one per core."""
    if jobs == 0:
        return os.cpu_count() or 1
    if not 1 <= jobs <= MAX_JOBS:
        raise ParameterError("jobs", f"must be from 1 to {MAX_JOBS} (0 for one per core), not {jobs}")
    return jobs


@dataclass(frozen=True)
class FleetOutput:
    """Where and how a fleet's files are written."""

    folder: Path
    files: PlanFiles
    gpx: GpxOptions
    overwrite: bool


def run_fleet(job: FleetJob, out: FleetOutput, say: Messages) -> None:
    """Plan the fleet, write its files, print what it did."""
    t0 = time.perf_counter()
    outputs = OutputSet(overwrite=out.overwrite, create_dirs=True)
    targets = {v.name: out.files.inside(out.folder / v.name).targets(outputs) for v in job.vehicles}
    own = {name: outputs.check(out.folder / name) for name in ("fleet.geojson", "report.json", "report.md")}
    if "map" in out.files.formats:
        own["map.png"] = outputs.check(out.folder / "map.png")
    prepare_builtin(job.requests[0].charts, say)
    with say.status(f"planning {len(job.vehicles)} sub-areas"):
        result = plan_fleet(job)
    for o in result.outcomes:
        for line in o.info.warnings:
            say.warn(f"{o.name}: {line}")
        write_plan(outputs, targets[o.name], out.files.inside(out.folder / o.name), o.mission, o.info, out.gpx,
                   runtime_s=o.seconds)
    report = fleet_report(result, time.perf_counter() - t0)
    with outputs.transaction():
        write_fleet_geojson(outputs.stage(own["fleet.geojson"]), result)
        write_fleet_report(outputs.stage(own["report.json"]), report)
        write_fleet_report_md(outputs.stage(own["report.md"]), report)
        if "map.png" in own:
            write_fleet_map(outputs.stage(own["map.png"]), result, _title(result))
    for w in fleet_warnings(result):
        say.warn(w)
    _summary(result, say)
    for path in own.values():
        say.info(f"wrote {path}")


@dataclass(frozen=True)
class TileJob:
    """An area to plan in tiles: the single plan's request and parameters, where its tiles run, their size."""

    request: WorldRequest
    params: MissionParams
    unknown: Path | None
    start_lonlat: XY | None
    jobs: int
    scheduler: str | None
    tile_km: float | None

    def __post_init__(self) -> None:
        if self.tile_km is not None:
            require_at_most(require_positive(self.tile_km, "tile_km"), 1000.0, "tile_km", unit="km")


@dataclass(frozen=True)
class TiledOutput:
    """Where a tiled plan's files go."""

    folder: Path
    outputs: OutputSet
    files: PlanFiles
    gpx: GpxOptions


def run_tiled(job: TileJob, out: TiledOutput, say: Messages) -> None:
    """Plan the area in tiles, write each tile's folder as it comes and the joined route; print what it did."""
    t0 = time.perf_counter()
    split = split_world_for(job.request)
    count = tile_count(split, job.request, job.tile_km)
    say.info(f"planning the area in {count} tiles (the grid at {job.request.grid.resolution_m:g} m is over --max-cells, or --tile-km)")
    joined = out.outputs

    def write_tile(o: PlanOutcome) -> None:
        files = out.files.inside(out.folder / o.name)
        write_plan(joined, files.targets(joined), files, o.mission, o.info, out.gpx, runtime_s=o.seconds)

    with say.status(f"planning {count} tiles"):
        result = plan_tiled(split, job.request, job.params, count, write_tile, job.unknown, job.start_lonlat, job.jobs, job.scheduler)
    report = tiled_report(result, time.perf_counter() - t0)
    with joined.transaction():
        write_tiled(out.folder, joined, result, report, out.gpx.max_route_points,
                    draw_map="map" in out.files.formats)
    for w in report["warnings"]:
        say.warn(w)
    p = report["path"]
    say.info(
        f"{count} tiles joined: route {p['length_m'] / 1000:.2f} km ({p['duration_s'] / 3600:.2f} h), transits between tiles "
        f"{p['join_length_m'] / 1000:.2f} km, least clearance {p['clearance_min_m']} m, coverage >= {report['coverage']['percent']:.2f} %"
    )


def _title(result: FleetResult) -> str:
    return (
        f"{os.path.basename(result.split_world.area_input.source)}: {len(result.vehicles)} vehicles, "
        f"done after {result.completion_s / 3600:.1f} h, union coverage {result.union.percent:.2f} %"
    )


def _summary(result: FleetResult, say: Messages) -> None:
    for v, o in zip(result.vehicles, result.outcomes):
        m = o.mission
        say.info(
            f"{v.name}: route {m.metrics.length_m / 1000:.2f} km, {m.metrics.duration_s / 3600:.2f} h at {v.speed_kn:g} kn, "
            f"coverage {m.coverage.percent:.2f} % of {m.coverage.reachable_water_m2 / 1e6:.2f} km2"
        )
    say.info(
        f"fleet of {len(result.vehicles)}: done after {result.completion_s / 3600:.2f} h, imbalance {result.imbalance:.3f}, "
        f"union coverage {result.union.percent:.2f} % of {result.union.water_m2 / 1e6:.2f} km2 ({result.rounds} split round(s))"
    )
