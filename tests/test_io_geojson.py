"""GeoJSON output: winding, precision, ranges, determinism, and what GDAL reads back."""

from __future__ import annotations

import io
import json
import math
import re
from pathlib import Path
from typing import Any

import numpy as np
import pyogrio
import pytest
import shapely
from shapely.geometry import (
    GeometryCollection,
    LineString,
    MultiPolygon,
    Point,
    Polygon,
)
from shapely.geometry.base import BaseGeometry

from usvplan.io.geojson import STYLE, dumps, feature, feature_collection, write_geojson

# A clockwise square off Dalian with a counter-clockwise hole: both wrong
# for RFC 7946, which wants the exterior counter-clockwise and holes clockwise.
CW_EXTERIOR = [(121.5, 38.8), (121.5, 38.9), (121.6, 38.9), (121.6, 38.8), (121.5, 38.8)]
CCW_HOLE = [(121.52, 38.82), (121.54, 38.82), (121.54, 38.84), (121.52, 38.84), (121.52, 38.82)]


def signed_area(ring: list[list[float]]) -> float:
    """Shoelace area in square degrees: > 0 for a counter-clockwise ring."""
    return 0.5 * sum(x0 * y1 - x1 * y0 for (x0, y0), (x1, y1) in zip(ring, ring[1:]))


def sample_features() -> list[tuple[BaseGeometry, dict[str, Any]]]:
    return [
        (Polygon(CW_EXTERIOR, [CCW_HOLE]), {"kind": "area", **STYLE["area"]}),
        (
            LineString([(121.512345678912, 38.812345678912), (121.587654321, 38.887654321)]),
            {"kind": "route", "length_m": 10234.567, **STYLE["route"]},
        ),
        (Point(121.55, 38.85), {"kind": "csp", "name": "Départ", **STYLE["csp"]}),
    ]


def test_polygons_follow_the_right_hand_rule() -> None:
    assert signed_area([list(p) for p in CW_EXTERIOR]) < 0  # the input really is clockwise
    fc = feature_collection(
        [
            (Polygon(CW_EXTERIOR, [CCW_HOLE]), {}),
            (MultiPolygon([Polygon(CW_EXTERIOR, [CCW_HOLE]), Polygon([(122, 39), (122, 39.1), (122.1, 39)])]), {}),
        ]
    )
    doc = json.loads(dumps(fc))
    polygons = [doc["features"][0]["geometry"]["coordinates"], *doc["features"][1]["geometry"]["coordinates"]]
    assert len(polygons) == 3
    for rings in polygons:
        assert signed_area(rings[0]) > 0
        for hole in rings[1:]:
            assert signed_area(hole) < 0
    assert len(polygons[0]) == 2
    # Orientation only: the same area as given.
    assert math.isclose(abs(signed_area(polygons[0][0])), 0.01, rel_tol=1e-9)


def test_coordinates_have_at_most_seven_decimals_and_no_negative_zero() -> None:
    fc = feature_collection(
        [
            (LineString([(121.512345678912, 38.812345678912), (-0.000000001, 0.00001)]), {}),
            (Point(-1e-9, -2e-12), {}),
        ]
    )
    text = dumps(fc)
    numbers = re.findall(r"-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?", text)
    assert numbers  # the regex does see the coordinates
    for number in numbers:
        assert "e" not in number.lower(), number
        decimals = number.split(".")[1] if "." in number else ""
        assert len(decimals) <= 7, number
    assert "121.5123457,38.8123457" in text  # rounded, not truncated
    assert "[0.0,0.00001]" in text  # fixed notation, not 1e-05, and -0.0 is 0.0
    assert '"coordinates":[0.0,0.0]' in text
    assert "-0.0" not in text


def test_dumps_formats_numbers_of_any_collection() -> None:
    # A collection not made by feature_collection: raw -0.0 and a tiny value.
    fc = {
        "type": "FeatureCollection",
        "features": [
            {"type": "Feature", "geometry": {"type": "Point", "coordinates": [-0.0, -1e-12]}, "properties": {}}
        ],
    }
    assert '"coordinates":[0.0,0.0]' in dumps(fc)
    fc["features"][0]["geometry"]["coordinates"] = [float("nan"), 0.0]  # type: ignore[index]
    with pytest.raises(ValueError, match="finite"):
        dumps(fc)
    with pytest.raises(ValueError, match="FeatureCollection"):
        dumps({"type": "Feature"})


def test_precision_is_applied_to_the_values() -> None:
    fc = feature_collection([(Point(121.512345678, -38.81249), {})], precision=3)
    assert fc["features"][0]["geometry"]["coordinates"] == [121.512, -38.812]
    assert '"coordinates":[121.512,-38.812]' in dumps(fc)
    with pytest.raises(ValueError, match="precision"):
        feature_collection([(Point(0, 0), {})], precision=8)


