"""An artificial potential field (Khatib) as a local avoider: a baseline for the paper's section 4.3.

From the hit point the vehicle steps, about a cell at a time, along the
force of an attractive field towards a goal on the M-line beyond the
obstacle and a repulsive field from the obstacle points its sensor returns
from where it is:

* the goal is the M-line's first point past the blocked stretch that is
  free in the mask the vehicle follows (:func:`exit_goal`): the same exit
  the wall-following avoiders leave at;
* attraction is conic, ``ka`` times the unit vector to the goal (the
  potential ``ka * distance``), so the pull does not grow with the
  distance to a far goal;
* repulsion is Khatib's, ``(1/rho - 1/rho0) / rho**2`` along the way from
  each sensed obstacle point, for ``rho < rho0``, where ``rho`` is the
  distance to the point beyond the safety distance and ``rho0`` the
  influence distance beyond it, both as fractions of ``rho0`` (so the gains
  do not depend on the grid's resolution), averaged over the scan's rays
  and times ``kr``;
* the vehicle steps ``step_m`` along the force; when that step would enter
  a cell of the safe mask that is not free it tries directions turned
  15 degrees at a time either way, the nearest clear one first (the
  vehicle's own clearance check, as the wall follower's), so it never
  enters an obstacle or its safety band;
* when the distance to the goal has not improved for ``stall_steps``
  steps (a local minimum, or an oscillation round one) it leaves a
  virtual obstacle where it stalled, repulsive from then on, and makes a
  seeded random walk out of it, longer each time; after ``max_escapes``
  escapes it gives up (``"budget"``);
* it leaves at the goal, or where a step crosses the M-line between the
  goal and the M-line's end (the goal lies at the edge of the safe water,
  where the repulsion may hold the vehicle off it).

What it knows is local: the sensor's returns from its present position
(up to the influence distance), the positions it has stalled at, and the
M-line. It never looks at the map. It is a baseline, not tuned to win:
it has the classic field's failures (local minima in concave obstacles,
a goal behind a long coast it cannot reach within its budget).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import numpy.typing as npt

from usvplan.avoid.base import AvoidContext, Bypass
from usvplan.errors import ParameterError
from usvplan.geometry import XY
from usvplan.grid.follow import FollowGrid, Hit, MLine, Outcome
from usvplan.grid.line import segment_cells
from usvplan.params import require_non_negative, require_positive
from usvplan.sensor import RangeSensor, SensorParams

#: Step directions tried, degrees off the force, nearest first.
_TURNS_DEG = (0.0, *[s * k * 15.0 for k in range(1, 13) for s in (1.0, -1.0)][:-1])

#: Closest a repulsive distance is taken to be, as a fraction of the influence band.
_RHO_MIN = 0.02


def require_count(value: int, param: str, least: int = 0) -> int:
    """Return ``value`` if it is a whole number of at least ``least``, else raise naming ``param``."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < least:
        raise ParameterError(param, f"must be a whole number of at least {least}, not {value!r}")
    return int(value)


@dataclass(frozen=True)
class ApfParams:
    """The potential field's parameters.

    Attributes
    ----------
    step_m
        Length of one step, metres; ``None`` for one grid cell.
    influence_m
        Distance from an obstacle point within which it repels, metres;
        ``None`` for twice the safety distance plus three cells (never
        beyond the sensor's range).
    ka
        Attractive gain (dimensionless: the pull's magnitude).
    kr
        Repulsive gain (dimensionless, with distances as fractions of the
        influence band and the sum averaged over the scan's rays).
    stall_steps
        Steps without getting closer to the goal (by a quarter step) that
        count as a local minimum.
    max_escapes
        Random-walk escapes from local minima before giving up.
    """

    step_m: float | None = None
    influence_m: float | None = None
    ka: float = 1.0
    kr: float = 1.0
    stall_steps: int = 12
    max_escapes: int = 8

    def __post_init__(self) -> None:
        if self.step_m is not None:
            require_positive(self.step_m, "step_m")
        if self.influence_m is not None:
            require_positive(self.influence_m, "influence_m")
        require_positive(self.ka, "ka")
        require_non_negative(self.kr, "kr")
        require_count(self.stall_steps, "stall_steps", 1)
        require_count(self.max_escapes, "max_escapes", 0)


