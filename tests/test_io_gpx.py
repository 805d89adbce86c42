"""GPX output: schema validity, what gpxpy and GDAL read back, route splitting, times, determinism."""

from __future__ import annotations

import datetime as dt
import io
import re
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import gpxpy
import pyogrio
import pytest
import xmlschema
from pyproj import Geod

from usvplan.io.gpx import GpxPlan, GpxWaypoint, gpx_text, route_parts, write_gpx

DATA = Path(__file__).resolve().parent / "data"
NS = {"gpx": "http://www.topografix.com/GPX/1/1", "opencpn": "http://www.opencpn.org"}
START = dt.datetime(2024, 5, 1, 8, 0, 0, tzinfo=dt.timezone.utc)
SPEED_KN = 6.5


def lawnmower(n: int) -> list[tuple[float, float]]:
    """``n`` points of a parallel track pattern off Dalian, exactly 7 decimals or fewer."""
    pts = []
    for i in range(n):
        lane, step = divmod(i, 20)
        along = step if lane % 2 == 0 else 19 - step
        pts.append((round(121.5 + along * 0.0012345, 7), round(38.8 + lane * 0.0009, 7)))
    return pts


ROUTE = lawnmower(600)
TRACK = lawnmower(300)
WAYPOINTS = [
    GpxWaypoint("CSP", ROUTE[0][0], ROUTE[0][1], sym="Flag, Green", desc="Commence search point"),
    GpxWaypoint("END", ROUTE[-1][0], ROUTE[-1][1], sym="Flag, Red"),
    GpxWaypoint("Datum é", 121.55, 38.85),
]


def plan(**overrides: Any) -> GpxPlan:
    kwargs: dict[str, Any] = dict(
        waypoints=WAYPOINTS,
        route=ROUTE,
        route_name="USV SRCH",
        track=TRACK,
        track_name="USV simulated track",
        planned_speed_kn=SPEED_KN,
        guid_seed="dalian-bay-2024-05-01",
        max_route_points=250,
    )
    kwargs.update(overrides)
    return GpxPlan(**kwargs)


@pytest.fixture(scope="module")
def schema() -> xmlschema.XMLSchema:
    return xmlschema.XMLSchema(DATA / "gpx-1.1.xsd")


@pytest.fixture(scope="module")
def written(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[str]]:
    path = tmp_path_factory.mktemp("gpx") / "plan.gpx"
    names = write_gpx(path, plan(time=START))
    return path, names


def test_route_parts() -> None:
    assert route_parts(600, 250) == [(0, 250), (249, 499), (498, 600)]
    assert route_parts(250, 250) == [(0, 250)]
    assert route_parts(251, 250) == [(0, 250), (249, 251)]
    assert route_parts(5, 2) == [(0, 2), (1, 3), (2, 4), (3, 5)]
    assert route_parts(0, 250) == []


@pytest.mark.parametrize("with_time", [False, True])
def test_valid_against_the_gpx_11_schema(
    schema: xmlschema.XMLSchema, tmp_path: Path, with_time: bool
) -> None:
    path = tmp_path / "plan.gpx"
    write_gpx(path, plan(time=START if with_time else None))
    schema.validate(path)  # raises on any violation
    text = path.read_text(encoding="utf-8")
    assert text.startswith('<?xml version="1.0" encoding="UTF-8"?>\n<gpx ')
    assert text.endswith("</gpx>\n")
    root = ET.fromstring(text)
    assert root.get("version") == "1.1" and root.get("creator") == "usvplan"
    # XSD order at the top: metadata, wpt*, rte*, trk*.
    tags = [child.tag.split("}")[1] for child in root]
    assert tags == ["metadata"] + ["wpt"] * 3 + ["rte"] * 3 + ["trk"]
    metadata = [child.tag.split("}")[1] for child in root.find("gpx:metadata", NS)]  # type: ignore[union-attr]
    assert metadata == (["name", "desc", "time"] if with_time else ["name", "desc"])


