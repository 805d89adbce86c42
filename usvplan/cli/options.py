"""Options shared by the commands, and their conversion to parameter sets.

Each option is an ``Annotated`` alias so that ``usvplan chart`` and
``usvplan plan`` declare the same flag with the same help, unit and default;
the options that build the grid world are declared once, in
:class:`WorldOptions`, and added to a command by :func:`with_world_options`.
"""

from __future__ import annotations

import dataclasses
import functools
import inspect
import math
import re
import typing
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, TypeVar

import typer

from usvplan.datum import Datum
from usvplan.errors import ParameterError
from usvplan.geometry import XY
from usvplan.io import builtin
from usvplan.io.inputs import WorldRequest
from usvplan.params import (
    MAX_DISTANCE_M,
    RGB,
    ChartOptions,
    EncOptions,
    GridParams,
    RasterOptions,
    require_at_most,
    require_non_negative,
)
from usvplan.sensor import SensorParams

CHARTS = "Chart options"
GRID = "Grid options"
RASTER = "Raster chart options"
ENC = "S-57 ENC options"
OUTPUT = "Output options"

AreaCrs = Annotated[
    str | None,
    typer.Option("--area-crs", metavar="CRS", help="CRS of an area file that has none (e.g. EPSG:4326).", rich_help_panel=CHARTS),
]
Crs = Annotated[
    str | None,
    typer.Option(
        "--crs",
        metavar="CRS",
        help="Planning CRS, projected in metres. Default: the UTM zone of the area's centroid.",
        rich_help_panel=GRID,
    ),
]
Layer = Annotated[
    list[str] | None,
    typer.Option(
        "--layer",
        metavar="NAME",
        help="Vector chart layer to read; repeat for several. Default: every layer with geometry.",
        rich_help_panel=CHARTS,
    ),
]
Resolution = Annotated[
    float, typer.Option("--resolution", "-r", metavar="M", help="Grid cell size, metres.", rich_help_panel=GRID)
]
Safety = Annotated[
    float,
    typer.Option(
        "--safety",
        metavar="M",
        help="Safety distance D_safe the vehicle keeps from obstacles, metres.",
        rich_help_panel=GRID,
    ),
]
SensorRange = Annotated[
    float,
    typer.Option(
        "--sensor-range",
        metavar="M",
        help="Range R of the vehicle's obstacle sensor, metres; the grid margin is at least this.",
        rich_help_panel=GRID,
    ),
]
Margin = Annotated[
    float | None,
    typer.Option(
        "--margin",
        metavar="M",
        help="Grid margin beyond the area's bounds, metres. Default and minimum: sensor range + safety.",
        rich_help_panel=GRID,
    ),
]
MaxCells = Annotated[
    int,
    typer.Option("--max-cells", metavar="N", help="Refuse grids with more cells than this.", rich_help_panel=GRID),
]
Band = Annotated[
    int, typer.Option("--band", metavar="N", help="Raster band for values, threshold and Otsu.", rich_help_panel=RASTER)
]
WaterValues = Annotated[
    str | None,
    typer.Option(
        "--water-values",
        metavar="V,V...",
        help="Raster pixel values that are water (comma-separated).",
        rich_help_panel=RASTER,
    ),
]
LandValues = Annotated[
    str | None,
    typer.Option(
        "--land-values",
        metavar="V,V...",
        help="Raster pixel values that are land (comma-separated).",
        rich_help_panel=RASTER,
    ),
]
Threshold = Annotated[
    float | None,
    typer.Option(
        "--threshold",
        metavar="T",
        help="Band value separating water from land (see --water-side); on a palette chart, the blue channel.",
        rich_help_panel=RASTER,
    ),
]
Otsu = Annotated[
    bool,
    typer.Option("--otsu", help="Choose the threshold by Otsu's method.", rich_help_panel=RASTER),
]
WaterSide = Annotated[
    str,
    typer.Option(
        "--water-side",
        metavar="above|below",
        help="With a threshold: water is above (brighter) or below it.",
        rich_help_panel=RASTER,
    ),
]
LandColor = Annotated[
    list[str] | None,
    typer.Option(
        "--land-color",
        metavar="COLOUR",
        help="Land fill colour of a raster chart, #rrggbb or r,g,b; repeat for several. Default: NOAA chart tints.",
        rich_help_panel=RASTER,
    ),
]
WaterColor = Annotated[
    list[str] | None,
    typer.Option(
        "--water-color",
        metavar="COLOUR",
        help="Water fill colour of a raster chart, #rrggbb or r,g,b; repeat for several. Default: white and NOAA blue.",
        rich_help_panel=RASTER,
    ),
]
ColorTolerance = Annotated[
    float,
    typer.Option(
        "--color-tolerance",
        metavar="D",
        help="Largest RGB distance from a fill colour; farther pixels are ink (text, soundings).",
        rich_help_panel=RASTER,
    ),
]
MinSpeck = Annotated[
    float | None,
    typer.Option(
        "--min-speck",
        metavar="M2",
        help="Remove land specks and water holes smaller than this, square metres. "
        "Default: 400 for colours and thresholds, 0 for explicit values.",
        rich_help_panel=RASTER,
    ),
]
MinDepth = Annotated[
    float,
    typer.Option(
        "--min-depth",
        metavar="M",
        help="ENC depth areas shallower than this (DRVAL1, metres) are obstacles: the vehicle's draft plus margin.",
        rich_help_panel=ENC,
    ),
]
HazardRadius = Annotated[
    float,
    typer.Option(
        "--hazard-radius",
        metavar="M",
        help="Radius of point hazards (ENC OBSTRN, WRECKS, UWTROC; points in vector charts), metres.",
        rich_help_panel=ENC,
    ),
]
NoStructures = Annotated[
    bool,
    typer.Option(
        "--no-structures",
        help="Do not treat ENC shoreline constructions, pontoons and hulks as obstacles.",
        rich_help_panel=ENC,
    ),
]
Overwrite = Annotated[
    bool, typer.Option("--overwrite", help="Replace existing output files.", rich_help_panel=OUTPUT)
]

