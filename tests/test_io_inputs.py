"""Loading a world: the grid widened where the area's water joins its sea only beyond it."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
import shapely
from pyproj import Transformer
from shapely.geometry import box, mapping
from shapely.geometry.base import BaseGeometry

from usvplan.io.inputs import (
    LAND_SHARE,
    LoadedWorld,
    WorldRequest,
    load_world,
    world_warnings,
)
from usvplan.params import GridParams

X0, Y0 = 500_000.0, 4_300_000.0
AREA = box(X0, Y0, X0 + 4000.0, Y0 + 3000.0)
# A wall from far north down into the area, and one from beyond its west side to the first:
# the north-west of the area joins the rest only round the west wall's end, 600 m west of the area.
WALLS = [
    box(X0 + 1900.0, Y0 + 1500.0, X0 + 2100.0, Y0 + 23_000.0),
    box(X0 - 600.0, Y0 + 1400.0, X0 + 2100.0, Y0 + 1600.0),
    # An islet far to the west, so that the west wall's end is not the chart's clip edge.
    box(X0 - 3000.0, Y0 - 200.0, X0 - 2900.0, Y0 - 100.0),
]


def _write(path: Path, geoms: list[BaseGeometry]) -> str:
    """The geometries (UTM 51N metres) as a GeoJSON file in longitude and latitude."""
    to_ll = Transformer.from_crs("EPSG:32651", "EPSG:4326", always_xy=True)
    def lonlat(c: np.ndarray) -> np.ndarray:  # type: ignore[type-arg]
        return np.column_stack(to_ll.transform(c[:, 0], c[:, 1]))

    feats = [{"type": "Feature", "properties": {}, "geometry": mapping(shapely.transform(g.segmentize(100.0), lonlat))} for g in geoms]
    path.write_text(json.dumps({"type": "FeatureCollection", "features": feats}))
    return str(path)


def _request(tmp_path: Path, walls: list[BaseGeometry] = WALLS, max_cells: int = GridParams().max_cells) -> WorldRequest:
    """The area with ``walls`` as the chart's land, at 20 m cells, a margin of 250 m and a safety distance of 5 m."""
    area = _write(tmp_path / "area.geojson", [AREA])
    land = _write(tmp_path / "land.geojson", walls)
    return WorldRequest(area=area, charts=(land,), grid=GridParams(resolution_m=20.0, margin_m=250.0, max_cells=max_cells), safety_m=5.0)


def _margins(loaded: LoadedWorld) -> tuple[float, float, float, float]:
    """How far the grid reaches beyond the area on the west, south, east and north, metres."""
    west, south, east, north = loaded.spec.bounds
    minx, miny, maxx, maxy = loaded.area_local.bounds
    return minx - west, miny - south, east - maxx, north - maxy


def _reach_share(loaded: LoadedWorld) -> float:
    water, reach = loaded.world.water_cells
    return reach / water


def test_the_grid_is_widened_on_the_one_side_where_the_water_joins(tmp_path: Path) -> None:
    # Every side widened by 1 km would exceed the budget; the west side alone fits.
    req = _request(tmp_path, max_cells=50_000)
    assert _reach_share(load_world(req, widen=False)) < 0.85
    loaded = load_world(req)
    assert _reach_share(loaded) >= 0.99
    assert loaded.spec.cells <= 50_000
    west, *others = _margins(loaded)
    assert west >= 1000.0 - 20.0
    assert others == pytest.approx([250.0] * 3, abs=20.0)
    assert any("on the west" in n for n in loaded.notes)


def test_a_grid_widened_on_every_side_is_brought_back_where_the_way_round_does_not_need_it(tmp_path: Path) -> None:
    # The budget allows 1 km on every side, which is tried first; the way round is west alone.
    loaded = load_world(_request(tmp_path, max_cells=200_000))
    assert _reach_share(loaded) >= 0.99
    assert _margins(loaded) == pytest.approx([1000.0, 250.0, 250.0, 250.0], abs=20.0)
    assert any("margin widened to 1000 m on the west:" in n for n in loaded.notes)


def test_a_second_bay_joining_farther_out_widens_the_grid_again_on_its_side(tmp_path: Path) -> None:
    # The north-west joins the south round the west wall's end, 600 m west of the area; the
    # north-east only round an east wall's end, 3 km east of it. 1 km everywhere fits the budget
    # and joins the first; 2.5 and 5 km fit only one side at a time, and 5 km on the east joins the second.
    walls = [*WALLS, box(X0 + 1900.0, Y0 + 1400.0, X0 + 7000.0, Y0 + 1600.0), box(X0 + 9000.0, Y0 - 200.0, X0 + 9100.0, Y0 - 100.0)]
    req = _request(tmp_path, walls, max_cells=150_000)
    assert _reach_share(load_world(req, widen=False)) < 0.6
    loaded = load_world(req)
    assert _reach_share(loaded) >= 0.99
    assert loaded.spec.cells <= 150_000
    assert _margins(loaded) == pytest.approx([1000.0, 250.0, 5000.0, 250.0], abs=20.0)
    assert any("margin widened to 5000 m on the east, and to 1000 m on the west:" in n for n in loaded.notes)


