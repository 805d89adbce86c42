"""S-57 electronic navigational chart cells (``.000``), through GDAL's S57 driver.

Within the cell's coverage (``M_COVR``, CATCOV = 1) the skin of the earth is
complete: every point is land (``LNDARE``), a depth area (``DEPARE``), a
dredged area (``DRGARE``) or a structure. So an ENC is read positively:
water is the depth and dredged areas whose shallowest depth ``DRVAL1`` is at
least ``--min-depth``, and everything else inside the coverage is an
obstacle. Point and line hazards (``OBSTRN``, ``WRECKS``, ``UWTROC``) are
obstacles too, points as disks of ``--hazard-radius``; so are shoreline
constructions, pontoons and hulks (``SLCONS``, ``PONTON``, ``HULKES``:
piers and jetties are walls to a surface vehicle). A depth area with no
``DRVAL1`` has an unknown least depth and is an obstacle.
"""

from __future__ import annotations

import numpy as np
import pyogrio
import shapely
from pyproj import CRS
from shapely.geometry import GeometryCollection, box
from shapely.geometry.base import BaseGeometry

from usvplan.chart import VectorChart
from usvplan.crs import to_crs, to_crs_many
from usvplan.errors import FileInputError
from usvplan.io.vector import (
    BBox,
    Layer,
    bbox_in,
    list_vector_layers,
    make_polygonal_valid,
    read_layer,
)
from usvplan.params import EncOptions

DEPTH_LAYERS = ("DEPARE", "DRGARE")
HAZARD_LAYERS = ("OBSTRN", "WRECKS", "UWTROC")
STRUCTURE_LAYERS = ("SLCONS", "PONTON", "HULKES")


def is_enc(path: str) -> bool:
    """Whether GDAL's S57 driver reads ``path``."""
    try:
        return bool(pyogrio.read_info(path, layer="DSID").get("driver") == "S57")
    except Exception:  # any failure means: not an S-57 cell
        return False


def read_enc(path: str, local_crs: CRS, window: BBox, options: EncOptions) -> VectorChart:
    """Read an S-57 cell into obstacles and coverage in the local CRS.

    Parameters
    ----------
    path
        The ``.000`` base cell.
    local_crs
        The planning CRS.
    window
        Grid bounds in the local CRS; features outside are not read.
    options
        Depth threshold, hazard radius, structures.
    """
    cell = _Cell(path, local_crs, window)
    coverage_geom = _coverage(path, cell.names, cell.crs, local_crs)
    if coverage_geom.is_empty:
        raise FileInputError(path, "has no M_COVR coverage with data (CATCOV = 1)")
    water, desc = _deep_water(cell, options)
    hazard_polys, walls, counts = _hazards(cell, options)
    clip = box(*window)
    obstacles = [coverage_geom.intersection(clip).difference(water)] + [h.intersection(clip) for h in hazard_polys]
    walls = [w.intersection(clip) for w in walls]
    desc += [f"{n} {k}" for k, n in counts.items() if n]
    return VectorChart(
        source=path,
        obstacles=GeometryCollection([o for o in obstacles if not o.is_empty]),
        walls=GeometryCollection([w for w in walls if not w.is_empty]),
        coverage=coverage_geom,
        extent=tuple(float(v) for v in coverage_geom.bounds),  # type: ignore[arg-type]
        lines_enclose_land=False,
        description=", ".join(desc),
    )


