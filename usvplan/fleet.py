"""Several vehicles on one area: equal-effort sub-areas and the fleet's figures. No I/O.

IAMSAR gives each search unit its own sub-area. The split here works on
the water the vehicles can search (a grid world's navigable cells inside
the area) and divides it by recursive bisection in the frame of the lanes:

* each cut gives the two sides shares of the effort in proportion to the
  effort rates of their vehicles (speed x sweep width, square metres an
  hour), so that every vehicle needs the same time;
* the longer side of a piece is cut, which keeps pieces compact; a cut
  along the lanes (the piece wider across the lanes than along them)
  falls on the lane lattice (a multiple of S from the area's first side),
  so that the sub-areas' lanes continue the one pattern of the whole area
  with no strip between them;
* a cell may weigh more than its area (:func:`split_water`'s ``cost``):
  scaled, round after round, by how much slower than the fleet's mean the
  plan of its sub-area was (:func:`reweighted`), for better balanced splits.

Sub-areas are convex cuts of the area, so each is the area's own polygon
inside a convex piece; the water of one may be in several parts, joined
through the water round them (each vehicle's plan transits there).
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import rasterio.features
import shapely
import shapely.geometry
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from usvplan.coverage import searched_mask
from usvplan.errors import ParameterError, PlanningError
from usvplan.geometry import XY, Mask, Points, unit
from usvplan.grid.dilate import near_within
from usvplan.grid.spec import GridSpec
from usvplan.params import require_at_most, require_positive
from usvplan.units import KNOT_M_S
from usvplan.world import GridWorld

#: Vehicle names: file and folder names on every system.
NAME_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,31}$")
#: The most vehicles one plan splits its area for.
MAX_VEHICLES = 64


@dataclass(frozen=True)
class FleetVehicle:
    """One search unit of the fleet.

    Attributes
    ----------
    name
        Its name: letters, digits, ``_ . -``, at most 32 (its files' folder).
    speed_kn
        Search speed, knots.
    sensor_range_m
        Its sensor's range R, metres, or ``None`` for the plan's.
    start_lonlat
        Its own launch position, WGS 84 degrees, or ``None`` for the fleet's.
    """

    name: str
    speed_kn: float
    sensor_range_m: float | None = None
    start_lonlat: XY | None = None

    def __post_init__(self) -> None:
        if not NAME_RE.match(self.name):
            raise ParameterError("vehicle", f"name {self.name!r} must be 1-32 letters, digits, '_', '.' or '-', starting with a letter or digit")
        require_at_most(require_positive(self.speed_kn, "vehicle"), 100.0, "vehicle", unit="kn")
        if self.sensor_range_m is not None:
            require_at_most(require_positive(self.sensor_range_m, "vehicle"), 100_000.0, "vehicle")


def check_fleet(vehicles: Sequence[FleetVehicle]) -> tuple[FleetVehicle, ...]:
    """The fleet as given, checked: 1 to :data:`MAX_VEHICLES` vehicles, names unique."""
    if not 1 <= len(vehicles) <= MAX_VEHICLES:
        raise ParameterError("vehicles", f"must be from 1 to {MAX_VEHICLES}, not {len(vehicles)}")
    names = [v.name for v in vehicles]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise ParameterError("vehicle", f"names must differ: {', '.join(twice)} given more than once")
    return tuple(vehicles)


def effort_rate_m2_h(vehicle: FleetVehicle, sweep_width_m: float) -> float:
    """Square metres an hour the vehicle sweeps: speed x sweep width."""
    return vehicle.speed_kn * KNOT_M_S * 3600.0 * sweep_width_m


@dataclass(frozen=True)
class SplitFrame:
    """Where the cuts are laid: the lanes' direction and lattice.

    Attributes
    ----------
    grid_bearing_deg
        Lane direction, grid degrees (clockwise from grid north).
    spacing_m
        Lattice step of the cuts along the lanes, metres (S), or ``None``
        for no lattice (vehicles of different spacings).
    origin_m
        Across-lane coordinate of the area's first side, metres.
    """

    grid_bearing_deg: float
    spacing_m: float | None
    origin_m: float = 0.0


def frame_of(area: BaseGeometry, grid_bearing_deg: float, spacing_m: float | None) -> SplitFrame:
    """The frame of the lanes over ``area``: the lattice starts at its first side across the lanes."""
    ux, uy = unit(grid_bearing_deg % 180.0)
    hull = np.asarray(area.convex_hull.exterior.coords)
    across = hull[:, 0] * uy - hull[:, 1] * ux
    return SplitFrame(grid_bearing_deg % 180.0, spacing_m, float(across.min()))


def split_water(
    water: Mask,
    spec: GridSpec,
    area: BaseGeometry,
    weights: Sequence[float],
    frame: SplitFrame,
    cost: npt.NDArray[np.float64] | None = None,
) -> list[BaseGeometry]:
    """Cut ``area`` into ``len(weights)`` sub-areas whose water's cost is in proportion to ``weights``.

    Parameters
    ----------
    water
        The cells to share (navigable water inside the area).
    spec
        Their grid.
    area
        The search area, metres (local CRS).
    weights
        Each vehicle's effort rate; its sub-area's share of the cost is its
        weight over their sum.
    frame
        The lanes' direction and lattice.
    cost
        Each cell's cost (same shape as ``water``); 1 for every cell (its
        area) when ``None``.

    Returns
    -------
    list of geometry
        The sub-areas in the order of ``weights``, metres; together exactly the area.
    """
    rows, cols = np.nonzero(water)
    if len(rows) == 0:
        raise PlanningError("the search area has no navigable water to share between vehicles")
    x, y = spec.xy(rows, cols)
    ux, uy = unit(frame.grid_bearing_deg)
    along = x * ux + y * uy
    across = x * uy - y * ux
    c = np.ones(len(rows)) if cost is None else np.asarray(cost, dtype=np.float64)[rows, cols]
    pieces: list[tuple[npt.NDArray[np.int64], list[int]]] = [(np.arange(len(rows)), list(range(len(weights))))]
    halfplanes: dict[int, list[tuple[str, float, bool]]] = {i: [] for i in range(len(weights))}
    w = np.asarray(weights, dtype=np.float64)
    while pieces:
        idx, who = pieces.pop()
        if len(who) == 1:
            continue
        first, second = who[: len(who) // 2], who[len(who) // 2 :]
        share = float(w[first].sum() / w[who].sum())
        axis, at = _cut(along[idx], across[idx], c[idx], share, frame, spec.resolution)
        coord = along[idx] if axis == "along" else across[idx]
        low = coord < at
        for k in first:
            halfplanes[k].append((axis, at, True))
        for k in second:
            halfplanes[k].append((axis, at, False))
        pieces += [(idx[low], first), (idx[~low], second)]
    return [_sub_area(area, halfplanes[k], frame) for k in range(len(weights))]


def _cut(
    along: npt.NDArray[np.float64], across: npt.NDArray[np.float64], cost: npt.NDArray[np.float64],
    share: float, frame: SplitFrame, resolution_m: float,
) -> tuple[str, float]:
    """The axis and coordinate of the cut giving the low side ``share`` of the cost."""
    long_along = np.ptp(along) > 1.25 * np.ptp(across)
    axis = "along" if long_along else "across"
    coord = along if long_along else across
    order = np.argsort(coord, kind="stable")
    cum = np.cumsum(cost[order])
    k = int(np.searchsorted(cum, share * cum[-1]))
    k = min(max(k, 1), len(order) - 1)
    at = 0.5 * (coord[order[k - 1]] + coord[order[k]])
    if axis == "across" and frame.spacing_m is not None:
        at = _on_lattice(coord[order], cum, share, at, frame)
    return axis, at + 1e-3 * resolution_m


def _on_lattice(
    sorted_coord: npt.NDArray[np.float64], cum: npt.NDArray[np.float64], share: float, at: float, frame: SplitFrame
) -> float:
    """The lattice line next to ``at`` that gives the share nearer ``share`` (``at`` itself if none lies inside the piece)."""
    assert frame.spacing_m is not None
    s = frame.spacing_m
    k = math.floor((at - frame.origin_m) / s)
    best: tuple[float, float] | None = None
    for line in (frame.origin_m + k * s, frame.origin_m + (k + 1) * s):
        n = int(np.searchsorted(sorted_coord, line))
        if 0 < n < len(sorted_coord):
            err = abs(cum[n - 1] / cum[-1] - share)
            if best is None or err < best[0]:
                best = (err, line)
    return at if best is None else best[1]


def _sub_area(area: BaseGeometry, cuts: list[tuple[str, float, bool]], frame: SplitFrame) -> BaseGeometry:
    """``area`` inside the half-planes of ``cuts`` (axis, coordinate, low side or not)."""
    minx, miny, maxx, maxy = area.bounds
    big = 2.0 * math.hypot(maxx - minx, maxy - miny) + 1.0
    ux, uy = unit(frame.grid_bearing_deg)
    cx, cy = 0.5 * (minx + maxx), 0.5 * (miny + maxy)
    piece: BaseGeometry = area
    for axis, at, low in cuts:
        # The half-plane as a large square, one side on the cut line.
        n = (ux, uy) if axis == "along" else (uy, -ux)
        t = (-n[1], n[0])
        c0 = at - (cx * n[0] + cy * n[1])
        ox, oy = cx + c0 * n[0], cy + c0 * n[1]
        sign = -1.0 if low else 1.0
        corners = [
            (ox + a * t[0] * big + sign * b * n[0] * big, oy + a * t[1] * big + sign * b * n[1] * big)
            for a, b in ((-1, 0), (1, 0), (1, 1), (-1, 1))
        ]
        piece = piece.intersection(Polygon(corners))
    return shapely.make_valid(piece)


def assigned(parts: Sequence[BaseGeometry], weights: Sequence[float], starts: Sequence[XY | None]) -> list[int]:
    """Which part each vehicle takes: the nearest to its launch position, among vehicles of the same weight.

    Parts are cut for weights in order, so only vehicles of equal weight
    may swap theirs; within each such group the sum of the distances from
    the launch positions to the parts is least (an assignment problem). A
    vehicle without a launch position counts nothing.

    Returns
    -------
    list of int
        For vehicle ``k``, the index of its part.
    """
    from scipy.optimize import linear_sum_assignment

    out = list(range(len(parts)))
    groups: dict[float, list[int]] = {}
    for k, w in enumerate(weights):
        groups.setdefault(round(float(w), 6), []).append(k)
    for members in groups.values():
        if len(members) < 2 or all(starts[k] is None for k in members):
            continue
        cost = np.array([[0.0 if starts[k] is None else parts[j].distance(shapely.Point(starts[k])) for j in members] for k in members])
        rows, cols = linear_sum_assignment(cost)
        for r, c in zip(rows, cols):
            out[members[r]] = members[c]
    return out


def unreachable_water(world: GridWorld, share: float = 0.01) -> BaseGeometry | None:
    """The area's water that no vessel reaches from its sea on ``world``'s grid, as polygons grown by a cell; ``None`` under ``share`` of its water.

    A plan of one grid searches the water joined to the area's sea and
    reports the rest. Each sub-area (or tile) plans on a grid of its own,
    where a basin cut off from the whole area's sea could be the sea of its
    own; taking this water out of every sub-area plans the same water as
    one grid would.
    """
    cut_off = world.free & world.area_mask & ~world.sea
    water = int(np.count_nonzero(world.free & world.area_mask))
    if water == 0 or np.count_nonzero(cut_off) <= share * water:
        return None
    polys = [
        shapely.geometry.shape(geom)
        for geom, _ in rasterio.features.shapes(cut_off.astype(np.uint8), mask=cut_off, transform=world.spec.transform, connectivity=4)
    ]
    # Grown by a cell: the cut-off water's cells are a cell of land or more from the sea's (4-connected
    # components), and the finer grid of a plan finds the strips of water inside the coarse land cells
    # along that coast, which are cut off too.
    return shapely.union_all(polys).buffer(world.spec.resolution)


def cut_off_m2(world: GridWorld) -> float:
    """Water of the area cut off from its sea on ``world``'s grid, square metres."""
    water, reach = world.water_cells
    return (water - reach) * world.spec.cell_area_m2


