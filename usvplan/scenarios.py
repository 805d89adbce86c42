"""The reference paper's two test worlds, rebuilt (its section 4.1, tables 3 and 5).

The paper gives, for each world, the start and end of the M-line, the hit
points of its planners, the safety radius (2 units), the sensor range (80
units, section 4.3), and figures and words for the obstacle: in mode 1 it
"extends far to starboard and little to port", in mode 3 it is narrower
than D/2 on both sides. The obstacles below are drawn to fit: they span the
M-line between the hit points, their widths are chosen so that the improved
Bug's bypass comes near the paper's length, and their borders are jagged
(deterministically) the way a binarised chart's are, which is where the
traditional Bug's stair steps and dead ends come from.

Units are metres on a 1 m grid with cell centres on whole coordinates, so
the paper's points are cell centres. The vehicle turns on a radius of
about 2 units.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pyproj import CRS
from shapely.geometry import GeometryCollection, Polygon, box

from usvplan.chart import VectorChart
from usvplan.grid.spec import GridSpec
from usvplan.mission import MissionParams
from usvplan.params import Vehicle
from usvplan.sensor import SensorParams
from usvplan.sweep import SweepParams
from usvplan.world import GridWorld, build_world

#: The paper's figures: hit points and bypass lengths (tables 3 and 5).
PAPER_TABLES = {
    "mode1": {
        "traditional": {"hits": [(31, 159), (31, 52)], "path_length": 206.1543, "bypass_length": 161.1543, "time_ms": 24.973},
        "expanded": {"hits": [(31, 162), (31, 49)], "path_length": 208.3970, "bypass_length": 170.3970, "time_ms": 25.274},
        "improved": {"hits": [(31, 162), (31, 49)], "path_length": 167.5685, "bypass_length": 130.5685, "time_ms": 22.198},
    },
    "mode3": {
        "traditional": {"hits": [(185, 155), (185, 275)], "path_length": 591.8284, "bypass_length": 552.4142, "time_ms": 45.256},
        "expanded": {"hits": [(185, 155), (185, 275)], "path_length": 607.0000, "bypass_length": 571.0000, "time_ms": 45.718},
        "improved": {"hits": [(185, 155), (185, 275)], "path_length": 525.8600, "bypass_length": 489.8600, "time_ms": 39.392},
    },
}

#: The paper's smoothness figures (tables 4 and 6): before and after smoothing.
PAPER_SMOOTHNESS = {
    "mode1": {
        "before": {"point_angle_std_deg": 22.7714, "point_angle_var_deg2": 518.5376, "course_angle_std_deg": 31.8955, "course_angle_var_deg2": 1017.3214, "corner_angle_mean_deg": 163.13},
        "after": {"point_angle_std_deg": 1.7058, "point_angle_var_deg2": 2.9099, "course_angle_std_deg": 12.8192, "course_angle_var_deg2": 164.3311, "corner_angle_mean_deg": 178.65},
    },
    "mode3": {
        "before": {"point_angle_std_deg": 30.3274, "point_angle_var_deg2": 919.7517, "course_angle_std_deg": 55.5319, "course_angle_var_deg2": 3083.7897, "corner_angle_mean_deg": 148.27},
        "after": {"point_angle_std_deg": 1.7820, "point_angle_var_deg2": 3.1756, "course_angle_std_deg": 45.2855, "course_angle_var_deg2": 2050.7763, "corner_angle_mean_deg": 177.98},
    },
}

SAFETY = 2.0
SENSOR_RANGE = 80.0
SPACING = SENSOR_RANGE * math.sqrt(2.0)


@dataclass(frozen=True, eq=False)
class PaperWorld:
    """One of the paper's worlds: the grid world, the M-line and the mission parameters."""

    name: str
    world: GridWorld
    start: tuple[float, float]
    end: tuple[float, float]
    obstacle: Polygon

    def params(self, planner: str, smooth: bool = True) -> MissionParams:
        """Mission parameters of the paper's set-up for ``planner``."""
        return MissionParams(
            sweep=SweepParams(spacing_m=SPACING),
            sensor=SensorParams(range_m=SENSOR_RANGE),
            # 1 kn and 15 deg/s: a turning radius of about 2 units.
            vehicle=Vehicle(speed_kn=1.0, turn_rate_deg_s=15.0),
            planner=planner,
            smooth=smooth,
            # The paper's comparison sails the M-line alone: no gap-filling.
            fill=False,
        )


