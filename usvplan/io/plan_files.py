"""A mission's files: ``route.geojson``, ``route.gpx`` and ``report.json``.

They take the typed results (:class:`usvplan.mission.Mission`,
:class:`usvplan.report.Report`), never the pipeline's internals.

Everything arrives in the local metric CRS and is converted to WGS 84 here,
once. Outputs are deterministic for the same inputs (no wall-clock time in
GeoJSON or GPX unless asked for; the report's ``runtime_s`` is the one
figure that varies from run to run).
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import hashlib
import json
import os
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

import numpy as np
import numpy.typing as npt
from pyproj import CRS
from shapely.geometry import LineString, Point
from shapely.geometry.base import BaseGeometry

from usvplan import __version__
from usvplan.crs import WGS84, crs_label, to_crs, transformer
from usvplan.errors import ParameterError
from usvplan.io.atomic import OutputSet
from usvplan.io.exports import ExportRoute, write_text
from usvplan.io.geojson import STYLE, dumps, feature_collection
from usvplan.io.gpx import GpxPlan, GpxWaypoint, write_gpx
from usvplan.io.plan_exports import (
    DEFAULT_FORMATS,
    EXPORTED,
    SINGLE_FILES,
    SPLIT_FILES,
    ExportOptions,
    export_texts,
    family,
)
from usvplan.io.report_md import write_report_md
from usvplan.mission import Mission
from usvplan.report import Report, RunInfo, build_report, rounded


def _lonlat(points: npt.ArrayLike, crs: CRS) -> npt.NDArray[np.float64]:
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    if not len(p):
        return p
    lon, lat = transformer(crs, WGS84).transform(p[:, 0], p[:, 1])
    return np.column_stack([lon, lat])


def guid_seed(mission: Mission, info: RunInfo) -> str:
    """A seed for the GPX GUIDs derived from the inputs: the same plan, the same GUIDs."""
    m = mission
    key = {
        "area": m.world.area.wkt,
        "charts": [os.path.basename(c) for c in info.charts],
        "unknown": None if info.unknown is None else os.path.basename(info.unknown),
        "crs": crs_label(info.crs),
        "sweep": [m.params.sweep.spacing_m, m.params.sweep.angle_deg, m.params.sweep.start],
        "planner": m.params.planner,
        "resolution": m.world.spec.resolution,
        "safety": m.world.safety_m,
    }
    return hashlib.sha256(json.dumps(key, sort_keys=True, default=str).encode()).hexdigest()[:32]


def mission_features(mission: Mission, crs: CRS) -> dict[str, Any]:
    """The GeoJSON FeatureCollection of a mission (RFC 7946, WGS 84).

    Features, each with a ``kind``: ``area``, ``lane`` (one per lane, skipped
    ones with their reason), ``track`` (the simulated positions), ``route``
    (the path to sail), ``csp``, ``end``, ``hit_point`` and ``leave_point``
    (one per bypass).
    """
    m = mission
    feats: list[tuple[BaseGeometry, Mapping[str, Any]]] = []
    feats.append((to_crs(m.world.area, crs, WGS84), {"kind": "area", "name": "search area", **STYLE["area"]}))
    for lane in m.plan.lanes:
        a = lane.start if lane.skipped is None else lane.clipped_start
        b = lane.end if lane.skipped is None else lane.clipped_end
        assert a is not None and b is not None
        props: dict[str, Any] = {
            "kind": "lane",
            "number": lane.number,
            "offset_m": rounded(lane.offset_m),
            "length_m": rounded(lane.length_m),
            "status": "planned" if lane.skipped is None else "skipped",
        }
        if lane.skipped is not None:
            props["reason"] = lane.skipped
        feats.append((LineString(_lonlat([a, b], crs)), {**props, **STYLE["lane"]}))
    if len(m.track) >= 2:
        feats.append((LineString(_lonlat(m.track, crs)), {"kind": "track", "name": "simulated track", **STYLE["track"]}))
    if len(m.route) >= 2:
        feats.append(
            (
                LineString(_lonlat(m.route, crs)),
                {
                    "kind": "route",
                    "name": "search route",
                    "planner": m.params.planner,
                    "length_m": rounded(m.metrics.length_m),
                    "duration_s": rounded(m.metrics.duration_s),
                    **STYLE["route"],
                },
            )
        )
    if m.plan.csp is not None:
        feats.append((Point(_lonlat([m.plan.csp], crs)[0]), {"kind": "csp", "name": "CSP", **STYLE["csp"]}))
    if len(m.route):
        feats.append((Point(_lonlat([m.route[-1]], crs)[0]), {"kind": "end", "name": "END", **STYLE["end"]}))
    for k, poly in enumerate(m.coverage.missed_areas, start=1):
        feats.append(
            (
                to_crs(poly, crs, WGS84),
                {"kind": "missed_area", "number": k, "area_m2": rounded(poly.area), **STYLE["missed_area"]},
            )
        )
    for k, ev in enumerate(m.sim.bypasses, start=1):
        bp = ev.bypass
        common = {
            "bypass": k,
            "lane": ev.lane,
            "mode": bp.mode,
            "side": bp.side,
            "outcome": bp.outcome,
            "length_m": rounded(bp.length_m),
        }
        feats.append((Point(_lonlat([ev.hit], crs)[0]), {"kind": "hit_point", **common, **STYLE["hit_point"]}))
        if bp.leave is not None:
            feats.append((Point(_lonlat([bp.leave], crs)[0]), {"kind": "leave_point", **common, **STYLE["leave_point"]}))
    return feature_collection(feats)


def write_mission_geojson(target: str | os.PathLike[str] | TextIO, mission: Mission, crs: CRS) -> None:
    """Write the mission's FeatureCollection to a path or a text stream."""
    text = dumps(mission_features(mission, crs))
    if isinstance(target, (str, os.PathLike)):
        with open(target, "w", encoding="utf-8", newline="\n") as fh:
            fh.write(text)
    else:
        target.write(text)


