"""How far each default route is above A/S, against how much coast its area holds.

For every GSHHG and OSM world (``tests/data/worlds`` and the held-out areas
of ``tests/data/builtin_worlds`` on the built-in coastline), the coast is the
land's boundary inside the search area and the water the area less the land,
both in the area's UTM zone, from the land polygons as their source has them
(the built-in coastline from ``roaring-landmask``'s own copy, clipped). The
route's length and A/S come from a ``bench_global.py`` results file (its
``cells`` rows). It prints, per world: the ratio, the coast, the water, the
coast's density ``coast x S / A`` (what A/S would grow by if every km of coast
cost a km of route), and the overhead (route less A/S) per km of coast;
then a least-squares fit of the overhead on the coast and on the area's own
edge where it lies over water (lanes end there too).

With ``--predict NAME,...`` (worlds of ``tests/data/builtin_worlds``, planned
or not, or GeoJSON search areas of your own, on the built-in coastline), it also predicts each one's ratio from its coast, edge and water
alone, by the fit over the results' worlds (the predicted worlds left out of
it): ratio = 1 + (fit's overhead) / (water / S), the area's water standing
for A. It then needs no plan of them, so the prediction can be written down
before they are planned.

Usage::

    python benchmarks/bench_global.py --layouts cells --out benchmarks/results/global.json
    python benchmarks/bench_coast.py [--results RESULTS.json ...] [--predict builtin-aland,my_area.geojson,...]

Without ``--results``, the fit is over the fifteen worlds of ``global.json``
and ``global_builtin.json``, as in ``docs/benchmarks.md``.

Figures are quoted in ``docs/benchmarks.md``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import geopandas as gpd
import numpy as np
import numpy.typing as npt
import shapely
from make_worlds import clip_land, load_land

ROOT = Path(__file__).resolve().parent.parent
WORLDS = ROOT / "tests/data/worlds"
BUILTIN = ROOT / "tests/data/builtin_worlds"
S_KM = 0.283


def area_of(name: str) -> Path | None:
    """The world's search polygon (or ``name`` itself, a GeoJSON file), or ``None`` for a world that is not a
    coastline's (an ENC, the Dalian files)."""
    if name.endswith((".geojson", ".json")):
        return Path(name)
    if name.startswith("builtin-"):
        return BUILTIN / f"{name.removeprefix('builtin-')}.geojson"
    path = WORLDS / name / "area.geojson"
    return path if path.exists() else None


def land_of(name: str, area_lonlat: Any, cache: dict[str, Any]) -> gpd.GeoSeries:
    """The land round the area, lon/lat: the world's file, or the built-in coastline clipped 0.05 degree beyond it
    (read and clipped as ``make_worlds.py`` makes the worlds' files)."""
    if (WORLDS / name / "land.gpkg").exists():
        return gpd.read_file(WORLDS / name / "land.gpkg").geometry
    if "parts" not in cache:
        parts = load_land("Gshhg")
        cache["parts"], cache["tree"] = parts, shapely.STRtree(parts)
    x0, y0, x1, y1 = area_lonlat.bounds
    return gpd.GeoSeries(clip_land(cache["parts"], cache["tree"], (x0 - 0.05, y0 - 0.05, x1 + 0.05, y1 + 0.05)), crs="EPSG:4326")


def coast_edge_water(name: str, area_path: Path, cache: dict[str, Any]) -> tuple[float, float, float]:
    """The coast inside the area (km), the area's edge over water (km) and the area's water (km2), in the area's UTM zone."""
    area = gpd.read_file(area_path).geometry
    utm = area.estimate_utm_crs()
    a = area.to_crs(utm).union_all()
    land = land_of(name, area.union_all(), cache).to_crs(utm).union_all()
    return land.boundary.intersection(a).length / 1000.0, a.boundary.difference(land).length / 1000.0, a.difference(land).area / 1e6


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    # The fit of docs/benchmarks.md: the fifteen coastline worlds of these two runs.
    ap.add_argument("--results", type=Path, nargs="+",
                    default=[ROOT / "benchmarks/results/global.json", ROOT / "benchmarks/results/global_builtin.json"])
    ap.add_argument("--predict", default="", help="comma-separated worlds to predict, left out of the fit")
    args = ap.parse_args()
    predict = [name for name in args.predict.split(",") if name]
    rows: dict[str, dict[str, Any]] = {}
    for path in args.results:
        for row in json.loads(path.read_text())["rows"]:
            if row["layout"] == "cells" and row["world"] not in predict:
                rows.setdefault(row["world"], row)
    cache: dict[str, Any] = {}
    print("| world | ratio | coast km | area's edge over water km | water km2 | coast x S / A | overhead km | overhead per km of coast |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    fit: list[tuple[float, float, float]] = []
    for name, row in sorted(rows.items(), key=lambda kv: kv[1]["ratio"]):
        area_path = area_of(name)
        if area_path is None:
            continue
        coast, edge, water = coast_edge_water(name, area_path, cache)
        over = row["length_km"] - row["lower_bound_km"]
        fit.append((coast, edge, over))
        print(f"| {name} | {row['ratio']:.2f} | {coast:.1f} | {edge:.1f} | {water:.1f} | {coast * S_KM / water:.2f} | {over:.1f} | {over / coast:.2f} |")
    per_coast, per_edge = _print_fit(np.array(fit))
    if predict:
        _print_predictions(predict, per_coast, per_edge, cache)


def _print_fit(rows: npt.NDArray[np.float64]) -> tuple[float, float]:
    """Least squares of the overhead on the coast and the area's edge over water (no intercept), and how well it fits."""
    x, y = rows[:, :2], rows[:, 2]
    (per_coast, per_edge), *_ = np.linalg.lstsq(x, y, rcond=None)
    resid = y - x @ np.array([per_coast, per_edge])
    print(f"\noverhead ~ {per_coast:.2f} km per km of coast + {per_edge:.2f} km per km of the area's edge over water; "
          f"residuals {np.abs(resid / y).max() * 100:.0f} % at most, {np.median(np.abs(resid / y)) * 100:.0f} % median "
          f"(over {len(y)} worlds)")
    return float(per_coast), float(per_edge)


def _print_predictions(names: list[str], per_coast: float, per_edge: float, cache: dict[str, Any]) -> None:
    """Each world's ratio as the fit predicts it from its coast, edge and water alone."""
    print("\n| world | coast km | area's edge over water km | water km2 | coast x S / A | predicted ratio |")
    print("|---|---:|---:|---:|---:|---:|")
    for name in names:
        area_path = area_of(name)
        if area_path is None or not area_path.exists():
            raise SystemExit(f"{name}: no search area of that name in {BUILTIN}, nor such a GeoJSON file")
        coast, edge, water = coast_edge_water(name, area_path, cache)
        ratio = 1.0 + (per_coast * coast + per_edge * edge) / (water / S_KM)
        print(f"| {name} | {coast:.1f} | {edge:.1f} | {water:.1f} | {coast * S_KM / water:.2f} | {ratio:.2f} |")


if __name__ == "__main__":
    main()
