"""RTZ 1.1 route files (IEC 61174 route plan exchange) for ECDIS.

Written against the RTZ 1.1 XML schema (namespace
``http://www.cirm.org/RTZ/1/1``, ``route version="1.1"``; the copy in
``../shared/schemas/rtz-1.1.xsd`` of the workspace) and CIRM's description of the format:
"each waypoint contains information related to the leg from the previous
waypoint", so the first waypoint of a file carries no ``<leg>``.

What a file holds:

* ``<routeInfo routeName routeAuthor>``: the route name (made printable
  ASCII, " k/n" appended when split) and the creator. Its extension
  ``<extension manufacturer name="route" guid part parts>`` carries a
  deterministic GUID (``uuid5`` of ``guid_seed``) shared by all parts.
* ``<waypoints>``: a ``<defaultWaypoint radius>`` with a default ``<leg>``,
  then ``<waypoint id name radius>`` with ``<position lat lon>`` and, from
  the second on, ``<leg portsideXTD starboardXTD geometryType="Loxodrome">``.
  Ids and names are the 1-based number of the point along the whole route,
  so the point two chained parts share has one id in both; ids are unique
  within a file. The schema's units: turn radius and cross-track distances
  in nautical miles (radius at most 5 NM, XTD under 10 NM), speeds in knots.
* ``<schedules>``: one manual schedule, "Planned speed", with a
  ``<scheduleElement waypointId speed>`` per waypoint: the RTZ place for a
  planned speed (the leg has only ``speedMin``/``speedMax``, the lowest
  cruising and highest allowed speeds, which the plan does not set). No
  times are written, so the same route gives the same bytes.

Coordinates have 7 decimals (about 1 cm), distances 4 decimals of a
nautical mile (about 0.2 m); longitude +180 is written as -180 (the schema
excludes +180). A file larger than ``max_bytes`` (400 kB by default) is
split into ``route-1.rtz``, ``route-2.rtz`` ... chained end to start: part
k+1 begins with the last point of part k. Not for navigation.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

from usvplan.errors import ParameterError
from usvplan.io.exports import (
    ExportRoute,
    chained_parts,
    fixed,
    part_file_names,
    part_route_names,
)
from usvplan.io.gpx import XML_ILLEGAL, ascii_name
from usvplan.units import NM_M

RTZ_NS = "http://www.cirm.org/RTZ/1/1"

#: Default largest file, in bytes.
DEFAULT_MAX_BYTES = 400_000

#: Longest route name written.
MAX_ROUTE_NAME = 32

#: Largest turn radius the schema allows, nautical miles.
MAX_RADIUS_NM = 5.0

#: Cross-track distances must be under this, nautical miles.
XTD_LIMIT_NM = 10.0

_COORD_DECIMALS = 7
_NM_DECIMALS = 4
_SPEED_DECIMALS = 2



def _check_limits(route: ExportRoute) -> None:
    """Refuse a turn radius or cross-track limit the RTZ schema cannot hold (after rounding)."""
    if round(route.turn_radius_nm, _NM_DECIMALS) > MAX_RADIUS_NM:
        raise ParameterError(
            "turn_radius_m",
            f"is {route.turn_radius_m:g} m, over the {MAX_RADIUS_NM:g} NM "
            f"({MAX_RADIUS_NM * NM_M:g} m) RTZ allows for a turn radius",
        )
    if round(route.xtd_nm, _NM_DECIMALS) >= XTD_LIMIT_NM:
        raise ParameterError(
            "xtd_m",
            f"is {route.xtd_m:g} m, not under the {XTD_LIMIT_NM:g} NM ({XTD_LIMIT_NM * NM_M:g} m) "
            "RTZ allows for a cross-track distance",
        )


def _lat_lon(lon: float, lat: float) -> dict[str, str]:
    lon_r = round(lon, _COORD_DECIMALS)
    if lon_r >= 180.0:
        lon_r = -180.0
    return {"lat": fixed(lat, _COORD_DECIMALS), "lon": fixed(lon_r, _COORD_DECIMALS)}


def _leg(parent: ET.Element, route: ExportRoute) -> None:
    xtd = fixed(route.xtd_nm, _NM_DECIMALS)
    ET.SubElement(parent, "leg", {"portsideXTD": xtd, "starboardXTD": xtd, "geometryType": "Loxodrome"})


def _manufacturer(route: ExportRoute) -> str:
    """The creator as the schema's non-empty string with a letter or digit."""
    name = ascii_name(route.creator, 64, "usvplan")
    return name if any(c.isalnum() for c in name) else "usvplan"


