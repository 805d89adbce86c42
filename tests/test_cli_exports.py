"""``usvplan plan --formats``: every export read back and compared with the route; pipelines (stdout, stdin, a closed pipe).

The route an autopilot or ECDIS gets is the chartplotter route of the GPX
(turn points within a quarter cell of the sailed route): every format must
carry exactly its points, in order, with the joins of split files shared.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import gpxpy
import numpy as np
import pytest
import xmlschema

from usvplan.cli import main

ROOT = Path(__file__).resolve().parent.parent
AREA = ROOT / "sample_data/dalian/dalian_bay_search.geojson"
CHART = ROOT / "sample_data/dalian/dalian_bay_gshhs_f.gpkg"
RTZ_XSD = ROOT.parent / "shared/schemas/rtz-1.1.xsd"
ALL = "geojson,gpx,report,plan,waypoints,rtz,kml,nmea"
KNOT = 1852.0 / 3600.0
BASE = [str(AREA), "--chart", str(CHART), "--spacing", "283", "--safety", "20", "--speed", "5"]


def run(*args: str | os.PathLike[str]) -> int:
    return main(["plan", *(os.fspath(a) for a in args)])


@pytest.fixture(scope="module")
def out(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("exports") / "plan"
    assert run(*BASE, "--out", folder, "--formats", ALL, "--max-mission-items", "100") == 0
    return folder


def _chain(parts: list[list[tuple[float, float]]]) -> np.ndarray:
    """Points of chained parts (each part after the first begins where the last ended), joins once."""
    pts = list(parts[0])
    for part in parts[1:]:
        assert np.allclose(part[0], pts[-1], atol=1e-9), "parts must chain end to start"
        pts += part[1:]
    return np.asarray(pts)


@pytest.fixture(scope="module")
def route(out: Path) -> np.ndarray:
    """``(lon, lat)`` of the GPX route, parts joined."""
    gpx = gpxpy.parse((out / "route.gpx").read_text())
    return _chain([[(p.longitude, p.latitude) for p in r.points] for r in gpx.routes])


def _parts(out: Path, suffix: str) -> list[Path]:
    return sorted(out.glob(f"mission-*{suffix}"), key=lambda p: int(p.stem.split("-")[1]))


def test_the_folder_holds_what_was_asked_and_the_report_lists_it(out: Path) -> None:
    names = sorted(p.name for p in out.iterdir())
    assert "map.png" not in names and {"route.rtz", "route.kml", "route.nmea", "report.md"} <= set(names)
    assert len(_parts(out, ".plan")) >= 2 and len(_parts(out, ".waypoints")) == len(_parts(out, ".plan"))
    report = json.loads((out / "report.json").read_text())
    assert report["files"] == names
    assert "`mission-1.plan`" in (out / "report.md").read_text()


def test_qgc_plans_carry_every_point_the_home_and_the_speed(out: Path, route: np.ndarray) -> None:
    csp = [f for f in json.loads((out / "route.geojson").read_text())["features"] if f["properties"]["kind"] == "csp"]
    parts = []
    for path in _parts(out, ".plan"):
        plan = json.loads(path.read_text())
        assert plan["fileType"] == "Plan" and plan["mission"]["firmwareType"] == 3 and plan["mission"]["vehicleType"] == 11
        assert plan["mission"]["cruiseSpeed"] == pytest.approx(5 * KNOT, abs=1e-3)
        home = plan["mission"]["plannedHomePosition"]
        assert home[:2] == pytest.approx(csp[0]["geometry"]["coordinates"][::-1], abs=1e-7)
        items = plan["mission"]["items"]
        assert len(items) + 1 <= 100  # home counts as item 0 on ArduPilot
        assert items[0]["command"] == 178 and items[0]["params"][1] == pytest.approx(5 * KNOT, abs=1e-3)
        parts.append([(i["params"][5], i["params"][4]) for i in items if i["command"] == 16])
    assert np.allclose(_chain(parts), route, atol=1e-7)


def test_waypoint_files_load_in_pymavlink(out: Path, route: np.ndarray) -> None:
    mavwp = pytest.importorskip("pymavlink.mavwp", reason="pymavlink is in the test extra")
    parts = []
    for path in _parts(out, ".waypoints"):
        loader = mavwp.MAVWPLoader()
        assert loader.load(str(path)) == loader.count() <= 100
        cmds = [loader.wp(i) for i in range(loader.count())]
        assert cmds[1].command == 178 and cmds[1].param2 == pytest.approx(5 * KNOT, abs=1e-3)
        parts.append([(c.y, c.x) for c in cmds if c.command == 16 and c.seq > 0])
    assert np.allclose(_chain(parts), route, atol=1e-7)


def test_rtz_is_valid_and_carries_radius_xtd_and_every_point(out: Path, route: np.ndarray) -> None:
    if not RTZ_XSD.exists():
        pytest.skip(f"{RTZ_XSD} is absent (the workspace's shared schemas)")
    xmlschema.XMLSchema(str(RTZ_XSD)).validate(str(out / "route.rtz"))
    ns = {"r": "http://www.cirm.org/RTZ/1/1"}
    root = ET.parse(out / "route.rtz").getroot()
    wps = root.findall("r:waypoints/r:waypoint", ns)
    pts = [(float(w.find("r:position", ns).get("lon")), float(w.find("r:position", ns).get("lat"))) for w in wps]  # type: ignore[union-attr]
    assert np.allclose(pts, route, atol=1e-7)
    assert len({w.get("id") for w in wps}) == len(wps)
    report = json.loads((out / "report.json").read_text())
    radius_nm = report["turning"]["turn_radius_m"] / 1852.0
    assert all(float(w.get("radius", "nan")) == pytest.approx(radius_nm, abs=1e-4) for w in wps)
    legs = root.findall("r:waypoints/r:waypoint/r:leg", ns)
    assert legs and all(float(leg.get("starboardXTD", "nan")) == pytest.approx(20 / 1852.0, abs=1e-4) for leg in legs)


def test_kml_and_nmea_carry_every_point(out: Path, route: np.ndarray) -> None:
    root = ET.parse(out / "route.kml").getroot()
    k = "{http://www.opengis.net/kml/2.2}"
    lines = {pm.findtext(f"{k}name"): pm.find(f".//{k}LineString/{k}coordinates") for pm in root.iter(f"{k}Placemark")}
    coords = [tuple(map(float, c.split(",")[:2])) for c in lines["Route"].text.split()]  # type: ignore[union-attr]
    assert np.allclose(coords, route, atol=1e-6)
    sentences = (out / "route.nmea").read_bytes().decode("ascii").split("\r\n")[:-1]
    wpl = [s for s in sentences if s.startswith("$GPWPL")]
    assert len(wpl) == len(route)
    for s in sentences:
        body, _, check = s[1:].partition("*")
        value = 0
        for ch in body:
            value ^= ord(ch)
        assert f"{value:02X}" == check and len(s) + 2 <= 82


def _nmea_lonlat(s: str) -> tuple[float, float]:
    f = s.split("*")[0].split(",")
    lat = int(f[1][:2]) + float(f[1][2:]) / 60
    lon = int(f[3][:3]) + float(f[3][3:]) / 60
    return (lon if f[4] == "E" else -lon, lat if f[2] == "N" else -lat)


def test_nmea_positions_within_a_metre(out: Path, route: np.ndarray) -> None:
    wpl = [s for s in (out / "route.nmea").read_text().splitlines() if s.startswith("$GPWPL")]
    pts = np.asarray([_nmea_lonlat(s) for s in wpl])
    assert np.abs(pts - route).max() < 1e-5  # 4 decimals of a minute: 0.2 m


def test_a_shorter_plan_removes_the_old_parts(out: Path, tmp_path: Path) -> None:
    folder = tmp_path / "p"
    assert run(*BASE, "--out", folder, "--formats", "plan,waypoints", "--max-mission-items", "100") == 0
    assert (folder / "mission-2.plan").exists()
    assert run(*BASE, "--out", folder, "--formats", "plan,waypoints", "--overwrite") == 0
    assert sorted(p.name for p in folder.iterdir()) == ["mission.plan", "mission.waypoints"]


def test_old_parts_are_not_replaced_without_overwrite(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    folder = tmp_path / "p"
    folder.mkdir()
    (folder / "mission-3.plan").write_text("{}")
    assert run(*BASE, "--out", folder, "--formats", "plan") == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "mission-3.plan" in err[0] and "--overwrite" in err[0]
    assert sorted(p.name for p in folder.iterdir()) == ["mission-3.plan"]


@pytest.mark.parametrize("formats", ["gpx,shapefile", ",", "GPX,bogus"])
def test_unknown_formats_are_refused(formats: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert run(*BASE, "--out", tmp_path / "x", "--formats", formats) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--formats" in err[0]
    assert not (tmp_path / "x").exists()


def test_too_few_mission_items_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert run(*BASE, "--out", tmp_path / "x", "--max-mission-items", "3") == 2
    assert "--max-mission-items" in capsys.readouterr().err


def _plan(*args: str, stdin: str | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "usvplan", "plan", *args], input=stdin, capture_output=True, text=True, check=False)


def test_area_from_stdin_and_geojson_to_stdout() -> None:
    proc = _plan("-", *BASE[1:], stdin=AREA.read_text())
    assert proc.returncode == 0, proc.stderr
    fc: dict[str, Any] = json.loads(proc.stdout)
    assert any(f["properties"]["kind"] == "route" for f in fc["features"])
    assert "coverage" in proc.stderr and "<stdin>" not in proc.stdout
    # The layout's second direction is laid in a forked child: nothing of it reaches stderr.
    assert "Traceback" not in proc.stderr


def test_a_closed_pipe_stops_quietly() -> None:
    proc = subprocess.Popen([sys.executable, "-m", "usvplan", "plan", *BASE], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    assert proc.stdout is not None and proc.stderr is not None
    proc.stdout.close()  # the reader goes away before anything is written
    err = proc.stderr.read().decode()
    assert proc.wait() == 141
    assert "Traceback" not in err and "Error" not in err


def test_kml_loads_in_gdal(out: Path, route: np.ndarray) -> None:
    import pyogrio
    import shapely

    layers = pyogrio.list_layers(out / "route.kml")
    meta, _, geoms, fields = pyogrio.raw.read(out / "route.kml", layer=layers[0][0])
    names = list(fields[list(meta["fields"]).index("Name")])
    shapes = dict(zip(names, shapely.from_wkb(geoms)))
    assert {"Route", "Track", "CSP", "END"} <= set(names)
    assert np.allclose(np.asarray(shapes["Route"].coords)[:, :2], route, atol=1e-6)
    assert (shapes["END"].x, shapes["END"].y) == pytest.approx(tuple(route[-1]), abs=1e-6)


def test_formats_without_out_are_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert run(*BASE, "--formats", "rtz", "-o", tmp_path / "r.geojson") == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--formats" in err[0] and "--out" in err[0]
    assert list(tmp_path.iterdir()) == []
