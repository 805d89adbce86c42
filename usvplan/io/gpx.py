"""GPX 1.1 output of plans for chartplotters (OpenCPN, Garmin and others).

A plan is written as one GPX document: waypoints (commence search point,
end, marks), the planned route as one or more ``<rte>``, and the simulated
track as one ``<trk>``. Coordinates arrive in WGS 84 longitude/latitude
degrees; the caller reprojects them.

Choices made for chartplotters:

* Many plotters hold at most a few hundred points per route (Garmin 250, the
  default ``max_route_points``), so a longer route is split into numbered
  routes chained end to start: part k+1 begins with the last point of part
  k, and the parts can be sailed one after another.
* Route names are at most 15 printable ASCII characters ("USV SRCH 1/3"),
  route point names are their 1-based number along the whole route, zero
  padded ("001"), so the point shared by two parts has the same name in
  both.
* Every waypoint, route, route point and the track carry an
  ``<opencpn:guid>``: ``uuid5`` of a namespace derived from ``guid_seed``
  and the element's role and index (``"rte/2"``, ``"rtept/2/17"``), so the
  same inputs give byte-identical files and OpenCPN recognises a file it
  has already imported. Use a seed naming the plan: two different plans
  with one seed share GUIDs.
* Routes carry ``<opencpn:planned_speed>`` in knots with 2 decimals, as
  OpenCPN writes it.
* Times are written only when a start ``time`` is given: the metadata time
  and one time per track point, from the cumulative geodesic (WGS 84
  ellipsoid) distance at the planned speed, in whole seconds UTC. Without
  it the document holds no time at all and is reproducible byte for byte.

Element order follows the GPX 1.1 XSD; coordinates have at most 7 decimals
(about 1 cm). Not for navigation.
"""

from __future__ import annotations

import datetime as _dt
import math
import os
import re
import unicodedata
import uuid
import xml.etree.ElementTree as ET
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TextIO

import numpy as np
from pyproj import Geod

from usvplan.errors import ParameterError
from usvplan.units import knots_to_m_s

GPX_NS = "http://www.topografix.com/GPX/1/1"
OPENCPN_NS = "http://www.opencpn.org"
XSI_NS = "http://www.w3.org/2001/XMLSchema-instance"
GPX_SCHEMA_LOCATION = f"{GPX_NS} {GPX_NS}/gpx.xsd"

#: Longest route name, in characters: what Garmin plotters show in full.
MAX_ROUTE_NAME = 15


#: Root of every GUID usvplan writes; ``guid_seed`` makes a namespace below it.
_GUID_ROOT = uuid.uuid5(uuid.NAMESPACE_URL, "usvplan:gpx")

_GEOD = Geod(ellps="WGS84")

# Names are written with their prefixes spelt out and the namespaces declared
# as plain attributes of <gpx>: ElementTree's own namespace handling needs
# its module-wide prefix table (shared with every other user in the process)
# and refuses unprefixed attributes (lat, lon) beside a default namespace.
_ROOT_ATTRIBUTES = {
    "xmlns": GPX_NS,
    "xmlns:opencpn": OPENCPN_NS,
    "xmlns:xsi": XSI_NS,
    "version": "1.1",
}

# Characters XML 1.0 cannot hold at all, even escaped.
XML_ILLEGAL = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\ud800-\udfff\ufffe\uffff]")


@dataclass(frozen=True)
class GpxWaypoint:
    """A named mark: the commence search point, the end, a datum.

    Attributes
    ----------
    name
        Shown by the plotter beside the mark.
    lon, lat
        WGS 84 longitude and latitude, degrees.
    sym
        Symbol name (``"Flag, Green"`` for Garmin, ``"circle"`` for OpenCPN).
    desc
        Longer description.
    """

    name: str
    lon: float
    lat: float
    sym: str | None = None
    desc: str | None = None


def _g(tag: str) -> str:
    """A GPX element name (the default namespace)."""
    return tag


def _o(tag: str) -> str:
    """An OpenCPN extension element name."""
    return f"opencpn:{tag}"


