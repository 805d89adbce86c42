"""Shared fixtures: paths to the real sample data, and tiny synthetic worlds.

Tiny worlds are built straight from :class:`~usvplan.chart.VectorChart`
values in a metric CRS, so they exercise the grid world without any file.
Coordinates are metres; the CRS (UTM 51N) only labels them.
"""

from __future__ import annotations

import functools
import inspect
import os
import subprocess
import sys
import threading
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
import numpy.typing as npt
import pytest
from pyproj import CRS
from shapely.geometry import GeometryCollection, box
from shapely.geometry.base import BaseGeometry

from usvplan.chart import VectorChart
from usvplan.coverage import MissedPatch
from usvplan.grid.spec import grid_spec_for
from usvplan.io.inputs import LoadedWorld, WorldRequest, load_world
from usvplan.params import GridParams
from usvplan.world import Clearance, GridWorld, build_world

ROOT = Path(__file__).resolve().parent.parent
SAMPLE = ROOT / "sample_data"
DATA = Path(__file__).resolve().parent / "data"
#: The workspace's shared real data (NOAA charts), read in place: they may not be copied into the project.
SHARED = Path(os.environ.get("USVPLAN_SHARED_DATA", str(ROOT.parent / "shared" / "data")))


def data_path(rel: str | Path) -> Path:
    """A real data file: from ``sample_data/``, else from the shared data folder; skips the test when absent."""
    for base in (SAMPLE, SHARED):
        if (base / rel).exists():
            return base / rel
    pytest.skip(
        f"{rel}: not in {SAMPLE} nor in {SHARED}; the NOAA charts are read in place from the workspace's "
        "shared data (set USVPLAN_SHARED_DATA to its folder)"
    )
LOCAL_CRS = CRS.from_epsg(32651)


@pytest.fixture(scope="session")
def sample() -> Path:
    """The shipped sample data folder."""
    return SAMPLE


@pytest.fixture(scope="session")
def data() -> Path:
    """The test data folder."""
    return DATA


def vector_chart(
    obstacles: Sequence[BaseGeometry] = (),
    walls: Sequence[BaseGeometry] = (),
    coverage: BaseGeometry | None = None,
    lines_enclose_land: bool = False,
    source: str = "tiny",
) -> VectorChart:
    """A chart made of geometries in metres."""
    parts = list(obstacles) + list(walls)
    extent = GeometryCollection(parts).bounds if parts else (-1e9, -1e9, 1e9, 1e9)
    return VectorChart(
        source=source,
        obstacles=GeometryCollection(list(obstacles)),
        walls=GeometryCollection(list(walls)),
        coverage=coverage,
        extent=tuple(extent),  # type: ignore[arg-type]
        lines_enclose_land=lines_enclose_land,
    )


@pytest.fixture(scope="session")
def dalian(sample: Path) -> LoadedWorld:
    """The Dalian bay sample at 10 m, as ``usvplan plan`` loads it (margin 220 m)."""
    return load_world(
        WorldRequest(
            area=str(sample / "dalian/dalian_bay_search.geojson"),
            charts=(str(sample / "dalian/dalian_bay_gshhs_f.gpkg"),),
            grid=GridParams(10, 220),
        )
    )


WorldFactory = Callable[..., GridWorld]


@pytest.fixture
def tiny_world() -> WorldFactory:
    """Build a grid world from geometries: ``tiny_world(area, obstacles=..., walls=...)``."""

    def make(
        area: BaseGeometry = box(0, 0, 100, 60),
        obstacles: Sequence[BaseGeometry] = (),
        walls: Sequence[BaseGeometry] = (),
        coverage: BaseGeometry | None = None,
        lines_enclose_land: bool = False,
        resolution: float = 1.0,
        margin: float = 10.0,
        safety: float = 2.0,
        clearance: Clearance = "cells",
    ) -> GridWorld:
        chart = vector_chart(obstacles, walls, coverage, lines_enclose_land)
        spec = grid_spec_for(area, GridParams(resolution_m=resolution, margin_m=margin), LOCAL_CRS)
        return build_world(area, [chart], spec, safety, clearance=clearance)

    return make


def single_threaded(test: Callable[..., None]) -> Callable[..., None]:
    """Run ``test`` in a fresh interpreter when this one runs other threads.

    :mod:`usvplan.forked` forks only from a process running one thread, and
    a test that used Dask leaves its threads running for good; the test is
    then run again on its own (and must pass there).
    """

    @functools.wraps(test)
    def wrapper(*args: object, **kwargs: object) -> None:
        if threading.active_count() == 1 or os.environ.get("USVPLAN_TEST_ALONE"):
            test(*args, **kwargs)
            return
        node = f"{inspect.getsourcefile(test)}::{test.__name__}"
        proc = subprocess.run(
            [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-p", "no:warnings", node],
            env={**os.environ, "USVPLAN_TEST_ALONE": "1"}, capture_output=True, text=True, check=False,
        )
        assert proc.returncode == 0, proc.stdout[-3000:]
        assert " passed" in proc.stdout, proc.stdout[-3000:]

    return wrapper


def patch_of(missed: npt.NDArray[np.bool_]) -> MissedPatch:
    """The cells of ``missed`` (a grid's mask, some of it set) as one missed patch on their bounding box."""
    r, c = np.nonzero(missed)
    rows, cols = slice(int(r.min()), int(r.max()) + 1), slice(int(c.min()), int(c.max()) + 1)
    return MissedPatch(rows=rows, cols=cols, mask=missed[rows, cols])
