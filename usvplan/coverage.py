"""Coverage of the search: what the route searched, what it missed, and the IAMSAR figures.

The searched area is the water within the footprint's radius of the route
as sailed: D/2, half the track spacing, for the sensor's inner square
(``swath``, the default), or the sensor's full range R (``disk``), inside
the search area, on reachable water (connected to the area's sea).

It is measured on the grid: the route, thinned to a quarter cell, is cut
into chunks of 32 points, each chunk's footprint (the chunk buffered by the
radius) is rasterised, and a cell is searched when its centre is in one.
Buffering the whole route as one line would make GEOS union every overlap
of a 10,000 km route (40 s on the Dalian region); one capsule per segment
would cost seconds in Python handing 70,000 polygons to rasterio.

Probability of detection, from the coverage factor C = W / S (W the sweep
width: the inner square's side R sqrt(2) for the swath footprint, 2 R for
the disk; S the track spacing), on the two IAMSAR curves: the inverse cube
("ideal", ``erf(sqrt(pi)/2 C)``) and random search (``1 - exp(-C)``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import numpy.typing as npt
import rasterio.features
import shapely
from scipy import ndimage
from shapely.geometry import LineString, shape
from shapely.geometry.base import BaseGeometry

from usvplan.world import GridWorld

Mask = npt.NDArray[np.bool_]
Points = npt.NDArray[np.float64]
Footprint = Literal["swath", "disk"]

_EIGHT = ndimage.generate_binary_structure(2, 2)
_CHUNK = 32


def footprint_radius(footprint: Footprint, spacing_m: float, sensor_range_m: float) -> float:
    """Radius of the searched band round the route, metres."""
    return spacing_m / 2.0 if footprint == "swath" else sensor_range_m


def sweep_width(footprint: Footprint, sensor_range_m: float) -> float:
    """Sweep width W, metres: the inner square's side, or the sensor disk's diameter."""
    return sensor_range_m * math.sqrt(2.0) if footprint == "swath" else 2.0 * sensor_range_m


def pod_inverse_cube(c: float) -> float:
    """POD of a parallel sweep at coverage factor C on the inverse cube ('ideal') curve."""
    return math.erf(math.sqrt(math.pi) / 2.0 * c)


def pod_random(c: float) -> float:
    """POD at coverage factor C on the random search curve."""
    return 1.0 - math.exp(-c)


def searched_mask(world: GridWorld, route: Points, radius_m: float) -> Mask:
    """Cells whose centre is within ``radius_m`` of the route (any cell, land or water)."""
    out = np.zeros(world.spec.shape, dtype=bool)
    if len(route) == 0:
        return out
    if len(route) == 1:
        route = np.vstack([route, route])
    elif len(route) > 2:
        # A quarter cell of thinning changes no cell centre's verdict by
        # more than that, and the curves of a smoothed route are many points.
        thin = shapely.simplify(LineString(route), world.spec.resolution / 4.0, preserve_topology=False)
        route = np.asarray(thin.coords)
    # The route in chunks of 32 points, each buffered as one line: GEOS
    # unions a chunk's overlaps cheaply, and a few thousand polygons cross
    # into rasterio far faster than one capsule per segment.
    chunks = [LineString(route[i : i + _CHUNK + 1]) for i in range(0, len(route) - 1, _CHUNK)]
    polys = shapely.buffer(np.asarray(chunks, dtype=object), radius_m, quad_segs=6)
    burned = rasterio.features.rasterize(
        ((g, 1) for g in polys if g is not None and not g.is_empty),
        out_shape=world.spec.shape,
        transform=world.spec.transform,
        fill=0,
        dtype="uint8",
    )
    return np.asarray(burned.astype(bool))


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
        Water connected to the area's sea.
    covered_m2
        Reachable water within the footprint of the route.
    missed_m2
        Reachable water not searched.
    unreachable_water_m2
        Water cut off from the sea (lakes, closed basins).
    missed_areas
        Missed patches at least ``min_missed_m2``, as polygons (metres).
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
    missed_areas: list[BaseGeometry]
    missed_count: int
    missed_count_all: int
    missed_largest_m2: float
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


def measure(
    world: GridWorld,
    route: Points,
    spacing_m: float,
    sensor_range_m: float,
    footprint: Footprint = "swath",
    min_missed_m2: float | None = None,
    searched: Mask | None = None,
) -> Coverage:
    """Coverage of ``route`` over the world's search area.

    Parameters
    ----------
    world
        The grid world.
    route
        The route as sailed, metres.
    spacing_m, sensor_range_m
        Track spacing S and sensor range R, metres.
    footprint
        ``swath`` or ``disk``.
    min_missed_m2
        Missed patches smaller than this are counted but not listed as
        polygons; default a quarter of a footprint-wide square.
    searched
        A searched mask already computed for this route and radius.
    """
    radius = footprint_radius(footprint, spacing_m, sensor_range_m)
    spec = world.spec
    cell = spec.cell_area_m2
    s_full = searched if searched is not None else searched_mask(world, route, radius)
    # Everything below happens inside the search area's bounding box.
    rows = np.flatnonzero(world.area_mask.any(axis=1))
    cols = np.flatnonzero(world.area_mask.any(axis=0))
    win = (slice(int(rows[0]), int(rows[-1]) + 1), slice(int(cols[0]), int(cols[-1]) + 1))
    area = world.area_mask[win]
    reach = world.sea[win] & area
    s = s_full[win]
    covered_w = reach & s
    missed_w = reach & ~s
    unreachable = int(np.count_nonzero(world.free[win] & area & ~world.sea[win]))
    labels, n = ndimage.label(missed_w, structure=_EIGHT)
    sizes = np.bincount(labels.ravel())[1:] * cell if n else np.empty(0)
    limit = min_missed_m2 if min_missed_m2 is not None else (radius * radius) / 4.0
    polys: list[BaseGeometry] = []
    big = np.flatnonzero(sizes >= limit) + 1 if n else np.empty(0, dtype=int)
    if len(big):
        lut = np.zeros(n + 1, dtype=bool)
        lut[big] = True
        keep = lut[labels]
        win_transform = spec.transform * spec.transform.translation(win[1].start, win[0].start)
        for geom, _ in rasterio.features.shapes(keep.astype(np.uint8), mask=keep, transform=win_transform, connectivity=8):
            polys.append(shape(geom))
        polys.sort(key=lambda g: (-g.area, g.centroid.x, g.centroid.y))
    covered = np.zeros(spec.shape, dtype=bool)
    covered[win] = covered_w
    missed = np.zeros(spec.shape, dtype=bool)
    missed[win] = missed_w
    w = sweep_width(footprint, sensor_range_m)
    c = w / spacing_m
    return Coverage(
        footprint=footprint,
        radius_m=radius,
        reachable_water_m2=float(np.count_nonzero(reach)) * cell,
        covered_m2=float(np.count_nonzero(covered_w)) * cell,
        missed_m2=float(np.count_nonzero(missed_w)) * cell,
        unreachable_water_m2=float(unreachable) * cell,
        missed_areas=polys,
        missed_count=int(len(big)),
        missed_count_all=int(n),
        missed_largest_m2=float(sizes.max()) if len(sizes) else 0.0,
        sweep_width_m=w,
        spacing_m=spacing_m,
        coverage_factor=c,
        pod_ideal=pod_inverse_cube(c),
        pod_random=pod_random(c),
        covered=covered,
        missed=missed,
    )
