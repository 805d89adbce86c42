"""The binary grid world: charts rasterised onto one grid in the local metric CRS.

The grid follows the paper's convention (section 2.1.2): 1 is free water, 0
is an obstacle. Around it this module builds what the planner needs:

* ``free``: water that a chart covers and no chart calls an obstacle;
* ``nodata``: cells no chart covers (treated as obstacles by the planner);
* ``sea``: free cells 4-connected to the search area's sea, the *reachable
  water* (the sea is the free component with the most cells inside the
  area);
* ``safe``: free cells whose centre is more than ``safety_m`` from every
  obstacle and from the grid's edge, where the vehicle's centre may be (the
  paper's safety expansion, figure 7);
* :meth:`GridWorld.near_obstacle`: cells within a distance of an obstacle,
  for the sensor's "anything in range?" test.

Dilations are exact disks. Vector obstacles are buffered as geometry and
rasterised (cell centres within the distance of the true outline); raster
obstacles, cells without data and other masks use a Euclidean distance
transform cropped to where they are. Buffering is the fast path: on the
33 M-cell Dalian region an EDT of the whole grid costs several seconds, the
buffer and rasterise a fraction of one (see ``benchmarks/``).

Cells are square, ``resolution`` metres; row 0 is the north edge; a cell is
inside a polygon when its centre is.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import numpy.typing as npt
import rasterio.crs
import rasterio.features
import rasterio.warp
import shapely
from affine import Affine
from pyproj import CRS
from scipy import ndimage
from shapely.geometry import box
from shapely.geometry.base import BaseGeometry

from usvplan.chart import NODATA, OBSTACLE, Chart, RasterChart, VectorChart
from usvplan.errors import FileInputError, GridTooLargeError, InputError, ParameterError
from usvplan.io.crs import crs_label
from usvplan.params import GridParams, require_non_negative

Mask = npt.NDArray[np.bool_]

_FOUR = ndimage.generate_binary_structure(2, 1)

# Buffers approximate a circle by 4 * quad_segs segments; 16 keeps the
# polygon within 0.2 % of the radius of the true disk.
_QUAD_SEGS = 16


class AreaOnLandError(InputError):
    """The search area holds no free water cell."""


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
        out = np.zeros(self.shape, dtype=bool)
        if geom is None or geom.is_empty:
            return out
        parts = [g for g in shapely.get_parts(geom) if not g.is_empty]
        if not parts:
            return out
        burned = rasterio.features.rasterize(
            ((g, 1) for g in parts),
            out_shape=self.shape,
            transform=self.transform,
            fill=0,
            dtype="uint8",
            all_touched=all_touched,
        )
        return burned.astype(bool)


def grid_spec_for(area: BaseGeometry, params: GridParams, crs: CRS) -> GridSpec:
    """The grid covering ``area`` plus the margin, aligned to whole cells.

    Cell edges fall on multiples of the resolution in the local CRS, so the
    same area gives the same grid on every run.

    Raises
    ------
    GridTooLargeError
        When the grid would exceed ``params.max_cells``; the error names a
        resolution that fits.
    """
    res = params.resolution_m
    spec = _spec(area.bounds, res, params.margin_m, crs)
    if spec.cells > params.max_cells:
        raise GridTooLargeError(spec.cells, params.max_cells, res, _fitting_resolution(area, params, crs))
    return spec


def _spec(bounds: tuple[float, float, float, float], res: float, margin: float, crs: CRS) -> GridSpec:
    minx, miny, maxx, maxy = bounds
    west = math.floor((minx - margin) / res) * res
    east = math.ceil((maxx + margin) / res) * res
    south = math.floor((miny - margin) / res) * res
    north = math.ceil((maxy + margin) / res) * res
    cols = max(int(round((east - west) / res)), 1)
    rows = max(int(round((north - south) / res)), 1)
    return GridSpec(west=west, north=north, resolution=res, rows=rows, cols=cols, crs=crs)


def _fitting_resolution(area: BaseGeometry, params: GridParams, crs: CRS) -> float:
    """The smallest 'round' resolution (1, 2, 2.5, 5 x 10^k m) whose grid fits the budget."""
    w = area.bounds[2] - area.bounds[0] + 2 * params.margin_m
    h = area.bounds[3] - area.bounds[1] + 2 * params.margin_m
    guess = math.sqrt(w * h / params.max_cells)
    exp = math.floor(math.log10(guess)) - 1
    for _ in range(40):
        for m in (1.0, 2.0, 2.5, 5.0):
            r = m * 10.0**exp
            if r >= guess * 0.99 and _spec(area.bounds, r, params.margin_m, crs).cells <= params.max_cells:
                return float(f"{r:.6g}")
        exp += 1
    return float(f"{guess * 2:.3g}")


@dataclass(frozen=True, eq=False)
class ObstacleSet:
    """Everything that is an obstacle, kept in the form it came in.

    Attributes
    ----------
    polygons
        Polygonal obstacles from vector charts, metres.
    walls
        Lineal obstacles from vector charts, metres.
    mask
        Obstacle cells known only as cells (raster charts, no data,
        coastline-enclosed land), or ``None``.
    """

    polygons: npt.NDArray[np.object_]
    walls: npt.NDArray[np.object_]
    mask: Mask | None

    def within(self, spec: GridSpec, distance_m: float) -> Mask:
        """Cells whose centre lies within ``distance_m`` of an obstacle.

        Vector obstacles are buffered exactly; mask obstacles are taken as
        their square cells (the centre-to-centre distance transform is grown
        by half a cell). The grid's edge is not included here.
        """
        d = require_non_negative(distance_m, "distance")
        out = np.zeros(spec.shape, dtype=bool)
        if len(self.polygons):
            grown = shapely.buffer(self.polygons, d, quad_segs=_QUAD_SEGS) if d > 0 else self.polygons
            out |= _rasterize_parts(spec, grown, all_touched=False)
        if len(self.walls):
            if d > 0:
                out |= _rasterize_parts(spec, shapely.buffer(self.walls, d, quad_segs=_QUAD_SEGS), all_touched=False)
            out |= _rasterize_parts(spec, self.walls, all_touched=True)
        if self.mask is not None and self.mask.any():
            out |= dilate_mask(self.mask, d + spec.resolution / 2.0 if d > 0 else 0.0, spec.resolution)
        return out


def _rasterize_parts(spec: GridSpec, parts: npt.NDArray[np.object_], all_touched: bool) -> Mask:
    shapes = [(g, 1) for g in parts if g is not None and not g.is_empty]
    if not shapes:
        return np.zeros(spec.shape, dtype=bool)
    burned = rasterio.features.rasterize(
        shapes, out_shape=spec.shape, transform=spec.transform, fill=0, dtype="uint8", all_touched=all_touched
    )
    return burned.astype(bool)


def dilate_mask(mask: Mask, distance_m: float, resolution_m: float) -> Mask:
    """Cells whose centre is within ``distance_m`` of the centre of a ``mask`` cell.

    The Euclidean distance transform runs only over the bounding box of
    ``mask`` grown by the distance, so a few obstacle cells cost little.
    """
    if distance_m <= 0 or not mask.any():
        return mask.copy()
    pad = int(math.ceil(distance_m / resolution_m)) + 1
    rows = np.flatnonzero(mask.any(axis=1))
    cols = np.flatnonzero(mask.any(axis=0))
    r0, r1 = max(int(rows[0]) - pad, 0), min(int(rows[-1]) + pad + 1, mask.shape[0])
    c0, c1 = max(int(cols[0]) - pad, 0), min(int(cols[-1]) + pad + 1, mask.shape[1])
    crop = mask[r0:r1, c0:c1]
    dist = ndimage.distance_transform_edt(~crop, sampling=resolution_m)
    out = np.zeros_like(mask)
    out[r0:r1, c0:c1] = dist <= distance_m
    return out


def edge_band(spec: GridSpec, distance_m: float) -> Mask:
    """Cells whose centre is within ``distance_m`` of the grid's outer edge."""
    out = np.zeros(spec.shape, dtype=bool)
    k = int(math.floor(distance_m / spec.resolution + 0.5))
    k = max(k, 1) if distance_m > 0 else 0
    if k:
        out[:k, :] = True
        out[-k:, :] = True
        out[:, :k] = True
        out[:, -k:] = True
    return out


