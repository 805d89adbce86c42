"""``usvplan plan``: the main job, from a search area and charts to a route.

Parses the options into parameter values (each validated where it is
built), loads the world, calls :func:`usvplan.pipeline.plan_mission`, hands
the result to the writers and prints a summary.
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Annotated

import typer

from usvplan.avoid import PLANNERS
from usvplan.cli import options as o
from usvplan.cli.app import app, echo_err
from usvplan.cli.fleet import (
    FleetOutput,
    TiledOutput,
    TileJob,
    check_jobs,
    fleet_of,
    run_fleet,
    run_tiled,
)
from usvplan.cli.messages import Messages, prepare_builtin
from usvplan.cli.options import parse_datum, parse_lonlat
from usvplan.errors import (
    EXIT_COVERAGE,
    GridTooLargeError,
    ParameterError,
    StdoutClosed,
)
from usvplan.fleet import FleetVehicle
from usvplan.geometry import XY
from usvplan.io.atomic import OutputSet
from usvplan.io.exports import DEFAULT_MAX_MISSION_ITEMS
from usvplan.io.fleet_plan import FleetJob
from usvplan.io.inputs import LoadedWorld, WorldRequest
from usvplan.io.plan_exports import (
    DEFAULT_FORMATS,
    FORMATS,
    ExportOptions,
    parse_formats,
)
from usvplan.io.plan_files import GpxOptions, PlanFiles, write_plan
from usvplan.io.tasks import PlanTask, plan_one
from usvplan.mission import Mission, MissionParams
from usvplan.params import Vehicle
from usvplan.report import Report, RunInfo
from usvplan.sensor import SensorParams
from usvplan.sweep import SweepParams, default_spacing
from usvplan.units import m_to_nm

PLAN = "Plan options"
VEHICLE = "Vehicle options"


def _opt(*names: str, metavar: str | None = None, panel: str = PLAN, help: str) -> typer.models.OptionInfo:
    return typer.Option(*names, metavar=metavar, help=help, rich_help_panel=panel)


Area = Annotated[str | None, typer.Argument(metavar="[AREA]", help="Search area polygon file (any GDAL vector format; - for stdin); or give --datum.", show_default=False)]
DatumOpt = Annotated[str | None, _opt("--datum", metavar="LON,LAT", help="Plan around a datum instead of an AREA file: a circle of --radius or a square of side --box, as IAMSAR plans from a datum.")]
Radius = Annotated[float | None, _opt("--radius", metavar="NM", help="With --datum: the area is the circle of this radius, nautical miles.")]
Box = Annotated[float | None, _opt("--box", metavar="NM", help="With --datum: the area is the square of this side, nautical miles, its sides along --angle.")]
Charts = Annotated[list[Path] | None, _opt("--chart", "-c", metavar="CHART", panel=o.CHARTS, help="Chart: vector land/coastline, raster (GeoTIFF, BSB/KAP), S-57 ENC (.000), or builtin:gshhg / builtin:osm (the built-in coastline; builtin:gshhg without --chart); repeat for several.")]
Unknown = Annotated[Path | None, _opt("--unknown", metavar="FILE", help="Obstacles on no chart, that only the vehicle's sensor sees (polygons, any GDAL vector format).")]
Spacing = Annotated[float | None, _opt("--spacing", "-s", metavar="M", help="Track spacing S, metres. Default: sensor range x sqrt(2), the sensor's inner square.")]
Angle = Annotated[float | None, _opt("--angle", metavar="DEG", help="Track direction, degrees true (clockwise from north). Default: the fewest tracks.")]
Start = Annotated[str | None, _opt("--start", metavar="LON,LAT", help="Launch position: the search begins at the lane end nearest to it.")]
Sweep = Annotated[str, _opt("--sweep", metavar="cells|lanes", help="Layout: cells (lanes laid in the chart's navigable water and toured, the default) or lanes (whole-area lanes, every charted obstacle met by the sensor: the paper's set-up).")]
Planner = Annotated[str, _opt("--planner", metavar="NAME", help=f"Obstacle avoider: {', '.join(sorted(PLANNERS))}.")]
NoSmooth = Annotated[bool, _opt("--no-smooth", help="Do not smooth the improved planner's bypasses with Bezier curves.")]
TurnRadius = Annotated[float | None, _opt("--turn-radius", metavar="M", panel=VEHICLE, help="Turning radius the smoothing aims for and the report checks, metres. Default: speed / turn rate.")]
SweepWidth = Annotated[float | None, _opt("--sweep-width", metavar="M", help="Sweep width W (IAMSAR), metres: coverage counts a band W/2 either side of the route. Default: what the sensor sweeps (range x sqrt(2) for the swath, 2 x range for the disk).")]
Footprint = Annotated[str, _opt("--footprint", metavar="swath|disk", help="Coverage footprint: swath (D/2 either side of the route, the sensor's inner square) or disk (the sensor's full range R).")]
NoFill = Annotated[bool, _opt("--no-fill", help="Do not sail gap-filling legs to water the pattern missed.")]
MinCoverage = Annotated[float | None, _opt("--min-coverage", metavar="PCT", help="Exit with status 3 when the plan covers less than PCT percent of the reachable water (the files are still written).")]
Seed = Annotated[int, _opt("--seed", metavar="N", help="Seed for planners that draw random numbers.")]
Speed = Annotated[float, _opt("--speed", metavar="KN", panel=VEHICLE, help="Vehicle speed, knots.")]
TurnsOnTheSpot = Annotated[bool, _opt("--turns-on-the-spot", panel=VEHICLE, help="The vehicle can turn on the spot (twin thrusters): lanes may end, and gap-filling points lie, where a U-turn of the turning radius does not fit (by default they do not).")]
TurnRate = Annotated[float, _opt("--turn-rate", metavar="DEG/S", panel=VEHICLE, help="Vehicle's largest rate of turn, degrees per second.")]
Out = Annotated[Path | None, _opt("--out", metavar="DIR", panel=o.OUTPUT, help="Write the files of --formats into DIR (created if missing). Without --out or -o the GeoJSON goes to stdout.")]
Output = Annotated[str | None, _opt("--output", "-o", metavar="FILE|-", panel=o.OUTPUT, help="Write the GeoJSON to FILE, or to stdout with - (the default without --out).")]
Formats = Annotated[str | None, _opt("--formats", metavar="LIST", panel=o.OUTPUT, help=f"What --out writes, comma-separated from {','.join(FORMATS)} (report: report.json and report.md; plan: QGroundControl mission.plan; waypoints: QGC WPL 110 mission.waypoints; rtz: RTZ 1.1 for ECDIS; nmea: WPL/RTE sentences). Default: {','.join(DEFAULT_FORMATS)}.")]
MaxMissionItems = Annotated[int, _opt("--max-mission-items", metavar="N", panel=o.OUTPUT, help="Split autopilot missions (plan, waypoints) into chained missions of at most N items, home and speed item included (ArduPilot Rover on 16 KB storage: 655).")]
MaxRoutePoints = Annotated[int, _opt("--max-route-points", metavar="N", panel=o.OUTPUT, help="Split the GPX route into chained routes of at most N points (chartplotter limit).")]
NoMap = Annotated[bool, _opt("--no-map", panel=o.OUTPUT, help="Do not draw map.png.")]
FLEET = "Fleet and parallel options"
Vehicles = Annotated[int, _opt("--vehicles", metavar="N", panel=FLEET, help="Share the area between N like vehicles (--speed, --sensor-range): sub-areas of equal search time, each planned on its own, files in DIR/usv1 ... DIR/usvN and the fleet's report, GeoJSON and map in DIR.")]
VehicleSpec = Annotated[list[str] | None, _opt("--vehicle", metavar="NAME:KN", panel=FLEET, help="A vehicle of a mixed fleet, NAME:SPEED_KN[:SENSOR_M][@LON,LAT]: its name, speed in knots and, optionally, sensor range in metres and its own launch position (it takes the sub-area nearest it among vehicles of its effort); repeat for each.")]
Jobs = Annotated[int, _opt("--jobs", "-j", metavar="N", panel=FLEET, help="Plan a fleet's sub-areas (or an area's tiles) in N worker processes (0: one per core).")]
Scheduler = Annotated[str | None, _opt("--scheduler", metavar="ADDR", panel=FLEET, help="Plan a fleet's sub-areas (or an area's tiles) on a Dask cluster: a scheduler's address (tcp://host:8786), or local for a LocalCluster of --jobs workers (needs usvplan[dask]).")]
NoRebalance = Annotated[bool, _opt("--no-rebalance", panel=FLEET, help="Keep the first split even when the vehicles' times differ by more than 10 %.")]
TileKm = Annotated[float | None, _opt("--tile-km", metavar="KM", panel=FLEET, help="Plan the area in tiles of about KM x KM, in parallel (--jobs, --scheduler), joined into one route; an area over --max-cells is tiled without it.")]
StartTime = Annotated[str | None, _opt("--time", metavar="ISO", panel=o.OUTPUT, help="Start time for the GPX (ISO 8601); without it no time is written, so output is reproducible.")]


def parse_time(text: str | None) -> _dt.datetime | None:
    """ISO 8601 time; a time without zone is taken as UTC."""
    if text is None:
        return None
    try:
        t = _dt.datetime.fromisoformat(text)
    except ValueError:
        raise ParameterError("time", f"must be an ISO 8601 time (e.g. 2026-12-12T08:00:00Z), not {text!r}") from None
    return t if t.tzinfo is not None else t.replace(tzinfo=_dt.timezone.utc)


@app.command("plan")
@o.with_world_options
def plan_command(
    area: Area = None,
    chart: Charts = None,
    datum: DatumOpt = None,
    radius: Radius = None,
    box: Box = None,
    unknown: Unknown = None,
    spacing: Spacing = None,
    angle: Angle = None,
    start: Start = None,
    sweep: Sweep = "cells",
    planner: Planner = "improved",
    no_smooth: NoSmooth = False,
    turn_radius: TurnRadius = None,
    turns_on_the_spot: TurnsOnTheSpot = False,
    footprint: Footprint = "swath",
    sweep_width: SweepWidth = None,
    no_fill: NoFill = False,
    min_coverage: MinCoverage = None,
    seed: Seed = 0,
    speed: Speed = 6.0,
    turn_rate: TurnRate = 10.0,
    out: Out = None,
    output: Output = None,
    max_route_points: MaxRoutePoints = 250,
    formats: Formats = None,
    max_mission_items: MaxMissionItems = DEFAULT_MAX_MISSION_ITEMS,
    no_map: NoMap = False,
    start_time: StartTime = None,
    vehicles: Vehicles = 1,
    vehicle: VehicleSpec = None,
    jobs: Jobs = 1,
    scheduler: Scheduler = None,
    no_rebalance: NoRebalance = False,
    tile_km: TileKm = None,
    overwrite: o.Overwrite = False,
    quiet: o.Quiet = False,
    verbose: o.Verbose = False,
    world: o.WorldOptions = o.WorldOptions(),
) -> None:
    """Plan a parallel track search over AREA and sail it in simulation.

    Lays the lanes, simulates the vehicle with its range sensor going round
    what lies across them, fills the gaps, and writes the route as GeoJSON
    and GPX with a report (JSON and Markdown) and a map.
    """
    t0 = time.perf_counter()
    say = Messages(quiet=quiet, verbose=verbose)
    params = mission_params(spacing=spacing, angle=angle, sweep=sweep, sensor_range=world.sensor_range, speed=speed,
                            turn_rate=turn_rate, planner=planner, smooth=not no_smooth, fill=not no_fill,
                            footprint=footprint, sweep_width=sweep_width, turn_radius=turn_radius, seed=seed,
                            turns_on_the_spot=turns_on_the_spot)
    datum_area = parse_datum(area, datum, radius, box, angle)
    files = PlanFiles(
        folder=out, geojson=output, formats=parse_formats(formats, map_too=not no_map),
        exports=ExportOptions(max_mission_items=max_mission_items), area_file=datum_area is not None,
        formats_given=formats is not None,
    )
    gpx = GpxOptions(max_route_points=max_route_points, time=parse_time(start_time))
    check_percent(min_coverage)
    start_lonlat = parse_lonlat(start, "start") if start is not None else None
    if (fleet := fleet_of(vehicles, vehicle or [], speed)) is not None:
        job = dataclasses.replace(_fleet_job(fleet, world, params, spacing, lambda w: w.request(area or "", chart, datum=datum_area)),
                                  unknown=unknown, start_lonlat=start_lonlat, jobs=check_jobs(jobs), scheduler=scheduler,
                                  rebalance=not no_rebalance)
        return run_fleet(job, _fleet_output(out, output, files, gpx, overwrite), say)
    request = world.request(area or "", chart, datum=datum_area)
    outputs = OutputSet(overwrite=overwrite, create_dirs=True)
    targets = files.targets(outputs)
    tiles = TileJob(request, params, unknown, start_lonlat, check_jobs(jobs), scheduler, tile_km)
    if (done := _plan(request, params, unknown, start_lonlat, say, tiles, files, gpx, outputs)) is None:
        return
    loaded, mission, info = done
    try:
        report = write_plan(outputs, targets, files, mission, info, gpx, runtime_s=time.perf_counter() - t0)
    except BrokenPipeError:
        # Click would turn this into a silent exit 1, a planning failure.
        raise StdoutClosed() from None
    _summary(mission, targets, report, files.folder, say)
    _check_min_coverage(mission.coverage.percent, min_coverage)


def _check_min_coverage(percent: float, min_coverage: float | None) -> None:
    """Exit 3 when the plan covers less than ``--min-coverage`` (its files are written)."""
    if min_coverage is not None and percent < min_coverage:
        echo_err(f"usvplan: coverage {percent:.2f} % is below --min-coverage {min_coverage:g} % (the files are written)")
        raise typer.Exit(EXIT_COVERAGE)


def _fleet_job(
    fleet: tuple[FleetVehicle, ...], world: o.WorldOptions, params: MissionParams, spacing: float | None,
    request: Callable[[o.WorldOptions], WorldRequest],
) -> FleetJob:
    """Each vehicle's world (its margin follows its sensor) and parameters (its speed, sensor and spacing)."""
    worlds = [dataclasses.replace(world, sensor_range=v.sensor_range_m or world.sensor_range) for v in fleet]
    return FleetJob(
        vehicles=fleet,
        requests=tuple(request(w) for w in worlds),
        params=tuple(
            dataclasses.replace(params, sensor=SensorParams(range_m=w.sensor_range),
                                vehicle=dataclasses.replace(params.vehicle, speed_kn=v.speed_kn),
                                sweep=_vehicle_sweep(params, spacing, v.sensor_range_m))
            for v, w in zip(fleet, worlds)
        ),
    )