def _text(parent: ET.Element, tag: str, text: str) -> ET.Element:
    el = ET.SubElement(parent, tag)
    el.text = XML_ILLEGAL.sub("", text)
    return el


def _coordinate(value: float) -> str:
    """Fixed-point text, at most 7 decimals, trailing zeros stripped, no -0."""
    text = f"{round(value, 7) + 0.0:.7f}".rstrip("0")
    return text + "0" if text.endswith(".") else text


def _lon_lat(lon: float, lat: float, what: str) -> tuple[str, str]:
    """The ``lon`` and ``lat`` attribute texts of a point, checked for range."""
    lon, lat = float(lon), float(lat)
    if not (math.isfinite(lon) and math.isfinite(lat)):
        raise ParameterError(what, f"has the coordinate ({lon}, {lat}), which is not finite")
    lon_r, lat_r = round(lon, 7), round(lat, 7)
    if not (-180.0 <= lon_r <= 180.0 and -90.0 <= lat_r <= 90.0):
        raise ParameterError(
            what,
            f"has the coordinate ({lon}, {lat}), outside longitude [-180, 180] / "
            "latitude [-90, 90] degrees; GPX points must be WGS 84 longitude/latitude",
        )
    if lon_r == 180.0:
        # The XSD excludes +180; -180 is the same meridian.
        lon_r = -180.0
    return _coordinate(lon_r), _coordinate(lat_r)


def _point(parent: ET.Element, tag: str, lon: float, lat: float, what: str) -> ET.Element:
    lon_t, lat_t = _lon_lat(lon, lat, what)
    # lat before lon, as the XSD lists them and as most writers do.
    return ET.SubElement(parent, tag, {"lat": lat_t, "lon": lon_t})


def ascii_name(text: str, limit: int = MAX_ROUTE_NAME, default: str = "ROUTE") -> str:
    """A short printable-ASCII name: accents stripped, other characters dropped.

    Parameters
    ----------
    text
        Any name.
    limit
        Most characters kept.
    default
        The name when nothing printable is left.
    """
    decomposed = unicodedata.normalize("NFKD", text)
    kept = "".join(c if " " <= c <= "~" else " " for c in decomposed if not unicodedata.combining(c))
    name = " ".join(kept.split())[:limit].rstrip()
    return name or default[:limit]


def route_parts(n: int, max_points: int, param: str = "max_route_points") -> list[tuple[int, int]]:
    """Index ranges ``(start, stop)`` of the chained parts of an ``n``-point route.

    Every part has at most ``max_points`` points and begins with the last
    point of the part before it: 600 points at most 250 per part are
    ``[(0, 250), (249, 499), (498, 600)]``. ``param`` names the parameter
    ``max_points`` comes from in the error when it is under 2.
    """
    if max_points < 2:
        raise ParameterError(param, f"must leave room for 2 or more points a part to chain them, not {max_points}")
    parts: list[tuple[int, int]] = []
    start = 0
    while n > 0:
        stop = min(start + max_points, n)
        parts.append((start, stop))
        if stop == n:
            break
        start = stop - 1
    return parts


def part_names(route_name: str, count: int, limit: int = MAX_ROUTE_NAME) -> list[str]:
    """Printable-ASCII route names of at most ``limit`` characters, ``"NAME k/n"`` when split."""
    if count == 1:
        return [ascii_name(route_name, limit)]
    names = []
    for k in range(1, count + 1):
        suffix = f"{k}/{count}"
        base = ascii_name(route_name, max(0, limit - len(suffix) - 1))
        names.append(f"{base} {suffix}"[-limit:].strip())
    return names


