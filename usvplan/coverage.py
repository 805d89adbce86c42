"""Coverage of the search: what the route searched, what it missed, and the IAMSAR figures.

The searched area is the water within the footprint's radius of the route
as sailed: half the sweep width W (IAMSAR's W, ``--sweep-width``; by
default what the sensor sweeps: its inner square's side R sqrt(2) for the
``swath``, the default, or its disk's diameter 2 R for ``disk``), inside
the search area, on reachable water (connected to the area's sea). A track
spacing S wider than W leaves strips between the lanes unsearched, and the
coverage falls as the coverage factor C = W / S does.

It is measured on the grid: the route, thinned to a quarter cell, is cut
into chunks of 32 points, each chunk's footprint (the chunk buffered by the
radius) is rasterised, and a cell is searched when its centre is in one.
Buffering the whole route as one line would make GEOS union every overlap
of a 10,000 km route (40 s on the Dalian region); one capsule per segment
would cost seconds in Python handing 70,000 polygons to rasterio. The
chunks are buffered on every core (GEOS releases the GIL).

Legs sailed later (gap-filling transits) are added to a
:class:`CoverageMeter`, which relabels only the missed patches they reach
instead of measuring the whole grid again; the result is the one a fresh
labelling gives (tested).

Probability of detection, from the coverage factor C = W / S (W the sweep
width: the inner square's side R sqrt(2) for the swath footprint, 2 R for
the disk; S the track spacing), on the two IAMSAR curves: the inverse cube
("ideal", ``erf(sqrt(pi)/2 C)``) and random search (``1 - exp(-C)``).
"""

from __future__ import annotations

import math
import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import numpy.typing as npt
import rasterio.enums
import rasterio.features
import shapely
from scipy import ndimage
from shapely.geometry import LineString, shape
from shapely.geometry.base import BaseGeometry

from usvplan.geometry import Mask, Points
from usvplan.grid.components import EIGHT as _EIGHT
from usvplan.grid.dilate import near_within
from usvplan.world import GridWorld

Footprint = Literal["swath", "disk"]
#: The footprints a coverage can be measured with.
FOOTPRINTS: tuple[Footprint, ...] = ("swath", "disk")
_CHUNK = 32


@dataclass(frozen=True)
class BandPrecision:
    """How closely the band round a route is drawn before it is burned into the grid.

    Attributes
    ----------
    thin_cells
        The route is thinned to within this many cells: a curve's chords cut
        inside it, and the band's edge comes in by as much.
    quad_segs
        Segments per quarter circle of the band's round ends and turns: their
        polygon lies inside the true circle by r (1 - cos(pi / (4 quad_segs))).
    """

    thin_cells: float
    quad_segs: int


#: What the report measures: within 1 m and 0.17 m at 20 m cells and r = 141 m. At ROUGH, the skerry's
#: route was measured 0.03 and 0.007 km2 short, at the tips of its U-turns; this is as fast.
EXACT = BandPrecision(thin_cells=0.05, quad_segs=16)
#: What the chart-aware layout's gap rounds measure, their aims set in its terms (``usvplan.sweep.layout``).
ROUGH = BandPrecision(thin_cells=0.25, quad_segs=6)


def sweep_width(footprint: Footprint, sensor_range_m: float, given_m: float | None = None) -> float:
    """Sweep width W, metres: as given (``--sweep-width``), else the inner square's side (swath) or the sensor disk's diameter."""
    if given_m is not None:
        return given_m
    return sensor_range_m * math.sqrt(2.0) if footprint == "swath" else 2.0 * sensor_range_m


def footprint_radius(footprint: Footprint, sensor_range_m: float, sweep_width_m: float | None = None) -> float:
    """Radius of the searched band round the route, metres: half the sweep width W."""
    return sweep_width(footprint, sensor_range_m, sweep_width_m) / 2.0


def pod_inverse_cube(c: float) -> float:
    """POD of a parallel sweep at coverage factor C on the inverse cube ('ideal') curve."""
    return math.erf(math.sqrt(math.pi) / 2.0 * c)


def pod_random(c: float) -> float:
    """POD at coverage factor C on the random search curve."""
    return 1.0 - math.exp(-c)


