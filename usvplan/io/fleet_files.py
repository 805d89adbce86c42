"""A fleet's own files: ``fleet.geojson``, ``report.json``, ``report.md`` and ``map.png`` beside the vehicles' folders.

Each vehicle's plan is written into a folder of its name by
:func:`usvplan.io.plan_files.write_plan`, as a single plan would be; these
are the files that speak for the whole fleet.
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from shapely.geometry import LineString
from shapely.geometry.base import BaseGeometry

from usvplan import __version__
from usvplan.crs import WGS84, to_crs, transformer
from usvplan.fleet import cut_off_m2
from usvplan.geometry import Points
from usvplan.io.fleet_plan import FleetResult, whole_area_warnings
from usvplan.io.geojson import STYLE, dumps, feature_collection
from usvplan.report import rounded
from usvplan.world import GridWorld

#: One colour per vehicle, in the fleet's order (colour-blind safe first, then repeated darker).
COLOURS = ("#0072b2", "#d55e00", "#009e73", "#cc79a7", "#e69f00", "#56b4e9", "#000000", "#f0e442")


def colour_of(k: int) -> str:
    """The colour of the fleet's ``k``-th vehicle."""
    return COLOURS[k % len(COLOURS)]


@dataclass(frozen=True)
class VehicleRow:
    """One vehicle's line of the fleet report."""

    name: str
    folder: str
    speed_kn: float
    sensor_range_m: float
    spacing_m: float
    sweep_width_m: float
    sub_area_km2: float | None
    water_km2: float | None
    length_km: float | None
    duration_h: float | None
    coverage_pct: float | None
    pod: float | None
    warnings: int


@dataclass(frozen=True)
class FleetFigures:
    """The fleet's figures."""

    vehicles: int
    completion_h: float | None
    imbalance: float | None
    union_coverage_pct: float | None
    union_water_km2: float | None
    unreachable_water_km2: float | None
    total_length_km: float | None
    split_rounds: int
    first_imbalance: float | None
    imbalance_by_round: tuple[float | None, ...]
    cut_bearing_deg: float | None


@dataclass(frozen=True)
class FleetReport:
    """What ``report.json`` says of a fleet's plan."""

    area: str
    charts: tuple[str, ...]
    fleet: FleetFigures
    vehicles: tuple[VehicleRow, ...]
    warnings: tuple[str, ...]
    runtime_s: float | None

    def as_dict(self) -> dict[str, Any]:
        """The report as JSON values."""
        return {"usvplan": __version__, "kind": "fleet", **asdict(self)}


def fleet_report(result: FleetResult, runtime_s: float) -> FleetReport:
    """The report of a fleet's plan."""
    rows = []
    for v, part, o in zip(result.vehicles, result.parts, result.outcomes):
        m = o.mission
        rows.append(VehicleRow(
            name=v.name, folder=v.name, speed_kn=v.speed_kn, sensor_range_m=m.params.sensor.range_m,
            spacing_m=m.plan.spacing_m, sweep_width_m=rounded(m.coverage.sweep_width_m) or 0.0,
            sub_area_km2=rounded(part.area / 1e6, 3), water_km2=rounded(m.coverage.reachable_water_m2 / 1e6, 3),
            length_km=rounded(m.metrics.length_m / 1000.0, 3), duration_h=rounded(m.metrics.duration_s / 3600.0, 3),
            coverage_pct=rounded(m.coverage.percent, 2), pod=rounded(m.coverage.pod_ideal, 4),
            warnings=len(o.info.warnings),
        ))
    figures = FleetFigures(
        vehicles=len(rows),
        completion_h=rounded(result.completion_s / 3600.0, 3),
        imbalance=rounded(result.imbalance, 3),
        union_coverage_pct=rounded(result.union.percent, 2),
        union_water_km2=rounded(result.union.water_m2 / 1e6, 3),
        unreachable_water_km2=rounded(cut_off_m2(result.split_world.world) / 1e6, 3),
        total_length_km=rounded(sum(o.mission.metrics.length_m for o in result.outcomes) / 1000.0, 3),
        split_rounds=result.rounds,
        first_imbalance=rounded(result.first_imbalance, 3),
        imbalance_by_round=tuple(rounded(h, 3) for h in result.history),
        cut_bearing_deg=rounded(result.bearing_deg, 1),
    )
    warnings = tuple(f"{o.name}: {w}" for o in result.outcomes for w in o.info.warnings)
    first = result.outcomes[0].info
    return FleetReport(
        area=result.split_world.area_input.source, charts=first.charts, fleet=figures, vehicles=tuple(rows),
        warnings=warnings + fleet_warnings(result), runtime_s=rounded(runtime_s, 2),
    )


