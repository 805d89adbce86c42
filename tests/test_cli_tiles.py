"""An area planned in tiles (``--tile-km``, or over ``--max-cells``): joined without gaps, clearance held at the joins."""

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
BASE = ["plan", str(AREA), "--chart", str(CHART), "--spacing", "283", "--resolution", "40", "--safety", "20"]
UTM = "EPSG:32651"


@pytest.fixture(scope="module")
def tiled(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("tiles") / "out"
    assert main([*BASE, "--tile-km", "3.5", "--jobs", "2", "--out", str(out)]) == 0
    return out


def _features(folder: Path, kind: str) -> list:  # type: ignore[type-arg]
    feats = json.loads((folder / "route.geojson").read_text())["features"]
    return [shape(f["geometry"]) for f in feats if f["properties"]["kind"] == kind]


def test_tiles_are_planned_and_joined(tiled: Path) -> None:
    report = json.loads((tiled / "report.json").read_text())
    assert report["kind"] == "tiled"
    names = [t["name"] for t in report["tiles"]]
    assert len(names) == 4 and sorted(report["order"]) == names
    assert all((tiled / n / "route.geojson").exists() for n in names)
    # The whole route is the tiles' routes and the transits between them.
    own = sum(json.loads((tiled / n / "report.json").read_text())["path"]["length_m"] for n in names)
    assert report["path"]["length_m"] == pytest.approx(own + report["path"]["join_length_m"], rel=1e-3)


def test_the_joined_route_keeps_clearance_on_the_charts_geometry(tiled: Path) -> None:
    route = gpd.GeoSeries(_features(tiled, "route"), crs=4326).to_crs(UTM)[0]
    land = gpd.read_file(CHART, layer="land").to_crs(UTM).union_all()
    assert route.distance(land) >= 20.0 - 0.5  # GeoJSON's 7 decimals move a point by a centimetre
    joins = gpd.GeoSeries(_features(tiled, "join"), crs=4326).to_crs(UTM)
    assert len(joins) == 3 and min(j.distance(land) for j in joins) >= 19.5


def test_the_joined_route_leaves_no_gap(tiled: Path) -> None:
    """Water within W/2 of the joined route, from the files alone: at least 99 %, and at least what the report claims."""
    report = json.loads((tiled / "report.json").read_text())
    route = gpd.GeoSeries(_features(tiled, "route"), crs=4326).to_crs(UTM)[0]
    area = gpd.GeoSeries(_features(tiled, "area"), crs=4326).to_crs(UTM)[0]
    water = area.difference(gpd.read_file(CHART, layer="land").to_crs(UTM).union_all())
    half_w = json.loads((tiled / "tile-01" / "report.json").read_text())["coverage"]["footprint_radius_m"]
    swept = 100 * route.buffer(half_w).intersection(water).area / water.area
    assert swept >= 99.0
    assert swept >= report["coverage"]["percent"] - 0.5
    tiles = gpd.GeoSeries(_features(tiled, "tile"), crs=4326).to_crs(UTM)
    assert unary_union(list(tiles)).symmetric_difference(area).area < 1e-5 * area.area


def test_an_area_over_the_cell_budget_is_tiled_instead_of_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # At 40 m the sample's grid has about 40,000 cells: a budget of 15,000 needs tiles of at most half of it.
    assert main([*BASE, "--max-cells", "15000", "-o", str(tmp_path / "r.geojson")]) == 2
    assert "over the budget" in capsys.readouterr().err
    out = tmp_path / "out"
    assert main([*BASE, "--max-cells", "15000", "--out", str(out)]) == 0
    report = json.loads((out / "report.json").read_text())
    assert report["kind"] == "tiled" and len(report["tiles"]) >= 6
    assert report["coverage"]["percent"] >= 99.0


def test_tile_km_needs_an_out_folder(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main([*BASE, "--tile-km", "3", "-o", str(tmp_path / "r.geojson")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--tile-km" in err[0] and "--out" in err[0]
    assert not (tmp_path / "r.geojson").exists()