def searched_mask(world: GridWorld, route: Points, radius_m: float, precision: BandPrecision = EXACT) -> Mask:
    """Cells whose centre is within ``radius_m`` of the route (any cell, land or water), to within ``precision``."""
    out = np.zeros(world.spec.shape, dtype=bool)
    if len(route) == 0:
        return out
    if len(route) == 1:
        route = np.vstack([route, route])
    elif len(route) > 2:
        # The curves of a smoothed route are many points, and most can go.
        thin = shapely.simplify(LineString(route), world.spec.resolution * precision.thin_cells, preserve_topology=False)
        route = np.asarray(thin.coords)
    # The route in chunks of 32 points, each buffered as one line: GEOS
    # unions a chunk's overlaps cheaply, and a few thousand polygons cross
    # into rasterio far faster than one capsule per segment.
    chunks = np.asarray([LineString(route[i : i + _CHUNK + 1]) for i in range(0, len(route) - 1, _CHUNK)], dtype=object)
    # GEOS lets go of the GIL while it buffers, so the chunks are buffered
    # on every core; each chunk's polygon is the same whichever thread makes it.
    parts = np.array_split(chunks, max(1, min(len(chunks), os.cpu_count() or 1)))
    with ThreadPoolExecutor(max_workers=len(parts)) as pool:
        polys = np.concatenate(list(pool.map(lambda part: shapely.buffer(part, radius_m, quad_segs=precision.quad_segs), parts)))
    burned = rasterio.features.rasterize(
        ((g, 1) for g in polys if g is not None and not g.is_empty),
        out_shape=world.spec.shape,
        transform=world.spec.transform,
        fill=0,
        dtype="uint8",
    )
    # Burned as 0 and 1, so the bytes already are booleans.
    return np.asarray(burned.view(np.bool_))


#: A box of the grid: its rows and columns.
Box = tuple[slice, slice]


def bands(world: GridWorld, routes: list[Points], radius_m: float, precision: BandPrecision = EXACT) -> list[BaseGeometry]:
    """Each route's band: the polygon within ``radius_m`` of it, thinned and drawn as :func:`searched_mask` draws it, metres."""
    lines = []
    for route in routes:
        pts = np.vstack([route, route]) if len(route) == 1 else route
        line = LineString(pts)
        if len(pts) > 2:
            line = shapely.simplify(line, world.spec.resolution * precision.thin_cells, preserve_topology=False)
        lines.append(line)
    return list(shapely.buffer(np.asarray(lines, dtype=object), radius_m, quad_segs=precision.quad_segs))


def box_of(world: GridWorld, polygons: list[BaseGeometry]) -> Box:
    """The box of the grid's cells that the polygons' bounds take in (empty slices where they miss the grid)."""
    return cell_box(world, tuple(shapely.total_bounds(np.asarray(polygons, dtype=object))))


def cell_box(world: GridWorld, bounds: tuple[float, float, float, float]) -> Box:
    """The box of the grid's cells that ``(minx, miny, maxx, maxy)`` (metres) takes in, clipped to the grid."""
    spec = world.spec
    minx, miny, maxx, maxy = bounds
    (r0, r1), (c0, c1) = spec.rowcol([minx, maxx], [maxy, miny])
    r0, c0 = max(int(r0), 0), max(int(c0), 0)
    r1, c1 = max(min(int(r1) + 1, spec.rows), r0), max(min(int(c1) + 1, spec.cols), c0)
    return slice(r0, r1), slice(c0, c1)


def band_counts(
    world: GridWorld, polygons: list[BaseGeometry], box: Box | None = None, weights: list[int] | None = None
) -> npt.NDArray[np.uint16]:
    """Over the cells of ``box`` (``None``: the grid), the sum of the ``weights`` (1 each by default) of the polygons
    each cell's centre lies in: with weights of 1, how many of the bands (:func:`bands`) search it."""
    spec = world.spec
    rows, cols = box if box is not None else (slice(0, spec.rows), slice(0, spec.cols))
    shape = (rows.stop - rows.start, cols.stop - cols.start)
    w = [1] * len(polygons) if weights is None else weights
    burn = [(g, k) for g, k in zip(polygons, w) if g is not None and not g.is_empty]
    if 0 in shape or not burn:
        return np.zeros(shape, dtype=np.uint16)
    return np.asarray(rasterio.features.rasterize(
        burn, out_shape=shape,
        transform=spec.transform * spec.transform.translation(cols.start, rows.start), fill=0, dtype="uint16",
        merge_alg=rasterio.enums.MergeAlg.add,
    ))


@dataclass(frozen=True, eq=False)
class MissedPatch:
    """An 8-connected patch of reachable water the route did not search.

    Attributes
    ----------
    rows, cols
        The patch's bounding box, as slices of grid rows and columns.
    mask
        The patch's cells within that box.
    """

    rows: slice
    cols: slice
    mask: Mask


