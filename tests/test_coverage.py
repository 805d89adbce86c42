"""Coverage: measured on a world worked out by hand, against a vector recomputation, and the goal."""

from __future__ import annotations

import json
import math
from pathlib import Path

import geopandas as gpd
import numpy as np
import pytest
import shapely
from pyproj import Transformer
from scipy import ndimage
from shapely.geometry import LineString, box

from usvplan.cli import main
from usvplan.coverage import (
    EXACT,
    ROUGH,
    Coverage,
    CoverageMeter,
    band_counts,
    bands,
    box_of,
    measure,
    pod_inverse_cube,
    pod_random,
    searched_mask,
)
from usvplan.io.inputs import WorldRequest, load_world
from usvplan.params import ChartOptions, EncOptions, GridParams
from usvplan.pipeline import MissionParams, plan_mission
from usvplan.sensor import SensorParams
from usvplan.sweep import SweepParams
from usvplan.world import GridWorld

from .conftest import data_path


def test_coverage_of_a_rectangle_with_an_island_by_hand(tiny_world) -> None:  # type: ignore[no-untyped-def]
    # 1000 x 600 m of water, a 100 x 100 m island in the middle; one route
    # along y = 300 beyond both ends; footprint D/2 = 150 m (D = 300 m).
    island = box(450, 250, 550, 350)
    w = tiny_world(area=box(0, 0, 1000, 600), obstacles=[island], resolution=1.0, margin=200.0, safety=0.0)
    route = np.array([[-150.0, 300.0], [1150.0, 300.0]])
    cov = measure(w, route, spacing_m=300.0, sensor_range_m=300.0 / math.sqrt(2.0))
    water = 1000 * 600 - 100 * 100
    covered = 1000 * 300 - 100 * 100  # the band y 150..450, less the island inside it
    assert cov.reachable_water_m2 == pytest.approx(water)
    assert cov.covered_m2 == pytest.approx(covered)
    assert cov.percent == pytest.approx(100.0 * covered / water, abs=0.1)
    assert cov.missed_m2 == pytest.approx(water - covered)
    # Two missed strips (north and south of the band), both drawn.
    assert cov.missed_count == 2 and len(cov.missed_areas) == 2
    assert sum(p.area for p in cov.missed_areas) == pytest.approx(water - covered)
    # The disk footprint (R) reaches 212 m either side.
    disk = measure(w, route, spacing_m=300.0, sensor_range_m=300.0 / math.sqrt(2.0), footprint="disk")
    r = 300.0 / math.sqrt(2.0)
    assert disk.covered_m2 == pytest.approx(1000 * 2 * r - 100 * 100, rel=0.002)


def _as_if_fresh(cov: Coverage, world: GridWorld, searched: np.ndarray, limit_m2: float) -> None:
    """``cov`` is what labelling ``searched`` afresh over the whole grid gives."""
    cell = world.spec.cell_area_m2
    missed = world.searchable & ~searched
    assert (cov.missed == missed).all() and (cov.covered == (world.searchable & searched)).all()
    assert cov.missed_m2 == missed.sum() * cell
    labels, n = ndimage.label(missed, structure=np.ones((3, 3), dtype=bool))
    sizes = np.bincount(labels.ravel(), minlength=n + 1)[1:]
    assert cov.missed_count_all == n
    assert cov.missed_largest_m2 == (sizes.max() * cell if n else 0.0)
    boxes = ndimage.find_objects(labels)
    big = [k for k in range(1, n + 1) if sizes[k - 1] * cell >= limit_m2]
    assert [(p.rows, p.cols) for p in cov.patches] == [boxes[k - 1] for k in big]
    assert all((p.mask == (labels[boxes[k - 1]] == k)).all() for p, k in zip(cov.patches, big, strict=True))
    assert len(cov.missed_areas) == cov.missed_count == len(big)


