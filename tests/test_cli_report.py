"""``usvplan plan``'s report.md and map.png, --min-coverage, -q/-v, --footprint and --no-fill."""

from __future__ import annotations

import json
import os
from pathlib import Path

import matplotlib.image
import pytest

from usvplan.cli import main

from .conftest import data_path

GOLDEN = Path(__file__).resolve().parent / "golden"


def bay(sample: Path) -> list[str]:
    return [
        "plan",
        str(sample / "dalian/dalian_bay_search.geojson"),
        "--chart",
        str(sample / "dalian/dalian_bay_gshhs_f.gpkg"),
        "--spacing",
        "283",
    ]


def annapolis(sample: Path) -> list[str]:
    return [
        "plan",
        str(sample / "areas/annapolis_search.geojson"),
        "--chart",
        str(data_path("enc/US5MD1MC/US5MD1MC.000")),
        "--min-depth",
        "0.5",
        "--spacing",
        "283",
    ]


def test_out_dir_holds_all_five_files(sample: Path, tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    out = tmp_path / "plan"
    assert main(bay(sample) + ["--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["map.png", "report.json", "report.md", "route.geojson", "route.gpx"]
    img = matplotlib.image.imread(out / "map.png")
    # Shaped to the area: the long side 1600 pixels (the bay is wider than tall).
    assert img.shape[1] == 1600 and 900 < img.shape[0] < 1600
    # The map is not blank: land, searched water, the route's dark blue.
    pixels = (img[::7, ::7, :3].reshape(-1, 3) * 255).round().astype(int)
    colours = {tuple(pixels[i]) for i in range(0, len(pixels), 13)}
    assert len(colours) > 6


def test_report_md_golden(sample: Path, tmp_path: Path) -> None:
    assert main(bay(sample) + ["--out", str(tmp_path), "-q", "--no-map"]) == 0
    got = (tmp_path / "report.md").read_text()
    golden = GOLDEN / "plan_dalian_bay_report.md"
    if os.environ.get("USVPLAN_REGEN_GOLDEN") == "1":
        golden.write_text(got)
        pytest.skip("golden report.md written")
    assert got == golden.read_text()
    rep = json.loads((tmp_path / "report.json").read_text())
    assert f"**{rep['coverage']['percent']:.2f} %**" in got
    assert f"{rep['path']['length_m'] / 1000:.2f} km" in got
    # The missed water's pieces are all counted; those drawn are the ones of a quarter of the footprint's radius squared or more.
    missed = rep["coverage"]["missed_areas"]
    assert missed["least_drawn_m2"] == pytest.approx(rep["coverage"]["footprint_radius_m"] ** 2 / 4.0, rel=1e-3)
    assert missed["patches_any_size"] >= missed["count"] >= 1
    assert f"in {missed['patches_any_size']} pieces: {missed['count']} of " in got


def test_min_coverage_exit_code(sample: Path, tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    # Whole-area lanes without gap-filling leave water unsearched behind the piers.
    args = annapolis(sample) + ["--no-fill", "--no-map", "-q", "--sweep", "lanes"]
    assert main(args + ["--out", str(tmp_path / "a"), "--min-coverage", "99.5"]) == 3
    err = capsys.readouterr().err
    assert "below --min-coverage 99.5" in err
    # The files are still written.
    rep = json.loads((tmp_path / "a/report.json").read_text())
    assert rep["coverage"]["percent"] < 99.5
    assert main(args + ["--out", str(tmp_path / "b"), "--min-coverage", "50"]) == 0
    assert main(args + ["--out", str(tmp_path / "c"), "--min-coverage", "101"]) == 2


def test_missed_areas_are_features_when_not_filled(sample: Path, tmp_path: Path) -> None:
    assert main(annapolis(sample) + ["--no-fill", "--no-map", "-q", "--sweep", "lanes", "--out", str(tmp_path)]) == 0
    rep = json.loads((tmp_path / "report.json").read_text())
    fc = json.loads((tmp_path / "route.geojson").read_text())
    missed = [f for f in fc["features"] if f["properties"]["kind"] == "missed_area"]
    assert len(missed) == rep["coverage"]["missed_areas"]["count"] > 0
    assert rep["coverage"]["gap_filling"]["points"] == 0


def test_footprint_disk_covers_more(sample: Path, tmp_path: Path) -> None:
    base = annapolis(sample) + ["--no-fill", "--no-map", "-q"]
    assert main(base + ["--out", str(tmp_path / "s")]) == 0
    assert main(base + ["--out", str(tmp_path / "d"), "--footprint", "disk"]) == 0
    swath = json.loads((tmp_path / "s/report.json").read_text())["coverage"]
    disk = json.loads((tmp_path / "d/report.json").read_text())["coverage"]
    assert disk["percent"] > swath["percent"]
    assert disk["footprint_radius_m"] == pytest.approx(200.0)
    assert disk["iamsar"]["coverage_factor"] == pytest.approx(400.0 / swath["iamsar"]["track_spacing_m"], rel=1e-3)


def test_quiet_and_verbose(sample: Path, tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    assert main(bay(sample) + ["--out", str(tmp_path / "q"), "-q", "--no-map"]) == 0
    assert capsys.readouterr().err == ""
    assert main(bay(sample) + ["--out", str(tmp_path / "v"), "-v", "--no-map", "--sweep", "lanes"]) == 0
    err = capsys.readouterr().err
    assert "simulate:" in err and "obstacle at" in err and "coverage" in err


def test_help_gives_units_and_defaults(capsys) -> None:  # type: ignore[no-untyped-def]
    assert main(["plan", "--help"]) == 0
    text = capsys.readouterr().out
    for opt, bit in (("--spacing", "metres"), ("--speed", "knots"), ("--safety", "[default: 20.0]"),
                     ("--resolution", "[default: 10.0]"), ("--min-coverage", "PCT"), ("--footprint", "[default: swath]")):
        assert opt in text and bit in text, opt


def test_on_the_annapolis_enc_no_tight_stretch_sails_nearer_land_than_the_safety_distance(sample: Path, tmp_path: Path) -> None:
    # The setting on the ENC. A lane ending in a notch of the shore, 15 m past where the way on heads
    # back out of it, was looped by the smoother and cut by a vehicle of the radius, 2.7 m from land at 15 m.
    args = ["plan", str(sample / "areas/annapolis_search.geojson"), "--chart", str(data_path("enc/US5MD1MC/US5MD1MC.000")),
            "-r", "10", "--min-depth", "2", "--safety", "15", "--spacing", "283", "--out", str(tmp_path), "--formats", "report", "-q"]
    assert main(args) == 0
    rep = json.loads((tmp_path / "report.json").read_text())
    sailed = rep["turning"]["sailed_at_radius"]
    assert sailed["stretches"] > 0 and sailed["stretches_within_safety"] == 0
    assert sailed["min_clearance_m"] >= 15.0 and rep["safety"]["min_clearance_m"] >= 15.0
    assert rep["coverage"]["percent"] >= 99.0
    assert not any("tight stretch" in w for w in rep["warnings"])
