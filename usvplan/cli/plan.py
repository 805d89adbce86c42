"""``usvplan plan``: the main job, from a search area and charts to a route."""

from __future__ import annotations

import datetime as _dt
import math
import os
import sys
import time
import warnings
from pathlib import Path
from typing import Annotated

import typer
from shapely.geometry import Point

from usvplan.avoid import PLANNERS
from usvplan.cli import app, echo_err
from usvplan.cli import options as o
from usvplan.cli.messages import Messages
from usvplan.errors import EXIT_COVERAGE, ParameterError, UsvplanWarning
from usvplan.io.atomic import OutputSet
from usvplan.io.crs import WGS84, grid_bearing_of_true_north, to_crs
from usvplan.io.inputs import load_world
from usvplan.io.mapplot import write_map
from usvplan.io.plan_files import RunInfo, report, write_mission_geojson, write_mission_gpx, write_report
from usvplan.io.report_md import write_report_md
from usvplan.io.vector import read_obstacle_polygons
from usvplan.params import require_positive
from usvplan.pipeline import Mission, MissionParams, plan_mission
from usvplan.sensor import SensorParams
from usvplan.sim import Vehicle
from usvplan.sweep import SweepParams

PLAN = "Plan options"
VEHICLE = "Vehicle options"

DEFAULT_PLANNER = "improved"


def parse_lonlat(text: str, option: str) -> tuple[float, float]:
    """``"121.55,38.83"`` -> ``(121.55, 38.83)``, checked for range."""
    parts = [p.strip() for p in text.split(",")]
    try:
        lon, lat = (float(parts[0]), float(parts[1])) if len(parts) == 2 else (math.nan, math.nan)
    except ValueError:
        lon = lat = math.nan
    if not (math.isfinite(lon) and math.isfinite(lat) and -180 <= lon <= 180 and -90 <= lat <= 90):
        raise ParameterError(f"{option} must be LON,LAT in degrees (e.g. 121.55,38.83), not {text!r}")
    return lon, lat


def parse_time(text: str | None) -> _dt.datetime | None:
    """ISO 8601 time; a time without zone is taken as UTC."""
    if text is None:
        return None
    try:
        t = _dt.datetime.fromisoformat(text)
    except ValueError:
        raise ParameterError(f"--time must be an ISO 8601 time (e.g. 2026-12-12T08:00:00Z), not {text!r}") from None
    return t if t.tzinfo is not None else t.replace(tzinfo=_dt.timezone.utc)


