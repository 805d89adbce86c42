"""The APF and RRT baselines on hand-drawn worlds, and end to end on the Dalian bay."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from pyproj import CRS
from scipy import ndimage

from usvplan.avoid import PLANNERS, SMOOTHED, make_avoider
from usvplan.avoid.apf import Apf, ApfParams, exit_goal
from usvplan.avoid.base import AvoidContext, Avoider, Bypass
from usvplan.avoid.rrt import Rrt, RrtParams, shortcut
from usvplan.errors import ParameterError
from usvplan.grid.follow import FollowGrid, Hit, MLine, first_block
from usvplan.grid.spec import GridSpec
from usvplan.sensor import RangeSensor, SensorParams

SAFETY = 2.0
BUDGET = 400


def world(obstacle: np.ndarray, range_m: float = 15.0) -> tuple[FollowGrid, RangeSensor]:
    """A 1 m grid from a true obstacle array (row 0 north): the safe mask keeps SAFETY from it and the grid's edge."""
    rows, cols = obstacle.shape
    spec = GridSpec(west=0.0, north=float(rows), resolution=1.0, rows=rows, cols=cols, crs=CRS.from_epsg(32651))
    dist = ndimage.distance_transform_edt(~np.pad(obstacle, 1, constant_values=True))[1:-1, 1:-1]
    return FollowGrid(spec, dist > SAFETY, edge_band_m=SAFETY), RangeSensor(spec, obstacle, SensorParams(range_m=range_m))


def ctx(sensor: RangeSensor, seed: int = 0) -> AvoidContext:
    return AvoidContext(sensor=sensor, spacing_m=20.0, safety_m=SAFETY, seed=seed)


def hit_on(grid: FollowGrid, a: tuple[float, float], b: tuple[float, float]) -> Hit:
    hit = first_block(grid, MLine(a, b), a, leg=0)
    assert hit is not None
    return hit


def assert_sailable(bp: Bypass, grid: FollowGrid, hit: Hit) -> None:
    """The path starts at the hit, and every leg of it is on free cells of the followed mask."""
    assert bp.path[0] == hit.point
    assert all(grid.free_at(*p) for p in bp.path)
    assert all(grid.clear(a, b) for a, b in zip(bp.path[:-1], bp.path[1:]))


def square() -> tuple[FollowGrid, RangeSensor, Hit]:
    obstacle = np.zeros((40, 60), dtype=bool)
    obstacle[15:25, 25:35] = True  # x 25..35, y 15..25
    grid, sensor = world(obstacle)
    return grid, sensor, hit_on(grid, (5.5, 20.2), (55.5, 20.2))


def u_trap() -> tuple[FollowGrid, RangeSensor, Hit]:
    # A U open to the west, the M-line running east into it.
    obstacle = np.zeros((50, 70), dtype=bool)
    obstacle[10:40, 38:42] = True  # the bottom of the U, x 38..42
    obstacle[10:14, 20:42] = True  # its north arm
    obstacle[36:40, 20:42] = True  # its south arm
    grid, sensor = world(obstacle)
    return grid, sensor, hit_on(grid, (3.5, 25.2), (65.5, 25.2))


def cut_off() -> tuple[FollowGrid, RangeSensor, Hit]:
    # A wall from the grid's north edge to its south edge across the M-line: the far side cannot be reached.
    obstacle = np.zeros((40, 60), dtype=bool)
    obstacle[:, 28:32] = True
    grid, sensor = world(obstacle)
    return grid, sensor, hit_on(grid, (5.5, 20.2), (55.5, 20.2))


AVOIDERS = {"apf": Apf, "rrt": Rrt}


@pytest.mark.parametrize("name", ["apf", "rrt"])
def test_round_a_square_to_the_m_line_past_it(name: str) -> None:
    grid, sensor, hit = square()
    bp = AVOIDERS[name](ctx(sensor)).bypass(hit, grid, BUDGET)
    assert bp.outcome == "left" and bp.mode == name
    assert_sailable(bp, grid, hit)
    assert bp.leave is not None and bp.path[-1] == bp.leave
    # On the M-line, past the square and its safety band (x >= 35 + SAFETY), short of the goal.
    assert abs(hit.mline.side(bp.leave)) < 1e-6
    assert 35.0 + SAFETY <= bp.leave[0] <= 55.5
    assert bp.resume_at == bp.leave
    assert bp.side in ("port", "starboard")
    # The way round is off the line: it went to one side.
    off = max(abs(hit.mline.side(p)) for p in bp.path)
    assert off > 5.0 + SAFETY - 1.0


def test_the_goal_is_the_first_free_point_of_the_m_line_past_the_obstacle() -> None:
    grid, _, hit = square()
    goal = exit_goal(grid, hit)
    assert goal is not None
    assert goal[1] == pytest.approx(20.2) and 37.0 <= goal[0] <= 39.0
    assert grid.free_at(*goal) and not grid.free_at(goal[0] - 1.0, goal[1])


@pytest.mark.parametrize("name", ["apf", "rrt"])
def test_no_free_m_line_past_the_obstacle_is_unreachable_at_once(name: str) -> None:
    # The obstacle covers the M-line to its end.
    obstacle = np.zeros((40, 60), dtype=bool)
    obstacle[15:25, 25:50] = True
    grid, sensor = world(obstacle)
    hit = hit_on(grid, (5.5, 20.2), (45.5, 20.2))
    assert exit_goal(grid, hit) is None
    bp = AVOIDERS[name](ctx(sensor)).bypass(hit, grid, BUDGET)
    assert bp.outcome == "unreachable" and bp.leave is None and bp.path == [hit.point]


