"""``usvplan chart``: charts and a search area to a binary grid world GeoTIFF."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Annotated

import typer

from usvplan.cli import options as o
from usvplan.cli.app import app
from usvplan.cli.messages import Messages, prepare_builtin
from usvplan.cli.options import parse_datum
from usvplan.errors import ParameterError
from usvplan.io.atomic import OutputSet
from usvplan.io.gridfile import write_grid_png, write_grid_tiff
from usvplan.io.inputs import load_world
from usvplan.params import require_choice
from usvplan.world import GridWorld

GRID_CHOICES = ("water", "reachable", "safe")


Charts = Annotated[
    list[Path],
    typer.Argument(
        metavar="CHART...",
        help="Charts: vector land/coastline (GeoPackage, shapefile, GeoJSON, FlatGeobuf...), "
        "raster (GeoTIFF, BSB/KAP), S-57 ENC cells (.000), or builtin:gshhg / builtin:osm (the built-in coastline). Obstacles combine.",
        show_default=False,
    ),
]
Area = Annotated[
    str | None, typer.Option("--area", "-a", metavar="AREA", help="Search area polygon file (any GDAL vector format; - for stdin); or give --datum.")
]
DatumOpt = Annotated[str | None, typer.Option("--datum", metavar="LON,LAT", help="The area around a datum instead of --area: a circle of --radius or a square of side --box.")]
Radius = Annotated[float | None, typer.Option("--radius", metavar="NM", help="With --datum: the circle's radius, nautical miles.")]
Box = Annotated[float | None, typer.Option("--box", metavar="NM", help="With --datum: the square's side, nautical miles (sides north-south and east-west).")]
Output = Annotated[
    Path, typer.Option("--output", "-o", metavar="GRID.tif", help="GeoTIFF to write (uint8: 0 obstacle, 1 water, 255 no data).")
]
Png = Annotated[Path | None, typer.Option("--png", metavar="PREVIEW.png", help="Also write a PNG preview of the grid.")]
Grid = Annotated[
    str,
    typer.Option(
        "--grid",
        metavar="water|reachable|safe",
        help="Which free cells the GeoTIFF marks 1: charted water, water connected to the area's sea, "
        "or water beyond the safety distance.",
    ),
]
AsJson = Annotated[bool, typer.Option("--json", help="Print the figures as JSON on stdout.")]


@app.command("chart")
@o.with_world_options
def chart_command(
    charts: Charts,
    output: Output,
    area: Area = None,
    datum: DatumOpt = None,
    radius: Radius = None,
    box: Box = None,
    png: Png = None,
    grid: Grid = "water",
    as_json: AsJson = False,
    overwrite: o.Overwrite = False,
    quiet: o.Quiet = False,
    verbose: o.Verbose = False,
    world: o.WorldOptions = o.WorldOptions(),
) -> None:
    """Rasterise charts into the binary grid world around a search area.

    Reprojects every input into the local metric CRS, writes the grid as a
    GeoTIFF and prints cells, water, land and reachable water inside the
    area to stderr.
    """
    require_choice(grid, GRID_CHOICES, "grid")
    outputs = OutputSet(overwrite=overwrite)
    outputs.check(output)
    if png is not None:
        outputs.check(png)
    if area is None and datum is None:
        raise ParameterError("chart_area", "is needed: a search area file (- for stdin), or --datum LON,LAT with --radius or --box")
    request = world.request(area or "", charts, datum=parse_datum(area, datum, radius, box, None))
    say = Messages(quiet=quiet, verbose=verbose)
    prepare_builtin(request.charts, say)
    with say.status("reading and rasterising the charts"):
        loaded = load_world(request)
    for c in loaded.charts:
        say.info(f"{c.source}: {c.description}")
    for note in loaded.notes:
        say.info(note)
    for line in loaded.warnings():
        say.warn(line)
    with outputs.transaction():
        write_grid_tiff(outputs.stage(output), loaded.world, grid)
        if png is not None:
            write_grid_png(outputs.stage(png), loaded.world)
    _print_stats(loaded.world, as_json, say)


def _print_stats(world: GridWorld, as_json: bool, say: Messages) -> None:
    s = world.stats()
    km2 = 1e-6
    say.figures(f"cells               {s.cells} ({s.cols} x {s.rows} at {s.resolution_m:g} m, {s.crs})")
    say.figures(f"area_km2            {s.area_m2 * km2:.3f}")
    say.figures(f"water_km2           {s.water_m2 * km2:.3f}")
    say.figures(f"land_km2            {s.land_m2 * km2:.3f}")
    if s.nodata_m2:
        say.figures(f"nodata_km2          {s.nodata_m2 * km2:.3f}")
    say.figures(f"reachable_water_km2 {s.reachable_water_m2 * km2:.3f}")
    say.figures(f"navigable_water_km2 {s.navigable_water_m2 * km2:.3f} (safety {s.safety_m:g} m)")
    if as_json:
        json.dump(s.as_dict(), sys.stdout, indent=2, sort_keys=True)
        sys.stdout.write("\n")
