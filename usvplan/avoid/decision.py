"""The paper's multi-mode decision (section 3.2.2, figure 9): L_r, L_l and the mode.

At a hit point the sensor measures L_r and L_l, how far the visible border of
the obstacle met reaches to starboard and to port of the track (along the
hull's Y axis), and compares them with D/2, half the track spacing (see
:mod:`usvplan.avoid.multimode` for what each mode sails and the choices
made where the paper is silent).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy import ndimage

from usvplan.geometry import XY
from usvplan.grid.components import EIGHT
from usvplan.grid.follow import Hit
from usvplan.sensor import RangeSensor

#: Bearing off the bow beyond which a border reaching the range limit runs out of range sideways.
SIDEWAYS_DEG = 45.0

Mode = Literal["1", "2", "3"]


@dataclass(frozen=True)
class BorderLengths:
    """What the sensor saw of the obstacle met.

    Attributes
    ----------
    l_r, l_l
        Lateral extent of its visible border to starboard and to port,
        metres (``inf`` when the border runs out of range sideways).
    hits
        Rays that landed on it.
    """

    l_r: float
    l_l: float
    hits: int


def measure_borders(sensor: RangeSensor, at: XY, bearing_deg: float) -> BorderLengths:
    """Scan from ``at`` heading ``bearing_deg`` and measure L_r and L_l of the obstacle ahead."""
    scan = sensor.scan(at[0], at[1], bearing_deg)
    hit = scan.hit
    if not hit.any():
        return BorderLengths(0.0, 0.0, 0)
    theta = np.angle(np.exp(1j * scan.theta1))  # (-pi, pi]
    ahead = hit & (np.abs(theta) <= math.radians(SIDEWAYS_DEG))
    pick = np.flatnonzero(ahead) if ahead.any() else np.flatnonzero(hit)
    first = int(pick[np.argmin(np.abs(theta[pick]) if ahead.any() else scan.ranges[pick])])
    spec = sensor.spec
    r_m = sensor.params.range_m
    pad = int(math.ceil(r_m / spec.resolution)) + 2
    r0c, c0c = spec.rowcol(at[0], at[1])
    r0, r1 = max(int(r0c) - pad, 0), min(int(r0c) + pad + 1, spec.rows)
    c0, c1 = max(int(c0c) - pad, 0), min(int(c0c) + pad + 1, spec.cols)
    labels, _ = ndimage.label(sensor.obstacle[r0:r1, c0:c1], structure=EIGHT)
    target_r, target_c = int(scan.rows[first]) - r0, int(scan.cols[first]) - c0
    if not (0 <= target_r < labels.shape[0] and 0 <= target_c < labels.shape[1]) or labels[target_r, target_c] == 0:
        # The ray left the grid: the grid's edge is what it met.
        return BorderLengths(math.inf, math.inf, 1)
    target = labels[target_r, target_c]
    rows_ok = (scan.rows - r0 >= 0) & (scan.rows - r0 < labels.shape[0])
    cols_ok = (scan.cols - c0 >= 0) & (scan.cols - c0 < labels.shape[1])
    on = hit & rows_ok & cols_ok
    on_target = np.zeros_like(hit)
    idx = np.flatnonzero(on)
    on_target[idx] = labels[scan.rows[idx] - r0, scan.cols[idx] - c0] == target
    y = scan.hull_y
    port = on_target & (y > 0)
    stbd = on_target & (y < 0)
    l_l = float(y[port].max()) if port.any() else 0.0
    l_r = float((-y[stbd]).max()) if stbd.any() else 0.0
    # Does the obstacle's visible border run out of range sideways?
    far = on_target & (scan.ranges >= r_m - 1.5 * spec.resolution) & (np.abs(theta) >= math.radians(SIDEWAYS_DEG))
    if (far & (y > 0)).any():
        l_l = math.inf
    if (far & (y < 0)).any():
        l_r = math.inf
    return BorderLengths(l_r=l_r, l_l=l_l, hits=int(on_target.sum()))


def observation_point(hit: Hit, range_m: float) -> XY:
    """Where the decision's view is taken: half the sensor range back along the M-line from the hit.

    The sensor has been looking ahead all the way in; at the hit point
    itself a vehicle hugging a jagged border sees little of it. The view is
    taken no farther back than where this straight run began.
    """
    length = hit.mline.length
    if length <= 0:
        return hit.point
    t = max(hit.t - 0.5 * range_m / length, hit.t_from, 0.0)
    return hit.mline.point(t) if t < hit.t else hit.point


def decide_mode(lengths: BorderLengths, spacing_m: float) -> Mode:
    """The paper's mode from L_r, L_l and the track spacing D (ties go to mode 1)."""
    half = spacing_m / 2.0
    if lengths.l_r < half and lengths.l_l < half:
        return "3"
    if lengths.l_r >= lengths.l_l:
        return "1"
    return "2"
