"""The built-in coastline: world land polygons embedded in ``roaring-landmask``.

``roaring-landmask`` (MIT) embeds two global land-polygon sets: GSHHG at full
resolution (Wessel & Smith, LGPL-3) and the OpenStreetMap land polygons
(ODbL 1.0, (c) OpenStreetMap contributors). Taking the whole world out of it
costs about 25 s and 1 GB, so it is done once per provider and kept in the
user's cache as a FlatGeobuf file with a spatial index; a plan then reads
only the features meeting its grid's window (a few milliseconds).

Continents are single polygons of up to a million vertices in these sets.
They are cut into pieces of at most :data:`MAX_PIECE_VERTICES` vertices and
one degree across before they are stored, so that a window reads only the
coast near it. The pieces share their cut edges; the grid world takes the
union of obstacles, so the cuts leave no trace on the grid or in the
clearance measured against the chart's geometry.

The cache folder is ``platformdirs.user_cache_dir("usvplan")`` unless the
``USVPLAN_CACHE_DIR`` environment variable names another one.
"""

from __future__ import annotations

import os
import tempfile
import time
from dataclasses import dataclass
from importlib.metadata import version
from pathlib import Path

import numpy as np
import numpy.typing as npt
import shapely
from pyproj import CRS
from shapely.geometry.base import BaseGeometry

from usvplan.chart import VectorChart
from usvplan.errors import FileInputError, ParameterError
from usvplan.io.vector import BBox, read_vector_chart

#: What ``--chart`` names the built-in coastline with.
PREFIX = "builtin"

#: The default provider: it agrees better with a surveyed chart (docs/builtin_coastline.md).
DEFAULT_PROVIDER = "gshhg"

#: Largest stored piece, vertices: a window reads pieces of this size at most.
MAX_PIECE_VERTICES = 4096

#: Widest stored piece, degrees.
MAX_PIECE_DEG = 1.0

#: Bump when the stored layout changes, so that old caches are rebuilt.
CACHE_FORMAT = 1


@dataclass(frozen=True)
class Provider:
    """One embedded land-polygon set.

    Attributes
    ----------
    name
        ``gshhg`` or ``osm``, as in ``--chart builtin:NAME``.
    title
        The dataset's name, for the report.
    licence
        Its licence and the attribution it requires.
    """

    name: str
    title: str
    licence: str


PROVIDERS = {
    "gshhg": Provider(
        "gshhg",
        "GSHHG full resolution (Wessel & Smith), through roaring-landmask",
        "GSHHG: LGPL-3.0; roaring-landmask: MIT",
    ),
    "osm": Provider(
        "osm",
        "OpenStreetMap land polygons, through roaring-landmask",
        "Open Database License (ODbL) 1.0: (c) OpenStreetMap contributors",
    ),
}


def is_builtin(chart: str) -> bool:
    """Whether ``--chart`` names the built-in coastline (``builtin`` or ``builtin:NAME``)."""
    return chart == PREFIX or chart.startswith(PREFIX + ":")


def provider_of(chart: str) -> Provider:
    """The provider a ``builtin[:NAME]`` chart names.

    Raises
    ------
    ParameterError
        For a name that is not a provider.
    """
    name = chart.partition(":")[2] or DEFAULT_PROVIDER
    if name not in PROVIDERS:
        known = ", ".join(f"{PREFIX}:{n}" for n in PROVIDERS)
        raise ParameterError("charts", f"{chart!r} is not a built-in coastline (choose {known})")
    return PROVIDERS[name]


def cache_dir() -> Path:
    """The folder holding the extracted coastlines."""
    given = os.environ.get("USVPLAN_CACHE_DIR")
    if given:
        return Path(given)
    import platformdirs

    return Path(platformdirs.user_cache_dir("usvplan"))


def cache_path(provider: Provider) -> Path:
    """Where one provider's extract lives (named by the embedded data's version)."""
    rl = version("roaring-landmask")
    return cache_dir() / f"land-{provider.name}-rl{rl}-v{CACHE_FORMAT}.fgb"


