"""Choosing and using the local metric CRS."""

from __future__ import annotations

import pytest
from pyproj import CRS
from shapely.geometry import LineString, Point, box

from usvplan.cli.options import option_name
from usvplan.crs import WGS84, crs_label, parse_crs, to_crs, utm_crs_for
from usvplan.errors import ParameterError


@pytest.mark.parametrize(
    ("lon", "lat", "epsg"),
    [
        (121.55, 38.83, 32651),  # Dalian
        (-76.47, 38.97, 32618),  # Annapolis
        (-156.89, 20.74, 32604),  # Lanai
        (151.2, -33.9, 32756),  # Sydney, southern hemisphere
        (5.3, 60.4, 32632),  # Bergen: the Norway exception
        (15.0, 78.0, 32633),  # Svalbard
        (180.0, 0.0, 32601),  # the antimeridian wraps to zone 1
    ],
)
def test_utm_zone(lon: float, lat: float, epsg: int) -> None:
    assert utm_crs_for(lon, lat).to_epsg() == epsg


def test_utm_zone_rejects_nonsense() -> None:
    with pytest.raises(ParameterError):
        utm_crs_for(float("nan"), 10)


@pytest.mark.parametrize("text", ["EPSG:4326", "EPSG:2263", "not a crs"])
def test_parse_crs_needs_a_metric_projection(text: str) -> None:
    with pytest.raises(ParameterError, match="^crs ") as err:
        parse_crs(text)
    # The library names its parameter; the CLI names the option it comes from.
    assert err.value.param == "crs"
    assert err.value.message(option_name).startswith(f"--crs {text!r}: ")


def test_parse_crs_accepts_utm() -> None:
    assert crs_label(parse_crs("EPSG:32651")) == "EPSG:32651"


def test_reprojection_round_trip_and_densify() -> None:
    utm = CRS.from_epsg(32651)
    g = box(121.5, 38.8, 121.6, 38.85)
    back = to_crs(to_crs(g, WGS84, utm), utm, WGS84)
    assert back.hausdorff_distance(g) < 1e-7  # degrees: about a centimetre
    # A 9 km parallel is a curve in UTM; densified, its midpoint is where the
    # parallel really is, not on the chord between the ends.
    line = LineString([(121.5, 38.8), (121.6, 38.8)])
    dense = to_crs(line, WGS84, utm)
    chord = to_crs(line, WGS84, utm, densify=False)
    mid = to_crs(LineString([(121.55, 38.8), (121.55, 38.8001)]), WGS84, utm).coords[0]
    assert dense.distance(Point(mid)) < 0.01
    assert chord.distance(Point(mid)) > 0.5