@dataclass(frozen=True)
class WorldStats:
    """Figures of a grid world; areas in square metres inside the search area."""

    rows: int
    cols: int
    cells: int
    resolution_m: float
    crs: str
    area_m2: float
    water_m2: float
    land_m2: float
    nodata_m2: float
    reachable_water_m2: float
    unreachable_water_m2: float
    navigable_water_m2: float
    safety_m: float

    def as_dict(self) -> dict[str, float | int | str]:
        """Plain values, rounded for reports (areas to 1 m2)."""
        out: dict[str, float | int | str] = {}
        for k, v in self.__dict__.items():
            out[k] = round(v, 1) if isinstance(v, float) else v
        return out


@dataclass(frozen=True, eq=False)
class GridWorld:
    """The binary grid world and what is derived from it.

    Attributes
    ----------
    spec
        Grid geometry.
    area
        The search area, metres (local CRS).
    free
        Charted water that no chart calls an obstacle (the paper's 1).
    nodata
        Cells no chart covers.
    area_mask
        Cells whose centre is inside the search area.
    sea
        Reachable water: free cells 4-connected to the search area's sea.
    safe
        Free cells whose centre is more than ``safety_m`` from any obstacle,
        any cell without data and the grid's edge.
    safety_m
        The safety distance D_safe, metres.
    obstacles
        The obstacles, for further dilations.
    """

    spec: GridSpec
    area: BaseGeometry
    free: Mask
    nodata: Mask
    area_mask: Mask
    sea: Mask
    safe: Mask
    safety_m: float
    obstacles: ObstacleSet

    @property
    def grid(self) -> npt.NDArray[np.uint8]:
        """The binary grid, ``uint8``: 1 free water, 0 obstacle or no data."""
        return self.free.astype(np.uint8)

    @cached_property
    def navigable(self) -> Mask:
        """Safe cells 4-connected to the largest safe component inside the area.

        Where the vehicle's centre can go from the search area's sea while
        keeping the safety distance.
        """
        return component_in(self.safe, self.area_mask)

    @cached_property
    def searchable(self) -> Mask:
        """Reachable water inside the search area: the water a search must cover."""
        return self.sea & self.area_mask

    @cached_property
    def water_cells(self) -> tuple[int, int]:
        """Free water cells inside the search area: all of them, and the reachable ones."""
        return int(np.count_nonzero(self.free & self.area_mask)), int(np.count_nonzero(self.searchable))

    def near_obstacle(self, distance_m: float) -> Mask:
        """Cells within ``distance_m`` of an obstacle, no-data cell or the grid edge."""
        return self.obstacles.within(self.spec, distance_m) | edge_band(self.spec, distance_m)

    def stats(self) -> WorldStats:
        """Cells, water, land, reachable and navigable water inside the area."""
        a = self.spec.cell_area_m2
        inside = self.area_mask
        water, reach = self.water_cells
        nodata = int(np.count_nonzero(self.nodata & inside))
        land = int(np.count_nonzero(inside)) - water - nodata
        nav = int(np.count_nonzero(self.navigable & inside))
        return WorldStats(
            rows=self.spec.rows,
            cols=self.spec.cols,
            cells=self.spec.cells,
            resolution_m=self.spec.resolution,
            crs=crs_label(self.spec.crs),
            area_m2=float(self.area.area),
            water_m2=water * a,
            land_m2=land * a,
            nodata_m2=nodata * a,
            reachable_water_m2=reach * a,
            unreachable_water_m2=(water - reach) * a,
            navigable_water_m2=nav * a,
            safety_m=self.safety_m,
        )


