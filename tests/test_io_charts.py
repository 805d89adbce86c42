"""Chart ingestion on the real sample data: the formats agree with each other.

The data and its provenance are in ``sample_data/README.md``. Hand-read
points were read off the chart images (pixel positions converted to
longitude/latitude through the charts' GCPs) and checked by eye on crops.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pyogrio
import pytest
import shapely
from pyproj import CRS
from shapely.geometry import Point, box

from usvplan.binarize import NOAA_LAND_COLORS
from usvplan.chart import RasterChart, VectorChart
from usvplan.crs import WGS84, to_crs
from usvplan.errors import FileInputError, UsvplanWarning
from usvplan.io.inputs import LoadedWorld, WorldRequest, load_world
from usvplan.io.vector import read_area
from usvplan.params import ChartOptions, EncOptions, GridParams, RasterOptions

from .conftest import data_path


def load(
    area: Path, *charts: Path, res: float = 10.0, safety: float = 20.0, margin: float = 220.0, **chart_kw: object
) -> LoadedWorld:
    opts = ChartOptions(**chart_kw)  # type: ignore[arg-type]
    return load_world(
        WorldRequest(
            area=str(area),
            charts=tuple(str(c) for c in charts),
            chart_options=opts,
            grid=GridParams(resolution_m=res, margin_m=margin),
            safety_m=safety,
        )
    )


def water(lw: LoadedWorld) -> float:
    return lw.world.stats().water_m2


# --- Dalian: one coastline in four formats ----------------------------------


@pytest.fixture(scope="module")
def dalian_water(sample: Path) -> dict[str, float]:
    d = sample / "dalian"
    area = d / "dalian_bay_search.geojson"
    return {
        "gpkg": water(load(area, d / "dalian_bay_gshhs_f.gpkg")),
        "gpkg-land": water(load(area, d / "dalian_bay_gshhs_f.gpkg", layers=("land",))),
        "gpkg-coastline": water(load(area, d / "dalian_bay_gshhs_f.gpkg", layers=("coastline",))),
        "shp": water(load(area, d / "dalian_bay_gshhs_f_land.shp")),
        "geojson": water(load(area, d / "dalian_gshhs_f_land.geojson")),
        "tif": water(load(area, d / "dalian_gshhs_f_landwater_utm51n_20m.tif", raster=RasterOptions(water_values=(1,)))),
    }


def test_dalian_formats_give_the_same_water(dalian_water: dict[str, float]) -> None:
    ref = dalian_water["shp"]
    # About 42 km2 of the 45 km2 search area is water.
    assert 41e6 < ref < 43.5e6
    for name, value in dalian_water.items():
        assert value == pytest.approx(ref, rel=0.02), name
    # The same polygons through three drivers give the same cells.
    assert dalian_water["gpkg-land"] == dalian_water["shp"] == dalian_water["geojson"]


def test_dalian_flatgeobuf_reads_the_same(sample: Path, tmp_path: Path, dalian_water: dict[str, float]) -> None:
    gdf = pyogrio.read_dataframe(sample / "dalian/dalian_bay_gshhs_f_land.shp")
    fgb = tmp_path / "land.fgb"
    pyogrio.write_dataframe(gdf, fgb, driver="FlatGeobuf")
    assert water(load(sample / "dalian/dalian_bay_search.geojson", fgb)) == dalian_water["shp"]


def test_gpkg_layers_are_read_as_land_and_coastline(sample: Path) -> None:
    lw = load(sample / "dalian/dalian_bay_search.geojson", sample / "dalian/dalian_bay_gshhs_f.gpkg")
    (chart,) = lw.charts
    assert isinstance(chart, VectorChart)
    assert chart.lines_enclose_land
    assert "closed coastline" in chart.description and "open coastline line" in chart.description


# --- Annapolis: the S-57 cell against its rasterised twin -------------------


@pytest.fixture(scope="module")
def annapolis(sample: Path) -> dict[str, LoadedWorld]:
    area = sample / "areas/annapolis_cell.geojson"
    enc = data_path("enc/US5MD1MC/US5MD1MC.000")
    tif = data_path("enc/enc_US5MD1MC_annapolis_landwater_utm18n_10m.tif")
    return {
        "enc": load(area, enc),
        "enc-all-depare": load(area, enc, enc=EncOptions(min_depth_m=-10.0, structures=False)),
        "tif": load(area, tif, raster=RasterOptions(water_values=(1,))),
    }


def test_enc_water_matches_its_geotiff(annapolis: dict[str, LoadedWorld]) -> None:
    tif = water(annapolis["tif"])
    assert 29e6 < tif < 32e6
    # The GeoTIFF's water is every DEPARE polygon: so is the ENC's, read
    # without depth threshold and structures.
    assert water(annapolis["enc-all-depare"]) == pytest.approx(tif, rel=0.01)
    # The defaults drop drying areas (DRVAL1 < 0) and piers: still within 3 %.
    assert water(annapolis["enc"]) == pytest.approx(tif, rel=0.03)
    assert water(annapolis["enc"]) < water(annapolis["enc-all-depare"])


def test_enc_hazards_are_obstacles(sample: Path, annapolis: dict[str, LoadedWorld]) -> None:
    lw = annapolis["enc"]
    enc = data_path("enc/US5MD1MC/US5MD1MC.000")
    hits = 0
    for layer in ("OBSTRN", "UWTROC", "WRECKS"):
        gdf = pyogrio.read_dataframe(enc, layer=layer)
        for g in gdf.geometry:
            if g is None or g.geom_type != "Point":
                continue
            p = to_crs(g, WGS84, lw.crs)
            r, c = lw.spec.rowcol(p.x, p.y)
            if lw.spec.contains_rc(r, c) and lw.world.area_mask[r, c]:
                assert not lw.world.free[r, c], f"{layer} at {g} is free water"
                hits += 1
    assert hits >= 20


def test_enc_min_depth_only_removes_water(sample: Path) -> None:
    area = sample / "areas/annapolis_search.geojson"
    enc = data_path("enc/US5MD1MC/US5MD1MC.000")
    shallow = load(area, enc, enc=EncOptions(min_depth_m=0.0)).world
    deep = load(area, enc, enc=EncOptions(min_depth_m=2.0)).world
    assert not (deep.free & ~shallow.free).any()
    assert deep.stats().water_m2 < 0.95 * shallow.stats().water_m2


def test_enc_outside_its_coverage_is_no_data(sample: Path, annapolis: dict[str, LoadedWorld]) -> None:
    w = annapolis["enc"].world
    assert w.nodata.any()
    assert not (w.free & w.nodata).any()


# --- Lanai: raster nautical charts georeferenced by GCPs --------------------

MANELE = Path("rnc/noaa_19347/19347_2.KAP")
KAUMALAPAU = Path("rnc/noaa_19351/19351_2.KAP")

# (lon, lat) read off the charts.
MANELE_LAND = [(-156.888142, 20.742636), (-156.880210, 20.743439), (-156.887531, 20.739651)]
MANELE_WATER = [(-156.884481, 20.739191), (-156.881430, 20.740914), (-156.886311, 20.742636)]
KAUMALAPAU_LAND = [(-156.989432, 20.786436), (-156.991723, 20.783070), (-156.988360, 20.787918), (-156.989075, 20.784417)]
KAUMALAPAU_WATER = [(-156.991152, 20.786100), (-156.993730, 20.785764), (-156.991439, 20.784687)]


def classify_points(lw: LoadedWorld, points: list[tuple[float, float]]) -> list[bool]:
    out = []
    for lon, lat in points:
        p = to_crs(Point(lon, lat), WGS84, lw.crs)
        r, c = lw.spec.rowcol(p.x, p.y)
        out.append(bool(lw.world.free[r, c]))
    return out


@pytest.mark.parametrize(
    ("chart", "area", "land", "sea"),
    [
        (MANELE, "areas/manele_bay_water.geojson", MANELE_LAND, MANELE_WATER),
        (KAUMALAPAU, "areas/kaumalapau_harbor_water.geojson", KAUMALAPAU_LAND, KAUMALAPAU_WATER),
    ],
)
def test_raster_chart_land_and_water_at_hand_read_points(
    sample: Path, chart: Path, area: str, land: list[tuple[float, float]], sea: list[tuple[float, float]]
) -> None:
    # A margin wide enough to take in the whole chart.
    lw = load(sample / area, data_path(chart), res=2.0, safety=4.0, margin=800.0)
    assert classify_points(lw, land) == [False] * len(land)
    assert classify_points(lw, sea) == [True] * len(sea)
    (rc,) = lw.charts
    assert isinstance(rc, RasterChart)
    assert rc.gcps is not None and rc.transform is None  # warped by its GCPs


@pytest.mark.parametrize(
    ("chart", "area"),
    [
        (MANELE, "areas/manele_bay_water.geojson"),
        (KAUMALAPAU, "areas/kaumalapau_harbor_water.geojson"),
        (KAUMALAPAU, "areas/kaumalapau_offshore_water.geojson"),
    ],
)
def test_no_text_or_soundings_left_as_obstacles(sample: Path, chart: Path, area: str) -> None:
    lw = load(sample / area, data_path(chart), res=1.0, safety=4.0)
    w = lw.world
    inside = w.area_mask
    assert inside.sum() > 20_000
    assert not (inside & ~w.free).any()
    # Without the ink rule, the same water would be full of obstacles: the
    # test is about the binarisation, not an empty picture.
    raw = load(
        sample / area,
        data_path(chart),
        res=1.0,
        safety=4.0,
        raster=RasterOptions(land_colors=NOAA_LAND_COLORS + ((0, 0, 0),), min_speck_m2=0.0),
    )
    assert (raw.world.area_mask & ~raw.world.free).sum() > 50


def test_raster_chart_cutline_bounds_the_coverage(sample: Path) -> None:
    lw = load(sample / "areas/manele_bay_water.geojson", data_path(MANELE), res=2.0, safety=4.0)
    # The grid's margin reaches past the chart's bottom neatline: no data there.
    assert lw.world.nodata.any()
    assert not (lw.world.nodata & lw.world.free).any()


# --- search areas ------------------------------------------------------------


def test_invalid_area_is_repaired_with_a_warning(tmp_path: Path) -> None:
    bowtie = tmp_path / "bowtie.geojson"
    bowtie.write_text(
        '{"type":"FeatureCollection","features":[{"type":"Feature","properties":{},"geometry":'
        '{"type":"Polygon","coordinates":[[[121.5,38.8],[121.6,38.85],[121.6,38.8],[121.5,38.85],[121.5,38.8]]]}}]}'
    )
    with pytest.warns(UsvplanWarning, match="repaired"):
        a = read_area(bowtie)
    assert a.geometry.is_valid and a.geometry.area == pytest.approx(0.0025, rel=1e-6)


def test_area_without_crs_needs_area_crs(tmp_path: Path, sample: Path) -> None:
    gdf = pyogrio.read_dataframe(sample / "dalian/dalian_bay_search.geojson")
    gdf = gdf.set_crs(None, allow_override=True)
    shp = tmp_path / "nocrs.shp"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        pyogrio.write_dataframe(gdf, shp)
    with pytest.raises(FileInputError, match="has no CRS; give it with --area-crs"):
        read_area(shp)
    a = read_area(shp, area_crs="EPSG:4326")
    assert a.crs == CRS.from_epsg(4326)
    assert a.geometry.equals(read_area(sample / "dalian/dalian_bay_search.geojson").geometry)


def test_area_must_be_polygonal(tmp_path: Path) -> None:
    pts = tmp_path / "points.geojson"
    pts.write_text('{"type":"FeatureCollection","features":[{"type":"Feature","properties":{},"geometry":{"type":"Point","coordinates":[121.5,38.8]}}]}')
    with pytest.raises(FileInputError, match="no polygon"), pytest.warns(UsvplanWarning, match="not polygons"):
        read_area(pts)


def test_multipolygon_area_is_unioned(tmp_path: Path) -> None:
    two = tmp_path / "two.geojson"
    two.write_text(
        '{"type":"FeatureCollection","features":['
        '{"type":"Feature","properties":{},"geometry":{"type":"Polygon","coordinates":[[[0,0],[1,0],[1,1],[0,1],[0,0]]]}},'
        '{"type":"Feature","properties":{},"geometry":{"type":"MultiPolygon","coordinates":[[[[2,0],[3,0],[3,1],[2,1],[2,0]]]]}}]}'
    )
    a = read_area(two)
    assert a.geometry.geom_type == "MultiPolygon"
    assert shapely.get_num_geometries(a.geometry) == 2
    assert a.geometry.area == pytest.approx(2.0)


def test_chart_far_away_is_refused(sample: Path) -> None:
    with pytest.raises(FileInputError, match="does not overlap"):
        load(sample / "dalian/dalian_bay_search.geojson", data_path("enc/US5MD1MC/US5MD1MC.000"))
    with pytest.raises(FileInputError, match="no data in or near"):
        load(sample / "areas/annapolis_search.geojson", sample / "dalian/dalian_bay_gshhs_f.gpkg")


def test_open_sea_inside_a_coastline_chart_is_fine(tmp_path: Path, sample: Path) -> None:
    # A small area in open water in the middle of the chart's extent: no
    # feature near it, all water, and no "no overlap" error.
    sq = tmp_path / "open.geojson"
    lon, lat = 121.60, 38.80
    g = box(lon, lat, lon + 0.005, lat + 0.004)
    sq.write_text('{"type":"FeatureCollection","features":[{"type":"Feature","properties":{},"geometry":%s}]}' % shapely.to_geojson(g))
    s = load(sq, sample / "dalian/dalian_bay_gshhs_f_land.shp").world.stats()
    assert s.land_m2 == 0.0 and s.water_m2 == pytest.approx(s.area_m2, rel=0.01)


def test_two_charts_combine_as_a_union_of_obstacles(sample: Path) -> None:
    d = sample / "dalian"
    area = d / "dalian_bay_search.geojson"
    one = load(area, d / "dalian_bay_gshhs_f_land.shp").world
    tif = load(area, d / "dalian_gshhs_f_landwater_utm51n_20m.tif", raster=RasterOptions(water_values=(1,))).world
    both = load(area, d / "dalian_bay_gshhs_f_land.shp", d / "dalian_gshhs_f_landwater_utm51n_20m.tif",
                raster=RasterOptions(water_values=(1,))).world
    assert np.array_equal(both.free, one.free & tif.free)


def test_a_full_raster_sheet_is_read_over_the_window_and_agrees_with_the_enc(sample: Path) -> None:
    # NOAA 19350 is a 215 Mpx sheet georeferenced by GCPs only: read over the
    # grid's window, decimated to what 10 m cells need; the ENC of the same
    # water (US4HA23M) is the truth.
    kap = data_path("rnc/noaa_19350/19350_1.KAP")
    enc = data_path("enc/US4HA23M/US4HA23M.000")
    area = str(sample / "areas/maalaea_bay_area.geojson")
    grid = GridParams(resolution_m=10.0)
    rnc = load_world(WorldRequest(area=area, charts=(str(kap),), grid=grid))
    ref = load_world(WorldRequest(area=area, charts=(str(enc),), grid=grid, crs=rnc.crs.to_string()))
    chart = rnc.charts[0]
    assert isinstance(chart, RasterChart)
    # Far fewer pixels than the sheet, still at least 3 a cell side.
    assert chart.classes.size < 0.1 * 12948 * 16596
    assert 10.0 / chart.pixel_size_m >= 3.0
    reach, ref_reach = rnc.world.water_cells[1], ref.world.water_cells[1]
    assert abs(reach - ref_reach) / ref_reach < 0.05


def test_only_water_cut_off_at_the_grid_edge_can_join_beyond_it() -> None:
    from usvplan.grid.components import cut_off_at_edge

    free = np.zeros((10, 10), dtype=bool)
    free[4:6, 4:6] = True  # a pond inside the grid
    free[0:2, 7:9] = True  # water on the grid's edge
    sea = np.zeros_like(free)
    area = np.ones_like(free)
    assert cut_off_at_edge(free, sea, area) == 4
    assert cut_off_at_edge(free, free, area) == 0
    area[0, :] = False
    assert cut_off_at_edge(free, sea, area) == 2
