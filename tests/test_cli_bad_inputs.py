"""The catalogue of bad inputs (docs/bad_inputs.md), through ``usvplan plan``.

Each case exits 2 with one line on stderr that names the file or option and
the problem: no traceback, no stray library message, nothing written, and
what was in the output folder left as it was.
"""

from __future__ import annotations

import json
import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path

import pytest

from tests.conftest import data_path
from usvplan.cli import main

ROOT = Path(__file__).resolve().parent.parent
AREA = ROOT / "sample_data/dalian/dalian_bay_search.geojson"
CHART = ROOT / "sample_data/dalian/dalian_bay_gshhs_f.gpkg"
TIF = ROOT / "sample_data/dalian/dalian_gshhs_f_landwater_utm51n_20m.tif"


def polygon_file(path: Path, ring: list[list[float]] | None = None, geometry: dict | None = None) -> Path:  # type: ignore[type-arg]
    geom = geometry if geometry is not None else {"type": "Polygon", "coordinates": [ring]}
    path.write_text(json.dumps({"type": "FeatureCollection", "features": [{"type": "Feature", "properties": {}, "geometry": geom}]}))
    return path


def square(lon: float, lat: float, d: float = 0.01) -> list[list[float]]:
    return [[lon, lat], [lon + d, lat], [lon + d, lat + d], [lon, lat + d], [lon, lat]]


def shapefile_without_shx(tmp: Path) -> Path:
    import geopandas as gpd

    gpd.read_file(CHART, layer="land").to_file(tmp / "land.shp")
    (tmp / "land.shx").unlink()
    return tmp / "land.shp"


# Each case: the arguments after ``plan`` (given a scratch folder), the text the error line must hold, and what it must name.
Case = tuple[Callable[[Path], list[str]], str, Callable[[Path], str]]


def _write(name: str, text: str) -> Callable[[Path], Path]:
    def make(tmp: Path) -> Path:
        (tmp / name).write_text(text)
        return tmp / name

    return make


def _plan(area: Callable[[Path], Path] | Path = AREA, chart: Callable[[Path], Path] | Path = CHART, *extra: str) -> Callable[[Path], list[str]]:
    def args(tmp: Path) -> list[str]:
        a = area(tmp) if callable(area) else area
        c = chart(tmp) if callable(chart) else chart
        return [str(a), "--chart", str(c), "--spacing", "283", *extra]

    return args


def _named(what: Callable[[Path], Path] | Path | str) -> Callable[[Path], str]:
    def name(tmp: Path) -> str:
        if isinstance(what, str):
            return what
        return str(what(tmp) if callable(what) else what)

    return name


MISSING = lambda t: t / "nope.geojson"  # noqa: E731
EMPTY = _write("empty.geojson", "")
TRUNCATED = _write("truncated.geojson", AREA.read_text()[:200])
TEXT = _write("notes.gpkg", "this is not a chart")
NOT_S57 = _write("US5XX00M.000", "not an ENC cell")
POINT = lambda t: polygon_file(t / "point.geojson", geometry={"type": "Point", "coordinates": [121.56, 38.83]})  # noqa: E731
LINE = lambda t: polygon_file(t / "line.geojson", geometry={"type": "LineString", "coordinates": [[121.56, 38.83], [121.57, 38.84]]})  # noqa: E731
NO_FEATURES = _write("none.geojson", json.dumps({"type": "FeatureCollection", "features": []}))
ON_LAND = lambda t: polygon_file(t / "onland.geojson", square(121.46, 38.87))  # noqa: E731
FAR_AWAY = lambda t: polygon_file(t / "faraway.geojson", square(10.0, 50.0))  # noqa: E731
ANTIMERIDIAN = lambda t: polygon_file(t / "fiji.geojson", [[179.95, -16.5], [-179.95, -16.5], [-179.95, -16.45], [179.95, -16.45], [179.95, -16.5]])  # noqa: E731
HUGE = lambda t: polygon_file(t / "huge.geojson", square(120.0, 37.0, 3.0))  # noqa: E731

