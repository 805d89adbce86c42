"""The mariner's units and their conversions to SI.

usvplan computes in metres and seconds; speeds are given in knots and
distances reported in nautical miles beside kilometres.
"""

from __future__ import annotations

#: One international nautical mile, metres.
NM_M = 1852.0
#: One knot, metres per second.
KNOT_M_S = NM_M / 3600.0


def knots_to_m_s(knots: float) -> float:
    """Speed in knots to metres per second."""
    return knots * KNOT_M_S


def m_s_to_knots(m_s: float) -> float:
    """Speed in metres per second to knots."""
    return m_s / KNOT_M_S


def m_to_nm(metres: float) -> float:
    """Distance in metres to nautical miles."""
    return metres / NM_M
