"""Frozen parameter sets passed between the stages, validated on construction.

Units are in the names: ``_m`` metres, ``_m2`` square metres, ``_deg``
degrees. Invalid values raise :class:`usvplan.errors.ParameterError` naming
the CLI option, so the CLI can pass user input straight in.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

from usvplan.errors import ParameterError

RGB = tuple[int, int, int]

#: Speck size removed from printed charts by default, square metres.
DEFAULT_SPECK_M2 = 400.0


def _finite(value: float, option: str) -> float:
    if value is None or not math.isfinite(value):
        raise ParameterError(f"{option} must be a finite number, not {value}")
    return float(value)


def require_positive(value: float, option: str) -> float:
    """Return ``value`` if it is finite and > 0, else raise naming ``option``."""
    v = _finite(value, option)
    if v <= 0:
        raise ParameterError(f"{option} must be greater than 0, not {value:g}")
    return v


def require_non_negative(value: float, option: str) -> float:
    """Return ``value`` if it is finite and >= 0, else raise naming ``option``."""
    v = _finite(value, option)
    if v < 0:
        raise ParameterError(f"{option} must be 0 or more, not {value:g}")
    return v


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
            raise ParameterError(f"--band must be 1 or more, not {self.band}")
        if self.threshold is not None:
            _finite(self.threshold, "--threshold")
        if self.threshold is not None and self.otsu:
            raise ParameterError("--threshold and --otsu exclude each other")
        if self.water_side not in ("above", "below"):
            raise ParameterError(f"--water-side must be 'above' or 'below', not {self.water_side!r}")
        overlap = set(self.water_values) & set(self.land_values)
        if overlap:
            raise ParameterError(f"values {sorted(overlap)} are in both --water-values and --land-values")
        for rgb in self.land_colors + self.water_colors:
            if len(rgb) != 3 or not all(0 <= c <= 255 for c in rgb):
                raise ParameterError(f"colour {rgb} is not an RGB triple in 0..255")
        require_positive(self.color_tolerance, "--color-tolerance")
        if self.min_speck_m2 is not None:
            require_non_negative(self.min_speck_m2, "--min-speck")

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
        _finite(self.min_depth_m, "--min-depth")
        require_positive(self.hazard_radius_m, "--hazard-radius")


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
    """

    resolution_m: float = 10.0
    margin_m: float = 250.0
    max_cells: int = 60_000_000

    def __post_init__(self) -> None:
        require_positive(self.resolution_m, "--resolution")
        require_non_negative(self.margin_m, "--margin")
        if self.max_cells < 1:
            raise ParameterError(f"--max-cells must be 1 or more, not {self.max_cells}")
