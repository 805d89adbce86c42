"""The mission report as typed values: what ``report.json`` holds and ``report.md`` shows.

:func:`build_report` reads a :class:`~usvplan.mission.Mission` and the
:class:`RunInfo` of how it was asked for, and returns a :class:`Report`;
both report writers (:mod:`usvplan.io.plan_files`, :mod:`usvplan.io.report_md`)
read that value, never the mission. Units are in the names: lengths in
metres, times in seconds, areas in square metres, angles in degrees;
positions are ``[lon, lat]`` in WGS 84. Figures are rounded here, once, so
that the same plan gives the same text.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
from pyproj import CRS

from usvplan import __version__
from usvplan.coverage import Coverage
from usvplan.crs import WGS84, crs_label, transformer
from usvplan.geometry import XY, as_points
from usvplan.metrics import course_changes_deg
from usvplan.mission import Mission, PathMetrics
from usvplan.units import NM_M, degrees_minutes, m_to_nm
from usvplan.world import WaterFigures

LonLat = list[float]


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
    load_s
        Seconds spent reading the area and charts and building the grid
        world (rasterising, the safety expansion, the labelling).
    """

    area: str
    charts: tuple[str, ...]
    unknown: str | None
    crs: CRS
    chart_descriptions: tuple[str, ...] = ()
    warnings: tuple[str, ...] = ()
    load_s: float = 0.0


@dataclass(frozen=True)
class Inputs:
    area: str
    charts: list[str]
    unknown: str | None
    chart_notes: list[str]


@dataclass(frozen=True)
class Parameters:
    spacing_m: float | None
    sensor_range_m: float | None
    safety_m: float | None
    resolution_m: float | None
    crs: str
    planner: str
    smoothing: bool
    angle_deg: float | None
    angle_given: bool
    speed_kn: float | None
    turn_rate_deg_s: float | None
    turn_radius_m: float | None
    turns_on_the_spot: bool
    start: LonLat | None
    seed: int


@dataclass(frozen=True)
class PathFigures:
    length_m: float | None
    bypass_length_m: float | None
    hit_points: int
    turns: int
    duration_s: float | None
    outside_area_length_m: float | None
    outside_area_max_m: float | None


@dataclass(frozen=True)
class PathSection(PathFigures):
    speed_m_s: float | None
    route_points: int
    gpx_route_points: int
    gpx_routes: int
    gpx_route_names: list[str]
    lower_bound_m: float | None
    efficiency: float | None
    transit_length_m: float | None
    coast_pass_length_m: float | None


@dataclass(frozen=True)
class Cells:
    """The chart-aware layout: its boustrophedon blocks and what its planned legs add up to."""

    layout: str
    count: int
    lanes: int
    lane_length_m: float | None
    detour_length_m: float | None
    turn_length_m: float | None
    transit_length_m: float | None
    gap_visit_length_m: float | None
    tour_estimate_m: float | None
    planned_coverage_percent: float | None
    too_narrow_to_turn_m2: float | None
    visits_left_out: int
    one_pass: bool


@dataclass(frozen=True)
class SmoothnessFigures:
    point_angle_std_deg: float | None
    point_angle_var_deg2: float | None
    course_angle_std_deg: float | None
    course_angle_var_deg2: float | None
    corner_angle_mean_deg: float | None
    corner_angle_min_deg: float | None
    points: int


@dataclass(frozen=True)
class Clearance:
    min_clearance_m: float | None
    min_clearance_at: LonLat | None


@dataclass(frozen=True)
class Safety(Clearance):
    safety_m: float | None


@dataclass(frozen=True)
class SailedAtRadius:
    """The route's tight stretches as a vehicle of the turning radius sails them (:mod:`usvplan.sailed`)."""

    model: str
    look_ahead_m: float | None
    stretches: int
    max_deviation_m: float | None
    max_deviation_at: LonLat | None
    min_clearance_m: float | None
    min_clearance_at: LonLat | None
    stretches_within_safety: int


@dataclass(frozen=True)
class Turning:
    turn_radius_m: float | None
    min_radius_m: float | None
    satisfied: bool
    corners_smoothed: int
    corners_relaxed: int
    corners_sharp: int
    corners_turned_back: int
    max_turn_deg: float | None
    sailed_at_radius: SailedAtRadius | None


@dataclass(frozen=True)
class RouteFigures:
    path: PathFigures
    smoothness: SmoothnessFigures
    safety: Clearance


@dataclass(frozen=True)
class SkippedLane:
    lane: int
    reason: str | None