def is_cached(provider: Provider) -> bool:
    """Whether the provider's extract is in the cache already."""
    return cache_path(provider).is_file()


def build_cache(provider: Provider) -> float:
    """Extract a provider's world land polygons into the cache; return the seconds it took.

    The file is written under a temporary name and renamed into place, so
    an interrupted build leaves no half-written cache and two processes
    building at once both end with a whole file.

    Raises
    ------
    FileInputError
        When the cache folder cannot be written.
    """
    t0 = time.perf_counter()
    target = cache_path(provider)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=".building-", suffix=".fgb", dir=target.parent)
        os.close(fd)
    except OSError as exc:
        raise FileInputError(str(target.parent), f"cannot write the coastline cache: {exc.strerror}") from None
    try:
        pieces = world_pieces(provider)
        _write_pieces(tmp, pieces)
        os.replace(tmp, target)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return time.perf_counter() - t0


def world_pieces(provider: Provider) -> npt.NDArray[np.object_]:
    """The provider's land polygons, continents cut into pieces, lon/lat degrees."""
    import roaring_landmask as rl

    kind = rl.LandmaskProvider.Gshhg if provider.name == "gshhg" else rl.LandmaskProvider.Osm
    polygons = shapely.get_parts(shapely.from_wkb(rl.Shapes.new(kind).wkb(kind)))
    sizes = shapely.get_num_coordinates(polygons)
    pieces: list[BaseGeometry] = list(polygons[sizes <= MAX_PIECE_VERTICES])
    for big in polygons[sizes > MAX_PIECE_VERTICES]:
        _cut(big, pieces)
    return np.asarray(pieces, dtype=object)


def _cut(polygon: BaseGeometry, out: list[BaseGeometry]) -> None:
    """Halve ``polygon`` across its longer side until each piece is small; append the pieces."""
    stack = [polygon]
    while stack:
        poly = stack.pop()
        minx, miny, maxx, maxy = poly.bounds
        wide, tall = maxx - minx, maxy - miny
        if shapely.get_num_coordinates(poly) <= MAX_PIECE_VERTICES and max(wide, tall) <= MAX_PIECE_DEG:
            out.append(poly)
            continue
        if wide >= tall:
            mid = (minx + maxx) / 2
            halves = [(minx, miny, mid, maxy), (mid, miny, maxx, maxy)]
        else:
            mid = (miny + maxy) / 2
            halves = [(minx, miny, maxx, mid), (minx, mid, maxx, maxy)]
        for rect in halves:
            part = shapely.clip_by_rect(poly, *rect)
            stack.extend(p for p in shapely.get_parts(part) if p.geom_type == "Polygon" and not p.is_empty)


def _write_pieces(path: str, pieces: npt.NDArray[np.object_]) -> None:
    import pyogrio

    pyogrio.raw.write(
        path,
        shapely.to_wkb(pieces),
        fields=[],
        field_data=[],
        driver="FlatGeobuf",
        crs="EPSG:4326",
        geometry_type="Polygon",
        layer="land",
        SPATIAL_INDEX="YES",
    )


def read_builtin_chart(chart: str, local_crs: CRS, window: BBox) -> VectorChart:
    """Read the built-in coastline over a window, the cache built already.

    Parameters
    ----------
    chart
        ``builtin`` or ``builtin:NAME``.
    local_crs
        The planning CRS (metres).
    window
        The grid's bounds in the local CRS.

    Raises
    ------
    FileInputError
        When the cache has not been built (the CLI builds it first).
    """
    provider = provider_of(chart)
    path = cache_path(provider)
    if not path.is_file():
        raise FileInputError(chart, f"the coastline cache {path} is missing; it is built on first use")
    read = read_vector_chart(str(path), local_crs, window, clipped_extract=False)
    # The whole world: no water is beyond this chart's data.
    return VectorChart(
        source=f"{PREFIX}:{provider.name}",
        obstacles=read.obstacles,
        walls=read.walls,
        coverage=None,
        extent=window,
        description=f"{provider.title}; {provider.licence}; not for navigation: {read.description}",
    )
