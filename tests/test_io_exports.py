"""Route exports for autopilots, ECDIS and other tools: every file read back and compared with the route."""

from __future__ import annotations

import dataclasses
import json
import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from usvplan.errors import ParameterError
from usvplan.io import autopilot, kml, nmea, rtz
from usvplan.io.exports import ExportRoute, chained_parts, write_export_files
from usvplan.units import KNOT_M_S, NM_M

# The workspace's shared schemas, beside the project (skipped where absent).
RTZ_XSD = Path(__file__).resolve().parent.parent.parent / "shared/schemas/rtz-1.1.xsd"
RTZ = "{http://www.cirm.org/RTZ/1/1}"
KML = "{http://www.opengis.net/kml/2.2}"


def _points(n: int, seed: int = 1) -> list[tuple[float, float]]:
    """A boustrophedon-like route near 10.5 E 54.3 N, with full-precision decimals."""
    rng = np.random.default_rng(seed)
    lon = 10.5 + np.cumsum(rng.uniform(-1e-3, 2e-3, n))
    lat = 54.3 + np.where(np.arange(n) % 2 == 0, 0.0, 0.01) + rng.uniform(-1e-5, 1e-5, n)
    return [(float(x), float(y)) for x, y in zip(lon, lat)]


def _route(n: int = 12, **kw: object) -> ExportRoute:
    args: dict[str, object] = dict(
        points=_points(n), speed_kn=6.5, turn_radius_m=30.0, xtd_m=75.0, guid_seed="test-plan",
        csp=(10.49, 54.29), name="USV SRCH",
    )
    args.update(kw)
    return ExportRoute(**args)  # type: ignore[arg-type]


def _joined(parts: list[list[tuple[float, float]]]) -> list[tuple[float, float]]:
    """Chained parts back into one route: each part after the first must begin where the last ended."""
    out = list(parts[0])
    for part in parts[1:]:
        assert part[0] == out[-1]
        out.extend(part[1:])
    return out


# --- ExportRoute -----------------------------------------------------------------------------


def test_route_is_frozen_and_holds_tuples() -> None:
    route = _route(3)
    assert isinstance(route.points, tuple) and all(isinstance(p, tuple) for p in route.points)
    with pytest.raises(dataclasses.FrozenInstanceError):
        route.speed_kn = 3.0  # type: ignore[misc]
    assert route.start == (10.49, 54.29)
    assert _route(3, csp=None).start == route.points[0]
    assert route.speed_ms == pytest.approx(6.5 * 1852 / 3600)


@pytest.mark.parametrize(
    "change, param",
    [
        ({"points": [(10.0, 54.0)]}, "points"),
        ({"points": []}, "points"),
        ({"points": [(10.0, 54.0), (math.nan, 54.0)]}, "route point 2"),
        ({"points": [(10.0, 54.0), (200.0, 54.0)]}, "route point 2"),
        ({"points": [(10.0, 95.0), (10.0, 54.0)]}, "route point 1"),
        ({"points": [(10.0, 54.0), (10.0,)]}, "route point 2"),
        ({"points": [(10.0, 54.0), ("x", 54.0)]}, "route point 2"),
        ({"csp": (10.0, -91.0)}, "csp"),
        ({"speed_kn": 0.0}, "speed_kn"),
        ({"speed_kn": -1.0}, "speed_kn"),
        ({"speed_kn": math.inf}, "speed_kn"),
        ({"turn_radius_m": -1.0}, "turn_radius_m"),
        ({"xtd_m": math.nan}, "xtd_m"),
        ({"max_mission_items": 3}, "max_mission_items"),
        ({"max_mission_items": 100.0}, "max_mission_items"),
        ({"max_mission_items": True}, "max_mission_items"),
    ],
)
def test_bad_routes_raise_parameter_error(change: dict[str, object], param: str) -> None:
    with pytest.raises(ParameterError) as err:
        _route(3, **change)
    assert err.value.param == param


def test_chained_parts() -> None:
    assert chained_parts(600, 250, "x") == [(0, 250), (249, 499), (498, 600)]
    assert chained_parts(5, 5, "x") == [(0, 5)]
    with pytest.raises(ParameterError):
        chained_parts(5, 1, "x")


# --- QGroundControl .plan --------------------------------------------------------------------


def _plan_points(text: str) -> list[tuple[float, float]]:
    items = json.loads(text)["mission"]["items"]
    return [(it["params"][5], it["params"][4]) for it in items if it["command"] == 16]


