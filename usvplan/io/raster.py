"""Raster charts: GeoTIFFs and BSB/KAP raster nautical charts, through rasterio.

A raster chart is read in its own pixel grid, binarised there (where chart
text is crisp; see :mod:`usvplan.binarize`), warped onto the world grid by
the affine transform or, for charts georeferenced only by ground control
points (many BSB charts), by a polynomial fitted to the GCPs, and handed on
as a :class:`~usvplan.chart.RasterChart`.
"""

from __future__ import annotations

import math
import os
import re
import warnings

import numpy as np
import numpy.typing as npt
import rasterio
import rasterio.crs
import rasterio.warp
import shapely
from affine import Affine
from pyproj import CRS
from rasterio.control import GroundControlPoint
from rasterio.errors import RasterioIOError
from rasterio.transform import from_gcps
from rasterio.windows import Window, from_bounds
from shapely.geometry import Polygon, box
from shapely.geometry.base import BaseGeometry

from usvplan import binarize
from usvplan.chart import NODATA, OBSTACLE, RasterChart
from usvplan.crs import WGS84, to_crs
from usvplan.errors import FileInputError, UsvplanWarning
from usvplan.geometry import BBox, Mask
from usvplan.grid.spec import GridSpec
from usvplan.params import RasterOptions


def open_raster(path: str) -> rasterio.DatasetReader:
    """Open a raster dataset or raise :class:`FileInputError`."""
    try:
        return rasterio.open(path)
    except RasterioIOError as exc:
        text = str(exc)
        if "not recognized as" in text:
            text = "not a dataset GDAL can read (unknown or damaged format)"
        raise FileInputError(path, text) from None


def _georeferencing(ds: rasterio.DatasetReader, path: str) -> tuple[CRS, Affine | None, tuple[object, ...] | None]:
    """CRS and transform, or CRS and GCPs, of a dataset.

    Ground control points win when a dataset has both: a BSB chart's GCPs
    are its own georeferencing, and the geotransform GDAL may derive from
    them is only their best affine fit.
    """
    gcps, gcp_crs = ds.gcps
    if gcps and gcp_crs is not None:
        if len(gcps) < 3:
            raise FileInputError(path, f"only {len(gcps)} ground control points; 3 or more are needed")
        return CRS.from_user_input(gcp_crs.to_wkt()), None, tuple(gcps)
    if ds.crs is not None and not ds.transform.is_identity:
        return CRS.from_user_input(ds.crs.to_wkt()), ds.transform, None
    raise FileInputError(path, "has no georeferencing (no CRS with a transform, and no ground control points)")


def read_raster_chart(path: str, spec: GridSpec, window: BBox, options: RasterOptions) -> RasterChart:
    """Read and binarise a raster chart, and warp it onto the grid.

    Parameters
    ----------
    path
        GeoTIFF, BSB/KAP or any raster GDAL reads.
    spec
        The world grid (its CRS is the planning CRS).
    window
        Grid bounds in the local CRS; rasters with an affine transform are
        read only over this window.
    options
        Binarisation options.
    """
    local_crs = spec.crs
    with open_raster(path) as ds:
        crs, transform, gcps = _georeferencing(ds, path)
        if options.band > ds.count:
            raise FileInputError(path, f"has {ds.count} band(s), no band {options.band} (--band)")
        data, valid, transform, gcps = _read_window(ds, path, crs, transform, gcps, spec, window)
        colormap = _colormap(ds)
        footprint = _footprint(ds, crs, transform, gcps, data.shape[1:], local_crs)
        pixel_size_m = math.sqrt(footprint.area / (data.shape[1] * data.shape[2])) if footprint.area > 0 else 1.0
        cutline = ds.tags().get("BSB_CUTLINE")
    if cutline:
        ring = parse_cutline(cutline)
        if ring is None:
            warnings.warn(f"{path}: ignored an unreadable BSB cutline", UsvplanWarning, stacklevel=2)
        else:
            footprint = to_crs(ring, WGS84, local_crs).intersection(footprint)
    classes, description = _classify(path, data, valid, colormap, options)
    classes = binarize.resolve_ink(classes)
    speck_m2 = options.speck_area_m2()
    if speck_m2 > 0:
        min_px = int(speck_m2 / (pixel_size_m * pixel_size_m))
        classes, land_specks, water_specks = binarize.remove_specks(classes, min_px)
        description += f"; {land_specks} land specks and {water_specks} water holes under {speck_m2:g} m2 removed"
    obstacle, covered = warp_to_grid(classes, crs, transform, gcps, footprint, spec)
    return RasterChart(
        source=path,
        classes=classes,
        crs=crs,
        transform=transform,
        gcps=gcps,
        footprint=footprint,
        pixel_size_m=pixel_size_m,
        obstacle=obstacle,
        covered=covered,
        description=description,
    )