def _check_overlap(chart: Chart, area: BaseGeometry, spec: GridSpec) -> None:
    """Refuse a chart that says nothing about the search area."""
    if isinstance(chart, VectorChart):
        if chart.coverage is not None:
            if not chart.coverage.intersects(area):
                raise FileInputError(chart.source, "the chart's coverage does not overlap the search area")
        elif chart.extent is None or not box(*chart.extent).intersects(box(*spec.bounds)):
            raise FileInputError(chart.source, "the chart has no data in or near the search area")
    elif not chart.footprint.intersects(area):
        raise FileInputError(chart.source, "the chart does not overlap the search area")


def _warp_raster(chart: RasterChart, spec: GridSpec) -> tuple[Mask, Mask]:
    """Obstacle and coverage masks of a raster chart on the grid.

    The obstacle fraction of the chart pixels under each cell is averaged;
    a cell is an obstacle when half or more of its covered area is.
    """
    src = np.where(chart.classes == NODATA, np.nan, chart.classes == OBSTACLE).astype(np.float32)
    dst = np.full(spec.shape, np.nan, dtype=np.float32)
    dst_crs = rasterio.crs.CRS.from_wkt(spec.crs.to_wkt())
    src_crs = rasterio.crs.CRS.from_wkt(chart.crs.to_wkt())
    kwargs: dict[str, object] = {}
    if chart.transform is not None:
        kwargs["src_transform"] = chart.transform
    else:
        kwargs["gcps"] = list(chart.gcps or ())
    rasterio.warp.reproject(
        source=src,
        destination=dst,
        src_crs=src_crs,
        src_nodata=np.nan,
        dst_transform=spec.transform,
        dst_crs=dst_crs,
        dst_nodata=np.nan,
        resampling=rasterio.warp.Resampling.average,
        **kwargs,
    )
    covered = ~np.isnan(dst) & spec.rasterize(chart.footprint)
    obstacle = covered & (np.nan_to_num(dst, nan=0.0) >= 0.5)
    return obstacle, covered


