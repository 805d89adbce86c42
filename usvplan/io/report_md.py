"""``report.md``: the plan as a search coordinator reads it.

Built from the same typed report as ``report.json`` (:class:`usvplan.report.Report`),
in words and tables, with no run time in it, so the same inputs give the
same text.
"""

from __future__ import annotations

import os

from usvplan.report import BypassNote, CoverageSection, Report, SailedAtRadius
from usvplan.units import NM_M

MAX_BYPASS_ROWS = 30


def _km2(m2: float | None) -> str:
    return "-" if m2 is None else f"{m2 / 1e6:.3f} km² ({m2 / NM_M**2:.3f} NM²)"


def _missed(cov: CoverageSection) -> str:
    """The missed water, its pieces, and those drawn on the map."""
    areas = cov.missed_areas
    if not cov.missed_m2:
        return "none"
    pieces = f"{_km2(cov.missed_m2)} in {areas.patches_any_size} piece{'' if areas.patches_any_size == 1 else 's'}"
    if not areas.count:
        return f"{pieces}, none of {_km2(areas.least_drawn_m2)} or more (none drawn on the map)"
    return f"{pieces}: {areas.count} of {_km2(areas.least_drawn_m2)} or more, drawn on the map, the largest {_km2(areas.largest_m2)}"


def _km(m: float | None) -> str:
    """A distance as mariners and engineers both read it: km and nautical miles."""
    return "-" if m is None else f"{m / 1000:.2f} km ({m / NM_M:.2f} NM)"


def _pct(v: float | None, nd: int = 2) -> str:
    return "-" if v is None else f"{v:.{nd}f} %"


def _m(v: float | None, nd: int = 0) -> str:
    return "-" if v is None else f"{v:,.{nd}f} m"


def _duration(seconds: float | None) -> str:
    if seconds is None:
        return "-"
    minutes = int(round(seconds / 60.0))
    h, mm = divmod(minutes, 60)
    return f"{h} h {mm:02d} min"


def render(report: Report) -> str:
    """The Markdown text of a report."""
    area_name = os.path.basename(report.inputs.area)
    p = report.parameters
    lines = [
        f"# Search plan: {area_name}",
        "",
        f"Planned by usvplan {report.usvplan} with the **{p.planner}** planner"
        + (" (Bezier-smoothed)" if p.smoothing else "")
        + ". Not for navigation: check every route against an official chart.",
        "",
    ]
    lines += _search(report) + _coverage(report) + _route(report) + _obstacles(report.bypasses)
    if report.files:
        lines += ["## Files", "", ", ".join(f"`{f}`" for f in report.files), ""]
    lines += ["## Warnings", ""]
    lines += [f"- {w}" for w in report.warnings] if report.warnings else ["None."]
    lines.append("")
    return "\n".join(lines)


def _search(r: Report) -> list[str]:
    p, g, lanes = r.parameters, r.grid, r.lanes
    lines = [
        "## Search",
        "",
        "| | |",
        "|---|---|",
        f"| Search area | {_km2(g.area_m2)} ({p.crs}, {p.resolution_m:g} m cells) |",
        f"| Charts | {', '.join(os.path.basename(c) for c in r.inputs.charts)} |",
    ]
    # The built-in coastline's licence asks for attribution wherever it is used.
    lines += [
        f"| Built-in coastline | {note.partition(': ')[2].rpartition(': ')[0]} |"
        for note in r.inputs.chart_notes
        if note.startswith("builtin:")
    ]
    if r.inputs.unknown:
        lines.append(f"| Unknown obstacles (sensor only) | {os.path.basename(r.inputs.unknown)} |")
    c = r.cells
    if c.one_pass:
        pattern = (
            f"one pass through water too narrow to turn back in: {lanes.sailed} legs, never turning back, "
            f"searching {p.spacing_m:g} m wide ({(p.spacing_m or 0.0) / NM_M:.3f} NM), first course {p.angle_deg:.1f}° true"
        )
    elif c.layout == "cells":
        pattern = (
            f"parallel track laid on the chart: {lanes.sailed} lanes in {c.count} boustrophedon blocks, "
            f"spacing {p.spacing_m:g} m ({(p.spacing_m or 0.0) / NM_M:.3f} NM), first course {p.angle_deg:.1f}° true"
        )
    else:
        pattern = (
            f"parallel track over the whole area: {lanes.sailed} of {lanes.count} lanes sailed, "
            f"spacing {p.spacing_m:g} m ({(p.spacing_m or 0.0) / NM_M:.3f} NM), "
            f"first course {p.angle_deg:.1f}° true"
        )
    return lines + [
        f"| Pattern | {pattern} |",
        *[f"| {'Commence search point' if k.name == 'CSP' else 'End'} ({k.name}) | {k.position} |" for k in r.marks],
        f"| Vehicle | {p.speed_kn:g} kn, turn rate {p.turn_rate_deg_s:g}°/s (radius {p.turn_radius_m:.1f} m"
        f"{', turns on the spot' if p.turns_on_the_spot else ''}), safety distance {p.safety_m:g} m |",
        f"| Sensor | range {p.sensor_range_m:g} m |",
        "",
    ]