CASES: dict[str, Case] = {
    # Files.
    "area-missing": (_plan(MISSING), "no such file", _named(MISSING)),
    "area-empty-file": (_plan(EMPTY), "not a dataset GDAL can read", _named(EMPTY)),
    "area-truncated": (_plan(TRUNCATED), "truncated or damaged GeoJSON", _named(TRUNCATED)),
    "area-is-a-raster": (_plan(TIF), "is a raster", _named(TIF)),
    "chart-missing": (_plan(AREA, MISSING), "no such file", _named(MISSING)),
    "chart-empty-file": (_plan(AREA, EMPTY), "not a dataset GDAL can read", _named(EMPTY)),
    "chart-not-a-chart": (_plan(AREA, TEXT), "not a dataset GDAL can read", _named(TEXT)),
    "chart-000-not-s57": (_plan(AREA, NOT_S57), "not a dataset GDAL can read", _named(NOT_S57)),
    "chart-shapefile-without-shx": (_plan(AREA, shapefile_without_shx), "index (.shx) is missing", _named("land.shp")),
    "unknown-missing": (_plan(AREA, CHART, "--unknown", "/nonexistent/fishfarm.geojson"), "no such file", _named("/nonexistent/fishfarm.geojson")),
    # The area.
    "area-a-point": (_plan(POINT), "has no polygon to search", _named(POINT)),
    "area-a-line": (_plan(LINE), "has no polygon to search", _named(LINE)),
    "area-no-features": (_plan(NO_FEATURES), "has no polygon to search", _named(NO_FEATURES)),
    "area-on-land": (_plan(ON_LAND), "entirely on land", _named(ON_LAND)),
    "area-outside-every-chart": (_plan(FAR_AWAY), "no data in or near the search area", _named(CHART)),
    "area-across-the-antimeridian": (_plan(ANTIMERIDIAN), "antimeridian", _named(ANTIMERIDIAN)),
    "area-too-big-for-the-cell-budget": (_plan(HUGE), "over the budget", _named("--max-cells")),
    # Outputs.
    "out-is-a-file": (lambda t: [*_plan()(t), "--out", str(_write("afile", "x")(t))], "is not a folder", _named("afile")),
    "formats-unknown": (_plan(AREA, CHART, "--formats", "gpx,shapefile"), "unknown shapefile", _named("--formats")),
    "max-mission-items=3": (_plan(AREA, CHART, "--max-mission-items", "3"), "4 or more", _named("--max-mission-items")),
    # The built-in coastline and datums.
    "chart-builtin-unknown": (_plan(AREA, Path("builtin:navionics")), "is not a built-in coastline", _named("--chart")),
    "no-area-and-no-datum": (lambda t: ["--chart", str(CHART)], "is needed", _named("AREA")),
    "datum-with-an-area-file": (_plan(AREA, CHART, "--datum", "121.55,38.83", "--radius", "1"), "both given", _named("--datum")),
    "datum-without-radius-or-box": (lambda t: ["--datum", "121.55,38.83", "--chart", str(CHART)], "is needed with --datum", _named("--radius")),
    "datum-off-the-globe": (lambda t: ["--datum", "200,38", "--radius", "1", "--chart", str(CHART)], "must be LON,LAT", _named("--datum")),
    "radius-without-datum": (_plan(AREA, CHART, "--radius", "1"), "needs --datum", _named("--radius")),
    "radius=1000": (lambda t: ["--datum", "121.55,38.83", "--radius", "1000", "--chart", str(CHART)], "at most 100 NM", _named("--radius")),
    # Fleets and parallel planning.
    "vehicles=0": (_plan(AREA, CHART, "--vehicles", "0"), "1 or more", _named("--vehicles")),
    "vehicles=65": (_plan(AREA, CHART, "--vehicles", "65"), "from 1 to 64", _named("--vehicles")),
    "vehicle-not-name-speed": (_plan(AREA, CHART, "--vehicle", "alpha"), "NAME:SPEED_KN[:SENSOR_M][@LON,LAT]", _named("--vehicle")),
    "vehicle-speed-not-a-number": (_plan(AREA, CHART, "--vehicle", "alpha:fast"), "must be numbers", _named("--vehicle")),
    "vehicle-speed=0": (_plan(AREA, CHART, "--vehicle", "alpha:0"), "greater than 0", _named("--vehicle")),
    "vehicle-name-a-path": (_plan(AREA, CHART, "--vehicle", "../alpha:6"), "letters, digits", _named("--vehicle")),
    "vehicle-launch-off-the-globe": (_plan(AREA, CHART, "--vehicle", "alpha:6@200,38"), "must be LON,LAT", _named("--vehicle")),
    "vehicle-names-twice": (_plan(AREA, CHART, "--vehicle", "alpha:6", "--vehicle", "alpha:5"), "must differ", _named("--vehicle")),
    "vehicles-and-vehicle": (_plan(AREA, CHART, "--vehicles", "3", "--vehicle", "alpha:6"), "the vehicles named", _named("--vehicles")),
    "vehicles-with-o": (_plan(AREA, CHART, "--vehicles", "2", "-o", "fleet.geojson"), "fleet.geojson in --out", _named("-o")),
    "jobs=-1": (_plan(AREA, CHART, "--jobs", "-1"), "from 1 to 256", _named("--jobs")),
}