def _read_window(
    ds: rasterio.DatasetReader,
    path: str,
    crs: CRS,
    transform: Affine | None,
    gcps: tuple[object, ...] | None,
    spec: GridSpec,
    window: BBox,
) -> tuple[npt.NDArray[np.generic], npt.NDArray[np.bool_], Affine | None, tuple[object, ...] | None]:
    """The bands and the valid mask over the grid's window, decimated to what the grid needs; the georeferencing to match.

    A chart's pixels far finer than the grid's cells are read one in
    ``step`` (nearest: palette indices stay exact), so that each cell still
    averages at least :data:`MIN_PIXELS_PER_CELL` pixels a side: a full
    NOAA sheet at 0.7 m a pixel is read at about 2 m for 10 m cells.
    """
    local_crs = spec.crs
    win: Window | None = None
    if transform is not None:
        src_bounds = to_crs(box(*window), local_crs, crs).bounds
        win = from_bounds(*src_bounds, transform=transform).round_offsets().round_lengths()
        win = win.intersection(Window(0, 0, ds.width, ds.height)) if _overlaps(win, ds) else None
        if win is None:
            raise FileInputError(path, "does not overlap the search area")
        transform = ds.window_transform(win)
    elif gcps:
        # A sheet georeferenced by GCPs only is read over the grid's window
        # too (a full NOAA sheet is 215 Mpx); its GCPs move with the window.
        win = _gcp_window(ds, gcps, crs, window, local_crs)
        gcps = _moved(gcps, win.col_off, win.row_off)
    w, h = (int(win.width), int(win.height)) if win is not None else (ds.width, ds.height)
    shape = (h, w)
    px = math.sqrt(max(_footprint(ds, crs, transform, gcps, shape, local_crs).area, 1e-9) / (w * h))
    step = max(1, int(spec.resolution / (MIN_PIXELS_PER_CELL * px)))
    if step == 1:
        return ds.read(window=win), _valid_mask(ds, win), transform, gcps
    out = (max(1, h // step), max(1, w // step))
    data = ds.read(window=win, out_shape=(ds.count, *out), resampling=rasterio.enums.Resampling.nearest)
    valid = np.asarray(ds.dataset_mask(window=win, out_shape=out, resampling=rasterio.enums.Resampling.nearest) > 0)
    sx, sy = w / out[1], h / out[0]
    if transform is not None:
        transform = transform * Affine.scale(sx, sy)
    if gcps:
        gcps = _moved(gcps, 0.0, 0.0, sx, sy)
    return data, valid, transform, gcps


#: Chart pixels a grid cell averages, at least, along each side, when a chart is decimated.
MIN_PIXELS_PER_CELL = 3


def warp_to_grid(
    classes: npt.NDArray[np.uint8],
    crs: CRS,
    transform: Affine | None,
    gcps: tuple[object, ...] | None,
    footprint: BaseGeometry,
    spec: GridSpec,
) -> tuple[Mask, Mask]:
    """Obstacle and coverage masks of a classified raster on the grid.

    The obstacle fraction of the chart pixels under each cell is averaged;
    a cell is an obstacle when half or more of its covered area is.
    """
    src = np.where(classes == NODATA, np.nan, classes == OBSTACLE).astype(np.float32)
    dst = np.full(spec.shape, np.nan, dtype=np.float32)
    kwargs: dict[str, object] = {}
    if transform is not None:
        kwargs["src_transform"] = transform
    else:
        kwargs["gcps"] = list(gcps or ())
    rasterio.warp.reproject(
        source=src,
        destination=dst,
        src_crs=rasterio.crs.CRS.from_wkt(crs.to_wkt()),
        src_nodata=np.nan,
        dst_transform=spec.transform,
        dst_crs=rasterio.crs.CRS.from_wkt(spec.crs.to_wkt()),
        dst_nodata=np.nan,
        resampling=rasterio.warp.Resampling.average,
        **kwargs,
    )
    covered = ~np.isnan(dst) & spec.rasterize(footprint)
    obstacle = covered & (np.nan_to_num(dst, nan=0.0) >= 0.5)
    return obstacle, covered


def parse_cutline(text: str) -> Polygon | None:
    """The BSB cutline (GDAL's ``BSB_CUTLINE``: lon/lat WKT, often unclosed) as a polygon."""
    pairs = re.findall(r"(-?\d+(?:\.\d*)?)\s+(-?\d+(?:\.\d*)?)", text)
    if len(pairs) < 3:
        return None
    poly = Polygon([(float(x), float(y)) for x, y in pairs])
    if not poly.is_valid:
        poly = shapely.make_valid(poly)
        if poly.geom_type != "Polygon":
            return None
    return poly if poly.area > 0 else None


#: Pixels read beyond the grid's window on a GCP-only chart: room for the
#: error of the affine fit used to find the window, and for the ink rule,
#: which gives text and soundings the class of the nearest fill.
GCP_WINDOW_PAD_PX = 512


def _gcp_window(
    ds: rasterio.DatasetReader, gcps: tuple[object, ...], crs: CRS, window: BBox, local_crs: CRS
) -> Window:
    """The pixel window of a GCP-georeferenced raster that covers the grid's ``window`` (local CRS), padded."""
    inv = ~from_gcps(list(gcps))
    x, y = np.asarray(to_crs(box(*window), local_crs, crs).exterior.coords).T
    cols, rows = inv.a * x + inv.b * y + inv.c, inv.d * x + inv.e * y + inv.f
    c0 = max(0, int(math.floor(np.min(cols))) - GCP_WINDOW_PAD_PX)
    r0 = max(0, int(math.floor(np.min(rows))) - GCP_WINDOW_PAD_PX)
    c1 = min(ds.width, int(math.ceil(np.max(cols))) + GCP_WINDOW_PAD_PX)
    r1 = min(ds.height, int(math.ceil(np.max(rows))) + GCP_WINDOW_PAD_PX)
    if c1 <= c0 or r1 <= r0:
        raise FileInputError(ds.name, "does not overlap the search area")
    return Window(c0, r0, c1 - c0, r1 - r0)


def _moved(gcps: tuple[object, ...], col_off: float, row_off: float, sx: float = 1.0, sy: float = 1.0) -> tuple[object, ...]:
    """The GCPs in the pixel frame of a window at ``(col_off, row_off)`` read ``sx`` x ``sy`` pixels to one.

    A polynomial fit of the GCPs moves with them exactly, so the warp is unchanged.
    """
    out = []
    for g in gcps:
        assert isinstance(g, GroundControlPoint)
        out.append(GroundControlPoint(row=(g.row - row_off) / sy, col=(g.col - col_off) / sx, x=g.x, y=g.y, z=g.z, id=g.id, info=g.info))
    return tuple(out)


def _overlaps(win: Window, ds: rasterio.DatasetReader) -> bool:
    return bool(
        win.col_off < ds.width and win.row_off < ds.height and win.col_off + win.width > 0 and win.row_off + win.height > 0
    )


def _valid_mask(ds: rasterio.DatasetReader, win: Window | None) -> npt.NDArray[np.bool_]:
    """Pixels with data: the dataset mask (nodata value, alpha or mask band)."""
    mask = ds.dataset_mask(window=win)
    return np.asarray(mask > 0)


def _colormap(ds: rasterio.DatasetReader) -> npt.NDArray[np.uint8] | None:
    """The palette of band 1 as a (256, 3) array, or ``None``."""
    if ds.colorinterp and ds.colorinterp[0] == rasterio.enums.ColorInterp.palette:
        try:
            cmap = ds.colormap(1)
        except ValueError:
            return None
        lut = np.zeros((256, 3), dtype=np.uint8)
        for k, rgba in cmap.items():
            if 0 <= k < 256:
                lut[k] = rgba[:3]
        return lut
    return None


def _footprint(
    ds: rasterio.DatasetReader,
    crs: CRS,
    transform: Affine | None,
    gcps: tuple[object, ...] | None,
    shape: tuple[int, ...],
    local_crs: CRS,
) -> BaseGeometry:
    """The raster's extent as a polygon in the local CRS."""
    rows, cols = int(shape[0]), int(shape[1])
    t = transform if transform is not None else from_gcps(list(gcps or ()))
    corners = [(t.c + t.a * x + t.b * y, t.f + t.d * x + t.e * y) for x, y in ((0, 0), (cols, 0), (cols, rows), (0, rows))]
    return to_crs(Polygon(corners), crs, local_crs)


def _classify(
    path: str,
    data: npt.NDArray[np.generic],
    valid: npt.NDArray[np.bool_],
    colormap: npt.NDArray[np.uint8] | None,
    o: RasterOptions,
) -> tuple[npt.NDArray[np.uint8], str]:
    """First-pass classes (land, water, ink, no data) and a description."""
    band = data[o.band - 1]
    if o.uses_values:
        desc = "values: water " + (",".join(f"{v:g}" for v in o.water_values) or "the rest")
        desc += ", land " + (",".join(f"{v:g}" for v in o.land_values) or "the rest")
        return binarize.classify_values(band, valid, o.water_values, o.land_values), desc
    if o.threshold is not None or o.otsu:
        if colormap is not None:
            # Threshold the palette's blue channel: on nautical charts land
            # fill is yellow-buff (low blue) and water white or blue.
            values = colormap[band.astype(np.intp), 2].astype(np.float64)
            what = "palette blue channel"
        else:
            values = band.astype(np.float64)
            what = f"band {o.band}"
        t = o.threshold if o.threshold is not None else binarize.otsu_threshold(values[valid])
        how = "Otsu threshold" if o.otsu else "threshold"
        return (
            binarize.classify_threshold(values, valid, t, o.water_side),
            f"{how} {t:g} on {what}, water {o.water_side}",
        )
    land = o.land_colors or binarize.NOAA_LAND_COLORS
    water = o.water_colors or binarize.NOAA_WATER_COLORS
    if colormap is not None:
        pal_cls = binarize.classify_palette(colormap, land, water, o.color_tolerance)
        out = pal_cls[band.astype(np.intp)]
        out[~valid] = NODATA
        used = np.unique(band[valid])
        land_idx = [int(i) for i in used if pal_cls[i] == 0]
        water_idx = [int(i) for i in used if pal_cls[i] == 1]
        desc = f"palette colours: land {land_idx}, water {water_idx}, the rest ink"
        if not land_idx and not water_idx:
            raise FileInputError(path, "no palette colour is near a land or water colour; give --land-color/--water-color")
        return out, desc
    if data.shape[0] >= 3:
        if data.dtype != np.uint8:
            raise FileInputError(path, "colour classes need an 8-bit RGB chart; use --threshold, --otsu or --water-values")
        out = binarize.classify_rgb(data[:3].astype(np.uint8), valid, land, water, o.color_tolerance)
        return out, "RGB colour classes"
    raise FileInputError(
        path,
        "cannot tell water from land in a single-band raster without a palette; "
        "give --water-values or --land-values, --threshold or --otsu",
    )


def is_raster(path: str) -> bool:
    """Whether GDAL opens ``path`` as a raster dataset."""
    if not os.path.exists(path):
        return False
    try:
        with rasterio.open(path):
            return True
    except RasterioIOError:
        return False
