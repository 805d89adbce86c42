"""Binarisation of raster charts: thresholds, colour classes, ink and specks."""

from __future__ import annotations

import numpy as np
import pytest
import rasterio

from usvplan import binarize
from usvplan.binarize import INK
from usvplan.chart import NODATA, OBSTACLE, WATER

from .conftest import data_path


def _between_class_variance(v: np.ndarray, t: float) -> float:
    lo, hi = v[v <= t], v[v > t]
    if lo.size == 0 or hi.size == 0:
        return 0.0
    w0, w1 = lo.size / v.size, hi.size / v.size
    return w0 * w1 * (lo.mean() - hi.mean()) ** 2


def test_otsu_maximises_between_class_variance() -> None:
    rng = np.random.default_rng(7)
    v = np.concatenate([rng.normal(60, 12, 4000), rng.normal(190, 20, 6000)]).clip(0, 255)
    t = binarize.otsu_threshold(v)
    assert 90 < t < 160
    # No other cut on a fine scan does better than a hair.
    best = max(_between_class_variance(v, c) for c in np.linspace(v.min(), v.max(), 600))
    assert _between_class_variance(v, t) >= 0.995 * best


def test_otsu_of_a_constant_is_that_constant() -> None:
    assert binarize.otsu_threshold(np.full(10, 3.0)) == 3.0


def test_noaa_palette_classes(sample) -> None:  # type: ignore[no-untyped-def]
    with rasterio.open(data_path("rnc/noaa_19347/19347_2.KAP")) as ds:
        cmap = ds.colormap(1)
    pal = np.array([cmap[i][:3] for i in range(9)])
    cls = binarize.classify_palette(pal, binarize.NOAA_LAND_COLORS, binarize.NOAA_WATER_COLORS, 40.0)
    # 7 buff land, 6 drying green; 1 white and 8 blue water; black text,
    # magenta aids, blue lettering, green symbols and grey contours are ink.
    assert [int(c) for c in cls] == [INK, WATER, INK, INK, INK, INK, OBSTACLE, OBSTACLE, WATER]


def test_values_one_list_makes_the_rest_the_other_class() -> None:
    band = np.array([[1, 2, 3], [1, 1, 0]])
    valid = band != 0
    out = binarize.classify_values(band, valid, [1], [])
    assert out.tolist() == [[WATER, OBSTACLE, OBSTACLE], [WATER, WATER, NODATA]]
    both = binarize.classify_values(band, valid, [1], [2])
    assert both.tolist() == [[WATER, OBSTACLE, INK], [WATER, WATER, NODATA]]


def test_threshold_water_side() -> None:
    band = np.array([[10, 200]])
    valid = np.ones_like(band, dtype=bool)
    assert binarize.classify_threshold(band, valid, 100, "above").tolist() == [[OBSTACLE, WATER]]
    assert binarize.classify_threshold(band, valid, 100, "below").tolist() == [[WATER, OBSTACLE]]


def test_ink_takes_the_class_of_the_nearest_fill() -> None:
    c = np.full((20, 40), WATER, dtype=np.uint8)
    c[:, 25:] = OBSTACLE
    c[8:12, 5:10] = INK  # a sounding in the water
    c[3:6, 30:36] = INK  # a name on the land
    c[:, 24:26] = INK  # the coastline's black line
    out = binarize.resolve_ink(c)
    assert (out[8:12, 5:10] == WATER).all()
    assert (out[3:6, 30:36] == OBSTACLE).all()
    assert (out[:, 24] == WATER).all() and (out[:, 25] == OBSTACLE).all()
    assert not (out == INK).any()


def test_all_ink_is_an_error() -> None:
    with pytest.raises(ValueError):
        binarize.resolve_ink(np.full((3, 3), INK, dtype=np.uint8))


def test_specks_below_the_limit_are_removed() -> None:
    c = np.full((30, 30), WATER, dtype=np.uint8)
    c[5:7, 5:7] = OBSTACLE  # 4-pixel speck
    c[15:25, 15:25] = OBSTACLE  # 100-pixel islet
    c[18:20, 18:20] = WATER  # 4-pixel hole in it
    out, land, water = binarize.remove_specks(c, 5)
    assert (land, water) == (1, 1)
    assert (out[5:7, 5:7] == WATER).all()
    assert (out[15:25, 15:25] == OBSTACLE).all()
    kept, land, water = binarize.remove_specks(c, 4)
    assert (land, water) == (0, 0) and np.array_equal(kept, c)


def test_rgb_classes_match_palette_classes() -> None:
    rgb = np.zeros((3, 2, 3), dtype=np.uint8)
    colours = [(244, 232, 193), (255, 255, 255), (0, 0, 0), (209, 221, 239), (214, 219, 201), (219, 73, 150)]
    for i, (r, g, b) in enumerate(colours):
        rgb[:, i // 3, i % 3] = (r, g, b)
    out = binarize.classify_rgb(rgb, np.ones((2, 3), bool), binarize.NOAA_LAND_COLORS, binarize.NOAA_WATER_COLORS, 40)
    assert out.tolist() == [[OBSTACLE, WATER, INK], [WATER, OBSTACLE, INK]]