def test_qgc_plan_holds_every_point_and_the_speed() -> None:
    route = _route(12)
    [(name, text)] = autopilot.qgc_plan_files(route)
    assert name == "mission.plan"
    plan = json.loads(text)
    assert (plan["fileType"], plan["version"], plan["groundStation"]) == ("Plan", 1, "QGroundControl")
    assert plan["geoFence"] == {"circles": [], "polygons": [], "version": 2}
    assert plan["rallyPoints"] == {"points": [], "version": 2}
    mission = plan["mission"]
    assert (mission["version"], mission["firmwareType"], mission["vehicleType"]) == (2, 3, 11)
    assert mission["globalPlanAltitudeMode"] == 1
    speed = 6.5 * KNOT_M_S
    assert mission["cruiseSpeed"] == pytest.approx(speed, abs=1e-3)
    assert mission["plannedHomePosition"] == [54.29, 10.49, 0]
    items = mission["items"]
    assert [it["doJumpId"] for it in items] == list(range(1, len(items) + 1))
    first = items[0]
    assert first["command"] == 178 and first["type"] == "SimpleItem" and first["autoContinue"] is True
    assert first["params"][0] == 1 and first["params"][1] == pytest.approx(speed, abs=1e-3) and first["params"][2] == -1
    waypoints = items[1:]
    assert len(waypoints) == 12
    for it, (lon, lat) in zip(waypoints, route.points):
        assert (it["command"], it["frame"], it["type"]) == (16, 3, "SimpleItem")
        assert it["params"][:4] == [0, 0, 0, None] and it["params"][6] == 0
        assert it["params"][4] == pytest.approx(lat, abs=1e-9) and it["params"][5] == pytest.approx(lon, abs=1e-9)
        assert (it["AMSLAltAboveTerrain"], it["Altitude"], it["AltitudeMode"], it["autoContinue"]) == (None, 0, 1, True)


def test_home_is_the_first_point_without_a_csp() -> None:
    route = _route(4, csp=None)
    plan = json.loads(autopilot.qgc_plan_text(route))
    lon, lat = route.points[0]
    assert plan["mission"]["plannedHomePosition"] == [lat, lon, 0]


# --- QGC WPL 110 .waypoints ------------------------------------------------------------------


def _load_waypoints(path: Path) -> list[object]:
    mavwp = pytest.importorskip("pymavlink.mavwp")
    loader = mavwp.MAVWPLoader()
    loader.load(str(path))
    return [loader.wp(i) for i in range(loader.count())]


def test_waypoints_file_loads_in_pymavlink(tmp_path: Path) -> None:
    route = _route(15)
    [path] = write_export_files(tmp_path, autopilot.waypoints_files(route))
    text = Path(path).read_text()
    assert text.splitlines()[0] == "QGC WPL 110"
    assert all(len(line.split("\t")) == 12 for line in text.splitlines()[1:])
    items = _load_waypoints(Path(path))
    assert len(items) == 15 + 2
    home, speed, *waypoints = items
    assert (home.seq, home.current, home.frame, home.command) == (0, 1, 0, 16)  # type: ignore[attr-defined]
    assert home.x == pytest.approx(54.29, abs=1e-7) and home.y == pytest.approx(10.49, abs=1e-7)  # type: ignore[attr-defined]
    assert (speed.command, speed.param1, speed.param3) == (178, 1, -1)  # type: ignore[attr-defined]
    assert speed.param2 == pytest.approx(6.5 * 1852 / 3600, abs=1e-3)  # type: ignore[attr-defined]
    for k, (wp, (lon, lat)) in enumerate(zip(waypoints, route.points), start=2):
        assert (wp.seq, wp.current, wp.frame, wp.command, wp.autocontinue) == (k, 0, 3, 16, 1)  # type: ignore[attr-defined]
        assert abs(wp.x - lat) <= 1e-7 and abs(wp.y - lon) <= 1e-7  # type: ignore[attr-defined]


# --- splitting -------------------------------------------------------------------------------