@pytest.mark.parametrize("name", ["apf", "rrt"])
def test_the_same_seed_gives_the_same_path(name: str) -> None:
    grid, sensor, hit = square()
    one = AVOIDERS[name](ctx(sensor, seed=7)).bypass(hit, grid, BUDGET)
    two = AVOIDERS[name](ctx(sensor, seed=7)).bypass(hit, grid, BUDGET)
    assert one.path == two.path and one.outcome == two.outcome


def test_rrt_paths_differ_with_the_seed() -> None:
    grid, sensor, hit = square()
    paths = {tuple(Rrt(ctx(sensor, seed=s)).bypass(hit, grid, BUDGET).path) for s in range(6)}
    assert len(paths) > 1


def test_apf_in_a_u_trap_escapes_or_runs_out_of_budget() -> None:
    grid, sensor, hit = u_trap()
    bp = Apf(ctx(sensor)).bypass(hit, grid, BUDGET)
    assert bp.outcome in ("left", "budget")
    # The avoider allows itself three budgets (turning back, as the wall followers may).
    assert bp.steps <= 3 * BUDGET
    assert len(bp.path) <= 3 * BUDGET + 2
    assert_sailable(bp, grid, hit)
    if bp.outcome == "left":
        assert bp.leave is not None and bp.leave[0] >= 42.0 + SAFETY


def test_rrt_in_a_u_trap_leaves_past_it() -> None:
    grid, sensor, hit = u_trap()
    bp = Rrt(ctx(sensor)).bypass(hit, grid, BUDGET)
    assert bp.outcome in ("left", "budget")
    assert_sailable(bp, grid, hit)
    if bp.outcome == "left":
        assert bp.leave is not None and bp.leave[0] >= 42.0 + SAFETY


@pytest.mark.parametrize("name", ["apf", "rrt"])
def test_a_goal_cut_off_is_given_up(name: str) -> None:
    grid, sensor, hit = cut_off()
    assert exit_goal(grid, hit) is not None  # the M-line comes out beyond the wall: the goal is only cut off
    bp = AVOIDERS[name](ctx(sensor)).bypass(hit, grid, 100)
    assert bp.outcome in ("unreachable", "budget", "trapped")
    assert bp.leave is None
    assert bp.steps <= 3 * 100
    assert_sailable(bp, grid, hit)
    # It never got beyond the wall.
    assert all(p[0] < 28.0 for p in bp.path)


def test_shortcut_keeps_the_ends_and_only_clear_legs() -> None:
    grid, _, _ = square()
    path = [(20.5, 20.5), (20.5, 30.5), (30.5, 30.5), (40.5, 30.5), (40.5, 20.5)]
    short = shortcut(path, grid.clear, 3)
    assert short[0] == path[0] and short[-1] == path[-1]
    assert len(short) < len(path)
    assert all(grid.clear(a, b) for a, b in zip(short[:-1], short[1:]))


@pytest.mark.parametrize(
    "make",
    [
        lambda: ApfParams(step_m=0.0),
        lambda: ApfParams(influence_m=-1.0),
        lambda: ApfParams(ka=0.0),
        lambda: ApfParams(kr=float("nan")),
        lambda: ApfParams(stall_steps=0),
        lambda: ApfParams(max_escapes=-1),
        lambda: RrtParams(step_m=-3.0),
        lambda: RrtParams(goal_bias=1.5),
        lambda: RrtParams(goal_bias=-0.1),
        lambda: RrtParams(max_iter=0),
        lambda: RrtParams(shortcut_passes=-1),
    ],
)
def test_bad_parameters_are_refused(make: object) -> None:
    assert callable(make)
    with pytest.raises(ParameterError):
        make()


def test_registered_unsmoothed_and_seeded() -> None:
    _, sensor, _ = square()
    for name in ("apf", "rrt"):
        assert name in PLANNERS and name not in SMOOTHED
        avoider: Avoider = make_avoider(name, ctx(sensor, seed=3))
        assert avoider.name == name and avoider.clearance == "safe"
        assert isinstance(avoider, (Apf, Rrt)) and avoider.ctx.seed == 3


DALIAN = ["sample_data/dalian/dalian_bay_search.geojson", "--chart", "sample_data/dalian/dalian_bay_gshhs_f.gpkg"]


@pytest.mark.parametrize("planner", ["apf", "rrt"])
def test_dalian_bay_end_to_end_keeps_clearance(planner: str, tmp_path: Path) -> None:
    import geopandas as gpd
    import shapely
    from shapely.geometry import shape

    from usvplan.cli import main

    root = Path(__file__).resolve().parent.parent
    args = ["plan", str(root / DALIAN[0]), "--chart", str(root / DALIAN[2]), "--spacing", "283", "--sweep", "lanes"]
    out = tmp_path / "out"
    assert main([*args, "--planner", planner, "--out", str(out), "--formats", "geojson,report", "--no-map"]) == 0
    report = json.loads((out / "report.json").read_text())
    assert report["parameters"]["planner"] == planner
    safety = report["safety"]["safety_m"]
    clearance = report["safety"]["min_clearance_m"]
    assert clearance is not None
    shortfall = clearance < safety
    assert not shortfall or any("clearance" in w for w in report["warnings"])
    assert report["path"]["hit_points"] > 0 and report["coverage"]["percent"] > 90.0
    # Measured again here, on the chart's land polygons.
    features = json.loads((out / "route.geojson").read_text())["features"]
    route = next(shape(f["geometry"]) for f in features if f["properties"].get("kind") == "route")
    land = gpd.read_file(root / DALIAN[2], layer="land").to_crs(32651)
    route_m = gpd.GeoSeries([route], crs=4326).to_crs(32651).iloc[0]
    assert route_m.distance(shapely.union_all(land.geometry.values)) >= safety - 0.5
