"""Loading a grid world from files: search area, local CRS, charts, grid.

The one place where the order matters: the area is read first, because its
centroid chooses the local CRS and its bounds the grid, and only then are
the charts read, over the grid's window only.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np
from pyproj import CRS
from shapely.geometry import box
from shapely.geometry.base import BaseGeometry

from usvplan.chart import Chart, VectorChart
from usvplan.crs import WGS84, parse_crs, utm_crs_for
from usvplan.datum import Datum
from usvplan.errors import AreaOnLandError, FileInputError, GridTooLargeError
from usvplan.grid.components import cut_off_at_edge
from usvplan.grid.dilate import edge_band
from usvplan.grid.spec import GridSpec, cells_for, grid_spec_for
from usvplan.io.charts import read_charts
from usvplan.io.vector import AreaInput, read_area
from usvplan.params import (
    MAX_DISTANCE_M,
    ChartOptions,
    GridParams,
    require_at_most,
    require_non_negative,
)
from usvplan.world import GridWorld, build_world, cropped


@dataclass(frozen=True)
class WorldRequest:
    """What to load.

    Attributes
    ----------
    area
        Search area file (``-`` for stdin); ignored when ``datum`` is given.
    datum
        A datum and radius or square to make the area from, or ``None``.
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
    area_given
        The area already read (a vehicle's sub-area, a feature of a batch),
        instead of ``area`` or ``datum``; ``area`` still names it.
    part
        The area is a part of the one the user gave (a vehicle's sector, a
        tile): whether its files are the right way round is asked of the
        whole area, not of a part that may be mostly land.
    outer_bounds
        For a part: the whole area's grid (west, south, east, north,
        metres in ``crs``), to which the part's grid may be widened when
        the wider margins do not join its water (the way round lies
        beyond them, but on the whole area's grid).
    """

    area: str
    charts: tuple[str, ...]
    datum: Datum | None = None
    chart_options: ChartOptions = field(default_factory=ChartOptions)
    grid: GridParams = field(default_factory=GridParams)
    safety_m: float = 20.0
    crs: str | None = None
    area_crs: str | None = None
    area_given: AreaInput | None = None
    part: bool = False
    outer_bounds: tuple[float, float, float, float] | None = None

    def __post_init__(self) -> None:
        require_non_negative(self.safety_m, "safety_m")
        require_at_most(self.safety_m, MAX_DISTANCE_M, "safety_m")


@dataclass(frozen=True, eq=False)
class LoadedWorld:
    """A grid world with what it was made from (``part``: as in :class:`WorldRequest`)."""

    world: GridWorld
    area_input: AreaInput
    area_local: BaseGeometry
    charts: list[Chart]
    crs: CRS
    spec: GridSpec
    notes: tuple[str, ...] = ()
    part: bool = False

    def warnings(self) -> tuple[str, ...]:
        """Where the world speaks less for the area than a search needs (see :func:`world_warnings`)."""
        return world_warnings(self)


def local_crs_for(area: AreaInput, crs: str | None) -> CRS:
    """The planning CRS: the user's, or the UTM zone of the area's centroid."""
    if crs is not None:
        return parse_crs(crs)
    c = area.lonlat().centroid
    return utm_crs_for(c.x, c.y)


#: Water of the area cut off from its sea on the grid, above this share or :data:`CUT_OFF_M2`, has the grid widened
#: to look for a way round.
CUT_OFF_SHARE = 0.01
#: ... or above this much water, square metres: on a large area 1 % can be a whole bay.
CUT_OFF_M2 = 50_000.0
#: Margins tried, metres, when it is (each only if the grid stays within the cell budget).
WIDER_MARGINS_M = (1000.0, 2500.0, 5000.0, 10000.0)
#: Cells of the coarse grid the margins are tried on.
COARSE_TRIAL_CELLS = 1_000_000
#: Where the coarse grid misleads, the margins are tried at the asked resolution if its widest grid has no more cells.
ASKED_TRIAL_CELLS = 4_000_000


def load_world(req: WorldRequest, widen: bool = True) -> LoadedWorld:
    """Read the area and charts and build the grid world.

    With ``widen``, when more than :data:`CUT_OFF_SHARE` of the area's
    water (or more than :data:`CUT_OFF_M2`) is cut off from its sea on the grid, or of its safe water from
    where the vehicle can go (beyond channels narrower than twice the
    safety distance), and some of it reaches the grid's edge, wider margins
    are tried (:data:`WIDER_MARGINS_M`, within the cell budget): water of
    the area that joins the rest round a headland beyond the margin is
    reachable for a vessel, and the grid must show it. The margins are
    tried first on a coarse grid (connectivity only, cheap); the one they
    keep (:func:`_joining_grid`) is built at the asked resolution (or cut
    from the trial's own world, where that was at it) and kept if it
    reaches more, and said in the world's notes.
    """
    area_input = read_area_of(req)
    crs = local_crs_for(area_input, req.crs)
    area_local = area_input.to(crs)
    loaded = _load(req, area_input, area_local, crs, req.grid)
    if not widen:
        return loaded
    water, _ = loaded.world.water_cells
    share = min(CUT_OFF_SHARE, CUT_OFF_M2 / max(water * loaded.spec.cell_area_m2, 1.0))
    here = _reached_on(loaded.world, share)
    if not here.cut_off(share):
        # Nothing is cut off, or only inside the grid (a lagoon, a pond): no margin joins it.
        return loaded
    joining = _joining_grid(req, area_input, area_local, crs, here, share)
    if joining is None:
        return loaded
    grid, how, wide = joining
    try:
        wider = _load(req, area_input, area_local, crs, grid) if wide is None else _crop_of(wide, grid)
    except GridTooLargeError:
        return loaded
    there = _reached_on(wider.world, share)
    cell = wider.spec.cell_area_m2
    gained = max(there.reach - here.reach, there.nav_reach - here.nav_reach) * cell
    if gained <= 0:
        return loaded
    note = f"grid {how}: {gained / 1e6:.3f} km2 of the area's water joins the rest only beyond the area"
    return dataclasses.replace(wider, notes=(note,))


def read_area_of(req: WorldRequest) -> AreaInput:
    """The request's area: given, made from the datum, or read from its file."""
    if req.area_given is not None:
        return req.area_given
    if req.datum is not None:
        return AreaInput(source=req.datum.label, geometry=req.datum.area(), crs=WGS84)
    return read_area(req.area, area_crs=req.area_crs)


#: Shares of the area above which the world warns: land (or obstacles), no chart data, beyond a vector chart's data.
#: Land: a box drawn round a coast is often half land (held-out Stockholm 50 %, a Bergen box 58 %), and round
#: a river or an estuary most of it (held-out: the lower Elbe 76 %, the Thames 79 %, the Dart 91 %), where the
#: files given the wrong way round (the area the chart's land) make it nearly all of it.
LAND_SHARE, NODATA_SHARE, BEYOND_SHARE = 0.95, 0.05, 0.05


def land_question(loaded: LoadedWorld) -> tuple[str, ...]:
    """The question asked of an area mostly on land: are its files given the right way round? (none, or one warning)."""
    stats = loaded.world.stats()
    if stats.area_m2 <= 0 or stats.land_m2 <= LAND_SHARE * stats.area_m2:
        return ()
    return (
        f"{100 * stats.land_m2 / stats.area_m2:.0f} % of the search area is land or obstacles in the chart(s): "
        "are the area and the chart given the right way round?",
    )


def world_warnings(loaded: LoadedWorld) -> tuple[str, ...]:
    """Warnings about the world itself: an area mostly on land (the files swapped? not asked of a part), without data,
    beyond a chart's data."""
    stats = loaded.world.stats()
    area = stats.area_m2
    if area <= 0:
        return ()
    out = [] if loaded.part else list(land_question(loaded))
    if stats.nodata_m2 > NODATA_SHARE * area:
        out.append(f"{100 * stats.nodata_m2 / area:.0f} % of the search area has no chart data (treated as obstacles)")
    for chart in loaded.charts:
        if isinstance(chart, VectorChart) and chart.coverage is None and chart.extent is not None:
            beyond = loaded.area_local.difference(box(*chart.extent)).area
            if beyond > BEYOND_SHARE * area:
                out.append(
                    f"{chart.source}: {100 * beyond / area:.0f} % of the search area lies beyond the chart's data: "
                    "planned as open water there (a vector chart speaks only for its extent)"
                )
    return tuple(out)


#: The sides of a grid, in the order of ``GridParams.widen_m``, as the world's notes name them.
_SIDE_NAMES = ("west", "south", "east", "north")


def _crop_of(wide: LoadedWorld, grid: GridParams) -> LoadedWorld:
    """The world on ``grid`` as a crop of ``wide``, a wider one at the same resolution (see :func:`_joining_grid`)."""
    spec = grid_spec_for(wide.area_local, grid, wide.crs)
    return dataclasses.replace(wide, world=cropped(wide.world, spec), spec=spec)


def _crops_exactly(loaded: LoadedWorld) -> bool:
    """Whether a crop of the world is the world built on the narrower grid: vector charts whose lines enclose no land
    (where they do, water they cut off on the narrower grid would be land there; a raster is warped onto each grid)."""
    return all(isinstance(c, VectorChart) and not c.lines_enclose_land for c in loaded.charts)


def _joining_grid(
    req: WorldRequest, area_input: AreaInput, area_local: BaseGeometry, crs: CRS, here: _Reached, share: float
) -> tuple[GridParams, str, LoadedWorld | None] | None:
    """The smallest wider grid that joins the most of the area's water to its sea, tried on a coarse grid, how it was
    widened, and the wider world it was cut back from where that is at the asked resolution and crops exactly.

    Each margin of :data:`WIDER_MARGINS_M` is tried on every side first;
    where that grid would exceed the cell budget, on one side at a time
    (the water of a bay that joins the sea round one headland needs only
    that side). A margin that joins more is kept; wider ones are tried
    while water of the area is still cut off at the kept grid's edge (two
    bays may join the sea round headlands at different distances); then
    each side is brought back as near as it can be (:func:`_trimmed`).
    Last, a part of an area may take the whole area's grid (``outer_bounds``).
    Where the coarse grid does not show the water cut off that the asked
    one does (``here``: a channel to the grid's edge narrower than its
    cells, or narrow channels it closes), the trials are made at the asked
    resolution (if it sees nothing cut off, or the widest grid at the asked
    resolution is within :data:`ASKED_TRIAL_CELLS`). ``share``: of the
    area's water, what is enough to matter (:data:`CUT_OFF_SHARE`,
    :data:`CUT_OFF_M2`).
    """
    coarse = _trial_grid(req.grid, area_local, crs)
    asked_widest = dataclasses.replace(req.grid, margin_m=max(WIDER_MARGINS_M), max_cells=ASKED_TRIAL_CELLS)

    last: dict[GridParams, LoadedWorld] = {}

    def loaded_on(grid: GridParams) -> LoadedWorld:
        # The last trial's world is kept: the kept grid is most often the last tried, and trimmed next.
        at = dataclasses.replace(coarse, margin_m=grid.margin_m, widen_m=grid.widen_m)
        if at not in last:
            last.clear()
            last[at] = _load(req, area_input, area_local, crs, at)
        return last[at]

    def trial(grid: GridParams) -> _Reached:
        return _reached_on(loaded_on(grid).world, share)

    kept: GridParams | None = None
    wide: LoadedWorld | None = None
    try:
        best = trial(coarse)
        if abs(best.score - here.score) > share and (not best.cut_off(share) or _fits(area_local, asked_widest, crs)):
            # The coarse grid does not show what the asked one cuts off: it misses a channel narrower
            # than its cells to the grid's edge, or closes channels the asked one keeps open.
            coarse, best = req.grid, here
        for margin in (m for m in WIDER_MARGINS_M if m > req.grid.margin_m):
            if kept is not None and not best.cut_off(share):
                break
            for grid in _widenings(req.grid if kept is None else kept, margin, area_local, crs):
                got = trial(grid)
                if got.score > best.score + share:
                    kept, best = grid, got
                    break
        if kept is not None:
            wide = loaded_on(kept)
            kept = _trimmed(req.grid, kept, wide.world, area_local, crs, share)
        outer = _to_outer(req.grid if kept is None else kept, area_local, req.outer_bounds)
        if best.cut_off(share) and outer is not None and _fits(area_local, outer, crs):
            got = trial(outer)
            if got.score > best.score + share:
                return outer, "widened to the whole area's grid", None
    except (GridTooLargeError, AreaOnLandError, FileInputError):
        pass
    if kept is None:
        return None
    exact = wide if wide is not None and wide.spec.resolution == req.grid.resolution_m and _crops_exactly(wide) else None
    return kept, _how(req.grid, kept), exact


def _trimmed(base: GridParams, kept: GridParams, wide: GridWorld, area_local: BaseGeometry, crs: CRS, share: float) -> GridParams:
    """``kept`` with each side brought back as near the area as it can be while joining as much water.

    A margin is widened on every side where the budget allows, but the way
    round usually lies beyond one or two sides (the Adriatic's north-west
    corner): the others only add cells to every stage. Each side in turn
    tries its reach before widening, then each wider margin short of its
    kept one, and takes the first at which the grid joins as much of the
    area's water, within a quarter of ``share``. The narrower grids are crops of
    ``wide``, the world on the kept grid at the trials' resolution.
    """
    score = _reached_on(wide, share).score
    low = _reach_of(base)
    for k in range(4):
        reach = _reach_of(kept)
        for r in (x for x in (low[k], *WIDER_MARGINS_M) if low[k] <= x < reach[k]):
            widen = [x - base.margin_m for x in reach]
            widen[k] = r - base.margin_m
            grid = dataclasses.replace(base, widen_m=_four(widen))
            sub = grid_spec_for(area_local, dataclasses.replace(grid, resolution_m=wide.spec.resolution, max_cells=wide.spec.cells), crs)
            if _reached_on(cropped(wide, sub), share).score >= score - share / 4:
                kept = grid
                break
    return kept


def _to_outer(base: GridParams, area_local: BaseGeometry, outer: tuple[float, float, float, float] | None) -> GridParams | None:
    """``base`` widened on each side to reach ``outer`` (``None`` without one, or where it reaches no farther)."""
    if outer is None:
        return None
    minx, miny, maxx, maxy = area_local.bounds
    west, south, east, north = outer
    need = (minx - west, miny - south, east - maxx, north - maxy)
    reach = _reach_of(base)
    if all(n <= r for n, r in zip(need, reach)):
        return None
    return dataclasses.replace(base, widen_m=_four([max(n, r) - base.margin_m for n, r in zip(need, reach)]))


def _trial_grid(grid: GridParams, area_local: BaseGeometry, crs: CRS) -> GridParams:
    """The coarse grid the margins are tried on: one resolution for all, coarse enough for the widest
    (connectivity only: a channel it closes is found again at full resolution)."""
    cells = cells_for(area_local, dataclasses.replace(grid, margin_m=max(WIDER_MARGINS_M)), crs)
    res = grid.resolution_m * max(2.0, math.ceil(math.sqrt(cells / COARSE_TRIAL_CELLS)))
    return dataclasses.replace(grid, resolution_m=res, max_cells=4 * COARSE_TRIAL_CELLS)


def _how(base: GridParams, grid: GridParams) -> str:
    """How ``grid`` reaches farther than ``base``, said in the world's notes."""
    low, reach = _reach_of(base), _reach_of(grid)
    by_reach: dict[float, list[str]] = {}
    for name, lo, r in zip(_SIDE_NAMES, low, reach):
        if r > lo:
            by_reach.setdefault(r, []).append(name)
    if len(by_reach) == 1 and len(next(iter(by_reach.values()))) == 4:
        return f"margin widened to {next(iter(by_reach)):g} m"
    said = [f"{r:g} m on the {' and '.join(names)}" for r, names in sorted(by_reach.items(), reverse=True)]
    return "margin widened to " + ", and to ".join(said)


def _widenings(base: GridParams, margin: float, area_local: BaseGeometry, crs: CRS) -> list[GridParams]:
    """Grids reaching ``margin`` beyond the area, no side less far than ``base``'s, that fit the cell budget:
    every side, else each side alone."""
    reach = _reach_of(base)
    everywhere = dataclasses.replace(base, widen_m=_four([max(r, margin) - base.margin_m for r in reach]))
    if _fits(area_local, everywhere, crs):
        return [everywhere]
    out: list[GridParams] = []
    for k in range(4):
        if reach[k] < margin:
            widen = list(base.widen_m)
            widen[k] = margin - base.margin_m
            grid = dataclasses.replace(base, widen_m=_four(widen))
            if _fits(area_local, grid, crs):
                out.append(grid)
    return out


def _reach_of(grid: GridParams) -> list[float]:
    """How far the grid reaches beyond the area on the west, south, east and north, metres."""
    return [grid.margin_m + w for w in grid.widen_m]


def _four(values: list[float]) -> tuple[float, float, float, float]:
    west, south, east, north = values
    return west, south, east, north


@dataclass(frozen=True)
class _Reached:
    """How much of the area's water a grid joins to its sea, and of its safe water to where the vehicle can go (cells).

    ``at_edge`` and ``nav_at_edge`` are the shares of each left out whose
    water reaches the grid's edge, where a wider grid may join it.
    """

    water: int
    reach: int
    at_edge: float
    safe: int
    nav_reach: int
    nav_at_edge: float

    def cut_off(self, share: float) -> bool:
        """Whether more than ``share`` of the water, or of the safe water, is left out and reaches the grid's edge."""
        return self.at_edge > share or self.nav_at_edge > share

    @property
    def score(self) -> float:
        """The shares reached of the water and of the safe water, added."""
        return (self.reach / self.water if self.water else 1.0) + (self.nav_reach / self.safe if self.safe else 1.0)


def _reached_on(w: GridWorld, share: float) -> _Reached:
    water, reach = w.water_cells
    safe = int(np.count_nonzero(w.safe & w.area_mask))
    nav_reach = int(np.count_nonzero(w.navigable_in_area))
    # The labellings only where more than ``share`` is left out (they cost a pass over the whole grid).
    at_edge = cut_off_at_edge(w.free, w.sea, w.area_mask) / water if water - reach > share * water else 0.0
    nav_at_edge = 0.0
    if safe - nav_reach > share * safe:
        # Safe water never reaches the grid's edge (the edge is a wall): the free band along it, added,
        # says which safe water runs up to the edge.
        to_edge = w.safe | (w.free & edge_band(w.spec, w.safety_m + w.spec.resolution))
        nav_at_edge = cut_off_at_edge(to_edge, w.navigable, w.area_mask & w.safe) / safe
    return _Reached(water=water, reach=reach, at_edge=at_edge, safe=safe, nav_reach=nav_reach, nav_at_edge=nav_at_edge)


def _fits(area_local: BaseGeometry, grid: GridParams, crs: CRS) -> bool:
    return cells_for(area_local, grid, crs) <= grid.max_cells


def _load(req: WorldRequest, area_input: AreaInput, area_local: BaseGeometry, crs: CRS, grid: GridParams) -> LoadedWorld:
    safety = req.safety_m
    spec = grid_spec_for(area_local, grid, crs)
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
    return LoadedWorld(
        world=world, area_input=area_input, area_local=area_local, charts=charts, crs=crs, spec=spec,
        part=req.part,
    )
