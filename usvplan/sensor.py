"""The scripted range sensor: deterministic ray casting on the true world.

The *true* world is what is really there: the charted obstacles plus the
unknown obstacles that only the sensor can see. The sensor has range R and
sees all round (360 degrees). It returns detections in the sensor frame
(range ``d``, bearing ``theta1`` from the bow) and converts them to the hull
frame and the global frame by the paper's equations (1) and (2).

Frames (see ``docs/design.md``). The paper's equations are used as written:

* (1) hull: ``x = d cos(theta1) + x_r``, ``y = d sin(theta1)``, with the
  sensor ``x_r`` metres forward of the hull origin;
* (2) global: ``x_b = x_u + x_r cos(a_u + pi/2) + d cos(a_u + pi/2 + theta1)``,
  ``y_b = y_u + x_r sin(a_u + pi/2) + d sin(a_u + pi/2 + theta1)``.

They are consistent with a counter-clockwise global frame (x east, y north,
the local CRS), ``a_u`` the heading measured counter-clockwise from the
global y axis (grid north) and ``theta1`` counter-clockwise from the bow, so
positive hull ``y`` is to port. The paper's text calls hull Y starboard; its
equations do not, and usvplan follows the equations: starboard is negative
hull ``y``. :func:`heading_to_au` converts a grid bearing to ``a_u``.

Sensing is skipped where nothing can be in range: :attr:`RangeSensor.near`
marks the cells within R of an obstacle and answers in O(1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy import ndimage

from usvplan.errors import ParameterError
from usvplan.geometry import Mask
from usvplan.grid.spec import GridSpec
from usvplan.params import (
    MAX_DISTANCE_M,
    require_at_most,
    require_finite,
    require_positive,
)


@dataclass(frozen=True)
class SensorParams:
    """The range sensor.

    Attributes
    ----------
    range_m
        Detection range R, metres.
    offset_m
        Sensor position forward of the hull origin (``x_r``), metres.
    rays
        Rays per scan; ``None`` for enough that neighbouring rays are at most
        one cell apart at full range.
    """

    range_m: float = 200.0
    offset_m: float = 0.0
    rays: int | None = None

    def __post_init__(self) -> None:
        require_positive(self.range_m, "range_m")
        require_at_most(self.range_m, MAX_DISTANCE_M, "range_m")
        require_finite(self.offset_m, "offset_m")
        if self.rays is not None and self.rays < 4:
            raise ParameterError("rays", f"must be 4 or more for a scan, not {self.rays}")


def heading_to_au(bearing_deg: float) -> float:
    """The paper's ``a_u`` (radians, counter-clockwise from grid north) of a grid bearing."""
    return -math.radians(bearing_deg)


def sensor_to_hull(d: npt.ArrayLike, theta1: npt.ArrayLike, x_r: float) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Equation (1): a detection at range ``d``, bearing ``theta1`` (radians) to hull ``(x, y)``."""
    d = np.asarray(d, dtype=np.float64)
    th = np.asarray(theta1, dtype=np.float64)
    return d * np.cos(th) + x_r, d * np.sin(th)


def hull_to_global(
    x_u: float, y_u: float, a_u: float, x_r: float, d: npt.ArrayLike, theta1: npt.ArrayLike
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Equation (2): a detection to global coordinates (metres, local CRS)."""
    d = np.asarray(d, dtype=np.float64)
    th = np.asarray(theta1, dtype=np.float64)
    base = a_u + math.pi / 2.0
    x_b = x_u + x_r * math.cos(base) + d * np.cos(base + th)
    y_b = y_u + x_r * math.sin(base) + d * np.sin(base + th)
    return x_b, y_b