class _Cell:
    """An S-57 cell's layers, read over the grid's window and moved into the local CRS."""

    def __init__(self, path: str, local_crs: CRS, window: BBox) -> None:
        self.path = path
        self.names = {n for n, _ in list_vector_layers(path)}
        self.local_crs = local_crs
        # S-57 is WGS 84 by definition; a layer that says otherwise is believed.
        self.crs = CRS.from_epsg(4326)
        self.bbox = bbox_in(local_crs, self.crs, window)

    def layer(self, name: str, columns: tuple[str, ...] = ()) -> Layer | None:
        """One layer's features in the window, or ``None`` when the cell has no such layer."""
        if name not in self.names:
            return None
        lay = read_layer(self.path, self.path, layer=name, bbox=self.bbox, columns=columns)
        if lay.crs is not None:
            self.crs = lay.crs
        return lay

    def local(self, geoms: list[BaseGeometry]) -> list[BaseGeometry]:
        """Geometries in the local CRS (empty ones dropped)."""
        kept = [g for g in geoms if g is not None and not g.is_empty]
        return list(to_crs_many(kept, self.crs, self.local_crs))


def _deep_water(cell: _Cell, options: EncOptions) -> tuple[BaseGeometry, list[str]]:
    """Depth areas at least ``min_depth_m`` deep, in the local CRS, and what was read."""
    water_parts: list[BaseGeometry] = []
    shallow = unknown_depth = 0
    for name in DEPTH_LAYERS:
        lay = cell.layer(name, ("DRVAL1",))
        if lay is None:
            continue
        drval1 = lay.attributes.get("DRVAL1")
        for i, g in enumerate(lay.geoms):
            if g is None or g.geom_type not in ("Polygon", "MultiPolygon"):
                continue
            d = float(drval1[i]) if drval1 is not None and drval1[i] is not None else float("nan")
            if not np.isfinite(d):
                unknown_depth += 1
            elif d < options.min_depth_m:
                shallow += 1
            else:
                water_parts.append(g if g.is_valid else make_polygonal_valid(g))
    water = shapely.union_all(cell.local(water_parts)) if water_parts else GeometryCollection()
    desc = [f"{len(water_parts)} depth areas at least {options.min_depth_m:g} m"]
    if shallow:
        desc.append(f"{shallow} shallower")
    if unknown_depth:
        desc.append(f"{unknown_depth} of unknown depth")
    return water, desc


def _hazards(cell: _Cell, options: EncOptions) -> tuple[list[BaseGeometry], list[BaseGeometry], dict[str, int]]:
    """Hazards, structures and land: polygons (points as disks), walls, and a count per layer."""
    polys: list[BaseGeometry] = []
    walls: list[BaseGeometry] = []
    counts: dict[str, int] = {}
    for name in HAZARD_LAYERS + (STRUCTURE_LAYERS if options.structures else ()) + ("LNDARE",):
        lay = cell.layer(name)
        if lay is None:
            continue
        counts[name] = 0
        for g in cell.local(list(lay.geoms)):
            for part in shapely.get_parts(g):
                counts[name] += 1
                kind = part.geom_type
                if kind == "Point":
                    polys.append(part.buffer(options.hazard_radius_m))
                elif kind in ("LineString", "LinearRing"):
                    walls.append(part)
                elif kind == "Polygon":
                    polys.append(part if part.is_valid else make_polygonal_valid(part))
    return polys, walls, counts


def _coverage(path: str, names: set[str], enc_crs: CRS, local_crs: CRS) -> BaseGeometry:
    """The cell's data coverage (M_COVR CATCOV 1 minus CATCOV 2) in the local CRS."""
    if "M_COVR" not in names:
        raise FileInputError(path, "is not an S-57 cell with an M_COVR coverage layer")
    lay = read_layer(path, path, layer="M_COVR", columns=("CATCOV",))
    catcov = lay.attributes.get("CATCOV")
    inside: list[BaseGeometry] = []
    outside: list[BaseGeometry] = []
    for i, g in enumerate(lay.geoms):
        if g is None or g.geom_type not in ("Polygon", "MultiPolygon"):
            continue
        c = int(catcov[i]) if catcov is not None and catcov[i] is not None else 1
        (inside if c == 1 else outside).append(to_crs(g, lay.crs or enc_crs, local_crs))
    cov = shapely.union_all(inside) if inside else GeometryCollection()
    if outside:
        cov = cov.difference(shapely.union_all(outside))
    return cov
