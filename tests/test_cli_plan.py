"""``usvplan plan`` as a user runs it: golden files, GPX and GeoJSON read back, the report, errors.

Golden files: ``USVPLAN_REGEN_GOLDEN=1 pytest tests/test_cli_plan.py -k golden`` writes
``tests/golden/plan_dalian_bay_bug2.{geojson,gpx}`` from the current code instead of
comparing (the test then skips, saying so). Review the diff before committing them.
"""

from __future__ import annotations

import datetime as dt
import json
import math
import os
import re
import shutil
from pathlib import Path
from typing import Any

import gpxpy
import numpy as np
import pyogrio
import pytest
import xmlschema
from pyproj import CRS, Geod, Transformer

from usvplan.cli import main

ROOT = Path(__file__).resolve().parent.parent
GOLDEN = Path(__file__).resolve().parent / "golden"
DATA = Path(__file__).resolve().parent / "data"
CHART = ROOT / "sample_data/dalian/dalian_bay_gshhs_f.gpkg"
AREA = ROOT / "sample_data/dalian/dalian_bay_search.geojson"
GOLDEN_GEOJSON = GOLDEN / "plan_dalian_bay_bug2.geojson"
GOLDEN_GPX = GOLDEN / "plan_dalian_bay_bug2.gpx"
# Whole-area lanes and the classic Bug2: the run the output formats were first pinned on, with bypasses in it.
BASE = [AREA, "--chart", CHART, "--spacing", "283", "--planner", "bug2", "--sweep", "lanes"]
GEOD = Geod(ellps="WGS84")
UTM51N = CRS.from_epsg(32651)
TO_UTM = Transformer.from_crs(CRS.from_epsg(4326), UTM51N, always_xy=True)
KNOT = 1852.0 / 3600.0
OUTPUTS = ["map.png", "report.json", "report.md", "route.geojson", "route.gpx"]


def run(*args: str | os.PathLike[str]) -> int:
    return main(["plan", *(os.fspath(a) for a in args)])