def _vehicle_sweep(params: MissionParams, spacing: float | None, sensor_m: float | None) -> SweepParams:
    """A vehicle's sweep: the plan's, its spacing following its own sensor unless --spacing is given."""
    if spacing is not None or sensor_m is None:
        return params.sweep
    return dataclasses.replace(params.sweep, spacing_m=default_spacing(sensor_m))


def _fleet_output(out: Path | None, output: str | None, files: PlanFiles, gpx: GpxOptions, overwrite: bool) -> FleetOutput:
    """Where a fleet's files go: a folder is needed, one per vehicle in it."""
    if out is None:
        raise ParameterError("vehicles", "writes a folder per vehicle and the fleet's files: give --out DIR")
    if output is not None:
        raise ParameterError("output", "writes one plan's GeoJSON; a fleet's is fleet.geojson in --out DIR")
    return FleetOutput(folder=out, files=files, gpx=gpx, overwrite=overwrite)


def mission_params(
    *, spacing: float | None, angle: float | None, sweep: str, sensor_range: float, speed: float, turn_rate: float,
    planner: str, smooth: bool, fill: bool, footprint: str, sweep_width: float | None, turn_radius: float | None, seed: int,
    turns_on_the_spot: bool = False,
) -> MissionParams:
    """The mission's parameters from the options (launch position and true north are placed once the world is loaded)."""
    sensor = SensorParams(range_m=sensor_range)
    return MissionParams(
        sweep=SweepParams(
            spacing_m=spacing if spacing is not None else default_spacing(sensor.range_m),
            angle_deg=angle,
            layout=sweep,  # type: ignore[arg-type]  # validated by SweepParams
        ),
        sensor=sensor,
        vehicle=Vehicle(speed_kn=speed, turn_rate_deg_s=turn_rate),
        planner=planner,
        smooth=smooth,
        fill=fill,
        footprint=footprint,  # type: ignore[arg-type]  # validated by MissionParams
        turn_radius_m=turn_radius,
        seed=seed,
        sweep_width_m=sweep_width,
        turns_on_the_spot=turns_on_the_spot,
    )