def write_mission_gpx(path: str | os.PathLike[str], mission: Mission, info: RunInfo, options: GpxOptions) -> list[str]:
    """Write the route (split for chartplotters), the CSP and end marks and the track as GPX 1.1."""
    m = mission
    crs = info.crs
    route = [(float(p[0]), float(p[1])) for p in _lonlat(m.gpx_route, crs)]
    track = [(float(p[0]), float(p[1])) for p in _lonlat(m.track, crs)]
    wpts = []
    if m.plan.csp is not None:
        csp = _lonlat([m.plan.csp], crs)[0]
        wpts.append(GpxWaypoint("CSP", float(csp[0]), float(csp[1]), sym="Flag, Green", desc="commence search point"))
    if len(route):
        wpts.append(GpxWaypoint("END", route[-1][0], route[-1][1], sym="Flag, Red", desc="end of search"))
    plan = GpxPlan(
        waypoints=wpts,
        route=route,
        route_name="USV SRCH",
        track=track,
        track_name="USV SIM TRACK",
        planned_speed_kn=m.params.vehicle.speed_kn,
        guid_seed=guid_seed(m, info),
        max_route_points=options.max_route_points,
        time=options.time,
        creator=f"usvplan {__version__}",
    )
    return write_gpx(path, plan)


def write_area_geojson(path: str | os.PathLike[str], mission: Mission, info: RunInfo) -> None:
    """Write the search area alone (RFC 7946), named by where it came from."""
    area = to_crs(mission.world.area, info.crs, WGS84)
    with open(path, "w", encoding="utf-8", newline="\n") as fh:
        fh.write(dumps(feature_collection([(area, {"kind": "area", "name": info.area, **STYLE["area"]})])))


def write_report(path: str | os.PathLike[str], report: Report) -> None:
    """Write the report as indented JSON with a trailing newline."""
    with open(path, "w", encoding="utf-8", newline="\n") as fh:
        json.dump(report.as_dict(), fh, indent=2, ensure_ascii=False, allow_nan=False)
        fh.write("\n")


@dataclass(frozen=True)
class GpxOptions:
    """How the GPX route is written.

    Attributes
    ----------
    max_route_points
        Split the route into chained routes of at most this many points (2 or more).
    time
        Start time for the track's times, or ``None`` for no time at all.
    """

    max_route_points: int = 250
    time: _dt.datetime | None = None

    def __post_init__(self) -> None:
        if self.max_route_points < 2:
            raise ParameterError("max_route_points", f"must be 2 or more, not {self.max_route_points}")