@dataclass(frozen=True)
class Scan:
    """One 360-degree scan.

    Attributes
    ----------
    theta1
        Ray bearings from the bow, radians, counter-clockwise.
    ranges
        Range of the first obstacle on each ray, metres; ``inf`` for none.
    hull_x, hull_y
        Detections in the hull frame (NaN where nothing was hit).
    x, y
        Detections in the global frame, metres.
    rows, cols
        Cells of the detections (-1 where nothing was hit).
    """

    theta1: npt.NDArray[np.float64]
    ranges: npt.NDArray[np.float64]
    hull_x: npt.NDArray[np.float64]
    hull_y: npt.NDArray[np.float64]
    x: npt.NDArray[np.float64]
    y: npt.NDArray[np.float64]
    rows: npt.NDArray[np.int64]
    cols: npt.NDArray[np.int64]

    @property
    def hit(self) -> npt.NDArray[np.bool_]:
        """Rays that met an obstacle within range."""
        return np.isfinite(self.ranges)


class RangeSensor:
    """Ray casting on the true obstacle grid.

    Parameters
    ----------
    spec
        The grid.
    obstacle
        True obstacle cells (charted, unknown, no data); off the grid counts
        as an obstacle.
    params
        Range, offset and ray count.
    near
        Cells within range of an obstacle, if already computed.
    """

    def __init__(self, spec: GridSpec, obstacle: Mask, params: SensorParams, near: Mask | None = None) -> None:
        self.spec = spec
        self.obstacle = obstacle
        self.params = params
        self.near = near if near is not None else self._near()
        r = params.range_m
        n = params.rays or int(min(4096, max(64, math.ceil(2 * math.pi * r / spec.resolution))))
        self._theta = np.linspace(0.0, 2 * math.pi, n, endpoint=False)
        step = spec.resolution / 2.0
        self._dist = np.arange(step, r + step / 2, step)

    def _near(self) -> Mask:
        r = self.params.range_m + self.spec.resolution
        pad = int(math.ceil(r / self.spec.resolution))
        if not self.obstacle.any():
            out = np.zeros(self.spec.shape, dtype=bool)
        else:
            out = ndimage.distance_transform_edt(~self.obstacle, sampling=self.spec.resolution) <= r
        # The grid's edge is an obstacle too.
        out[:pad, :] = True
        out[-pad:, :] = True
        out[:, :pad] = True
        out[:, -pad:] = True
        return np.asarray(out)

    def anything_in_range(self, x: float, y: float) -> bool:
        """O(1): could an obstacle be within range of ``(x, y)``?"""
        r, c = self.spec.rowcol(x, y)
        if not self.spec.contains_rc(r, c):
            return True
        return bool(self.near[int(r), int(c)])

    def scan(self, x: float, y: float, bearing_deg: float) -> Scan:
        """A 360-degree scan from ``(x, y)`` heading ``bearing_deg`` (grid)."""
        n = self._theta.size
        nan = np.full(n, np.nan)
        if not self.anything_in_range(x, y):
            none = np.full(n, -1, dtype=np.int64)
            return Scan(self._theta, np.full(n, np.inf), nan, nan.copy(), nan.copy(), nan.copy(), none, none.copy())
        a_u = heading_to_au(bearing_deg)
        xr = self.params.offset_m
        gx, gy = hull_to_global(x, y, a_u, xr, self._dist[None, :], self._theta[:, None])
        rows, cols = self.spec.rowcol(gx, gy)
        inside = self.spec.contains_rc(rows, cols)
        rr = np.clip(rows, 0, self.spec.rows - 1)
        cc = np.clip(cols, 0, self.spec.cols - 1)
        blocked = ~inside | self.obstacle[rr, cc]
        any_hit = blocked.any(axis=1)
        first = np.argmax(blocked, axis=1)
        ranges = np.where(any_hit, self._dist[first], np.inf)
        k = np.arange(n)
        hr = np.where(any_hit, rows[k, first], -1)
        hc = np.where(any_hit, cols[k, first], -1)
        d = np.where(any_hit, ranges, np.nan)
        hx, hy = sensor_to_hull(d, self._theta, xr)
        gx1, gy1 = hull_to_global(x, y, a_u, xr, d, self._theta)
        return Scan(self._theta, ranges, hx, hy, gx1, gy1, hr.astype(np.int64), hc.astype(np.int64))