def _plan(
    request: WorldRequest, params: MissionParams, unknown: Path | None, start_lonlat: XY | None, say: Messages,
    tiles: TileJob | None = None, files: PlanFiles | None = None, gpx: GpxOptions | None = None, outputs: OutputSet | None = None,
) -> tuple[LoadedWorld, Mission, RunInfo] | None:
    """Load the world and plan the mission; print the warnings raised on the way.

    With ``tiles``, an area over the cell budget (or any, with ``--tile-km``)
    is planned in tiles and written here instead: ``None`` is returned then.
    """
    prepare_builtin(request.charts, say)
    if tiles is not None and tiles.tile_km is not None:
        run_tiled(tiles, _tiled_output(files, gpx, outputs), say)
        return None
    try:
        with say.progress("planning") as progress:
            done = plan_one(PlanTask("plan", request, params, unknown, start_lonlat), progress=progress)
    except GridTooLargeError:
        if tiles is None or files is None or files.folder is None or request.area == "-":
            raise
        run_tiled(tiles, _tiled_output(files, gpx, outputs), say)
        return None
    for line in done.info.warnings:
        say.warn(line)
    for c in done.loaded.charts:
        say.detail(f"{c.source}: {c.description}")
    for note in done.loaded.notes:
        say.info(note)
    return done.loaded, done.mission, done.info


