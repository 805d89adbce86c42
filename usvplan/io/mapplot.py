"""``map.png``: what was searched and what was missed, at a glance, as a chart.

Drawn with matplotlib's object interface on an Agg canvas (no pyplot, no
global backend, no screen): the chart (land, water searched, water missed,
water cut off, water out of the vehicle's reach, no data), a latitude/longitude graticule labelled in degrees
and minutes, the search area, the planned lanes with their numbers, the
route with its transits, gap-filling legs and ways round obstacles met, the
missed patches (small ones circled so they show at the map's scale), the
commence search point and the end, a scale bar in kilometres and nautical
miles, a north arrow (true north, from the grid's convergence), a title and
a legend of what is on the map.

The figure takes the grid's shape: its long side is 1600 pixels and the
legend goes below the map or to its right, whichever leaves the map more
of the picture.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
import numpy.typing as npt
import shapely
from matplotlib import patheffects
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import ListedColormap
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import FancyArrow, Patch, Rectangle
from pyproj import CRS

from usvplan.crs import WGS84, transformer
from usvplan.geometry import XY, Points
from usvplan.mission import Mission
from usvplan.sweep.base import Lane, Leg, LegKind, SweepPlan
from usvplan.units import NM_M

DPI = 100
#: The figure's long side, pixels.
LONG_SIDE_PX = 1600
_MAX_IMAGE = 1600

# Map classes and their colours.
_LAND, _SEARCHED, _MISSED, _CUT_OFF, _NODATA, _OUTSIDE, _OUT_OF_REACH = range(7)
_COLOURS = ["#d9c89e", "#9ecae1", "#e31a1c", "#6a7f99", "#bdbdbd", "#deebf7", "#9e9ac8"]
_CLASS_LABELS = {
    _LAND: "land, obstacles",
    _SEARCHED: "water searched",
    _MISSED: "water missed",
    _CUT_OFF: "water cut off",
    _OUT_OF_REACH: "water out of the vehicle's reach",
    _OUTSIDE: "water outside the area",
    _NODATA: "no chart",
}
_CLASS_ORDER = (_LAND, _SEARCHED, _MISSED, _CUT_OFF, _OUT_OF_REACH, _OUTSIDE, _NODATA)

# Styles of the route's parts.
_ROUTE = "#08306b"
_LANES = "#2171b5"
_TRANSIT = "#f16913"
_FILL = "#c51b8a"
_BYPASS = "#6a3d9a"
_TOO_NEAR = "#ff4500"
#: The legend of the tight stretches that a vehicle of the turning radius sails too near land.
TOO_NEAR_LABEL = "tight turn: at the turning radius, nearer land than the safety distance"
_GRATICULE = "#6e6e6e"

# Layers, bottom to top.
_Z_CHART, _Z_GRID, _Z_LANES, _Z_AREA, _Z_ROUTE, _Z_LEGS, _Z_MARKS, _Z_TEXT = range(8)

#: Graticule intervals to choose from, minutes of arc.
GRATICULE_MINUTES = (1, 2, 5, 10, 15, 30, 60, 120, 300)
#: Lane numbers drawn at most (every k-th lane beyond this).
MAX_LANE_LABELS = 60
#: Missed patches smaller than this on the picture, pixels across, are circled.
MIN_PATCH_PX = 14.0

# Layout, inches: margins round the map, the legend's rows and the character width of its labels.
_LEFT, _RIGHT, _TOP, _BOTTOM = 0.30, 0.10, 0.36, 0.28
_ROW_IN, _CHAR_IN, _HANDLE_IN, _LEGEND_PAD_IN = 0.22, 0.068, 0.62, 0.12
_FONT = 9
#: Legend rows below the map at most; more, and the legend goes beside it.
_MAX_ROWS_BELOW = 4


def graticule_interval(span_deg: float) -> int:
    """The graticule's interval for ``span_deg`` degrees across, minutes of arc.

    The smallest of :data:`GRATICULE_MINUTES` giving at most eight lines
    across (so about three to eight); the largest when even that gives more.
    """
    span_min = abs(span_deg) * 60.0
    for step in GRATICULE_MINUTES:
        if span_min / step <= 8.0:
            return step
    return GRATICULE_MINUTES[-1]


def format_dm(value_deg: float, axis: Literal["lat", "lon"]) -> str:
    """A graticule label in whole degrees and minutes: ``38°50'N``, ``121°32'E``, ``5°00'W``.

    Rounded to the nearest minute; the equator and the prime meridian have
    no hemisphere letter, nor has 180 degrees of longitude.
    """
    total = round(abs(value_deg) * 60.0)
    deg, minutes = divmod(total, 60)
    hemis = "NS" if axis == "lat" else "EW"
    hemi = "" if total == 0 or (axis == "lon" and total == 180 * 60) else hemis[0 if value_deg > 0 else 1]
    return f"{deg}°{minutes:02d}'{hemi}"


def lanes_label_every(count: int) -> int:
    """Label every k-th lane so that at most :data:`MAX_LANE_LABELS` lanes are numbered: k in 1, 2, 5, 10, 20, 50..."""
    k = 1
    steps = (1, 2, 5)
    i = 0
    while math.ceil(count / k) > MAX_LANE_LABELS:
        i += 1
        k = steps[i % 3] * 10 ** (i // 3)
    return k


def _nice_length(target: float, steps: Sequence[float] = (5.0, 2.0, 1.0)) -> float:
    """The largest round length (``steps`` x 10^k) not over ``target``."""
    exp = math.floor(math.log10(target))
    for m in steps:
        if m * 10**exp <= target:
            return m * 10**exp
    return 10.0**exp


@dataclass(frozen=True)
class MapLayout:
    """Where the map, its title and its legend go, figure inches and fractions.

    Attributes
    ----------
    figsize
        Width and height, inches.
    axes
        The map's ``(left, bottom, width, height)``, figure fractions.
    legend_anchor, legend_loc
        Where the legend is anchored (figure fractions) and by which of its points.
    ncol
        The legend's columns.
    """

    figsize: tuple[float, float]
    axes: tuple[float, float, float, float]
    legend_anchor: tuple[float, float]
    legend_loc: Literal["upper center", "center left"]
    ncol: int

    @property
    def map_share(self) -> float:
        """The map's share of the figure."""
        return self.axes[2] * self.axes[3]


