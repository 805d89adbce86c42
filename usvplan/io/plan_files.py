"""A mission's files: ``route.geojson``, ``route.gpx`` and ``report.json``.

Everything arrives in the local metric CRS and is converted to WGS 84 here,
once. Outputs are deterministic for the same inputs (no wall-clock time in
GeoJSON or GPX unless asked for; the report's ``runtime_s`` is the one
figure that varies from run to run).
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import json
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, TextIO

import numpy as np
import numpy.typing as npt
from pyproj import CRS
from shapely.geometry import LineString, Point
from shapely.geometry.base import BaseGeometry

from usvplan import __version__
from usvplan.io.crs import WGS84, crs_label, to_crs, transformer
from usvplan.io.geojson import STYLE, dumps, feature_collection
from usvplan.io.gpx import GpxWaypoint, write_gpx
from usvplan.coverage import Coverage
from usvplan.pipeline import Mission, PathMetrics
from usvplan.sim import KNOT_M_S

XY = tuple[float, float]


@dataclass(frozen=True)
class RunInfo:
    """What the report says about how the mission was asked for.

    Attributes
    ----------
    area
        The area file as given.
    charts
        The chart files as given.
    unknown
        The unknown-obstacle file, if any.
    crs
        The planning CRS.
    chart_descriptions
        One line per chart on what was read.
    warnings
        Warnings raised while planning.
    """

    area: str
    charts: tuple[str, ...]
    unknown: str | None
    crs: CRS
    chart_descriptions: tuple[str, ...] = ()
    warnings: tuple[str, ...] = ()


def _lonlat(points: npt.ArrayLike, crs: CRS) -> npt.NDArray[np.float64]:
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    if not len(p):
        return p
    lon, lat = transformer(crs, WGS84).transform(p[:, 0], p[:, 1])
    return np.column_stack([lon, lat])


def _pt(p: XY | None, crs: CRS) -> list[float] | None:
    if p is None:
        return None
    lon, lat = _lonlat([p], crs)[0]
    return [round(float(lon), 7), round(float(lat), 7)]


def _r(v: float, nd: int = 1) -> float | None:
    return None if v is None or not math.isfinite(v) else round(float(v), nd)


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
            "offset_m": _r(lane.offset_m),
            "length_m": _r(lane.length_m),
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
                    "length_m": _r(m.metrics.length_m),
                    "duration_s": _r(m.metrics.duration_s),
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
                {"kind": "missed_area", "number": k, "area_m2": _r(poly.area), **STYLE["missed_area"]},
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
            "length_m": _r(bp.length_m),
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


def write_mission_gpx(
    path: str | os.PathLike[str],
    mission: Mission,
    info: RunInfo,
    *,
    max_route_points: int = 250,
    time: _dt.datetime | None = None,
) -> list[str]:
    """Write the route (split for chartplotters), the CSP and end marks and the track as GPX 1.1."""
    m = mission
    crs = info.crs
    route = [tuple(p) for p in _lonlat(m.gpx_route, crs).tolist()]
    track = [tuple(p) for p in _lonlat(m.track, crs).tolist()]
    wpts = []
    if m.plan.csp is not None:
        csp = _lonlat([m.plan.csp], crs)[0]
        wpts.append(GpxWaypoint("CSP", float(csp[0]), float(csp[1]), sym="Flag, Green", desc="commence search point"))
    if len(route):
        wpts.append(GpxWaypoint("END", route[-1][0], route[-1][1], sym="Flag, Red", desc="end of search"))
    return write_gpx(
        path,
        waypoints=wpts,
        route=route,
        route_name="USV SRCH",
        track=track,
        track_name="USV SIM TRACK",
        planned_speed_kn=m.params.vehicle.speed_kn,
        guid_seed=guid_seed(m, info),
        max_route_points=max_route_points,
        time=time,
        creator=f"usvplan {__version__}",
    )


def report(mission: Mission, info: RunInfo, runtime_s: float, route_names: Sequence[str] = ()) -> dict[str, Any]:
    """The mission report as plain data (``report.json``).

    Lengths in metres, times in seconds, areas in square metres, angles in
    degrees, positions ``[lon, lat]`` WGS 84.
    """
    m = mission
    crs = info.crs
    w = m.world
    stats = w.stats()
    plan = m.plan
    skipped = [{"lane": lane.number, "reason": lane.skipped} for lane in plan.lanes if lane.skipped is not None]
    legs = [
        {"leg": r.index, "kind": r.kind, "lane": r.lane, "status": r.status, "reason": r.reason}
        for r in m.sim.legs
        if r.status != "sailed"
    ]
    bypasses = []
    for k, ev in enumerate(m.sim.bypasses, start=1):
        bp = ev.bypass
        bypasses.append(
            {
                "bypass": k,
                "leg": ev.leg,
                "lane": ev.lane,
                "hit_point": _pt(ev.hit, crs),
                "leave_point": _pt(bp.leave, crs),
                "mode": bp.mode,
                "side": bp.side,
                "l_r_m": _r(bp.l_r_m) if bp.l_r_m is not None else None,
                "l_l_m": _r(bp.l_l_m) if bp.l_l_m is not None else None,
                "length_m": _r(bp.length_m),
                "outcome": bp.outcome,
                "steps": bp.steps,
            }
        )
    sweep = m.params.sweep
    final = _metrics_dict(m.metrics, m, crs)
    return {
        "usvplan": __version__,
        "inputs": {
            "area": info.area,
            "charts": list(info.charts),
            "unknown": info.unknown,
            "chart_notes": list(info.chart_descriptions),
        },
        "parameters": {
            "spacing_m": _r(sweep.spacing_m, 3),
            "sensor_range_m": _r(m.params.sensor.range_m, 3),
            "safety_m": _r(w.safety_m, 3),
            "resolution_m": _r(w.spec.resolution, 3),
            "crs": crs_label(crs),
            "planner": m.params.planner,
            "smoothing": m.smoothing is not None,
            "angle_deg": _r(plan.bearing_deg, 3),
            "angle_given": sweep.angle_deg is not None,
            "speed_kn": _r(m.params.vehicle.speed_kn, 3),
            "turn_rate_deg_s": _r(m.params.vehicle.turn_rate_deg_s, 3),
            "turn_radius_m": _r(m.turn_radius_m, 3),
            "start": _pt(sweep.start, crs),
            "seed": m.params.seed,
        },
        "grid": {k: v for k, v in stats.as_dict().items() if k not in ("crs", "safety_m", "resolution_m")},
        "csp": _pt(plan.csp, crs),
        "path": {
            **final["path"],
            "speed_m_s": _r(m.params.vehicle.speed_kn * KNOT_M_S, 4),
            "route_points": int(len(m.route)),
            "gpx_route_points": int(len(m.gpx_route)),
            "gpx_routes": len(route_names),
            "gpx_route_names": _abridged(list(route_names)),
        },
        "smoothness": final["smoothness"],
        "safety": {**final["safety"], "safety_m": _r(w.safety_m, 3)},
        "turning": {
            "turn_radius_m": _r(m.turn_radius_m, 3),
            "min_radius_m": _r(m.smoothing.min_radius_m, 3) if m.smoothing is not None else None,
            "satisfied": bool(m.smoothing is not None and m.smoothing.min_radius_m >= m.turn_radius_m - 1e-9),
            "corners_smoothed": m.smoothing.corners if m.smoothing is not None else 0,
            "corners_relaxed": m.smoothing.relaxed if m.smoothing is not None else 0,
            "corners_sharp": m.smoothing.sharp if m.smoothing is not None else 0,
            "max_turn_deg": _r(180.0 - final["smoothness"]["corner_angle_min_deg"], 3)
            if final["smoothness"]["corner_angle_min_deg"] is not None
            else None,
        },
        "before_smoothing": _metrics_dict(m.raw_metrics, m, crs) if m.smoothing is not None else None,
        "lanes": {
            "count": len(plan.lanes),
            "sailed": len(plan.sailed_lanes),
            "split_at_land": plan.split,
            "obstacles_kept_in_lanes": plan.bridged,
            "skipped": skipped,
            "legs_not_fully_sailed": legs,
            "planned_length_m": _r(sum(lane.length_m for lane in plan.lanes)),
        },
        "coverage": coverage_dict(m.coverage, m.coverage_before_fill, len(m.fill_points)),
        "bypasses": bypasses,
        "warnings": list(info.warnings),
        "runtime_s": {k: round(v, 3) for k, v in {"total": runtime_s, **m.timings_s}.items()},
    }


def coverage_dict(cov: Coverage, before: Coverage | None, fill_points: int) -> dict[str, Any]:
    """The report's ``coverage`` section."""

    def one(c: Coverage) -> dict[str, Any]:
        return {
            "percent": _r(c.percent, 3),
            "reachable_water_m2": _r(c.reachable_water_m2),
            "covered_m2": _r(c.covered_m2),
            "missed_m2": _r(c.missed_m2),
            "unreachable_water_m2": _r(c.unreachable_water_m2),
            "missed_areas": {"count": c.missed_count, "largest_m2": _r(c.missed_largest_m2), "patches_any_size": c.missed_count_all},
        }

    return {
        **one(cov),
        "footprint": cov.footprint,
        "footprint_radius_m": _r(cov.radius_m, 3),
        "iamsar": {
            "sweep_width_m": _r(cov.sweep_width_m, 3),
            "track_spacing_m": _r(cov.spacing_m, 3),
            "coverage_factor": _r(cov.coverage_factor, 4),
            "pod_inverse_cube": _r(cov.pod_ideal, 4),
            "pod_random_search": _r(cov.pod_random, 4),
            "pod_curves": {
                "pod_inverse_cube": "ideal, erf(sqrt(pi)/2 C)",
                "pod_random_search": "random search, 1 - exp(-C)",
            },
        },
        "gap_filling": {"points": fill_points, "before": one(before) if before is not None else None},
    }


