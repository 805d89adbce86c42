"""Loading a grid world from files: search area, local CRS, charts, grid.

The one place where the order matters: the area is read first, because its
centroid chooses the local CRS and its bounds the grid, and only then are
the charts read, over the grid's window only.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from pyproj import CRS
from shapely.geometry.base import BaseGeometry

from usvplan.chart import Chart
from usvplan.crs import parse_crs, utm_crs_for
from usvplan.errors import AreaOnLandError, FileInputError
from usvplan.grid.spec import GridSpec, grid_spec_for
from usvplan.io.charts import read_charts
from usvplan.io.vector import AreaInput, read_area
from usvplan.params import ChartOptions, GridParams, require_non_negative
from usvplan.world import GridWorld, build_world


@dataclass(frozen=True)
class WorldRequest:
    """What to load.

    Attributes
    ----------
    area
        Search area file (``-`` for stdin).
    charts
        Chart files.
    chart_options
        Layer, raster and ENC options.
    grid
        Resolution, margin and cell budget.
    safety_m
        Safety distance, metres.
    crs
        Planning CRS as the user gave it, or ``None`` for the UTM zone of
        the area's centroid.
    area_crs
        CRS of a CRS-less area file.
    """

    area: str
    charts: tuple[str, ...]
    chart_options: ChartOptions = field(default_factory=ChartOptions)
    grid: GridParams = field(default_factory=GridParams)
    safety_m: float = 20.0
    crs: str | None = None
    area_crs: str | None = None

    def __post_init__(self) -> None:
        require_non_negative(self.safety_m, "safety_m")


@dataclass(frozen=True, eq=False)
class LoadedWorld:
    """A grid world with what it was made from."""

    world: GridWorld
    area_input: AreaInput
    area_local: BaseGeometry
    charts: list[Chart]
    crs: CRS
    spec: GridSpec


def local_crs_for(area: AreaInput, crs: str | None) -> CRS:
    """The planning CRS: the user's, or the UTM zone of the area's centroid."""
    if crs is not None:
        return parse_crs(crs)
    c = area.lonlat().centroid
    return utm_crs_for(c.x, c.y)


def load_world(req: WorldRequest) -> LoadedWorld:
    """Read the area and charts and build the grid world."""
    safety = req.safety_m
    area_input = read_area(req.area, area_crs=req.area_crs)
    crs = local_crs_for(area_input, req.crs)
    area_local = area_input.to(crs)
    spec = grid_spec_for(area_local, req.grid, crs)
    west, south, east, north = spec.bounds
    # Read a little beyond the grid: obstacles just off it still push the
    # safety expansion onto it.
    pad = safety + 2 * spec.resolution
    window = (west - pad, south - pad, east + pad, north + pad)
    charts = read_charts(req.charts, spec, window, req.chart_options)
    try:
        world = build_world(area_local, charts, spec, safety)
    except AreaOnLandError:
        raise FileInputError(
            area_input.source, "the search area has no free water: it lies entirely on land or obstacles in the chart(s)"
        ) from None
    return LoadedWorld(world=world, area_input=area_input, area_local=area_local, charts=charts, crs=crs, spec=spec)