def _utc_text(t: _dt.datetime) -> str:
    return t.astimezone(_dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ")


def _track_times(
    track: Sequence[tuple[float, float]], start: _dt.datetime, speed_kn: float
) -> list[_dt.datetime]:
    """Time at each track point at the planned speed, in whole seconds from ``start``."""
    lon = np.array([p[0] for p in track], dtype=float)
    lat = np.array([p[1] for p in track], dtype=float)
    if len(track) > 1:
        _, _, legs_m = _GEOD.inv(lon[:-1], lat[:-1], lon[1:], lat[1:])
        distance_m = np.concatenate([[0.0], np.cumsum(legs_m)])
    else:
        distance_m = np.zeros(len(track))
    elapsed_s = distance_m / knots_to_m_s(speed_kn)
    return [start + _dt.timedelta(seconds=round(float(s))) for s in elapsed_s]


@dataclass(frozen=True)
class GpxPlan:
    """What a plan's GPX document holds.

    Attributes
    ----------
    waypoints
        Marks, written as ``<wpt>`` in this order.
    route
        The planned route, ``(lon, lat)`` WGS 84 degrees. Split into chained
        ``<rte>`` of at most ``max_route_points`` points; none if empty.
    route_name
        Base of the route names (made printable ASCII, at most 15
        characters with the part suffix " k/n") and the document's name.
    track
        The simulated track, ``(lon, lat)`` WGS 84 degrees; one ``<trk>`` of
        one segment, none if empty.
    track_name
        Name of the track.
    planned_speed_kn
        Planned speed, knots: OpenCPN's route planned speed, and the speed
        the track times assume.
    guid_seed
        Seed of the deterministic GUIDs; name the plan with it.
    max_route_points
        Most points per ``<rte>``, 2 or more (Garmin plotters hold 250).
    time
        Timezone-aware start time. With it the metadata has this time and
        every track point the time it is reached at the planned speed
        (whole seconds, UTC); without it no time is written anywhere.
    creator
        The ``creator`` attribute.

    Raises
    ------
    ParameterError
        ``max_route_points`` under 2, a speed that is not above 0, or a naive
        ``time`` (coordinates that are not finite or outside longitude
        [-180, 180] / latitude [-90, 90] degrees are refused when written).
    """

    waypoints: Sequence[GpxWaypoint]
    route: Sequence[tuple[float, float]]
    route_name: str
    track: Sequence[tuple[float, float]]
    track_name: str
    planned_speed_kn: float
    guid_seed: str
    max_route_points: int = 250
    time: _dt.datetime | None = None
    creator: str = "usvplan"

    def __post_init__(self) -> None:
        if not (math.isfinite(self.planned_speed_kn) and self.planned_speed_kn > 0):
            raise ParameterError("planned_speed_kn", f"must be a finite speed above 0 knots, not {self.planned_speed_kn}")
        route_parts(len(self.route), self.max_route_points)
        if self.time is not None and (self.time.tzinfo is None or self.time.utcoffset() is None):
            raise ParameterError("time", "must be timezone-aware (a naive time is ambiguous); e.g. tzinfo=datetime.UTC")

    @property
    def start(self) -> _dt.datetime | None:
        """The start time in whole seconds UTC: plotters read them, and sub-second times add nothing at sea."""
        return None if self.time is None else self.time.astimezone(_dt.UTC).replace(microsecond=0)


def _build(plan: GpxPlan) -> tuple[str, list[str]]:
    parts = route_parts(len(plan.route), plan.max_route_points)
    namespace = uuid.uuid5(_GUID_ROOT, plan.guid_seed)

    def guid(role: str, *index: int) -> str:
        return str(uuid.uuid5(namespace, "/".join([role, *map(str, index)])))

    root = ET.Element(
        _g("gpx"), {**_ROOT_ATTRIBUTES, "creator": plan.creator, "xsi:schemaLocation": GPX_SCHEMA_LOCATION}
    )
    metadata = ET.SubElement(root, _g("metadata"))
    _text(metadata, _g("name"), plan.route_name)
    _text(
        metadata,
        _g("desc"),
        f"{plan.creator} search plan: route of {len(plan.route)} points in {len(parts)} part(s), "
        f"track of {len(plan.track)} points, planned speed {plan.planned_speed_kn:.2f} kn. Not for navigation.",
    )
    if plan.start is not None:
        _text(metadata, _g("time"), _utc_text(plan.start))
    _waypoints(root, plan.waypoints, guid)
    names = part_names(plan.route_name, len(parts))
    _routes(root, plan, parts, names, guid)
    if plan.track:
        _track(root, plan, guid)
    ET.indent(root, space="  ")
    body = ET.tostring(root, encoding="unicode")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + body + "\n", names


def _waypoints(root: ET.Element, waypoints: Sequence[GpxWaypoint], guid: Callable[..., str]) -> None:
    for i, w in enumerate(waypoints):
        wpt = _point(root, _g("wpt"), w.lon, w.lat, f"waypoint {w.name!r}")
        # wptType order: name, cmt, desc, src, link, sym, type, ..., extensions.
        _text(wpt, _g("name"), w.name)
        if w.desc is not None:
            _text(wpt, _g("desc"), w.desc)
        if w.sym is not None:
            _text(wpt, _g("sym"), w.sym)
        ext = ET.SubElement(wpt, _g("extensions"))
        _text(ext, _o("guid"), guid("wpt", i))


def _routes(root: ET.Element, plan: GpxPlan, parts: list[tuple[int, int]], names: list[str], guid: Callable[..., str]) -> None:
    route = plan.route
    width = max(3, len(str(len(route))))
    for k, ((begin, stop), name) in enumerate(zip(parts, names), start=1):
        rte = ET.SubElement(root, _g("rte"))
        # rteType order: name, cmt, desc, src, link, number, type, extensions, rtept.
        _text(rte, _g("name"), name)
        _text(rte, _g("number"), str(k))
        ext = ET.SubElement(rte, _g("extensions"))
        _text(ext, _o("guid"), guid("rte", k))
        _text(ext, _o("planned_speed"), f"{plan.planned_speed_kn:.2f}")
        for j in range(begin, stop):
            lon, lat = route[j]
            rtept = _point(rte, _g("rtept"), lon, lat, f"route point {j + 1}")
            _text(rtept, _g("name"), f"{j + 1:0{width}d}")
            pext = ET.SubElement(rtept, _g("extensions"))
            _text(pext, _o("guid"), guid("rtept", k, j - begin))


def _track(root: ET.Element, plan: GpxPlan, guid: Callable[..., str]) -> None:
    trk = ET.SubElement(root, _g("trk"))
    _text(trk, _g("name"), plan.track_name)
    ext = ET.SubElement(trk, _g("extensions"))
    _text(ext, _o("guid"), guid("trk", 0))
    seg = ET.SubElement(trk, _g("trkseg"))
    # Checked before the distances, so a bad point is named, not a pyproj error.
    points = [_lon_lat(lon, lat, f"track point {j + 1}") for j, (lon, lat) in enumerate(plan.track)]
    start = plan.start
    times = _track_times(plan.track, start, plan.planned_speed_kn) if start is not None else None
    for j, (lon_t, lat_t) in enumerate(points):
        trkpt = ET.SubElement(seg, _g("trkpt"), {"lat": lat_t, "lon": lon_t})
        if times is not None:
            _text(trkpt, _g("time"), _utc_text(times[j]))


def gpx_text(plan: GpxPlan) -> str:
    """The GPX 1.1 document of a plan, as text; see :func:`write_gpx`."""
    return _build(plan)[0]


def write_gpx(path_or_stream: str | os.PathLike[str] | TextIO, plan: GpxPlan) -> list[str]:
    """Write a plan as a GPX 1.1 document.

    Parameters
    ----------
    path_or_stream
        A file path, written as UTF-8, or an open text stream.
    plan
        What to write.

    Returns
    -------
    list of str
        Names of the routes written, in order.

    Raises
    ------
    ParameterError
        A coordinate that is not finite or outside longitude [-180, 180] /
        latitude [-90, 90] degrees.
    """
    text, names = _build(plan)
    if isinstance(path_or_stream, (str, os.PathLike)):
        # Bytes, so line ends are "\n" on every platform: same input, same file.
        with open(path_or_stream, "wb") as f:
            f.write(text.encode("utf-8"))
    else:
        path_or_stream.write(text)
    return names
