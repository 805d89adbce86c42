"""Coordinate reference systems: choosing the local metric frame, moving geometry into it.

usvplan plans in one local projected CRS with metre axes (by default the
WGS 84 UTM zone of the search area's centroid) and converts back to WGS 84
longitude/latitude once, when writing. Every reader reprojects into the
local CRS with :func:`to_crs`; nothing below :mod:`usvplan.io` sees degrees.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
import numpy.typing as npt
import shapely
from pyproj import CRS, Transformer
from pyproj.exceptions import CRSError
from shapely.geometry.base import BaseGeometry

from usvplan.errors import ParameterError

WGS84 = CRS.from_epsg(4326)

# Longest edge, in the source CRS's units, left between vertices before a
# reprojection: straight edges in degrees are curves in UTM, and a 9 km edge
# bows by metres. 0.005 degrees is about 500 m.
_MAX_SEGMENT_DEG = 0.005
_MAX_SEGMENT_M = 500.0


def utm_crs_for(lon: float, lat: float) -> CRS:
    """WGS 84 / UTM zone (EPSG 326zz north, 327zz south) containing a point.

    Parameters
    ----------
    lon, lat
        Degrees, WGS 84.

    Notes
    -----
    Includes the Norway (32V) and Svalbard (31X-37X) zone exceptions so the
    zone matches what charts of those waters use.
    """
    if not (math.isfinite(lon) and math.isfinite(lat)) or abs(lat) > 90:
        raise ParameterError("crs", f"cannot be chosen as a UTM zone for lon {lon}, lat {lat}")
    lon = ((lon + 180.0) % 360.0) - 180.0
    zone = int((lon + 180.0) // 6.0) + 1
    if 56.0 <= lat < 64.0 and 3.0 <= lon < 12.0:
        zone = 32
    elif 72.0 <= lat < 84.0 and lon >= 0.0:
        if lon < 9.0:
            zone = 31
        elif lon < 21.0:
            zone = 33
        elif lon < 33.0:
            zone = 35
        elif lon < 42.0:
            zone = 37
    zone = min(max(zone, 1), 60)
    return CRS.from_epsg((32600 if lat >= 0 else 32700) + zone)


def parse_crs(text: str, *, what: str = "crs", metric: bool = True) -> CRS:
    """Parse a user-given CRS ("EPSG:32651", a PROJ string, WKT).

    Parameters
    ----------
    text
        The CRS as the user wrote it.
    what
        The parameter's name, for the error message (``crs``, ``area_crs``).
    metric
        Require a projected CRS with metre axes (the planning frame).
    """
    try:
        crs = CRS.from_user_input(text)
    except CRSError as exc:
        raise ParameterError(what, f"{text!r}: not a CRS pyproj understands ({exc})") from None
    if metric:
        if not crs.is_projected:
            raise ParameterError(what, f"{text!r}: not a projected CRS; planning needs metres")
        unit = crs.axis_info[0].unit_name if crs.axis_info else ""
        if unit not in ("metre", "meter"):
            raise ParameterError(what, f"{text!r}: axis unit is {unit!r}, planning needs metres")
    return crs


def crs_label(crs: CRS) -> str:
    """Short stable name of a CRS: ``EPSG:32651`` where it has one, else its name."""
    epsg = crs.to_epsg()
    return f"EPSG:{epsg}" if epsg is not None else str(crs.name)


@lru_cache(maxsize=64)
def _transformer(src_wkt: str, dst_wkt: str) -> Transformer:
    return Transformer.from_crs(CRS.from_wkt(src_wkt), CRS.from_wkt(dst_wkt), always_xy=True)


def transformer(src: CRS, dst: CRS) -> Transformer:
    """A cached always-xy transformer (lon, lat order for geographic CRSs)."""
    return _transformer(src.to_wkt(), dst.to_wkt())


def to_crs_many(geoms: npt.ArrayLike, src: CRS, dst: CRS, *, densify: bool = True) -> npt.NDArray[np.object_]:
    """Reproject an array of shapely geometries at once (``None`` stays ``None``).

    One call into GEOS and one into PROJ for the whole array: a layer of a
    thousand piers costs about as much as one.
    """
    arr = np.asarray(geoms, dtype=object)
    if src == dst or arr.size == 0:
        return arr
    if densify:
        step = _MAX_SEGMENT_DEG if src.is_geographic else _MAX_SEGMENT_M
        arr = shapely.segmentize(arr, step)
    t = transformer(src, dst)

    def _apply(coords: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
        x, y = t.transform(coords[:, 0], coords[:, 1])
        return np.column_stack([x, y])

    return np.asarray(shapely.transform(arr, _apply), dtype=object)


def to_crs(geom: BaseGeometry, src: CRS, dst: CRS, *, densify: bool = True) -> BaseGeometry:
    """Reproject a shapely geometry, densifying long edges first.

    Parameters
    ----------
    geom
        Geometry in ``src``.
    src, dst
        Source and destination CRS.
    densify
        Insert vertices so that no edge is longer than about 500 m before
        projecting, so straight edges in one CRS stay faithful in the other.
    """
    if src == dst or geom.is_empty:
        return geom
    out: BaseGeometry = to_crs_many([geom], src, dst, densify=densify)[0]
    return out


def grid_bearing_of_true_north(crs: CRS, lon: float, lat: float) -> float:
    """Bearing of true north on the grid of ``crs`` at a point, degrees (the meridian convergence).

    A course C degrees true is the grid bearing C plus this. Measured by
    projecting a short step north along the meridian.
    """
    t = transformer(WGS84, crs)
    x0, y0 = t.transform(lon, lat)
    x1, y1 = t.transform(lon, min(lat + 1e-3, 89.999))
    return math.degrees(math.atan2(x1 - x0, y1 - y0))
