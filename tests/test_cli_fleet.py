"""``usvplan plan --vehicles / --vehicle / --jobs / --scheduler`` on the Dalian bay sample.

The fleet's figures are checked against the vehicles' own reports and
against an independent recomputation with shapely from the files written;
the process pool and a Dask ``LocalCluster`` must give the files of a run
in this process byte for byte.
"""

from __future__ import annotations

import json
from pathlib import Path

import geopandas as gpd
import pytest
from shapely.geometry import shape
from shapely.ops import unary_union

from usvplan.cli import main

ROOT = Path(__file__).resolve().parent.parent
AREA = ROOT / "sample_data/dalian/dalian_bay_search.geojson"
CHART = ROOT / "sample_data/dalian/dalian_bay_gshhs_f.gpkg"
BASE = ["plan", str(AREA), "--chart", str(CHART), "--spacing", "283", "--resolution", "40", "--no-map"]
UTM = "EPSG:32651"


def _run(out: Path, *extra: str) -> dict:  # type: ignore[type-arg]
    assert main([*BASE, "--out", str(out), *extra]) == 0
    return json.loads((out / "report.json").read_text())


@pytest.fixture(scope="module")
def three(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("fleet") / "three"
    _run(out, "--vehicles", "3")
    return out


def test_each_vehicle_gets_its_files_and_the_fleet_its_own(three: Path) -> None:
    assert sorted(p.name for p in three.iterdir()) == ["fleet.geojson", "report.json", "report.md", "usv1", "usv2", "usv3"]
    for name in ("usv1", "usv2", "usv3"):
        assert {"route.geojson", "route.gpx", "report.json", "report.md"} <= {p.name for p in (three / name).iterdir()}


def test_fleet_figures_agree_with_the_vehicles_reports(three: Path) -> None:
    fleet = json.loads((three / "report.json").read_text())
    hours = []
    for row in fleet["vehicles"]:
        own = json.loads((three / row["folder"] / "report.json").read_text())
        assert row["length_km"] == pytest.approx(own["path"]["length_m"] / 1000, abs=1e-3)
        assert row["coverage_pct"] == pytest.approx(own["coverage"]["percent"], abs=0.01)
        hours.append(own["path"]["duration_s"] / 3600)
    f = fleet["fleet"]
    assert f["completion_h"] == pytest.approx(max(hours), abs=1e-3)
    assert f["imbalance"] == pytest.approx(max(hours) / min(hours), abs=1e-3)
    assert f["imbalance"] <= 1.1 or any("differ by" in w for w in fleet["warnings"])
    assert f["union_coverage_pct"] >= 99.0


def test_sub_areas_partition_the_area(three: Path) -> None:
    feats = json.loads((three / "fleet.geojson").read_text())["features"]
    parts = gpd.GeoSeries([shape(f["geometry"]) for f in feats if f["properties"]["kind"] == "sub_area"], crs=4326).to_crs(UTM)
    # The area as planned: its file's edges, straight in longitude and latitude, are curves in UTM.
    area = gpd.GeoSeries([shape(f["geometry"]) for f in feats if f["properties"]["kind"] == "area"], crs=4326).to_crs(UTM)[0]
    assert area.area == pytest.approx(gpd.read_file(AREA).to_crs(UTM).union_all().area, rel=1e-3)
    assert len(parts) == 3
    assert unary_union(list(parts)).symmetric_difference(area).area < 1e-5 * area.area
    assert sum(p.area for p in parts) == pytest.approx(area.area, rel=1e-5)


def test_union_coverage_agrees_with_shapely(three: Path) -> None:
    """Water within W/2 of any route, over the area's water (charted land taken away), from the files alone."""
    fleet = json.loads((three / "report.json").read_text())
    feats = json.loads((three / "fleet.geojson").read_text())["features"]
    routes = gpd.GeoSeries([shape(f["geometry"]) for f in feats if f["properties"]["kind"] == "route"], crs=4326).to_crs(UTM)
    half_w = fleet["vehicles"][0]["sweep_width_m"] / 2
    area = gpd.read_file(AREA).to_crs(UTM).union_all()
    land = gpd.read_file(CHART, layer="land").to_crs(UTM).union_all()
    water = area.difference(land)
    swept = unary_union([r.buffer(half_w) for r in routes]).intersection(water)
    assert fleet["fleet"]["union_water_km2"] == pytest.approx(water.area / 1e6, rel=0.02)
    assert fleet["fleet"]["union_coverage_pct"] == pytest.approx(100 * swept.area / water.area, abs=1.0)


def _files(folder: Path) -> dict[str, bytes]:
    return {
        str(p.relative_to(folder)): p.read_bytes()
        for p in sorted(folder.rglob("*"))
        if p.is_file() and p.name in ("route.geojson", "route.gpx", "fleet.geojson")
    }


def test_process_pool_and_local_cluster_give_the_same_files(three: Path, tmp_path: Path) -> None:
    _run(tmp_path / "pool", "--vehicles", "3", "--jobs", "2")
    _run(tmp_path / "dask", "--vehicles", "3", "--jobs", "2", "--scheduler", "local")
    expected = _files(three)
    assert len(expected) == 7
    assert _files(tmp_path / "pool") == expected
    assert _files(tmp_path / "dask") == expected


def test_a_faster_vehicle_gets_more_water(tmp_path: Path) -> None:
    report = _run(tmp_path / "mixed", "--vehicle", "fast:12", "--vehicle", "slow:6")
    rows = {r["name"]: r for r in report["vehicles"]}
    # Twice the speed, twice the water (in equal time), within what coast and transits change.
    assert rows["fast"]["water_km2"] / rows["slow"]["water_km2"] == pytest.approx(2.0, rel=0.25)
    assert report["fleet"]["imbalance"] < 1.25


def test_each_vehicle_takes_the_sub_area_nearest_its_launch(tmp_path: Path) -> None:
    west, east = "121.515,38.812", "121.595,38.83"
    for first, second in ((west, east), (east, west)):
        out = tmp_path / first
        _run(out, "--vehicle", f"a:6@{first}", "--vehicle", f"b:6@{second}", "--no-rebalance")
        feats = json.loads((out / "fleet.geojson").read_text())["features"]
        x = {f["properties"]["vehicle"]: shape(f["geometry"]).centroid.x for f in feats if f["properties"]["kind"] == "sub_area"}
        assert (x["a"] < x["b"]) == (first == west)


def test_an_unreachable_scheduler_is_named_and_nothing_written(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out"
    code = main([*BASE, "--out", str(out), "--vehicles", "2", "--scheduler", "tcp://127.0.0.1:9"])
    err = capsys.readouterr().err
    assert code == 2
    lines = [line for line in err.splitlines() if line.startswith("usvplan: error:")]
    assert len(lines) == 1 and "--scheduler" in lines[0] and "Traceback" not in err
    assert not out.exists() or not any(out.rglob("*.geojson"))