@dataclass(frozen=True, eq=False)
class Coverage:
    """How much of the search area's water the route searched.

    Areas are square metres inside the search area.

    Attributes
    ----------
    footprint
        ``swath`` (D/2 either side) or ``disk`` (R).
    radius_m
        The footprint's radius, metres.
    reachable_water_m2
        Water connected to the area's sea and within the footprint's reach
        of where the vehicle can be: the water to search.
    covered_m2
        Reachable water within the footprint of the route.
    missed_m2
        Reachable water not searched.
    unreachable_water_m2
        Water cut off from the sea (lakes, closed basins).
    out_of_reach_m2
        Water connected to the sea that the vehicle cannot search: farther
        from where it can be (keeping the safety distance) than its
        footprint reaches (up channels narrower than twice the safety distance).
    missed_areas
        Missed patches at least ``min_missed_m2``, as polygons (metres).
    min_missed_m2
        The least patch drawn and counted in ``missed_count``, square metres.
    patches
        The same patches on the grid, in raster order of their first cell.
    missed_count, missed_largest_m2
        Their number and the largest's area (all patches, any size, in
        ``missed_count_all``).
    sweep_width_m, spacing_m, coverage_factor, pod_ideal, pod_random
        The IAMSAR figures.
    covered
        The searched reachable cells (for the map).
    """

    footprint: Footprint
    radius_m: float
    reachable_water_m2: float
    covered_m2: float
    missed_m2: float
    unreachable_water_m2: float
    out_of_reach_m2: float
    missed_areas: list[BaseGeometry]
    patches: tuple[MissedPatch, ...] = field(repr=False)
    missed_count: int
    missed_count_all: int
    missed_largest_m2: float
    min_missed_m2: float
    sweep_width_m: float
    spacing_m: float
    coverage_factor: float
    pod_ideal: float
    pod_random: float
    covered: Mask = field(repr=False)
    missed: Mask = field(repr=False)

    @property
    def percent(self) -> float:
        """Covered share of the reachable water, percent."""
        return 100.0 * self.covered_m2 / self.reachable_water_m2 if self.reachable_water_m2 > 0 else 100.0


