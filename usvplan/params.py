"""Frozen parameter sets passed between the stages, validated on construction.

Units are in the names: ``_m`` metres, ``_m2`` square metres, ``_deg``
degrees, ``_kn`` knots. Each set is validated once, where it is constructed:
invalid values raise :class:`usvplan.errors.ParameterError` naming the
parameter (``spacing_m``), which the CLI shows as its option (``--spacing``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

from usvplan.errors import ParameterError
from usvplan.units import knots_to_m_s

RGB = tuple[int, int, int]

#: No surface vehicle planned here goes faster: a larger figure is a typing mistake.
MAX_SPEED_KN = 100.0

#: No distance the tool plans with is longer (a sweep, a safety distance, a sensor's range, a margin): a larger figure is a typing mistake.
MAX_DISTANCE_M = 100_000.0

#: Grid cells are no larger: coarser cells cannot draw a coast or a lane.
MAX_RESOLUTION_M = 1_000.0

#: No vehicle turns faster, degrees per second.
MAX_TURN_RATE_DEG_S = 180.0

#: Speck size removed from printed charts by default, square metres.
DEFAULT_SPECK_M2 = 400.0


def require_finite(value: float, param: str) -> float:
    """Return ``value`` as a float if it is a finite number, else raise naming ``param``."""
    if value is None or not math.isfinite(value):
        raise ParameterError(param, f"must be a finite number, not {value}")
    return float(value)


def require_positive(value: float, param: str) -> float:
    """Return ``value`` if it is finite and > 0, else raise naming ``param``."""
    v = require_finite(value, param)
    if v <= 0:
        raise ParameterError(param, f"must be greater than 0, not {value:g}")
    return v


def require_non_negative(value: float, param: str) -> float:
    """Return ``value`` if it is finite and >= 0, else raise naming ``param``."""
    v = require_finite(value, param)
    if v < 0:
        raise ParameterError(param, f"must be 0 or more, not {value:g}")
    return v


def require_at_most(value: float, limit: float, param: str, unit: str = "m") -> float:
    """Return ``value`` if it is at most ``limit``, else raise naming ``param`` (checks finiteness too)."""
    v = require_finite(value, param)
    if v > limit:
        raise ParameterError(param, f"must be at most {limit:,g} {unit}, not {value:g}")
    return v


def require_choice(value: str, choices: tuple[str, ...] | frozenset[str], param: str) -> str:
    """Return ``value`` if it is one of ``choices``, else raise naming ``param``."""
    if value not in choices:
        raise ParameterError(param, f"must be one of {', '.join(sorted(choices))}, not {value!r}")
    return value


@dataclass(frozen=True)
class RasterOptions:
    """How a raster chart is binarised into water and obstacle.

    Exactly one method applies, chosen in this order: explicit values
    (``water_values``/``land_values``), a threshold (``threshold`` or
    ``otsu``), colour classes (``land_colors``/``water_colors``, or the
    NOAA chart tints by default for palette and RGB charts).

    Attributes
    ----------
    band
        1-based band for values, threshold and Otsu.
    water_values, land_values
        Pixel values that are water / land. With one list only, every other
        valid value is the other class; with both, values in neither are
        chart ink, given the class of the nearest fill.
    threshold
        Band value separating water from land.
    otsu
        Choose the threshold by Otsu's method (the paper's binarisation).
    water_side
        With a threshold: water is ``"above"`` (bright, the default) or
        ``"below"`` it.
    land_colors, water_colors
        RGB fill colours of land and water; pixels nearest to neither within
        ``color_tolerance`` are ink.
    color_tolerance
        Largest RGB distance from a reference colour for a fill pixel.
    min_speck_m2
        Land specks (and water holes in land) smaller than this, in square
        metres on the ground, are removed: soundings, text, symbols. ``None``
        (the default) is 400 m2 for colour classes and thresholds, which
        read printed charts, and 0 for explicit values, which read rasters
        already classified into land and water (where a 2 x 2 cell islet is
        real).
    """

    band: int = 1
    water_values: tuple[float, ...] = ()
    land_values: tuple[float, ...] = ()
    threshold: float | None = None
    otsu: bool = False
    water_side: Literal["above", "below"] = "above"
    land_colors: tuple[RGB, ...] = ()
    water_colors: tuple[RGB, ...] = ()
    color_tolerance: float = 40.0
    min_speck_m2: float | None = None

    def __post_init__(self) -> None:
        if self.band < 1:
            raise ParameterError("band", f"must be 1 or more, not {self.band}")
        if self.threshold is not None:
            require_finite(self.threshold, "threshold")
        if self.threshold is not None and self.otsu:
            raise ParameterError("threshold", "and {} exclude each other", ("otsu",))
        require_choice(self.water_side, ("above", "below"), "water_side")
        for name, values in (("water_values", self.water_values), ("land_values", self.land_values)):
            for v in values:
                require_finite(v, name)
        overlap = set(self.water_values) & set(self.land_values)
        if overlap:
            raise ParameterError("water_values", f"and {{}} share the values {sorted(overlap)}", ("land_values",))
        for name, colours in (("land_colors", self.land_colors), ("water_colors", self.water_colors)):
            for rgb in colours:
                if len(rgb) != 3 or not all(0 <= c <= 255 for c in rgb):
                    raise ParameterError(name, f"has {rgb}, not an RGB triple in 0..255")
        require_positive(self.color_tolerance, "color_tolerance")
        if self.min_speck_m2 is not None:
            require_non_negative(self.min_speck_m2, "min_speck_m2")

    @property
    def uses_values(self) -> bool:
        """Whether explicit pixel values classify (the first method)."""
        return bool(self.water_values or self.land_values)

    def speck_area_m2(self) -> float:
        """The speck size in effect, square metres."""
        if self.min_speck_m2 is not None:
            return self.min_speck_m2
        return 0.0 if self.uses_values else DEFAULT_SPECK_M2


@dataclass(frozen=True)
class EncOptions:
    """How an S-57 ENC cell becomes obstacles.

    Attributes
    ----------
    min_depth_m
        Depth areas (DEPARE, DRGARE) whose shallowest depth DRVAL1 is below
        this, in metres, are obstacles: the vehicle's draft plus a margin.
    hazard_radius_m
        Point hazards (OBSTRN, WRECKS, UWTROC) become disks of this radius.
    structures
        Treat shoreline constructions, pontoons and hulks (SLCONS, PONTON,
        HULKES) as obstacles.
    """

    min_depth_m: float = 0.0
    hazard_radius_m: float = 10.0
    structures: bool = True

    def __post_init__(self) -> None:
        require_finite(self.min_depth_m, "min_depth_m")
        require_positive(self.hazard_radius_m, "hazard_radius_m")
        require_at_most(self.hazard_radius_m, MAX_DISTANCE_M, "hazard_radius_m")


@dataclass(frozen=True)
class ChartOptions:
    """Options for reading charts.

    Attributes
    ----------
    layers
        Vector layers to read; empty for every layer with geometry.
    raster, enc
        Options for raster charts and S-57 cells.
    """

    layers: tuple[str, ...] = ()
    raster: RasterOptions = field(default_factory=RasterOptions)
    enc: EncOptions = field(default_factory=EncOptions)


@dataclass(frozen=True)
class GridParams:
    """The grid world's cell size, margin and budget.

    Attributes
    ----------
    resolution_m
        Cell size, metres.
    margin_m
        The grid extends this far beyond the search area's bounds, metres;
        at least the sensor range so that a vehicle going round an obstacle
        near the boundary stays on the grid.
    max_cells
        Refuse grids with more cells than this.
    widen_m
        Further margin on the west, south, east and north sides, metres:
        where the area's water joins its sea only beyond one side of the
        grid, the grid is widened there alone.
    """

    resolution_m: float = 10.0
    margin_m: float = 250.0
    max_cells: int = 60_000_000
    widen_m: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        require_positive(self.resolution_m, "resolution_m")
        require_at_most(self.resolution_m, MAX_RESOLUTION_M, "resolution_m")
        require_non_negative(self.margin_m, "margin_m")
        require_at_most(self.margin_m, 2.0 * MAX_DISTANCE_M, "margin_m")
        if self.max_cells < 1:
            raise ParameterError("max_cells", f"must be 1 or more, not {self.max_cells}")
        if len(self.widen_m) != 4:
            raise ParameterError("widen_m", f"must give the west, south, east and north sides, not {self.widen_m}")
        for side in self.widen_m:
            require_non_negative(side, "widen_m")
            require_at_most(side, 2.0 * MAX_DISTANCE_M, "widen_m")


@dataclass(frozen=True)
class Vehicle:
    """The vehicle's kinematics.

    Attributes
    ----------
    speed_kn
        Constant speed through the water, knots.
    turn_rate_deg_s
        Largest rate of turn, degrees per second (the paper's r in section
        2.1); with the speed it sets the smallest turning radius.
    """

    speed_kn: float = 6.0
    turn_rate_deg_s: float = 10.0

    def __post_init__(self) -> None:
        require_positive(self.speed_kn, "speed_kn")
        require_positive(self.turn_rate_deg_s, "turn_rate_deg_s")
        require_at_most(self.turn_rate_deg_s, MAX_TURN_RATE_DEG_S, "turn_rate_deg_s", "degrees per second")
        if self.speed_kn > MAX_SPEED_KN:
            raise ParameterError("speed_kn", f"must be at most {MAX_SPEED_KN:g} knots, not {self.speed_kn:g}")

    @property
    def speed_m_s(self) -> float:
        """Speed, metres per second."""
        return knots_to_m_s(self.speed_kn)

    @property
    def turn_radius_m(self) -> float:
        """Smallest turning radius at speed, metres."""
        return self.speed_m_s / math.radians(self.turn_rate_deg_s)
