"""Writing the grid world: a GeoTIFF of the binary grid and a PNG preview."""

from __future__ import annotations

import os
import warnings

import numpy as np
import numpy.typing as npt
import rasterio
import rasterio.crs
from rasterio.errors import NotGeoreferencedWarning
from scipy import ndimage

from usvplan.world import GridWorld

#: Value of cells no chart covers in the written GeoTIFF.
GRID_NODATA = 255

# Preview classes and their colours.
_LAND, _SEA, _LAKE, _BAND, _OUTLINE, _NODATA = 0, 1, 2, 3, 4, 5
_PREVIEW_COLORS = {
    _LAND: (222, 203, 150, 255),
    _SEA: (120, 180, 230, 255),
    _LAKE: (60, 110, 160, 255),
    _BAND: (190, 220, 245, 255),
    _OUTLINE: (200, 30, 30, 255),
    _NODATA: (150, 150, 150, 255),
}
_PREVIEW_MAX_PIXELS = 2048


def grid_array(world: GridWorld, which: str = "water") -> npt.NDArray[np.uint8]:
    """The grid to write: 1 free, 0 obstacle, 255 no data.

    ``which`` is ``"water"`` (charted free water), ``"reachable"`` (water
    connected to the search area's sea) or ``"safe"`` (water beyond the
    safety distance, where the vehicle's centre may go).
    """
    free = {"water": world.free, "reachable": world.sea, "safe": world.safe}[which]
    out = free.astype(np.uint8)
    out[world.nodata] = GRID_NODATA
    return out


def write_grid_tiff(path: str | os.PathLike[str], world: GridWorld, which: str = "water") -> None:
    """Write the binary grid as a tiled, deflate-compressed uint8 GeoTIFF.

    Values: 1 free water, 0 obstacle, 255 no data (not covered by any chart).
    """
    data = grid_array(world, which)
    spec = world.spec
    profile = {
        "driver": "GTiff",
        "height": spec.rows,
        "width": spec.cols,
        "count": 1,
        "dtype": "uint8",
        "crs": rasterio.crs.CRS.from_wkt(spec.crs.to_wkt()),
        "transform": spec.transform,
        "nodata": GRID_NODATA,
        "compress": "deflate",
        "tiled": spec.rows >= 256 and spec.cols >= 256,
    }
    with rasterio.Env(GDAL_PAM_ENABLED="NO"):
        with rasterio.open(path, "w", **profile) as dst:
            dst.write(data, 1)
            dst.update_tags(
                VALUES=f"0=obstacle,1=free water ({which}),{GRID_NODATA}=no data",
                SAFETY_M=f"{world.safety_m:g}",
                SOFTWARE="usvplan",
            )


def write_grid_png(path: str | os.PathLike[str], world: GridWorld) -> None:
    """Write a palette PNG preview: land, reachable sea, cut-off water, safety band, area outline.

    Grids wider or taller than 2048 cells are shown at a whole-number
    reduction.
    """
    img = np.full(world.spec.shape, _LAND, dtype=np.uint8)
    img[world.free] = _LAKE
    img[world.sea] = _BAND
    img[world.sea & world.safe] = _SEA
    img[world.nodata] = _NODATA
    outline = world.spec.rasterize(world.area.boundary, all_touched=True)
    step = max(1, int(np.ceil(max(world.spec.shape) / _PREVIEW_MAX_PIXELS)))
    img = img[::step, ::step].copy()
    if step > 1:
        # Keep the outline visible after the reduction.
        o = ndimage.maximum_filter(outline.astype(np.uint8), size=step)[::step, ::step].astype(bool)
    else:
        o = outline
    img[o] = _OUTLINE
    with rasterio.Env(GDAL_PAM_ENABLED="NO"), warnings.catch_warnings():
        # A preview picture has no georeferencing, by design.
        warnings.simplefilter("ignore", NotGeoreferencedWarning)
        with rasterio.open(
            path, "w", driver="PNG", height=img.shape[0], width=img.shape[1], count=1, dtype="uint8"
        ) as dst:
            dst.write(img, 1)
            dst.write_colormap(1, _PREVIEW_COLORS)
