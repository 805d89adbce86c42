"""KML 2.2 for Google Earth: the route as a styled line, the commence search point and the end as marks.

Built with the ``simplekml`` library. One document holds:

* the planned route, a ``<LineString>`` (tessellated, clamped to the
  ground) drawn orange, 3 pixels wide;
* "CSP", the commence search point (else the first route point), a green
  circle, and "END", the last route point, a red square (Google Earth's
  standard paddle icons);
* optionally the simulated track, a thinner cyan ``<LineString>``.

Coordinates are WGS 84 longitude, latitude degrees rounded to 7 decimals
(about 1 cm), altitude 0. simplekml numbers every object from one counter
shared by the whole process, so a second document would get other ids;
the ids of the text are therefore renumbered 1, 2, ... in the order they
appear (and the ``#id`` style references with them), and the build runs
under a lock because simplekml also keeps the document being written in
class-wide state. Same inputs, same bytes. Not for navigation.
"""

from __future__ import annotations

import re
import threading
from collections.abc import Sequence
from typing import Any

import simplekml

from usvplan.io.exports import ExportRoute, checked_point

#: Colours, KML's ``aabbggrr``.
ROUTE_COLOUR = "ff00a5ff"
TRACK_COLOUR = "ffffff00"

#: Line widths, pixels.
ROUTE_WIDTH = 3
TRACK_WIDTH = 2

CSP_ICON = "https://maps.google.com/mapfiles/kml/paddle/grn-circle.png"
END_ICON = "https://maps.google.com/mapfiles/kml/paddle/red-square.png"

_DECIMALS = 7

# simplekml keeps the document being compiled in class attributes.
_LOCK = threading.Lock()

# Ids are written as id="N" and referenced as <styleUrl>#N</styleUrl>; the
# library escapes quotes and angle brackets in text, so neither pattern can
# come from a name or a description.
_ID = re.compile(r'(?<=\sid=")(\d+)(?=")|(?<=<styleUrl>#)(\d+)(?=</styleUrl>)')


def _coords(points: Sequence[tuple[float, float]]) -> list[tuple[float, float]]:
    return [(round(lon, _DECIMALS) + 0.0, round(lat, _DECIMALS) + 0.0) for lon, lat in points]


def _line(kml: Any, name: str, points: Sequence[tuple[float, float]], colour: str, width: int) -> None:
    line = kml.newlinestring(name=name, coords=_coords(points))
    line.tessellate = 1
    line.altitudemode = simplekml.AltitudeMode.clamptoground
    line.style.linestyle.color = colour
    line.style.linestyle.width = width


def _mark(kml: Any, name: str, point: tuple[float, float], icon: str, description: str) -> None:
    mark = kml.newpoint(name=name, description=description, coords=_coords([point]))
    mark.style.iconstyle.icon.href = icon
    mark.style.iconstyle.scale = 1.1


def _renumber_ids(text: str) -> str:
    """Ids 1, 2, ... in order of first appearance, whatever simplekml's counter said."""
    mapping: dict[str, str] = {}

    def new_id(match: re.Match[str]) -> str:
        old = match.group(0)
        if old not in mapping:
            mapping[old] = str(len(mapping) + 1)
        return mapping[old]

    return _ID.sub(new_id, text)


def kml_text(route: ExportRoute, track: Sequence[tuple[float, float]] = ()) -> str:
    """The KML document of a route, as text.

    Parameters
    ----------
    route
        The route; its name names the document.
    track
        The simulated track, ``(lon, lat)`` WGS 84 degrees; drawn when it
        has 2 points or more.

    Raises
    ------
    ParameterError
        A track point not finite or outside longitude [-180, 180] / latitude
        [-90, 90] degrees.
    """
    checked_track = [checked_point(p, f"track point {j + 1}") for j, p in enumerate(track)]
    with _LOCK:
        kml = simplekml.Kml(name=route.name)
        kml.document.description = (
            f"{route.creator} search route: {len(route.points)} points, planned speed "
            f"{route.speed_kn:.2f} kn, cross-track limit {route.xtd_m:g} m each side. Not for navigation."
        )
        _line(kml, "Route", route.points, ROUTE_COLOUR, ROUTE_WIDTH)
        if len(checked_track) >= 2:
            _line(kml, "Track", checked_track, TRACK_COLOUR, TRACK_WIDTH)
        _mark(kml, "CSP", route.start, CSP_ICON, "Commence search point")
        _mark(kml, "END", route.points[-1], END_ICON, "End of the route")
        text = kml.kml(format=True)
    return _renumber_ids(str(text))
