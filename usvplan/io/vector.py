"""Vector inputs: search areas, coastline and land charts, unknown obstacles.

Any format GDAL's vector drivers read (GeoJSON, GeoPackage, ESRI shapefile,
FlatGeobuf...), through pyogrio. Geometry leaves this module in the local
metric CRS.
"""

from __future__ import annotations

import io
import os
import sys
import warnings
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pyogrio
import shapely
from pyogrio.errors import DataLayerError, DataSourceError
from pyproj import CRS
from shapely.geometry import GeometryCollection, LineString, MultiPolygon, Polygon, box
from shapely.geometry.base import BaseGeometry

from usvplan.chart import VectorChart
from usvplan.crs import parse_crs, to_crs, to_crs_many
from usvplan.errors import FileInputError, UsvplanWarning
from usvplan.geometry import BBox

Source = str | os.PathLike[str]


def check_readable(path: Source) -> str:
    """Return ``path`` as a string, or raise :class:`FileInputError` if it cannot be opened."""
    p = os.fspath(path)
    if p == "-":
        return p
    if not os.path.exists(p):
        raise FileInputError(p, "no such file")
    if os.path.isdir(p) and not p.lower().endswith((".gdb", ".gdb/")):
        raise FileInputError(p, "is a directory, not a file")
    if not os.access(p, os.R_OK):
        raise FileInputError(p, "permission denied")
    return p


def _gdal_source(path: str) -> Any:
    """What pyogrio should open: a path, or stdin's bytes for ``-``."""
    if path == "-":
        return io.BytesIO(sys.stdin.buffer.read())
    return path


def list_vector_layers(path: str) -> list[tuple[str, str | None]]:
    """Layers of a vector dataset as ``(name, geometry type)``; raises if not vector."""
    try:
        layers = pyogrio.list_layers(path)
    except (DataSourceError, DataLayerError) as exc:
        raise FileInputError(path, _gdal_problem(exc)) from None
    return [(str(n), None if t is None else str(t)) for n, t in layers]


def _is_raster(path: str) -> bool:
    import rasterio
    from rasterio.errors import RasterioIOError

    try:
        with rasterio.open(path):
            return True
    except (RasterioIOError, OSError):
        return False


def _gdal_problem(exc: Exception) -> str:
    text = str(exc).split(";")[0].strip()
    if "not recognized as" in text and "supported file format" in text:
        return "not a dataset GDAL can read (unknown or damaged format)"
    if "No such file" in text:
        return "no such file"
    if "Failed to read GeoJSON data" in text:
        return "truncated or damaged GeoJSON (it does not parse)"
    if "Unable to open" in text and ".shx" in text:
        return "the shapefile's index (.shx) is missing: copy it with the .shp (or set SHAPE_RESTORE_SHX=YES to rebuild it)"
    return text.replace(os.linesep, " ")


@dataclass(frozen=True, eq=False)
class Layer:
    """Geometries of one vector layer in their own CRS."""

    name: str
    geoms: np.ndarray
    crs: CRS | None
    attributes: dict[str, np.ndarray]


def read_layer(
    source: Any,
    path_label: str,
    layer: str | int | None = None,
    bbox: BBox | None = None,
    columns: Sequence[str] | None = None,
) -> Layer:
    """Read one layer's geometries (and some attribute columns).

    Parameters
    ----------
    source
        A path or a file-like object for pyogrio.
    path_label
        The path as the user gave it, for messages.
    layer
        Layer name or index; ``None`` for the first.
    bbox
        ``(minx, miny, maxx, maxy)`` in the layer's CRS: read only features
        intersecting it.
    columns
        Attribute columns to keep (missing ones are skipped).
    """
    try:
        info = pyogrio.read_info(source, layer=layer)
        if isinstance(source, io.BytesIO):
            source.seek(0)
        wanted = [c for c in (columns or []) if c in list(info["fields"])]
        meta, _, geometry, fields = pyogrio.raw.read(
            source, layer=layer, bbox=bbox, columns=wanted, read_geometry=True
        )
    except (DataSourceError, DataLayerError) as exc:
        raise FileInputError(path_label, _gdal_problem(exc)) from None
    crs_text = meta.get("crs")
    crs = CRS.from_user_input(crs_text) if crs_text else None
    geoms = shapely.from_wkb(geometry) if geometry is not None else np.empty(0, dtype=object)
    attrs = {name: np.asarray(col) for name, col in zip(meta.get("fields", []), fields)}
    name = str(layer) if layer is not None else str(info.get("layer_name", ""))
    return Layer(name=name, geoms=np.asarray(geoms, dtype=object), crs=crs, attributes=attrs)