def test_a_small_bay_cut_off_is_looked_for_beyond_the_grid_above_the_floor(tmp_path: Path) -> None:
    # A bay of 6.7 ha in the area's north-east, walled but for a channel north past the grid's edge
    # whose walls end 600 m north of the area: less than 1 % of the area's 12 km2 of water, more
    # than the 5 ha floor. Round the walls' ends it joins the rest; only the north needs widening.
    walls = [
        box(X0 + 2960.0, Y0 + 2660.0, X0 + 3020.0, Y0 + 3600.0),
        box(X0 + 3260.0, Y0 + 2660.0, X0 + 3320.0, Y0 + 3600.0),
        box(X0 + 2960.0, Y0 + 2660.0, X0 + 3320.0, Y0 + 2720.0),
        # Islets far off, so that no wall ends at the chart's edge (carried on beyond it as an extract's).
        box(X0 - 3000.0, Y0 - 200.0, X0 - 2900.0, Y0 - 100.0),
        box(X0 + 100.0, Y0 + 9000.0, X0 + 200.0, Y0 + 9100.0),
    ]
    req = _request(tmp_path, walls)
    as_given = load_world(req, widen=False)
    water, reach = as_given.world.water_cells
    cut_m2 = (water - reach) * as_given.spec.cell_area_m2
    assert 50_000.0 < cut_m2 < 0.01 * water * as_given.spec.cell_area_m2
    loaded = load_world(req)
    assert _reach_share(loaded) == 1.0
    assert _margins(loaded) == pytest.approx([250.0, 250.0, 250.0, 1000.0], abs=20.0)
    assert any("margin widened to 1000 m on the north:" in n for n in loaded.notes)


def test_a_part_whose_water_joins_beyond_every_margin_takes_the_whole_areas_grid(tmp_path: Path) -> None:
    # As the first world, but the west wall reaches 12 km west of the area, beyond the widest margin
    # (10 km): a part of a larger area (a vehicle's sector) may still widen to that area's grid.
    walls = [WALLS[0], box(X0 - 12_000.0, Y0 + 1400.0, X0 + 2100.0, Y0 + 1600.0), box(X0 - 14_000.0, Y0 - 200.0, X0 - 13_900.0, Y0 - 100.0)]
    req = _request(tmp_path, walls)
    assert _reach_share(load_world(req)) < 0.85
    outer = (X0 - 13_000.0, Y0 - 250.0, X0 + 4250.0, Y0 + 3250.0)
    loaded = load_world(dataclasses.replace(req, part=True, outer_bounds=outer))
    assert _reach_share(loaded) >= 0.99
    assert loaded.spec.bounds == pytest.approx(outer, abs=20.0)
    assert any("widened to the whole area's grid:" in n for n in loaded.notes)


def test_water_the_vehicle_reaches_only_round_a_headland_beyond_the_grid_widens_it(tmp_path: Path) -> None:
    # As the first world, with a gap of 40 m in the west wall inside the area: the water there is
    # one (two free cells wide), but no cell of the gap keeps the safety distance, so the vehicle
    # reaches the north-west only round the wall's end, 600 m west of the area.
    walls = [WALLS[0], box(X0 - 600.0, Y0 + 1400.0, X0 + 1000.0, Y0 + 1600.0), box(X0 + 1040.0, Y0 + 1400.0, X0 + 2100.0, Y0 + 1600.0), WALLS[2]]
    req = _request(tmp_path, walls)
    as_given = load_world(req, widen=False)
    assert _reach_share(as_given) == 1.0
    narrow = as_given.world
    safe = int(np.count_nonzero(narrow.safe & narrow.area_mask))
    assert np.count_nonzero(narrow.navigable_in_area) < 0.8 * safe
    loaded = load_world(req)
    wide = loaded.world
    assert np.count_nonzero(wide.navigable_in_area) >= 0.99 * np.count_nonzero(wide.safe & wide.area_mask)
    assert _margins(loaded) == pytest.approx([1000.0, 250.0, 250.0, 250.0], abs=20.0)
    assert any("margin widened to 1000 m on the west:" in n for n in loaded.notes)