@dataclass(frozen=True)
class LegNote:
    leg: int
    kind: str
    lane: int | None
    status: str
    reason: str | None


@dataclass(frozen=True)
class Lanes:
    count: int
    sailed: int
    split_at_land: int
    obstacles_kept_in_lanes: int
    skipped: list[SkippedLane]
    legs_not_fully_sailed: list[LegNote]
    planned_length_m: float | None


@dataclass(frozen=True)
class MissedAreas:
    count: int
    largest_m2: float | None
    patches_any_size: int
    least_drawn_m2: float | None


@dataclass(frozen=True)
class CoverageFigures:
    percent: float | None
    reachable_water_m2: float | None
    covered_m2: float | None
    missed_m2: float | None
    unreachable_water_m2: float | None
    out_of_reach_m2: float | None
    missed_areas: MissedAreas


@dataclass(frozen=True)
class Iamsar:
    sweep_width_m: float | None
    track_spacing_m: float | None
    coverage_factor: float | None
    pod_inverse_cube: float | None
    pod_random_search: float | None
    pod_curves: dict[str, str]


@dataclass(frozen=True)
class GapFilling:
    points: int
    before: CoverageFigures | None


@dataclass(frozen=True)
class CoverageSection(CoverageFigures):
    footprint: str
    footprint_radius_m: float | None
    iamsar: Iamsar
    gap_filling: GapFilling


@dataclass(frozen=True)
class BypassNote:
    bypass: int
    leg: int
    lane: int | None
    hit_point: LonLat | None
    leave_point: LonLat | None
    mode: str
    side: str
    l_r_m: float | None
    l_l_m: float | None
    length_m: float | None
    outcome: str
    steps: int


@dataclass(frozen=True)
class Mark:
    """A named position of the plan: the commence search point, the end."""

    name: str
    role: str
    lon: float
    lat: float
    position: str


def _marks(m: Mission, pos: _Positions) -> list[Mark]:
    named = [("CSP", "commence search point", m.plan.csp), ("END", "end of the route", m.route[-1] if len(m.route) else None)]
    out = []
    for name, role, p in named:
        ll = pos(p)
        if ll is not None:
            out.append(Mark(name, role, ll[0], ll[1], degrees_minutes(ll[0], ll[1])))
    return out


@dataclass(frozen=True)
class Nautical:
    """The main figures in the mariner's units: nautical miles, knots, hours."""

    length_nm: float | None
    lower_bound_nm: float | None
    transit_nm: float | None
    spacing_nm: float | None
    speed_kn: float | None
    duration_h: float | None
    water_to_search_nm2: float | None
    searched_nm2: float | None


def _nautical(path: PathSection, spacing_m: float, speed_kn: float, cov: Coverage) -> Nautical:
    def nm(v: float | None, nd: int = 2) -> float | None:
        return None if v is None else rounded(m_to_nm(v), nd)

    return Nautical(
        length_nm=nm(path.length_m),
        lower_bound_nm=nm(path.lower_bound_m),
        transit_nm=nm(path.transit_length_m),
        spacing_nm=nm(spacing_m, 4),
        speed_kn=rounded(speed_kn, 3),
        duration_h=None if path.duration_s is None else rounded(path.duration_s / 3600.0, 3),
        water_to_search_nm2=rounded(cov.reachable_water_m2 / NM_M**2, 3),
        searched_nm2=rounded(cov.covered_m2 / NM_M**2, 3),
    )


@dataclass(frozen=True)
class Report:
    """The whole report; :meth:`as_dict` is ``report.json``."""

    usvplan: str
    inputs: Inputs
    parameters: Parameters
    grid: WaterFigures
    csp: LonLat | None
    path: PathSection
    smoothness: SmoothnessFigures
    safety: Safety
    turning: Turning
    before_smoothing: RouteFigures | None
    lanes: Lanes
    cells: Cells
    coverage: CoverageSection
    bypasses: list[BypassNote]
    warnings: list[str]
    runtime_s: dict[str, float]
    nautical: Nautical | None = None
    marks: list[Mark] = dataclasses.field(default_factory=list)
    files: list[str] = dataclasses.field(default_factory=list)

    def as_dict(self) -> dict[str, Any]:
        """Plain data in the order of the fields (``report.json``)."""
        return dataclasses.asdict(self)


POD_CURVES = {
    "pod_inverse_cube": "ideal, erf(sqrt(pi)/2 C)",
    "pod_random_search": "random search, 1 - exp(-C)",
}


