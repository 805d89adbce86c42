"""Reading charts of any kind: the one entry point the planner calls.

:func:`read_chart` tells an S-57 cell, a raster chart and a vector
coastline apart by what GDAL makes of the file, and returns a
:class:`~usvplan.chart.VectorChart` or :class:`~usvplan.chart.RasterChart`
in the local metric CRS.
"""

from __future__ import annotations

import os
import re
from collections.abc import Sequence

from usvplan.chart import Chart
from usvplan.errors import FileInputError
from usvplan.grid.spec import GridSpec
from usvplan.io.builtin import is_builtin, read_builtin_chart
from usvplan.io.enc import is_enc, read_enc
from usvplan.io.raster import is_raster, read_raster_chart
from usvplan.io.vector import BBox, check_readable, read_vector_chart
from usvplan.params import ChartOptions


def read_chart(path: str, spec: GridSpec, window: BBox, options: ChartOptions) -> Chart:
    """Read one chart file for the grid world.

    Parameters
    ----------
    path
        A vector coastline/land dataset, a raster chart (GeoTIFF, BSB/KAP),
        an S-57 cell (``.000``), or ``builtin:NAME`` for the built-in
        coastline (its cache built already: :mod:`usvplan.io.builtin`).
    spec
        The world grid; its CRS is the planning CRS (metres).
    window
        The grid's bounds in the local CRS, padded: only what meets it is read.
    options
        Layer choice and the raster and ENC options.
    """
    local_crs = spec.crs
    if is_builtin(path):
        return read_builtin_chart(path, local_crs, window)
    check_readable(path)
    if path.lower().endswith(".bsb"):
        raise FileInputError(path, _bsb_hint(path))
    if is_enc(path):
        return read_enc(path, local_crs, window, options.enc)
    if is_raster(path):
        return read_raster_chart(path, spec, window, options.raster)
    return read_vector_chart(path, local_crs, window, options.layers, point_radius_m=options.enc.hazard_radius_m)


def read_charts(paths: Sequence[str], spec: GridSpec, window: BBox, options: ChartOptions) -> list[Chart]:
    """Read several charts (their obstacles are combined by the grid world)."""
    return [read_chart(p, spec, window, options) for p in paths]


def _bsb_hint(path: str) -> str:
    """Message for a BSB header file: name the KAP panels it lists."""
    try:
        with open(path, encoding="latin-1") as fh:
            text = fh.read(65536)
    except OSError as exc:
        return f"cannot read: {exc.strerror}"
    panels = re.findall(r"FN=([^,\s]+\.KAP)", text, flags=re.IGNORECASE)
    where = os.path.dirname(path)
    if panels:
        listed = ", ".join(os.path.join(where, p) for p in panels)
        return f"is a BSB chart header; give one of its KAP panels instead: {listed}"
    return "is a BSB chart header; give its .KAP panel file instead"
