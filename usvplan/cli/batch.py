"""``usvplan batch AREAS``: one plan per feature of an areas file, in parallel, resumable.

Each feature is planned as ``usvplan plan`` would plan it alone, with the
command's options overridden by the feature's attributes
(:data:`usvplan.io.batch.COLUMNS`); each area's files go into ``DIR/NAME``
and one line per area into ``DIR/summary.csv``. Areas already planned (their
folder holds a report) are skipped unless ``--overwrite``. A feature that
cannot be planned is reported in the summary and on stderr, and the others
go on; the exit status is then 2 (a bad area or attribute) or 1 (a planning
failure).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Annotated, Any

import typer

from usvplan.cli import options as o
from usvplan.cli.app import app, echo_err
from usvplan.cli.fleet import check_jobs
from usvplan.cli.messages import Messages, prepare_builtin
from usvplan.cli.options import parse_lonlat
from usvplan.cli.plan import (
    Angle,
    Charts,
    Formats,
    Jobs,
    NoFill,
    NoMap,
    Planner,
    Scheduler,
    Seed,
    Spacing,
    Speed,
    Sweep,
    TurnRate,
    TurnsOnTheSpot,
    mission_params,
)
from usvplan.errors import InputError, ParameterError, UsvplanError
from usvplan.io.atomic import OutputSet
from usvplan.io.batch import (
    AreaFigures,
    BatchArea,
    done_before,
    failure_code,
    figures_of,
    read_batch,
    summary_row,
    write_summary,
)
from usvplan.io.plan_exports import ExportOptions, parse_formats
from usvplan.io.plan_files import GpxOptions, PlanFiles, write_plan
from usvplan.io.tasks import PlanOutcome, PlanTask, TaskFailed, run_each

Areas = Annotated[Path, typer.Argument(metavar="AREAS", help="Areas file (any GDAL vector format): one plan per polygon feature; attributes name, spacing, angle, speed, sensor_range, safety, resolution, planner, sweep, start, turns_on_the_spot (true or false) override the options for their area.", show_default=False)]
BatchOut = Annotated[Path, typer.Option("--out", metavar="DIR", help="Folder of the areas' folders (DIR/NAME) and summary.csv.", rich_help_panel=o.OUTPUT)]


@dataclasses.dataclass(frozen=True)
class _Common:
    """The command's options every area starts from."""

    chart: list[Path] | None
    world: o.WorldOptions
    spacing: float | None
    angle: float | None
    sweep: str
    planner: str
    speed: float
    turn_rate: float
    fill: bool
    seed: int
    turns_on_the_spot: bool


@app.command("batch")
@o.with_world_options
def batch_command(
    areas: Areas,
    out: BatchOut,
    chart: Charts = None,
    spacing: Spacing = None,
    angle: Angle = None,
    sweep: Sweep = "cells",
    planner: Planner = "improved",
    speed: Speed = 6.0,
    turn_rate: TurnRate = 10.0,
    turns_on_the_spot: TurnsOnTheSpot = False,
    no_fill: NoFill = False,
    seed: Seed = 0,
    formats: Formats = None,
    no_map: NoMap = False,
    jobs: Jobs = 1,
    scheduler: Scheduler = None,
    overwrite: o.Overwrite = False,
    quiet: o.Quiet = False,
    verbose: o.Verbose = False,
    world: o.WorldOptions = o.WorldOptions(),
) -> None:
    """Plan every area of AREAS, each into a folder of its name, with a summary.csv."""
    say = Messages(quiet=quiet, verbose=verbose)
    n_jobs = check_jobs(jobs)
    files = PlanFiles(folder=out, formats=parse_formats(formats, map_too=not no_map), exports=ExportOptions(), formats_given=formats is not None)
    common = _Common(chart, world, spacing, angle, sweep, planner, speed, turn_rate, not no_fill, seed, turns_on_the_spot)
    # Checked once with the command's options, before any area: a bad option is the user's, not an area's.
    mission_params(**_params_kwargs(common, {}))
    outputs = OutputSet(overwrite=True, create_dirs=True)
    summary_path = OutputSet(overwrite=True, create_dirs=True).check(out / "summary.csv")
    found = read_batch(str(areas), area_crs=world.area_crs)
    prepare_builtin(o.chart_names(chart), say)
    rows: dict[str, dict[str, Any]] = {}
    failures: list[int] = []
    todo: list[tuple[BatchArea, PlanTask]] = []
    for a in found:
        report = None if overwrite else done_before(out / a.name)
        if report is not None:
            rows[a.name] = summary_row(a.name, "done before", figures_of(report), None)
            continue
        try:
            todo.append((a, _task(a, common)))
        except UsvplanError as exc:
            rows[a.name] = summary_row(a.name, "failed", None, _message(exc, a))
            failures.append(exc.exit_code)
            say.warn(f"area {a.name}: {_message(exc, a)}")
    step = max(4, 2 * n_jobs)
    for k in range(0, len(todo), step):
        chunk = todo[k : k + step]
        with say.status(f"planning areas {k + 1}-{k + len(chunk)} of {len(todo)}"):
            done = run_each([t for _, t in chunk], n_jobs, scheduler)
        for (a, _), d in zip(chunk, done):
            rows[a.name] = _written(a, d, files, outputs, say, failures)
        with OutputSet(overwrite=True).transaction() as s:
            write_summary(s.stage(summary_path), [rows[a.name] for a in found if a.name in rows])
    if not todo:
        with OutputSet(overwrite=True).transaction() as s:
            write_summary(s.stage(summary_path), [rows[a.name] for a in found])
    planned = sum(1 for r in rows.values() if r["status"] == "planned")
    before = sum(1 for r in rows.values() if r["status"] == "done before")
    say.info(f"{planned} area(s) planned, {before} done before, {len(failures)} failed; wrote {summary_path}")
    if failures:
        echo_err(f"usvplan: error: {len(failures)} of {len(found)} areas could not be planned (see {summary_path})")
        raise typer.Exit(failure_code(failures))


