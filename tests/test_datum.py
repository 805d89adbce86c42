"""Areas from a datum (``--datum`` with ``--radius`` or ``--box``), measured on the ellipsoid; the mariner's position format."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np
import pytest
from pyproj import Geod

from usvplan.cli import main
from usvplan.datum import Datum
from usvplan.errors import ParameterError
from usvplan.units import NM_M, degrees_minutes

GEOD = Geod(ellps="WGS84")
ROOT = Path(__file__).resolve().parent.parent
CHART = ROOT / "sample_data/dalian/dalian_bay_gshhs_f.gpkg"


@pytest.mark.parametrize("lat", [0.0, 38.8, -62.0])
def test_a_datum_circle_is_one_radius_from_the_datum(lat: float) -> None:
    d = Datum(lon=121.55, lat=lat, radius_nm=3.0)
    ring = np.asarray(d.area().exterior.coords)
    _, _, dist = GEOD.inv(np.full(len(ring), d.lon), np.full(len(ring), d.lat), ring[:, 0], ring[:, 1])
    assert np.allclose(dist, 3.0 * NM_M, rtol=1e-4)
    area, _ = GEOD.geometry_area_perimeter(d.area())
    assert abs(area) == pytest.approx(math.pi * (3.0 * NM_M) ** 2, rel=1e-3)


@pytest.mark.parametrize("angle", [0.0, 30.0, 137.0])
def test_a_datum_square_has_its_sides_along_the_track(angle: float) -> None:
    d = Datum(lon=-76.45, lat=38.95, box_nm=2.0, angle_deg=angle)
    c = np.asarray(d.area().exterior.coords)  # the corners and the points the reprojection adds along the sides
    az, _, step = GEOD.inv(c[:-1, 0], c[:-1, 1], c[1:, 0], c[1:, 1])
    assert step.sum() == pytest.approx(4 * 2.0 * NM_M, rel=1e-3)
    # Every side runs along the track or across it, in degrees true.
    off = (np.asarray(az) - angle) % 90.0
    assert np.all(np.minimum(off, 90.0 - off) < 0.05)
    centre = d.area().centroid
    assert (centre.x, centre.y) == pytest.approx((d.lon, d.lat), abs=1e-6)


@pytest.mark.parametrize(
    "kwargs, param",
    [
        ({"radius_nm": None}, "radius_nm"),
        ({"radius_nm": 1.0, "box_nm": 1.0}, "radius_nm"),
        ({"radius_nm": -1.0}, "radius_nm"),
        ({"radius_nm": math.nan}, "radius_nm"),
        ({"box_nm": 500.0}, "box_nm"),
        ({"radius_nm": 1.0, "lat": 89.0}, "datum"),
        ({"radius_nm": 1.0, "angle_deg": math.inf}, "angle_deg"),
    ],
)
def test_bad_datums_are_refused(kwargs: dict[str, float | None], param: str) -> None:
    with pytest.raises(ParameterError) as err:
        Datum(**{"lon": 121.5, "lat": 38.8, **kwargs})  # type: ignore[arg-type]
    assert err.value.param == param


@pytest.mark.parametrize(
    "lon, lat, text",
    [
        (121.5295, 38.84705, "38°50.823'N 121°31.770'E"),
        (-76.4833333, 38.9666667, "38°58.000'N 076°29.000'W"),
        (-0.99999999, -59.9999999, "60°00.000'S 001°00.000'W"),  # minutes rounding to 60 carry
        (0.0, 0.0, "00°00.000'N 000°00.000'E"),
    ],
)
def test_degrees_and_decimal_minutes(lon: float, lat: float, text: str) -> None:
    assert degrees_minutes(lon, lat) == text


def test_plan_from_a_datum_writes_its_area(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "p"
    args = ["--datum", "121.55,38.825", "--radius", "1.2", "--chart", os.fspath(CHART), "--spacing", "283", "--out", os.fspath(out)]
    assert main(["plan", *args, "--formats", "geojson,report"]) == 0
    area = json.loads((out / "area.geojson").read_text())["features"]
    route_area = [f for f in json.loads((out / "route.geojson").read_text())["features"] if f["properties"]["kind"] == "area"]
    assert len(area) == 1 and area[0]["geometry"] == route_area[0]["geometry"]
    report = json.loads((out / "report.json").read_text())
    assert report["inputs"]["area"].startswith("datum 121.55000 E 38.82500 N, radius 1.2 NM")
    assert "area.geojson" in report["files"]
    # The grid's area of the circle: pi r^2 within the cells' rounding.
    assert report["grid"]["area_m2"] == pytest.approx(math.pi * (1.2 * NM_M) ** 2, rel=0.01)
    marks = {m["name"]: m for m in report["marks"]}
    assert [marks["CSP"]["lon"], marks["CSP"]["lat"]] == report["csp"]
    md = (out / "report.md").read_text()
    assert f"| Commence search point (CSP) | {marks['CSP']['position']} |" in md
    assert "NM)" in md


def test_datum_and_area_file_together_are_refused(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["plan", "area.geojson", "--datum", "121.5,38.8", "--radius", "1", "--chart", os.fspath(CHART)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--datum" in err[0] and "area.geojson" in err[0]


def test_chart_from_a_datum_and_without_an_area(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "d.tif"
    assert main(["chart", os.fspath(CHART), "--datum", "121.55,38.825", "--radius", "1.2", "-o", os.fspath(out), "--json"]) == 0
    stats = json.loads(capsys.readouterr().out)
    assert stats["area_m2"] == pytest.approx(math.pi * (1.2 * NM_M) ** 2, rel=0.01)
    assert main(["chart", os.fspath(CHART), "-o", os.fspath(tmp_path / "e.tif")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--area" in err[0] and "--datum" in err[0]