def _fields(value: Any) -> dict[str, Any]:
    """A dataclass's fields by name, values as they are (a base section widened by a subclass)."""
    return {f.name: getattr(value, f.name) for f in dataclasses.fields(value)}


def rounded(v: float | None, nd: int = 1) -> float | None:
    """``v`` rounded to ``nd`` decimals, or ``None`` when it is not a finite number (JSON has no inf)."""
    return None if v is None or not math.isfinite(v) else round(float(v), nd)


class _Positions:
    """Local metres to rounded ``[lon, lat]``."""

    def __init__(self, crs: CRS) -> None:
        self._t = transformer(crs, WGS84)

    def __call__(self, p: XY | npt.NDArray[np.float64] | None) -> LonLat | None:
        if p is None:
            return None
        lon, lat = self._t.transform(float(p[0]), float(p[1]))
        return [round(float(lon), 7), round(float(lat), 7)]


def mission_warnings(m: Mission) -> tuple[str, ...]:
    """What the coordinator must know of the plan itself: where it falls short of what was asked.

    Lanes and legs not sailed; the route closer to an obstacle than
    ``--safety``; turns the vehicle cannot make within its radius, and the
    places where a vehicle of that radius would sail nearer an obstacle; a
    spacing wider than the sweep width; a launch position not used; a
    route that is one pass through water too narrow to turn back in; water
    cut off or out of reach, from the size of the least missed patch drawn;
    coverage short.
    """
    out = [f"lane {lane.number} skipped: {lane.skipped}" for lane in m.plan.lanes if lane.skipped is not None]
    for r in m.sim.legs:
        if r.status in ("skipped", "stopped", "partial"):
            what = f"lane {r.lane}" if r.lane is not None else f"{r.kind} leg {r.index}"
            out.append(f"{what} {r.status}: {r.reason}")
    for kind in (_one_pass_warnings, _clearance_warnings, _turn_warnings, _sailed_warnings, _coverage_warnings, _start_warnings):
        out += kind(m)
    return tuple(out)


def _one_pass_warnings(m: Mission) -> list[str]:
    if not m.plan.one_pass:
        return []
    return [f"lanes can end only where a U-turn of the turning radius {m.turn_radius_m:.1f} m fits, and the navigable water is that "
            "wide nowhere, or in too few places for lanes to search it: the route is one pass through the area that never turns "
            "back, and ends at its far side, where the vehicle must be recovered or find room to turn "
            "(--turns-on-the-spot for a vehicle that can pivot)"]


def _clearance_warnings(m: Mission) -> list[str]:
    cl = m.metrics.clearance
    if cl.min_m >= m.world.safety_m - 1e-6:
        return []
    keeps = "" if m.params.planner in ("improved", "expanded") else f" (the {m.params.planner} planner sails on contact)"
    return [f"the route comes {cl.min_m:.1f} m from an obstacle, closer than the safety distance {m.world.safety_m:g} m{keeps}"]


def _turn_warnings(m: Mission) -> list[str]:
    changes = course_changes_deg(as_points(m.route))
    sharpest = float(changes.max()) if len(changes) else 0.0
    st = m.smoothing
    r = m.turn_radius_m
    if st is None:
        if sharpest > 30.0:
            return [f"the route is not smoothed: it turns up to {sharpest:.0f} degrees on the spot at its corners "
                    f"(the vehicle's turning radius is {r:.1f} m)"]
        return []
    if st.tight or st.min_radius_m < r - 1e-6:
        back = f"; {st.turned_back} of them turn back on the spot (no room there for a U-turn of the radius)" if st.turned_back else ""
        return [f"{max(st.tight, 1)} corner(s) of the route turn tighter than the turning radius {r:.1f} m "
                f"(tightest {st.min_radius_m:.1f} m, sharpest turn {sharpest:.0f} degrees){back}"]
    return []


def _sailed_warnings(m: Mission) -> list[str]:
    """Where a vehicle that turns no tighter than the radius would come nearer an obstacle than the safety distance."""
    near = m.too_near_at_radius
    if not near or m.sailed is None:
        return []
    nearest = min(c.min_m for _, c in near)
    return [f"sailed by a vehicle that turns no tighter than {m.turn_radius_m:.1f} m, {len(near)} of the route's {len(m.sailed.sailed.tracks)} "
            f"tight stretch(es) come nearer an obstacle than the safety distance {m.world.safety_m:g} m "
            f"(the nearest {nearest:.1f} m, marked on the map): such a vehicle must turn on the spot there, or not go"]