def test_point_at_the_antimeridian_is_valid(schema: xmlschema.XMLSchema) -> None:
    text = gpx_text(plan(route=[(179.9, 0.0), (180.0, -1e-9)], track=[], waypoints=[]))
    schema.validate(text)
    assert 'lat="0.0" lon="-180.0"' in text  # +180 is outside the XSD's range; -0 is 0


def test_gpxpy_reads_it_back(written: tuple[Path, list[str]]) -> None:
    path, names = written
    gpx = gpxpy.parse(path.read_text(encoding="utf-8"))
    assert [w.name for w in gpx.waypoints] == ["CSP", "END", "Datum é"]
    assert gpx.waypoints[0].symbol == "Flag, Green"
    assert gpx.waypoints[0].description == "Commence search point"
    assert (gpx.waypoints[1].longitude, gpx.waypoints[1].latitude) == ROUTE[-1]
    assert [r.name for r in gpx.routes] == names == ["USV SRCH 1/3", "USV SRCH 2/3", "USV SRCH 3/3"]
    assert [len(r.points) for r in gpx.routes] == [250, 250, 102]
    assert [r.number for r in gpx.routes] == [1, 2, 3]
    assert len(gpx.tracks) == 1 and gpx.tracks[0].name == "USV simulated track"
    assert len(gpx.tracks[0].segments) == 1
    points = gpx.tracks[0].segments[0].points
    assert [(p.longitude, p.latitude) for p in points] == TRACK
    assert gpx.time == START


def test_gdal_reads_it_back(written: tuple[Path, list[str]]) -> None:
    path, names = written
    layers = {str(name) for name, _ in pyogrio.list_layers(path)}
    assert {"waypoints", "routes", "route_points", "tracks", "track_points"} <= layers
    wpt = pyogrio.read_dataframe(path, layer="waypoints")
    assert list(wpt["name"]) == ["CSP", "END", "Datum é"]
    assert wpt.geometry[0].x == pytest.approx(ROUTE[0][0], abs=1e-9)
    rte = pyogrio.read_dataframe(path, layer="routes")
    assert list(rte["name"]) == names
    assert [len(g.coords) for g in rte.geometry] == [250, 250, 102]
    rtept = pyogrio.read_dataframe(path, layer="route_points")
    assert len(rtept) == 602
    assert list(rtept["name"][:3]) == ["001", "002", "003"]
    trkpt = pyogrio.read_dataframe(path, layer="track_points")
    assert len(trkpt) == len(TRACK)
    assert trkpt.geometry[299].y == pytest.approx(TRACK[299][1], abs=1e-9)
    assert trkpt["time"].notna().all()


def test_long_route_is_split_into_chained_parts() -> None:
    gpx = gpxpy.parse(gpx_text(plan()))
    parts = [[(p.longitude, p.latitude) for p in r.points] for r in gpx.routes]
    assert [len(p) for p in parts] == [250, 250, 102]
    assert sum(len(p) for p in parts) == 600 + 2
    for before, after in zip(parts, parts[1:]):
        assert after[0] == before[-1]
    rejoined = parts[0] + [pt for p in parts[1:] for pt in p[1:]]
    assert rejoined == ROUTE
    # The shared point keeps its number along the whole route in both parts.
    assert gpx.routes[0].points[-1].name == gpx.routes[1].points[0].name == "250"
    assert gpx.routes[2].points[-1].name == "600"


def test_short_route_is_one_route() -> None:
    text = gpx_text(plan(route=ROUTE[:250], route_name="Grid 7"))
    gpx = gpxpy.parse(text)
    names = [r.name for r in gpx.routes]
    assert names == ["Grid 7"] and len(gpx.routes[0].points) == 250


def test_route_names_are_short_ascii() -> None:
    stream = io.StringIO()
    names = write_gpx(stream, plan(route_name="Recherche côte Nord — baie de Dalian\t2024"))
    assert len(names) == 3
    for k, name in enumerate(names, start=1):
        assert len(name) <= 15 and name.isascii() and name.isprintable(), name
        assert name.endswith(f" {k}/3")
    assert names[0] == "Recherche c 1/3"  # ô made o, the dash and tab dropped
    gpx = gpxpy.parse(stream.getvalue())
    assert [r.name for r in gpx.routes] == names
    for route in gpx.routes:
        for p in route.points:
            assert p.name is not None and p.name.isascii() and len(p.name) <= 6
    long_single = write_gpx(io.StringIO(), plan(route=ROUTE[:10], route_name="A very long route name"))
    assert long_single == ["A very long rou"]


