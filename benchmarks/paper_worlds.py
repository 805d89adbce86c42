"""The four planners on the paper's two worlds, beside the paper's tables 3-6.

Run: ``python benchmarks/paper_worlds.py [--repeats 5] [--markdown]``.
With ``--markdown`` it prints the tables of ``docs/paper_comparison.md``.
Running times are medians of ``--repeats`` runs of the whole mission
(true world, simulation, route, smoothing, metrics) in this process, on this
machine; the paper's are MATLAB's on its own.
"""

from __future__ import annotations

import argparse
import statistics
import time

from usvplan import scenarios
from usvplan.pipeline import Mission, sail_line

PLANNERS = ("bug2", "traditional", "expanded", "improved")


def run(world: str, planner: str, repeats: int) -> tuple[Mission, float]:
    pw = scenarios.mode1() if world == "mode1" else scenarios.mode3()
    times = []
    m = None
    for _ in range(repeats):
        t = time.perf_counter()
        m = sail_line(pw.world, pw.start, pw.end, pw.params(planner))
        times.append((time.perf_counter() - t) * 1000.0)
    assert m is not None
    return m, statistics.median(times)


def fmt(v: float | None, nd: int = 2) -> str:
    return "-" if v is None else f"{v:.{nd}f}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--markdown", action="store_true")
    args = ap.parse_args()
    for world, table in (("mode1", "3"), ("mode3", "5")):
        paper = scenarios.PAPER_TABLES[world]
        print(f"\n### {'Mode 1' if world == 'mode1' else 'Mode 3'} (the paper's table {table})\n")
        print("| planner | mode | hit, leave | path length | bypass length | time (ms) | paper: hits | paper: path | paper: bypass | paper: ms |")
        print("|---|---|---|---|---|---|---|---|---|---|")
        results = {}
        for planner in PLANNERS:
            m, ms = run(world, planner, args.repeats)
            results[planner] = m
            ev = m.sim.bypasses[0] if m.sim.bypasses else None
            hits = "-"
            if ev is not None:
                leave = ev.bypass.leave
                hits = f"({ev.hit[0]:.0f}, {ev.hit[1]:.0f}), " + (f"({leave[0]:.0f}, {leave[1]:.0f})" if leave else "-")
            p = paper.get(planner)
            ph = ", ".join(f"({a}, {b})" for a, b in p["hits"]) if p else "-"
            print(
                f"| {planner} | {ev.bypass.mode if ev else '-'} | {hits} | {fmt(m.metrics.length_m)} | "
                f"{fmt(m.metrics.bypass_length_m)} | {fmt(ms, 1)} | {ph} | "
                f"{fmt(p['path_length'] if p else None)} | {fmt(p['bypass_length'] if p else None)} | "
                f"{fmt(p['time_ms'] if p else None, 3)} |"
            )
        imp = results["improved"]
        table_s = "4" if world == "mode1" else "6"
        ps = scenarios.PAPER_SMOOTHNESS[world]
        print(f"\nSmoothness of the improved planner's bypass (the paper's table {table_s}):\n")
        print("| | points angle std (deg) | points angle var (deg2) | course angle std (deg) | course angle var (deg2) | mean corner angle (deg) | min corner angle (deg) |")
        print("|---|---|---|---|---|---|---|")
        for label, sm, pp in (
            ("before smoothing", imp.raw.metrics.smoothness, ps["before"]),
            ("after smoothing", imp.metrics.smoothness, ps["after"]),
        ):
            print(
                f"| usvplan, {label} | {fmt(sm.point_angle_std_deg, 4)} | {fmt(sm.point_angle_var_deg2, 4)} | "
                f"{fmt(sm.course_angle_std_deg, 4)} | {fmt(sm.course_angle_var_deg2, 4)} | "
                f"{fmt(sm.corner_angle_mean_deg)} | {fmt(sm.corner_angle_min_deg)} |"
            )
            print(
                f"| paper, {label} | {pp['point_angle_std_deg']} | {pp['point_angle_var_deg2']} | "
                f"{pp['course_angle_std_deg']} | {pp['course_angle_var_deg2']} | {pp['corner_angle_mean_deg']} | - |"
            )


if __name__ == "__main__":
    main()
