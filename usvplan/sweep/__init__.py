"""Global search patterns: functions from a search area and parameters to ordered tracks.

Each pattern returns a :class:`~usvplan.sweep.base.SweepPlan`: the lanes in
sailing order and the legs (lanes, and the detours, turns and transits
between them) that the simulation sails as M-lines. Two layouts of the
parallel track search (IAMSAR, the paper's section 3.1): the chart-aware
cells (:func:`usvplan.sweep.layout.cell_layout`, the default) and
whole-area lanes (:func:`usvplan.sweep.parallel.parallel_track`, the
paper's set-up).
"""

from shapely.geometry.base import BaseGeometry

from usvplan.sweep.base import (
    LAYOUTS,
    Lane,
    Leg,
    SweepParams,
    SweepPlan,
    default_spacing,
)
from usvplan.sweep.layout import AsSailed, cell_layout
from usvplan.sweep.parallel import parallel_track
from usvplan.world import GridWorld


def lay(
    area: BaseGeometry, world: GridWorld, params: SweepParams, footprint_radius_m: float | None = None, as_sailed: AsSailed | None = None
) -> SweepPlan:
    """The pattern of ``params.layout`` over ``area``; the chart-aware one plans for a footprint of that radius (S/2 by default)
    and for its route as sailed (``as_sailed``: see :func:`~usvplan.sweep.layout.cell_layout`)."""
    if params.layout == "lanes":
        return parallel_track(area, world, params)
    return cell_layout(area, world, params, footprint_radius_m, as_sailed=as_sailed)


__all__ = ["LAYOUTS", "AsSailed", "Lane", "Leg", "SweepParams", "SweepPlan", "cell_layout", "default_spacing", "lay", "parallel_track"]