def test_adding_legs_splits_patches_as_a_fresh_measure_would(tiny_world) -> None:  # type: ignore[no-untyped-def]
    # The band along y = 300 leaves a north and a south strip; the second
    # leg (from where the first ends) cuts across both, splitting them.
    w = tiny_world(area=box(0, 0, 1000, 600), obstacles=[box(450, 250, 550, 350)], resolution=2.0, margin=200.0, safety=0.0)
    first = np.array([[-150.0, 300.0], [1150.0, 300.0]])
    more = np.array([[1150.0, 300.0], [300.0, 700.0], [300.0, -100.0], [800.0, -100.0], [800.0, 50.0]])
    meter = CoverageMeter(w, spacing_m=300.0, sensor_range_m=300.0 / math.sqrt(2.0), min_missed_m2=100.0)
    before = meter.add(first)
    assert before.missed_count_all == 2
    after = meter.add(more)
    _as_if_fresh(after, w, searched_mask(w, first, 150.0) | searched_mask(w, more, 150.0), 100.0)
    assert after.missed_count_all >= 4 and after.covered_m2 > before.covered_m2
    # What was handed out before is left as it was.
    _as_if_fresh(before, w, searched_mask(w, first, 150.0), 100.0)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_adding_legs_agrees_with_a_fresh_measure_on_random_worlds(tiny_world, seed: int) -> None:  # type: ignore[no-untyped-def]
    rng = np.random.default_rng(seed)
    corners = rng.uniform(0, 800, (12, 2))
    sides = rng.uniform(20, 150, (12, 2))
    islands = [box(x, y, x + dx, y + dy) for (x, y), (dx, dy) in zip(corners, sides, strict=True)]
    w = tiny_world(area=box(0, 0, 1000, 800), obstacles=islands, resolution=4.0, margin=100.0, safety=0.0)
    meter = CoverageMeter(w, spacing_m=120.0, sensor_range_m=60.0 * math.sqrt(2.0), min_missed_m2=400.0)  # W = S = 120 m
    searched = np.zeros(w.spec.shape, dtype=bool)
    at = rng.uniform(-50, 1050, 2)
    for _ in range(4):
        leg = np.vstack([at, rng.uniform(-50, 1050, (int(rng.integers(1, 5)), 2))])
        at = leg[-1]
        got = meter.add(leg)
        searched |= searched_mask(w, leg, 60.0)
        _as_if_fresh(got, w, searched, 400.0)


@pytest.mark.parametrize("radius", [141.4, 60.0])
def test_the_band_round_a_curved_route_is_burned_to_within_its_thinning(tiny_world, radius: float) -> None:  # type: ignore[no-untyped-def]
    """Cell centres within the radius of a route of U-turns (many points on arcs) are searched, the others not, but within
    the thinning's tolerance of the band's edge."""
    w = tiny_world(area=box(0.0, 0.0, 1000.0, 600.0), obstacles=[], resolution=10.0, margin=200.0)
    arc = [(700.0 + 17.7 * math.sin(a), 300.0 + 17.7 * math.cos(a)) for a in np.radians(np.arange(0.0, 181.0, 7.5))]
    route = np.array([(100.0, 317.7), *arc, (100.0, 282.3), (60.0, 250.0), *[(x - 600.0, y - 200.0) for x, y in arc[::-1]]])
    rows, cols = np.indices(w.spec.shape)
    x, y = w.spec.xy(rows.ravel(), cols.ravel())
    d = shapely.distance(shapely.points(x, y), LineString(route)).reshape(w.spec.shape)
    for precision in (EXACT, ROUGH):
        got = searched_mask(w, route, radius, precision)
        # The thinning's tolerance, and the buffer's polygon inside its true circles at the turns and the ends.
        slack = precision.thin_cells * w.spec.resolution + radius * (1.0 - math.cos(math.pi / (4 * precision.quad_segs)))
        assert np.array_equal(got[np.abs(d - radius) > slack], (d <= radius)[np.abs(d - radius) > slack])
    # The exact band misses fewer of the cells within the radius than the rough one.
    exact, rough = searched_mask(w, route, radius, EXACT), searched_mask(w, route, radius, ROUGH)
    assert np.count_nonzero((d <= radius) & ~exact) < np.count_nonzero((d <= radius) & ~rough)


def test_iamsar_figures() -> None:
    assert pod_inverse_cube(1.0) == pytest.approx(math.erf(math.sqrt(math.pi) / 2.0))
    assert pod_inverse_cube(1.0) == pytest.approx(0.7899, abs=1e-4)
    assert pod_random(1.0) == pytest.approx(1.0 - math.exp(-1.0))
    assert pod_inverse_cube(2.0) > pod_random(2.0) > pod_random(0.5)


def test_report_agrees_with_a_recomputation_from_the_geojson(sample: Path, tmp_path: Path) -> None:
    area = sample / "dalian/dalian_bay_search.geojson"
    chart = sample / "dalian/dalian_bay_gshhs_f.gpkg"
    assert main(["plan", str(area), "--chart", str(chart), "--spacing", "283", "--out", str(tmp_path), "-q", "--no-map"]) == 0
    rep = json.loads((tmp_path / "report.json").read_text())
    fc = json.loads((tmp_path / "route.geojson").read_text())
    (route,) = [f for f in fc["features"] if f["properties"]["kind"] == "route"]
    to_utm = Transformer.from_crs(4326, 32651, always_xy=True)
    xy = np.array([to_utm.transform(*c) for c in route["geometry"]["coordinates"]])
    area_utm = gpd.read_file(area).to_crs(32651).union_all()
    land = gpd.read_file(chart, layer="land").to_crs(32651).union_all()
    water = area_utm.difference(land)
    searched = LineString(xy).buffer(283.0 / 2.0).intersection(water)
    percent = 100.0 * searched.area / water.area
    assert rep["coverage"]["percent"] == pytest.approx(percent, abs=0.5)
    assert rep["coverage"]["reachable_water_m2"] == pytest.approx(water.area, rel=0.01)
    assert rep["coverage"]["iamsar"]["coverage_factor"] == pytest.approx(200 * math.sqrt(2) / 283.0, rel=1e-3)


