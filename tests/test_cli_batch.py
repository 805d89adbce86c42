"""``usvplan batch``: one plan per feature, the same as ``usvplan plan`` of that feature, resumable, failures reported."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

from usvplan.cli import main

ROOT = Path(__file__).resolve().parent.parent
CHART = ROOT / "sample_data/dalian/dalian_bay_gshhs_f.gpkg"
BOX = [[121.52, 38.82], [121.55, 38.82], [121.55, 38.84], [121.52, 38.84], [121.52, 38.82]]
PAPER = [[121.526766, 38.821056], [121.542361, 38.821056], [121.542361, 38.833196], [121.526766, 38.833196], [121.526766, 38.821056]]
LAND = [[121.46, 38.87], [121.47, 38.87], [121.47, 38.88], [121.46, 38.88], [121.46, 38.87]]
OPTS = ["--chart", str(CHART), "--resolution", "40", "--no-map"]


def _feature(ring: list[list[float]], **props: object) -> dict:  # type: ignore[type-arg]
    return {"type": "Feature", "properties": props, "geometry": {"type": "Polygon", "coordinates": [ring]}}


def _areas(path: Path, *features: dict) -> Path:  # type: ignore[type-arg]
    path.write_text(json.dumps({"type": "FeatureCollection", "features": list(features)}))
    return path


def _summary(out: Path) -> dict[str, dict[str, str]]:
    with open(out / "summary.csv", newline="") as fh:
        return {r["name"]: r for r in csv.DictReader(fh)}


@pytest.fixture
def areas(tmp_path: Path) -> Path:
    return _areas(
        tmp_path / "areas.geojson",
        _feature(BOX, name="north box", spacing=200),
        _feature(PAPER, name="paper area", spacing=None),
        _feature(LAND, name="on land"),
        _feature(BOX, name="bad spacing", spacing=-5),
    )


def test_each_area_is_planned_as_plan_would_and_failures_are_reported(areas: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out"
    assert main(["batch", str(areas), "--out", str(out), "--spacing", "283", *OPTS]) == 2
    err = capsys.readouterr().err
    rows = _summary(out)
    assert [r["status"] for r in rows.values()] == ["planned", "planned", "failed", "failed"]
    assert "no free water" in rows["on_land"]["error"]
    assert rows["bad_spacing"]["error"] == "attribute 'spacing' must be greater than 0, not -5"
    assert err.count("usvplan: error:") == 1 and "2 of 4 areas" in err
    # Each planned area's own warnings are printed too, named by the area, as its report records them.
    north = json.loads((out / "north_box" / "report.json").read_text())["warnings"]
    assert north and all(f"usvplan: warning: area north_box: {w}" in err for w in north)
    # The first area alone through ``usvplan plan``, its attribute as the option: the same files.
    single = _areas(tmp_path / "one.geojson", _feature(BOX, name="north box"))
    assert main(["plan", str(single), "--out", str(tmp_path / "one"), "--spacing", "200", *OPTS]) == 0
    for name in ("route.geojson", "route.gpx"):
        assert (out / "north_box" / name).read_bytes() == (tmp_path / "one" / name).read_bytes()
    report = json.loads((out / "paper_area" / "report.json").read_text())
    assert report["parameters"]["spacing_m"] == 283
    assert float(rows["paper_area"]["length_km"]) == pytest.approx(report["path"]["length_m"] / 1000, abs=1e-3)


def test_a_batch_goes_on_where_it_stopped(areas: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    main(["batch", str(areas), "--out", str(out), *OPTS])
    kept = (out / "north_box" / "route.geojson").stat().st_mtime_ns
    planned_before = (out / "paper_area" / "route.geojson").read_bytes()
    for p in (out / "paper_area").iterdir():
        p.unlink()
    main(["batch", str(areas), "--out", str(out), *OPTS])
    rows = _summary(out)
    assert rows["north_box"]["status"] == "done before"
    assert rows["paper_area"]["status"] == "planned"
    assert (out / "north_box" / "route.geojson").stat().st_mtime_ns == kept
    assert (out / "paper_area" / "route.geojson").read_bytes() == planned_before


def test_parallel_batch_gives_the_same_files(tmp_path: Path) -> None:
    areas = _areas(tmp_path / "two.geojson", _feature(BOX), _feature(PAPER))
    assert main(["batch", str(areas), "--out", str(tmp_path / "a"), *OPTS]) == 0
    assert main(["batch", str(areas), "--out", str(tmp_path / "b"), "--jobs", "2", *OPTS]) == 0
    assert sorted(p.name for p in (tmp_path / "a").iterdir()) == ["area-001", "area-002", "summary.csv"]
    for name in ("area-001/route.geojson", "area-002/route.gpx", "summary.csv"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()


def test_a_missing_areas_file_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["batch", str(tmp_path / "nope.gpkg"), "--out", str(tmp_path / "out"), *OPTS]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "nope.gpkg: no such file" in err[0]
    assert not (tmp_path / "out").exists()


def test_an_area_may_say_its_vehicle_turns_on_the_spot(tmp_path: Path) -> None:
    areas = _areas(
        tmp_path / "areas.geojson",
        _feature(BOX, name="radius"),
        _feature(BOX, name="pivot", turns_on_the_spot="yes"),
        _feature(BOX, name="unclear", turns_on_the_spot="maybe"),
    )
    out = tmp_path / "out"
    assert main(["batch", str(areas), "--out", str(out), "--spacing", "283", *OPTS]) == 2
    rows = _summary(out)
    assert [rows[n]["status"] for n in ("radius", "pivot", "unclear")] == ["planned", "planned", "failed"]
    assert "'maybe' is not true or false" in rows["unclear"]["error"]
    flags = {n: json.loads((out / n / "report.json").read_text())["parameters"]["turns_on_the_spot"] for n in ("radius", "pivot")}
    assert flags == {"radius": False, "pivot": True}
