"""Binarising raster charts into water and obstacle (the paper's section 2.1.2).

Everything here works on numpy arrays in the chart's own pixel grid and
returns ``uint8`` class arrays: :data:`~usvplan.chart.OBSTACLE` (0),
:data:`~usvplan.chart.WATER` (1), :data:`~usvplan.chart.NODATA` (255), with
:data:`INK` (2) as an intermediate class for pixels that are neither fill
(chart text, soundings, contour lines, symbols, the coastline's own line).

A printed chart is fills (land buff, drying green, water blue and white)
overprinted with ink. Binarising its colours alone turns every sounding and
every letter into a small obstacle. So the pipeline is:

1. classify pixels as land fill, water fill, ink or no data (by explicit
   values, a threshold, Otsu's threshold, or colour classes);
2. give each ink pixel the class of the nearest fill pixel
   (:func:`resolve_ink`, an exact Euclidean distance transform);
3. remove land specks and water holes smaller than a minimum area
   (:func:`remove_specks`, connected-component labelling).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt
from scipy import ndimage

from usvplan.chart import NODATA, OBSTACLE, WATER

INK = 2

U8 = npt.NDArray[np.uint8]

#: Fill tints of NOAA raster nautical charts (BSB ``RGB/`` and ``DAY/``
#: palettes): land buff, and the green of areas that dry (foreshore, reefs),
#: which a surface vehicle must treat as land.
NOAA_LAND_COLORS: tuple[tuple[int, int, int], ...] = (
    (244, 232, 193),
    (238, 223, 161),
    (214, 219, 201),
    (181, 181, 123),
)
#: Water tints of NOAA charts: white (deep) and blue (shallow).
NOAA_WATER_COLORS: tuple[tuple[int, int, int], ...] = (
    (255, 255, 255),
    (209, 221, 239),
    (185, 210, 240),
)


def otsu_threshold(values: npt.ArrayLike, bins: int = 256) -> float:
    """Otsu's threshold: the cut that maximises the between-class variance.

    Parameters
    ----------
    values
        Pixel values (any shape; NaN ignored).
    bins
        Histogram bins over the value range.

    Returns
    -------
    float
        The threshold: values ``> t`` form the upper class.

    Notes
    -----
    A dozen lines on a histogram; scikit-image has it too, but is a large
    dependency for one function.
    """
    v = np.asarray(values, dtype=np.float64).ravel()
    v = v[np.isfinite(v)]
    if v.size == 0:
        raise ValueError("no finite values to threshold")
    lo, hi = float(v.min()), float(v.max())
    if lo == hi:
        return lo
    hist, edges = np.histogram(v, bins=bins, range=(lo, hi))
    centres = (edges[:-1] + edges[1:]) / 2.0
    w0 = np.cumsum(hist).astype(np.float64)
    w1 = w0[-1] - w0
    m0 = np.cumsum(hist * centres)
    mu0 = np.divide(m0, w0, out=np.zeros_like(m0), where=w0 > 0)
    mu1 = np.divide(m0[-1] - m0, w1, out=np.zeros_like(m0), where=w1 > 0)
    between = w0 * w1 * (mu0 - mu1) ** 2
    k = int(np.argmax(between[:-1]))
    return float(edges[k + 1])


def classify_values(
    band: npt.NDArray[np.generic],
    valid: npt.NDArray[np.bool_],
    water_values: Sequence[float],
    land_values: Sequence[float],
) -> U8:
    """Classify by explicit pixel values.

    With only water values, every other valid pixel is land; with only land
    values, every other valid pixel is water; with both, the rest is ink.
    """
    out = np.full(band.shape, INK, dtype=np.uint8)
    is_water = np.isin(band, np.asarray(water_values)) if water_values else None
    is_land = np.isin(band, np.asarray(land_values)) if land_values else None
    if is_water is not None and is_land is not None:
        out[is_water] = WATER
        out[is_land] = OBSTACLE
    elif is_water is not None:
        out[:] = OBSTACLE
        out[is_water] = WATER
    elif is_land is not None:
        out[:] = WATER
        out[is_land] = OBSTACLE
    else:
        raise ValueError("classify_values needs water or land values")
    out[~valid] = NODATA
    return out


def classify_threshold(
    band: npt.NDArray[np.generic],
    valid: npt.NDArray[np.bool_],
    threshold: float,
    water_side: str = "above",
) -> U8:
    """Water on one side of a threshold (``> t`` for ``"above"``, ``<= t`` for ``"below"``)."""
    above = np.asarray(band, dtype=np.float64) > threshold
    is_water = above if water_side == "above" else ~above
    out = np.where(is_water, WATER, OBSTACLE).astype(np.uint8)
    out[~valid] = NODATA
    return out


def classify_palette(
    palette: npt.NDArray[np.integer],
    land_colors: Sequence[tuple[int, int, int]],
    water_colors: Sequence[tuple[int, int, int]],
    tolerance: float,
) -> U8:
    """Class of every colour of a palette (or of any list of RGB colours).

    Parameters
    ----------
    palette
        ``(n, 3)`` RGB colours.
    land_colors, water_colors
        Reference fill colours.
    tolerance
        A colour farther than this (Euclidean, RGB 0-255) from every reference
        is ink.

    Returns
    -------
    ndarray
        ``(n,)`` classes: the class of the nearest reference, or :data:`INK`.
    """
    pal = np.asarray(palette, dtype=np.float64)[:, :3]
    refs = np.asarray(list(land_colors) + list(water_colors), dtype=np.float64)
    ref_class = np.array([OBSTACLE] * len(land_colors) + [WATER] * len(water_colors), dtype=np.uint8)
    d = np.sqrt(((pal[:, None, :] - refs[None, :, :]) ** 2).sum(axis=2))
    nearest = np.argmin(d, axis=1)
    out = ref_class[nearest].copy()
    out[d[np.arange(len(pal)), nearest] > tolerance] = INK
    return out


def classify_rgb(
    rgb: npt.NDArray[np.integer],
    valid: npt.NDArray[np.bool_],
    land_colors: Sequence[tuple[int, int, int]],
    water_colors: Sequence[tuple[int, int, int]],
    tolerance: float,
) -> U8:
    """Classify an RGB image ``(3, rows, cols)`` by colour classes.

    Colours are looked up once per distinct colour, so a scanned chart with
    few tints costs little more than a palette chart.
    """
    flat = (rgb[0].astype(np.uint32) << 16) | (rgb[1].astype(np.uint32) << 8) | rgb[2].astype(np.uint32)
    uniq, inverse = np.unique(flat.ravel(), return_inverse=True)
    pal = np.stack([(uniq >> 16) & 255, (uniq >> 8) & 255, uniq & 255], axis=1)
    cls = classify_palette(pal, land_colors, water_colors, tolerance)
    out = cls[inverse].reshape(flat.shape)
    out[~valid] = NODATA
    return out


def resolve_ink(classes: U8) -> U8:
    """Give every :data:`INK` pixel the class of the nearest non-ink pixel.

    Soundings and text printed on water become water, text printed on land
    becomes land, and a coastline's line is split between its two sides.
    """
    ink = classes == INK
    if not ink.any():
        return classes
    if ink.all():
        raise ValueError("the chart is all ink: no land or water fill to classify by")
    _, (ri, ci) = ndimage.distance_transform_edt(ink, return_indices=True)
    out = classes.copy()
    out[ink] = classes[ri[ink], ci[ink]]
    return out


_FOUR = ndimage.generate_binary_structure(2, 1)
_EIGHT = ndimage.generate_binary_structure(2, 2)


def remove_specks(classes: U8, min_pixels: int) -> tuple[U8, int, int]:
    """Remove land specks and water holes smaller than ``min_pixels``.

    Land components (8-connected) smaller than the limit become water;
    water components (4-connected) smaller than it become land. No-data
    pixels are left alone.

    Returns
    -------
    classes, land_removed, water_removed
        The cleaned array and the number of components changed.
    """
    if min_pixels <= 1:
        return classes, 0, 0
    out = classes.copy()
    land_removed = _flip_small(out, OBSTACLE, WATER, min_pixels, _EIGHT)
    water_removed = _flip_small(out, WATER, OBSTACLE, min_pixels, _FOUR)
    return out, land_removed, water_removed


def _flip_small(out: U8, cls: int, to: int, min_pixels: int, structure: npt.NDArray[np.bool_]) -> int:
    labels, n = ndimage.label(out == cls, structure=structure)
    if n == 0:
        return 0
    sizes = np.bincount(labels.ravel())
    small = sizes < min_pixels
    small[0] = False
    count = int(small.sum())
    if count:
        out[small[labels]] = to
    return count