def test_long_route_splits_into_chained_missions(tmp_path: Path) -> None:
    route = _route(2500, max_mission_items=700)
    written = write_export_files(tmp_path, autopilot.mission_files(route))
    names = [Path(p).name for p in written]
    parts = autopilot.mission_parts(route)
    count = len(parts)
    assert count == math.ceil((2500 - 1) / (698 - 1))
    assert names == [f"mission-{k}.plan" for k in range(1, count + 1)] + [
        f"mission-{k}.waypoints" for k in range(1, count + 1)
    ]
    plans = [Path(p).read_text() for p in written[:count]]
    for text in plans:
        # Home (added on upload) + the items of the file, within the limit.
        assert len(json.loads(text)["mission"]["items"]) + 1 <= 700
    assert _joined([_plan_points(t) for t in plans]) == list(route.points)
    wpl_parts = []
    for path in written[count:]:
        items = _load_waypoints(Path(path))
        assert len(items) <= 700
        assert items[1].command == 178  # type: ignore[attr-defined]
        wpl_parts.append([(wp.y, wp.x) for wp in items[2:]])  # type: ignore[attr-defined]
    joined = _joined([[(round(lon, 8), round(lat, 8)) for lon, lat in part] for part in wpl_parts])
    assert len(joined) == 2500
    for (lon, lat), (rlon, rlat) in zip(joined, route.points):
        assert abs(lon - rlon) <= 1e-7 and abs(lat - rlat) <= 1e-7


def test_route_exactly_at_the_limit_is_one_mission() -> None:
    route = _route(698, max_mission_items=700)
    assert [name for name, _ in autopilot.mission_files(route)] == ["mission.plan", "mission.waypoints"]
    assert [n for n, _ in autopilot.qgc_plan_files(_route(699, max_mission_items=700))] == [
        "mission-1.plan", "mission-2.plan"
    ]


# --- RTZ -------------------------------------------------------------------------------------


def _schema() -> object:
    if not RTZ_XSD.exists():
        pytest.skip(f"{RTZ_XSD} is absent: the RTZ 1.1 schema cannot be checked")
    xmlschema = pytest.importorskip("xmlschema")
    return xmlschema.XMLSchema(str(RTZ_XSD))


def _rtz_points(text: str) -> tuple[list[int], list[tuple[float, float]], ET.Element]:
    root = ET.fromstring(text)
    wps = root.findall(f"{RTZ}waypoints/{RTZ}waypoint")
    ids = [int(w.get("id", "-1")) for w in wps]
    points = [(float(p.get("lon", "nan")), float(p.get("lat", "nan"))) for w in wps for p in [w.find(f"{RTZ}position")] if p is not None]
    return ids, points, root


def test_rtz_is_valid_and_holds_every_point() -> None:
    schema = _schema()
    route = _route(40)
    [(name, text)] = rtz.rtz_files(route)
    assert name == "route.rtz"
    schema.validate(text)  # type: ignore[attr-defined]
    ids, points, root = _rtz_points(text)
    assert root.get("version") == "1.1"
    info = root.find(f"{RTZ}routeInfo")
    assert info is not None and info.get("routeName") == "USV SRCH" and info.get("routeAuthor") == "usvplan"
    assert ids == list(range(1, 41)) and len(set(ids)) == len(ids)
    for (lon, lat), (rlon, rlat) in zip(points, route.points, strict=True):
        assert abs(lon - rlon) <= 1e-7 and abs(lat - rlat) <= 1e-7
    wps = root.findall(f"{RTZ}waypoints/{RTZ}waypoint")
    assert wps[0].find(f"{RTZ}leg") is None  # the first waypoint has no leg before it
    for w in wps:
        assert float(w.get("radius", "nan")) == pytest.approx(30.0 / NM_M, abs=1e-4)
    for w in wps[1:]:
        leg = w.find(f"{RTZ}leg")
        assert leg is not None and leg.get("geometryType") == "Loxodrome"
        assert float(leg.get("portsideXTD", "nan")) == pytest.approx(75.0 / NM_M, abs=1e-4)
        assert float(leg.get("starboardXTD", "nan")) == pytest.approx(75.0 / NM_M, abs=1e-4)
    speeds = root.findall(f"{RTZ}schedules/{RTZ}schedule/{RTZ}manual/{RTZ}scheduleElement")
    assert [int(s.get("waypointId", "0")) for s in speeds] == ids
    assert all(float(s.get("speed", "nan")) == 6.5 for s in speeds)


