"""``usvplan chart`` as a user runs it: outputs, figures, errors, exit codes."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
import rasterio
from rasterio.errors import NotGeoreferencedWarning

from usvplan.cli import main

from .conftest import SHARED, data_path

GOLDEN = Path(__file__).resolve().parent / "golden"


def run(*args: str | os.PathLike[str]) -> int:
    return main([os.fspath(a) for a in args])


def bay(sample: Path) -> tuple[Path, Path]:
    return sample / "dalian/dalian_bay_gshhs_f.gpkg", sample / "dalian/dalian_bay_search.geojson"


def test_chart_writes_a_binary_geotiff_and_prints_figures(sample: Path, tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    chart, area = bay(sample)
    out = tmp_path / "grid.tif"
    png = tmp_path / "grid.png"
    assert run("chart", chart, "--area", area, "-o", out, "--png", png, "--json") == 0
    cap = capsys.readouterr()
    stats = json.loads(cap.out)
    for key in ("cells", "water_km2", "land_km2", "reachable_water_km2"):
        assert key in cap.err
    assert f"{stats['water_m2'] / 1e6:.3f}" in cap.err
    with rasterio.open(out) as ds:
        assert ds.dtypes == ("uint8",) and ds.count == 1
        assert ds.nodata == 255
        assert ds.crs.to_epsg() == 32651
        assert ds.res == (10.0, 10.0)
        a = ds.read(1)
        assert set(np.unique(a)) <= {0, 1, 255}
        assert a.size == stats["cells"]
        # The water the file holds inside the area is the water reported.
        assert (a == 1).sum() * 100.0 >= stats["water_m2"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", NotGeoreferencedWarning)
        ds = rasterio.open(png)
    with ds:
        assert ds.driver == "PNG" and ds.width == stats["cols"] and ds.height == stats["rows"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["grid.png", "grid.tif"]


def test_chart_figures_golden(sample: Path, tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    chart, area = bay(sample)
    assert run("chart", chart, "--area", area, "-o", tmp_path / "g.tif", "--json") == 0
    got = json.loads(capsys.readouterr().out)
    want = json.loads((GOLDEN / "chart_dalian_bay.json").read_text())
    assert got == want


def test_grid_choice_orders_the_free_cells(sample: Path, tmp_path: Path) -> None:
    # Annapolis has creeks cut off from the roads, so all three differ.
    chart, area = data_path("enc/US5MD1MC/US5MD1MC.000"), sample / "areas/annapolis_cell.geojson"
    ones = {}
    for which in ("water", "reachable", "safe"):
        out = tmp_path / f"{which}.tif"
        assert run("chart", chart, "--area", area, "-o", out, "--grid", which) == 0
        with rasterio.open(out) as ds:
            ones[which] = int((ds.read(1) == 1).sum())
    assert ones["water"] > ones["reachable"] > ones["safe"] > 0


@pytest.mark.parametrize(
    ("chart", "area", "extra"),
    [
        ("dalian/dalian_bay_gshhs_f_land.shp", "dalian/dalian_bay_search.geojson", []),
        ("dalian/dalian_gshhs_f_land.geojson", "dalian/dalian_paper_area.geojson", []),
        ("dalian/dalian_gshhs_f_landwater_utm51n_20m.tif", "dalian/dalian_search_box.geojson", ["--water-values", "1"]),
        ("enc/US5MD1MC/US5MD1MC.000", "areas/annapolis_search.geojson", ["--min-depth", "0.5"]),
        ("enc/enc_US5MD1MC_annapolis_landwater_utm18n_10m.tif", "areas/annapolis_search.geojson", ["--land-values", "2"]),
        ("rnc/noaa_19347/19347_2.KAP", "areas/manele_bay_water.geojson", ["-r", "2", "--safety", "5"]),
        ("rnc/noaa_19351/19351_2.KAP", "areas/kaumalapau_harbor_water.geojson", ["-r", "2", "--safety", "5"]),
    ],
)
def test_every_real_chart_reads(chart: str, area: str, extra: list[str], sample: Path, tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    assert run("chart", data_path(chart), "--area", sample / area, "-o", tmp_path / "g.tif", "--json", *extra) == 0, chart
    stats = json.loads(capsys.readouterr().out)
    assert stats["reachable_water_m2"] > 0.5 * stats["area_m2"], chart


def test_area_from_stdin(sample: Path, tmp_path: Path, monkeypatch, capsys) -> None:  # type: ignore[no-untyped-def]
    chart, area = bay(sample)
    assert run("chart", chart, "--area", area, "-o", tmp_path / "a.tif", "--json") == 0
    by_file = json.loads(capsys.readouterr().out)
    import io

    monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BytesIO(area.read_bytes())))
    assert run("chart", chart, "--area", "-", "-o", tmp_path / "b.tif", "--json") == 0
    assert json.loads(capsys.readouterr().out) == by_file


def _one_error_line(err: str) -> str:
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert lines[0].startswith("usvplan: error: ")
    assert "Traceback" not in err
    return lines[0]


@pytest.fixture
def onland(tmp_path: Path) -> Path:
    p = tmp_path / "onland.geojson"
    p.write_text(
        '{"type":"FeatureCollection","features":[{"type":"Feature","properties":{},"geometry":{"type":"Polygon",'
        '"coordinates":[[[121.46,38.87],[121.47,38.87],[121.47,38.88],[121.46,38.88],[121.46,38.87]]]}}]}'
    )
    return p


@pytest.mark.parametrize(
    ("case", "expect"),
    [
        ("missing-chart", "no such file"),
        ("missing-area", "no such file"),
        ("unreadable-chart", "not a dataset GDAL can read"),
        ("no-overlap", "does not overlap the search area"),
        ("on-land", "entirely on land"),
        ("resolution-zero", "--resolution must be greater than 0"),
        ("resolution-negative", "--resolution must be greater than 0"),
        ("resolution-nan", "--resolution must be a finite number"),
        ("resolution-text", "--resolution"),
        ("too-many-cells", "--resolution 2 fits"),
        ("raster-without-method", "give --water-values"),
        ("bsb-header", "give one of its KAP panels"),
        ("bad-layer", "has no layer 'nope'"),
        ("geographic-crs", "not a projected CRS"),
        ("bad-colour", "is not a colour"),
        ("unknown-option", "No such option"),
    ],
)
def test_bad_input_gives_one_line_exit_2_and_no_output(
    case: str, expect: str, sample: Path, tmp_path: Path, onland: Path, capsys
) -> None:  # type: ignore[no-untyped-def]
    chart, area = bay(sample)
    garbage = tmp_path / "garbage.gpkg"
    garbage.write_text("this is not a chart")
    args: dict[str, list[object]] = {
        "missing-chart": [tmp_path / "nope.gpkg", "--area", area],
        "missing-area": [chart, "--area", tmp_path / "nope.geojson"],
        "unreadable-chart": [garbage, "--area", area],
        "no-overlap": [SHARED / "enc/US5MD1MC/US5MD1MC.000", "--area", area],
        "on-land": [chart, "--area", onland],
        "resolution-zero": [chart, "--area", area, "--resolution", "0"],
        "resolution-negative": [chart, "--area", area, "--resolution", "-5"],
        "resolution-nan": [chart, "--area", area, "--resolution", "nan"],
        "resolution-text": [chart, "--area", area, "--resolution", "ten"],
        "too-many-cells": [chart, "--area", area, "--resolution", "0.1"],
        "raster-without-method": [sample / "dalian/dalian_gshhs_f_landwater_utm51n_20m.tif", "--area", area],
        "bsb-header": [SHARED / "rnc/noaa_19347/19347.BSB", "--area", area],
        "bad-layer": [chart, "--area", area, "--layer", "nope"],
        "geographic-crs": [chart, "--area", area, "--crs", "EPSG:4326"],
        "bad-colour": [chart, "--area", area, "--land-color", "buff"],
        "unknown-option": [chart, "--area", area, "--bogus"],
    }
    if case in ("no-overlap", "bsb-header"):
        data_path(args[case][0].relative_to(SHARED))  # type: ignore[union-attr]  # skips without the NOAA charts
    out = tmp_path / "out" / "grid.tif"
    out.parent.mkdir()
    assert run("chart", *args[case], "-o", out) == 2  # type: ignore[arg-type]
    line = _one_error_line(capsys.readouterr().err)
    assert expect in line
    if case in ("missing-chart", "unreadable-chart", "missing-area"):
        named = args[case][0] if case != "missing-area" else args[case][2]
        assert str(named) in line
    assert list(out.parent.iterdir()) == []


def test_existing_output_needs_overwrite(sample: Path, tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    chart, area = bay(sample)
    out = tmp_path / "grid.tif"
    out.write_bytes(b"precious")
    assert run("chart", chart, "--area", area, "-o", out) == 2
    assert "--overwrite" in _one_error_line(capsys.readouterr().err)
    assert out.read_bytes() == b"precious"
    assert run("chart", chart, "--area", area, "-o", out, "--overwrite") == 0
    with rasterio.open(out) as ds:
        assert ds.count == 1


def test_failure_after_reading_keeps_the_old_output(sample: Path, tmp_path: Path, onland: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    chart, _ = bay(sample)
    out = tmp_path / "grid.tif"
    out.write_bytes(b"precious")
    assert run("chart", chart, "--area", onland, "-o", out, "--overwrite") == 2
    assert out.read_bytes() == b"precious"
    assert [p.name for p in tmp_path.iterdir()] == ["grid.tif", "onland.geojson"]


def test_console_script_reports_without_traceback(sample: Path, tmp_path: Path) -> None:
    exe = shutil.which("usvplan") or str(Path(sys.executable).parent / "usvplan")
    proc = subprocess.run(
        [exe, "chart", str(tmp_path / "missing.gpkg"), "--area", str(sample / "dalian/dalian_bay_search.geojson"),
         "-o", str(tmp_path / "g.tif")],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 2
    assert proc.stdout == ""
    assert proc.stderr == f"usvplan: error: {tmp_path / 'missing.gpkg'}: no such file\n"


def test_version_and_help(capsys) -> None:  # type: ignore[no-untyped-def]
    from usvplan import __version__

    assert run("--version") == 0
    assert capsys.readouterr().out.strip() == f"usvplan {__version__}"
    assert run("chart", "--help") == 0
    text = capsys.readouterr().out
    for opt in ("--area", "--output", "--resolution", "--safety", "--water-values", "--land-color", "--min-depth", "--otsu"):
        assert opt in text