def _coverage_warnings(m: Mission) -> list[str]:
    cov = m.coverage
    out = []
    s, w = cov.spacing_m, cov.sweep_width_m
    if s > w * 1.001:
        out.append(f"the track spacing {s:g} m is wider than the sweep width {w:.1f} m: coverage factor "
                   f"C = {w / s:.2f}, strips between the lanes are not searched")
    if cov.missed_count:
        share = 100.0 * cov.missed_m2 / cov.reachable_water_m2 if cov.reachable_water_m2 > 0 else 0.0
        out.append(f"{cov.missed_m2 / 1e6:.3f} km2 ({share:.2f} %) of the water to search is not searched by the route, "
                   f"in {cov.missed_count_all} piece(s): {cov.missed_count} patch(es) of {cov.min_missed_m2 / 1e6:.3f} km2 or more "
                   f"drawn on the map, the largest {cov.missed_largest_m2 / 1e6:.3f} km2{_narrow_note(m)}{_left_out_note(m)}")
    water = cov.reachable_water_m2 + cov.unreachable_water_m2 + cov.out_of_reach_m2
    # Water beyond what only the sensor sees is out of reach too (the simulation knows the true world).
    unseen = ", or cut off by obstacles on no chart (--unknown)" if not m.unknown.is_empty else ""
    for figure, what in (
        (cov.unreachable_water_m2, "is cut off from the area's sea on the chart(s) and not searched"),
        (cov.out_of_reach_m2, "is out of the vehicle's reach at this safety distance (beyond channels narrower "
                              f"than twice it{unseen}) and not searched"),
    ):
        # Any water left out that is as large as the least patch the coverage draws (1 % of the water
        # before: 0.17 km2 of creeks off Bergen went unwarned).
        if water > 0 and figure >= cov.min_missed_m2:
            out.append(f"{figure / 1e6:.3f} km2 ({100 * figure / water:.1f} %) of the area's water {what}")
    return out


def _narrow_note(m: Mission) -> str:
    """Why some of the missed water is: the layout does not go where the vehicle cannot turn back."""
    narrow = m.plan.narrow_m2
    if narrow <= 0.0:
        return ""
    return (f"; {narrow / 1e6:.3f} km2 of the water lies up channels too narrow for a U-turn of the turning radius "
            f"{m.turn_radius_m:.1f} m, where no lane ends and no gap is visited (--turns-on-the-spot for a vehicle that can)")


def _left_out_note(m: Mission) -> str:
    """Why some of the missed water is: the layout does not visit what the vehicle could not sail to safely."""
    n = m.plan.left_out
    if n <= 0:
        return ""
    return (f"; {n} gap visit(s) or short lane(s) left out, where a vehicle of the turning radius {m.turn_radius_m:.1f} m "
            "would turn back on the spot or come nearer an obstacle than the safety distance (--turns-on-the-spot for a vehicle that can)")


def _start_warnings(m: Mission) -> list[str]:
    start = m.params.sweep.start
    if start is None:
        return []
    first = m.sim.path[0] if m.sim.path else None
    if first is None or math.dist(first, start) > m.world.spec.resolution:
        return ["the launch position (--start) is on land, beyond the safety distance's reach or off the grid: "
                "not used; the route begins at the commence search point"]
    return []


def build_report(
    mission: Mission, info: RunInfo, runtime_s: float, route_names: Sequence[str] = (), files: Sequence[str] = ()
) -> Report:
    """The report of a mission."""
    m = mission
    pos = _Positions(info.crs)
    final = _route_figures(m.metrics, pos)
    bound = m.coverage.reachable_water_m2 / m.plan.spacing_m
    kinds = m.plan.length_by_kind()
    path = PathSection(
        **_fields(final.path),
        speed_m_s=rounded(m.params.vehicle.speed_m_s, 4),
        route_points=int(len(m.route)),
        gpx_route_points=int(len(m.gpx_route)),
        gpx_routes=len(route_names),
        gpx_route_names=_abridged(list(route_names)),
        lower_bound_m=rounded(bound),
        efficiency=rounded(bound / m.metrics.length_m, 4) if m.metrics.length_m > 0 else None,
        transit_length_m=rounded(kinds.get("transit", 0.0)),
        coast_pass_length_m=rounded(kinds.get("fill", 0.0)),
    )
    return Report(
        usvplan=__version__,
        inputs=Inputs(info.area, list(info.charts), info.unknown, list(info.chart_descriptions)),
        parameters=_parameters(m, info, pos),
        grid=m.world.stats().rounded(),
        csp=pos(m.plan.csp),
        path=path,
        smoothness=final.smoothness,
        safety=Safety(**_fields(final.safety), safety_m=rounded(m.world.safety_m, 3)),
        turning=_turning(m, pos),
        before_smoothing=_route_figures(m.raw.metrics, pos) if m.smoothing is not None else None,
        lanes=_lanes(m),
        cells=_cells(m),
        coverage=coverage_section(m.coverage, m.fill.before, len(m.fill.points)),
        bypasses=_bypasses(m, pos),
        warnings=list(info.warnings),
        runtime_s={k: round(v, 3) for k, v in {"total": runtime_s, "load_world": info.load_s, **m.timings_s}.items()},
        nautical=_nautical(path, m.plan.spacing_m, m.params.vehicle.speed_kn, m.coverage),
        marks=_marks(m, pos),
        files=list(files),
    )