def test_rtz_splits_by_size_into_valid_chained_files() -> None:
    schema = _schema()
    route = _route(2500)
    files = rtz.rtz_files(route)
    assert len(rtz.rtz_text(route).encode()) > rtz.DEFAULT_MAX_BYTES
    assert [n for n, _ in files] == [f"route-{k}.rtz" for k in range(1, len(files) + 1)]
    parts = []
    for _, text in files:
        assert len(text.encode("utf-8")) <= rtz.DEFAULT_MAX_BYTES
        schema.validate(text)  # type: ignore[attr-defined]
        ids, points, _ = _rtz_points(text)
        assert len(set(ids)) == len(ids)
        parts.append(points)
    joined = _joined(parts)
    assert len(joined) == 2500
    for (lon, lat), (rlon, rlat) in zip(joined, route.points):
        assert abs(lon - rlon) <= 1e-7 and abs(lat - rlat) <= 1e-7
    small = rtz.rtz_files(_route(200), max_bytes=20_000)
    assert len(small) > 1 and all(len(t.encode()) <= 20_000 for _, t in small)


def test_rtz_refuses_what_the_schema_cannot_hold() -> None:
    with pytest.raises(ParameterError) as err:
        rtz.rtz_files(_route(3, turn_radius_m=5.1 * NM_M))
    assert err.value.param == "turn_radius_m"
    with pytest.raises(ParameterError) as err:
        rtz.rtz_files(_route(3, xtd_m=10 * NM_M))
    assert err.value.param == "xtd_m"
    with pytest.raises(ParameterError):
        rtz.rtz_files(_route(50), max_bytes=500)


def test_rtz_writes_plus_180_as_minus_180() -> None:
    schema = _schema()
    text = rtz.rtz_text(_route(2, points=[(179.9, 0.0), (180.0, 0.1)], csp=None))
    schema.validate(text)  # type: ignore[attr-defined]
    assert _rtz_points(text)[1][1] == (-180.0, 0.1)


# --- KML -------------------------------------------------------------------------------------


def _kml_coords(el: ET.Element | None) -> list[tuple[float, float]]:
    assert el is not None and el.text is not None
    return [(float(c.split(",")[0]), float(c.split(",")[1])) for c in el.text.split()]


def test_kml_holds_the_route_the_marks_and_the_track(tmp_path: Path) -> None:
    route = _route(30)
    track = _points(50, seed=2)
    [written] = write_export_files(tmp_path, [("route.kml", kml.kml_text(route, track))])
    path = Path(written)
    root = ET.parse(path).getroot()
    marks = {p.findtext(f"{KML}name"): p for p in root.iter(f"{KML}Placemark")}
    assert set(marks) == {"Route", "Track", "CSP", "END"}
    line = _kml_coords(marks["Route"].find(f"{KML}LineString/{KML}coordinates"))
    for (lon, lat), (rlon, rlat) in zip(line, route.points, strict=True):
        assert abs(lon - rlon) <= 1e-7 and abs(lat - rlat) <= 1e-7
    assert len(_kml_coords(marks["Track"].find(f"{KML}LineString/{KML}coordinates"))) == 50
    assert _kml_coords(marks["CSP"].find(f"{KML}Point/{KML}coordinates")) == [(10.49, 54.29)]
    [end] = _kml_coords(marks["END"].find(f"{KML}Point/{KML}coordinates"))
    assert end == pytest.approx(route.points[-1], abs=1e-7)
    styles = {s.get("id"): s for s in root.iter(f"{KML}Style")}
    route_style = styles[(marks["Route"].findtext(f"{KML}styleUrl") or "#")[1:]]
    assert route_style.findtext(f"{KML}LineStyle/{KML}color") == kml.ROUTE_COLOUR
    assert route_style.findtext(f"{KML}LineStyle/{KML}width") == str(kml.ROUTE_WIDTH)
    csp_style = styles[(marks["CSP"].findtext(f"{KML}styleUrl") or "#")[1:]]
    assert csp_style.findtext(f"{KML}IconStyle/{KML}Icon/{KML}href") == kml.CSP_ICON
    ids = [el.get("id") for el in root.iter() if el.get("id") is not None]
    assert len(ids) == len(set(ids))


def test_kml_without_track_and_bad_track() -> None:
    root = ET.fromstring(kml.kml_text(_route(3)))
    assert {p.findtext(f"{KML}name") for p in root.iter(f"{KML}Placemark")} == {"Route", "CSP", "END"}
    with pytest.raises(ParameterError):
        kml.kml_text(_route(3), track=[(10.0, 54.0), (10.0, math.nan)])


# --- NMEA 0183 -------------------------------------------------------------------------------


def _xor(text: str) -> int:
    value = 0
    for ch in text:
        value ^= ord(ch)
    return value