def layer_bounds(path: str, layer: str | int | None) -> BBox | None:
    """Total bounds of a layer in its own CRS, or ``None`` for an empty layer."""
    try:
        info = pyogrio.read_info(path, layer=layer, force_total_bounds=True)
    except (DataSourceError, DataLayerError) as exc:
        raise FileInputError(path, _gdal_problem(exc)) from None
    b = info.get("total_bounds")
    if b is None or not np.all(np.isfinite(b)):
        return None
    return (float(b[0]), float(b[1]), float(b[2]), float(b[3]))


def bbox_in(crs_from: CRS, crs_to: CRS, bounds: BBox) -> BBox:
    """Bounds of a box of ``crs_from`` expressed in ``crs_to`` (densified edges)."""
    g = to_crs(box(*bounds), crs_from, crs_to)
    return tuple(float(v) for v in g.bounds)  # type: ignore[return-value]


def polygonal_parts(geoms: Iterable[BaseGeometry | None]) -> list[Polygon]:
    """Polygons of a mixed geometry sequence (collections exploded, others dropped)."""
    out: list[Polygon] = []
    for g in geoms:
        if g is None or g.is_empty:
            continue
        for part in shapely.get_parts(g):
            if isinstance(part, Polygon):
                out.append(part)
            elif isinstance(part, MultiPolygon):
                out.extend(part.geoms)
            elif isinstance(part, GeometryCollection):
                out.extend(polygonal_parts(part.geoms))
    return out


def make_polygonal_valid(geom: BaseGeometry) -> BaseGeometry:
    """``shapely.make_valid`` keeping only the polygonal result."""
    fixed = shapely.make_valid(geom)
    return shapely.union_all(polygonal_parts([fixed]))


# --- search areas ---------------------------------------------------------


@dataclass(frozen=True, eq=False)
class AreaInput:
    """A search area as read: polygonal geometry in its file's CRS."""

    source: str
    geometry: BaseGeometry
    crs: CRS

    def lonlat(self) -> BaseGeometry:
        """The area in WGS 84 longitude/latitude degrees."""
        return to_crs(self.geometry, self.crs, CRS.from_epsg(4326))

    def to(self, crs: CRS) -> BaseGeometry:
        """The area in ``crs`` (metres for the local CRS)."""
        return to_crs(self.geometry, self.crs, crs)


def read_area(path: Source, area_crs: str | None = None, layer: str | None = None) -> AreaInput:
    """Read a search area: the union of the polygons of a vector file.

    Parameters
    ----------
    path
        Any GDAL vector dataset, or ``-`` for GeoJSON on stdin.
    area_crs
        CRS to assume when the file has none (a file with none is an error
        otherwise).
    layer
        Layer to read (default the first).

    Warns
    -----
    UsvplanWarning
        When invalid geometry is repaired or non-polygon features are ignored.
    """
    p = check_readable(path)
    label = "<stdin>" if p == "-" else p
    if layer is None and p != "-":
        layer = _area_layer(p, label)
    lay = read_layer(_gdal_source(p), label, layer=layer)
    return area_of(label, list(lay.geoms), _layer_crs(lay, label, area_crs))


def _layer_crs(lay: Layer, label: str, area_crs: str | None) -> CRS:
    """The area layer's CRS, or ``--area-crs`` (warning when it overrides the file's)."""
    crs = lay.crs
    if area_crs is not None:
        given = parse_crs(area_crs, what="area_crs", metric=False)
        if crs is not None and crs != given:
            warnings.warn(f"{label}: --area-crs {area_crs} overrides the file's CRS", UsvplanWarning, stacklevel=3)
        crs = given
    if crs is None:
        raise FileInputError(label, "has no CRS; give it with --area-crs (e.g. --area-crs EPSG:4326)")
    return crs