def _route_info(root: ET.Element, route: ExportRoute, name: str, part: int, parts: int) -> None:
    info = ET.SubElement(
        root, "routeInfo", {"routeName": XML_ILLEGAL.sub("", name), "routeAuthor": XML_ILLEGAL.sub("", route.creator)}
    )
    extensions = ET.SubElement(info, "extensions")
    ET.SubElement(
        extensions,
        "extension",
        {
            "manufacturer": _manufacturer(route),
            "name": "route",
            "version": "1",
            "guid": route.guid("rtz", "route"),
            "part": str(part),
            "parts": str(parts),
        },
    )


def _document(route: ExportRoute, start: int, stop: int, name: str, part: int, parts: int) -> str:
    """The RTZ text of ``route.points[start:stop]``."""
    root = ET.Element("route", {"xmlns": RTZ_NS, "version": "1.1"})
    _route_info(root, route, name, part, parts)
    waypoints = ET.SubElement(root, "waypoints")
    radius = fixed(route.turn_radius_nm, _NM_DECIMALS)
    default = ET.SubElement(waypoints, "defaultWaypoint", {"radius": radius})
    _leg(default, route)
    width = max(3, len(str(len(route.points))))
    for j in range(start, stop):
        lon, lat = route.points[j]
        waypoint = ET.SubElement(
            waypoints, "waypoint", {"id": str(j + 1), "name": f"{j + 1:0{width}d}", "radius": radius}
        )
        ET.SubElement(waypoint, "position", _lat_lon(lon, lat))
        if j > start:
            _leg(waypoint, route)
    schedules = ET.SubElement(root, "schedules")
    schedule = ET.SubElement(schedules, "schedule", {"id": "1", "name": "Planned speed"})
    manual = ET.SubElement(schedule, "manual")
    speed = fixed(route.speed_kn, _SPEED_DECIMALS)
    for j in range(start, stop):
        ET.SubElement(manual, "scheduleElement", {"waypointId": str(j + 1), "speed": speed})
    ET.indent(root, space="  ")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def rtz_text(route: ExportRoute) -> str:
    """The whole route as one RTZ 1.1 document, however large; see :func:`rtz_files`.

    Raises
    ------
    ParameterError
        A turn radius over 5 NM or a cross-track limit of 10 NM or more.
    """
    _check_limits(route)
    return _document(route, 0, len(route.points), part_route_names(route.name, 1, MAX_ROUTE_NAME)[0], 1, 1)


def _build_parts(route: ExportRoute, per_part: int, stem: str) -> list[tuple[str, str]]:
    parts = chained_parts(len(route.points), per_part, "max_bytes")
    names = part_route_names(route.name, len(parts), MAX_ROUTE_NAME)
    files = part_file_names(stem, ".rtz", len(parts))
    return [
        (file, _document(route, a, b, name, k, len(parts)))
        for k, (file, name, (a, b)) in enumerate(zip(files, names, parts), start=1)
    ]


def rtz_files(route: ExportRoute, max_bytes: int = DEFAULT_MAX_BYTES, stem: str = "route") -> list[tuple[str, str]]:
    """The route as RTZ 1.1 files of at most ``max_bytes`` each: ``[(file name, text), ...]``.

    Parameters
    ----------
    route
        The route.
    max_bytes
        Largest file, bytes of UTF-8; a route that does not fit is split
        into parts chained end to start, as evenly as the size allows.
    stem
        File name stem: ``route.rtz``, or ``route-1.rtz`` ... when split.

    Raises
    ------
    ParameterError
        A turn radius over 5 NM, a cross-track limit of 10 NM or more, or a
        ``max_bytes`` too small for two waypoints.
    """
    _check_limits(route)
    whole = _document(route, 0, len(route.points), part_route_names(route.name, 1, MAX_ROUTE_NAME)[0], 1, 1)
    size = len(whole.encode("utf-8"))
    if size <= max_bytes:
        return [(f"{stem}.rtz", whole)]
    # A first guess from the average size of a point, then smaller until every part fits.
    n = len(route.points)
    per_point = size / n
    per_part = max(2, math.floor(max_bytes / per_point) - 2)
    while True:
        files = _build_parts(route, per_part, stem)
        if all(len(text.encode("utf-8")) <= max_bytes for _, text in files):
            return files
        if per_part == 2:
            raise ParameterError("max_bytes", f"is {max_bytes}, too small for an RTZ file of two waypoints")
        per_part = max(2, math.floor(per_part * 0.95))