@app.command("plan")
def plan_command(
    area: Annotated[
        str, typer.Argument(metavar="AREA", help="Search area polygon file (any GDAL vector format; - for stdin).")
    ],
    chart: Annotated[
        list[Path],
        typer.Option(
            "--chart",
            "-c",
            metavar="CHART",
            help="Chart: vector land/coastline, raster (GeoTIFF, BSB/KAP) or S-57 ENC (.000); repeat for several.",
        ),
    ],
    unknown: Annotated[
        Path | None,
        typer.Option(
            "--unknown",
            metavar="FILE",
            help="Obstacles on no chart, that only the vehicle's sensor sees (polygons, any GDAL vector format).",
            rich_help_panel=PLAN,
        ),
    ] = None,
    spacing: Annotated[
        float | None,
        typer.Option(
            "--spacing",
            "-s",
            metavar="M",
            help="Track spacing S, metres. Default: sensor range x sqrt(2), the sensor's inner square.",
            rich_help_panel=PLAN,
        ),
    ] = None,
    angle: Annotated[
        float | None,
        typer.Option(
            "--angle",
            metavar="DEG",
            help="Track direction, degrees true (clockwise from north). Default: the fewest tracks.",
            rich_help_panel=PLAN,
        ),
    ] = None,
    start: Annotated[
        str | None,
        typer.Option(
            "--start",
            metavar="LON,LAT",
            help="Launch position: the search begins at the lane end nearest to it.",
            rich_help_panel=PLAN,
        ),
    ] = None,
    planner: Annotated[
        str,
        typer.Option("--planner", metavar="NAME", help=f"Obstacle avoider: {', '.join(sorted(PLANNERS))}.", rich_help_panel=PLAN),
    ] = DEFAULT_PLANNER,
    no_smooth: Annotated[
        bool,
        typer.Option("--no-smooth", help="Do not smooth the improved planner's bypasses with Bezier curves.", rich_help_panel=PLAN),
    ] = False,
    turn_radius: Annotated[
        float | None,
        typer.Option(
            "--turn-radius",
            metavar="M",
            help="Turning radius the smoothing aims for and the report checks, metres. Default: speed / turn rate.",
            rich_help_panel=VEHICLE,
        ),
    ] = None,
    footprint: Annotated[
        str,
        typer.Option(
            "--footprint",
            metavar="swath|disk",
            help="Coverage footprint: swath (D/2 either side of the route, the sensor's inner square) "
            "or disk (the sensor's full range R).",
            rich_help_panel=PLAN,
        ),
    ] = "swath",
    no_fill: Annotated[
        bool,
        typer.Option("--no-fill", help="Do not sail gap-filling legs to water the pattern missed.", rich_help_panel=PLAN),
    ] = False,
    min_coverage: Annotated[
        float | None,
        typer.Option(
            "--min-coverage",
            metavar="PCT",
            help="Exit with status 3 when the plan covers less than PCT percent of the reachable water "
            "(the files are still written).",
            rich_help_panel=PLAN,
        ),
    ] = None,
    seed: Annotated[
        int, typer.Option("--seed", metavar="N", help="Seed for planners that draw random numbers.", rich_help_panel=PLAN)
    ] = 0,
    speed: Annotated[
        float, typer.Option("--speed", metavar="KN", help="Vehicle speed, knots.", rich_help_panel=VEHICLE)
    ] = 6.0,
    turn_rate: Annotated[
        float,
        typer.Option("--turn-rate", metavar="DEG/S", help="Vehicle's largest rate of turn, degrees per second.", rich_help_panel=VEHICLE),
    ] = 10.0,
    out: Annotated[
        Path | None,
        typer.Option(
            "--out",
            metavar="DIR",
            help="Write route.geojson, route.gpx and report.json into DIR (created if missing).",
            rich_help_panel=o.OUTPUT,
        ),
    ] = None,
    output: Annotated[
        str | None,
        typer.Option(
            "--output", "-o", metavar="FILE|-", help="Write the GeoJSON to FILE, or to stdout with -.", rich_help_panel=o.OUTPUT
        ),
    ] = None,
    max_route_points: Annotated[
        int,
        typer.Option(
            "--max-route-points",
            metavar="N",
            help="Split the GPX route into chained routes of at most N points (chartplotter limit).",
            rich_help_panel=o.OUTPUT,
        ),
    ] = 250,
    no_map: Annotated[
        bool, typer.Option("--no-map", help="Do not draw map.png.", rich_help_panel=o.OUTPUT)
    ] = False,
    start_time: Annotated[
        str | None,
        typer.Option(
            "--time",
            metavar="ISO",
            help="Start time for the GPX (ISO 8601); without it no time is written, so output is reproducible.",
            rich_help_panel=o.OUTPUT,
        ),
    ] = None,
    resolution: o.Resolution = o.DEFAULT_RESOLUTION_M,
    safety: o.Safety = o.DEFAULT_SAFETY_M,
    sensor_range: o.SensorRange = o.DEFAULT_SENSOR_RANGE_M,
    margin: o.Margin = None,
    max_cells: o.MaxCells = o.DEFAULT_MAX_CELLS,
    crs: o.Crs = None,
    area_crs: o.AreaCrs = None,
    layer: o.Layer = None,
    band: o.Band = 1,
    water_values: o.WaterValues = None,
    land_values: o.LandValues = None,
    threshold: o.Threshold = None,
    otsu: o.Otsu = False,
    water_side: o.WaterSide = "above",
    land_color: o.LandColor = None,
    water_color: o.WaterColor = None,
    color_tolerance: o.ColorTolerance = o.DEFAULT_COLOR_TOLERANCE,
    min_speck: o.MinSpeck = None,
    min_depth: o.MinDepth = 0.0,
    hazard_radius: o.HazardRadius = 10.0,
    no_structures: o.NoStructures = False,
    overwrite: o.Overwrite = False,
    quiet: o.Quiet = False,
    verbose: o.Verbose = False,
) -> None:
    """Plan a parallel track search over AREA and sail it in simulation.

    Lays the lanes, simulates the vehicle with its range sensor going round
    what lies across them, fills the gaps, and writes the route as GeoJSON
    and GPX with a report (JSON and Markdown) and a map.
    """
    t0 = time.perf_counter()
    say = Messages(quiet=quiet, verbose=verbose)
    if footprint not in ("swath", "disk"):
        raise ParameterError(f"--footprint must be swath or disk, not {footprint!r}")
    if min_coverage is not None and not (0.0 <= min_coverage <= 100.0):
        raise ParameterError(f"--min-coverage must be a percentage from 0 to 100, not {min_coverage:g}")
    if out is None and output is None:
        raise ParameterError("give --out DIR for the files, or -o - for GeoJSON on stdout")
    if planner not in PLANNERS:
        raise ParameterError(f"--planner must be one of {', '.join(sorted(PLANNERS))}, not {planner!r}")
    require_positive(sensor_range, "--sensor-range")
    spacing_m = spacing if spacing is not None else sensor_range * math.sqrt(2.0)
    require_positive(spacing_m, "--spacing")
    if max_route_points < 2:
        raise ParameterError(f"--max-route-points must be 2 or more, not {max_route_points}")
    when = parse_time(start_time)
    start_lonlat = parse_lonlat(start, "--start") if start is not None else None
    vehicle = Vehicle(speed_kn=speed, turn_rate_deg_s=turn_rate)
    if turn_radius is not None:
        require_positive(turn_radius, "--turn-radius")
    outputs = OutputSet(overwrite=overwrite, create_dirs=True)
    targets: dict[str, Path] = {}
    if out is not None:
        names = ["route.geojson", "route.gpx", "report.json", "report.md"] + ([] if no_map else ["map.png"])
        for name in names:
            targets[name] = outputs.check(out / name)
    to_stdout = output == "-"
    if output is not None and not to_stdout:
        targets["-o"] = outputs.check(output)

    request = o.world_request(area, chart, locals())
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", UsvplanWarning)
        with say.status("reading and rasterising the charts"):
            loaded = load_world(request)
        window = loaded.spec.bounds
        unknown_geom = read_obstacle_polygons(unknown, loaded.crs, window) if unknown is not None else None
        start_xy = None
        if start_lonlat is not None:
            p = to_crs(Point(*start_lonlat), WGS84, loaded.crs)
            start_xy = (p.x, p.y)
        c = loaded.area_input.lonlat().centroid
        params = MissionParams(
            sweep=SweepParams(
                spacing_m=spacing_m,
                angle_deg=angle,
                start=start_xy,
                grid_north_deg=grid_bearing_of_true_north(loaded.crs, c.x, c.y),
            ),
            sensor=SensorParams(range_m=sensor_range),
            vehicle=vehicle,
            planner=planner,
            smooth=not no_smooth,
            fill=not no_fill,
            footprint=footprint,  # type: ignore[arg-type]  # checked above
            turn_radius_m=turn_radius,
            seed=seed,
        )
        with say.progress("planning") as progress:
            mission = plan_mission(loaded.world, loaded.area_local, params, unknown_geom, progress=progress)
    notes = []
    for w in caught:
        say.warn(str(w.message))
        notes.append(str(w.message))
    info = RunInfo(
        area=loaded.area_input.source,
        charts=request.charts,
        unknown=None if unknown is None else str(unknown),
        crs=loaded.crs,
        chart_descriptions=tuple(f"{ch.source}: {ch.description}" for ch in loaded.charts),
        warnings=tuple(notes) + _mission_warnings(mission),
    )
    for line in info.warnings[len(notes):]:
        say.warn(line)
    for c in loaded.charts:
        say.detail(f"{c.source}: {c.description}")
    with outputs.transaction():
        route_names: list[str] = []
        if "route.gpx" in targets:
            route_names = write_mission_gpx(
                outputs.stage(targets["route.gpx"]), mission, info, max_route_points=max_route_points, time=when
            )
        if "route.geojson" in targets:
            write_mission_geojson(outputs.stage(targets["route.geojson"]), mission, loaded.crs)
        if "-o" in targets:
            write_mission_geojson(outputs.stage(targets["-o"]), mission, loaded.crs)
        data = report(mission, info, time.perf_counter() - t0, route_names)
        if "report.json" in targets:
            write_report(outputs.stage(targets["report.json"]), data)
        if "report.md" in targets:
            write_report_md(outputs.stage(targets["report.md"]), data)
        if "map.png" in targets:
            title = (
                f"{os.path.basename(loaded.area_input.source)}: {planner}, "
                f"coverage {mission.coverage.percent:.2f} %, route {mission.metrics.length_m / 1000:.1f} km"
            )
            write_map(outputs.stage(targets["map.png"]), mission, title)
    if to_stdout:
        write_mission_geojson(sys.stdout, mission, loaded.crs)
        sys.stdout.flush()
    _summary(mission, targets, say)
    for stage, secs in mission.timings_s.items():
        say.detail(f"{stage}: {secs:.2f} s")
    if min_coverage is not None and mission.coverage.percent < min_coverage:
        echo_err(
            f"usvplan: coverage {mission.coverage.percent:.2f} % is below --min-coverage {min_coverage:g} % "
            "(the files are written)"
        )
        raise typer.Exit(EXIT_COVERAGE)