#: Numbers: what each value gives for each option (None: a valid value, not a case).
NUMBERS = {
    "--spacing": {"0": "greater than 0", "-1": "greater than 0", "nan": "finite", "inf": "finite", "1e12": "at most"},
    "--safety": {"-1": "0 or more", "nan": "finite", "inf": "finite", "1e12": "at most"},
    "--speed": {"0": "greater than 0", "-1": "greater than 0", "nan": "finite", "inf": "finite", "1e12": "at most 100 knots"},
    "--turn-rate": {"0": "greater than 0", "-1": "greater than 0", "nan": "finite", "inf": "finite", "1e12": "at most 180"},
    "--sensor-range": {"0": "greater than 0", "nan": "finite", "1e12": "at most"},
    "--resolution": {"0": "greater than 0", "inf": "finite", "1e12": "at most 1,000 m"},
    "--sweep-width": {"0": "greater than 0", "nan": "finite", "1e12": "at most"},
    "--turn-radius": {"-1": "greater than 0", "1e12": "at most"},
    "--hazard-radius": {"0": "greater than 0", "1e12": "at most"},
    "--tile-km": {"0": "greater than 0", "nan": "finite", "1e12": "at most 1,000 km"},
}
for option, values in NUMBERS.items():
    for value, text in values.items():
        def numbers(t: Path, option: str = option, value: str = value) -> list[str]:
            args = [a for a in _plan()(t) if a not in ("--spacing", "283")] if option == "--spacing" else _plan()(t)
            return [*args, option, value]

        CASES[f"{option[2:]}={value}"] = (numbers, text, _named(option))


def one_error_line(err: str) -> str:
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert lines[0].startswith("usvplan: error: "), lines[0]
    return lines[0]


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_input_exits_2_with_one_line_naming_it_and_writes_nothing(case: str, tmp_path: Path, monkeypatch, capsys) -> None:  # type: ignore[no-untyped-def]
    make_args, text, named = CASES[case]
    scratch = tmp_path / "in"
    scratch.mkdir()
    out = tmp_path / "out"
    out.mkdir()
    (out / "route.gpx").write_bytes(b"an earlier plan")
    cwd = tmp_path / "cwd"
    cwd.mkdir()
    monkeypatch.chdir(cwd)
    args = make_args(scratch)
    if "--out" not in args:
        args += ["--out", str(out), "--overwrite"]
    before_in = sorted(p.name for p in scratch.iterdir())
    assert main(["plan", *args, "--no-map"]) == 2
    cap = capsys.readouterr()
    line = one_error_line(cap.err)
    assert text in line, line
    assert named(scratch) in line, line
    assert "Traceback" not in cap.err and cap.out == ""
    assert {p.name: p.read_bytes() for p in out.iterdir()} == {"route.gpx": b"an earlier plan"}
    assert sorted(p.name for p in scratch.iterdir()) == before_in
    assert list(cwd.iterdir()) == []


def test_an_unwritable_output_folder_is_refused_before_the_work(tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    # Permissions do not stop root: a read-only mount does. /sys is one in most containers and on Linux.
    target = Path("/sys/usvplan-test")
    try:
        with tempfile.TemporaryFile(dir="/sys"):
            pytest.skip("/sys is writable here")
    except OSError:
        pass
    assert main(["plan", str(AREA), "--chart", str(CHART), "--spacing", "283", "--out", str(target), "--no-map"]) == 2
    line = one_error_line(capsys.readouterr().err)
    assert "folder /sys is not writable" in line and str(target) in line


def test_an_existing_output_is_kept_without_overwrite(tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    (tmp_path / "route.gpx").write_bytes(b"precious")
    assert main(["plan", str(AREA), "--chart", str(CHART), "--spacing", "283", "--out", str(tmp_path), "--no-map"]) == 2
    line = one_error_line(capsys.readouterr().err)
    assert "route.gpx" in line and "--overwrite" in line
    assert [p.name for p in tmp_path.iterdir()] == ["route.gpx"]
    assert (tmp_path / "route.gpx").read_bytes() == b"precious"


def test_a_kap_panel_reads_without_its_bsb_header(tmp_path: Path) -> None:
    # A BSB panel carries its own georeferencing (REF, PLY): the .BSB header is not needed to plan on it.
    kap = data_path("rnc/noaa_19351/19351_2.KAP")
    alone = tmp_path / kap.name
    shutil.copy(kap, alone)
    area = ROOT / "sample_data/areas/kaumalapau_harbor_water.geojson"
    out = tmp_path / "out"
    assert main(["plan", str(area), "--chart", str(alone), "--spacing", "100", "--out", str(out), "--no-map", "-q"]) == 0
    assert json.loads((out / "report.json").read_text())["coverage"]["percent"] > 95.0


def test_the_catalogue_in_docs_lists_every_case() -> None:
    doc = (ROOT / "docs/bad_inputs.md").read_text()
    missing = [case for case in CASES if f"| `{case}` |" not in doc]
    assert missing == []