def _coverage(r: Report) -> list[str]:
    cov = r.coverage
    iam = cov.iamsar
    lines = [
        "## Coverage",
        "",
        "| | |",
        "|---|---|",
        f"| Water to search (reachable, within the footprint of where the vehicle can go) | {_km2(cov.reachable_water_m2)} |",
        f"| Searched (within {cov.footprint_radius_m:.1f} m of the route, {cov.footprint}) | "
        f"{_km2(cov.covered_m2)}, **{_pct(cov.percent)}** |",
        f"| Missed | {_missed(cov)} |",
        f"| Water cut off from the area's sea (not searched) | {_km2(cov.unreachable_water_m2)} |",
        f"| Water out of the vehicle's reach at this safety distance (not searched) | {_km2(cov.out_of_reach_m2)} |",
    ]
    narrow = r.cells.too_narrow_to_turn_m2
    if narrow:
        lines.append(f"| Water up channels too narrow to turn back in (searched only as far as the footprint reaches) | {_km2(narrow)} |")
    if r.cells.visits_left_out:
        lines.append(f"| Gap visits and short lanes left out (a vehicle of the turning radius could not sail them clear of land) | "
                     f"{r.cells.visits_left_out} |")
    fill = cov.gap_filling
    if fill.before is not None:
        lines.append(f"| Before gap-filling | {_pct(fill.before.percent)} ({fill.points} gap-filling points sailed) |")
    return lines + [
        f"| Sweep width W, track spacing S, coverage factor C = W/S | {iam.sweep_width_m:.1f} m, "
        f"{iam.track_spacing_m:.1f} m, {iam.coverage_factor:.2f} |",
        f"| Probability of detection, inverse cube (ideal) | {100 * (iam.pod_inverse_cube or 0.0):.0f} % |",
        f"| Probability of detection, random search | {100 * (iam.pod_random_search or 0.0):.0f} % |",
        "",
    ]


def _route(r: Report) -> list[str]:
    p, path, safety, turning = r.parameters, r.path, r.safety, r.turning
    return [
        "## Route",
        "",
        "| | |",
        "|---|---|",
        f"| Length | {_km(path.length_m)} |",
        f"| Lower bound (water to search / S) | {_km(path.lower_bound_m)}: "
        f"the route is {_ratio(path.length_m, path.lower_bound_m)} of it |",
        f"| Planned transits between blocks, gap-filling visits | {_km(path.transit_length_m)}, "
        f"{_km(path.coast_pass_length_m)} |",
        f"| Time at {p.speed_kn:g} kn | {_duration(path.duration_s)} |",
        f"| Obstacles met | {path.hit_points} (bypasses {(path.bypass_length_m or 0.0) / 1000:.2f} km) |",
        f"| Turns over 30° | {path.turns} |",
        f"| Closest approach to an obstacle | {_m(safety.min_clearance_m, 1)} (safety distance {safety.safety_m:g} m) |",
        f"| Sharpest turn | {'-' if turning.max_turn_deg is None else f'{turning.max_turn_deg:.1f}°'} |",
        f"| Turning radius {turning.turn_radius_m:g} m held | {'yes' if turning.satisfied else 'no'} |",
        *_sailed(turning.sailed_at_radius, safety.safety_m),
        f"| Outside the search area | {(path.outside_area_length_m or 0.0) / 1000:.2f} km, at most {_m(path.outside_area_max_m)} |",
        f"| GPX | {path.gpx_routes} chained route{'' if path.gpx_routes == 1 else 's'}, {path.gpx_route_points} points |"
        if path.gpx_routes
        else f"| GPX | not written ({path.gpx_route_points} turn points) |",
        "",
    ]


def _sailed(sa: SailedAtRadius | None, safety_m: float | None) -> list[str]:
    """The tight turns as a vehicle that turns no tighter than the radius sails them (:mod:`usvplan.sailed`)."""
    if sa is None or not sa.stretches:
        return []
    within = f"; {sa.stretches_within_safety} nearer than the safety distance {safety_m:g} m" if sa.stretches_within_safety else ""
    return [f"| Tight turns, as a vehicle of that radius sails them | {sa.stretches}: up to {_m(sa.max_deviation_m, 1)} off the route, "
            f"{_m(sa.min_clearance_m, 1)} from the nearest obstacle{within} |"]


def _ratio(length: float | None, bound: float | None) -> str:
    if not length or not bound:
        return "-"
    return f"{length / bound:.2f} x"


def _border(b: BypassNote, value: float | None) -> str:
    if value is not None:
        return _m(value)
    return "∞" if b.mode in ("1", "2", "3") else "-"


def _obstacles(byp: list[BypassNote]) -> list[str]:
    if not byp:
        return []
    lines = [
        "## Obstacles met",
        "",
        "| # | lane | mode | side | L_r | L_l | bypass | outcome |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for b in byp[:MAX_BYPASS_ROWS]:
        lines.append(
            f"| {b.bypass} | {b.lane if b.lane is not None else 'transit'} | {b.mode} | {b.side} | "
            f"{_border(b, b.l_r_m)} | {_border(b, b.l_l_m)} | {_m(b.length_m)} | {b.outcome} |"
        )
    if len(byp) > MAX_BYPASS_ROWS:
        lines.append(f"| ... | {len(byp) - MAX_BYPASS_ROWS} more in report.json | | | | | | |")
    return lines + [""]


def write_report_md(path: str | os.PathLike[str], report: Report) -> None:
    """Write ``report.md``."""
    with open(path, "w", encoding="utf-8", newline="\n") as fh:
        fh.write(render(report))
