"""``usvplan compare``: the planners side by side on one world, or the paper's comparisons reproduced."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from usvplan import scenarios
from usvplan.cli import options as o
from usvplan.cli.app import app
from usvplan.cli.messages import Messages, prepare_builtin
from usvplan.cli.plan import (
    Angle,
    Charts,
    NoFill,
    Seed,
    Spacing,
    Speed,
    Sweep,
    TurnRate,
    Unknown,
    mission_params,
)
from usvplan.compare import DEFAULT_PLANNERS, PlannerRun, compare, compare_line, row_of
from usvplan.errors import ParameterError
from usvplan.io.atomic import OutputSet
from usvplan.io.compare_files import (
    line_table_markdown,
    smoothness_table_markdown,
    table_csv,
    table_markdown,
    write_routes_png,
)
from usvplan.io.inputs import load_world
from usvplan.io.tasks import placed
from usvplan.io.vector import read_obstacle_polygons

Area = Annotated[str | None, typer.Argument(metavar="[AREA]", help="Search area polygon file (any GDAL vector format; - for stdin); not with --paper.", show_default=False)]
Planners = Annotated[str, typer.Option("--planners", metavar="LIST", help="Planners to compare, comma-separated.")]
Out = Annotated[Path | None, typer.Option("--out", metavar="DIR", help="Write compare.md, compare.csv and routes.png into DIR (created if missing).")]
Paper = Annotated[bool, typer.Option("--paper", help="Reproduce the paper's comparisons: its mode 1 and mode 3 worlds (tables 3-6) and two section 4.3 environments.")]
Repeats = Annotated[int, typer.Option("--repeats", metavar="N", help="With --paper: time the median of N runs of each planner on the mode worlds.")]


@app.command("compare")
@o.with_world_options
def compare_command(
    area: Area = None,
    chart: Charts = None,
    planners: Planners = ",".join(DEFAULT_PLANNERS),
    paper: Paper = False,
    repeats: Repeats = 3,
    unknown: Unknown = None,
    spacing: Spacing = None,
    angle: Angle = None,
    sweep: Sweep = "cells",
    no_fill: NoFill = False,
    seed: Seed = 0,
    speed: Speed = 6.0,
    turn_rate: TurnRate = 10.0,
    out: Out = None,
    overwrite: o.Overwrite = False,
    quiet: o.Quiet = False,
    verbose: o.Verbose = False,
    world: o.WorldOptions = o.WorldOptions(),
) -> None:
    """Compare the planners on one world: the same global plan, the same sensor, each avoider in turn.

    Prints a Markdown table on stdout (hit points, path and bypass length,
    running time, coverage, clearance, angle spreads, sharpest corner,
    completed or not); with --out, also compare.md, compare.csv and the
    routes side by side in routes.png. With --paper, the paper's worlds.
    """
    say = Messages(quiet=quiet, verbose=verbose)
    names = tuple(p.strip() for p in planners.split(",") if p.strip())
    outputs = OutputSet(overwrite=overwrite, create_dirs=True)
    files = ("compare.md",) if paper else ("compare.md", "compare.csv", "routes.png")
    targets = {n: outputs.check(out / n) for n in files} if out is not None else {}
    if paper:
        if area is not None:
            raise ParameterError("paper", "takes no AREA: it builds the paper's own worlds")
        text, runs, title = _paper(names, repeats, say), None, ""
    else:
        if area is None:
            raise ParameterError("area", "is needed (or --paper for the paper's worlds)")
        params = mission_params(spacing=spacing, angle=angle, sweep=sweep, sensor_range=world.sensor_range, speed=speed,
                                turn_rate=turn_rate, planner="improved", smooth=True, fill=not no_fill,
                                footprint="swath", sweep_width=None, turn_radius=None, seed=seed)
        request = world.request(area, chart)
        prepare_builtin(request.charts, say)
        with say.status("reading and rasterising the charts"):
            loaded = load_world(request)
        unknown_geom = (read_obstacle_polygons(unknown, loaded.crs, loaded.spec.bounds, request.chart_options.enc.hazard_radius_m)
                        if unknown is not None else None)
        with say.status("planning with each planner"):
            runs = compare(loaded.world, loaded.area_local, placed(params, loaded, None), names, unknown_geom)
        title = f"{Path(loaded.area_input.source).name}: the planners on one plan"
        text = f"# {title}\n\n" + table_markdown([row_of(r) for r in runs])
    typer.echo(text, nl=False)
    if targets:
        _write(outputs, targets, text, runs, title)


def _write(outputs: OutputSet, targets: dict[str, Path], text: str, runs: list[PlannerRun] | None, title: str) -> None:
    with outputs.transaction():
        outputs.stage(targets["compare.md"]).write_text(text, encoding="utf-8")
        if runs is not None:
            rows = [row_of(r) for r in runs]
            outputs.stage(targets["compare.csv"]).write_text(table_csv(rows), encoding="utf-8")
            write_routes_png(outputs.stage(targets["routes.png"]), runs, title, rows)


def _paper(names: tuple[str, ...], repeats: int, say: Messages) -> str:
    """The paper's tables 3-6 beside ours, then the section 4.3 environments (Markdown)."""
    if repeats < 1:
        raise ParameterError("repeats", f"must be 1 or more, not {repeats}")
    parts = ["# The paper's comparisons, reproduced\n"]
    line_planners = [p for p in ("bug2", "traditional", "expanded", "improved") if p in names] or ["improved"]
    for key, world, table, stable in (("mode1", scenarios.mode1(), "3", "4"), ("mode3", scenarios.mode3(), "5", "6")):
        with say.status(f"the paper's {key} world"):
            runs = compare_line(world, line_planners, repeats)
        label = "Mode 1" if key == "mode1" else "Mode 3"
        parts += [f"\n## {label} (the paper's table {table})\n\n", line_table_markdown(key, runs, scenarios.PAPER_TABLES[key])]
        improved = [r for r in runs if r.planner == "improved"]
        if improved:
            parts += [f"\nSmoothness of the improved planner's bypass (the paper's table {stable}):\n\n",
                      smoothness_table_markdown(improved[0], scenarios.PAPER_SMOOTHNESS[key])]
    for kind in ("convex", "concave"):
        env = scenarios.environment(kind)
        with say.status(f"section 4.3, {env.name}"):
            runs = compare(env.world, env.world.area, env.params("improved"), names)
        parts += [f"\n## Section 4.3, {env.name}: area coverage first\n\n",
                  "The paper gives figure 23 and no figures for these: it finds that the improved Bug covers the area "
                  "and APF and RRT do not guarantee it.\n\n", table_markdown([row_of(r) for r in runs])]
    return "".join(parts)
