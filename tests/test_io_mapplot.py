"""``map.png``: the graticule, the legend of what is drawn, the figure's shape, small missed patches."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import numpy.typing as npt
import pytest
from PIL import Image
from shapely.geometry import box

from tests.conftest import SAMPLE, SHARED, WorldFactory
from usvplan.cli.options import WorldOptions
from usvplan.cli.plan import mission_params
from usvplan.coverage import MissedPatch
from usvplan.crs import WGS84, grid_bearing_of_true_north, transformer
from usvplan.io.inputs import LoadedWorld, load_world
from usvplan.io.mapplot import (
    _OUT_OF_REACH,
    DPI,
    LONG_SIDE_PX,
    TOO_NEAR_LABEL,
    MapDrawing,
    _classes,
    draw_map,
    fill_tail,
    format_dm,
    graticule_interval,
    lanes_label_every,
    map_layout,
    transit_legs,
    write_map,
)
from usvplan.mission import Mission, MissionParams
from usvplan.pipeline import plan_mission
from usvplan.sweep import SweepParams

BAY_AREA = SAMPLE / "dalian/dalian_bay_search.geojson"
BAY_CHART = SAMPLE / "dalian/dalian_bay_gshhs_f.gpkg"
ENC = SHARED / "enc/US5MD1MC/US5MD1MC.000"
MISSED_RGB = (227, 26, 28)


def plan_on(loaded: LoadedWorld, sweep: str = "cells", spacing: float | None = None, sensor_range: float = 200.0) -> Mission:
    """Plan on a loaded world as ``usvplan plan`` does (true north at the area's centroid)."""
    params = mission_params(
        spacing=spacing, angle=None, sweep=sweep, sensor_range=sensor_range, speed=6.0, turn_rate=10.0,
        planner="improved", smooth=True, fill=True, footprint="swath", sweep_width=None, turn_radius=None, seed=0,
    )
    c = loaded.area_input.lonlat().centroid
    north = grid_bearing_of_true_north(loaded.crs, c.x, c.y)
    params = dataclasses.replace(params, sweep=dataclasses.replace(params.sweep, grid_north_deg=north))
    return plan_mission(loaded.world, loaded.area_local, params)


def expected_legend(m: Mission, d: MapDrawing) -> set[str]:
    """What the legend must list, from the mission itself."""
    w = m.world
    out = {"search area", "planned lanes (numbered)", "route", "commence search point", "end", "water outside the area"}
    facts = {
        "land, obstacles": (~w.free & ~w.nodata).any(),
        "water searched": m.coverage.covered.any(),
        "water missed": m.coverage.missed.any(),
        "water cut off": (w.free & ~w.sea & ~m.coverage.covered & ~m.coverage.missed).any(),
        "water out of the vehicle's reach": (w.sea & w.area_mask & ~m.coverage.covered & ~m.coverage.missed).any(),
        "no chart": w.nodata.any(),
        "small missed patch": d.circled > 0,
        "transit": bool(transit_legs(m.plan)),
        "gap-filling leg": any(leg.kind == "fill" for leg in m.plan.legs) or bool(m.fill.points),
        "gap-filling point": bool(m.fill.points),
        "way round an obstacle": bool(m.spans),
        "obstacle met": bool(m.sim.bypasses),
        TOO_NEAR_LABEL: m.sailed is not None and not m.params.turns_on_the_spot and m.sailed.nearer_than(w.safety_m) > 0,
    }
    return out | {label for label, there in facts.items() if there}


def png(path: Path) -> npt.NDArray[np.uint8]:
    """The PNG's RGB pixels."""
    with Image.open(path) as im:
        return np.asarray(im.convert("RGB"))


def legend_inside(d: MapDrawing) -> bool:
    """Whether the legend lies wholly in the figure, clear of the map."""
    d.figure.canvas.draw()
    fb, lb, ab = d.figure.bbox, d.figure.legends[0].get_window_extent(), d.axes.get_window_extent()
    inside = fb.x0 <= lb.x0 and lb.x1 <= fb.x1 and fb.y0 <= lb.y0 and lb.y1 <= fb.y1
    return inside and not lb.overlaps(ab)


def axes_box_px(d: MapDrawing) -> tuple[int, int, int, int]:
    """The map's ``(left, top, right, bottom)`` in PNG pixels (rows from the top)."""
    h = d.figure.get_figheight() * DPI
    bb = d.axes.get_window_extent()
    return round(bb.x0), round(h - bb.y1), round(bb.x1), round(h - bb.y0)


def pixel_of(d: MapDrawing, x: float, y: float) -> tuple[int, int]:
    """``(row, col)`` in the PNG of a point in metres."""
    px, py = d.axes.transData.transform((x, y))
    return round(d.figure.get_figheight() * DPI - py), round(px)


# --- pure functions -------------------------------------------------------


@pytest.mark.parametrize(
    ("span_deg", "minutes"),
    [(0.01, 1), (0.08, 1), (8 / 60, 1), (9 / 60, 2), (0.5, 5), (2.0, 15), (4.0, 30), (10.0, 120), (50.0, 300)],
)
def test_graticule_interval_gives_three_to_eight_lines(span_deg: float, minutes: int) -> None:
    assert graticule_interval(span_deg) == minutes


def test_graticule_interval_keeps_lines_across_between_three_and_eight() -> None:
    for span_min in (20, 45, 77, 130, 333, 900, 2000):
        lines = span_min / graticule_interval(span_min / 60.0)
        assert 2.5 <= lines <= 8.0, span_min


@pytest.mark.parametrize(
    ("value", "axis", "label"),
    [
        (38 + 50 / 60, "lat", "38°50'N"),
        (121 + 32 / 60, "lon", "121°32'E"),
        (-(76 + 28 / 60), "lon", "76°28'W"),
        (-33.5, "lat", "33°30'S"),
        (5.0, "lon", "5°00'E"),
        (38.999999, "lat", "39°00'N"),
        (0.0, "lat", "0°00'"),
        (0.0, "lon", "0°00'"),
        (180.0, "lon", "180°00'"),
        (-(1 / 60), "lat", "0°01'S"),
    ],
)
def test_format_dm(value: float, axis: str, label: str) -> None:
    assert format_dm(value, axis) == label  # type: ignore[arg-type]


@pytest.mark.parametrize(("count", "every"), [(1, 1), (28, 1), (60, 1), (61, 2), (120, 2), (150, 5), (600, 10), (1000, 20)])
def test_lanes_label_every(count: int, every: int) -> None:
    assert lanes_label_every(count) == every
    assert math.ceil(count / every) <= 60


@pytest.mark.parametrize("aspect", [0.2, 0.3, 0.5, 0.8, 1.0, 1.5, 3.0, 8.0])
def test_map_layout_keeps_the_grid_shape_and_the_long_side(aspect: float) -> None:
    lay = map_layout(aspect, 12, 22)
    w, h = lay.figsize
    assert max(w, h) * DPI == pytest.approx(LONG_SIDE_PX, abs=1)
    left, bottom, aw, ah = lay.axes
    assert (aw * w) / (ah * h) == pytest.approx(aspect, rel=0.01)
    assert 0 <= left and left + aw <= 1 and 0 <= bottom and bottom + ah <= 1
    assert lay.map_share > (0.78 if 0.45 <= aspect <= 3.0 else 0.5)


def test_map_layout_puts_the_legend_below_a_wide_map_and_beside_a_very_tall_one() -> None:
    assert map_layout(2.0, 12, 22).legend_loc == "upper center"
    assert map_layout(0.15, 12, 22).legend_loc == "center left"


# --- the Dalian bay sample ------------------------------------------------


@pytest.fixture(scope="module")
def bay_world() -> LoadedWorld:
    return load_world(WorldOptions().request(str(BAY_AREA), [BAY_CHART]))


@pytest.fixture(scope="module")
def bay(bay_world: LoadedWorld) -> Mission:
    return plan_on(bay_world, spacing=283.0)


@pytest.fixture(scope="module")
def bay_map(bay: Mission, tmp_path_factory: pytest.TempPathFactory) -> tuple[MapDrawing, Path]:
    path = tmp_path_factory.mktemp("map") / "map.png"
    write_map(path, bay, "bay")
    d = draw_map(bay, "bay")
    d.figure.canvas.draw()
    return d, path


def test_bay_legend_lists_what_is_drawn(bay: Mission, bay_map: tuple[MapDrawing, Path]) -> None:
    d, _ = bay_map
    assert set(d.legend) == expected_legend(bay, d)
    assert "no chart" not in d.legend and "obstacle met" not in d.legend and "water cut off" not in d.legend
    assert {"transit", "gap-filling leg", "water missed"} <= set(d.legend)
    legend_texts = [t.get_text() for t in d.figure.legends[0].get_texts()]
    assert legend_texts == list(d.legend)
    assert d.layout.legend_loc == "upper center" and legend_inside(d)


def test_bay_graticule_labels_where_the_lines_cross_the_edges(bay: Mission, bay_map: tuple[MapDrawing, Path]) -> None:
    d, _ = bay_map
    meridians, parallels = d.graticule
    assert meridians == tuple(f"121°{k}'E" for k in range(30, 37))
    assert parallels == ("38°48'N", "38°49'N", "38°50'N", "38°51'N")
    west, south, _, _ = bay.world.spec.bounds
    to_ll = transformer(bay.world.spec.crs, WGS84)
    for x, label in zip(d.axes.get_xticks(), meridians):
        lon, _ = to_ll.transform(x, south)
        assert format_dm(lon, "lon") == label and abs(lon * 60 - round(lon * 60)) < 1e-6
    for y, label in zip(d.axes.get_yticks(), parallels):
        _, lat = to_ll.transform(west, y)
        assert format_dm(lat, "lat") == label and abs(lat * 60 - round(lat * 60)) < 1e-6
    assert [t.get_text() for t in d.axes.get_xticklabels()] == list(meridians)


def test_bay_lanes_are_numbered_in_sailing_order(bay: Mission, bay_map: tuple[MapDrawing, Path]) -> None:
    d, _ = bay_map
    assert d.lane_labels == tuple(lane.number for lane in bay.plan.sailed_lanes) == tuple(range(1, len(bay.plan.sailed_lanes) + 1))
    texts = {t.get_text() for t in d.axes.texts}
    assert {str(n) for n in d.lane_labels} <= texts


def test_bay_png_takes_the_grid_shape_with_little_white(bay: Mission, bay_map: tuple[MapDrawing, Path]) -> None:
    d, path = bay_map
    rgb = png(path)
    h, w, _ = rgb.shape
    assert max(h, w) == LONG_SIDE_PX
    rows, cols = bay.world.spec.shape
    left, top, right, bottom = axes_box_px(d)
    assert (right - left) / (bottom - top) == pytest.approx(cols / rows, rel=0.02)
    white = rgb.min(axis=2) >= 242
    outside = np.ones((h, w), dtype=bool)
    outside[top:bottom, left:right] = False
    assert white[outside].sum() / white.size < 0.15
    assert white.mean() < 0.15  # the old fixed 1600 x 1200 figure was 44 % white
    assert (right - left) * (bottom - top) / (h * w) > 0.8


def test_bay_missed_water_is_red_on_the_png(bay: Mission, bay_map: tuple[MapDrawing, Path]) -> None:
    _, path = bay_map
    rgb = png(path)
    red = np.all(rgb == MISSED_RGB, axis=2)
    assert bay.coverage.missed_count_all > 100
    assert red.sum() > bay.coverage.missed_count_all


def test_one_missed_cell_on_a_large_grid_shows_and_is_circled(bay: Mission, tmp_path: Path) -> None:
    big = upsampled(bay, 4)
    spec = big.world.spec
    assert max(spec.shape) > 3000
    r, c = spec.rows // 2 + 3, spec.cols // 2 + 5
    assert big.world.sea[r, c]
    missed = np.zeros(spec.shape, dtype=bool)
    missed[r, c] = True
    x, y = spec.west + (c + 0.5) * spec.resolution, spec.north - (r + 0.5) * spec.resolution
    for circled in (False, True):
        patches = (MissedPatch(rows=slice(r, r + 1), cols=slice(c, c + 1), mask=np.ones((1, 1), dtype=bool)),)
        cov = dataclasses.replace(big.coverage, covered=big.coverage.covered & ~missed, missed=missed,
                                  patches=patches if circled else ())
        m = dataclasses.replace(big, coverage=cov)
        d = draw_map(m, "one missed cell")
        path = tmp_path / f"map{circled}.png"
        d.figure.savefig(path, dpi=DPI)
        red = np.all(np.abs(png(path).astype(int) - MISSED_RGB) <= 40, axis=2)
        pr, pc = pixel_of(d, x, y)
        assert red[pr - 2 : pr + 3, pc - 2 : pc + 3].any(), "the cell's pixel is red"
        ring = red[pr - 12 : pr + 13, pc - 12 : pc + 13].sum()
        assert d.circled == int(circled)
        assert ("small missed patch" in d.legend) is circled
        assert ring > (30 if circled else 0)


def upsampled(m: Mission, k: int) -> Mission:
    """The mission on a grid ``k`` times finer over the same ground (the same picture, more cells)."""
    w = m.world
    spec = dataclasses.replace(w.spec, resolution=w.spec.resolution / k, rows=w.spec.rows * k, cols=w.spec.cols * k)

    def up(mask: npt.NDArray[np.bool_]) -> npt.NDArray[np.bool_]:
        return np.repeat(np.repeat(mask, k, axis=0), k, axis=1)

    world = dataclasses.replace(w, spec=spec, free=up(w.free), nodata=up(w.nodata), sea=up(w.sea),
                                area_mask=up(w.area_mask), safe=up(w.safe))
    cov = dataclasses.replace(m.coverage, covered=up(m.coverage.covered), missed=up(m.coverage.missed), patches=())
    return dataclasses.replace(m, world=world, coverage=cov)


# --- whole-area lanes: obstacles met, gap-filling after the pattern -------


@pytest.fixture(scope="module")
def bay_lanes(bay_world: LoadedWorld) -> Mission:
    return plan_on(bay_world, sweep="lanes", spacing=283.0)


def test_lanes_layout_draws_bypasses_fills_and_only_real_transits(bay_lanes: Mission) -> None:
    m = bay_lanes
    assert m.sim.bypasses and m.fill.points
    d = draw_map(m, "lanes")
    assert set(d.legend) == expected_legend(m, d)
    assert {"obstacle met", "way round an obstacle", "gap-filling point", "gap-filling leg"} <= set(d.legend)
    # Transits between lanes on neighbouring lines are turns, not drawn apart.
    all_transits = [leg for leg in m.plan.legs if leg.kind == "transit"]
    assert len(transit_legs(m.plan)) < len(all_transits) / 4


def test_fill_tail_runs_from_the_pattern_end_through_the_gap_points(bay_lanes: Mission) -> None:
    m = bay_lanes
    tail = fill_tail(m)
    assert tail is not None
    assert tail[0] == pytest.approx(np.asarray(m.plan.legs[-1].end))
    assert tail[-1] == pytest.approx(m.route[-1])
    for p in m.fill.points:
        assert np.hypot(*(tail - np.asarray(p)).T).min() <= m.coverage.radius_m
    assert fill_tail(dataclasses.replace(m, fill=dataclasses.replace(m.fill, points=()))) is None


# --- a world with cells no chart covers -----------------------------------


def test_no_chart_in_the_legend_of_a_tall_world_with_nodata(tiny_world: WorldFactory) -> None:
    area = box(0, 0, 800, 3000)
    world = tiny_world(area, obstacles=[box(300, 1400, 500, 1600)], coverage=box(-100, -100, 900, 2600),
                       resolution=10.0, margin=100.0)
    assert world.nodata.any()
    m = plan_mission(world, area, MissionParams(sweep=SweepParams(spacing_m=141.0)))
    d = draw_map(m, "tiny")
    assert "no chart" in d.legend
    assert set(d.legend) == expected_legend(m, d)
    assert d.layout.legend_loc == "center left" and legend_inside(d)
    assert d.layout.figsize[1] * DPI == LONG_SIDE_PX
    # At 4.5 degrees from its zone's central meridian on the equator: the equator is labelled without a letter.
    assert "0°00'" in d.graticule[1] and all(s.endswith("E") for s in d.graticule[0])


def test_water_out_of_reach_is_drawn_as_such_not_as_water_outside_the_area(tiny_world: WorldFactory) -> None:
    # A wall across the area with a gap of 10 m, less than twice the safety distance: the basin east
    # of it is the area's water, joined to its sea, that the vehicle cannot reach.
    area = box(0, 0, 1000, 600)
    wall = [box(600, -200, 620, 300), box(600, 310, 620, 800)]
    world = tiny_world(area, obstacles=wall, resolution=5.0, margin=60.0, safety=10.0)
    m = plan_mission(world, area, MissionParams(sweep=SweepParams(spacing_m=100.0)))
    assert m.coverage.out_of_reach_m2 > 100_000.0
    classes = _classes(m)
    out_of_reach = classes == _OUT_OF_REACH
    assert out_of_reach.sum() * world.spec.cell_area_m2 == pytest.approx(m.coverage.out_of_reach_m2, rel=0.01)
    assert not (out_of_reach & ~world.area_mask).any()
    d = draw_map(m, "tiny")
    assert "water out of the vehicle's reach" in d.legend
    assert set(d.legend) == expected_legend(m, d)


# --- a NOAA ENC ----------------------------------------------------------


def test_enc_map_draws_with_the_right_legend(tmp_path: Path) -> None:
    if not ENC.exists():
        pytest.skip(f"{ENC}: the NOAA ENC is read in place from the workspace's shared data, and is not there")
    loaded = load_world(
        WorldOptions(min_depth=2.0, safety=15.0).request(str(SAMPLE / "areas/annapolis_search.geojson"), [ENC])
    )
    m = plan_on(loaded)
    path = tmp_path / "map.png"
    write_map(path, m, "annapolis")
    d = draw_map(m, "annapolis")
    assert set(d.legend) == expected_legend(m, d)
    assert all(s.endswith("W") for s in d.graticule[0]) and all(s.endswith("N") for s in d.graticule[1])
    assert max(png(path).shape[:2]) == LONG_SIDE_PX
