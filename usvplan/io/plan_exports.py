"""Which files ``--out DIR`` writes (``--formats``), and a plan's exports for autopilots, ECDIS and other tools.

Formats and their files:

========== ======================================= =====================================
format     files                                   for
========== ======================================= =====================================
geojson    ``route.geojson``                       GIS, jq, web maps (RFC 7946)
gpx        ``route.gpx``                           chartplotters, OpenCPN (GPX 1.1)
report     ``report.json``, ``report.md``          the coordinator, scripts
map        ``map.png``                             a look at the plan
plan       ``mission.plan`` (or ``mission-K.plan``) QGroundControl, ArduPilot/PX4 boats
waypoints  ``mission.waypoints`` (or ``-K``)       Mission Planner, MAVProxy (QGC WPL 110)
rtz        ``route.rtz`` (or ``route-K.rtz``)      ECDIS (RTZ 1.1, IEC 61174)
kml        ``route.kml``                           Google Earth
nmea       ``route.nmea``                          older plotters (NMEA 0183 WPL/RTE)
========== ======================================= =====================================

The default is ``geojson,gpx,report,map``: what every user reads (the
route, the chartplotter file, the report and the map). The vehicle and
ECDIS files are asked for by name, since each fleet runs one autopilot and
a mission file for the wrong one is clutter that can be loaded by mistake.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from usvplan.errors import ParameterError
from usvplan.io.autopilot import qgc_plan_files, waypoints_files
from usvplan.io.exports import DEFAULT_MAX_MISSION_ITEMS, MIN_MISSION_ITEMS, ExportRoute
from usvplan.io.kml import kml_text
from usvplan.io.nmea import nmea_text
from usvplan.io.rtz import rtz_files

FORMATS = ("geojson", "gpx", "report", "map", "plan", "waypoints", "rtz", "kml", "nmea")
DEFAULT_FORMATS = ("geojson", "gpx", "report", "map")

#: Files of the formats with one file each.
SINGLE_FILES = {
    "geojson": ("route.geojson",),
    "gpx": ("route.gpx",),
    "report": ("report.json", "report.md"),
    "map": ("map.png",),
    "kml": ("route.kml",),
    "nmea": ("route.nmea",),
}

#: Formats a long route splits into numbered files: (stem, suffix).
SPLIT_FILES = {"plan": ("mission", ".plan"), "waypoints": ("mission", ".waypoints"), "rtz": ("route", ".rtz")}

#: The formats :func:`export_texts` writes (the rest are the plan's own files).
EXPORTED = ("plan", "waypoints", "rtz", "kml", "nmea")


def parse_formats(text: str | None, map_too: bool = True) -> tuple[str, ...]:
    """``--formats`` (comma-separated names) as a tuple in :data:`FORMATS` order.

    Parameters
    ----------
    text
        The option as given; ``None`` for :data:`DEFAULT_FORMATS`.
    map_too
        ``False`` with ``--no-map``: the map is dropped whatever is asked.
    """
    if text is None:
        wanted = set(DEFAULT_FORMATS)
    else:
        wanted = {t.strip().lower() for t in text.split(",") if t.strip()}
        unknown = sorted(wanted - set(FORMATS))
        if unknown or not wanted:
            raise ParameterError(
                "formats", f"{text!r}: {'unknown ' + ', '.join(unknown) if unknown else 'empty'}; choose from {','.join(FORMATS)}"
            )
    if not map_too:
        wanted.discard("map")
    return tuple(f for f in FORMATS if f in wanted)


@dataclass(frozen=True)
class ExportOptions:
    """How the autopilot missions are cut.

    Attributes
    ----------
    max_mission_items
        Most items per mission, home and the speed item included
        (:data:`~usvplan.io.exports.DEFAULT_MAX_MISSION_ITEMS`: what an
        ArduPilot Rover holds on a board with 16 KB of mission storage).
    """

    max_mission_items: int = DEFAULT_MAX_MISSION_ITEMS

    def __post_init__(self) -> None:
        if self.max_mission_items < MIN_MISSION_ITEMS:
            raise ParameterError(
                "max_mission_items", f"must be {MIN_MISSION_ITEMS} or more (home, the speed item, two waypoints), not {self.max_mission_items}"
            )


def family(folder: Path, fmt: str) -> list[Path]:
    """The files of a split format already in ``folder`` (``mission.plan``, ``mission-2.plan``...)."""
    stem, suffix = SPLIT_FILES[fmt]
    pattern = re.compile(rf"{re.escape(stem)}(-\d+)?{re.escape(suffix)}")
    if not folder.is_dir():
        return []
    return sorted(p for p in folder.iterdir() if pattern.fullmatch(p.name))


def export_texts(formats: Sequence[str], route: ExportRoute, track: Sequence[tuple[float, float]]) -> list[tuple[str, str]]:
    """The ``(file name, text)`` of every export format asked for (GeoJSON, GPX, report and map aside)."""
    out: list[tuple[str, str]] = []
    if "plan" in formats:
        out += qgc_plan_files(route)
    if "waypoints" in formats:
        out += waypoints_files(route)
    if "rtz" in formats:
        out += rtz_files(route)
    if "kml" in formats:
        out.append((SINGLE_FILES["kml"][0], kml_text(route, track)))
    if "nmea" in formats:
        out.append((SINGLE_FILES["nmea"][0], nmea_text(route)))
    return out
