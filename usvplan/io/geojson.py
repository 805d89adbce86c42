"""GeoJSON (RFC 7946) output of plans: routes, tracks, lanes, points and areas.

Geometries arrive in WGS 84 longitude/latitude degrees; the caller
reprojects them from the local metric CRS (:func:`usvplan.crs.to_crs`).
This module only checks, orients, rounds and writes them.

The text :func:`dumps` writes is deterministic (same collection, same bytes)
and diff-friendly: one feature per line, compact within the line::

    {"type":"FeatureCollection","features":[
    {"type":"Feature","geometry":{...},"properties":{...}},
    {"type":"Feature","geometry":{...},"properties":{...}}
    ]}

UTF-8, no ``crs`` member (RFC 7946 section 4: WGS 84 is implied), and a
trailing newline. Coordinates are written in fixed notation with at most 7
decimals (about 1 cm), never in exponent form, and ``-0.0`` is written
``0.0``.

Feature styling follows the simplestyle-spec 1.1 properties that
geojson.io and GitHub read; :data:`STYLE` has a set per kind of feature.
"""

from __future__ import annotations

import datetime as _dt
import json
import math
import os
from collections.abc import Iterable, Mapping, Sequence
from typing import Any, TextIO

import numpy as np
from shapely.geometry import (
    GeometryCollection,
    LineString,
    MultiLineString,
    MultiPoint,
    MultiPolygon,
    Point,
    Polygon,
)
from shapely.geometry.base import BaseGeometry
from shapely.geometry.polygon import orient

#: Most decimals a coordinate is written with: 1e-7 degree is about 1.1 cm.
MAX_PRECISION = 7

#: simplestyle-spec 1.1 properties per kind of feature, for geojson.io.
#: Copy a set before changing it (``{**STYLE["route"], "name": ...}``): the
#: dictionaries are shared.
STYLE: dict[str, dict[str, object]] = {
    # The planned route: the line the vehicle is told to follow.
    "route": {"stroke": "#08306b", "stroke-width": 4, "stroke-opacity": 1.0},
    # The simulated track: thin, so the route stays readable beneath it.
    "track": {"stroke": "#7f7f7f", "stroke-width": 1.5, "stroke-opacity": 0.9},
    # Search lanes (simplestyle has no dash pattern, so thin and light).
    "lane": {"stroke": "#6baed6", "stroke-width": 1, "stroke-opacity": 0.8},
    # Commence search point.
    "csp": {"marker-color": "#2ca02c", "marker-symbol": "s", "marker-size": "medium"},
    "end": {"marker-color": "#d62728", "marker-symbol": "e", "marker-size": "medium"},
    # Where the avoider meets an obstacle and where it leaves it.
    "hit_point": {"marker-color": "#ff7f0e", "marker-symbol": "h", "marker-size": "small"},
    "leave_point": {"marker-color": "#9467bd", "marker-symbol": "l", "marker-size": "small"},
    "missed_area": {
        "stroke": "#e31a1c",
        "stroke-width": 1,
        "stroke-opacity": 0.8,
        "fill": "#e31a1c",
        "fill-opacity": 0.3,
    },
    # The search area: outline only, so everything inside shows through.
    "area": {
        "stroke": "#000000",
        "stroke-width": 2,
        "stroke-opacity": 1.0,
        "fill": "#000000",
        "fill-opacity": 0.0,
    },
}

Position = list[float]


def _position(x: float, y: float, precision: int) -> Position:
    """One rounded ``[lon, lat]`` position, checked for range."""
    if not (math.isfinite(x) and math.isfinite(y)):
        raise ValueError(f"coordinate ({x}, {y}) is not finite")
    # Adding 0.0 turns -0.0 (from rounding a tiny negative value) into 0.0.
    lon = round(float(x), precision) + 0.0
    lat = round(float(y), precision) + 0.0
    # Checked after rounding, so reprojection noise at +-180 degrees passes.
    if not (-180.0 <= lon <= 180.0 and -90.0 <= lat <= 90.0):
        raise ValueError(
            f"coordinate ({x}, {y}) is outside longitude [-180, 180] / latitude [-90, 90] "
            "degrees; GeoJSON geometries must be in WGS 84 longitude/latitude"
        )
    return [lon, lat]


def _positions(coords: Iterable[Sequence[float]], precision: int) -> list[Position]:
    # Positions are 2D: a Z value, if any, is dropped.
    return [_position(c[0], c[1], precision) for c in coords]


