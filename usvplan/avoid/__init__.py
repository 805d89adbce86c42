"""Obstacle avoiders, one module each, behind the :class:`~usvplan.avoid.base.Avoider` protocol.

* :mod:`usvplan.avoid.bug2`: the classic Bug2 of Lumelsky and Stepanov (the
  paper's section 2.2.2): a point vehicle, wall following on contact, always
  turning the same way, leaving where it meets the M-line again closer to
  the goal.
"""

from __future__ import annotations

from usvplan.avoid.base import Avoider
from usvplan.avoid.bug2 import Bug2
from usvplan.errors import ParameterError

PLANNERS: dict[str, type] = {"bug2": Bug2}


def make_avoider(name: str) -> Avoider:
    """The avoider called ``name`` (``--planner``)."""
    try:
        cls = PLANNERS[name]
    except KeyError:
        raise ParameterError(f"--planner must be one of {', '.join(sorted(PLANNERS))}, not {name!r}") from None
    avoider: Avoider = cls()
    return avoider