def fleet_warnings(result: FleetResult) -> tuple[str, ...]:
    """Where the fleet's plan falls short: the whole area mostly land (the files swapped?), out of balance, the union's
    coverage below 99 %, water cut off from the sea."""
    out = list(whole_area_warnings(result.split_world))
    if result.imbalance > 1.1:
        out.append(f"the vehicles' search times differ by {result.imbalance:.2f} x (longest / shortest), more than 1.1")
    if result.union.percent < 99.0:
        out.append(f"the fleet's routes together cover {result.union.percent:.2f} % of the reachable water, under 99 %")
    return tuple(out)


def write_fleet_report(path: str | os.PathLike[str], report: FleetReport) -> None:
    """``report.json``: indented JSON with a trailing newline."""
    with open(path, "w", encoding="utf-8", newline="\n") as fh:
        json.dump(report.as_dict(), fh, indent=2, ensure_ascii=False, allow_nan=False)
        fh.write("\n")


def write_fleet_report_md(path: str | os.PathLike[str], report: FleetReport) -> None:
    """``report.md``: the fleet's figures and a table of the vehicles."""
    f = report.fleet
    lines = [
        f"# Fleet search plan: {os.path.basename(report.area)}",
        "",
        f"{f.vehicles} vehicles; the last one done after **{f.completion_h:.2f} h**; imbalance (longest / shortest) "
        f"**{f.imbalance:.3f}**; the routes together cover **{f.union_coverage_pct:.2f} %** of "
        f"{f.union_water_km2:.3f} km2 of reachable water ({f.unreachable_water_km2:.3f} km2 of the area's water is cut off "
        f"from its sea and left out); {f.total_length_km:.1f} km sailed in all.",
        "",
        f"Split: {f.split_rounds} round(s), imbalance by round {', '.join(f'{h:.3f}' for h in f.imbalance_by_round if h is not None)}; "
        f"the plan of the earliest completion kept; cuts along lanes at "
        f"{f.cut_bearing_deg:g} deg grid.",
        "",
        "| vehicle | speed kn | S m | W m | sub-area km2 | water km2 | route km | time h | coverage % | POD |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in report.vehicles:
        lines.append(
            f"| {r.name} | {r.speed_kn:g} | {r.spacing_m:g} | {r.sweep_width_m:g} | {r.sub_area_km2:.3f} | "
            f"{r.water_km2:.3f} | {r.length_km:.2f} | {r.duration_h:.2f} | {r.coverage_pct:.2f} | {r.pod:.3f} |"
        )
    lines += ["", "Each vehicle's own files and report are in the folder of its name.", ""]
    if report.warnings:
        lines += ["## Warnings", ""] + [f"- {w}" for w in report.warnings] + [""]
    lines += ["Not for navigation.", ""]
    with open(path, "w", encoding="utf-8", newline="\n") as fh:
        fh.write("\n".join(lines))


def fleet_features(result: FleetResult) -> dict[str, Any]:
    """The fleet's FeatureCollection (WGS 84): the area, each vehicle's sub-area and route."""
    crs = result.split_world.crs
    to_ll = transformer(crs, WGS84)
    feats: list[tuple[Any, dict[str, Any]]] = [
        (to_crs(result.split_world.area_local, crs, WGS84), {"kind": "area", "name": "search area", **STYLE["area"]})
    ]
    for k, (v, part, o) in enumerate(zip(result.vehicles, result.parts, result.outcomes)):
        colour = colour_of(k)
        feats.append((to_crs(part, crs, WGS84), {
            "kind": "sub_area", "vehicle": v.name, "area_m2": rounded(part.area),
            "stroke": colour, "fill": colour, "fill-opacity": 0.12,
        }))
        route = np.asarray(o.mission.route)
        if len(route) >= 2:
            lon, lat = to_ll.transform(route[:, 0], route[:, 1])
            feats.append((LineString(np.column_stack([lon, lat])), {
                "kind": "route", "vehicle": v.name, "length_m": rounded(o.mission.metrics.length_m),
                "duration_s": rounded(o.mission.metrics.duration_s), "stroke": colour, "stroke-width": 2,
            }))
    return feature_collection(feats)


def write_fleet_geojson(path: str | os.PathLike[str], result: FleetResult) -> None:
    """``fleet.geojson``."""
    with open(path, "w", encoding="utf-8", newline="\n") as fh:
        fh.write(dumps(fleet_features(result)))


def write_fleet_map(path: str | os.PathLike[str], result: FleetResult, title: str) -> None:
    """``map.png``: the chart, each sub-area and route in its vehicle's colour."""
    labels = [
        f"{v.name}: {o.mission.metrics.length_m / 1000:.0f} km, {o.mission.metrics.duration_s / 3600:.1f} h, {o.mission.coverage.percent:.1f} %"
        for v, o in zip(result.vehicles, result.outcomes)
    ]
    write_parts_map(path, result.split_world.world, list(result.parts), [np.asarray(o.mission.route) for o in result.outcomes],
                    labels, title)


def write_parts_map(
    path: str | os.PathLike[str], world: GridWorld, parts: Sequence[BaseGeometry], routes: Sequence[Points], labels: Sequence[str],
    title: str, joins: Sequence[Points] = (),
) -> None:
    """A map of sub-areas (or tiles) and their routes, one colour each, on the chart of ``world``; ``joins`` in black."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.colors import ListedColormap
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D

    west, south, east, north = world.spec.bounds
    aspect = (east - west) / (north - south)
    fig = Figure(figsize=(9.0, max(4.0, min(12.0, 9.0 / aspect + 1.2))), dpi=120)
    FigureCanvasAgg(fig)
    ax = fig.add_axes((0.04, 0.12, 0.92, 0.8))
    classes = np.where(world.free, 1, 0).astype(np.uint8)
    classes[world.nodata] = 2
    ax.imshow(classes, extent=(west, east, south, north), origin="upper", interpolation="nearest",
              cmap=ListedColormap(["#d9c89e", "#eef4fa", "#bdbdbd"]), vmin=0, vmax=2)
    handles = []
    for k, (part, route, label) in enumerate(zip(parts, routes, labels)):
        colour = colour_of(k)
        for poly in getattr(part, "geoms", [part]):
            if poly.geom_type == "Polygon":
                x, y = poly.exterior.xy
                ax.fill(x, y, color=colour, alpha=0.12, lw=0)
                ax.plot(x, y, color=colour, lw=1.0)
        if len(route):
            ax.plot(route[:, 0], route[:, 1], color=colour, lw=0.7)
        handles.append(Line2D([], [], color=colour, lw=2, label=label))
    for j in joins:
        ax.plot(j[:, 0], j[:, 1], color="black", lw=1.2, ls="--")
    if joins:
        handles.append(Line2D([], [], color="black", lw=1.2, ls="--", label="transit between tiles"))
    ax.set_xlim(west, east)
    ax.set_ylim(south, north)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    ax.set_title(title, fontsize=11)
    fig.legend(handles=handles, loc="lower center", ncol=min(4, len(handles)), fontsize=8, frameon=False)
    fig.savefig(os.fspath(path), format="png", dpi=120)