def test_coordinates_have_at_most_seven_decimals() -> None:
    text = gpx_text(plan(route=[(121.123456789, 38.98765432101), (121.2, 38.9)], track=[]))
    values = re.findall(r'(?:lat|lon)="([^"]*)"', text)
    assert values
    for v in values:
        assert re.fullmatch(r"-?\d+\.\d{1,7}", v), v
    assert 'lat="38.9876543" lon="121.1234568"' in text


def test_identical_input_gives_identical_bytes(tmp_path: Path) -> None:
    a, b = tmp_path / "a.gpx", tmp_path / "b.gpx"
    write_gpx(a, plan())
    write_gpx(b, plan())
    assert a.read_bytes() == b.read_bytes()
    # With a time too: the output depends on the inputs only, not on the clock.
    assert gpx_text(plan(time=START)) == gpx_text(plan(time=START))
    guids = re.findall(r"<opencpn:guid>([^<]+)</opencpn:guid>", a.read_text(encoding="utf-8"))
    assert len(guids) == 3 + 3 + 602 + 1  # waypoints, routes, route points, track
    assert len(set(guids)) == len(guids)
    other = re.findall(r"<opencpn:guid>([^<]+)</opencpn:guid>", gpx_text(plan(guid_seed="another plan")))
    assert not set(other) & set(guids)


def test_no_time_anywhere_without_a_start_time() -> None:
    text = gpx_text(plan())
    assert "<time" not in text
    gpx = gpxpy.parse(text)
    assert gpx.time is None
    assert all(p.time is None for p in gpx.tracks[0].segments[0].points)


def test_track_times_follow_distance_at_planned_speed(written: tuple[Path, list[str]]) -> None:
    path, _ = written
    gpx = gpxpy.parse(path.read_text(encoding="utf-8"))
    times = [p.time for p in gpx.tracks[0].segments[0].points]
    assert times[0] == START
    assert all(t is not None for t in times)
    # Neighbouring points are about 100 m apart, 30 s at 6.5 kn: strictly increasing.
    assert all(t1 > t0 for t0, t1 in zip(times, times[1:]))  # type: ignore[operator]
    # Independently: geodesic length to point 150, at 6.5 knots.
    geod = Geod(ellps="WGS84")
    lons, lats = zip(*TRACK[:151])
    distance_m = geod.line_length(lons, lats)
    expected = START + dt.timedelta(seconds=distance_m / (SPEED_KN * 1852 / 3600))
    assert times[150] is not None
    assert abs((times[150] - expected).total_seconds()) <= 0.5
    assert (times[150] - START).total_seconds() > 3000  # not a trivially small value


def test_planned_speed_extension() -> None:
    root = ET.fromstring(gpx_text(plan()))
    speeds = [e.text for e in root.findall("gpx:rte/gpx:extensions/opencpn:planned_speed", NS)]
    assert speeds == ["6.50", "6.50", "6.50"]
    assert len(root.findall("gpx:rte/gpx:rtept/gpx:extensions/opencpn:guid", NS)) == 602


@pytest.mark.parametrize("max_points", [1, 0, -5])
def test_max_route_points_under_two_is_rejected(max_points: int) -> None:
    with pytest.raises(ValueError, match="max_route_points"):
        gpx_text(plan(max_route_points=max_points))


@pytest.mark.parametrize(
    "overrides",
    [
        {"route": [(0.0, 0.0), (181.0, 0.0)]},
        {"track": [(0.0, 91.0)]},
        {"waypoints": [GpxWaypoint("X", float("nan"), 0.0)]},
        {"planned_speed_kn": 0.0},
        {"time": dt.datetime(2024, 5, 1, 8)},  # naive
    ],
)
def test_bad_inputs_are_rejected(overrides: dict[str, Any]) -> None:
    with pytest.raises(ValueError):
        gpx_text(plan(**overrides))
