"""The floor a plan is measured against: import, read the chart, reproject and rasterise it, nothing more.

Run as a fresh process (``python benchmarks/floor.py AREA CHART RESOLUTION_M``)
by ``bench_suite.py --target``: it imports what ``usvplan plan`` imports,
reads the area and the chart into the plan's local CRS over the plan's grid
(the default margin) and burns the chart's obstacles and the area onto it.
No expansion by the safety distance, no labelling of the water, no files.
"""

from __future__ import annotations

import sys

import usvplan.cli  # noqa: F401  (the plan's own imports are part of the floor)
from usvplan.grid.spec import grid_spec_for
from usvplan.io.charts import read_charts
from usvplan.io.inputs import WorldRequest, local_crs_for, read_area_of
from usvplan.params import GridParams
from usvplan.world import _burn


def main() -> None:
    area_path, chart, res = sys.argv[1], sys.argv[2], float(sys.argv[3])
    req = WorldRequest(area=area_path, charts=(chart,), grid=GridParams(resolution_m=res))
    area = read_area_of(req)
    crs = local_crs_for(area, None)
    local = area.to(crs)
    spec = grid_spec_for(local, req.grid, crs)
    charts = read_charts(req.charts, spec, spec.bounds, req.chart_options)
    burnt = _burn(charts, spec)
    inside = spec.rasterize(local)
    print(f"{spec.cells} cells, {int(burnt.obstacle.sum())} obstacle cells, {int(inside.sum())} in the area")


if __name__ == "__main__":
    main()