def jagged(outline: list[tuple[float, float]], amplitude: float, step: float, seed: int) -> Polygon:
    """A polygon whose edges are broken into ``step``-long pieces displaced by up to ``amplitude``."""
    rng = np.random.default_rng(seed)
    pts: list[tuple[float, float]] = []
    ring = outline + outline[:1]
    for (x0, y0), (x1, y1) in zip(ring[:-1], ring[1:]):
        length = math.hypot(x1 - x0, y1 - y0)
        n = max(1, int(length // step))
        nx, ny = (y1 - y0) / length, -(x1 - x0) / length
        for k in range(n):
            f = k / n
            d = 0.0 if k == 0 else float(rng.uniform(-amplitude, amplitude))
            pts.append((x0 + f * (x1 - x0) + d * nx, y0 + f * (y1 - y0) + d * ny))
    return Polygon(pts).buffer(0)


def _world(name: str, obstacle: Polygon, bounds: tuple[float, float, float, float], area: Polygon) -> GridWorld:
    west, south, east, north = bounds
    spec = GridSpec(
        west=west - 0.5,
        north=north + 0.5,
        resolution=1.0,
        rows=int(north - south) + 1,
        cols=int(east - west) + 1,
        crs=CRS.from_epsg(32651),
    )
    chart = VectorChart(
        source=f"paper {name}",
        obstacles=GeometryCollection([obstacle]),
        walls=GeometryCollection(),
        coverage=None,
        extent=obstacle.bounds,
        description=f"the paper's {name} obstacle, rebuilt",
    )
    # The paper's figures are measured at grid nodes: the safety distance at cell centres.
    return build_world(area, [chart], spec, SAFETY, clearance="centres")


def mode1() -> PaperWorld:
    """Mode 1: start (31, 177), end (31, 30); the obstacle reaches far to starboard (west), little to port."""
    start, end = (31.0, 177.0), (31.0, 30.0)
    # Heading south, starboard is west. The border runs out of sensor range
    # to the west; to the east it ends 6 units from the M-line.
    outline = [(-75.0, 52.5), (37.5, 52.5), (37.5, 158.5), (-75.0, 158.5)]
    obstacle = jagged(outline, amplitude=1.2, step=4.0, seed=1)
    area = box(-60.0, 20.0, 120.0, 190.0)
    return PaperWorld("mode1", _world("mode1", obstacle, (-60.0, 0.0, 120.0, 210.0), area), start, end, obstacle)


def mode3() -> PaperWorld:
    """Mode 3: start (185, 143), end (185, 298); the obstacle is narrower than D/2 on both sides."""
    start, end = (185.0, 143.0), (185.0, 298.0)
    # Heading north, port is west: 15 units to port, 25 to starboard.
    outline = [(170.0, 157.5), (210.0, 157.5), (210.0, 272.5), (170.0, 272.5)]
    obstacle = jagged(outline, amplitude=1.2, step=4.0, seed=3)
    area = box(100.0, 120.0, 270.0, 320.0)
    return PaperWorld("mode3", _world("mode3", obstacle, (90.0, 60.0, 280.0, 380.0), area), start, end, obstacle)


@dataclass(frozen=True, eq=False)
class CoverageWorld:
    """One of the section 4.3 environments: an area with an obstacle field, swept by whole-area lanes."""

    name: str
    world: GridWorld
    obstacles: tuple[Polygon, ...]

    def params(self, planner: str) -> MissionParams:
        """The paper's set-up: sensor 80, safety 2, lanes over the whole area, no gap-filling."""
        return MissionParams(
            sweep=SweepParams(spacing_m=SPACING, angle_deg=0.0, layout="lanes"),
            sensor=SensorParams(range_m=SENSOR_RANGE),
            vehicle=Vehicle(speed_kn=1.0, turn_rate_deg_s=15.0),
            planner=planner,
            fill=False,
        )


def _ring(cx: float, cy: float, r: float, n: int, phase: float = 0.0) -> Polygon:
    return Polygon([(cx + r * math.cos(phase + 2 * math.pi * k / n), cy + r * math.sin(phase + 2 * math.pi * k / n)) for k in range(n)])


def environment(kind: str) -> CoverageWorld:
    """Section 4.3's environment 1 (``"convex"``: convex obstacles) or 2 (``"concave"``: U, L and C shapes).

    The paper shows them only in its figure 23; these are drawn in the same
    spirit: a 480 x 340 unit area swept by lanes running north, obstacles
    across the lanes, some narrower and some wider than the sensor's reach.
    """
    if kind == "convex":
        obstacles: tuple[Polygon, ...] = (
            _ring(70.0, 120.0, 22.0, 24),
            box(150.0, 200.0, 200.0, 260.0),
            _ring(300.0, 90.0, 30.0, 6, 0.3),
            Polygon([(380.0, 180.0), (440.0, 170.0), (410.0, 250.0)]),
            _ring(250.0, 250.0, 14.0, 16),
        )
    elif kind == "concave":
        u = box(60.0, 140.0, 140.0, 220.0).difference(box(80.0, 160.0, 120.0, 230.0))
        ell = box(200.0, 60.0, 290.0, 80.0).union(box(270.0, 60.0, 290.0, 150.0))
        c = box(330.0, 180.0, 420.0, 280.0).difference(box(350.0, 200.0, 430.0, 260.0))
        obstacles = (u, ell, c, _ring(200.0, 260.0, 16.0, 20))
    else:
        raise ValueError(f"no environment {kind!r}: convex or concave")
    area = box(20.0, 20.0, 500.0, 360.0)
    spec = GridSpec(west=-0.5, north=380.5, resolution=1.0, rows=381, cols=521, crs=CRS.from_epsg(32651))
    chart = VectorChart(
        source=f"section 4.3 {kind}",
        obstacles=GeometryCollection(list(obstacles)),
        walls=GeometryCollection(),
        coverage=None,
        extent=(0.0, 0.0, 520.0, 380.0),
        description=f"section 4.3's {kind} environment, drawn after figure 23",
    )
    world = build_world(area, [chart], spec, SAFETY, clearance="centres")
    return CoverageWorld(f"environment {1 if kind == 'convex' else 2} ({kind})", world, obstacles)