def map_layout(aspect: float, entries: int, longest_label: int) -> MapLayout:
    """The figure for a map ``aspect`` times as wide as tall and a legend of ``entries`` labels.

    The long side is :data:`LONG_SIDE_PX`. The legend goes below the map,
    in as many columns as its width holds, unless that takes more than
    :data:`_MAX_ROWS_BELOW` rows (a tall, narrow map): then beside it, on
    the right; of the two the one leaving the map the larger share of the
    figure when both fit.
    """
    a = min(max(aspect, 0.05), 20.0)
    entry_in = _HANDLE_IN + _CHAR_IN * longest_label
    below = _legend_below(a, entries, entry_in)
    right = _legend_right(a, entries, entry_in)
    if below is None or right.map_share > below.map_share:
        return right
    return below


def _rounded(inches: float) -> float:
    """Inches to whole pixels."""
    return round(inches * DPI) / DPI


def _legend_below(a: float, entries: int, entry_in: float) -> MapLayout | None:
    """The layout with the legend below the map, or ``None`` when it would take too many rows."""
    long_in = LONG_SIDE_PX / DPI
    width, h, ncol, legend_h = long_in, 0.0, 1, 0.0
    for _ in range(3):
        ncol = max(1, min(entries, int((width - 2 * _LEGEND_PAD_IN) // entry_in)))
        legend_h = math.ceil(entries / ncol) * _ROW_IN + _LEGEND_PAD_IN
        h = min((long_in - _LEFT - _RIGHT) / a, long_in - _TOP - _BOTTOM - legend_h)
        width = max(a * h + _LEFT + _RIGHT, entry_in + 2 * _LEGEND_PAD_IN)
    if math.ceil(entries / ncol) > _MAX_ROWS_BELOW:
        return None
    w_fig, h_fig = _rounded(width), _rounded(h + _TOP + _BOTTOM + legend_h)
    left = _LEFT + (w_fig - a * h - _LEFT - _RIGHT) / 2.0
    return MapLayout(
        figsize=(w_fig, h_fig),
        axes=(left / w_fig, (_BOTTOM + legend_h) / h_fig, a * h / w_fig, h / h_fig),
        legend_anchor=((left + a * h / 2) / w_fig, legend_h / h_fig),
        legend_loc="upper center",
        ncol=ncol,
    )


def _legend_right(a: float, entries: int, entry_in: float) -> MapLayout:
    """The layout with the legend in one column right of the map."""
    long_in = LONG_SIDE_PX / DPI
    legend_w = entry_in + _LEGEND_PAD_IN
    h = min((long_in - _LEFT - _RIGHT - legend_w) / a, long_in - _TOP - _BOTTOM)
    w_fig = _rounded(_LEFT + a * h + legend_w + _RIGHT)
    h_fig = _rounded(max(h + _TOP + _BOTTOM, entries * _ROW_IN + 2 * _LEGEND_PAD_IN))
    bottom = (h_fig - h - _TOP) / h_fig
    return MapLayout(
        figsize=(w_fig, h_fig),
        axes=(_LEFT / w_fig, bottom, a * h / w_fig, h / h_fig),
        legend_anchor=((_LEFT + a * h + 0.05) / w_fig, bottom + h / h_fig / 2),
        legend_loc="center left",
        ncol=1,
    )


@dataclass(frozen=True, eq=False)
class MapDrawing:
    """A drawn map and what is on it.

    Attributes
    ----------
    figure, axes
        The figure (on an Agg canvas) and the map's axes.
    layout
        Its layout.
    legend
        The legend's labels, in order.
    graticule
        The labels of the meridians (bottom edge) and of the parallels (left edge).
    lane_labels
        The lane numbers drawn.
    circled
        Missed patches circled for being small on the picture.
    """

    figure: Figure
    axes: Axes
    layout: MapLayout
    legend: tuple[str, ...]
    graticule: tuple[tuple[str, ...], tuple[str, ...]]
    lane_labels: tuple[int, ...]
    circled: int


def write_map(path: str | os.PathLike[str], mission: Mission, title: str) -> None:
    """Draw the mission's map as a PNG.

    Parameters
    ----------
    path
        Where to write it.
    mission
        The mission; its grid's CRS places the graticule.
    title
        The map's title.
    """
    draw_map(mission, title).figure.savefig(os.fspath(path), format="png", dpi=DPI)


def draw_map(mission: Mission, title: str) -> MapDrawing:
    """Draw the mission's map on a new figure (see :func:`write_map`), and say what is on it."""
    m = mission
    spec = m.world.spec
    west, south, east, north = spec.bounds
    aspect = (east - west) / (north - south)
    classes = _classes(m)
    handles = _class_handles(classes)
    # The map's scale hardly depends on the legend: take it with a legend of every entry.
    guess = map_layout(aspect, len(handles) + 12, 24)
    plan = _Plan(m, guess.axes[2] * guess.figsize[0] * DPI / (east - west))
    handles += plan.handles()
    labels = [str(h.get_label()) for h in handles]
    layout = map_layout(aspect, len(labels), max(len(s) for s in labels))
    fig = Figure(figsize=layout.figsize, dpi=DPI)
    FigureCanvasAgg(fig)
    ax = fig.add_axes(layout.axes)
    _draw_chart(ax, classes, spec.bounds)
    ax.set_xlim(west, east)
    ax.set_ylim(south, north)
    ax.set_aspect("equal")
    m_per_pt = (east - west) / (layout.axes[2] * layout.figsize[0] * 72.0)
    graticule = _graticule(ax, spec.bounds, spec.crs)
    plan.draw(ax, m_per_pt)
    _scale_bar(ax, spec.bounds, m_per_pt)
    _north_arrow(ax, spec.bounds, m.params.sweep.grid_north_deg, m_per_pt)
    for side in ax.spines.values():
        side.set_linewidth(0.8)
    fig.text(layout.axes[0] + layout.axes[2] / 2, 1.0 - 0.08 / layout.figsize[1], title,
             ha="center", va="top", fontsize=12, wrap=True)
    fig.legend(handles=handles, loc=layout.legend_loc, bbox_to_anchor=layout.legend_anchor, ncol=layout.ncol,
               fontsize=_FONT, frameon=False, handlelength=2.4, columnspacing=1.2, borderaxespad=0.2)
    return MapDrawing(fig, ax, layout, tuple(labels), graticule, plan.lane_labels, plan.circled)


def _draw_chart(ax: Axes, classes: npt.NDArray[np.uint8], bounds: tuple[float, float, float, float]) -> None:
    """The map's classes as an image under everything else, local metres."""
    west, south, east, north = bounds
    ax.imshow(classes, extent=(west, east, south, north), origin="upper", cmap=ListedColormap(_COLOURS),
              vmin=0, vmax=len(_COLOURS) - 1, interpolation="nearest", zorder=_Z_CHART)


def _classes(m: Mission) -> npt.NDArray[np.uint8]:
    """The map's class of every cell, reduced to at most 1600 pixels a side with missed cells kept visible."""
    w = m.world
    step = max(1, math.ceil(max(w.spec.shape) / _MAX_IMAGE))
    # Each pixel is one cell's class, so the classes are found on the cells kept only.
    pick = (slice(None, None, step), slice(None, None, step))
    free, nodata, missed = w.free[pick], w.nodata[pick], m.coverage.missed
    cls = np.full(free.shape, _OUTSIDE, dtype=np.uint8)
    cls[free] = _CUT_OFF
    cls[w.sea[pick]] = _OUTSIDE
    # The area's water joined to its sea that the route neither searched nor missed: the vehicle cannot
    # reach it (beyond channels narrower than twice the safety distance), as the report says.
    cls[(w.sea & w.area_mask)[pick]] = _OUT_OF_REACH
    cls[m.coverage.covered[pick]] = _SEARCHED
    cls[missed[pick]] = _MISSED
    cls[~free & ~nodata] = _LAND
    cls[nodata] = _NODATA
    if step > 1:
        rows, cols = np.nonzero(missed)
        cls[rows // step, cols // step] = _MISSED
    return cls


def _class_handles(classes: npt.NDArray[np.uint8]) -> list[Artist]:
    """Legend entries of the chart classes on the map."""
    present = set(np.unique(classes).tolist())
    return [Patch(color=_COLOURS[c], label=_CLASS_LABELS[c]) for c in _CLASS_ORDER if c in present]


def _graticule(
    ax: Axes, bounds: tuple[float, float, float, float], crs: CRS
) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """Meridians and parallels at a round interval, labelled where they leave the map's bottom and left edges."""
    west, south, east, north = bounds
    to_ll = transformer(crs, WGS84)
    from_ll = transformer(WGS84, crs)
    t = np.linspace(0.0, 1.0, 60)
    ex = np.concatenate([west + (east - west) * t, np.full(60, east), east - (east - west) * t, np.full(60, west)])
    ey = np.concatenate([np.full(60, south), south + (north - south) * t, np.full(60, north), north - (north - south) * t])
    lon, lat = (np.asarray(v, dtype=np.float64) for v in to_ll.transform(ex, ey))
    lon = (lon - lon[0] + 180.0) % 360.0 - 180.0 + lon[0]
    (lon0, lon1), (lat0, lat1) = (lon.min(), lon.max()), (lat.min(), lat.max())
    ticks: dict[str, tuple[list[float], list[str]]] = {"lon": ([], []), "lat": ([], [])}
    for axis, lo, hi, other in (("lon", lon0, lon1, (lat0, lat1)), ("lat", lat0, lat1, (lon0, lon1))):
        step = graticule_interval(hi - lo)
        pad = (other[1] - other[0]) * 0.1 + 1e-6
        along = np.linspace(other[0] - pad, other[1] + pad, 200)
        for k in range(math.ceil(lo * 60.0 / step), math.floor(hi * 60.0 / step) + 1):
            value = k * step / 60.0
            if axis == "lon":
                x, y = from_ll.transform(np.full_like(along, value), np.clip(along, -89.9, 89.9))
            else:
                x, y = from_ll.transform(along, np.full_like(along, max(-89.9, min(89.9, value))))
            x, y = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
            ax.plot(x, y, color=_GRATICULE, lw=0.5, alpha=0.8, zorder=_Z_GRID)
            at = _crossing(y, x, south) if axis == "lon" else _crossing(x, y, west)
            lim = (west, east) if axis == "lon" else (south, north)
            if at is not None and lim[0] <= at <= lim[1]:
                ticks[axis][0].append(at)
                ticks[axis][1].append(format_dm(value if axis == "lat" else (value + 180.0) % 360.0 - 180.0, axis))  # type: ignore[arg-type]
    ax.set_xticks(ticks["lon"][0], ticks["lon"][1])
    ax.set_yticks(ticks["lat"][0], ticks["lat"][1])
    ax.tick_params(labelsize=8, length=3, colors="#333333", pad=2)
    # Latitudes along the left edge, as on a chart.
    for label in ax.get_yticklabels():
        label.set(rotation=90, ha="center", va="bottom", rotation_mode="anchor")
    return tuple(ticks["lon"][1]), tuple(ticks["lat"][1])


def _crossing(coord: npt.NDArray[np.float64], other: npt.NDArray[np.float64], at: float) -> float | None:
    """Where a line given as ``coord``, ``other`` arrays crosses ``coord == at``: the ``other`` value, or ``None``."""
    order = np.argsort(coord)
    c, o = coord[order], other[order]
    if not (c[0] <= at <= c[-1]):
        return None
    return float(np.interp(at, c, o))


def leg_polylines(legs: Sequence[Leg], kinds: frozenset[LegKind]) -> list[Points]:
    """The legs of ``kinds`` joined into polylines where one ends where the next begins, metres."""
    out: list[Points] = []
    run: list[XY] = []
    for leg in legs:
        if leg.kind in kinds:
            if run and math.dist(run[-1], leg.start) <= 1e-6:
                run.append(leg.end)
                continue
            if len(run) >= 2:
                out.append(np.asarray(run, dtype=np.float64))
            run = [leg.start, leg.end]
        elif run:
            out.append(np.asarray(run, dtype=np.float64))
            run = []
    if len(run) >= 2:
        out.append(np.asarray(run, dtype=np.float64))
    return out


def transit_legs(plan: SweepPlan) -> list[Leg]:
    """The plan's transits, but those the cells layout would call turns.

    Whole-area lanes are joined by transits; one between lanes on
    neighbouring lines, no longer than 1.5 S, is a turn to the next lane,
    as :mod:`usvplan.sweep.layout` counts them.
    """
    line = {lane.number: lane.line for lane in plan.lanes}
    legs = plan.legs
    out = []
    for k, leg in enumerate(legs):
        if leg.kind != "transit":
            continue
        before = legs[k - 1].lane if k > 0 else None
        after = legs[k + 1].lane if k + 1 < len(legs) else None
        turn = (
            before is not None and after is not None and abs(line.get(before, 0) - line.get(after, 0)) == 1
            and math.dist(leg.start, leg.end) <= 1.5 * plan.spacing_m
        )
        if not turn:
            out.append(leg)
    return out


def fill_tail(m: Mission) -> Points | None:
    """The route's gap-filling legs sailed after the pattern (:attr:`Mission.fill`), metres; ``None`` when none.

    They begin where the pattern's route ends: the last route point, before
    the first that comes near the first gap-filling point, at the end of
    the pattern's last leg (else the point just before).
    """
    if not m.fill.points or not m.plan.legs or len(m.route) < 2:
        return None
    route = m.route
    res = m.world.spec.resolution
    near = np.flatnonzero(np.hypot(*(route - np.asarray(m.fill.points[0])).T) <= max(m.coverage.radius_m, res))
    if not len(near) or near[0] == 0:
        return None
    first = int(near[0])
    end = np.asarray(m.plan.legs[-1].end)
    at_end = np.flatnonzero(np.hypot(*(route[:first] - end).T) <= res)
    start = int(at_end[-1]) if len(at_end) else first - 1
    return route[start:]


class _Plan:
    """The plan's layers: what of it is there to draw, its legend entries, and the drawing."""

    def __init__(self, m: Mission, px_per_m: float) -> None:
        self.m = m
        self.lanes = [ln for ln in m.plan.lanes if ln.skipped is None and ln.start is not None and ln.end is not None]
        self.transits = leg_polylines(transit_legs(m.plan), frozenset({"transit"}))
        self.fills = leg_polylines(m.plan.legs, frozenset({"fill"}))
        tail = fill_tail(m)
        if tail is not None:
            self.fills.append(tail)
        self.bypasses = [m.route[a : b + 1] for a, b in m.spans if b > a]
        self.hits = np.array([e.hit for e in m.sim.bypasses], dtype=np.float64).reshape(-1, 2)
        self.fill_points = np.asarray(m.fill.points, dtype=np.float64).reshape(-1, 2)
        self.small = _small_patches(m, px_per_m)
        self.too_near = _too_near(m)
        self.lane_labels: tuple[int, ...] = ()
        self.circled = 0

    def handles(self) -> list[Artist]:
        """Legend entries of what :meth:`draw` draws."""
        m = self.m
        out: list[Artist] = [Line2D([], [], color="black", lw=1.5, label="search area")]
        if len(self.small):
            out.append(Line2D([], [], marker="o", mfc="none", mec=_COLOURS[_MISSED], mew=1.5, ms=9, lw=0,
                              label="small missed patch"))
        if self.lanes:
            out.append(Line2D([], [], color=_LANES, lw=0.8, label="planned lanes (numbered)"))
        if len(m.route) >= 2:
            out.append(Line2D([], [], color=_ROUTE, lw=1.2, label="route"))
        if self.transits:
            out.append(Line2D([], [], color=_TRANSIT, lw=1.8, ls=(0, (4, 2)), label="transit"))
        if self.fills:
            out.append(Line2D([], [], color=_FILL, lw=2.4, ls=(0, (0.5, 1.6)), dash_capstyle="round",
                              label="gap-filling leg"))
        if len(self.fill_points):
            out.append(Line2D([], [], marker="D", color=_FILL, mec="white", lw=0, ms=6, label="gap-filling point"))
        if self.bypasses:
            out.append(Line2D([], [], color=_BYPASS, lw=1.8, label="way round an obstacle"))
        if len(self.hits):
            out.append(Line2D([], [], marker="o", color="#ffd92f", mec="black", lw=0, ms=7, label="obstacle met"))
        if self.too_near:
            out.append(Line2D([], [], marker="X", color=_TOO_NEAR, mec="white", lw=1.5, ms=9,
                              label=TOO_NEAR_LABEL))
        if m.plan.csp is not None:
            out.append(Line2D([], [], marker="^", color="#2ca02c", mec="black", lw=0, ms=10, label="commence search point"))
        if len(m.route):
            out.append(Line2D([], [], marker="s", color="#d62728", mec="black", lw=0, ms=8, label="end"))
        return out

    def draw(self, ax: Axes, m_per_pt: float) -> None:
        """Draw the area, lanes, route, its parts, the small missed patches and the marks."""
        m = self.m
        for poly in shapely.get_parts(m.world.area):
            for ring in (poly.exterior, *poly.interiors):
                x, y = ring.xy
                ax.plot(x, y, color="black", lw=1.5, zorder=_Z_AREA)
        for lane in self.lanes:
            assert lane.start is not None and lane.end is not None
            ax.plot([lane.start[0], lane.end[0]], [lane.start[1], lane.end[1]], color=_LANES, lw=0.6, alpha=0.6,
                    zorder=_Z_LANES)
        if len(m.route) >= 2:
            ax.plot(m.route[:, 0], m.route[:, 1], color=_ROUTE, lw=1.0, zorder=_Z_ROUTE, solid_joinstyle="round")
        for line in self.transits:
            ax.plot(line[:, 0], line[:, 1], color=_TRANSIT, lw=1.8, ls=(0, (4, 2)), zorder=_Z_LEGS)
        for line in self.fills:
            ax.plot(line[:, 0], line[:, 1], color=_FILL, lw=2.4, ls=(0, (0.5, 1.6)), dash_capstyle="round", zorder=_Z_LEGS)
        for line in self.bypasses:
            ax.plot(line[:, 0], line[:, 1], color=_BYPASS, lw=1.8, zorder=_Z_LEGS)
        if len(self.small):
            ax.plot(self.small[:, 0], self.small[:, 1], "o", mfc="none", mec=_COLOURS[_MISSED], mew=1.5,
                    ms=MIN_PATCH_PX * 72.0 / DPI, zorder=_Z_MARKS)
            self.circled = len(self.small)
        self.lane_labels = _lane_numbers(ax, self.lanes, m_per_pt)
        self._marks(ax)

    def _marks(self, ax: Axes) -> None:
        """The gap-filling points, the obstacles met, the CSP and the end."""
        m = self.m
        if len(self.fill_points):
            ax.plot(self.fill_points[:, 0], self.fill_points[:, 1], "D", color=_FILL, mec="white", ms=5,
                    zorder=_Z_MARKS)
        if len(self.hits):
            ax.plot(self.hits[:, 0], self.hits[:, 1], "o", color="#ffd92f", mec="black", ms=6, zorder=_Z_MARKS)
        for track, at in self.too_near:
            ax.plot(track[:, 0], track[:, 1], color=_TOO_NEAR, lw=1.5, zorder=_Z_MARKS)
            # Marked where it comes nearest: the track itself is a few pixels long at the map's scale.
            ax.plot(at[0], at[1], "X", color=_TOO_NEAR, mec="white", ms=9, zorder=_Z_MARKS)
        if m.plan.csp is not None:
            ax.plot(*m.plan.csp, "^", color="#2ca02c", ms=11, mec="black", zorder=_Z_MARKS + 1)
        if len(m.route):
            ax.plot(m.route[-1, 0], m.route[-1, 1], "s", color="#d62728", ms=9, mec="black", zorder=_Z_MARKS + 1)


def _too_near(m: Mission) -> list[tuple[npt.NDArray[np.float64], tuple[float, float]]]:
    """The tracks of :attr:`usvplan.mission.Mission.too_near_at_radius`, each with where it comes nearest."""
    return [(track, c.at) for track, c in m.too_near_at_radius if c.at is not None]


def _small_patches(m: Mission, px_per_m: float) -> npt.NDArray[np.float64]:
    """Centres of the missed patches (those the report lists) under :data:`MIN_PATCH_PX` across on the picture, metres."""
    spec = m.world.spec
    px_per_cell = spec.resolution * px_per_m
    out = []
    for p in m.coverage.patches:
        across = max(p.rows.stop - p.rows.start, p.cols.stop - p.cols.start) * px_per_cell
        if across < MIN_PATCH_PX:
            r, c = np.nonzero(p.mask)
            row, col = p.rows.start + r.mean() + 0.5, p.cols.start + c.mean() + 0.5
            out.append((spec.west + col * spec.resolution, spec.north - row * spec.resolution))
    return np.asarray(out, dtype=np.float64).reshape(-1, 2)


def _lane_numbers(ax: Axes, lanes: Sequence[Lane], m_per_pt: float) -> tuple[int, ...]:
    """Each lane's number (every k-th when there are many) just before its start, small."""
    every = lanes_label_every(len(lanes))
    halo = [patheffects.withStroke(linewidth=2.2, foreground="white")]
    drawn = []
    for lane in lanes:
        assert lane.start is not None and lane.end is not None
        if lane.number % every and lane.number != 1:
            continue
        (x0, y0), (x1, y1) = lane.start, lane.end
        d = math.hypot(x1 - x0, y1 - y0) or 1.0
        # Clear of the commence search point's mark at the first lane's start.
        back = (15.0 if lane.number == 1 else 8.0) * m_per_pt / d
        ax.text(x0 - (x1 - x0) * back, y0 - (y1 - y0) * back, str(lane.number), fontsize=7, color=_ROUTE,
                ha="center", va="center", zorder=_Z_TEXT, path_effects=halo, clip_on=True)
        drawn.append(lane.number)
    return tuple(drawn)


def _scale_bar(ax: Axes, bounds: tuple[float, float, float, float], m_per_pt: float) -> None:
    """Scale bars in kilometres and nautical miles, lower left, on a white ground."""
    west, south, east, _ = bounds
    target = (east - west) / 5.0
    km = _nice_length(target)
    nm = _nice_length(target / NM_M) * NM_M
    x0, y0 = west + 12 * m_per_pt, south + 12 * m_per_pt
    bar_h = 3.5 * m_per_pt
    labels = (f"{km / 1000:g} km" if km >= 1000 else f"{km:g} m", f"{nm / NM_M:g} NM")
    width = max(km, nm) + 48 * m_per_pt
    ax.add_patch(Rectangle((x0 - 6 * m_per_pt, y0 - 6 * m_per_pt), width, 34 * m_per_pt, facecolor="white",
                           edgecolor="#555555", lw=0.5, alpha=0.85, zorder=_Z_TEXT))
    for k, (length, label) in enumerate(zip((km, nm), labels)):
        y = y0 + (14 - 14 * k) * m_per_pt + 2 * m_per_pt
        ax.add_patch(Rectangle((x0, y), length, bar_h, color="black", zorder=_Z_TEXT + 1))
        ax.text(x0 + length + 5 * m_per_pt, y + bar_h / 2, label, ha="left", va="center", fontsize=9,
                zorder=_Z_TEXT + 1)


def _north_arrow(ax: Axes, bounds: tuple[float, float, float, float], grid_north_deg: float, m_per_pt: float) -> None:
    """A north arrow, upper right: true north on the grid."""
    _, _, east, north = bounds
    gn = math.radians(grid_north_deg)
    length = 30 * m_per_pt
    cx, cy = east - 26 * m_per_pt, north - 38 * m_per_pt
    dx, dy = length * math.sin(gn), length * math.cos(gn)
    ax.add_patch(FancyArrow(cx - dx / 2, cy - dy / 2, dx, dy, width=length * 0.1, head_width=length * 0.35,
                            head_length=length * 0.35, length_includes_head=True, color="black", zorder=_Z_TEXT))
    ax.text(cx + dx / 2 * 1.4, cy + dy / 2 * 1.4, "N", ha="center", va="center", fontsize=12, fontweight="bold",
            zorder=_Z_TEXT, path_effects=[patheffects.withStroke(linewidth=3, foreground="white")])


def draw_panel(ax: Axes, mission: Mission, title: str) -> None:
    """Draw one mission on an axes of a larger figure (``usvplan compare``'s routes side by side).

    The chart classes, the area, the lanes, the route and its parts, the
    marks; no legend, graticule or scale bar (the figure has one legend for
    all panels).
    """
    m = mission
    west, south, east, north = m.world.spec.bounds
    fig = ax.get_figure(root=True)
    assert isinstance(fig, Figure)
    width_in = ax.get_position().width * fig.get_figwidth()
    _draw_chart(ax, _classes(m), m.world.spec.bounds)
    plan = _Plan(m, width_in * DPI / (east - west))
    plan.draw(ax, (east - west) / (width_in * 72.0))
    ax.set_xlim(west, east)
    ax.set_ylim(south, north)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    ax.set_title(title, fontsize=_FONT)


def panel_legend() -> list[Artist]:
    """The legend entries :func:`draw_panel` may draw (the chart's classes and the route's parts)."""
    return [
        Patch(color=_COLOURS[_LAND], label="land, obstacles"),
        Patch(color=_COLOURS[_SEARCHED], label="water searched"),
        Patch(color=_COLOURS[_MISSED], label="water missed"),
        Line2D([], [], color=_ROUTE, lw=1.2, label="route"),
        Line2D([], [], color=_TRANSIT, lw=1.8, ls=(0, (4, 2)), label="transit"),
        Line2D([], [], color=_FILL, lw=2.4, ls=(0, (0.5, 1.6)), dash_capstyle="round", label="gap-filling leg"),
        Line2D([], [], color=_BYPASS, lw=1.8, label="way round an obstacle"),
        Line2D([], [], marker="o", color="#ffd92f", mec="black", lw=0, ms=7, label="obstacle met"),
    ]
