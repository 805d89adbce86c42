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


def degrees_minutes(lon: float, lat: float, decimals: int = 3) -> str:
    """A position as a mariner writes it: ``38°50.823'N 121°31.770'E`` (degrees and decimal minutes).

    Three decimals of a minute are about 2 m; minutes that round up to 60
    carry into the degrees.
    """

    def part(value: float, width: int, hemis: str) -> str:
        scale = 10**decimals
        total = round(abs(value) * 60 * scale)
        deg, minutes = divmod(total, 60 * scale)
        hemi = hemis[0] if value >= 0 else hemis[1]
        return f"{deg:0{width}d}°{minutes / scale:0{decimals + 3}.{decimals}f}'{hemi}"

    return f"{part(lat, 2, 'NS')} {part(lon, 3, 'EW')}"