@dataclass(frozen=True)
class Apf:
    """The artificial potential field avoider (``--planner apf``), keeping the safety distance.

    Attributes
    ----------
    ctx
        Sensor, safety distance and seed.
    params
        The field's parameters.
    """

    ctx: AvoidContext
    params: ApfParams = field(default_factory=ApfParams)

    @property
    def name(self) -> str:
        """``"apf"``."""
        return "apf"

    @property
    def clearance(self) -> Literal["contact", "safe"]:
        """``"safe"``: the vehicle keeps the safety distance."""
        return "safe"

    def bypass(self, hit: Hit, grid: FollowGrid, budget: int) -> Bypass:
        """Step along the field from the hit to the M-line past the obstacle.

        The vehicle may make three times ``budget`` steps (random-walk steps
        included): the allowance the wall followers have for turning back
        and trying the other side.
        """
        budget = 3 * budget
        goal = exit_goal(grid, hit)
        if goal is None:
            return gave_up(hit, "apf", "unreachable", "no point of the M-line past the obstacle is free")
        res = grid.spec.resolution
        step = self.params.step_m if self.params.step_m is not None else res
        field_ = _Field.of(self.ctx, self.params, grid, goal)
        walk = _Walk(grid=grid, hit=hit, goal=goal, step=step, t_goal=hit.mline.t(goal))
        rng = hit_rng(self.ctx.seed, hit)
        best, since, escapes = math.dist(hit.point, goal), 0, 0
        outcome: Outcome = "budget"
        notes: list[str] = []
        while walk.steps < budget:
            if walk.arrive():
                outcome = "left"
                break
            if since >= self.params.stall_steps:
                if escapes >= self.params.max_escapes:
                    notes.append(f"gave up after {escapes} escapes from local minima")
                    break
                escapes += 1
                field_.virtual.append(walk.pos)
                walk.random(rng, min(escapes * self.params.stall_steps, budget - walk.steps))
                best, since = math.dist(walk.pos, goal), 0
                if walk.left is not None:
                    outcome = "left"
                    break
                continue
            fx, fy = field_.force(walk.pos, walk.heading)
            moved = walk.along(math.atan2(fx, fy))
            if moved is None:
                outcome = "trapped"
                break
            if walk.left is not None:
                outcome = "left"
                break
            d = math.dist(walk.pos, goal)
            if d < best - 0.25 * step:
                best, since = d, 0
            else:
                since += 1
        if escapes:
            notes.append(f"{escapes} escape(s) from local minima (random walk, virtual obstacle)")
        return Bypass(
            path=walk.path,
            leave=walk.left,
            outcome=outcome,
            mode="apf",
            side=side_of(hit.mline, walk.path),
            steps=walk.steps,
            notes=tuple(notes),
        )