def area_of(label: str, features: Sequence[BaseGeometry | None], crs: CRS) -> AreaInput:
    """A search area from features: the union of their polygons, repaired where invalid, checked."""
    geoms = [g for g in features if g is not None and not g.is_empty]
    polys = []
    dropped = 0
    repaired = 0
    for g in geoms:
        parts = polygonal_parts([g])
        if not parts:
            dropped += 1
            continue
        for part in parts:
            if not part.is_valid:
                repaired += 1
                part = make_polygonal_valid(part)
            if not part.is_empty:
                polys.append(part)
    if dropped:
        warnings.warn(f"{label}: ignored {dropped} feature(s) that are not polygons", UsvplanWarning, stacklevel=3)
    if repaired:
        warnings.warn(f"{label}: repaired {repaired} invalid polygon(s)", UsvplanWarning, stacklevel=3)
    if not polys:
        raise FileInputError(label, "has no polygon to search (a search area must be a polygon or multipolygon)")
    area = shapely.union_all(polys)
    if area.is_empty or area.area == 0:
        raise FileInputError(label, "the search area has no extent")
    if crs.is_geographic:
        _check_lonlat(label, area, crs)
    return AreaInput(source=label, geometry=area, crs=crs)


def read_areas(path: Source, area_crs: str | None = None, layer: str | None = None) -> tuple[list[BaseGeometry | None], dict[str, np.ndarray], CRS]:
    """Every feature of an areas file (``usvplan batch``): geometries, attribute columns, CRS.

    Each feature is checked as an area when it is planned, so that one bad
    feature does not stop the others.
    """
    p = check_readable(path)
    label = "<stdin>" if p == "-" else p
    if layer is None and p != "-":
        layer = _area_layer(p, label)
    info_fields: list[str] = []
    if p != "-":
        try:
            info_fields = list(pyogrio.read_info(p, layer=layer)["fields"])
        except (DataSourceError, DataLayerError) as exc:
            raise FileInputError(label, _gdal_problem(exc)) from None
    lay = read_layer(_gdal_source(p), label, layer=layer, columns=info_fields)
    if not len(lay.geoms):
        raise FileInputError(label, "has no features: a batch needs one area per feature")
    return list(lay.geoms), lay.attributes, _layer_crs(lay, label, area_crs)


def _area_layer(p: str, label: str) -> str | None:
    """The layer to read the area from: the first with geometry (warning when there are several: a chart?)."""
    try:
        found = list_vector_layers(p)
    except FileInputError:
        if _is_raster(p):
            raise FileInputError(
                label, "is a raster: the search area must be polygons in a vector file (GeoJSON, GeoPackage, shapefile)"
            ) from None
        raise
    layers = [n for n, t in found if t is not None]
    if len(layers) > 1:
        warnings.warn(
            f"{label}: has {len(layers)} layers ({', '.join(layers)}); the search area is read from the first, "
            f"{layers[0]!r} (is this a chart?)",
            UsvplanWarning,
            stacklevel=2,
        )
    return layers[0] if layers else None


def _check_lonlat(label: str, area: BaseGeometry, crs: CRS) -> None:
    """Refuse longitudes and latitudes out of range, and an area the long way round the world."""
    minx, miny, maxx, maxy = area.bounds
    if minx < -180 or maxx > 180 or miny < -90 or maxy > 90:
        raise FileInputError(label, f"coordinates {area.bounds} are outside longitude/latitude ranges for {crs.name}")
    if maxx - minx > 180:
        # A ring from 179.9 E to 179.9 W reads as going the long way round the world; GeoJSON (RFC 7946 3.1.9)
        # cuts such geometry at the antimeridian, and the charts are cut there too.
        raise FileInputError(
            label,
            "the search area spans more than 180 degrees of longitude (does it cross the antimeridian?): "
            "cut it at 180 degrees and plan each part, or give it in a projected CRS",
        )