def cut_off_warnings(world: GridWorld, share: float = 0.01) -> tuple[str, ...]:
    """A warning when more than ``share`` of the area's water is cut off from its sea (and left out of every sub-area)."""
    water = world.water_cells[0] * world.spec.cell_area_m2
    lost = cut_off_m2(world)
    if water <= 0 or lost <= share * water:
        return ()
    return (f"{lost / 1e6:.3f} km2 ({100 * lost / water:.1f} %) of the area's water is cut off from its sea on the "
            "chart(s) and not searched",)


def without(parts: Sequence[BaseGeometry], cut_off: BaseGeometry | None) -> list[BaseGeometry]:
    """The parts less the cut-off water (unchanged without any)."""
    if cut_off is None or cut_off.is_empty:
        return list(parts)
    return [shapely.make_valid(p.difference(cut_off)) for p in parts]


def reweighted(
    cost: npt.NDArray[np.float64], parts: Sequence[Mask], hours: Sequence[float]
) -> npt.NDArray[np.float64]:
    """The cells' costs for the next split: each part's cells scaled by its time over the mean time.

    A sub-area that took longer than the mean holds costlier water than the
    split thought (coast, islands, transits): the next split gives its
    vehicle less of it. Scaling what the last costs were keeps what earlier
    rounds learnt where the cuts did not move.
    """
    out = np.array(cost, dtype=np.float64, copy=True)
    mean = float(np.mean(hours))
    if mean <= 0:
        return out
    for mask, h in zip(parts, hours):
        out[mask] *= max(h, 1e-9) / mean
    return out


