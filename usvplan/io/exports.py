"""The route value the export writers share, and what they all need.

The writers of :mod:`usvplan.io.autopilot` (QGroundControl ``.plan`` and
``QGC WPL 110`` missions), :mod:`usvplan.io.rtz` (RTZ 1.1 for ECDIS),
:mod:`usvplan.io.kml` (Google Earth) and :mod:`usvplan.io.nmea` (NMEA 0183
``WPL``/``RTE`` sentences) each take one :class:`ExportRoute`: the planned
route's turn points in WGS 84 longitude/latitude degrees and the few
numbers the formats carry (speed in knots, turn radius and cross-track
limit in metres), nothing of the planner's own types.

Writers that may split a route into several files return their files as
``[(file name, text), ...]``; :func:`write_export_files` writes such a list
into a folder, and a caller staging outputs atomically writes each text to
the temporary path it stages instead. Texts are built without the clock or
any process-wide state, so the same route gives the same bytes.
"""

from __future__ import annotations

import math
import os
import uuid
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

from usvplan.errors import ParameterError
from usvplan.io.gpx import part_names, route_parts
from usvplan.units import KNOT_M_S, NM_M

#: Default most mission items per autopilot mission, home and the speed item
#: included: ArduPilot Rover on a 16 KB-storage board holds 655 (see
#: :mod:`usvplan.io.autopilot`), and this leaves a few spare.
DEFAULT_MAX_MISSION_ITEMS = 650

#: Fewest mission items that still let missions chain: home, the speed item
#: and two waypoints.
MIN_MISSION_ITEMS = 4

#: Root of the GUIDs the export writers make; ``guid_seed`` makes a namespace below it.
_GUID_ROOT = uuid.uuid5(uuid.NAMESPACE_URL, "usvplan:exports")


def checked_point(point: Sequence[float], what: str) -> tuple[float, float]:
    """``(lon, lat)`` WGS 84 degrees as floats, refused unless finite and in range.

    Parameters
    ----------
    point
        ``(lon, lat)``, degrees.
    what
        The point as the error names it (``"route point 3"``).

    Raises
    ------
    ParameterError
        Not a pair of numbers, not finite, or outside longitude [-180, 180]
        / latitude [-90, 90] degrees.
    """
    if len(point) != 2:
        raise ParameterError(what, f"must be a (longitude, latitude) pair, not {tuple(point)!r}")
    try:
        lon, lat = float(point[0]), float(point[1])
    except (TypeError, ValueError):
        raise ParameterError(what, f"must hold numbers, not {tuple(point)!r}") from None
    if not (math.isfinite(lon) and math.isfinite(lat)):
        raise ParameterError(what, f"has the coordinate ({lon}, {lat}), which is not finite")
    if not (-180.0 <= lon <= 180.0 and -90.0 <= lat <= 90.0):
        raise ParameterError(
            what,
            f"has the coordinate ({lon}, {lat}), outside longitude [-180, 180] / latitude [-90, 90] "
            "degrees; export points must be WGS 84 longitude/latitude",
        )
    return lon + 0.0, lat + 0.0