# --- vector charts --------------------------------------------------------


def read_vector_chart(
    path: str,
    local_crs: CRS,
    window: BBox,
    layers: Sequence[str] = (),
    point_radius_m: float = 10.0,
    clipped_extract: bool = True,
) -> VectorChart:
    """Read a land/coastline chart into the local CRS.

    Polygons are land. Closed lines (rings) are coastlines of islands and
    become land polygons; open lines are walls, with the water being what is
    connected to the search area's sea. Points become disks of
    ``point_radius_m`` (isolated rocks, for instance).

    Parameters
    ----------
    path
        The chart file.
    local_crs
        The planning CRS (metres).
    window
        The grid's bounds in the local CRS; only features meeting it are read.
    layers
        Layers to read; empty for every layer with geometry.
    point_radius_m
        Radius of point obstacles, metres.
    clipped_extract
        The file may be a coastline extract clipped to a box: land along the
        box's sides is carried on beyond them (:func:`beyond_clip_edges`).
        Not for obstacles a user drew.
    """
    shapes = _Shapes(point_radius_m)
    extent_parts: list[BaseGeometry] = []
    for name in _chosen_layers(path, layers):
        bounds = layer_bounds(path, name)
        if bounds is None:
            continue
        info_crs = read_layer_crs(path, name)
        if info_crs is None:
            raise FileInputError(path, f"layer {name!r} has no CRS")
        extent_parts.append(to_crs(_extent_shape(bounds), info_crs, local_crs))
        src_window = bbox_in(local_crs, info_crs, window)
        lay = read_layer(path, path, layer=name, bbox=src_window)
        valid = [g if g.is_valid else make_polygonal_valid(g) if "Polygon" in g.geom_type else g
                 for g in lay.geoms if g is not None and not g.is_empty]
        land_beyond, walls_beyond = beyond_clip_edges(valid, bounds, src_window) if clipped_extract else ([], [])
        shapes.obstacles.extend(to_crs_many(land_beyond, info_crs, local_crs))
        shapes.walls.extend(to_crs_many(walls_beyond, info_crs, local_crs))
        for part in shapely.get_parts(shapely.get_parts(to_crs_many(valid, info_crs, local_crs))):
            shapes.add(part)
    clip = box(*window)
    extent = shapely.union_all(extent_parts).bounds if extent_parts else None
    return VectorChart(
        source=path,
        obstacles=_clipped_collection(shapes.obstacles, clip),
        walls=_clipped_collection(shapes.walls, clip),
        coverage=None,
        extent=None if extent is None else tuple(float(v) for v in extent),  # type: ignore[arg-type]
        lines_enclose_land=shapes.counts["open coastline line"] > 0,
        description=shapes.description(),
    )


def _chosen_layers(path: str, layers: Sequence[str]) -> list[str]:
    """The layers to read: those asked for (each must exist), else every layer with geometry."""
    available = list_vector_layers(path)
    if layers:
        names = [n for n, _ in available]
        missing = [lay for lay in layers if lay not in names]
        if missing:
            raise FileInputError(path, f"has no layer {missing[0]!r} (layers: {', '.join(names)})")
        return list(layers)
    chosen = [n for n, t in available if t is not None]
    if not chosen:
        raise FileInputError(path, "has no layer with geometry")
    return chosen


class _Shapes:
    """A vector chart's parts sorted into obstacles and walls, counted by kind."""

    def __init__(self, point_radius_m: float) -> None:
        self.point_radius_m = point_radius_m
        self.obstacles: list[BaseGeometry] = []
        self.walls: list[BaseGeometry] = []
        self.counts = {"polygon": 0, "closed coastline": 0, "open coastline line": 0, "point": 0}

    def add(self, part: BaseGeometry) -> None:
        """Polygons are land, closed lines island coastlines, open lines walls, points disks."""
        kind = part.geom_type
        if kind == "Polygon":
            self.counts["polygon"] += 1
            self.obstacles.append(part)
        elif kind in ("LineString", "LinearRing"):
            coords = np.asarray(part.coords)
            if len(coords) >= 4 and np.allclose(coords[0], coords[-1]):
                self.counts["closed coastline"] += 1
                self.obstacles.append(make_polygonal_valid(Polygon(coords)))
            else:
                self.counts["open coastline line"] += 1
                self.walls.append(part)
        elif kind == "Point":
            self.counts["point"] += 1
            self.obstacles.append(part.buffer(self.point_radius_m))

    def description(self) -> str:
        desc = [f"{n} {what}{'s' if n != 1 else ''}" for what, n in self.counts.items() if n]
        return ", ".join(desc) if desc else "no features near the search area"


