"""NMEA 0183 route sentences: ``$GPWPL`` waypoints and ``$GPRTE`` routes, for chartplotters and autopilots.

Sentences, talker ``GP``, each ending ``*hh`` (two upper-case hex digits,
the XOR of every character between ``$`` and ``*``) and CR LF:

* ``$GPWPL,llll.llll,a,yyyyy.yyyy,a,name`` per route point: latitude as
  degrees and minutes (2 + 2 digits), N/S; longitude (3 + 2 digits), E/W;
  minutes with 4 decimals (about 0.2 m, more than the classic 2, which
  would be about 18 m; receivers read the field as a decimal number).
* ``$GPRTE,total,number,c,route id,name,name,...``: the route in as many
  sentences as its names need (``c``: complete route), each at most 82
  characters from ``$`` to CR LF inclusive, the longest NMEA allows. The
  route id is the route name, printable ASCII without NMEA's reserved
  characters (``$ * , ! \\ ^ ~``), at most 15 characters.

Waypoint names are at most 6 characters, the width older receivers keep:
``SR0001`` ... ``SR9999`` for routes of up to 9,999 points, ``S00001`` ...
for up to 99,999 and ``000001`` ... for up to 999,999 (a route past that
is refused). The number is the point's place along the whole route, so it
does not change when a route is split (``max_route_points``) into routes
chained end to start, ``"NAME 1/3"`` ... Not for navigation.
"""

from __future__ import annotations

import re
from functools import reduce

from usvplan.errors import ParameterError
from usvplan.io.exports import ExportRoute, chained_parts, part_route_names

TALKER = "GP"

#: Longest sentence, characters from "$" to CR LF inclusive.
MAX_SENTENCE = 82

#: Longest waypoint name.
MAX_NAME = 6

#: Longest route id.
MAX_ROUTE_ID = 15

#: Decimals of the minutes of a coordinate.
MINUTE_DECIMALS = 4

# Reserved by NMEA 0183 (and CR, LF): never in a field.
_RESERVED = re.compile(r"[$*,!\\^~\r\n]")


def checksum(body: str) -> str:
    """The ``hh`` of a sentence: XOR of the characters of ``body`` (what lies between ``$`` and ``*``)."""
    return f"{reduce(lambda acc, c: acc ^ ord(c), body, 0):02X}"


def sentence(body: str) -> str:
    """``$body*hh`` and CR LF."""
    return f"${body}*{checksum(body)}\r\n"


def waypoint_names(n: int) -> list[str]:
    """Names of at most 6 characters for the points of an ``n``-point route.

    Raises
    ------
    ParameterError
        ``n`` over 999,999: six characters cannot number them.
    """
    if n <= 9_999:
        return [f"SR{j:04d}" for j in range(1, n + 1)]
    if n <= 99_999:
        return [f"S{j:05d}" for j in range(1, n + 1)]
    if n <= 999_999:
        return [f"{j:06d}" for j in range(1, n + 1)]
    raise ParameterError("points", f"hold {n:,} route points; NMEA waypoint names of 6 characters number at most 999,999")


def _angle(value: float, degree_digits: int, positive: str, negative: str) -> tuple[str, str]:
    """``dddmm.mmmm`` and the hemisphere letter of a signed angle in degrees."""
    scale = 10**MINUTE_DECIMALS
    units = round(abs(value) * 60 * scale)  # of 1/scale minute, so rounding carries into the degrees
    degrees, minutes = divmod(units, 60 * scale)
    whole, fraction = divmod(minutes, scale)
    text = f"{degrees:0{degree_digits}d}{whole:02d}.{fraction:0{MINUTE_DECIMALS}d}"
    return text, (negative if value < 0 and units > 0 else positive)


def wpl_sentence(lon: float, lat: float, name: str) -> str:
    """One ``$GPWPL`` sentence; ``lon``, ``lat`` in WGS 84 degrees, ``name`` at most 6 characters."""
    lat_text, ns = _angle(lat, 2, "N", "S")
    lon_text, ew = _angle(lon, 3, "E", "W")
    return sentence(f"{TALKER}WPL,{lat_text},{ns},{lon_text},{ew},{name}")


def route_id(name: str) -> str:
    """A route name as an NMEA field: reserved characters dropped, at most 15 characters, never empty."""
    cleaned = " ".join(_RESERVED.sub(" ", name).split())[:MAX_ROUTE_ID].strip()
    return cleaned or "ROUTE"


def rte_sentences(names: list[str], rid: str) -> list[str]:
    """The ``$GPRTE`` sentences of one route, each at most 82 characters with CR LF.

    Parameters
    ----------
    names
        Waypoint names in route order, each at most 6 characters.
    rid
        Route id, an NMEA field (see :func:`route_id`).
    """
    total_digits = 1
    while True:
        # "$" + "GPRTE," + total + "," + number + ",c," + id + "," ... + "*hh\r\n"
        overhead = 1 + 6 + total_digits + 1 + total_digits + 3 + len(rid) + 5
        groups: list[list[str]] = [[]]
        used = overhead
        for name in names:
            cost = len(name) + 1  # the comma before it
            if groups[-1] and used + cost > MAX_SENTENCE:
                groups.append([])
                used = overhead
            groups[-1].append(name)
            used += cost
        if len(str(len(groups))) <= total_digits:
            break
        total_digits = len(str(len(groups)))
    total = len(groups)
    return [
        sentence(f"{TALKER}RTE,{total},{k},c,{rid},{','.join(group)}")
        for k, group in enumerate(groups, start=1)
    ]


def nmea_sentences(route: ExportRoute, max_route_points: int | None = None) -> list[str]:
    """The route as NMEA 0183 sentences: every ``$GPWPL``, then the ``$GPRTE`` of each route.

    Parameters
    ----------
    route
        The route; its name becomes the route id.
    max_route_points
        Most points a route, 2 or more; a longer route becomes several
        routes chained end to start. ``None``: one route.

    Returns
    -------
    list of str
        Sentences, each ending CR LF.

    Raises
    ------
    ParameterError
        More than 999,999 points, or ``max_route_points`` under 2.
    """
    n = len(route.points)
    names = waypoint_names(n)
    parts = chained_parts(n, n if max_route_points is None else max_route_points, "max_route_points")
    out = [wpl_sentence(lon, lat, name) for (lon, lat), name in zip(route.points, names)]
    for (a, b), part_name in zip(parts, part_route_names(route.name, len(parts), MAX_ROUTE_ID)):
        out.extend(rte_sentences(names[a:b], route_id(part_name)))
    return out


def nmea_text(route: ExportRoute, max_route_points: int | None = None) -> str:
    """:func:`nmea_sentences` joined: one sentence a line, CR LF line ends."""
    return "".join(nmea_sentences(route, max_route_points))
