"""Obstacle avoiders, behind the :class:`~usvplan.avoid.base.Avoider` protocol.

* ``bug2`` (:mod:`usvplan.avoid.bug2`): the classic Bug2 of Lumelsky and
  Stepanov (the paper's section 2.2.2): a point vehicle, wall following on
  contact, always turning the same way, leaving where it meets the M-line
  again closer to the goal.
* ``traditional``, ``expanded``, ``improved`` (:mod:`usvplan.avoid.multimode`):
  the paper's comparison (tables 3 and 5): the same multi-mode decision
  sailed on contact, beyond the safety distance, and beyond it forward-only
  within the turn rate (with Bezier smoothing by the pipeline).
* ``apf`` (:mod:`usvplan.avoid.apf`): an artificial potential field
  (Khatib), stepping from the hit to the M-line past the obstacle under
  attraction to it and repulsion from what the sensor returns, with
  random-walk escapes from local minima; beyond the safety distance.
* ``rrt`` (:mod:`usvplan.avoid.rrt`): a rapidly-exploring random tree
  (LaValle) through the water the sensor has seen, from the hit to the
  M-line past the obstacle, shortened by line-of-sight shortcuts; beyond
  the safety distance.

``apf`` and ``rrt`` are the baselines of the paper's section 4.3, seeded by
``--seed``; neither is smoothed by the pipeline (``docs/apf_rrt.md``).
"""

from __future__ import annotations

from collections.abc import Callable

from usvplan.avoid.apf import Apf
from usvplan.avoid.base import AvoidContext, Avoider
from usvplan.avoid.bug2 import Bug2
from usvplan.avoid.multimode import MultiMode
from usvplan.avoid.rrt import Rrt
from usvplan.errors import ParameterError

PLANNERS: dict[str, Callable[[AvoidContext], Avoider]] = {
    "bug2": lambda ctx: Bug2(),
    "traditional": lambda ctx: MultiMode("traditional", "contact", ctx),
    "expanded": lambda ctx: MultiMode("expanded", "safe", ctx),
    "improved": lambda ctx: MultiMode("improved", "safe", ctx, forward=True),
    "apf": lambda ctx: Apf(ctx),
    "rrt": lambda ctx: Rrt(ctx),
}

#: Planners whose route the pipeline smooths with Bezier curves.
SMOOTHED = frozenset({"improved"})


def make_avoider(name: str, ctx: AvoidContext) -> Avoider:
    """The avoider called ``name`` (``--planner``)."""
    try:
        factory = PLANNERS[name]
    except KeyError:
        raise ParameterError("planner", f"must be one of {', '.join(sorted(PLANNERS))}, not {name!r}") from None
    return factory(ctx)


__all__ = ["PLANNERS", "SMOOTHED", "AvoidContext", "Avoider", "make_avoider"]