Quiet = Annotated[bool, typer.Option("--quiet", "-q", help="Print nothing but errors.", rich_help_panel=OUTPUT)]
Verbose = Annotated[bool, typer.Option("--verbose", "-v", help="Print more: stage times, each obstacle met.", rich_help_panel=OUTPUT)]

DEFAULT_RESOLUTION_M = 10.0
DEFAULT_SAFETY_M = 20.0
DEFAULT_SENSOR_RANGE_M = 200.0
DEFAULT_MAX_CELLS = 60_000_000
DEFAULT_COLOR_TOLERANCE = 40.0


def parse_values(text: str | None, param: str) -> tuple[float, ...]:
    """``"1,8"`` -> ``(1.0, 8.0)``."""
    if text is None or not text.strip():
        return ()
    out = []
    for item in text.split(","):
        item = item.strip()
        try:
            v = float(item)
        except ValueError:
            raise ParameterError(param, f"has {item!r}, which is not a number") from None
        out.append(v)
    return tuple(out)


def parse_color(text: str, param: str) -> RGB:
    """``"#f4e8c1"``, ``"f4e8c1"`` or ``"244,232,193"`` -> ``(244, 232, 193)``."""
    t = text.strip()
    m = re.fullmatch(r"#?([0-9a-fA-F]{6})", t)
    if m:
        h = m.group(1)
        return (int(h[0:2], 16), int(h[2:4], 16), int(h[4:6], 16))
    parts = [p.strip() for p in t.split(",")]
    if len(parts) == 3 and all(p.isdigit() for p in parts):
        rgb = tuple(int(p) for p in parts)
        if all(0 <= c <= 255 for c in rgb):
            return (rgb[0], rgb[1], rgb[2])
    raise ParameterError(param, f"has {text!r}, which is not a colour (#rrggbb or r,g,b with 0-255)")


