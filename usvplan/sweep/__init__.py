"""Global search patterns: functions from a search area and parameters to ordered tracks.

Each pattern returns a :class:`~usvplan.sweep.base.SweepPlan`: the lanes in
sailing order and the legs (lanes and the transits between them) that the
simulation sails as M-lines. Only the parallel track search (IAMSAR, the
paper's section 3.1) exists so far: :func:`usvplan.sweep.parallel.parallel_track`.
"""

from usvplan.sweep.base import Lane, Leg, SweepParams, SweepPlan, default_spacing
from usvplan.sweep.parallel import parallel_track

__all__ = ["Lane", "Leg", "SweepParams", "SweepPlan", "default_spacing", "parallel_track"]