def build_world(area: BaseGeometry, charts: list[Chart], spec: GridSpec, safety_m: float) -> GridWorld:
    """Rasterise charts into the grid world around a search area.

    Parameters
    ----------
    area
        Search area, metres (local CRS).
    charts
        Charts in the local CRS (see :mod:`usvplan.io.charts`); obstacles
        combine as a union.
    spec
        The grid (see :func:`grid_spec_for`).
    safety_m
        Safety distance D_safe, metres.

    Raises
    ------
    FileInputError
        A chart does not overlap the search area.
    InputError
        The search area holds no free water.
    """
    safety = require_non_negative(safety_m, "--safety")
    if not charts:
        raise ParameterError("no chart given")
    for chart in charts:
        _check_overlap(chart, area, spec)

    obstacle = np.zeros(spec.shape, dtype=bool)
    covered = np.zeros(spec.shape, dtype=bool)
    polygons: list[BaseGeometry] = []
    walls: list[BaseGeometry] = []
    mask_obstacles = np.zeros(spec.shape, dtype=bool)
    encloses = False
    for chart in charts:
        if isinstance(chart, VectorChart):
            polys = [g for g in shapely.get_parts(chart.obstacles) if not g.is_empty]
            lines = [g for g in shapely.get_parts(chart.walls) if not g.is_empty]
            polygons += polys
            walls += lines
            obstacle |= _rasterize_parts(spec, np.asarray(polys, dtype=object), all_touched=False)
            obstacle |= _rasterize_parts(spec, np.asarray(lines, dtype=object), all_touched=True)
            covered |= True if chart.coverage is None else spec.rasterize(chart.coverage)
            encloses |= chart.lines_enclose_land
        else:
            obs, cov = _warp_raster(chart, spec)
            obstacle |= obs
            covered |= cov
            mask_obstacles |= obs
    nodata = ~covered
    free = covered & ~obstacle
    area_mask = spec.rasterize(area)
    if not area_mask.any():
        # An area thinner than a cell still has its centre cell.
        cx, cy = area.representative_point().coords[0]
        r, c = spec.rowcol(cx, cy)
        area_mask[int(r), int(c)] = True

    sea = component_in(free, area_mask)
    if not sea.any():
        raise AreaOnLandError("the search area has no free water: it lies entirely on land or obstacles in the chart(s)")
    if encloses:
        # Coastline lines cut the plane; water they cut off from the sea is
        # land. It needs no dilation of its own: it is bounded by walls,
        # polygons and the grid edge, whose dilations cover its surroundings.
        free = sea.copy()
    mask_obstacles |= nodata
    obstacles = ObstacleSet(
        polygons=np.asarray(polygons, dtype=object),
        walls=np.asarray(walls, dtype=object),
        mask=mask_obstacles if mask_obstacles.any() else None,
    )
    safe = free & ~obstacles.within(spec, safety) & ~edge_band(spec, safety)
    return GridWorld(
        spec=spec,
        area=area,
        free=free,
        nodata=nodata,
        area_mask=area_mask,
        sea=sea,
        safe=safe,
        safety_m=safety,
        obstacles=obstacles,
    )


def component_in(mask: Mask, area_mask: Mask) -> Mask:
    """The 4-connected component of ``mask`` with the most cells inside ``area_mask``.

    On big areas the cells are counted on a regular lattice of about a
    million of them: labelling is exact, only the vote is sampled, and it
    can differ from the exact count only between components of nearly equal
    size inside the area. Empty if ``mask`` has no cell inside the area.
    """
    labels, n = ndimage.label(mask, structure=_FOUR)
    if n == 0:
        return np.zeros(mask.shape, dtype=bool)
    inside = int(np.count_nonzero(area_mask))
    step = max(1, int(math.sqrt(inside / 1_000_000)))
    sub_labels = labels[::step, ::step]
    sub_area = area_mask[::step, ::step]
    if not sub_area.any():
        sub_labels, sub_area = labels, area_mask
    counts = np.bincount(np.where(sub_area, sub_labels, 0).ravel(), minlength=n + 1)
    counts[0] = 0
    best = int(np.argmax(counts))
    if counts[best] == 0:
        return np.zeros(mask.shape, dtype=bool)
    return np.asarray(labels == best)