@dataclass(frozen=True)
class UnionCoverage:
    """The water searched by at least one vehicle.

    Attributes
    ----------
    water_m2
        Water to search: reachable water of the area within a footprint of
        where the vehicles can be, square metres.
    covered_m2
        Of it, what lies within W/2 of any vehicle's route.
    """

    water_m2: float
    covered_m2: float

    @property
    def percent(self) -> float:
        """Covered share, percent."""
        return 100.0 * self.covered_m2 / self.water_m2 if self.water_m2 > 0 else 100.0


def fleet_union(worlds: Sequence[GridWorld], targets: Sequence[Mask], routes: Sequence[Points], radii_m: Sequence[float]) -> UnionCoverage:
    """Union coverage over the sub-areas' own grids: every route is laid on every grid it crosses.

    Parameters
    ----------
    worlds
        Each sub-area's grid world (:class:`usvplan.world.GridWorld`).
    targets
        The water each sub-area's plan had to search, on its world's grid.
    routes
        Every vehicle's route, metres (the same local CRS).
    radii_m
        Each route's footprint radius (W/2), metres.
    """
    water = covered = 0.0
    for world, target in zip(worlds, targets):
        spec = world.spec
        outline = spec.box()
        hit = np.zeros(spec.shape, dtype=bool)
        for route, r in zip(routes, radii_m):
            if len(route) and shapely.intersects(outline.buffer(r), shapely.LineString(route) if len(route) > 1 else shapely.Point(route[0])):
                hit |= searched_mask(world, route, r)
        a = spec.cell_area_m2
        water += a * int(np.count_nonzero(target))
        covered += a * int(np.count_nonzero(target & hit))
    return UnionCoverage(water_m2=water, covered_m2=covered)


def search_target(searchable: Mask, navigable: Mask, radius_m: float, resolution_m: float) -> Mask:
    """The water a plan must search: reachable water of the area within a footprint of where the vehicle can be."""
    return near_within(navigable, searchable, radius_m, resolution_m)
