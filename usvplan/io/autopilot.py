"""Autopilot missions: QGroundControl ``.plan`` JSON and ``QGC WPL 110`` ``.waypoints`` text.

Both describe the route as a MAVLink mission for an ArduPilot Rover in
boat frame: a ``MAV_CMD_DO_CHANGE_SPEED`` (178) item setting the ground
speed (param1 1, param2 the planned speed in m/s, param3 -1: throttle
unchanged), then one ``MAV_CMD_NAV_WAYPOINT`` (16) per route point in
``MAV_FRAME_GLOBAL_RELATIVE_ALT`` (3) at altitude 0, no hold time and the
autopilot's own acceptance radius. The home position is the commence
search point, else the first route point, in every part.

What the formats were written against:

* QGroundControl developer guide, "Plan File Format"
  (docs/en/qgc-dev-guide/file_formats/plan.md in mavlink/qgroundcontrol,
  also docs.qgroundcontrol.com): top-level ``fileType "Plan"``, ``version
  1``, ``groundStation``, and the *required* ``geoFence`` (``circles``,
  ``polygons``, ``version 2``) and ``rallyPoints`` (``points``, ``version
  2``) with empty lists; ``mission`` ``version 2`` with ``firmwareType``
  (``MAV_AUTOPILOT``, 3 = ArduPilot), ``vehicleType`` (``MAV_TYPE``, 11 =
  surface boat), ``cruiseSpeed``, ``hoverSpeed``, ``globalPlanAltitudeMode``,
  ``plannedHomePosition`` ``[lat, lon, AMSL alt]`` and at least one item;
  a ``SimpleItem`` has ``autoContinue``, ``command``, ``doJumpId`` (numbered
  from 1), ``frame``, ``params`` (param1-4, x = lat, y = lon, z) and, for a
  positional item, ``AMSLAltAboveTerrain``, ``Altitude`` and
  ``AltitudeMode``. QGroundControl writes an unset yaw (param4) as ``null``,
  keys in alphabetical order, non-positional items in
  ``MAV_FRAME_MISSION`` (2) without the altitude keys, and altitude mode 1
  (relative to home) for frame 3; so does this writer.
* MAVLink "File Formats" (mavlink.io/en/file_formats): the plain-text
  mission, first line ``QGC WPL 110``, then per item ``INDEX CURRENT FRAME
  COMMAND P1 P2 P3 P4 LAT LON ALT AUTOCONTINUE`` separated by tabs. Line 0
  is home (frame 0, current 1), as Mission Planner writes it; the speed item
  uses frame 3 as Mission Planner's relative-altitude missions do (ArduPilot
  ignores the frame of a DO command). Coordinates have 8 decimals (about
  1 mm).

Mission size. The autopilot keeps the mission in a fixed storage area, so a
long route is split into missions chained end to start (part k+1 begins
with the last waypoint of part k), written ``mission-1.plan``,
``mission-2.plan`` ... (one part: ``mission.plan``); sail them in order.
``ExportRoute.max_mission_items`` counts every stored item: home, the speed
item and the waypoints, so a part holds ``max_mission_items - 2`` route
points. Limits found in the sources:

* ArduPilot (libraries/AP_Mission, libraries/StorageManager): every command
  takes 15 bytes after a 4-byte header and index 0 is home, so a mission
  holds ``(area - 4) // 15`` commands. The Rover/Plane mission area of a
  16 KB-storage board (``STORAGE_NUM_AREAS`` 15, most Pixhawk-class boards)
  is 2506 + 2132 + 5204 = 9842 bytes: 655 commands, home included (the
  source comment "724 waypoints" is older than the 15-byte format); 32 KB
  boards hold about 1312; ``BRD_SD_MISSION`` (up to 64 kB on the microSD
  card) about 4368. Past the limit, uploads are refused or the last item
  is overwritten, depending on the version.
* PX4 (src/modules/navigator, dataman): ``NUM_MISSIONS_SUPPORTED`` items, 2000
  on NuttX boards with an SD card in the releases read; PX4 PR #18827 (2021)
  lowered it to 500 so that a RAM backend fits.

The default, 650 (:data:`usvplan.io.exports.DEFAULT_MAX_MISSION_ITEMS`),
fits ArduPilot Rover on a 16 KB board with a few items to spare; for PX4,
or a board with more storage, pass its own limit. Not for navigation.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from typing import Any

from usvplan.io.exports import (
    ExportRoute,
    chained_parts,
    part_file_names,
)

MAV_AUTOPILOT_ARDUPILOTMEGA = 3
MAV_TYPE_SURFACE_BOAT = 11
MAV_CMD_NAV_WAYPOINT = 16
MAV_CMD_DO_CHANGE_SPEED = 178
MAV_FRAME_GLOBAL = 0
MAV_FRAME_MISSION = 2
MAV_FRAME_GLOBAL_RELATIVE_ALT = 3

#: QGroundControl's altitude mode "relative to home", used with frame 3.
QGC_ALTITUDE_MODE_RELATIVE = 1

#: ``MAV_CMD_DO_CHANGE_SPEED`` param1: the speed is a ground speed.
SPEED_TYPE_GROUND = 1

#: Mission items of a part besides its waypoints: home and the speed item.
ITEMS_BESIDES_WAYPOINTS = 2

#: Decimals of the numbers in ``.waypoints`` files.
_WPL_DECIMALS = 8


def mission_parts(route: ExportRoute) -> list[tuple[int, int]]:
    """Index ranges ``(start, stop)`` of ``route.points`` in each chained mission.

    Each part holds at most ``route.max_mission_items - 2`` route points, so
    that with home and the speed item it stays within the limit.
    """
    return chained_parts(
        len(route.points), route.max_mission_items - ITEMS_BESIDES_WAYPOINTS, "max_mission_items"
    )


def _speed_ms(route: ExportRoute) -> float:
    """The planned speed in m/s, to the millimetre per second an autopilot can use."""
    return round(route.speed_ms, 3)


def _plan_items(route: ExportRoute, start: int, stop: int) -> list[dict[str, Any]]:
    speed = _speed_ms(route)
    items: list[dict[str, Any]] = [
        {
            "autoContinue": True,
            "command": MAV_CMD_DO_CHANGE_SPEED,
            "doJumpId": 1,
            "frame": MAV_FRAME_MISSION,
            "params": [SPEED_TYPE_GROUND, speed, -1, 0, 0, 0, 0],
            "type": "SimpleItem",
        }
    ]
    for jump_id, (lon, lat) in enumerate(route.points[start:stop], start=2):
        items.append(
            {
                "AMSLAltAboveTerrain": None,
                "Altitude": 0,
                "AltitudeMode": QGC_ALTITUDE_MODE_RELATIVE,
                "autoContinue": True,
                "command": MAV_CMD_NAV_WAYPOINT,
                "doJumpId": jump_id,
                "frame": MAV_FRAME_GLOBAL_RELATIVE_ALT,
                "params": [0, 0, 0, None, lat, lon, 0],
                "type": "SimpleItem",
            }
        )
    return items


def qgc_plan_text(route: ExportRoute, start: int = 0, stop: int | None = None) -> str:
    """One QGroundControl ``.plan`` document (JSON) for ``route.points[start:stop]``.

    Parameters
    ----------
    route
        The route; its speed (knots) becomes ``cruiseSpeed``, ``hoverSpeed``
        and the speed item, in metres per second.
    start, stop
        The points of this mission; all by default, whatever
        ``max_mission_items`` says (see :func:`qgc_plan_files`).
    """
    speed = _speed_ms(route)
    home_lon, home_lat = route.start
    plan = {
        "fileType": "Plan",
        "geoFence": {"circles": [], "polygons": [], "version": 2},
        "groundStation": "QGroundControl",
        "mission": {
            "cruiseSpeed": speed,
            "firmwareType": MAV_AUTOPILOT_ARDUPILOTMEGA,
            "globalPlanAltitudeMode": QGC_ALTITUDE_MODE_RELATIVE,
            "hoverSpeed": speed,
            "items": _plan_items(route, start, len(route.points) if stop is None else stop),
            "plannedHomePosition": [home_lat, home_lon, 0],
            "vehicleType": MAV_TYPE_SURFACE_BOAT,
            "version": 2,
        },
        "rallyPoints": {"points": [], "version": 2},
        "version": 1,
    }
    return json.dumps(plan, indent=4, sort_keys=True, allow_nan=False) + "\n"


def _wpl_number(value: float) -> str:
    return f"{round(float(value), _WPL_DECIMALS) + 0.0:.{_WPL_DECIMALS}f}"


def _wpl_line(index: int, current: int, frame: int, command: int, params: list[float]) -> str:
    """One tab-separated item line: index, current, frame, command, 7 params, autocontinue 1."""
    return "\t".join([str(index), str(current), str(frame), str(command), *map(_wpl_number, params), "1"])


def waypoints_text(route: ExportRoute, start: int = 0, stop: int | None = None) -> str:
    """One ``QGC WPL 110`` mission (Mission Planner, MAVProxy) for ``route.points[start:stop]``.

    Parameters
    ----------
    route
        The route; its speed (knots) becomes the speed item's m/s.
    start, stop
        The points of this mission; all by default, whatever
        ``max_mission_items`` says (see :func:`waypoints_files`).

    Returns
    -------
    str
        Header line, home (line 0), the speed item (line 1), then one
        waypoint a line; lines end with ``"\\n"``.
    """
    home_lon, home_lat = route.start
    lines = [
        "QGC WPL 110",
        _wpl_line(0, 1, MAV_FRAME_GLOBAL, MAV_CMD_NAV_WAYPOINT, [0, 0, 0, 0, home_lat, home_lon, 0]),
        _wpl_line(
            1, 0, MAV_FRAME_GLOBAL_RELATIVE_ALT, MAV_CMD_DO_CHANGE_SPEED,
            [SPEED_TYPE_GROUND, _speed_ms(route), -1, 0, 0, 0, 0],
        ),
    ]
    points = route.points[start : len(route.points) if stop is None else stop]
    for index, (lon, lat) in enumerate(points, start=2):
        lines.append(
            _wpl_line(index, 0, MAV_FRAME_GLOBAL_RELATIVE_ALT, MAV_CMD_NAV_WAYPOINT, [0, 0, 0, 0, lat, lon, 0])
        )
    return "\n".join(lines) + "\n"


def _split_files(route: ExportRoute, stem: str, suffix: str, text: Callable[[ExportRoute, int, int], str]) -> list[tuple[str, str]]:
    parts = mission_parts(route)
    names = part_file_names(stem, suffix, len(parts))
    return [(name, text(route, a, b)) for name, (a, b) in zip(names, parts)]


def qgc_plan_files(route: ExportRoute, stem: str = "mission") -> list[tuple[str, str]]:
    """The route as chained QGroundControl plans: ``[(file name, JSON text), ...]``.

    Parameters
    ----------
    route
        The route, split at ``route.max_mission_items`` (home and the speed
        item included).
    stem
        File name stem: ``mission.plan``, or ``mission-1.plan`` ... when split.
    """
    return _split_files(route, stem, ".plan", qgc_plan_text)


def waypoints_files(route: ExportRoute, stem: str = "mission") -> list[tuple[str, str]]:
    """The route as chained ``QGC WPL 110`` missions: ``[(file name, text), ...]``, named as :func:`qgc_plan_files`."""
    return _split_files(route, stem, ".waypoints", waypoints_text)


def mission_files(route: ExportRoute, stem: str = "mission") -> list[tuple[str, str]]:
    """Both mission formats: the ``.plan`` files, then the ``.waypoints`` files."""
    return qgc_plan_files(route, stem) + waypoints_files(route, stem)