@pytest.fixture(scope="module")
def base(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The run of the brief: Dalian bay, S = 283 m, Bug2, files into a folder."""
    out = tmp_path_factory.mktemp("plan") / "out"
    assert run(*BASE, "--out", out) == 0
    assert sorted(p.name for p in out.iterdir()) == OUTPUTS
    return out


def features(path_or_text: Path | str) -> list[dict[str, Any]]:
    text = path_or_text.read_text(encoding="utf-8") if isinstance(path_or_text, Path) else path_or_text
    fc = json.loads(text)
    assert fc["type"] == "FeatureCollection"
    return list(fc["features"])


def of_kind(feats: list[dict[str, Any]], kind: str) -> list[dict[str, Any]]:
    return [f for f in feats if f["properties"]["kind"] == kind]


def utm(lonlat: list[list[float]]) -> np.ndarray:
    a = np.asarray(lonlat, dtype=float)
    x, y = TO_UTM.transform(a[:, 0], a[:, 1])
    return np.column_stack([x, y])


def one_error_line(err: str) -> str:
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert lines[0].startswith("usvplan: error: ")
    assert "Traceback" not in err
    return lines[0]


# ---------------------------------------------------------------- golden files and determinism


def test_golden_files(base: Path) -> None:
    pairs = [(base / "route.geojson", GOLDEN_GEOJSON), (base / "route.gpx", GOLDEN_GPX)]
    if os.environ.get("USVPLAN_REGEN_GOLDEN") == "1":
        for got, golden in pairs:
            shutil.copyfile(got, golden)
        pytest.skip(f"USVPLAN_REGEN_GOLDEN=1: wrote {GOLDEN_GEOJSON.name} and {GOLDEN_GPX.name}; review and commit them")
    for got, golden in pairs:
        assert golden.exists(), f"{golden} is missing: run with USVPLAN_REGEN_GOLDEN=1 to write it"
        a, b = got.read_bytes(), golden.read_bytes()
        if a != b:
            la, lb = a.decode().splitlines(), b.decode().splitlines()
            k = next((i for i, (x, y) in enumerate(zip(la, lb)) if x != y), min(len(la), len(lb)))
            pytest.fail(
                f"{got.name} differs from {golden.name} at line {k + 1}:\n got  {la[k][:200] if k < len(la) else '<end>'}\n"
                f" want {lb[k][:200] if k < len(lb) else '<end>'}\n(USVPLAN_REGEN_GOLDEN=1 rewrites the golden files)"
            )


def test_same_run_twice_gives_identical_files(base: Path, tmp_path: Path) -> None:
    again = tmp_path / "again"
    assert run(*BASE, "--out", again) == 0
    for name in ("route.geojson", "route.gpx"):
        assert (again / name).read_bytes() == (base / name).read_bytes(), name
    r1 = json.loads((base / "report.json").read_text())
    r2 = json.loads((again / "report.json").read_text())
    r1.pop("runtime_s"), r2.pop("runtime_s")
    assert r1 == r2


# ---------------------------------------------------------------- GPX


def test_gpx_is_valid_and_reads_back(base: Path) -> None:
    path = base / "route.gpx"
    xmlschema.XMLSchema(DATA / "gpx-1.1.xsd").validate(path)
    text = path.read_text(encoding="utf-8")
    assert "<time" not in text  # no --time: nothing varies from run to run
    feats = features(base / "route.geojson")
    route = of_kind(feats, "route")[0]["geometry"]["coordinates"]
    track = of_kind(feats, "track")[0]["geometry"]["coordinates"]
    gpx = gpxpy.parse(text)
    assert [w.name for w in gpx.waypoints] == ["CSP", "END"]
    csp = of_kind(feats, "csp")[0]["geometry"]["coordinates"]
    end = of_kind(feats, "end")[0]["geometry"]["coordinates"]
    assert [gpx.waypoints[0].longitude, gpx.waypoints[0].latitude] == csp
    assert [gpx.waypoints[1].longitude, gpx.waypoints[1].latitude] == end == route[-1]
    # The default split (250 points) chains the routes end to start; rejoined they are the route.
    parts = [[[p.longitude, p.latitude] for p in r.points] for r in gpx.routes]
    assert len(parts) == math.ceil((len(route) - 1) / 249)
    assert all(len(p) <= 250 for p in parts)
    rejoined = parts[0] + [pt for p in parts[1:] for pt in p[1:]]
    assert rejoined == route
    assert len(gpx.tracks) == 1 and len(gpx.tracks[0].segments) == 1
    assert [[p.longitude, p.latitude] for p in gpx.tracks[0].segments[0].points] == track
    # GDAL's GPX driver reads the same.
    layers = {str(name) for name, _ in pyogrio.list_layers(path)}
    assert {"waypoints", "routes", "route_points", "tracks", "track_points"} <= layers
    wpt = pyogrio.read_dataframe(path, layer="waypoints")
    assert list(wpt["name"]) == ["CSP", "END"]
    rte = pyogrio.read_dataframe(path, layer="routes")
    assert [len(g.coords) for g in rte.geometry] == [len(p) for p in parts]
    rtept = pyogrio.read_dataframe(path, layer="route_points")
    assert len(rtept) == sum(len(p) for p in parts)
    assert rtept.geometry[0].x == pytest.approx(route[0][0], abs=1e-9)
    assert rtept.geometry[len(rtept) - 1].y == pytest.approx(route[-1][1], abs=1e-9)
    trkpt = pyogrio.read_dataframe(path, layer="track_points")
    assert len(trkpt) == len(track)
    assert trkpt["time"].isna().all()


def test_gpx_route_split_and_track_times(base: Path, tmp_path: Path) -> None:
    out = tmp_path / "split"
    assert run(*BASE, "--out", out, "--max-route-points", "50", "--time", "2026-12-12T08:00:00Z") == 0
    path = out / "route.gpx"
    xmlschema.XMLSchema(DATA / "gpx-1.1.xsd").validate(path)
    gpx = gpxpy.parse(path.read_text(encoding="utf-8"))
    route = of_kind(features(base / "route.geojson"), "route")[0]["geometry"]["coordinates"]
    parts = [[[p.longitude, p.latitude] for p in r.points] for r in gpx.routes]
    assert len(parts) == math.ceil((len(route) - 1) / 49) > 2
    assert all(2 <= len(p) <= 50 for p in parts)
    for before, after in zip(parts, parts[1:]):
        assert after[0] == before[-1]
    assert parts[0] + [pt for p in parts[1:] for pt in p[1:]] == route
    names = [r.name for r in gpx.routes]
    assert names == [f"USV SRCH {k}/{len(parts)}" for k in range(1, len(parts) + 1)]
    assert all(len(n) <= 15 for n in names)
    report = json.loads((out / "report.json").read_text())
    assert report["path"]["gpx_routes"] == len(parts)
    # Track times: from the start, increasing, at the planned speed.
    start = dt.datetime(2026, 12, 12, 8, 0, 0, tzinfo=dt.timezone.utc)
    assert gpx.time == start
    pts = gpx.tracks[0].segments[0].points
    times = [p.time for p in pts]
    assert all(t is not None for t in times)
    assert times[0] == start
    assert all(b >= a for a, b in zip(times, times[1:]))
    assert times[-1] > times[0]
    lon = np.array([p.longitude for p in pts])
    lat = np.array([p.latitude for p in pts])
    _, _, legs = GEOD.inv(lon[:-1], lat[:-1], lon[1:], lat[1:])
    # Each time within a second of the distance sailed at 6 kn (the default speed).
    elapsed = np.array([(t - start).total_seconds() for t in times])
    expect = np.concatenate([[0.0], np.cumsum(legs)]) / (6.0 * KNOT)
    assert np.abs(elapsed - expect).max() <= 1.0
    # The route itself is the same as without the options.
    assert (out / "route.geojson").read_bytes() == (base / "route.geojson").read_bytes()


# ---------------------------------------------------------------- GeoJSON


def test_geojson_is_rfc_7946(base: Path) -> None:
    text = (base / "route.geojson").read_text(encoding="utf-8")
    fc = json.loads(text)
    assert fc["type"] == "FeatureCollection" and "crs" not in fc
    assert text.endswith("\n")
    # Every number inside a "coordinates" member: fixed notation, at most 7 decimals.
    blocks = re.findall(r'"coordinates":(\[[-0-9.,\[\]eE+]*\])', text)
    assert len(blocks) == len(fc["features"])
    numbers = [n for b in blocks for n in re.findall(r"[-0-9.eE+]+", b)]
    assert len(numbers) > 1000
    for n in numbers:
        assert re.fullmatch(r"-?\d{1,3}\.\d{1,7}", n), n

    def positions(coords: Any) -> list[list[float]]:
        if isinstance(coords[0], (int, float)):
            return [coords]
        return [p for c in coords for p in positions(c)]

    for f in fc["features"]:
        for lon, lat in positions(f["geometry"]["coordinates"]):
            assert -180 <= lon <= 180 and -90 <= lat <= 90
            # Dalian bay: the UTM metres were converted to degrees (not written as they were).
            assert 121.4 < lon < 121.7 and 38.75 < lat < 38.9
        if f["geometry"]["type"] == "Polygon":
            for k, ring in enumerate(f["geometry"]["coordinates"]):
                a = np.asarray(ring)
                signed = 0.5 * float(np.sum(a[:-1, 0] * a[1:, 1] - a[1:, 0] * a[:-1, 1]))
                assert ring[0] == ring[-1]
                assert (signed > 0) if k == 0 else (signed < 0), "exterior counter-clockwise, holes clockwise"
    kinds = {f["properties"]["kind"] for f in fc["features"]}
    assert {"area", "route", "track", "lane", "csp", "end", "hit_point", "leave_point"} <= kinds
    feats = fc["features"]
    assert len(of_kind(feats, "route")) == len(of_kind(feats, "track")) == 1
    assert len(of_kind(feats, "csp")) == len(of_kind(feats, "end")) == 1
    # Dalian's islets lie across lanes: bypasses on lanes, each hit with its leave point.
    hits, leaves = of_kind(feats, "hit_point"), of_kind(feats, "leave_point")
    assert len(hits) >= 5 and len(leaves) == len(hits)
    assert any(h["properties"]["lane"] is not None for h in hits)
    assert [h["properties"]["bypass"] for h in hits] == list(range(1, len(hits) + 1))


def test_geojson_to_stdout(base: Path, tmp_path: Path, monkeypatch, capsys) -> None:  # type: ignore[no-untyped-def]
    monkeypatch.chdir(tmp_path)
    assert run(*BASE, "-o", "-") == 0
    cap = capsys.readouterr()
    fc = json.loads(cap.out)  # stdout holds the GeoJSON and nothing else
    assert fc["type"] == "FeatureCollection"
    assert fc["features"] == features(base / "route.geojson")
    assert cap.out == (base / "route.geojson").read_text(encoding="utf-8")
    err = [ln for ln in cap.err.splitlines() if ln.strip()]
    assert err and all(ln.startswith("usvplan: ") for ln in err)
    assert any("lanes" in ln and "km" in ln for ln in err)
    assert list(tmp_path.iterdir()) == []


# ---------------------------------------------------------------- report


def test_report(base: Path) -> None:
    rep = json.loads((base / "report.json").read_text(encoding="utf-8"))
    feats = features(base / "route.geojson")
    p = rep["parameters"]
    assert p["spacing_m"] == 283
    assert p["sensor_range_m"] == 200 and p["safety_m"] == 20 and p["resolution_m"] == 10
    assert p["crs"] == "EPSG:32651" and p["planner"] == "bug2"
    lanes = sorted(of_kind(feats, "lane"), key=lambda f: f["properties"]["number"])
    # angle_deg: the first lane's course, degrees true.
    (lon0, lat0), (lon1, lat1) = lanes[0]["geometry"]["coordinates"]
    az, _, _ = GEOD.inv(lon0, lat0, lon1, lat1)
    assert 0 <= p["angle_deg"] < 360
    assert abs((p["angle_deg"] - az + 180.0) % 360.0 - 180.0) < 0.2

    path = rep["path"]
    route = utm(of_kind(feats, "route")[0]["geometry"]["coordinates"])
    steps = np.hypot(*np.diff(route, axis=0).T)
    assert path["length_m"] == pytest.approx(float(steps.sum()), rel=1e-3)
    sailed = [f for f in lanes if f["properties"]["status"] == "planned"]
    lane_lengths = sum(float(np.hypot(*np.diff(utm(f["geometry"]["coordinates"]), axis=0).T).sum()) for f in sailed)
    assert path["length_m"] >= lane_lengths
    assert path["length_m"] >= sum(f["properties"]["length_m"] for f in sailed)
    assert 0 < path["bypass_length_m"] < path["length_m"]
    assert path["hit_points"] == len(of_kind(feats, "hit_point")) == len(rep["bypasses"])
    # Turns: route points where the course changes by more than 30 degrees.
    d = np.diff(route, axis=0)
    course = np.degrees(np.arctan2(d[:, 0], d[:, 1]))
    change = np.abs((np.diff(course) + 180.0) % 360.0 - 180.0)
    assert path["turns"] == int(np.count_nonzero(change > 30.0))
    assert path["turns"] >= 2 * (len(sailed) - 1)  # two at every lane change at least
    speed = p["speed_kn"] * 1852.0 / 3600.0
    assert path["duration_s"] == pytest.approx(path["length_m"] / speed, rel=1e-3)
    assert rep["safety"]["min_clearance_m"] >= 0

    ln = rep["lanes"]
    assert ln["count"] == len(lanes)
    assert ln["sailed"] == len(sailed)
    assert ln["skipped"] == [
        {"lane": f["properties"]["number"], "reason": f["properties"]["reason"]}
        for f in lanes
        if f["properties"]["status"] == "skipped"
    ]
    assert isinstance(rep["runtime_s"]["total"], float) and rep["runtime_s"]["total"] > 0


def test_csp_mark_is_the_commence_search_point_with_a_start(tmp_path: Path) -> None:
    out = tmp_path / "start"
    assert run(*BASE, "--start", "121.60,38.80", "--out", out) == 0
    feats = features(out / "route.geojson")
    route = of_kind(feats, "route")[0]["geometry"]["coordinates"]
    assert route[0] == [121.6, 38.8]  # the route begins at the launch position...
    lane1 = next(f for f in of_kind(feats, "lane") if f["properties"]["number"] == 1)
    csp = of_kind(feats, "csp")[0]["geometry"]["coordinates"]
    # ... and the search at the first lane's start, the lane end nearest the launch position.
    assert csp == lane1["geometry"]["coordinates"][0]
    gpx = gpxpy.parse((out / "route.gpx").read_text(encoding="utf-8"))
    assert [gpx.waypoints[0].longitude, gpx.waypoints[0].latitude] == csp


# ---------------------------------------------------------------- errors


@pytest.mark.parametrize(
    ("case", "expect"),
    [
        ("missing-chart", "no such file"),
        ("spacing-zero", "--spacing must be greater than 0"),
        ("start-not-lonlat", "--start must be LON,LAT"),
        ("start-out-of-range", "--start must be LON,LAT"),
        ("planner-nonsense", "--planner must be one of"),
        ("existing-output", "--overwrite"),
    ],
)
def test_bad_input_gives_one_line_exit_2_and_no_output(case: str, expect: str, tmp_path: Path, monkeypatch, capsys) -> None:  # type: ignore[no-untyped-def]
    out = tmp_path / "out"
    out.mkdir()
    cwd = tmp_path / "cwd"
    cwd.mkdir()
    monkeypatch.chdir(cwd)
    missing = tmp_path / "nope.gpkg"
    before: dict[str, bytes] = {}
    if case == "existing-output":
        (out / "route.gpx").write_bytes(b"precious")
        before = {"route.gpx": b"precious"}
    args: dict[str, list[Any]] = {
        "missing-chart": [AREA, "--chart", missing, "--out", out],
        "spacing-zero": [AREA, "--chart", CHART, "--spacing", "0", "--out", out],
        "start-not-lonlat": [*BASE, "--start", "121.55 38.83", "--out", out],
        "start-out-of-range": [*BASE, "--start", "38.83,221.55", "--out", out],
        "planner-nonsense": [AREA, "--chart", CHART, "--planner", "nonsense", "--out", out],
        "existing-output": [*BASE, "--out", out],
    }
    assert run(*args[case]) == 2
    cap = capsys.readouterr()
    line = one_error_line(cap.err)
    assert expect in line, line
    if case == "missing-chart":
        assert str(missing) in line
    assert cap.out == ""
    # Nothing written, no temporary file left, what was there untouched.
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert list(cwd.iterdir()) == []


def test_missing_output_folder_is_not_created_on_error(tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    out = tmp_path / "new" / "folder"
    assert run(AREA, "--chart", tmp_path / "nope.gpkg", "--out", out) == 2
    one_error_line(capsys.readouterr().err)
    assert list(tmp_path.iterdir()) == []


def test_overwrite_replaces_existing_outputs(base: Path, tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    out = tmp_path / "out"
    out.mkdir()
    for name in OUTPUTS:
        (out / name).write_bytes(b"old")
    assert run(*BASE, "--out", out) == 2
    assert "--overwrite" in one_error_line(capsys.readouterr().err)
    assert all((out / n).read_bytes() == b"old" for n in OUTPUTS)
    assert run(*BASE, "--out", out, "--overwrite") == 0
    assert sorted(p.name for p in out.iterdir()) == OUTPUTS
    assert (out / "route.gpx").read_bytes() == (base / "route.gpx").read_bytes()


def test_a_vehicle_that_turns_on_the_spot_is_laid_without_room_to_turn(tmp_path: Path) -> None:
    # The bay's default layout, and the same for a vehicle with twin thrusters.
    runs = {}
    for name, extra in (("radius", []), ("pivot", ["--turns-on-the-spot"])):
        out = tmp_path / name
        assert run(AREA, "--chart", CHART, "--spacing", "283", *extra, "--out", out, "--formats", "report", "-q") == 0
        runs[name] = json.loads((out / "report.json").read_text())
    radius, pivot = runs["radius"], runs["pivot"]
    assert radius["parameters"]["turns_on_the_spot"] is False and pivot["parameters"]["turns_on_the_spot"] is True
    # The bay's water all lies within the footprint of water wide enough to turn in; the lanes differ all the same.
    assert radius["cells"]["too_narrow_to_turn_m2"] == 0.0 == pivot["cells"]["too_narrow_to_turn_m2"]
    assert radius["path"]["length_m"] != pivot["path"]["length_m"]
    # Laid for the radius, the bay's route holds it at every corner (since stop 30, its gap points
    # offshore: it had four tight stretches, none nearer land than the safety distance), so there is
    # no tight stretch to sail. Laid for a vehicle that pivots, lanes may end where a vehicle of the
    # radius would turn tighter (the bay's pivot plan has one at 2 m from land since stop 25): those
    # are sailed and measured, and not warned of, as that vehicle pivots.
    turning = radius["turning"]
    assert turning["satisfied"] and turning["min_radius_m"] >= turning["turn_radius_m"]
    assert turning["sailed_at_radius"]["stretches"] == 0 == turning["sailed_at_radius"]["stretches_within_safety"]
    assert not any("tighter than the turning radius" in w for w in radius["warnings"])
    assert pivot["turning"]["sailed_at_radius"]["stretches"] >= 1
    assert not any("tight stretch" in w for w in pivot["warnings"])


def test_a_river_too_narrow_to_turn_in_is_planned_as_one_pass_and_the_report_says_so(tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    import shapely
    from shapely.geometry import LineString, box, mapping

    to_ll = Transformer.from_crs(UTM51N, CRS.from_epsg(4326), always_xy=True)
    # A river 90 m wide winding 2.4 km west to east through the area, 50 m of navigable water at the default safety of 20 m.
    river = LineString([(397000, 4300000), (400000, 4300000), (400800, 4299600), (401600, 4300500), (404000, 4300300)]).buffer(45.0)
    shapes = {"land": box(396000, 4298000, 405000, 4302000).difference(river), "area": box(400000, 4299200, 402400, 4300900)}
    for name, shape in shapes.items():
        geom = mapping(shapely.transform(shape, lambda xy: np.column_stack(to_ll.transform(xy[:, 0], xy[:, 1]))))
        (tmp_path / f"{name}.geojson").write_text(json.dumps({"type": "FeatureCollection", "features": [{"type": "Feature", "properties": {}, "geometry": geom}]}))
    out = tmp_path / "out"
    assert run(tmp_path / "area.geojson", "--chart", tmp_path / "land.geojson", "--spacing", "283", "--out", out, "--formats", "report,geojson") == 0
    rep = json.loads((out / "report.json").read_text())
    assert rep["cells"]["one_pass"] is True and rep["coverage"]["percent"] >= 99.0
    assert rep["safety"]["min_clearance_m"] >= 20.0
    warned = [w for w in rep["warnings"] if "one pass through the area" in w]
    err = capsys.readouterr().err
    assert len(warned) == 1 and warned[0] in err
    assert re.search(r"usvplan: one pass of \d+ legs, S 283 m, course", err)
    md = (out / "report.md").read_text()
    assert warned[0] in md and "| Pattern | one pass through water too narrow to turn back in:" in md
    # In at one edge of the area, out at the other: the route's ends lie outside it, on either side.
    route = utm(of_kind(features(out / "route.geojson"), "route")[0]["geometry"]["coordinates"])
    xs = sorted((route[0, 0], route[-1, 0]))
    assert xs[0] < 400000 and xs[1] > 402400