def _extent_shape(bounds: BBox) -> BaseGeometry:
    """The bounds as a box, or as the line or point they are when they have no width or height."""
    minx, miny, maxx, maxy = bounds
    if maxx > minx and maxy > miny:
        return box(*bounds)
    if maxx > minx or maxy > miny:
        return LineString([(minx, miny), (maxx, maxy)])
    return shapely.Point(minx, miny)


def beyond_clip_edges(
    geoms: Sequence[BaseGeometry], bounds: BBox, window: BBox
) -> tuple[list[BaseGeometry], list[BaseGeometry]]:
    """Land and coastlines carried on past the edges of a clipped chart.

    A coastline extract clipped to a box (as GSHHG extracts are) ends in
    straight edges on the box. Past the box there is no data, and read as
    water it would open a channel round the land through the grid's margin.
    So where a polygon's boundary runs along a side of the data's bounding
    box, the land is extended outwards to the window; open lines ending on
    a side are extended straight out to the window.

    Parameters
    ----------
    geoms
        The layer's geometries, in the layer's CRS.
    bounds
        The layer's data bounds, same CRS.
    window
        The area to be filled, same CRS.

    Returns
    -------
    land, walls
        Extra polygons and lines, in the layer's CRS.
    """
    edges = _ClipEdges(bounds, window)
    land: list[BaseGeometry] = []
    walls: list[BaseGeometry] = []
    for g in geoms:
        for part in shapely.get_parts(g):
            # A polygon that fills its own box is drawn, not clipped (a rectangle of a fish farm, a zone).
            if part.geom_type == "Polygon" and part.area < 0.99 * shapely.box(*part.bounds).area:
                land += edges.land_beyond(part)
            elif part.geom_type == "LineString":
                walls += edges.walls_beyond(part)
    return land, walls