def _polygon_rings(poly: Polygon, precision: int) -> list[list[Position]]:
    # RFC 7946 section 3.1.6: exterior counter-clockwise, holes clockwise.
    # Oriented before rounding; rounding by 5e-8 degree cannot flip the
    # winding of a ring larger than a few centimetres.
    p = orient(poly, sign=1.0)
    return [_positions(p.exterior.coords, precision)] + [
        _positions(r.coords, precision) for r in p.interiors
    ]


def _geometry(geom: BaseGeometry, precision: int) -> dict[str, Any]:
    """The GeoJSON geometry object of a non-empty shapely geometry."""
    if isinstance(geom, Point):
        return {"type": "Point", "coordinates": _position(geom.x, geom.y, precision)}
    if isinstance(geom, LineString):
        # A LinearRing is a closed LineString to GeoJSON, which has no ring type.
        return {"type": "LineString", "coordinates": _positions(geom.coords, precision)}
    if isinstance(geom, Polygon):
        return {"type": "Polygon", "coordinates": _polygon_rings(geom, precision)}
    if isinstance(geom, MultiPoint):
        return {
            "type": "MultiPoint",
            "coordinates": [_position(p.x, p.y, precision) for p in geom.geoms if not p.is_empty],
        }
    if isinstance(geom, MultiLineString):
        return {
            "type": "MultiLineString",
            "coordinates": [_positions(g.coords, precision) for g in geom.geoms if not g.is_empty],
        }
    if isinstance(geom, MultiPolygon):
        return {
            "type": "MultiPolygon",
            "coordinates": [_polygon_rings(g, precision) for g in geom.geoms if not g.is_empty],
        }
    if isinstance(geom, GeometryCollection):
        return {
            "type": "GeometryCollection",
            "geometries": [_geometry(g, precision) for g in geom.geoms if not g.is_empty],
        }
    raise TypeError(f"cannot write a {type(geom).__name__} as GeoJSON")


def _check_precision(precision: int) -> int:
    if isinstance(precision, bool) or not isinstance(precision, int) or not 0 <= precision <= MAX_PRECISION:
        raise ValueError(f"precision must be an integer from 0 to {MAX_PRECISION}, not {precision!r}")
    return precision


def _json_value(value: Any, where: str) -> Any:
    """A property value as plain JSON data: numpy to Python, non-finite floats to None."""
    if value is None or isinstance(value, bool):
        return value
    if isinstance(value, str):
        return str(value)  # numpy.str_ too
    if isinstance(value, np.generic):
        # numpy scalars (float64, int32, bool_, str_...) to their Python twins.
        return _json_value(value.item(), where)
    if isinstance(value, int):
        return int(value)  # an IntEnum, say, as its number
    if isinstance(value, float):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, np.ndarray):
        return _json_value(value.tolist(), where)
    if isinstance(value, Mapping):
        return _json_properties(value, where)
    if isinstance(value, (list, tuple)):
        return [_json_value(v, where) for v in value]
    if isinstance(value, (_dt.datetime, _dt.date, _dt.time)):
        return value.isoformat()
    raise TypeError(f"property {where!r}: a {type(value).__name__} cannot be written as JSON")