SAMPLE_WORLDS = [
    ("dalian/dalian_bay_search.geojson", "dalian/dalian_bay_gshhs_f.gpkg", 10.0, 20.0, 200.0, ChartOptions()),
    ("dalian/dalian_paper_area.geojson", "dalian/dalian_bay_gshhs_f.gpkg", 10.0, 20.0, 200.0, ChartOptions()),
    ("dalian/dalian_search_box.geojson", "dalian/dalian_gshhs_f_land.geojson", 10.0, 20.0, 200.0, ChartOptions()),
    ("areas/annapolis_search.geojson", "enc/US5MD1MC/US5MD1MC.000", 10.0, 20.0, 200.0, ChartOptions(enc=EncOptions(min_depth_m=0.5))),
    ("areas/manele_bay_water.geojson", "rnc/noaa_19347/19347_2.KAP", 2.0, 5.0, 50.0, ChartOptions()),
    ("areas/kaumalapau_harbor_water.geojson", "rnc/noaa_19351/19351_2.KAP", 2.0, 5.0, 50.0, ChartOptions()),
]


@pytest.mark.parametrize(("area", "chart", "res", "safety", "sensor", "opts"), SAMPLE_WORLDS)
def test_improved_planner_covers_99_percent_of_every_sample_world(
    sample: Path, area: str, chart: str, res: float, safety: float, sensor: float, opts: ChartOptions
) -> None:
    lw = load_world(
        WorldRequest(area=str(sample / area), charts=(str(data_path(chart)),), chart_options=opts,
                     grid=GridParams(res, sensor + safety), safety_m=safety)
    )
    m = plan_mission(
        lw.world, lw.area_local,
        MissionParams(sweep=SweepParams(spacing_m=sensor * math.sqrt(2)), sensor=SensorParams(range_m=sensor)),
    )
    assert m.coverage.percent >= 99.0
    if m.fill.before is not None:
        assert m.coverage.percent >= m.fill.before.percent


def test_gap_filling_searches_what_the_pattern_missed(sample: Path) -> None:
    lw = load_world(
        WorldRequest(area=str(sample / "areas/annapolis_search.geojson"), charts=(str(data_path("enc/US5MD1MC/US5MD1MC.000")),),
                     chart_options=ChartOptions(enc=EncOptions(min_depth_m=0.5)), grid=GridParams(10, 220))
    )
    # Whole-area lanes: what the avoider's bypasses leave is filled after the simulation.
    params = MissionParams(sweep=SweepParams(spacing_m=283.0, layout="lanes"))
    filled = plan_mission(lw.world, lw.area_local, params)
    plain = plan_mission(lw.world, lw.area_local, MissionParams(sweep=SweepParams(spacing_m=283.0, layout="lanes"), fill=False))
    assert plain.coverage.percent < 99.0 < filled.coverage.percent
    assert filled.fill.before is not None
    assert filled.fill.before.percent == pytest.approx(plain.coverage.percent)
    assert len(filled.fill.points) > 0
    assert filled.metrics.length_m > plain.metrics.length_m


@pytest.mark.parametrize("seed", range(6))
def test_band_counts_are_the_routes_searched_cells_counted(tiny_world, seed: int) -> None:  # type: ignore[no-untyped-def]
    """Each route's band burns the cells :func:`searched_mask` finds for it; the counts add them up, in any box."""
    w = tiny_world(area=box(0, 0, 600, 400), resolution=10.0)
    rng = np.random.default_rng(seed)
    routes = [np.cumsum(rng.uniform(-150, 150, size=(int(rng.integers(1, 6)), 2)), axis=0) + (300.0, 200.0) for _ in range(5)]
    drawn = bands(w, routes, 60.0, ROUGH)
    alone = [band_counts(w, [g]) for g in drawn]
    for route, one in zip(routes, alone):
        np.testing.assert_array_equal(one > 0, searched_mask(w, route, 60.0, ROUGH))
    total = band_counts(w, drawn)
    np.testing.assert_array_equal(total, np.sum(alone, axis=0))
    assert total.max() >= 2
    # In a box of the grid, and weighted, the same sums.
    part = box_of(w, drawn[:2])
    np.testing.assert_array_equal(band_counts(w, drawn[:2], part, [1, 4]), alone[0][part] + 4 * alone[1][part])