@dataclass(frozen=True)
class PlanFiles:
    """Where a plan's files go.

    Attributes
    ----------
    folder
        ``--out DIR``: the files of ``formats`` in it, or ``None``.
    geojson
        ``-o FILE``: the GeoJSON to a file, or to stdout with ``-``; or
        ``None``. Stdout when neither this nor ``folder`` is given.
    formats
        What the folder gets (:data:`~usvplan.io.plan_exports.FORMATS`).
    exports
        How the autopilot missions are cut.
    area_file
        Write the search area as ``area.geojson`` in the folder too (an
        area made from a datum, which no file of the user's holds).
    formats_given
        ``--formats`` was given: without a folder it has nothing to choose
        from, which is refused rather than ignored.
    """

    folder: Path | None = None
    geojson: str | None = None
    formats: tuple[str, ...] = DEFAULT_FORMATS
    exports: ExportOptions = ExportOptions()
    area_file: bool = False
    formats_given: bool = False

    def __post_init__(self) -> None:
        if self.folder is None and self.formats_given:
            raise ParameterError("formats", "chooses what --out writes: give --out DIR too")
        if self.folder is None and self.geojson is None:
            # A pipeline's default: the GeoJSON on stdout, every message on stderr.
            object.__setattr__(self, "geojson", "-")

    def inside(self, folder: Path) -> PlanFiles:
        """The same files in ``folder`` and no GeoJSON elsewhere: one plan of several (a vehicle's, a tile's, an area's)."""
        return dataclasses.replace(self, folder=folder, geojson=None)

    def targets(self, outputs: OutputSet) -> dict[str, Path]:
        """The output paths by role, each checked now, before any work (exists, writable).

        A split format (``plan``, ``waypoints``, ``rtz``) is checked by its
        first file's name and by any file of its family already there.
        """
        out: dict[str, Path] = {}
        if self.folder is not None:
            for fmt in self.formats:
                for name in SINGLE_FILES.get(fmt, ()):
                    out[name] = outputs.check(self.folder / name)
                if fmt in SPLIT_FILES:
                    stem, suffix = SPLIT_FILES[fmt]
                    outputs.check(self.folder / f"{stem}{suffix}")
                    for old in family(self.folder, fmt):
                        outputs.check(old)
            if self.area_file:
                out["area.geojson"] = outputs.check(self.folder / "area.geojson")
        if self.geojson is not None and self.geojson != "-":
            out["-o"] = outputs.check(self.geojson)
        return out


def export_route(mission: Mission, info: RunInfo, options: ExportOptions) -> ExportRoute:
    """The route for the autopilot, ECDIS, KML and NMEA writers, in WGS 84 degrees."""
    m = mission
    crs = info.crs
    return ExportRoute(
        points=[(float(p[0]), float(p[1])) for p in _lonlat(m.gpx_route, crs)],
        speed_kn=m.params.vehicle.speed_kn,
        turn_radius_m=m.turn_radius_m,
        xtd_m=m.world.safety_m,
        guid_seed=guid_seed(m, info),
        csp=None if m.plan.csp is None else tuple(float(v) for v in _lonlat([m.plan.csp], crs)[0]),  # type: ignore[arg-type]
        max_mission_items=options.max_mission_items,
        creator=f"usvplan {__version__}",
    )


def _write_exports(outputs: OutputSet, files: PlanFiles, mission: Mission, info: RunInfo) -> list[str]:
    """Stage the export files (missions, RTZ, KML, NMEA); remove stale parts of split formats. Return their names."""
    if files.folder is None or not any(f in files.formats for f in EXPORTED):
        return []
    route = export_route(mission, info, files.exports)
    track = [(float(p[0]), float(p[1])) for p in _lonlat(mission.track, info.crs)]
    texts = export_texts(files.formats, route, track)
    for name, text in texts:
        write_text(outputs.stage(files.folder / name), text)
    written = {name for name, _ in texts}
    for fmt in SPLIT_FILES:
        if fmt in files.formats:
            # Parts of an earlier, longer plan would be loaded as if they were this one's.
            outputs.remove_on_commit([p for p in family(files.folder, fmt) if p.name not in written])
    return [name for name, _ in texts]


def write_plan(
    outputs: OutputSet, targets: Mapping[str, Path], files: PlanFiles, mission: Mission, info: RunInfo, gpx: GpxOptions, runtime_s: float
) -> Report:
    """Write every file of a plan at once (all or none), then the GeoJSON to stdout if asked; return the report."""
    crs = info.crs
    with outputs.transaction():
        route_names: list[str] = []
        if "route.gpx" in targets:
            route_names = write_mission_gpx(outputs.stage(targets["route.gpx"]), mission, info, gpx)
        for key in ("route.geojson", "-o"):
            if key in targets:
                write_mission_geojson(outputs.stage(targets[key]), mission, crs)
        if "area.geojson" in targets:
            write_area_geojson(outputs.stage(targets["area.geojson"]), mission, info)
        exported = _write_exports(outputs, files, mission, info)
        written = sorted({k for k in targets if k != "-o"} | set(exported))
        report = build_report(mission, info, runtime_s, route_names, files=written)
        if "report.json" in targets:
            write_report(outputs.stage(targets["report.json"]), report)
        if "report.md" in targets:
            write_report_md(outputs.stage(targets["report.md"]), report)
        if "map.png" in targets:
            # matplotlib costs a second to import: only maps need it.
            from usvplan.io.mapplot import write_map

            write_map(outputs.stage(targets["map.png"]), mission, _map_title(mission, info))
    if files.geojson == "-":
        write_mission_geojson(sys.stdout, mission, crs)
        sys.stdout.flush()
    return report


def _map_title(m: Mission, info: RunInfo) -> str:
    return (
        f"{os.path.basename(info.area)}: {m.params.planner}, "
        f"coverage {m.coverage.percent:.2f} %, route {m.metrics.length_m / 1000:.1f} km"
    )