def _mission_warnings(m: Mission) -> tuple[str, ...]:
    """Things the coordinator must know: lanes and legs not sailed, bypasses that failed."""
    out = []
    for lane in m.plan.lanes:
        if lane.skipped is not None:
            out.append(f"lane {lane.number} skipped: {lane.skipped}")
    for r in m.sim.legs:
        if r.status in ("skipped", "stopped", "partial"):
            what = f"lane {r.lane}" if r.lane is not None else f"transit leg {r.index}"
            out.append(f"{what} {r.status}: {r.reason}")
    return tuple(out)


def _summary(m: Mission, targets: dict[str, Path], say: Messages) -> None:
    mt = m.metrics
    km = mt.length_m / 1000.0
    hours = mt.duration_s / 3600.0
    cov = m.coverage
    say.info(
        f"{len(m.plan.sailed_lanes)} of {len(m.plan.lanes)} lanes, S {m.plan.spacing_m:g} m, "
        f"course {m.plan.bearing_deg:.1f} deg true; route {km:.2f} km, {hours:.2f} h at {m.params.vehicle.speed_kn:g} kn; "
        f"{mt.hit_points} obstacles met, bypasses {mt.bypass_length_m / 1000.0:.2f} km; "
        f"min clearance {mt.clearance.min_m:.1f} m; coverage {cov.percent:.2f} % of "
        f"{cov.reachable_water_m2 / 1e6:.2f} km2 reachable water (POD {100 * cov.pod_ideal:.0f} % ideal)"
    )
    for e in m.sim.bypasses:
        say.detail(
            f"obstacle at {e.hit[0]:.0f} {e.hit[1]:.0f}: mode {e.bypass.mode} {e.bypass.side}, "
            f"{e.bypass.length_m:.0f} m, {e.bypass.outcome}"
        )
    for name, path in targets.items():
        say.info(f"wrote {path}")