def _parameters(m: Mission, info: RunInfo, pos: _Positions) -> Parameters:
    sweep = m.params.sweep
    return Parameters(
        spacing_m=rounded(sweep.spacing_m, 3),
        sensor_range_m=rounded(m.params.sensor.range_m, 3),
        safety_m=rounded(m.world.safety_m, 3),
        resolution_m=rounded(m.world.spec.resolution, 3),
        crs=crs_label(info.crs),
        planner=m.params.planner,
        smoothing=m.smoothing is not None,
        angle_deg=rounded(m.plan.bearing_deg, 3),
        angle_given=sweep.angle_deg is not None,
        speed_kn=rounded(m.params.vehicle.speed_kn, 3),
        turn_rate_deg_s=rounded(m.params.vehicle.turn_rate_deg_s, 3),
        turn_radius_m=rounded(m.turn_radius_m, 3),
        turns_on_the_spot=m.params.turns_on_the_spot,
        start=pos(sweep.start),
        seed=m.params.seed,
    )


def _turning(m: Mission, pos: _Positions) -> Turning:
    st = m.smoothing
    return Turning(
        turn_radius_m=rounded(m.turn_radius_m, 3),
        min_radius_m=rounded(st.min_radius_m, 3) if st is not None else None,
        satisfied=bool(st is not None and st.min_radius_m >= m.turn_radius_m - 1e-9),
        corners_smoothed=st.corners if st is not None else 0,
        corners_relaxed=st.relaxed if st is not None else 0,
        corners_sharp=st.sharp if st is not None else 0,
        corners_turned_back=st.turned_back if st is not None else 0,
        max_turn_deg=_sharpest(m),
        sailed_at_radius=_sailed(m, pos),
    )


def _sailed(m: Mission, pos: _Positions) -> SailedAtRadius | None:
    sc = m.sailed
    if sc is None:
        return None
    cl = sc.clearance
    return SailedAtRadius(
        model=SAILED_MODEL,
        look_ahead_m=rounded(sc.follow.lookahead, 3),
        stretches=len(sc.sailed.tracks),
        max_deviation_m=rounded(sc.sailed.max_deviation_m, 2),
        max_deviation_at=pos(sc.sailed.at),
        min_clearance_m=rounded(cl.min_m, 2),
        min_clearance_at=pos(cl.at),
        stretches_within_safety=sc.nearer_than(m.world.safety_m),
    )


#: What the report says the tight stretches were sailed with.
SAILED_MODEL = "pure pursuit at constant speed, turning no tighter than the turning radius"


def _sharpest(m: Mission) -> float | None:
    """The largest change of course at any point of the route, degrees."""
    changes = course_changes_deg(as_points(m.route))
    return rounded(float(changes.max()), 3) if len(changes) else None


def _lanes(m: Mission) -> Lanes:
    plan = m.plan
    return Lanes(
        count=len(plan.lanes),
        sailed=len(plan.sailed_lanes),
        split_at_land=plan.split,
        obstacles_kept_in_lanes=plan.bridged,
        skipped=[SkippedLane(lane.number, lane.skipped) for lane in plan.lanes if lane.skipped is not None],
        legs_not_fully_sailed=[
            LegNote(r.index, r.kind, r.lane, r.status, r.reason) for r in m.sim.legs if r.status != "sailed"
        ],
        planned_length_m=rounded(sum(lane.length_m for lane in plan.lanes)),
    )