#: The parameters an area's attributes give, by the attribute's name.
ATTRIBUTE_OF = {"spacing_m": "spacing", "angle_deg": "angle", "speed_kn": "speed", "range_m": "sensor_range",
                "safety_m": "safety", "resolution_m": "resolution", "planner": "planner", "layout": "sweep", "start": "start"}


def _message(exc: UsvplanError, a: BatchArea) -> str:
    """The error, naming the area's attribute where the value came from one, else the option."""
    if not isinstance(exc, ParameterError):
        return str(exc)

    def name(param: str) -> str:
        col = ATTRIBUTE_OF.get(param)
        return f"attribute {col!r}" if col in a.options else o.option_name(param)

    return exc.message(name)


def _written(
    a: BatchArea, d: PlanOutcome | TaskFailed, files: PlanFiles, outputs: OutputSet, say: Messages, failures: list[int]
) -> dict[str, Any]:
    """Write one planned area's files (or note its failure); its summary line."""
    if isinstance(d, TaskFailed):
        failures.append(d.exit_code)
        say.warn(f"area {d}")
        return summary_row(a.name, "failed", None, str(d))
    folder = files.folder / a.name  # type: ignore[operator]
    own = files.inside(folder)
    write_plan(outputs, own.targets(outputs), own, d.mission, d.info, GpxOptions(), runtime_s=d.seconds)
    for w in d.info.warnings:
        say.warn(f"area {a.name}: {w}")
    m = d.mission
    return summary_row(a.name, "planned", AreaFigures(m.metrics.length_m, m.metrics.duration_s, m.coverage.percent, len(d.info.warnings)), None)


def _params_kwargs(c: _Common, opts: dict[str, Any]) -> dict[str, Any]:
    return dict(
        spacing=opts.get("spacing", c.spacing), angle=opts.get("angle", c.angle), sweep=opts.get("sweep", c.sweep),
        sensor_range=opts.get("sensor_range", c.world.sensor_range), speed=opts.get("speed", c.speed),
        turn_rate=c.turn_rate, planner=opts.get("planner", c.planner), smooth=True, fill=c.fill, footprint="swath",
        sweep_width=None, turn_radius=None, seed=c.seed, turns_on_the_spot=opts.get("turns_on_the_spot", c.turns_on_the_spot),
    )


def _task(a: BatchArea, c: _Common) -> PlanTask:
    """The plan of one area: the command's options with the area's own."""
    if a.area is None:
        raise InputError(a.error or f"{a.name}: not an area")
    opts = a.options
    params = mission_params(**_params_kwargs(c, opts))
    world = dataclasses.replace(
        c.world,
        sensor_range=opts.get("sensor_range", c.world.sensor_range),
        safety=opts.get("safety", c.world.safety),
        resolution=opts.get("resolution", c.world.resolution),
    )
    request = dataclasses.replace(world.request(a.area.source, c.chart), area_given=a.area)
    start = parse_lonlat(opts["start"], "start") if "start" in opts else None
    return PlanTask(a.name, request, params, None, start)