class _ClipEdges:
    """The sides of a clipped chart's data box that the window reaches past, and what to carry over them."""

    def __init__(self, bounds: BBox, window: BBox) -> None:
        self.bounds, self.window = bounds, window
        minx, miny, maxx, maxy = bounds
        wminx, wminy, wmaxx, wmaxy = window
        self.tol = 1e-9 * max(abs(minx), abs(miny), abs(maxx), abs(maxy), 1.0)
        tol = self.tol
        self.sides = {
            "W": (LineString([(minx, miny), (minx, maxy)]), wminx < minx - tol),
            "E": (LineString([(maxx, miny), (maxx, maxy)]), wmaxx > maxx + tol),
            "S": (LineString([(minx, miny), (maxx, miny)]), wminy < miny - tol),
            "N": (LineString([(minx, maxy), (maxx, maxy)]), wmaxy > maxy + tol),
        }

    def _strip(self, key: str, seg: BaseGeometry) -> BaseGeometry:
        """The box from a stretch of side ``key`` out to the window."""
        minx, miny, maxx, maxy = self.bounds
        wminx, wminy, wmaxx, wmaxy = self.window
        (x0, y0), (x1, y1) = seg.coords[0], seg.coords[-1]
        lo_y, hi_y = sorted((y0, y1))
        lo_x, hi_x = sorted((x0, x1))
        return {
            "W": box(wminx, lo_y, minx, hi_y),
            "E": box(maxx, lo_y, wmaxx, hi_y),
            "S": box(lo_x, wminy, hi_x, miny),
            "N": box(lo_x, maxy, hi_x, wmaxy),
        }[key]

    def land_beyond(self, part: BaseGeometry) -> list[BaseGeometry]:
        """Boxes carrying a polygon's stretches along open sides, and the corners between two of them, out to the window."""
        out: list[BaseGeometry] = []
        touched = set()
        for key, (side, open_) in self.sides.items():
            if not open_:
                continue
            for seg in shapely.get_parts(part.boundary.intersection(side)):
                if seg.geom_type == "LineString" and seg.length > self.tol:
                    touched.add(key)
                    out.append(self._strip(key, seg))
        minx, miny, maxx, maxy = self.bounds
        wminx, wminy, wmaxx, wmaxy = self.window
        corners = {
            ("W", "S"): (box(wminx, wminy, minx, miny), (minx, miny)),
            ("W", "N"): (box(wminx, maxy, minx, wmaxy), (minx, maxy)),
            ("E", "S"): (box(maxx, wminy, wmaxx, miny), (maxx, miny)),
            ("E", "N"): (box(maxx, maxy, wmaxx, wmaxy), (maxx, maxy)),
        }
        for (a, b), (corner_box, pt) in corners.items():
            if a in touched and b in touched and part.buffer(self.tol * 10).contains(shapely.Point(pt)):
                out.append(corner_box)
        return out

    def walls_beyond(self, part: BaseGeometry) -> list[BaseGeometry]:
        """Straight extensions, out to the window, of an open line's ends lying on open sides."""
        coords = np.asarray(part.coords)
        if len(coords) >= 4 and np.allclose(coords[0], coords[-1]):
            return []
        minx, miny, maxx, maxy = self.bounds
        wminx, wminy, wmaxx, wmaxy = self.window
        tol, sides = self.tol, self.sides
        out: list[BaseGeometry] = []
        for x, y in (coords[0], coords[-1]):
            if abs(x - minx) <= tol and sides["W"][1]:
                out.append(LineString([(x, y), (wminx, y)]))
            elif abs(x - maxx) <= tol and sides["E"][1]:
                out.append(LineString([(x, y), (wmaxx, y)]))
            elif abs(y - miny) <= tol and sides["S"][1]:
                out.append(LineString([(x, y), (x, wminy)]))
            elif abs(y - maxy) <= tol and sides["N"][1]:
                out.append(LineString([(x, y), (x, wmaxy)]))
        return out


def read_layer_crs(path: str, layer: str | int | None) -> CRS | None:
    """The CRS of a layer, or ``None``."""
    try:
        info = pyogrio.read_info(path, layer=layer)
    except (DataSourceError, DataLayerError) as exc:
        raise FileInputError(path, _gdal_problem(exc)) from None
    return CRS.from_user_input(info["crs"]) if info.get("crs") else None


def _clipped_collection(geoms: list[BaseGeometry], clip: Polygon) -> BaseGeometry:
    """Geometries clipped to a rectangle, as one collection (not unioned: union is slow)."""
    if not geoms:
        return GeometryCollection()
    arr = np.asarray(geoms, dtype=object)
    minx, miny, maxx, maxy = clip.bounds
    clipped = shapely.clip_by_rect(arr, minx, miny, maxx, maxy)
    keep = [g for g in clipped if g is not None and not g.is_empty]
    return GeometryCollection(keep)


def read_obstacle_polygons(path: Source, local_crs: CRS, window: BBox, point_radius_m: float = 10.0) -> BaseGeometry:
    """Obstacles a user drew (``--unknown``), in the local CRS: polygons of any orientation, points, lines.

    Points become disks of ``point_radius_m`` (``--hazard-radius``); lines
    are walls, kept as lines (the grid marks every cell they touch); rings
    are polygons. Nothing is carried beyond the file's extent: it is not a
    clipped coastline extract.
    """
    p = check_readable(path)
    chart = read_vector_chart(p, local_crs, window, point_radius_m=point_radius_m, clipped_extract=False)
    parts = list(shapely.get_parts(chart.obstacles)) + list(shapely.get_parts(chart.walls))
    return GeometryCollection([g for g in parts if not g.is_empty])