@pytest.mark.parametrize(
    "geom",
    [
        Point(181.0, 0.0),
        Point(-180.5, 0.0),
        Point(0.0, 90.0001),
        LineString([(0, 0), (10, -91)]),
        Polygon([(0, 0), (1e6, 0), (0, 1e6)]),  # metres, not reprojected
        Point(float("nan"), 0.0),
        LineString([(0, 0), (float("inf"), 1)]),
    ],
)
def test_out_of_range_or_non_finite_coordinates_are_rejected(geom: BaseGeometry) -> None:
    with pytest.raises(ValueError):
        feature_collection([(geom, {})])


def test_range_limits_themselves_are_accepted() -> None:
    fc = feature_collection([(LineString([(-180, -90), (180, 90)]), {})])
    assert fc["features"][0]["geometry"]["coordinates"] == [[-180.0, -90.0], [180.0, 90.0]]


def test_empty_geometries_are_dropped() -> None:
    fc = feature_collection(
        [
            (LineString(), {"kind": "lane", "i": 0}),
            (Point(1, 2), {"kind": "csp"}),
            (Polygon(), {"kind": "missed_area"}),
            (GeometryCollection(), {}),
        ]
    )
    assert [f["properties"]["kind"] for f in fc["features"]] == ["csp"]
    with pytest.raises(ValueError, match="empty"):
        feature(LineString(), {})


def test_properties_are_plain_json_in_order() -> None:
    props = {
        "z": np.float64(1.25),
        "a": np.int64(7),
        "ok": np.bool_(True),
        "nan": float("nan"),
        "inf": np.float32("inf"),
        "list": np.array([1.5, 2.5]),
        "name": "Île",
    }
    f = feature(Point(0, 0), props)
    assert list(f["properties"]) == list(props)
    assert f["properties"] == {
        "z": 1.25,
        "a": 7,
        "ok": True,
        "nan": None,
        "inf": None,
        "list": [1.5, 2.5],
        "name": "Île",
    }
    assert type(f["properties"]["a"]) is int and type(f["properties"]["ok"]) is bool
    text = dumps({"type": "FeatureCollection", "features": [f]})
    assert '"nan":null,"inf":null' in text and '"name":"Île"' in text  # UTF-8, not \u escapes


def test_text_layout_is_one_feature_per_line_and_deterministic() -> None:
    a = dumps(feature_collection(sample_features()))
    b = dumps(feature_collection(sample_features()))
    assert a == b
    lines = a.split("\n")
    assert lines[0] == '{"type":"FeatureCollection","features":['
    assert lines[-2:] == ["]}", ""]  # closing line, then the trailing newline
    feature_lines = lines[1:-2]
    assert len(feature_lines) == 3
    for i, line in enumerate(feature_lines):
        obj = json.loads(line.rstrip(","))
        assert obj["type"] == "Feature"
        assert line.endswith(",") == (i < 2)
    doc = json.loads(a)
    assert "crs" not in doc and all("crs" not in f for f in doc["features"])
    assert dumps(feature_collection([])) == '{"type":"FeatureCollection","features":[]}\n'


def test_write_to_path_and_stream_match(tmp_path: Path) -> None:
    fc = feature_collection(sample_features())
    path = tmp_path / "plan.geojson"
    write_geojson(path, fc)
    stream = io.StringIO()
    write_geojson(stream, fc)
    assert path.read_bytes() == stream.getvalue().encode("utf-8")
    assert path.read_bytes().endswith(b"]}\n") and b"\r" not in path.read_bytes()


def test_round_trip_through_gdal(tmp_path: Path) -> None:
    features = sample_features()
    path = tmp_path / "plan.geojson"
    write_geojson(path, feature_collection(features))
    df = pyogrio.read_dataframe(path)
    assert len(df) == len(features)
    assert df.crs is not None and df.crs.to_epsg() == 4326
    for (geom, props), back in zip(features, df.geometry):
        assert shapely.equals_exact(shapely.normalize(geom), shapely.normalize(back), tolerance=1e-7)
    assert list(df["kind"]) == ["area", "route", "csp"]
    assert df["length_m"][1] == pytest.approx(10234.567)
    assert df["name"][2] == "Départ"
    assert df["stroke"][1] == STYLE["route"]["stroke"]


def test_style_sets_use_simplestyle_names() -> None:
    simplestyle = {
        "stroke",
        "stroke-width",
        "stroke-opacity",
        "fill",
        "fill-opacity",
        "marker-color",
        "marker-symbol",
        "marker-size",
    }
    kinds = {"route", "track", "lane", "csp", "end", "hit_point", "leave_point", "missed_area", "area"}
    assert set(STYLE) == kinds
    for kind, style in STYLE.items():
        assert style and set(style) <= simplestyle, kind
        for key in ("stroke", "fill", "marker-color"):
            if key in style:
                assert re.fullmatch(r"#[0-9a-f]{6}", str(style[key])), (kind, key)
    assert STYLE["area"]["fill-opacity"] == 0.0  # outline only
    assert STYLE["missed_area"]["fill-opacity"] == 0.3
    route_width, track_width = STYLE["route"]["stroke-width"], STYLE["track"]["stroke-width"]
    assert isinstance(route_width, (int, float)) and isinstance(track_width, (int, float))
    assert route_width > track_width  # the route reads bold over the track
