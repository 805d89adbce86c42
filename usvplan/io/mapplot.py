"""``map.png``: what was searched and what was missed, at a glance.

Drawn with matplotlib's object interface on an Agg canvas (no pyplot, no
global backend, no screen): the chart (land, water searched, water missed,
water cut off, no data), the search area, the planned lanes, the route, the
obstacles met, the commence search point and the end, a scale bar, a north
arrow (true north, from the grid's convergence) and a legend. The picture
is 1600 x 1200 pixels whatever the grid.
"""

from __future__ import annotations

import math
import os

import numpy as np
import numpy.typing as npt
import shapely
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import ListedColormap
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import FancyArrow, Patch, Rectangle

from usvplan.mission import Mission

WIDTH_PX, HEIGHT_PX, DPI = 1600, 1200, 100
_MAX_IMAGE = 1600

# Map classes and their colours.
_LAND, _SEARCHED, _MISSED, _CUT_OFF, _NODATA, _OUTSIDE = range(6)
_COLOURS = ["#d9c89e", "#9ecae1", "#e31a1c", "#6a7f99", "#bdbdbd", "#deebf7"]


def _nice_length(span_m: float) -> float:
    """A round length (1, 2, 5 x 10^k m) about a fifth of ``span_m``."""
    target = span_m / 5.0
    exp = math.floor(math.log10(target))
    for m in (5.0, 2.0, 1.0):
        if m * 10**exp <= target:
            return m * 10**exp
    return 10**exp


def write_map(path: str | os.PathLike[str], mission: Mission, title: str) -> None:
    """Draw the mission's map as a PNG."""
    m = mission
    west, south, east, north = m.world.spec.bounds
    fig = Figure(figsize=(WIDTH_PX / DPI, HEIGHT_PX / DPI), dpi=DPI)
    FigureCanvasAgg(fig)
    ax = fig.add_axes((0.04, 0.05, 0.78, 0.88))
    ax.imshow(
        _classes(m),
        extent=(west, east, south, north),
        origin="upper",
        cmap=ListedColormap(_COLOURS),
        vmin=0,
        vmax=len(_COLOURS) - 1,
        interpolation="nearest",
    )
    _plan(ax, m)
    ax.set_xlim(west, east)
    ax.set_ylim(south, north)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    ax.set_title(title, fontsize=13)
    _scale_bar(ax, m.world.spec.bounds)
    _north_arrow(ax, m.world.spec.bounds, m.params.sweep.grid_north_deg)
    fig.legend(handles=_legend(), loc="center right", fontsize=11, frameon=False)
    fig.savefig(os.fspath(path), format="png", dpi=DPI)


def _classes(m: Mission) -> npt.NDArray[np.uint8]:
    """The map's class of every cell, reduced to at most 1600 pixels a side with missed cells kept visible."""
    w = m.world
    cls = np.full(w.spec.shape, _OUTSIDE, dtype=np.uint8)
    cls[w.free] = _CUT_OFF
    cls[w.sea] = _OUTSIDE
    cls[m.coverage.covered] = _SEARCHED
    cls[m.coverage.missed] = _MISSED
    cls[~w.free & ~w.nodata] = _LAND
    cls[w.nodata] = _NODATA
    step = max(1, int(math.ceil(max(w.spec.shape) / _MAX_IMAGE)))
    if step > 1:
        small = cls[::step, ::step].copy()
        rows, cols = np.nonzero(m.coverage.missed)
        small[rows // step, cols // step] = _MISSED
        cls = small
    return cls


def _plan(ax: Axes, m: Mission) -> None:
    """The area, the lanes, the route, the obstacles met, the CSP and the end."""
    for poly in shapely.get_parts(m.world.area):
        x, y = poly.exterior.xy
        ax.plot(x, y, color="black", lw=1.5)
    for lane in m.plan.lanes:
        if lane.start is not None and lane.end is not None:
            ax.plot([lane.start[0], lane.end[0]], [lane.start[1], lane.end[1]], color="#2171b5", lw=0.6, alpha=0.6)
    ax.plot(m.route[:, 0], m.route[:, 1], color="#08306b", lw=1.2)
    hits = np.array([e.hit for e in m.sim.bypasses]) if m.sim.bypasses else np.empty((0, 2))
    if len(hits):
        ax.plot(hits[:, 0], hits[:, 1], "o", color="#ff7f0e", ms=4)
    if m.plan.csp is not None:
        ax.plot(*m.plan.csp, "^", color="#2ca02c", ms=11, mec="black")
    ax.plot(m.route[-1, 0], m.route[-1, 1], "s", color="#d62728", ms=9, mec="black")


def _scale_bar(ax: Axes, bounds: tuple[float, float, float, float]) -> None:
    """A scale bar, lower left."""
    west, south, east, north = bounds
    span = east - west
    bar = _nice_length(span)
    x0 = west + 0.04 * span
    y0 = south + 0.04 * (north - south)
    ax.add_patch(Rectangle((x0, y0), bar, 0.008 * (north - south), color="black"))
    ax.text(x0 + bar / 2, y0 + 0.015 * (north - south), f"{bar / 1000:g} km" if bar >= 1000 else f"{bar:g} m",
            ha="center", va="bottom", fontsize=11)


def _north_arrow(ax: Axes, bounds: tuple[float, float, float, float], grid_north_deg: float) -> None:
    """A north arrow, upper right: true north on the grid."""
    west, south, east, north = bounds
    span = east - west
    gn = math.radians(grid_north_deg)
    length = 0.07 * min(span, north - south)
    cx, cy = east - 0.07 * span, north - 0.12 * (north - south)
    dx, dy = length * math.sin(gn), length * math.cos(gn)
    ax.add_patch(FancyArrow(cx - dx / 2, cy - dy / 2, dx, dy, width=length * 0.08, head_width=length * 0.3,
                            head_length=length * 0.3, length_includes_head=True, color="black"))
    ax.text(cx + dx / 2 * 1.25, cy + dy / 2 * 1.25, "N", ha="center", va="center", fontsize=13, fontweight="bold")


def _legend() -> list[Artist]:
    return [
        Patch(color=_COLOURS[_LAND], label="land, obstacles"),
        Patch(color=_COLOURS[_SEARCHED], label="water searched"),
        Patch(color=_COLOURS[_MISSED], label="water missed"),
        Patch(color=_COLOURS[_CUT_OFF], label="water cut off"),
        Patch(color=_COLOURS[_OUTSIDE], label="water outside the area"),
        Patch(color=_COLOURS[_NODATA], label="no chart"),
        Line2D([], [], color="black", lw=1.5, label="search area"),
        Line2D([], [], color="#2171b5", lw=0.8, label="planned lanes"),
        Line2D([], [], color="#08306b", lw=1.5, label="route"),
        Line2D([], [], marker="o", color="#ff7f0e", lw=0, label="obstacle met"),
        Line2D([], [], marker="^", color="#2ca02c", mec="black", lw=0, ms=10, label="commence search point"),
        Line2D([], [], marker="s", color="#d62728", mec="black", lw=0, ms=8, label="end"),
    ]
