"""In-memory charts: what the readers of :mod:`usvplan.io` hand to the grid world.

A chart says, for the part of the plane it covers, where the obstacles are.
Two kinds exist, one per way of knowing:

* :class:`VectorChart`: obstacles as shapely geometry in the local metric
  CRS (land polygons, buffered point hazards, and *walls*: lines such as
  open coastlines and piers that the vehicle cannot cross).
* :class:`RasterChart`: a classified raster in its own pixel grid (0
  obstacle, 1 water, 255 no data) with its georeferencing (an affine
  transform, or ground control points), and the same warped onto the world
  grid by its reader: obstacle and coverage masks.

Several charts combine as a union of obstacles: a cell is an obstacle if any
chart covering it says so, water if at least one chart covers it and none
says obstacle, and no data if no chart covers it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import numpy.typing as npt
from affine import Affine
from pyproj import CRS
from shapely.geometry.base import BaseGeometry

#: Cell and pixel classes, the paper's convention (0 obstacle, 1 free) plus no data.
OBSTACLE = 0
WATER = 1
NODATA = 255


@dataclass(frozen=True, eq=False)
class VectorChart:
    """Obstacles as geometry, in the local metric CRS.

    Attributes
    ----------
    source
        The file it was read from, for messages.
    obstacles
        Polygonal obstacles (land, shallow areas, buffered hazards), metres.
    walls
        Lineal obstacles (open coastlines, piers), metres; rasterised so that
        4-connected water cannot pass them.
    coverage
        Where the chart speaks, metres; ``None`` for everywhere (a coastline
        dataset: whatever is not land is water).
    extent
        ``(minx, miny, maxx, maxy)`` of the chart's data in the local CRS,
        used to tell a chart of another place from a chart of open sea.
    lines_enclose_land
        The walls are coastlines: free water that they cut off from the
        search area's sea is land, not a lake (a line-only coastline cannot
        say which side is land otherwise).
    description
        One line on what was read ("9 land polygons, 2 coastline lines").
    """

    source: str
    obstacles: BaseGeometry
    walls: BaseGeometry
    coverage: BaseGeometry | None
    extent: tuple[float, float, float, float] | None
    lines_enclose_land: bool = False
    description: str = ""
    kind: Literal["vector"] = field(default="vector", init=False)


@dataclass(frozen=True, eq=False)
class RasterChart:
    """A binarised raster chart in its own pixel grid.

    Attributes
    ----------
    source
        The file it was read from.
    classes
        ``uint8`` array (rows, cols): :data:`OBSTACLE`, :data:`WATER` or
        :data:`NODATA`.
    crs
        CRS of the transform or of the GCPs.
    transform
        Affine pixel-to-CRS transform, or ``None`` when only GCPs georeference
        the chart.
    gcps
        Ground control points (rasterio ``GroundControlPoint``), or ``None``.
    footprint
        The part of the plane the chart covers (its cutline or its bounds),
        in the local metric CRS.
    pixel_size_m
        Approximate ground size of one pixel, metres.
    obstacle, covered
        On the world grid: cells that are obstacles (half or more of their
        covered area is), and cells the chart covers.
    description
        One line on the binarisation ("palette classes: land 7,6; water 1,8").
    """

    source: str
    classes: npt.NDArray[np.uint8]
    crs: CRS
    transform: Affine | None
    gcps: tuple[object, ...] | None
    footprint: BaseGeometry
    pixel_size_m: float
    obstacle: npt.NDArray[np.bool_]
    covered: npt.NDArray[np.bool_]
    description: str = ""
    kind: Literal["raster"] = field(default="raster", init=False)


Chart = VectorChart | RasterChart
