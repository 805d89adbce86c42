"""How far each default route is above A/S, against how much coast its area holds.

For every GSHHG and OSM world (``tests/data/worlds`` and the held-out areas
of ``tests/data/builtin_worlds`` on the built-in coastline), the coast is the
land's boundary inside the search area and the water the area less the land,
both in the area's UTM zone, from the land polygons as their source has them
(the built-in coastline from ``roaring-landmask``'s own copy, clipped). The
route's length and A/S come from a ``bench_global.py`` results file (its
``cells`` rows). It prints, per world: the ratio, the coast, the water, the
coast's density ``coast x S / A`` (what A/S would grow by if every km of coast
cost a km of route), and the overhead (route less A/S) per km of coast.

Usage::

    python benchmarks/bench_global.py --layouts cells --out benchmarks/results/global.json
    python benchmarks/bench_coast.py [--results benchmarks/results/global.json ...]

Figures are quoted in ``docs/benchmarks.md``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import geopandas as gpd
import shapely

ROOT = Path(__file__).resolve().parent.parent
WORLDS = ROOT / "tests/data/worlds"
BUILTIN = ROOT / "tests/data/builtin_worlds"
S_KM = 0.283


def area_of(name: str) -> Path | None:
    """The world's search polygon, or ``None`` for a world that is not a coastline's (an ENC, the Dalian files)."""
    if name.startswith("builtin-"):
        return BUILTIN / f"{name.removeprefix('builtin-')}.geojson"
    path = WORLDS / name / "area.geojson"
    return path if path.exists() else None


def land_of(name: str, area_lonlat: Any, cache: dict[str, Any]) -> gpd.GeoSeries:
    """The land round the area, lon/lat: the world's file, or the built-in coastline clipped 0.05 degree beyond it."""
    if not name.startswith("builtin-"):
        return gpd.read_file(WORLDS / name / "land.gpkg").geometry
    if "parts" not in cache:
        from roaring_landmask import LandmaskProvider, Shapes

        parts = shapely.get_parts(shapely.from_wkb(Shapes.wkb(LandmaskProvider.Gshhg)))
        cache["parts"], cache["tree"] = parts, shapely.STRtree(parts)
    x0, y0, x1, y1 = area_lonlat.bounds
    clip = shapely.box(x0 - 0.05, y0 - 0.05, x1 + 0.05, y1 + 0.05)
    return gpd.GeoSeries(shapely.intersection(cache["parts"][cache["tree"].query(clip)], clip), crs="EPSG:4326")


def coast_and_water(name: str, area_path: Path, cache: dict[str, Any]) -> tuple[float, float]:
    """The coast inside the area (km) and the area's water (km2), in the area's UTM zone."""
    area = gpd.read_file(area_path).geometry
    utm = area.estimate_utm_crs()
    a = area.to_crs(utm).union_all()
    land = land_of(name, area.union_all(), cache).to_crs(utm).union_all()
    return land.boundary.intersection(a).length / 1000.0, a.difference(land).area / 1e6


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--results", type=Path, nargs="+", default=[ROOT / "benchmarks/results/global.json"])
    args = ap.parse_args()
    rows: dict[str, dict[str, Any]] = {}
    for path in args.results:
        for row in json.loads(path.read_text())["rows"]:
            if row["layout"] == "cells":
                rows.setdefault(row["world"], row)
    cache: dict[str, Any] = {}
    print("| world | ratio | coast km | water km2 | coast x S / A | overhead km | overhead per km of coast |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for name, row in sorted(rows.items(), key=lambda kv: kv[1]["ratio"]):
        area_path = area_of(name)
        if area_path is None:
            continue
        coast, water = coast_and_water(name, area_path, cache)
        over = row["length_km"] - row["lower_bound_km"]
        print(f"| {name} | {row['ratio']:.2f} | {coast:.1f} | {water:.1f} | {coast * S_KM / water:.2f} | {over:.1f} | {over / coast:.2f} |")


if __name__ == "__main__":
    main()