@dataclass
class _Field:
    """The potential field: attraction to the goal, repulsion from sensed and virtual obstacle points."""

    sensor: RangeSensor
    goal: XY
    safety_m: float
    rho0: float
    ka: float
    kr: float
    virtual: list[XY]

    @classmethod
    def of(cls, ctx: AvoidContext, params: ApfParams, grid: FollowGrid, goal: XY) -> _Field:
        """The field of one bypass, with a sensor reaching to the influence distance."""
        res = grid.spec.resolution
        full = ctx.sensor.params
        influence = params.influence_m if params.influence_m is not None else 2.0 * ctx.safety_m + 3.0 * res
        influence = min(max(influence, ctx.safety_m + res), full.range_m)
        # Only returns within the influence distance repel: the same sensor, looking no farther.
        short = RangeSensor(ctx.sensor.spec, ctx.sensor.obstacle, SensorParams(influence, full.offset_m), near=ctx.sensor.near)
        safety = min(ctx.safety_m, influence - res)
        return cls(short, goal, safety, influence - safety, params.ka, params.kr, [])

    def force(self, pos: XY, heading: float) -> tuple[float, float]:
        """The force at ``pos`` (east, north), the vehicle heading ``heading`` (radians, grid bearing)."""
        gx, gy = self.goal[0] - pos[0], self.goal[1] - pos[1]
        dg = math.hypot(gx, gy)
        fx, fy = (self.ka * gx / dg, self.ka * gy / dg) if dg > 0 else (0.0, 0.0)
        # Repulsion fades within one influence distance of the goal (Ge and Cui's
        # remedy for a goal near an obstacle): the goal is at the safe water's edge.
        kr = self.kr * min(dg / (self.rho0 + self.safety_m), 1.0)
        scan = self.sensor.scan(pos[0], pos[1], math.degrees(heading))
        hit = scan.hit
        if hit.any():
            rx, ry = _repulsion(pos, scan.x[hit], scan.y[hit], self.safety_m, self.rho0)
            n = scan.theta1.size
            fx += kr * rx / n
            fy += kr * ry / n
        if self.virtual:
            vx, vy = np.array([v[0] for v in self.virtual]), np.array([v[1] for v in self.virtual])
            rx, ry = _repulsion(pos, vx, vy, 0.0, self.rho0)
            fx += kr * rx
            fy += kr * ry
        return fx, fy


def _repulsion(
    pos: XY, ox: npt.NDArray[np.float64], oy: npt.NDArray[np.float64], safety_m: float, rho0: float
) -> tuple[float, float]:
    """Khatib's repulsion summed over points ``(ox, oy)``, distances beyond ``safety_m`` as fractions of ``rho0``."""
    dx, dy = pos[0] - ox, pos[1] - oy
    d = np.hypot(dx, dy)
    rho = np.maximum((d - safety_m) / rho0, _RHO_MIN)
    near = rho < 1.0
    if not near.any():
        return 0.0, 0.0
    mag = (1.0 / rho[near] - 1.0) / rho[near] ** 2
    dn = np.maximum(d[near], 1e-9)
    return float(np.sum(mag * dx[near] / dn)), float(np.sum(mag * dy[near] / dn))


