"""The binary grid world: charts rasterised onto one grid in the local metric CRS.

The grid follows the paper's convention (section 2.1.2): 1 is free water, 0
is an obstacle. Around it this module builds what the planner needs:

* ``free``: water that a chart covers and no chart calls an obstacle;
* ``nodata``: cells no chart covers (treated as obstacles by the planner);
* ``sea``: free cells 4-connected to the search area's sea, the *reachable
  water* (the sea is the free component with the most cells inside the
  area);
* ``safe``: free cells every point of which is more than ``safety_m`` from
  every obstacle (or only their centres, as the paper's grid nodes), and
  whose centre is that far from the grid's edge: where the vehicle's centre
  may be (the paper's safety expansion, figure 7);
* :meth:`GridWorld.near_obstacle`: cells within a distance of an obstacle,
  for the sensor's "anything in range?" test.

Dilations are exact disks. Vector obstacles are buffered as geometry and
rasterised (cell centres within the distance of the true outline); raster
obstacles, cells without data and other masks use a Euclidean distance
transform cropped to where they are. Buffering is the fast path: on the
33 M-cell Dalian region an EDT of the whole grid costs several seconds, the
buffer and rasterise a fraction of one (see ``benchmarks/``).

The grid's geometry is :class:`usvplan.grid.spec.GridSpec`; raster charts
arrive already warped onto it by their reader (:mod:`usvplan.io.raster`).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from functools import cached_property
from typing import Literal

import numpy as np
import numpy.typing as npt
import shapely
from shapely.geometry import box
from shapely.geometry.base import BaseGeometry

from usvplan.chart import Chart, VectorChart
from usvplan.crs import crs_label
from usvplan.errors import AreaOnLandError, FileInputError, ParameterError
from usvplan.geometry import Mask
from usvplan.grid.components import component_in
from usvplan.grid.dilate import dilate_mask, edge_band
from usvplan.grid.spec import GridSpec, rasterize_parts
from usvplan.params import require_non_negative

# Buffers approximate a circle by 4 * quad_segs segments; 16 keeps the
# polygon within 0.2 % of the radius of the true disk (its vertices are on
# the circle, its edges inside it).
_QUAD_SEGS = 16
_BUFFER_SHORTFALL = 0.002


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

    def within(self, spec: GridSpec, distance_m: float, whole_cells: bool = False) -> Mask:
        """Cells whose centre lies within ``distance_m`` of an obstacle (or, with ``whole_cells``, any point).

        Vector obstacles are buffered exactly; mask obstacles are taken as
        their square cells (the centre-to-centre distance transform is grown
        by half a cell). With ``whole_cells`` a cell is marked as soon as any
        point of it is that close: the distance grows by half the cell's
        diagonal (and by half a cell's diagonal more for mask obstacles, and
        by 0.2 % for the buffer's polygon lying inside the true circle), so a
        cell left unmarked keeps the distance everywhere in it. The grid's
        edge is not included here.
        """
        d = require_non_negative(distance_m, "distance_m")
        if whole_cells and d > 0:
            return self._within_cells(spec, d)
        out = np.zeros(spec.shape, dtype=bool)
        if len(self.polygons):
            grown = shapely.buffer(self.polygons, d, quad_segs=_QUAD_SEGS) if d > 0 else self.polygons
            out |= rasterize_parts(spec, grown, all_touched=False)
        if len(self.walls):
            if d > 0:
                out |= rasterize_parts(spec, shapely.buffer(self.walls, d, quad_segs=_QUAD_SEGS), all_touched=False)
            out |= rasterize_parts(spec, self.walls, all_touched=True)
        if self.mask is not None and self.mask.any():
            out |= dilate_mask(self.mask, d + spec.resolution / 2.0 if d > 0 else 0.0, spec.resolution)
        return out

    def _within_cells(self, spec: GridSpec, d: float) -> Mask:
        half_diagonal = spec.resolution * math.sqrt(2.0) / 2.0
        vector = ObstacleSet(polygons=self.polygons, walls=self.walls, mask=None)
        out = vector.within(spec, d * (1.0 + _BUFFER_SHORTFALL) + half_diagonal)
        if self.mask is not None and self.mask.any():
            out |= dilate_mask(self.mask, d + 2.0 * half_diagonal, spec.resolution)
        return out


@dataclass(frozen=True)
class WaterFigures:
    """The grid's size and what lies inside the search area; areas in square metres."""

    rows: int
    cols: int
    cells: int
    area_m2: float
    water_m2: float
    land_m2: float
    nodata_m2: float
    reachable_water_m2: float
    unreachable_water_m2: float
    navigable_water_m2: float

    def rounded(self) -> WaterFigures:
        """These figures alone (not a subclass's) with areas rounded to 0.1 m2, as reports give them."""
        return WaterFigures(
            rows=self.rows,
            cols=self.cols,
            cells=self.cells,
            area_m2=round(self.area_m2, 1),
            water_m2=round(self.water_m2, 1),
            land_m2=round(self.land_m2, 1),
            nodata_m2=round(self.nodata_m2, 1),
            reachable_water_m2=round(self.reachable_water_m2, 1),
            unreachable_water_m2=round(self.unreachable_water_m2, 1),
            navigable_water_m2=round(self.navigable_water_m2, 1),
        )


@dataclass(frozen=True)
class WorldStats(WaterFigures):
    """Figures of a grid world: :class:`WaterFigures` and the grid's cell size, CRS and safety distance."""

    resolution_m: float
    crs: str
    safety_m: float

    def as_dict(self) -> dict[str, float | int | str]:
        """Plain values, rounded for reports (areas to 1 m2)."""
        return {k: round(v, 1) if isinstance(v, float) else v for k, v in self.__dict__.items()}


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
    clearance
        Where ``safe`` keeps the safety distance: at every point of its
        cells, or at their centres (see :func:`build_world`).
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
    clearance: Clearance = "cells"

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
    def navigable_in_area(self) -> Mask:
        """Navigable cells inside the search area: where the lanes may run."""
        return self.navigable & self.area_mask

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


Clearance = Literal["cells", "centres"]


def build_world(
    area: BaseGeometry, charts: list[Chart], spec: GridSpec, safety_m: float, clearance: Clearance = "cells"
) -> GridWorld:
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
    clearance
        Where the safety distance is kept: ``"cells"`` (the default), at
        every point of a safe cell, so that any way over safe cells keeps it
        from the chart's own geometry; ``"centres"``, at the cells' centres
        only (the paper's grid nodes, for its test worlds).

    Raises
    ------
    FileInputError
        A chart does not overlap the search area.
    InputError
        The search area holds no free water.
    """
    safety = require_non_negative(safety_m, "safety_m")
    if not charts:
        raise ParameterError("charts", "must hold at least one chart")
    for chart in charts:
        _check_overlap(chart, area, spec)
    burnt = _burn(charts, spec)
    nodata = ~burnt.covered
    free = burnt.covered & ~burnt.obstacle
    area_mask = spec.rasterize(area)
    if not area_mask.any():
        # An area thinner than a cell still has its centre cell.
        cx, cy = area.representative_point().coords[0]
        r, c = spec.rowcol(cx, cy)
        area_mask[int(r), int(c)] = True
    sea = component_in(free, area_mask)
    if not sea.any():
        raise AreaOnLandError("the search area has no free water: it lies entirely on land or obstacles in the chart(s)")
    if burnt.encloses:
        # Coastline lines cut the plane; water they cut off from the sea is
        # land. It needs no dilation of its own: it is bounded by walls,
        # polygons and the grid edge, whose dilations cover its surroundings.
        free = sea.copy()
    mask_obstacles = burnt.cell_obstacles | nodata
    obstacles = ObstacleSet(
        polygons=np.asarray(burnt.polygons, dtype=object),
        walls=np.asarray(burnt.walls, dtype=object),
        mask=mask_obstacles if mask_obstacles.any() else None,
    )
    safe = free & ~obstacles.within(spec, safety, whole_cells=clearance == "cells") & ~edge_band(spec, safety)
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
        clearance=clearance,
    )


def cropped(world: GridWorld, spec: GridSpec) -> GridWorld:
    """``world`` on a grid that lies inside its own, cells aligned: what the narrower grid would hold.

    What needs no chart is redone on the crop: the sea labelled again and
    the band along the new edge made unsafe. Water that coastline lines
    cut off on the wider grid stays land, so a crop never joins more than
    the narrower grid would. Cheap (labellings only): for trying narrower
    grids without reading and rasterising the charts again.
    """
    big = world.spec
    c0 = int(round((spec.west - big.west) / big.resolution))
    r0 = int(round((big.north - spec.north) / big.resolution))
    if spec.resolution != big.resolution or c0 < 0 or r0 < 0 or r0 + spec.rows > big.rows or c0 + spec.cols > big.cols:
        raise ValueError("the crop's grid must lie inside the world's, at its resolution")
    win = (slice(r0, r0 + spec.rows), slice(c0, c0 + spec.cols))
    free, area_mask = world.free[win], world.area_mask[win]
    obstacles = world.obstacles
    mask = None if obstacles.mask is None else obstacles.mask[win]
    return dataclasses.replace(
        world, spec=spec, free=free, nodata=world.nodata[win], area_mask=area_mask, sea=component_in(free, area_mask),
        safe=world.safe[win] & ~edge_band(spec, world.safety_m), obstacles=dataclasses.replace(obstacles, mask=mask),
    )


@dataclass(frozen=True, eq=False)
class _Burnt:
    """The charts on the grid: obstacle and covered cells, and the obstacles as they came."""

    obstacle: Mask
    covered: Mask
    cell_obstacles: Mask
    polygons: list[BaseGeometry]
    walls: list[BaseGeometry]
    encloses: bool


def _burn(charts: list[Chart], spec: GridSpec) -> _Burnt:
    """Every chart's obstacles and coverage on the grid (a union of obstacles)."""
    obstacle = np.zeros(spec.shape, dtype=bool)
    covered = np.zeros(spec.shape, dtype=bool)
    cell_obstacles = np.zeros(spec.shape, dtype=bool)
    polygons: list[BaseGeometry] = []
    walls: list[BaseGeometry] = []
    encloses = False
    for chart in charts:
        if isinstance(chart, VectorChart):
            polys = [g for g in shapely.get_parts(chart.obstacles) if not g.is_empty]
            lines = [g for g in shapely.get_parts(chart.walls) if not g.is_empty]
            polygons += polys
            walls += lines
            obstacle |= rasterize_parts(spec, np.asarray(polys, dtype=object), all_touched=False)
            obstacle |= rasterize_parts(spec, np.asarray(lines, dtype=object), all_touched=True)
            covered |= True if chart.coverage is None else spec.rasterize(chart.coverage)
            encloses |= chart.lines_enclose_land
        else:
            obstacle |= chart.obstacle
            covered |= chart.covered
            cell_obstacles |= chart.obstacle
    return _Burnt(obstacle, covered, cell_obstacles, polygons, walls, encloses)
