"""The default plan on real coastlines held out from tuning, checked against the chart's own geometry.

The worlds are in ``tests/data/worlds`` (source and licence in its README):
``cyclades``, an open archipelago, and ``turku``, an archipelago of skerries,
were drawn after the layout's constants were set and never used to set
one; ``builtin-ha-long`` (Ha Long Bay's karst islets, from
``tests/data/builtin_worlds``) was drawn later still and is planned on the
built-in coastline, as are two tidal rivers drawn at stop 27, the Dart (a
winding ria 150 to 400 m wide) and the lower Elbe (a river with islands). Each is planned as ``usvplan plan`` plans it (S =
283 m, 20 m cells, safety 20 m), and what the report says is recomputed
here from the land polygons as read from the file (for the built-in
coastline, from ``roaring-landmask``'s own copy, not the plan's cache):
clearance as a vector distance, coverage as the water inside the route's
search band. A fleet of three on held-out Åland, whose water joins only
round an island beyond the area, must reach that water in every sector; and
where a small share of the water is reached only round land beyond one side
(the skerry world, held-out Stockholm), the widened grid must reach what a
far wider one does.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import geopandas as gpd
import numpy as np
import numpy.typing as npt
import pytest
import shapely
from shapely.geometry import LineString
from shapely.geometry.base import BaseGeometry

from usvplan.io.builtin import build_cache, provider_of
from usvplan.io.inputs import LoadedWorld, WorldRequest, load_world
from usvplan.mission import Mission, MissionParams
from usvplan.params import GridParams
from usvplan.pipeline import plan_mission
from usvplan.report import mission_warnings
from usvplan.sweep import SweepParams

WORLDS = Path(__file__).resolve().parent / "data" / "worlds"
BUILTIN = Path(__file__).resolve().parent / "data" / "builtin_worlds"
S = 283.0
SAFETY = 20.0

#: Issue 9's bound on route length over A/S for each world's kind.
BOUND = {"cyclades": 1.15, "turku": 1.9, "builtin-ha-long": 1.15, "builtin-dart": 1.15, "builtin-lower-elbe": 1.15}
#: Where the plan is over that bound today (A/S ratio measured at stop 31): the test is then an
#: expected failure, strict, so that it says so when the bound is met.
OVER_BOUND = {"builtin-ha-long": 1.32, "builtin-dart": 1.57, "builtin-lower-elbe": 1.34}


def _area_and_chart(name: str) -> tuple[Path, str]:
    if name.startswith("builtin-"):
        return BUILTIN / f"{name.removeprefix('builtin-')}.geojson", "builtin:gshhg"
    return WORLDS / name / "area.geojson", str(WORLDS / name / "land.gpkg")


@pytest.fixture(scope="module")
def gshhg_land() -> tuple[npt.NDArray[np.object_], shapely.STRtree]:
    """``roaring-landmask``'s own GSHHG polygons and their index, read once for the module (4 to 5 s)."""
    pytest.importorskip("roaring_landmask")
    from roaring_landmask import LandmaskProvider, Shapes

    parts = shapely.get_parts(shapely.from_wkb(Shapes.wkb(LandmaskProvider.Gshhg)))
    return parts, shapely.STRtree(parts)


def _land(name: str, loaded: LoadedWorld, request: pytest.FixtureRequest) -> BaseGeometry:
    """The land as its source has it, in the plan's CRS: not the grid world's copy."""
    if not name.startswith("builtin-"):
        return shapely.union_all(gpd.read_file(WORLDS / name / "land.gpkg").to_crs(loaded.crs).geometry.values)
    parts, tree = request.getfixturevalue("gshhg_land")
    x0, y0, x1, y1 = gpd.read_file(_area_and_chart(name)[0]).total_bounds
    # Clipped well beyond the grid (0.1 degree): the continents are single polygons of millions of vertices.
    clip = shapely.box(x0 - 0.1, y0 - 0.1, x1 + 0.1, y1 + 0.1)
    near = shapely.intersection(parts[tree.query(clip)], clip)
    return shapely.union_all(gpd.GeoSeries(near, crs="EPSG:4326").to_crs(loaded.crs).values)


@dataclass(frozen=True)
class Planned:
    name: str
    loaded: LoadedWorld
    mission: Mission
    land: BaseGeometry


