"""Inputs as hurried users give them, and a report that says where the plan falls short (through the CLI)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from pyproj import CRS, Transformer
from shapely.geometry import LineString, shape

from usvplan.cli import main

ROOT = Path(__file__).resolve().parent.parent
CHART = ROOT / "sample_data/dalian/dalian_bay_gshhs_f.gpkg"
# A 3 km x 2.8 km corner of the sample bay keeps each plan to a few seconds.
SMALL = [[121.545, 38.82], [121.58, 38.82], [121.58, 38.845], [121.545, 38.845], [121.545, 38.82]]
TO_UTM = Transformer.from_crs(CRS.from_epsg(4326), CRS.from_epsg(32651), always_xy=True)
# A 430 m x 440 m rectangle of open water in the bay.
RECT = [[121.56, 38.83], [121.565, 38.83], [121.565, 38.834], [121.56, 38.834], [121.56, 38.83]]


def write(path: Path, geometry: dict) -> Path:  # type: ignore[type-arg]
    path.write_text(json.dumps({"type": "FeatureCollection", "features": [{"type": "Feature", "properties": {}, "geometry": geometry}]}))
    return path


@pytest.fixture(scope="module")
def area(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write(tmp_path_factory.mktemp("area") / "small.geojson", {"type": "Polygon", "coordinates": [SMALL]})


@pytest.fixture(scope="module")
def base(area: Path) -> list[str]:
    return ["plan", str(area), "--chart", str(CHART), "--spacing", "283", "--no-map"]


def route_utm(out: Path) -> LineString:
    fc = json.loads((out / "route.geojson").read_text())
    (route,) = [f for f in fc["features"] if f["properties"]["kind"] == "route"]
    x, y = TO_UTM.transform(*np.asarray(route["geometry"]["coordinates"]).T)
    return LineString(np.column_stack([x, y]))


def utm_shape(geometry: dict):  # type: ignore[no-untyped-def,type-arg]
    import shapely

    return shapely.transform(shape(geometry), lambda x, y: TO_UTM.transform(x, y), interleaved=False)


@pytest.mark.parametrize(
    "geometry",
    [
        {"type": "Polygon", "coordinates": [RECT]},
        {"type": "Polygon", "coordinates": [RECT[::-1]]},  # clockwise
        {"type": "Point", "coordinates": "on a lane"},
        {"type": "LineString", "coordinates": [[121.56, 38.83], [121.57, 38.835]]},
    ],
    ids=["rectangle", "clockwise-rectangle", "point", "line"],
)
def test_unknown_obstacles_as_users_draw_them(geometry: dict, base: list[str], clean_route: LineString, tmp_path: Path) -> None:  # type: ignore[no-untyped-def,type-arg]
    if geometry["coordinates"] == "on a lane":
        # A buoy adrift: on the route the plan would sail without it, halfway along its longest leg.
        xy = np.asarray(clean_route.coords)
        k = int(np.argmax(np.hypot(*np.diff(xy, axis=0).T)))
        mid = (xy[k] + xy[k + 1]) / 2.0
        geometry = {"type": "Point", "coordinates": list(TO_UTM.transform(*mid, direction="INVERSE"))}
    unknown = write(tmp_path / "unknown.geojson", geometry)
    out = tmp_path / "out"
    assert main(base + ["--unknown", str(unknown), "--out", str(out), "-q"]) == 0
    rep = json.loads((out / "report.json").read_text())
    obstacle = utm_shape(geometry)
    if geometry["type"] == "Point":
        obstacle = obstacle.buffer(10.0)  # --hazard-radius
    # The vehicle met it (the chart does not show it) and kept the safety distance from it.
    assert rep["path"]["hit_points"] >= 1
    assert route_utm(out).distance(obstacle) >= 20.0 - 1e-3
    assert rep["coverage"]["percent"] >= 99.0


def test_unknown_obstacles_that_cover_the_area_are_refused(base: list[str], tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    unknown = write(tmp_path / "everything.geojson", {"type": "Polygon", "coordinates": [[[121.4, 38.7], [121.7, 38.7], [121.7, 38.95], [121.4, 38.95], [121.4, 38.7]]]})
    out = tmp_path / "out"
    assert main(base + ["--unknown", str(unknown), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len([ln for ln in err if ln.startswith("usvplan: error:")]) == 1
    assert str(unknown) in err[-1] and "cover all the search area's water" in err[-1]
    assert not out.exists() or not any(out.iterdir())


@pytest.fixture(scope="module")
def clean_route(base: list[str], tmp_path_factory: pytest.TempPathFactory) -> LineString:
    """The route planned over the small area with nothing unknown in the way, metres (UTM 51N)."""
    out = tmp_path_factory.mktemp("clean")
    assert main(base + ["--out", str(out), "-q"]) == 0
    return route_utm(out)


def warnings_of(out: Path) -> list[str]:
    return list(json.loads((out / "report.json").read_text())["warnings"])


def test_a_spacing_wider_than_the_sweep_width_is_measured_and_warned(area: Path, tmp_path: Path) -> None:
    out = tmp_path / "wide"
    assert main(["plan", str(area), "--chart", str(CHART), "--spacing", "2000", "--no-map", "-q", "--out", str(out)]) == 0
    rep = json.loads((out / "report.json").read_text())
    cov = rep["coverage"]
    assert cov["iamsar"]["coverage_factor"] == pytest.approx(200 * 2**0.5 / 2000, rel=1e-3)
    # With lanes 2 km apart and a 283 m sweep (C = 0.14) little of the water is searched: the turns add some.
    assert 5.0 < cov["percent"] < 40.0
    assert cov["footprint_radius_m"] == pytest.approx(100 * 2**0.5, rel=1e-4)
    assert any("wider than the sweep width" in w for w in warnings_of(out))


def test_the_area_and_the_chart_swapped_are_warned(area: Path, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    out = tmp_path / "swap"
    # A coarse grid: the "area" is now the whole chart's land.
    assert main(["plan", str(CHART), "--chart", str(area), "--spacing", "283", "--resolution", "50", "--no-map", "-q", "--out", str(out)]) == 0
    said = warnings_of(out)
    assert any("layers" in w and "is this a chart?" in w for w in said)
    assert any("beyond the chart's data" in w for w in said)


def test_a_launch_position_on_land_is_warned(base: list[str], tmp_path: Path) -> None:
    out = tmp_path / "land"
    # On the mainland north of the bay.
    assert main(base + ["--start", "121.60,38.89", "--out", str(out), "-q"]) == 0
    assert any("launch position" in w and "not used" in w for w in warnings_of(out))


def test_clearance_below_the_safety_distance_is_warned_for_a_contact_planner(base: list[str], tmp_path: Path) -> None:
    out = tmp_path / "bug2"
    unknown = write(tmp_path / "unknown.geojson", {"type": "Polygon", "coordinates": [RECT]})
    assert main(base + ["--planner", "bug2", "--sweep", "lanes", "--unknown", str(unknown), "--out", str(out), "-q"]) == 0
    rep = json.loads((out / "report.json").read_text())
    assert rep["safety"]["min_clearance_m"] < 20.0
    assert any("closer than the safety distance" in w for w in warnings_of(out))


def test_the_same_inputs_give_the_same_bytes(base: list[str], tmp_path: Path) -> None:
    outs = [tmp_path / "a", tmp_path / "b"]
    for out in outs:
        assert main(base + ["--out", str(out), "-q"]) == 0
    for name in ("route.geojson", "route.gpx", "report.md"):
        assert (outs[0] / name).read_bytes() == (outs[1] / name).read_bytes(), name
    a, b = (json.loads((o / "report.json").read_text()) for o in outs)
    a.pop("runtime_s"), b.pop("runtime_s")
    assert a == b


def _wait_until_it_catches(pid: int, sig: signal.Signals, timeout_s: float = 60.0) -> None:
    """Return once process ``pid`` has a handler for ``sig`` (Linux /proc), or skip."""
    status = Path(f"/proc/{pid}/status")
    if not status.exists():
        pytest.skip("no /proc to see when the handler is installed")
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if not status.exists():
            return  # it has ended already: the caller sees how
        caught = next((line for line in status.read_text().splitlines() if line.startswith("SigCgt:")), "")
        if caught and int(caught.split()[1], 16) >> (sig - 1) & 1:
            return
        time.sleep(0.02)
    pytest.fail(f"the plan did not install its {sig.name} handler within {timeout_s} s")


def test_sigterm_keeps_the_earlier_outputs_and_exits_143(base: list[str], tmp_path: Path) -> None:
    out = tmp_path / "out"
    assert main(base + ["--out", str(out), "-q"]) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    # The whole sample bay at 5 m cells (2.5 M) takes seconds to plan. A fixed wait raced both ends:
    # before the CLI installs its handler (imports) and after it restores the default one (the
    # interpreter's exit, on a fast machine), SIGTERM kills as it would any process. So the signal is
    # sent just after the handler is seen in the kernel's record of caught signals.
    whole = [str(ROOT / "sample_data/dalian/dalian_bay_search.geojson"), *base[2:], "-r", "5"]
    proc = subprocess.Popen([sys.executable, "-m", "usvplan", "plan", *whole, "--out", str(out), "--overwrite", "-q"],
                            stderr=subprocess.PIPE, text=True, env=env)
    _wait_until_it_catches(proc.pid, signal.SIGTERM)
    time.sleep(0.5)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    if proc.returncode == 0:
        pytest.skip("the plan finished before the signal (a fast machine)")
    assert proc.returncode == 143, err
    assert "Traceback" not in err
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert not [p for p in out.parent.rglob(".*.tmp")]