def _json_properties(properties: Mapping[str, Any], where: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in properties.items():
        if not isinstance(key, str):
            raise TypeError(f"property names must be strings, not {key!r}")
        name = f"{where}.{key}" if where else key
        out[key] = _json_value(value, name)
    return out


def feature(
    geometry: BaseGeometry, properties: Mapping[str, Any], *, precision: int = MAX_PRECISION
) -> dict[str, Any]:
    """A GeoJSON Feature of one geometry.

    Parameters
    ----------
    geometry
        A non-empty shapely geometry in WGS 84 longitude/latitude degrees.
        Z values are dropped; polygons are oriented by the right-hand rule
        (exterior rings counter-clockwise, holes clockwise).
    properties
        Property values, kept in insertion order. numpy scalars and arrays
        become Python numbers and lists, NaN and infinities ``None`` (JSON
        ``null``), dates ISO 8601 text. Rounding is the caller's choice.
    precision
        Decimals coordinates are rounded to, 0 to 7.

    Returns
    -------
    dict
        ``{"type": "Feature", "geometry": {...}, "properties": {...}}``.

    Raises
    ------
    ValueError
        The geometry is empty, or has a non-finite coordinate or one outside
        longitude [-180, 180] / latitude [-90, 90] degrees.
    TypeError
        A geometry or property value of a type JSON cannot hold.
    """
    precision = _check_precision(precision)
    if geometry.is_empty:
        raise ValueError("an empty geometry has no GeoJSON feature")
    return {
        "type": "Feature",
        "geometry": _geometry(geometry, precision),
        "properties": _json_properties(properties),
    }


def feature_collection(
    features: Sequence[tuple[BaseGeometry, Mapping[str, Any]]], *, precision: int = MAX_PRECISION
) -> dict[str, Any]:
    """A GeoJSON FeatureCollection of ``(geometry, properties)`` pairs.

    Features keep their order; pairs with an empty geometry are dropped
    (an empty route part, a missed area that turned out nil). See
    :func:`feature` for the geometry and property rules.

    Parameters
    ----------
    features
        ``(geometry, properties)`` pairs, geometries in WGS 84
        longitude/latitude degrees.
    precision
        Decimals coordinates are rounded to, 0 to 7 (7 is about 1 cm).

    Returns
    -------
    dict
        ``{"type": "FeatureCollection", "features": [...]}``, without a
        ``crs`` member.
    """
    precision = _check_precision(precision)
    return {
        "type": "FeatureCollection",
        "features": [feature(g, p, precision=precision) for g, p in features if not g.is_empty],
    }


def _number(value: Any) -> str:
    """A coordinate as fixed-point text: at most 7 decimals, no exponent, no -0.0."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"a coordinate must be a number, not {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"coordinate {v} is not finite")
    text = f"{v:.{MAX_PRECISION}f}".rstrip("0")
    if text.endswith("."):
        text += "0"
    return "0.0" if text == "-0.0" else text


def _coordinates_text(coords: Any) -> str:
    if isinstance(coords, (list, tuple)):
        return "[" + ",".join(_coordinates_text(c) for c in coords) + "]"
    return _number(coords)


def _compact(value: Any) -> str:
    return json.dumps(value, separators=(",", ":"), ensure_ascii=False, allow_nan=False)


def _geometry_text(geometry: Mapping[str, Any] | None) -> str:
    # Written by hand only so that coordinates get fixed-point text: the json
    # module writes floats with repr(), which turns 1e-05 degrees into
    # exponent notation and cannot be told otherwise.
    if geometry is None:
        return "null"
    members = []
    for key, value in geometry.items():
        if key == "coordinates":
            text = _coordinates_text(value)
        elif key == "geometries":
            text = "[" + ",".join(_geometry_text(g) for g in value) + "]"
        else:
            text = _compact(value)
        members.append(f"{_compact(key)}:{text}")
    return "{" + ",".join(members) + "}"


def _feature_text(feat: Mapping[str, Any]) -> str:
    members = []
    for key, value in feat.items():
        text = _geometry_text(value) if key == "geometry" else _compact(value)
        members.append(f"{_compact(key)}:{text}")
    return "{" + ",".join(members) + "}"


def dumps(collection: Mapping[str, Any]) -> str:
    """The text of a FeatureCollection: one feature per line, deterministic.

    Layout: the collection's own members (``"type"`` and any foreign members,
    in order) then ``"features":[``, one compact feature per line, and
    ``]}`` on the last line, followed by a newline. Within a line the JSON
    is compact (no spaces), non-ASCII text is written as UTF-8, coordinates
    in fixed notation with at most 7 decimals.

    Parameters
    ----------
    collection
        A FeatureCollection, as :func:`feature_collection` makes.

    Returns
    -------
    str
        The GeoJSON text, ending with a newline.

    Raises
    ------
    ValueError
        Not a FeatureCollection, or a non-finite number in it.
    """
    if collection.get("type") != "FeatureCollection":
        raise ValueError(f"not a GeoJSON FeatureCollection: type {collection.get('type')!r}")
    head = [f"{_compact(k)}:{_compact(v)}" for k, v in collection.items() if k != "features"]
    lines = [_feature_text(f) for f in collection.get("features", [])]
    body = "[\n" + ",\n".join(lines) + "\n]" if lines else "[]"
    return "{" + ",".join([*head, f'"features":{body}']) + "}\n"


def write_geojson(target: str | os.PathLike[str] | TextIO, collection: Mapping[str, Any]) -> None:
    """Write a FeatureCollection as GeoJSON text (see :func:`dumps`).

    Parameters
    ----------
    target
        A file path, written as UTF-8 with ``\\n`` line ends on every
        platform, or an open text stream, written to as it is. For
        all-or-nothing output, pass a path from
        :meth:`usvplan.io.atomic.OutputSet.stage`.
    collection
        The FeatureCollection.
    """
    text = dumps(collection)
    if isinstance(target, (str, os.PathLike)):
        with open(target, "w", encoding="utf-8", newline="\n") as f:
            f.write(text)
    else:
        target.write(text)