@pytest.fixture(scope="module")
def builtin_cache(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    """The built-in coastline's cache, built for this module in a folder of its own (never the user's)."""
    folder = tmp_path_factory.mktemp("coastline-cache")
    old = os.environ.get("USVPLAN_CACHE_DIR")
    os.environ["USVPLAN_CACHE_DIR"] = str(folder)
    try:
        build_cache(provider_of("builtin:gshhg"))
        yield folder
    finally:
        if old is None:
            os.environ.pop("USVPLAN_CACHE_DIR", None)
        else:
            os.environ["USVPLAN_CACHE_DIR"] = old


@pytest.fixture(scope="module", params=sorted(BOUND))
def planned(request: pytest.FixtureRequest) -> Planned:
    name = request.param
    if name.startswith("builtin-"):
        request.getfixturevalue("builtin_cache")
    area, chart = _area_and_chart(name)
    loaded = load_world(WorldRequest(area=str(area), charts=(chart,), grid=GridParams(20.0, 220.0), safety_m=SAFETY))
    mission = plan_mission(loaded.world, loaded.area_local, MissionParams(sweep=SweepParams(spacing_m=S)))
    return Planned(name, loaded, mission, _land(name, loaded, request))


def test_the_route_keeps_the_safety_distance_from_the_files_land(planned: Planned) -> None:
    route = LineString(planned.mission.route)
    clearance = route.distance(planned.land)
    assert clearance >= SAFETY - 1e-6
    # The report's figure is this distance.
    assert planned.mission.metrics.clearance.min_m == pytest.approx(clearance, abs=0.5)


def test_the_chart_is_planned_round_not_met(planned: Planned) -> None:
    assert planned.mission.plan.layout == "cells"
    assert planned.mission.metrics.hit_points == 0


def test_the_water_inside_the_search_band_is_what_the_report_says(planned: Planned) -> None:
    m = planned.mission
    water = planned.loaded.area_local.difference(planned.land)
    band = LineString(m.route).buffer(S / 2.0, quad_segs=8)
    covered = water.intersection(band).area
    # The measure: 99 % of the water the vehicle can search (the rest, up channels narrower
    # than twice the safety distance, is reported as out of reach), and 97 % of all the area's water.
    assert covered >= 0.99 * m.coverage.reachable_water_m2
    assert m.coverage.reachable_water_m2 >= 0.97 * water.area
    # The grid's count of the searched water and the vector's agree, to half a percent of the water.
    assert covered == pytest.approx(m.coverage.covered_m2, abs=0.005 * water.area)


def test_the_route_is_within_the_bound_for_its_kind(planned: Planned, request: pytest.FixtureRequest) -> None:
    if planned.name in OVER_BOUND:
        request.applymarker(pytest.mark.xfail(strict=True, reason=f"{OVER_BOUND[planned.name]} A/S, over issue 9's {BOUND[planned.name]}"))
    m = planned.mission
    lower = m.coverage.reachable_water_m2 / S
    # The reachable water is the area's water: nothing called unreachable here.
    water = planned.loaded.area_local.difference(planned.land).area
    assert m.coverage.reachable_water_m2 == pytest.approx(water, rel=0.01)
    assert lower * 0.98 <= m.metrics.length_m <= BOUND[planned.name] * lower


def test_the_tight_stretches_as_sailed_are_measured_on_the_files_land(planned: Planned) -> None:
    m = planned.mission
    sc = m.sailed
    assert sc is not None and len(sc.sailed.tracks) == len(sc.clearances) > 0
    # Each track's clearance is its vector distance to the land as the file has it.
    for track, c in zip(sc.sailed.tracks, sc.clearances):
        assert c.min_m == pytest.approx(LineString(track).distance(planned.land), abs=0.5)
    # Every track stays within a turning diameter and a little of the route.
    assert 0.0 < sc.sailed.max_deviation_m <= 2.5 * m.turn_radius_m
    warned = any("tight stretch" in w for w in mission_warnings(m))
    assert warned == (sc.nearer_than(SAFETY) > 0)


def test_a_fleet_reaches_the_water_that_joins_only_round_an_island_beyond_the_area(
    builtin_cache: Path, tmp_path: Path, request: pytest.FixtureRequest
) -> None:
    # Held-out Åland (stop 26): the area's water is in two systems that join only round an island
    # 9 km east of it. Each vehicle's sector must find that way too, or call its water unreachable.
    import json

    from usvplan.cli import main

    area = BUILTIN / "aland.geojson"
    out = tmp_path / "fleet"
    args = ["plan", str(area), "--chart", "builtin:gshhg", "-r", "40", "--spacing", str(S), "--vehicles", "3", "--no-map", "--out", str(out)]
    assert main(args) == 0
    fleet = json.loads((out / "report.json").read_text())["fleet"]
    loaded = load_world(WorldRequest(area=str(area), charts=("builtin:gshhg",), grid=GridParams(40.0, 220.0), safety_m=SAFETY))
    water = loaded.area_local.difference(_land("builtin-aland", loaded, request)).area
    # All but what lies up channels too narrow for the vehicle at 40 m cells (1.1 % in the single plan).
    assert fleet["union_water_km2"] * 1e6 >= 0.97 * water
    assert fleet["union_water_km2"] * 1e6 == pytest.approx(loaded.world.stats().reachable_water_m2, rel=0.02)
    assert fleet["union_coverage_pct"] >= 99.0


@pytest.mark.parametrize("name", ["skerry", "builtin-stockholm-inner"])
def test_the_widened_grid_reaches_what_a_far_wider_one_does(name: str, request: pytest.FixtureRequest) -> None:
    # Each leaves 0.1 to 0.15 km2 of its safe water out of reach on the default grid, less than
    # 1 % of it, that the vehicle reaches round land beyond one side. The widened grid, cut back
    # to the sides it needs, must let the vehicle reach as much as a grid 5 km wider on every side.
    if name.startswith("builtin-"):
        request.getfixturevalue("builtin_cache")
    area, chart = _area_and_chart(name)
    req = WorldRequest(area=str(area), charts=(chart,), grid=GridParams(20.0, 220.0), safety_m=SAFETY)
    far = load_world(dataclasses.replace(req, grid=GridParams(20.0, 5220.0)), widen=False).world
    as_given = load_world(req, widen=False).world
    loaded = load_world(req)
    reached = int(np.count_nonzero(loaded.world.navigable_in_area))
    cell = loaded.spec.cell_area_m2
    assert (reached - np.count_nonzero(as_given.navigable_in_area)) * cell > 50_000.0
    assert reached == pytest.approx(np.count_nonzero(far.navigable_in_area), abs=2)
    assert loaded.spec.cells < 0.5 * far.spec.cells
    # The widened world is a crop of the one its sides were cut back from: it must be the world built
    # on its grid from the files, cell for cell.
    west, south, east, north = loaded.spec.bounds
    minx, miny, maxx, maxy = loaded.area_local.bounds
    widen = (minx - west - 220.0, miny - south - 220.0, east - maxx - 220.0, north - maxy - 220.0)
    built = load_world(dataclasses.replace(req, grid=dataclasses.replace(req.grid, widen_m=widen)), widen=False)
    assert built.spec == loaded.spec
    for mask in ("free", "nodata", "area_mask", "sea", "safe", "navigable"):
        assert np.array_equal(getattr(built.world, mask), getattr(loaded.world, mask)), mask


def test_no_gap_point_is_visited_where_the_vehicle_would_turn_back_on_the_spot(request: pytest.FixtureRequest) -> None:
    """Where it was found (stop 28): a gap point at the end of a spur of water a cell wide on held-out Penobscot, where
    the route turned back on the spot and a vehicle of the radius sailed 1.5 m from the land, is left out."""
    name = "builtin-penobscot"
    request.getfixturevalue("builtin_cache")
    area, chart = _area_and_chart(name)
    loaded = load_world(WorldRequest(area=str(area), charts=(chart,), grid=GridParams(20.0, 220.0), safety_m=SAFETY))
    m = plan_mission(loaded.world, loaded.area_local, MissionParams(sweep=SweepParams(spacing_m=S)))
    assert m.smoothing is not None and m.smoothing.turned_back == 0 and not m.smoothing.turned_back_at
    land = _land(name, loaded, request)
    sc = m.sailed
    assert sc is not None and len(sc.sailed.tracks) > 0
    # Each tight stretch, as a vehicle of the radius sails it, keeps the safety distance from the file's land.
    assert min(LineString(track).distance(land) for track in sc.sailed.tracks) >= SAFETY - 0.5
    assert m.coverage.percent >= 99.0