@dataclass(frozen=True)
class WorldOptions:
    """The options of every command that builds a grid world: grid, CRS, chart reading.

    Its fields are the options themselves (with their flags, help and
    defaults); :func:`with_world_options` adds them to a command.
    """

    resolution: Resolution = DEFAULT_RESOLUTION_M
    safety: Safety = DEFAULT_SAFETY_M
    sensor_range: SensorRange = DEFAULT_SENSOR_RANGE_M
    margin: Margin = None
    max_cells: MaxCells = DEFAULT_MAX_CELLS
    crs: Crs = None
    area_crs: AreaCrs = None
    layer: Layer = None
    band: Band = 1
    water_values: WaterValues = None
    land_values: LandValues = None
    threshold: Threshold = None
    otsu: Otsu = False
    water_side: WaterSide = "above"
    land_color: LandColor = None
    water_color: WaterColor = None
    color_tolerance: ColorTolerance = DEFAULT_COLOR_TOLERANCE
    min_speck: MinSpeck = None
    min_depth: MinDepth = 0.0
    hazard_radius: HazardRadius = 10.0
    no_structures: NoStructures = False

    def request(self, area: str, charts: list[Path] | None, datum: Datum | None = None) -> WorldRequest:
        """What to load: ``area`` and ``charts`` with these options (each value validated here)."""
        raster = RasterOptions(
            band=self.band,
            water_values=parse_values(self.water_values, "water_values"),
            land_values=parse_values(self.land_values, "land_values"),
            threshold=self.threshold,
            otsu=self.otsu,
            water_side=self.water_side,  # type: ignore[arg-type]  # validated by RasterOptions
            land_colors=tuple(parse_color(c, "land_colors") for c in self.land_color or ()),
            water_colors=tuple(parse_color(c, "water_colors") for c in self.water_color or ()),
            color_tolerance=self.color_tolerance,
            min_speck_m2=self.min_speck,
        )
        enc = EncOptions(min_depth_m=self.min_depth, hazard_radius_m=self.hazard_radius, structures=not self.no_structures)
        return WorldRequest(
            area=area,
            charts=chart_names(charts),
            datum=datum,
            chart_options=ChartOptions(layers=tuple(self.layer or ()), raster=raster, enc=enc),
            grid=self.grid(),
            safety_m=self.safety,
            crs=self.crs,
            area_crs=self.area_crs,
        )

    def grid(self) -> GridParams:
        """Grid parameters; the margin is at least sensor range + safety (its default)."""
        # The sensor's range is checked where it is built, the margin by GridParams; safety here first, as the
        # margin's floor needs it (WorldRequest, which owns it, is built after).
        safety = require_at_most(require_non_negative(self.safety, "safety_m"), MAX_DISTANCE_M, "safety_m")
        floor = SensorParams(range_m=self.sensor_range).range_m + safety
        margin = self.margin
        if margin is not None and math.isfinite(margin) and math.isfinite(floor) and margin < floor:
            raise ParameterError(
                "margin_m",
                f"{margin:g} is less than {{}} + {{}} ({floor:g} m): the vehicle going round an obstacle near "
                "the boundary would leave the grid",
                ("range_m", "safety_m"),
            )
        return GridParams(resolution_m=self.resolution, margin_m=floor if margin is None else margin, max_cells=self.max_cells)


Command = TypeVar("Command", bound=Callable[..., None])


def with_world_options(command: Command) -> Command:
    """Give a command the :class:`WorldOptions`, handed to it as its ``world`` argument.

    The command's own parameters come first in its help, then these; its
    ``world`` parameter is filled from them and is not an option itself.
    """
    hints = typing.get_type_hints(WorldOptions, include_extras=True)
    names = [f.name for f in dataclasses.fields(WorldOptions)]
    shared = [
        inspect.Parameter(n, inspect.Parameter.KEYWORD_ONLY, default=getattr(WorldOptions, n), annotation=hints[n]) for n in names
    ]
    own_hints = typing.get_type_hints(command, include_extras=True)
    own = [p.replace(annotation=own_hints.get(p.name, p.annotation)) for p in inspect.signature(command).parameters.values()]

    @functools.wraps(command)
    def run(**kwargs: Any) -> None:
        world = WorldOptions(**{n: kwargs.pop(n) for n in names})
        command(**kwargs, world=world)

    params = [p.replace(kind=inspect.Parameter.KEYWORD_ONLY) for p in own if p.name != "world"] + shared
    run.__signature__ = inspect.Signature(params)  # type: ignore[attr-defined]
    run.__annotations__ = {p.name: p.annotation for p in params}
    del run.__wrapped__  # typer must read the signature above, not the command's
    return typing.cast(Command, run)


