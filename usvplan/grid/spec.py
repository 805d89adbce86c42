"""The grid's geometry: north-up square cells in the local metric CRS.

Cells are square, ``resolution`` metres; row 0 is the north edge; cell edges
fall on multiples of the resolution, so the same area gives the same grid on
every run. A cell is inside a polygon when its centre is (rasterio's rule);
lines mark every cell they touch.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import rasterio.features
import shapely
from affine import Affine
from pyproj import CRS
from shapely.geometry import box
from shapely.geometry.base import BaseGeometry

from usvplan.errors import GridTooLargeError
from usvplan.geometry import Mask
from usvplan.params import GridParams


@dataclass(frozen=True)
class GridSpec:
    """Geometry of the grid: north-up square cells in a projected CRS.

    Attributes
    ----------
    west, north
        Coordinates of the grid's north-west corner, metres (local CRS).
    resolution
        Cell size, metres.
    rows, cols
        Grid shape.
    crs
        The local metric CRS.
    """

    west: float
    north: float
    resolution: float
    rows: int
    cols: int
    crs: CRS

    @property
    def shape(self) -> tuple[int, int]:
        """``(rows, cols)``."""
        return (self.rows, self.cols)

    @property
    def cells(self) -> int:
        """Number of cells."""
        return self.rows * self.cols

    @property
    def cell_area_m2(self) -> float:
        """Area of one cell, square metres."""
        return self.resolution * self.resolution

    @property
    def transform(self) -> Affine:
        """Affine transform from (col, row) to (x, y) of cell corners."""
        return Affine(self.resolution, 0.0, self.west, 0.0, -self.resolution, self.north)

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """``(west, south, east, north)``, metres."""
        return (
            self.west,
            self.north - self.rows * self.resolution,
            self.west + self.cols * self.resolution,
            self.north,
        )

    def box(self) -> BaseGeometry:
        """The grid's outline as a polygon."""
        return box(*self.bounds)

    def rowcol(self, x: npt.ArrayLike, y: npt.ArrayLike) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.int64]]:
        """Cell indices containing points (may fall outside the grid)."""
        col = np.floor((np.asarray(x, dtype=np.float64) - self.west) / self.resolution).astype(np.int64)
        row = np.floor((self.north - np.asarray(y, dtype=np.float64)) / self.resolution).astype(np.int64)
        return row, col

    def xy(self, row: npt.ArrayLike, col: npt.ArrayLike) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """Centres of cells, metres."""
        x = self.west + (np.asarray(col, dtype=np.float64) + 0.5) * self.resolution
        y = self.north - (np.asarray(row, dtype=np.float64) + 0.5) * self.resolution
        return x, y

    def contains_rc(self, row: npt.ArrayLike, col: npt.ArrayLike) -> npt.NDArray[np.bool_]:
        """Whether cell indices lie on the grid."""
        r = np.asarray(row)
        c = np.asarray(col)
        return (r >= 0) & (r < self.rows) & (c >= 0) & (c < self.cols)

    def rasterize(self, geom: BaseGeometry | None, all_touched: bool = False) -> Mask:
        """Cells whose centre is inside ``geom`` (or that it touches)."""
        if geom is None or geom.is_empty:
            return np.zeros(self.shape, dtype=bool)
        return rasterize_parts(self, np.asarray(shapely.get_parts(geom), dtype=object), all_touched)


def rasterize_parts(spec: GridSpec, parts: npt.NDArray[np.object_], all_touched: bool = False) -> Mask:
    """Cells whose centre is inside any of ``parts`` (or that one touches)."""
    shapes = [(g, 1) for g in parts if g is not None and not g.is_empty]
    if not shapes:
        return np.zeros(spec.shape, dtype=bool)
    burned = rasterio.features.rasterize(
        shapes, out_shape=spec.shape, transform=spec.transform, fill=0, dtype="uint8", all_touched=all_touched
    )
    # Burned as 0 and 1, so the bytes already are booleans.
    return np.asarray(burned.view(np.bool_))


def grid_spec_for(area: BaseGeometry, params: GridParams, crs: CRS) -> GridSpec:
    """The grid covering ``area`` plus the margin, aligned to whole cells.

    Raises
    ------
    GridTooLargeError
        When the grid would exceed ``params.max_cells``; the error names a
        resolution that fits.
    """
    res = params.resolution_m
    spec = _spec(area.bounds, res, params.margin_m, crs, params.widen_m)
    if spec.cells > params.max_cells:
        raise GridTooLargeError(spec.cells, params.max_cells, res, fitting_resolution(area, params, crs))
    return spec


def cells_for(area: BaseGeometry, params: GridParams, crs: CRS) -> int:
    """Cells the grid covering ``area`` plus the margin would have, whatever the budget."""
    return _spec(area.bounds, params.resolution_m, params.margin_m, crs, params.widen_m).cells


def coarser_to_fit(area: BaseGeometry, params: GridParams, crs: CRS, cells: int) -> GridParams:
    """``params`` with the resolution a whole multiple coarser, so the grid over ``area`` has at most ``cells`` cells."""
    n = cells_for(area, params, crs)
    if n <= cells:
        return params
    return dataclasses.replace(params, resolution_m=params.resolution_m * math.ceil(math.sqrt(n / cells)))


def _spec(
    bounds: tuple[float, float, float, float], res: float, margin: float, crs: CRS, widen: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
) -> GridSpec:
    minx, miny, maxx, maxy = bounds
    w, s, e, n = widen
    west = math.floor((minx - margin - w) / res) * res
    east = math.ceil((maxx + margin + e) / res) * res
    south = math.floor((miny - margin - s) / res) * res
    north = math.ceil((maxy + margin + n) / res) * res
    cols = max(int(round((east - west) / res)), 1)
    rows = max(int(round((north - south) / res)), 1)
    return GridSpec(west=west, north=north, resolution=res, rows=rows, cols=cols, crs=crs)


def fitting_resolution(area: BaseGeometry, params: GridParams, crs: CRS) -> float:
    """The smallest 'round' resolution (1, 2, 2.5, 5 x 10^k m) whose grid fits the budget."""
    ww, ws, we, wn = params.widen_m
    w = area.bounds[2] - area.bounds[0] + 2 * params.margin_m + ww + we
    h = area.bounds[3] - area.bounds[1] + 2 * params.margin_m + ws + wn
    guess = math.sqrt(w * h / params.max_cells)
    exp = math.floor(math.log10(guess)) - 1
    for _ in range(40):
        for m in (1.0, 2.0, 2.5, 5.0):
            r = m * 10.0**exp
            if r >= guess * 0.99 and _spec(area.bounds, r, params.margin_m, crs, params.widen_m).cells <= params.max_cells:
                return float(f"{r:.6g}")
        exp += 1
    return float(f"{guess * 2:.3g}")
