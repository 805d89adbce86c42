"""The built-in coastline: the cache built once and said so, read by window, agreeing with the shipped GSHHG extract.

The caches are built for real (``roaring-landmask``'s embedded data, about
half a minute each) into a folder of this test session, never the user's.
"""

from __future__ import annotations

import json
import math
import os
import re
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
import shapely
from shapely.geometry import Point

from usvplan.cli import main
from usvplan.errors import FileInputError, ParameterError
from usvplan.io import builtin
from usvplan.io.inputs import WorldRequest, load_world
from usvplan.params import GridParams

ROOT = Path(__file__).resolve().parent.parent
AREA = ROOT / "sample_data/dalian/dalian_bay_search.geojson"
SHIPPED = ROOT / "sample_data/dalian/dalian_bay_gshhs_f.gpkg"


@pytest.fixture(scope="module")
def cache(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    """A fresh cache folder for this module, put in the environment the planner reads."""
    folder = tmp_path_factory.mktemp("coastline-cache")
    old = os.environ.get("USVPLAN_CACHE_DIR")
    os.environ["USVPLAN_CACHE_DIR"] = str(folder)
    yield folder
    if old is None:
        os.environ.pop("USVPLAN_CACHE_DIR", None)
    else:
        os.environ["USVPLAN_CACHE_DIR"] = old


@pytest.fixture(scope="module")
def first_run(cache: Path) -> subprocess.CompletedProcess[str]:
    """The advertised command on a fresh install: no --chart, no --out, in a pipe."""
    return subprocess.run(
        [sys.executable, "-m", "usvplan", "plan", str(AREA), "--spacing", "283"],
        capture_output=True, text=True, env={**os.environ, "USVPLAN_CACHE_DIR": str(cache)}, check=False,
    )


def test_first_run_builds_the_cache_says_so_and_plans_to_stdout(first_run: subprocess.CompletedProcess[str], cache: Path) -> None:
    assert first_run.returncode == 0, first_run.stderr
    assert re.search(r"building the built-in coastline cache \(gshhg\) in .+: once", first_run.stderr)
    took = re.search(r"built the gshhg coastline cache in (\d+) s", first_run.stderr)
    assert took and 0 <= int(took.group(1)) < 600
    fc = json.loads(first_run.stdout)  # stdout is the GeoJSON and nothing else
    route = [f for f in fc["features"] if f["properties"]["kind"] == "route"]
    assert len(route) == 1 and len(route[0]["geometry"]["coordinates"]) > 50
    assert "coverage" in first_run.stderr and "usvplan:" not in first_run.stdout
    assert sorted(p.name for p in cache.iterdir()) == [builtin.cache_path(builtin.PROVIDERS["gshhg"]).name]


def test_warm_run_reads_the_cache_without_building(first_run: subprocess.CompletedProcess[str], cache: Path,
                                                   tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    built = builtin.cache_path(builtin.PROVIDERS["gshhg"])
    before = built.stat().st_mtime_ns
    assert main(["plan", str(AREA), "--spacing", "283", "--chart", "builtin", "--out", str(tmp_path / "p")]) == 0
    err = capsys.readouterr().err
    assert "building" not in err and built.stat().st_mtime_ns == before
    report = json.loads((tmp_path / "p/report.json").read_text())
    assert report["inputs"]["charts"] == ["builtin:gshhg"]
    md = (tmp_path / "p/report.md").read_text()
    assert "GSHHG" in md and "LGPL-3.0" in md
    assert "not for navigation" in md.lower()
    # Same plan as the pipe's: the chart read by window gives the same world.
    piped = json.loads(first_run.stdout)
    written = json.loads((tmp_path / "p/route.geojson").read_text())
    assert piped == written


def _water(chart: str, crs: str | None = None) -> tuple[np.ndarray, np.ndarray, str]:
    req = WorldRequest(area=str(AREA), charts=(chart,), grid=GridParams(resolution_m=20.0, margin_m=0.0), safety_m=0.0, crs=crs)
    loaded = load_world(req, widen=False)
    return loaded.world.free, loaded.world.area_mask, loaded.crs.to_string()


def test_gshhg_agrees_with_the_shipped_extract_of_the_same_data(first_run: subprocess.CompletedProcess[str]) -> None:
    ref, mask, crs = _water(str(SHIPPED))
    got, mask2, _ = _water("builtin:gshhg", crs)
    assert np.array_equal(mask, mask2)
    differ = ((got != ref) & mask).sum() / mask.sum()
    # The same GSHHG polygons (the shipped copy rounded to float32, under 1 m):
    # only cells whose centre lies within a metre of the coast can differ (0.16 % here, 20 m cells).
    assert differ < 0.003
    assert abs((ref & mask).sum() - (got & mask).sum()) / mask.sum() < 0.003


def test_the_osm_provider_reads_its_own_cache_and_names_its_licence(
    first_run: subprocess.CompletedProcess[str], capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    # The OSM extract itself takes 40 s to build (its agreement with real charts is
    # measured in benchmarks/bench_builtin.py): here its cache holds two islands of our own,
    # in the bay's east, so that what is read can be told from GSHHG's coast.
    islands = np.asarray([Point(121.585, 38.82).buffer(0.004), Point(121.59, 38.84).buffer(0.003)], dtype=object)
    builtin._write_pieces(str(builtin.cache_path(builtin.PROVIDERS["osm"])), islands)
    assert main(["plan", str(AREA), "--spacing", "283", "--chart", "builtin:osm", "--out", str(tmp_path / "p")]) == 0
    assert "building" not in capsys.readouterr().err
    md = (tmp_path / "p/report.md").read_text()
    assert "(c) OpenStreetMap contributors" in md and "Open Database License" in md
    report = json.loads((tmp_path / "p/report.json").read_text())
    assert report["inputs"]["charts"] == ["builtin:osm"]
    land_km2 = report["grid"]["land_m2"] / 1e6
    expected = sum(shapely.area(shapely.transform(g, lambda c: c * [86.7e3, 111.0e3])) for g in islands) / 1e6
    assert land_km2 == pytest.approx(expected, rel=0.1)


def test_the_cut_pieces_make_up_the_polygon() -> None:
    # A 3-degree ring of 20,000 vertices with a hole: far above the piece limits.
    t = np.linspace(0, 2 * math.pi, 20000, endpoint=False)
    ring = np.c_[10 + 1.5 * np.cos(t) * (1 + 0.05 * np.sin(40 * t)), 50 + 1.5 * np.sin(t)]
    poly = shapely.Polygon(ring, holes=[Point(10, 50).buffer(0.3).exterior.coords])
    pieces: list[shapely.Geometry] = []
    builtin._cut(poly, pieces)
    assert len(pieces) > 9
    for p in pieces:
        minx, miny, maxx, maxy = p.bounds
        assert shapely.get_num_coordinates(p) <= builtin.MAX_PIECE_VERTICES
        assert max(maxx - minx, maxy - miny) <= builtin.MAX_PIECE_DEG + 1e-9
    union = shapely.union_all(pieces)
    assert abs(union.area - poly.area) < 1e-9 * poly.area + 1e-12
    assert union.symmetric_difference(poly).area < 1e-9


@pytest.mark.parametrize("name", ["builtin:osm", "builtin:gshhg", "builtin"])
def test_chart_names(name: str) -> None:
    assert builtin.is_builtin(name)
    assert builtin.provider_of(name).name == (name.partition(":")[2] or builtin.DEFAULT_PROVIDER)


def test_unknown_provider_is_a_bad_argument(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    with pytest.raises(ParameterError):
        builtin.provider_of("builtin:navionics")
    assert main(["plan", str(AREA), "--chart", "builtin:navionics", "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--chart" in err[0] and "builtin:osm" in err[0]
    assert not (tmp_path / "x").exists()


def test_an_interrupted_build_leaves_nothing(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("USVPLAN_CACHE_DIR", str(tmp_path))

    def interrupted(provider: builtin.Provider) -> np.ndarray:
        raise KeyboardInterrupt

    monkeypatch.setattr(builtin, "world_pieces", interrupted)
    with pytest.raises(KeyboardInterrupt):
        builtin.build_cache(builtin.PROVIDERS["osm"])
    assert list(tmp_path.iterdir()) == []


def test_an_unwritable_cache_folder_is_named(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("USVPLAN_CACHE_DIR", "/proc/usvplan-cache")
    with pytest.raises(FileInputError, match="/proc/usvplan-cache.*cannot write the coastline cache"):
        builtin.build_cache(builtin.PROVIDERS["gshhg"])