def _check_sentences(text: str) -> list[list[str]]:
    assert text.endswith("\r\n")
    lines = text.split("\r\n")[:-1]
    fields = []
    for line in lines:
        assert len(line) + 2 <= 82 and line.startswith("$") and "\n" not in line and "\r" not in line
        body, _, hh = line[1:].rpartition("*")
        assert hh == f"{_xor(body):02X}"
        fields.append(body.split(","))
    return fields


def _angle(text: str, hemisphere: str, degree_digits: int) -> float:
    value = int(text[:degree_digits]) + float(text[degree_digits:]) / 60
    return -value if hemisphere in "SW" else value


def test_nmea_sentences_read_back() -> None:
    route = _route(120, points=[*_points(118), (-0.5, -0.25), (-179.99, 89.5)])
    sentences = _check_sentences(nmea.nmea_text(route))
    wpl = [f for f in sentences if f[0] == "GPWPL"]
    rte = [f for f in sentences if f[0] == "GPRTE"]
    assert len(wpl) == 120 and len(wpl) + len(rte) == len(sentences)
    names = []
    for f, (rlon, rlat) in zip(wpl, route.points, strict=True):
        assert len(f) == 6 and len(f[5]) <= 6
        assert abs(_angle(f[1], f[2], 2) - rlat) <= 0.5e-4 / 60 + 1e-12
        assert abs(_angle(f[3], f[4], 3) - rlon) <= 0.5e-4 / 60 + 1e-12
        names.append(f[5])
    assert names[0] == "SR0001" and len(set(names)) == 120
    assert len(rte) > 1
    assert all(f[1] == str(len(rte)) and f[2] == str(k) and f[3] == "c" and f[4] == "USV SRCH" for k, f in enumerate(rte, 1))
    assert [name for f in rte for name in f[5:]] == names


def test_nmea_split_routes_chain_and_names_scale() -> None:
    route = _route(30)
    sentences = _check_sentences(nmea.nmea_text(route, max_route_points=12))
    ids: dict[str, list[str]] = {}
    for f in sentences:
        if f[0] == "GPRTE":
            ids.setdefault(f[4], []).extend(f[5:])
    assert list(ids) == ["USV SRCH 1/3", "USV SRCH 2/3", "USV SRCH 3/3"]
    routes = list(ids.values())
    assert routes[1][0] == routes[0][-1] and routes[2][0] == routes[1][-1]
    assert [n for r in routes for n in r[1:]] == [f"SR{k:04d}" for k in range(2, 31)]
    assert nmea.waypoint_names(10_000)[-1] == "S10000"
    assert nmea.waypoint_names(100_000)[-1] == "100000"
    assert all(len(n) <= 6 for n in nmea.waypoint_names(100_000)[-3:])
    with pytest.raises(ParameterError):
        nmea.waypoint_names(1_000_000)
    assert nmea.route_id("A,B*C$D") == "A B C D"


def test_nmea_minutes_round_into_degrees() -> None:
    # 59.99999 minutes rounds to 60.0000: written as the next whole degree.
    text = nmea.wpl_sentence(-(10 + 59.99999 / 60), 54 + 59.99999 / 60, "SR0001")
    assert text.startswith("$GPWPL,5500.0000,N,01100.0000,W,SR0001*")


# --- determinism -----------------------------------------------------------------------------


def test_same_route_same_bytes(tmp_path: Path) -> None:
    def everything(route: ExportRoute) -> list[tuple[str, str]]:
        return [
            *autopilot.mission_files(route),
            *rtz.rtz_files(route, max_bytes=30_000),
            ("route.kml", kml.kml_text(route, _points(20, seed=3))),
            ("route.nmea", nmea.nmea_text(route)),
        ]

    first = everything(_route(300))
    # Other documents in between advance simplekml's process-wide id counter.
    kml.kml_text(_route(5))
    second = everything(_route(300))
    assert first == second
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    paths_a = write_export_files(tmp_path / "a", first)
    paths_b = write_export_files(tmp_path / "b", second)
    for a, b in zip(paths_a, paths_b, strict=True):
        assert Path(a).read_bytes() == Path(b).read_bytes()
    nmea_bytes = (tmp_path / "a" / "route.nmea").read_bytes()
    assert nmea_bytes.count(b"\r\n") == nmea_bytes.count(b"\n")
    other_seed = everything(_route(300, guid_seed="another plan"))
    assert other_seed != first  # the RTZ route GUID follows the seed


def test_text_fields_must_be_text() -> None:
    with pytest.raises(ParameterError) as err:
        _route(3, guid_seed=7)
    assert err.value.param == "guid_seed"