def _finite_at_least(value: float, low: float, name: str, unit: str, strict: bool) -> float:
    """``value`` as a float, refused unless finite and above (``strict``) or at least ``low``."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ParameterError(name, f"must be a number of {unit}, not {value!r}") from None
    ok = math.isfinite(number) and (number > low if strict else number >= low)
    if not ok:
        relation = "above" if strict else "at least"
        raise ParameterError(name, f"must be a finite number of {unit} {relation} {low:g}, not {value!r}")
    return number


@dataclass(frozen=True)
class ExportRoute:
    """A planned route as the export formats carry it.

    Attributes
    ----------
    points
        The route's turn points in order, ``(lon, lat)`` WGS 84 degrees; at
        least 2. Stored as a tuple of float pairs.
    speed_kn
        Planned speed through the water, knots; above 0.
    turn_radius_m
        Turn radius at each turn point, metres; 0 or more.
    xtd_m
        Cross-track limit each side of the legs (the safety distance),
        metres; 0 or more.
    guid_seed
        Seed of the deterministic GUIDs the formats that hold one carry;
        name the plan with it (two plans with one seed share GUIDs).
    name
        Route name; each format shortens it to what it holds.
    csp
        Commence search point, ``(lon, lat)`` WGS 84 degrees, or ``None``
        (the first point stands for it).
    max_mission_items
        Most mission items per autopilot mission, home and the speed item
        included; 4 or more. A longer route is split into missions chained
        end to start (:mod:`usvplan.io.autopilot`).
    creator
        Program named as author where a format has the field.

    Raises
    ------
    ParameterError
        Fewer than 2 points, a coordinate not finite or outside longitude
        [-180, 180] / latitude [-90, 90] degrees, a speed not above 0, a
        negative or non-finite turn radius or cross-track limit, or
        ``max_mission_items`` under 4.
    """

    points: Sequence[tuple[float, float]]
    speed_kn: float
    turn_radius_m: float
    xtd_m: float
    guid_seed: str
    name: str = "USV SRCH"
    csp: tuple[float, float] | None = None
    max_mission_items: int = DEFAULT_MAX_MISSION_ITEMS
    creator: str = "usvplan"

    def __post_init__(self) -> None:
        points = tuple(checked_point(p, f"route point {j + 1}") for j, p in enumerate(self.points))
        if len(points) < 2:
            raise ParameterError("points", f"must hold at least 2 route points, not {len(points)}")
        object.__setattr__(self, "points", points)
        if self.csp is not None:
            object.__setattr__(self, "csp", checked_point(self.csp, "csp"))
        object.__setattr__(self, "speed_kn", _finite_at_least(self.speed_kn, 0.0, "speed_kn", "knots", True))
        object.__setattr__(
            self, "turn_radius_m", _finite_at_least(self.turn_radius_m, 0.0, "turn_radius_m", "metres", False)
        )
        object.__setattr__(self, "xtd_m", _finite_at_least(self.xtd_m, 0.0, "xtd_m", "metres", False))
        items = self.max_mission_items
        if isinstance(items, bool) or not isinstance(items, int) or items < MIN_MISSION_ITEMS:
            raise ParameterError(
                "max_mission_items",
                f"must be a whole number of {MIN_MISSION_ITEMS} or more (home, the speed item and two "
                f"waypoints), not {items!r}",
            )
        for field in ("name", "guid_seed", "creator"):
            if not isinstance(getattr(self, field), str):
                raise ParameterError(field, f"must be text, not {getattr(self, field)!r}")

    @property
    def start(self) -> tuple[float, float]:
        """The commence search point, else the first route point: ``(lon, lat)`` degrees."""
        return self.csp if self.csp is not None else self.points[0]

    @property
    def speed_ms(self) -> float:
        """The planned speed in metres per second."""
        return self.speed_kn * KNOT_M_S

    @property
    def turn_radius_nm(self) -> float:
        """The turn radius in nautical miles."""
        return self.turn_radius_m / NM_M

    @property
    def xtd_nm(self) -> float:
        """The cross-track limit each side in nautical miles."""
        return self.xtd_m / NM_M

    def guid(self, *role: str | int) -> str:
        """A deterministic GUID for one element: ``uuid5`` of the seed's namespace and ``role`` joined by "/"."""
        namespace = uuid.uuid5(_GUID_ROOT, self.guid_seed)
        return str(uuid.uuid5(namespace, "/".join(map(str, role))))


def chained_parts(n: int, max_points: int, param: str) -> list[tuple[int, int]]:
    """Index ranges ``(start, stop)`` of the parts of an ``n``-point route, chained end to start (as GPX routes are).

    Raises
    ------
    ParameterError
        ``max_points`` under 2, naming ``param``.
    """
    return route_parts(n, max_points, param)


def part_file_names(stem: str, suffix: str, count: int) -> list[str]:
    """``[stem + suffix]`` for one part, else ``stem-1 + suffix`` ..., numbers zero padded to one width.

    Parameters
    ----------
    stem
        File name without the suffix (``"mission"``).
    suffix
        Suffix with its dot (``".plan"``).
    count
        Number of parts.
    """
    if count == 1:
        return [f"{stem}{suffix}"]
    width = len(str(count))
    return [f"{stem}-{k:0{width}d}{suffix}" for k in range(1, count + 1)]


def part_route_names(name: str, count: int, limit: int) -> list[str]:
    """Printable-ASCII route names of at most ``limit`` characters, ``"NAME k/n"`` when split."""
    return part_names(name, count, limit)


def fixed(value: float, decimals: int) -> str:
    """Fixed-point text with at most ``decimals`` decimals, trailing zeros stripped, never ``-0``.

    No exponent is ever written, so the text is a valid ``xsd:decimal``.
    """
    text = f"{round(value, decimals) + 0.0:.{decimals}f}"
    if decimals > 0:
        text = text.rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def write_text(path_or_stream: str | os.PathLike[str] | TextIO, text: str) -> None:
    """Write ``text`` to a path as UTF-8 bytes (line ends kept as they are) or to an open text stream."""
    if isinstance(path_or_stream, (str, os.PathLike)):
        with open(path_or_stream, "wb") as f:
            f.write(text.encode("utf-8"))
    else:
        path_or_stream.write(text)


def write_export_files(folder: str | os.PathLike[str], files: Sequence[tuple[str, str]]) -> list[str]:
    """Write ``[(file name, text), ...]`` into an existing folder, as UTF-8 bytes.

    Parameters
    ----------
    folder
        The folder the files go in.
    files
        What a ``*_files`` function of the export writers returned.

    Returns
    -------
    list of str
        The paths written, in order.
    """
    written = []
    for name, text in files:
        path = Path(folder) / name
        write_text(path, text)
        written.append(str(path))
    return written
