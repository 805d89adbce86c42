"""The GSHHG/OSM test worlds as the layout benchmarks load them: S = 283 m, 20 m cells, safety 20 m."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from usvplan.geometry import Mask
from usvplan.grid.dilate import near_within
from usvplan.grid.follow import FollowGrid
from usvplan.grid.paths import PathFinder
from usvplan.io.inputs import LoadedWorld, WorldRequest, load_world
from usvplan.params import GridParams

ROOT = Path(__file__).resolve().parent.parent
S = 283.0


@dataclass(frozen=True, eq=False)
class LayoutWorld:
    """A loaded world, its path finder over the navigable water, and the water the layout is to search."""

    loaded: LoadedWorld
    finder: PathFinder
    target: Mask


def layout_world(name: str) -> LayoutWorld:
    """``tests/data/worlds/<name>`` (or ``builtin-<name>``: ``tests/data/builtin_worlds/<name>.geojson`` on the built-in
    coastline) loaded at 20 m cells, safety 20 m, with the layout's finder and target (S/2 footprint)."""
    if name.startswith("builtin-"):
        area, chart = str(ROOT / "tests/data/builtin_worlds" / f"{name.removeprefix('builtin-')}.geojson"), "builtin:gshhg"
    else:
        folder = ROOT / "tests/data/worlds" / name
        area, chart = str(folder / "area.geojson"), str(folder / "land.gpkg")
    req = WorldRequest(area=area, charts=(chart,), grid=GridParams(resolution_m=20.0), safety_m=20.0)
    loaded = load_world(req)
    world = loaded.world
    finder = PathFinder(FollowGrid(world.spec, world.navigable, edge_band_m=world.safety_m))
    return LayoutWorld(loaded, finder, near_within(world.navigable, world.searchable, S / 2.0, world.spec.resolution))