class CoverageMeter:
    """Coverage of a route, measured as the route grows.

    The first :meth:`add` measures a route over the whole grid; each later
    one adds the legs sailed after it (the gap-filling transits) and
    relabels only the missed patches those legs reach, so a plan that fills
    its gaps is not measured twice over every cell.

    Parameters
    ----------
    world
        The grid world.
    spacing_m, sensor_range_m
        Track spacing S and sensor range R, metres.
    footprint
        ``swath`` or ``disk``.
    min_missed_m2
        Missed patches smaller than this are counted but not listed as
        polygons; default a quarter of a footprint-wide square.
    vehicle_water
        Where the vehicle's centre can be (its follow grid's reachable
        cells): water farther than the footprint's radius from it (up a
        channel narrower than twice the safety distance) is out of its reach
        and reported apart, not as missed.
    target
        The water to search, when already known (it is what ``vehicle_water``
        gives; a plan measures itself several times).
    sweep_width_m
        IAMSAR's sweep width W, metres (``--sweep-width``): the footprint is
        the band W/2 either side of the route; ``None`` for what the sensor
        gives (R sqrt(2) for the swath, 2 R for the disk).
    precision
        How closely the band is drawn (:data:`EXACT`, or :data:`ROUGH`).
    """

    def __init__(
        self,
        world: GridWorld,
        spacing_m: float,
        sensor_range_m: float,
        footprint: Footprint = "swath",
        min_missed_m2: float | None = None,
        vehicle_water: Mask | None = None,
        target: Mask | None = None,
        sweep_width_m: float | None = None,
        precision: BandPrecision = EXACT,
    ) -> None:
        self.world = world
        self.precision = precision
        self.spacing_m = spacing_m
        self.sensor_range_m = sensor_range_m
        self.footprint: Footprint = footprint
        self.sweep_width_m = sweep_width(footprint, sensor_range_m, sweep_width_m)
        self.radius_m = self.sweep_width_m / 2.0
        self.min_missed_m2 = min_missed_m2 if min_missed_m2 is not None else self.radius_m**2 / 4.0
        # The water to search: reachable water in the area, and, given where
        # the vehicle can be, only what its footprint can reach from there.
        self.target = world.searchable if target is None else target
        if vehicle_water is not None and target is None:
            self.target = near_within(vehicle_water, world.searchable, self.radius_m, world.spec.resolution)
        self._covered: Mask | None = None
        self._missed: Mask | None = None
        # Patch labels of the missed cells, and each label's size (cells) and
        # bounding box; a label whose patch was split or searched is retired
        # with size 0.
        self._labels = np.zeros((0, 0), dtype=np.int32)
        self._sizes: list[int] = [0]
        self._boxes: list[tuple[slice, slice] | None] = [None]

    def add(self, route: Points) -> Coverage:
        """Coverage once ``route`` is sailed too (after the routes added before), metres."""
        searched = searched_mask(self.world, route, self.radius_m, self.precision)
        if self._covered is None or self._missed is None:
            covered = self.target & searched
            missed = self.target ^ covered
            labels, n = ndimage.label(missed, structure=_EIGHT)
            # Sizes counted over the missed cells alone: a bincount over every
            # label of a 35 M cell grid takes a second.
            self._sizes = np.bincount(labels[missed], minlength=n + 1).tolist()
            self._boxes = [None, *ndimage.find_objects(labels)]
            self._labels = labels
        else:
            newly = self._missed & searched
            covered = self._covered | newly
            missed = self._missed ^ newly
            for k in np.unique(self._labels[newly]).tolist():
                self._split(k, newly)
        # New arrays each time: a Coverage handed out earlier keeps its masks.
        self._covered, self._missed = covered, missed
        return self._coverage()

    def _split(self, k: int, newly: Mask) -> None:
        """Retire patch ``k``, part of which ``newly`` searched, and label what is left of it."""
        box = self._boxes[k]
        assert box is not None
        view = self._labels[box]
        was = view == k
        left = was & ~newly[box]
        view[was] = 0
        self._sizes[k] = 0
        self._boxes[k] = None
        parts, m = ndimage.label(left, structure=_EIGHT)
        if m == 0:
            return
        first = len(self._sizes)
        view[left] = parts[left] + (first - 1)
        self._sizes.extend(np.bincount(parts[left], minlength=m + 1)[1:].tolist())
        r0, c0 = box[0].start, box[1].start
        for b in ndimage.find_objects(parts):
            assert b is not None
            self._boxes.append((slice(r0 + b[0].start, r0 + b[0].stop), slice(c0 + b[1].start, c0 + b[1].stop)))

    def _coverage(self) -> Coverage:
        assert self._covered is not None and self._missed is not None
        spec = self.world.spec
        cell = spec.cell_area_m2
        sizes = np.asarray(self._sizes, dtype=np.int64)
        live = np.flatnonzero(sizes)
        patches: list[MissedPatch] = []
        for k in live[sizes[live] * cell >= self.min_missed_m2].tolist():
            box = self._boxes[k]
            assert box is not None
            patches.append(MissedPatch(rows=box[0], cols=box[1], mask=self._labels[box] == k))
        # Raster order of each patch's first cell: the order a fresh labelling
        # of the grid would give, however the patches were relabelled.
        patches.sort(key=lambda p: (p.rows.start, p.cols.start + int(np.argmax(p.mask[0]))))
        # Each patch traced on its own box: a patch is a whole 8-connected
        # component, so these are the polygons the whole grid would give.
        polys = [
            shape(geom)
            for p in patches
            for geom, _ in rasterio.features.shapes(
                p.mask.astype(np.uint8),
                mask=p.mask,
                transform=spec.transform * spec.transform.translation(p.cols.start, p.rows.start),
                connectivity=8,
            )
        ]
        polys.sort(key=lambda g: (-g.area, g.centroid.x, g.centroid.y))
        water, reachable = self.world.water_cells
        target = int(np.count_nonzero(self.target)) if self.target is not self.world.searchable else reachable
        w = self.sweep_width_m
        c = w / self.spacing_m
        return Coverage(
            footprint=self.footprint,
            radius_m=self.radius_m,
            reachable_water_m2=float(target) * cell,
            covered_m2=float(np.count_nonzero(self._covered)) * cell,
            missed_m2=float(np.count_nonzero(self._missed)) * cell,
            unreachable_water_m2=float(water - reachable) * cell,
            out_of_reach_m2=float(reachable - target) * cell,
            missed_areas=polys,
            patches=tuple(patches),
            missed_count=len(patches),
            missed_count_all=int(len(live)),
            missed_largest_m2=float(sizes.max()) * cell,
            min_missed_m2=self.min_missed_m2,
            sweep_width_m=w,
            spacing_m=self.spacing_m,
            coverage_factor=c,
            pod_ideal=pod_inverse_cube(c),
            pod_random=pod_random(c),
            covered=self._covered,
            missed=self._missed,
        )


def measure(
    world: GridWorld,
    route: Points,
    spacing_m: float,
    sensor_range_m: float,
    footprint: Footprint = "swath",
    min_missed_m2: float | None = None,
) -> Coverage:
    """Coverage of ``route`` (metres) over the world's search area, measured once.

    The parameters are those of :class:`CoverageMeter`.
    """
    return CoverageMeter(world, spacing_m, sensor_range_m, footprint, min_missed_m2).add(route)
