"""``usvplan compare``'s files: the table (Markdown and CSV) and the routes side by side (PNG)."""

from __future__ import annotations

import csv
import io
import math
import os
from collections.abc import Sequence

from usvplan.compare import PlannerRun, Row

#: Columns: (header, field, decimals); ``None`` decimals for text.
COLUMNS: tuple[tuple[str, str, int | None], ...] = (
    ("planner", "planner", None),
    ("hit points", "hit_points", 0),
    ("path length (m)", "length_m", 2),
    ("bypass length (m)", "bypass_length_m", 2),
    ("time (s)", "seconds", 3),
    ("coverage (%)", "coverage_pct", 2),
    ("min clearance (m)", "min_clearance_m", 2),
    ("point angle std (deg)", "point_angle_std_deg", 2),
    ("course angle std (deg)", "course_angle_std_deg", 2),
    ("sharpest corner (deg)", "sharpest_corner_deg", 1),
    ("completed", "completed", None),
    ("failures", "failures", None),
)


def _cell(row: Row, field: str, decimals: int | None) -> str:
    value = getattr(row, field)
    if isinstance(value, bool):
        return "yes" if value else "no"
    if decimals is None:
        return str(value) or "-"
    if isinstance(value, float) and not math.isfinite(value):
        return "-"
    return f"{value:.{decimals}f}"


def table_markdown(rows: Sequence[Row]) -> str:
    """The rows as a Markdown table."""
    lines = ["| " + " | ".join(h for h, _, _ in COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
    lines += ["| " + " | ".join(_cell(r, f, d) for _, f, d in COLUMNS) + " |" for r in rows]
    return "\n".join(lines) + "\n"


def table_csv(rows: Sequence[Row]) -> str:
    """The rows as CSV, one header line (field names), numbers in full."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow([f for _, f, _ in COLUMNS])
    for r in rows:
        w.writerow([("yes" if getattr(r, f) else "no") if isinstance(getattr(r, f), bool) else getattr(r, f) for _, f, _ in COLUMNS])
    return buf.getvalue()


def write_routes_png(path: str | os.PathLike[str], runs: Sequence[PlannerRun], title: str, rows: Sequence[Row]) -> None:
    """Draw every planner's route on its own panel, side by side (three a row), as the paper's figures 11, 16 and 23."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from usvplan.io.mapplot import DPI, draw_panel, panel_legend

    n = len(runs)
    cols = min(n, 3)
    nrows = math.ceil(n / cols)
    west, south, east, north = runs[0].mission.world.spec.bounds
    aspect = (north - south) / (east - west)
    panel_w = 16.0 / cols
    fig = Figure(figsize=(16.0, nrows * panel_w * aspect + 1.4), dpi=DPI)
    FigureCanvasAgg(fig)
    for k, (run, row) in enumerate(zip(runs, rows)):
        ax = fig.add_subplot(nrows, cols, k + 1)
        label = f"{run.planner}: {row.coverage_pct:.2f} %, {row.length_m:,.0f} m" + ("" if row.completed else " (not completed)")
        draw_panel(ax, run.mission, label)
    fig.suptitle(title, fontsize=12)
    fig.legend(handles=panel_legend(), loc="lower center", ncol=8, fontsize=9, frameon=False)
    fig.subplots_adjust(left=0.02, right=0.98, top=1.0 - 0.5 / fig.get_figheight(), bottom=0.6 / fig.get_figheight(),
                        wspace=0.05, hspace=0.15)
    fig.savefig(os.fspath(path), format="png", dpi=DPI)


def _f(v: float | None, nd: int = 2) -> str:
    return "-" if v is None or (isinstance(v, float) and not math.isfinite(v)) else f"{v:.{nd}f}"


def line_table_markdown(world: str, runs: Sequence[PlannerRun], paper: dict[str, dict[str, object]]) -> str:
    """A table in the layout of the paper's tables 3 and 5: ours, then the paper's figures beside them."""
    lines = [
        "| planner | mode | hit, leave | path length | bypass length | time (ms) | paper: hits | paper: path | paper: bypass | paper: ms |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for run in runs:
        m = run.mission
        ev = m.sim.bypasses[0] if m.sim.bypasses else None
        hits = "-"
        if ev is not None:
            leave = ev.bypass.leave
            hits = f"({ev.hit[0]:.0f}, {ev.hit[1]:.0f}), " + (f"({leave[0]:.0f}, {leave[1]:.0f})" if leave else "-")
        p = paper.get(run.planner)
        ph = ", ".join(f"({a}, {b})" for a, b in p["hits"]) if p else "-"  # type: ignore[attr-defined]
        lines.append(
            f"| {run.planner} | {ev.bypass.mode if ev else '-'} | {hits} | {_f(m.metrics.length_m)} | "
            f"{_f(m.metrics.bypass_length_m)} | {_f(run.seconds * 1000.0, 1)} | {ph} | "
            f"{_f(p['path_length'] if p else None)} | {_f(p['bypass_length'] if p else None)} | "  # type: ignore[arg-type]
            f"{_f(p['time_ms'] if p else None, 3)} |"  # type: ignore[arg-type]
        )
    return "\n".join(lines) + "\n"


def smoothness_table_markdown(run: PlannerRun, paper: dict[str, dict[str, float]]) -> str:
    """A table in the layout of the paper's tables 4 and 6: the smoothness before and after smoothing, ours and the paper's."""
    lines = [
        "| | points angle std (deg) | points angle var (deg2) | course angle std (deg) | course angle var (deg2) | mean corner angle (deg) | min corner angle (deg) |",
        "|---|---|---|---|---|---|---|",
    ]
    m = run.mission
    for label, sm, pp in (("before smoothing", m.raw.metrics.smoothness, paper["before"]),
                          ("after smoothing", m.metrics.smoothness, paper["after"])):
        lines.append(
            f"| usvplan, {label} | {_f(sm.point_angle_std_deg, 4)} | {_f(sm.point_angle_var_deg2, 4)} | "
            f"{_f(sm.course_angle_std_deg, 4)} | {_f(sm.course_angle_var_deg2, 4)} | {_f(sm.corner_angle_mean_deg)} | "
            f"{_f(sm.corner_angle_min_deg)} |"
        )
        lines.append(
            f"| paper, {label} | {pp['point_angle_std_deg']} | {pp['point_angle_var_deg2']} | {pp['course_angle_std_deg']} | "
            f"{pp['course_angle_var_deg2']} | {pp['corner_angle_mean_deg']} | - |"
        )
    return "\n".join(lines) + "\n"