def _abridged(names: list[str]) -> list[str]:
    """The first three and the last of a long list."""
    return names if len(names) <= 4 else names[:3] + ["..."] + names[-1:]


def _metrics_dict(mt: PathMetrics, m: Mission, crs: CRS) -> dict[str, Any]:
    sm = mt.smoothness
    return {
        "path": {
            "length_m": _r(mt.length_m),
            "bypass_length_m": _r(mt.bypass_length_m),
            "hit_points": mt.hit_points,
            "turns": mt.turns,
            "duration_s": _r(mt.duration_s),
            "outside_area_length_m": _r(mt.outside.length_m),
            "outside_area_max_m": _r(mt.outside.max_distance_m),
        },
        "smoothness": {
            "point_angle_std_deg": _r(sm.point_angle_std_deg, 4),
            "point_angle_var_deg2": _r(sm.point_angle_var_deg2, 4),
            "course_angle_std_deg": _r(sm.course_angle_std_deg, 4),
            "course_angle_var_deg2": _r(sm.course_angle_var_deg2, 4),
            "corner_angle_mean_deg": _r(sm.corner_angle_mean_deg, 3),
            "corner_angle_min_deg": _r(sm.corner_angle_min_deg, 3),
            "points": sm.points,
        },
        "safety": {
            "min_clearance_m": _r(mt.clearance.min_m, 2),
            "min_clearance_at": _pt(mt.clearance.at, crs),
        },
    }


def write_report(path: str | os.PathLike[str], data: Mapping[str, Any]) -> None:
    """Write the report as indented JSON with a trailing newline."""
    with open(path, "w", encoding="utf-8", newline="\n") as fh:
        json.dump(data, fh, indent=2, ensure_ascii=False, allow_nan=False)
        fh.write("\n")
