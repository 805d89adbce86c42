"""The paper's mode decision: its truth table, and L_r and L_l measured by the sensor on a hand-made world."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pyproj import CRS

from usvplan.avoid.decision import (
    BorderLengths,
    decide_mode,
    measure_borders,
    observation_point,
)
from usvplan.grid.follow import Hit, MLine
from usvplan.grid.spec import GridSpec
from usvplan.sensor import RangeSensor, SensorParams

INF = math.inf
D = 100.0  # track spacing: D/2 = 50


@pytest.mark.parametrize(
    ("l_r", "l_l", "mode"),
    [
        (10.0, 10.0, "3"),  # both under D/2: go right round
        (49.9, 0.0, "3"),
        (0.0, 0.0, "3"),
        (60.0, 10.0, "1"),  # far to starboard: round to port
        (10.0, 60.0, "2"),  # far to port: round to starboard
        (50.0, 10.0, "1"),  # exactly D/2 is not under it
        (10.0, 50.0, "2"),
        (60.0, 60.0, "1"),  # a tie goes to mode 1
        (INF, 60.0, "1"),
        (60.0, INF, "2"),
        (INF, INF, "1"),
        (INF, 0.0, "1"),
        (0.0, INF, "2"),
    ],
)
def test_mode_truth_table(l_r: float, l_l: float, mode: str) -> None:
    assert decide_mode(BorderLengths(l_r=l_r, l_l=l_l, hits=1), D) == mode


def _sensor(obstacle: np.ndarray, range_m: float) -> RangeSensor:
    rows, cols = obstacle.shape
    spec = GridSpec(west=0.0, north=float(rows), resolution=1.0, rows=rows, cols=cols, crs=CRS.from_epsg(32651))
    return RangeSensor(spec, obstacle, SensorParams(range_m=range_m))


def test_lengths_of_a_bar_reaching_far_to_port() -> None:
    # Heading north at x = 60.5; a bar across the way from x = 10 to 66 at y = 40..45:
    # 50 m to port (west), 5 m to starboard (east), all within the sensor's 80 m.
    obstacle = np.zeros((100, 120), dtype=bool)
    obstacle[100 - 45 : 100 - 40, 10:66] = True
    sensor = _sensor(obstacle, 80.0)
    lengths = measure_borders(sensor, (60.5, 20.5), 0.0)
    assert lengths.l_l == pytest.approx(50.5, abs=1.0)
    assert lengths.l_r == pytest.approx(5.5, abs=1.0)
    assert decide_mode(lengths, 40.0) == "2"
    assert decide_mode(lengths, 120.0) == "3"


def test_a_border_running_out_of_range_sideways_is_infinite() -> None:
    # The same bar, but reaching 200 m to port: beyond the 80 m range, off the bow by more than 45 degrees.
    obstacle = np.zeros((100, 300), dtype=bool)
    obstacle[100 - 45 : 100 - 40, 0:206] = True
    lengths = measure_borders(_sensor(obstacle, 80.0), (200.5, 20.5), 0.0)
    assert lengths.l_l == INF
    assert lengths.l_r == pytest.approx(5.5, abs=1.0)
    assert decide_mode(lengths, 40.0) == "2"


def test_nothing_in_range_measures_nothing() -> None:
    obstacle = np.zeros((300, 300), dtype=bool)
    obstacle[0:5, 0:5] = True
    lengths = measure_borders(_sensor(obstacle, 50.0), (150.5, 150.5), 0.0)
    assert (lengths.l_r, lengths.l_l, lengths.hits) == (0.0, 0.0, 0)


def test_the_view_is_taken_half_a_range_back_but_not_before_the_run_began() -> None:
    ml = MLine((0.0, 0.0), (0.0, 1000.0))
    hit = Hit(mline=ml, point=(0.0, 500.0), t=0.5, cell=0, blocked=1, direction=1, leg=0, t_from=0.0)
    assert observation_point(hit, 200.0) == pytest.approx((0.0, 400.0))
    late = Hit(mline=ml, point=(0.0, 500.0), t=0.5, cell=0, blocked=1, direction=1, leg=0, t_from=0.45)
    assert observation_point(late, 200.0) == pytest.approx((0.0, 450.0))