def _cells(m: Mission) -> Cells:
    plan = m.plan
    kinds = plan.length_by_kind()
    return Cells(
        layout=plan.layout,
        count=plan.cells,
        lanes=len(plan.sailed_lanes),
        lane_length_m=rounded(kinds.get("lane", 0.0)),
        detour_length_m=rounded(kinds.get("detour", 0.0)),
        turn_length_m=rounded(kinds.get("turn", 0.0)),
        transit_length_m=rounded(kinds.get("transit", 0.0)),
        gap_visit_length_m=rounded(kinds.get("fill", 0.0)),
        tour_estimate_m=rounded(plan.tour_estimate_m) if plan.tour_estimate_m is not None else None,
        planned_coverage_percent=rounded(plan.planned_coverage_pct, 3) if plan.planned_coverage_pct is not None else None,
        too_narrow_to_turn_m2=rounded(plan.narrow_m2),
        visits_left_out=plan.left_out,
        one_pass=plan.one_pass,
    )


def _bypasses(m: Mission, pos: _Positions) -> list[BypassNote]:
    out = []
    for k, ev in enumerate(m.sim.bypasses, start=1):
        bp = ev.bypass
        out.append(
            BypassNote(
                bypass=k,
                leg=ev.leg,
                lane=ev.lane,
                hit_point=pos(ev.hit),
                leave_point=pos(bp.leave),
                mode=bp.mode,
                side=bp.side,
                l_r_m=rounded(bp.l_r_m) if bp.l_r_m is not None else None,
                l_l_m=rounded(bp.l_l_m) if bp.l_l_m is not None else None,
                length_m=rounded(bp.length_m),
                outcome=bp.outcome,
                steps=bp.steps,
            )
        )
    return out


def _coverage_figures(c: Coverage) -> CoverageFigures:
    return CoverageFigures(
        percent=rounded(c.percent, 3),
        reachable_water_m2=rounded(c.reachable_water_m2),
        covered_m2=rounded(c.covered_m2),
        missed_m2=rounded(c.missed_m2),
        unreachable_water_m2=rounded(c.unreachable_water_m2),
        out_of_reach_m2=rounded(c.out_of_reach_m2),
        missed_areas=MissedAreas(c.missed_count, rounded(c.missed_largest_m2), c.missed_count_all, rounded(c.min_missed_m2)),
    )


def coverage_section(cov: Coverage, before: Coverage | None, fill_points: int) -> CoverageSection:
    """The report's ``coverage`` section."""
    return CoverageSection(
        **_fields(_coverage_figures(cov)),
        footprint=cov.footprint,
        footprint_radius_m=rounded(cov.radius_m, 3),
        iamsar=Iamsar(
            sweep_width_m=rounded(cov.sweep_width_m, 3),
            track_spacing_m=rounded(cov.spacing_m, 3),
            coverage_factor=rounded(cov.coverage_factor, 4),
            pod_inverse_cube=rounded(cov.pod_ideal, 4),
            pod_random_search=rounded(cov.pod_random, 4),
            pod_curves=dict(POD_CURVES),
        ),
        gap_filling=GapFilling(points=fill_points, before=_coverage_figures(before) if before is not None else None),
    )


def _abridged(names: list[str]) -> list[str]:
    """The first three and the last of a long list."""
    return names if len(names) <= 4 else names[:3] + ["..."] + names[-1:]


def _route_figures(mt: PathMetrics, pos: _Positions) -> RouteFigures:
    sm = mt.smoothness
    return RouteFigures(
        path=PathFigures(
            length_m=rounded(mt.length_m),
            bypass_length_m=rounded(mt.bypass_length_m),
            hit_points=mt.hit_points,
            turns=mt.turns,
            duration_s=rounded(mt.duration_s),
            outside_area_length_m=rounded(mt.outside.length_m),
            outside_area_max_m=rounded(mt.outside.max_distance_m),
        ),
        smoothness=SmoothnessFigures(
            point_angle_std_deg=rounded(sm.point_angle_std_deg, 4),
            point_angle_var_deg2=rounded(sm.point_angle_var_deg2, 4),
            course_angle_std_deg=rounded(sm.course_angle_std_deg, 4),
            course_angle_var_deg2=rounded(sm.course_angle_var_deg2, 4),
            corner_angle_mean_deg=rounded(sm.corner_angle_mean_deg, 3),
            corner_angle_min_deg=rounded(sm.corner_angle_min_deg, 3),
            points=sm.points,
        ),
        safety=Clearance(min_clearance_m=rounded(mt.clearance.min_m, 2), min_clearance_at=pos(mt.clearance.at)),
    )