#: The CLI option of each library parameter, for messages (see :class:`usvplan.errors.ParameterError`).
OPTION_OF = {
    "spacing_m": "--spacing",
    "angle_deg": "--angle",
    "start": "--start",
    "safety_m": "--safety",
    "resolution_m": "--resolution",
    "margin_m": "--margin",
    "max_cells": "--max-cells",
    "range_m": "--sensor-range",
    "speed_kn": "--speed",
    "turn_rate_deg_s": "--turn-rate",
    "turn_radius_m": "--turn-radius",
    "planner": "--planner",
    "layout": "--sweep",
    "footprint": "--footprint",
    "sweep_width_m": "--sweep-width",
    "min_coverage_pct": "--min-coverage",
    "max_route_points": "--max-route-points",
    "band": "--band",
    "water_values": "--water-values",
    "land_values": "--land-values",
    "threshold": "--threshold",
    "otsu": "--otsu",
    "water_side": "--water-side",
    "land_colors": "--land-color",
    "water_colors": "--water-color",
    "color_tolerance": "--color-tolerance",
    "min_speck_m2": "--min-speck",
    "min_depth_m": "--min-depth",
    "hazard_radius_m": "--hazard-radius",
    "crs": "--crs",
    "area_crs": "--area-crs",
    "charts": "--chart",
    "grid": "--grid",
    "time": "--time",
    "out": "--out",
    "output": "-o",
    "formats": "--formats",
    "datum": "--datum",
    "radius_nm": "--radius",
    "box_nm": "--box",
    "area": "AREA",
    "chart_area": "--area",
    "planners": "--planners",
    "paper": "--paper",
    "repeats": "--repeats",
    "max_mission_items": "--max-mission-items",
    "vehicles": "--vehicles",
    "vehicle": "--vehicle",
    "jobs": "--jobs",
    "scheduler": "--scheduler",
    "tile_km": "--tile-km",
}


def option_name(param: str) -> str:
    """The CLI option a library parameter comes from (the parameter itself when none does)."""
    return OPTION_OF.get(param, param)


def chart_names(charts: list[Path] | None) -> tuple[str, ...]:
    """The charts to read: as given, ``builtin`` spelt out with its provider; the built-in coastline when none."""
    names = [str(p) for p in charts or ()]
    if not names:
        return (f"{builtin.PREFIX}:{builtin.DEFAULT_PROVIDER}",)
    return tuple(
        f"{builtin.PREFIX}:{builtin.provider_of(n).name}" if builtin.is_builtin(n) else n for n in names
    )


def parse_lonlat(text: str, param: str) -> XY:
    """``"121.55,38.83"`` -> ``(121.55, 38.83)``, checked for range."""
    parts = [p.strip() for p in text.split(",")]
    try:
        lon, lat = (float(parts[0]), float(parts[1])) if len(parts) == 2 else (math.nan, math.nan)
    except ValueError:
        lon = lat = math.nan
    if not (math.isfinite(lon) and math.isfinite(lat) and -180 <= lon <= 180 and -90 <= lat <= 90):
        raise ParameterError(param, f"must be LON,LAT in degrees (e.g. 121.55,38.83), not {text!r}")
    return lon, lat


def parse_datum(area: str | None, datum: str | None, radius: float | None, box: float | None, angle: float | None) -> Datum | None:
    """The datum area of ``--datum``/``--radius``/``--box``, or ``None`` for an AREA file (exactly one is needed)."""
    if datum is None:
        if radius is not None or box is not None:
            raise ParameterError("radius_nm" if radius is not None else "box_nm", "needs --datum LON,LAT")
        if area is None:
            raise ParameterError("area", "is needed: a search area file (- for stdin), or --datum LON,LAT with --radius or --box")
        return None
    if area is not None:
        raise ParameterError("datum", f"and an AREA file ({area}) are both given; give one of them")
    lon, lat = parse_lonlat(datum, "datum")
    return Datum(lon=lon, lat=lat, radius_nm=radius, box_nm=box, angle_deg=0.0 if angle is None else angle)