def _tiled_output(files: PlanFiles | None, gpx: GpxOptions | None, outputs: OutputSet | None) -> TiledOutput:
    """Where a tiled plan goes: ``--out DIR`` (its tiles' folders in it)."""
    if files is None or files.folder is None or gpx is None or outputs is None:
        raise ParameterError("tile_km", "writes a folder per tile and the joined route: give --out DIR")
    return TiledOutput(files.folder, outputs, files, gpx)


def check_percent(value: float | None) -> None:
    """``--min-coverage`` is a percentage."""
    if value is not None and not (math.isfinite(value) and 0.0 <= value <= 100.0):
        raise ParameterError("min_coverage_pct", f"must be a percentage from 0 to 100, not {value:g}")


def _summary(m: Mission, targets: dict[str, Path], report: Report, folder: Path | None, say: Messages) -> None:
    mt = m.metrics
    cov = m.coverage
    pattern = (f"one pass of {len(m.plan.lanes)} legs, S {m.plan.spacing_m:g} m" if m.plan.one_pass
               else f"{len(m.plan.sailed_lanes)} of {len(m.plan.lanes)} lanes, S {m.plan.spacing_m:g} m")
    say.info(
        f"{pattern}, course {m.plan.bearing_deg:.1f} deg true; route {mt.length_m / 1000.0:.2f} km ({m_to_nm(mt.length_m):.1f} NM), "
        f"{mt.duration_s / 3600.0:.2f} h at {m.params.vehicle.speed_kn:g} kn; "
        f"{mt.hit_points} obstacles met, bypasses {mt.bypass_length_m / 1000.0:.2f} km; "
        f"min clearance {mt.clearance.min_m:.1f} m; coverage {cov.percent:.2f} % of "
        f"{cov.reachable_water_m2 / 1e6:.2f} km2 reachable water (POD {100 * cov.pod_ideal:.0f} % ideal)"
    )
    for e in m.sim.bypasses:
        say.detail(
            f"obstacle at {e.hit[0]:.0f} {e.hit[1]:.0f}: mode {e.bypass.mode} {e.bypass.side}, "
            f"{e.bypass.length_m:.0f} m, {e.bypass.outcome}"
        )
    for path in targets.values():
        say.info(f"wrote {path}")
    shown = {p.name for p in targets.values()}
    for name in report.files:
        if name not in shown and folder is not None:
            say.info(f"wrote {folder / name}")
    for stage, secs in m.timings_s.items():
        say.detail(f"{stage}: {secs:.2f} s")