@dataclass
class _Walk:
    """The vehicle stepping on the grid's free cells: where it is, where it has been, where it left."""

    grid: FollowGrid
    hit: Hit
    goal: XY
    step: float
    t_goal: float
    pos: XY = (0.0, 0.0)
    heading: float = 0.0
    path: list[XY] = field(default_factory=list)
    steps: int = 0
    left: XY | None = None

    def __post_init__(self) -> None:
        self.pos = self.hit.point
        self.path = [self.pos]
        bearing = self.hit.heading_deg if self.hit.heading_deg is not None else self.hit.mline.bearing_deg
        self.heading = math.radians(bearing)

    def arrive(self) -> bool:
        """Sail to the goal if it is within reach of a step and the way is clear."""
        if math.dist(self.pos, self.goal) <= 1.5 * self.step and self.grid.clear(self.pos, self.goal):
            self._go(self.goal)
            self.left = self.goal
            return True
        return False

    def along(self, course: float) -> XY | None:
        """One step as near ``course`` (radians, grid bearing) as is clear; ``None`` when no way is."""
        x, y = self.pos
        for turn in _TURNS_DEG:
            a = course + math.radians(turn)
            q = (x + self.step * math.sin(a), y + self.step * math.cos(a))
            if self.grid.clear(self.pos, q):
                self._leave_on_the_way(q)
                self._go(q if self.left is None else self.left)
                return q
        return None

    def random(self, rng: np.random.Generator, n: int) -> None:
        """A random walk of ``n`` steps: a random course, a new one whenever the way is not clear."""
        course = float(rng.uniform(0.0, 2.0 * math.pi))
        for _ in range(max(n, 0)):
            x, y = self.pos
            for _try in range(8):
                q = (x + self.step * math.sin(course), y + self.step * math.cos(course))
                if self.grid.clear(self.pos, q):
                    self._leave_on_the_way(q)
                    self._go(q if self.left is None else self.left)
                    break
                course = float(rng.uniform(0.0, 2.0 * math.pi))
            else:
                self.steps += 1
            if self.left is not None:
                return

    def _leave_on_the_way(self, q: XY) -> None:
        """Note the leave point if the step to ``q`` crosses the M-line between the goal and its end."""
        ml = self.hit.mline
        sp, sq = ml.side(self.pos), ml.side(q)
        if not ((sp > 0.0 >= sq) or (sp < 0.0 <= sq)):
            return
        lam = sp / (sp - sq)
        x = (self.pos[0] + lam * (q[0] - self.pos[0]), self.pos[1] + lam * (q[1] - self.pos[1]))
        t = ml.t(x)
        if self.t_goal - 1e-9 <= t <= 1.0 and self.grid.free_at(*x):
            self.left = ml.point(t)

    def _go(self, q: XY) -> None:
        if math.dist(self.pos, q) > 1e-9:
            self.heading = math.atan2(q[0] - self.pos[0], q[1] - self.pos[1])
        self.pos = q
        self.path.append(q)
        self.steps += 1


def exit_goal(grid: FollowGrid, hit: Hit) -> XY | None:
    """The M-line's first point past the obstacle at ``hit`` that is free in ``grid``: where to rejoin it.

    The centre, on the M-line, of the first free cell after the blocked
    stretch that starts at the hit (no earlier than the hit's ``t_exit``,
    the first point the simulation found the vehicle can reach); ``None``
    when the M-line never comes back into free cells before its end.
    """
    ml = hit.mline
    seg = MLine(hit.point, ml.b)
    if seg.length <= 0:
        return None
    sc = segment_cells(grid.spec, hit.point, ml.b)
    spec = grid.spec
    inside = spec.contains_rc(sc.rows, sc.cols)
    ok = np.zeros(len(sc), dtype=bool)
    idx = np.flatnonzero(inside)
    ok[idx] = grid.mask[sc.rows[idx], sc.cols[idx]]
    out = np.flatnonzero(~ok)
    if not len(out):
        return ml.b
    s_exit = (hit.t_exit - hit.t) / (1.0 - hit.t) if hit.t_exit < 1.0 and hit.t < 1.0 else 0.0
    back = np.flatnonzero(ok & (np.arange(len(sc)) > out[0]) & (sc.t1 > s_exit + 1e-9))
    if not len(back):
        return None
    k = int(back[0])
    p = seg.point(float(sc.t0[k] + sc.t1[k]) / 2.0)
    return p if grid.free_at(*p) else None


def hit_rng(seed: int, hit: Hit) -> np.random.Generator:
    """A generator seeded with the mission's seed and the hit's cells: the same hit, the same draws, in any order."""
    return np.random.default_rng([seed % 2**63, hit.cell, hit.blocked])


def side_of(mline: MLine, path: list[XY]) -> Literal["port", "starboard"]:
    """The side of the M-line the path went round on: that of its point farthest off the line."""
    sides = [mline.side(p) for p in path]
    far = max(sides, key=abs, default=0.0)
    return "port" if far >= 0.0 else "starboard"


def gave_up(hit: Hit, mode: str, outcome: Outcome, why: str) -> Bypass:
    """A bypass that did not start: the vehicle stays at the hit point."""
    return Bypass(path=[hit.point], leave=None, outcome=outcome, mode=mode, side="port", notes=(why,))
