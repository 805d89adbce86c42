"""``usvplan compare``: the planners on one plan, and the paper's comparisons reproduced."""

from __future__ import annotations

import csv
import io
import os
import re
from pathlib import Path

import pytest

from usvplan import scenarios
from usvplan.cli import main
from usvplan.compare import check_planners, compare, row_of
from usvplan.errors import ParameterError

ROOT = Path(__file__).resolve().parent.parent
AREA = ROOT / "sample_data/dalian/dalian_bay_search.geojson"
CHART = ROOT / "sample_data/dalian/dalian_bay_gshhs_f.gpkg"


@pytest.fixture(scope="module")
def convex() -> list:  # type: ignore[type-arg]
    env = scenarios.environment("convex")
    return compare(env.world, env.world.area, env.params("improved"), ["improved", "traditional", "bug2"])


def test_every_planner_sails_the_same_global_plan(convex: list) -> None:  # type: ignore[type-arg]
    lanes = [tuple((ln.start, ln.end) for ln in run.mission.plan.lanes) for run in convex]
    assert len(lanes) == 3 and lanes[0] == lanes[1] == lanes[2]
    assert [r.planner for r in convex] == ["improved", "traditional", "bug2"]


def test_rows_hold_each_missions_figures(convex: list) -> None:  # type: ignore[type-arg]
    for run in convex:
        row = row_of(run)
        m = run.mission
        assert row.length_m == m.metrics.length_m and row.hit_points == len(m.sim.bypasses) > 0
        assert row.coverage_pct == m.coverage.percent and 0 <= row.coverage_pct <= 100
        assert row.completed == all(e.bypass.outcome == "left" for e in m.sim.bypasses)
    improved, traditional, bug2 = (row_of(r) for r in convex)
    # The improved Bug keeps the safety distance; the contact planners touch the obstacles.
    assert improved.min_clearance_m >= scenarios.SAFETY - 0.05
    assert traditional.min_clearance_m < 1.0 and bug2.min_clearance_m < 1.0
    # Smoothing: a smaller spread of point angles than the unsmoothed contact follower.
    assert improved.point_angle_std_deg < traditional.point_angle_std_deg


def test_unknown_planners_are_refused() -> None:
    with pytest.raises(ParameterError, match="'astar' is not a planner"):
        check_planners(["improved", "astar"])
    assert check_planners(["bug2", "bug2", "improved"]) == ("bug2", "improved")


def test_compare_on_a_chart_writes_table_csv_and_routes(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "c"
    args = [os.fspath(AREA), "--chart", os.fspath(CHART), "--spacing", "283", "--sweep", "lanes", "--planners", "improved,bug2"]
    assert main(["compare", *args, "--out", os.fspath(out), "-q"]) == 0
    printed = capsys.readouterr().out
    assert sorted(p.name for p in out.iterdir()) == ["compare.csv", "compare.md", "routes.png"]
    assert (out / "compare.md").read_text() == printed
    rows = list(csv.DictReader(io.StringIO((out / "compare.csv").read_text())))
    assert [r["planner"] for r in rows] == ["improved", "bug2"]
    for r in rows:
        # The Markdown carries the CSV's figures, rounded.
        assert f"| {r['planner']} | {r['hit_points']} | {float(r['length_m']):.2f} |" in printed
    assert float(rows[0]["min_clearance_m"]) > float(rows[1]["min_clearance_m"])


def test_compare_paper_prints_the_papers_tables_beside_ours(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["compare", "--paper", "--planners", "improved,traditional", "--repeats", "1", "-q"]) == 0
    text = capsys.readouterr().out
    for heading in ("Mode 1 (the paper's table 3)", "table 4", "Mode 3 (the paper's table 5)", "table 6",
                    "environment 1 (convex)", "environment 2 (concave)"):
        assert heading in text
    # The paper's improved Bug path lengths, and ours within 10 % of them.
    for paper_len in (167.57, 525.86):
        row = next(ln for ln in text.splitlines() if ln.startswith("| improved |") and f"| {paper_len:.2f} |" in ln)
        ours = float(row.split("|")[4])
        assert abs(ours - paper_len) / paper_len < 0.1


@pytest.mark.parametrize(
    "args, option",
    [(["--paper", os.fspath(AREA)], "--paper"), ([], "AREA"), ([os.fspath(AREA), "--chart", os.fspath(CHART), "--planners", "astar"], "--planners")],
)
def test_bad_compare_arguments(args: list[str], option: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["compare", *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and option in err[0] and re.match("usvplan: error: ", err[0])