def test_a_channel_too_narrow_for_the_trial_grid_is_tried_at_the_asked_resolution(tmp_path: Path) -> None:
    # The north-west of the first world closed in by land beyond the area, but for a channel 15 m
    # wide north to the grid's edge and on: it holds a column of the 20 m cells' centres and none of
    # the 40 m trial grid's, where the water would look cut off inside the grid (a lagoon). Round the
    # land's west end, 1.5 km west of the area, it joins the rest.
    north = [box(X0 - 1500.0, Y0 + 3010.0, X0 + 1025.0, Y0 + 3600.0), box(X0 + 1040.0, Y0 + 3010.0, X0 + 1900.0, Y0 + 3600.0)]
    walls = [*WALLS, *north, box(X0 - 1500.0, Y0 + 1600.0, X0 - 10.0, Y0 + 3600.0)]
    req = _request(tmp_path, walls)
    assert _reach_share(load_world(req, widen=False)) < 0.85
    loaded = load_world(req)
    assert _reach_share(loaded) >= 0.99
    # North past the land's north side (600 m out), then west round its end.
    assert _margins(loaded) == pytest.approx([2500.0, 250.0, 250.0, 1000.0], abs=20.0)
    assert any("margin widened to 2500 m on the west, and to 1000 m on the north:" in n for n in loaded.notes)


@pytest.mark.parametrize("land_share, questioned", [(0.6, False), (0.9, False), (0.97, True)])
def test_an_area_is_questioned_as_on_land_only_when_land_is_most_of_it(tmp_path: Path, land_share: float, questioned: bool) -> None:
    # Land over the area's west part: 60 % is a box drawn round a coast, 90 % one round a river,
    # 97 % more like the files swapped.
    land = box(X0 - 1000.0, Y0 - 1000.0, X0 + 4000.0 * land_share, Y0 + 4000.0)
    req = _request(tmp_path, [land])
    said = [w for w in world_warnings(load_world(req)) if "right way round" in w]
    assert bool(said) == questioned
    if said:
        assert said[0].startswith(f"{100 * land_share:.0f} % of the search area is land")


def test_a_fleets_sector_mostly_on_land_is_not_asked_but_an_area_mostly_on_land_is(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from usvplan.cli import main

    # Land over all of the area but a block of water in its north-west corner, 93 % of it: not asked
    # of the whole area; the two sectors split that water across it, and the eastern one is over
    # 95 % land. Islets far off put the whole area within the chart's extent.
    land = [box(X0 - 1000.0, Y0 - 1000.0, X0 + 5000.0, Y0 + 2400.0), box(X0 + 1400.0, Y0 + 2400.0, X0 + 5000.0, Y0 + 4000.0),
            box(X0 + 6000.0, Y0 + 6000.0, X0 + 6100.0, Y0 + 6100.0)]
    area, chart = _write(tmp_path / "area.geojson", [AREA]), _write(tmp_path / "land.geojson", land)
    args = ["plan", area, "--chart", chart, "--spacing", "200", "--resolution", "20", "--vehicles", "2", "--no-map"]
    assert main([*args, "--out", str(tmp_path / "fleet")]) == 0
    report = json.loads((tmp_path / "fleet" / "report.json").read_text())
    lands = [json.loads((tmp_path / "fleet" / v / "report.json").read_text())["grid"]["land_m2"] for v in ("usv1", "usv2")]
    areas = [json.loads((tmp_path / "fleet" / v / "report.json").read_text())["grid"]["area_m2"] for v in ("usv1", "usv2")]
    assert AREA.difference(shapely.union_all(land)).area > (1.0 - LAND_SHARE) * AREA.area
    assert max(la / a for la, a in zip(lands, areas)) > LAND_SHARE
    assert not [w for w in report["warnings"] if "right way round" in w]
    assert "right way round" not in capsys.readouterr().err
    # An area 98.5 % land (water in a block 600 m by 300 m in its north-west corner): the fleet asks once, of the whole area.
    most = _write(tmp_path / "most.geojson", [box(X0 - 1000.0, Y0 - 1000.0, X0 + 5000.0, Y0 + 2700.0),
                                              box(X0 + 600.0, Y0 + 2700.0, X0 + 5000.0, Y0 + 4000.0), land[2]])
    code = main(["plan", area, "--chart", most, "--spacing", "200", "--resolution", "20", "--vehicles", "2", "--no-map", "--out", str(tmp_path / "most")])
    err = capsys.readouterr().err
    assert code in (0, 3), err
    asked = [line for line in err.splitlines() if "right way round" in line]
    assert len(asked) == 1 and not asked[0].startswith(("usvplan: warning: usv1", "usvplan: warning: usv2")), asked
