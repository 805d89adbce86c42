"""A search area from a datum, as IAMSAR plans one: a circle of a radius, or a square, centred on the datum.

The shapes are built in an azimuthal equidistant projection centred on the
datum, where distances from the datum are true and north is up at the
centre: the circle is the set of points one radius away on the ellipsoid
(within the projection's error, under a millimetre at 100 NM), and the
square's sides run along the track direction (degrees true) and across it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import shapely
from pyproj import CRS
from shapely.geometry.base import BaseGeometry
from shapely.geometry.polygon import orient

from usvplan.crs import WGS84, to_crs
from usvplan.errors import ParameterError
from usvplan.params import require_at_most, require_finite, require_positive
from usvplan.units import NM_M

#: Largest datum radius or square side, nautical miles: beyond it no grid of useful cells fits.
MAX_DATUM_NM = 100.0

#: Vertices of a datum circle: at 100 NM the chord strays under 30 m from the arc.
CIRCLE_VERTICES = 256


@dataclass(frozen=True)
class Datum:
    """A datum and the area around it.

    Attributes
    ----------
    lon, lat
        The datum, WGS 84 degrees.
    radius_nm
        Radius of a circular area, nautical miles; or ``None``.
    box_nm
        Side of a square area centred on the datum, nautical miles; or ``None``.
    angle_deg
        Direction of the square's sides, degrees true (the track direction);
        0 when none is given.

    Raises
    ------
    ParameterError
        Neither or both of ``radius_nm`` and ``box_nm``, sizes not positive
        or above :data:`MAX_DATUM_NM`, a datum off the globe.
    """

    lon: float
    lat: float
    radius_nm: float | None = None
    box_nm: float | None = None
    angle_deg: float = 0.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.lon) and math.isfinite(self.lat) and -180 <= self.lon <= 180 and -85 <= self.lat <= 85):
            raise ParameterError("datum", f"must be LON,LAT in degrees within latitude 85 S to 85 N, not {self.lon},{self.lat}")
        if (self.radius_nm is None) == (self.box_nm is None):
            raise ParameterError("radius_nm", "or --box is needed with --datum, and only one of them")
        for name in ("radius_nm", "box_nm"):
            value = getattr(self, name)
            if value is not None:
                require_positive(value, name)
                require_at_most(value, MAX_DATUM_NM, name, "NM")
        require_finite(self.angle_deg, "angle_deg")

    @property
    def label(self) -> str:
        """A name for messages and reports ("datum 121.55 E 38.83 N, radius 2 NM")."""
        where = f"{abs(self.lon):.5f} {'E' if self.lon >= 0 else 'W'} {abs(self.lat):.5f} {'N' if self.lat >= 0 else 'S'}"
        size = f"radius {self.radius_nm:g} NM" if self.radius_nm is not None else f"square {self.box_nm:g} NM"
        return f"datum {where}, {size}"

    def crs(self) -> CRS:
        """The azimuthal equidistant projection centred on the datum (metres)."""
        return CRS.from_proj4(f"+proj=aeqd +lat_0={self.lat!r} +lon_0={self.lon!r} +ellps=WGS84 +units=m +no_defs")

    def area(self) -> BaseGeometry:
        """The area as a polygon in WGS 84 longitude/latitude degrees."""
        return to_crs(self.area_local(), self.crs(), WGS84)

    def area_local(self) -> BaseGeometry:
        """The area in :meth:`crs`, metres."""
        if self.radius_nm is not None:
            return shapely.Point(0.0, 0.0).buffer(self.radius_nm * NM_M, quad_segs=CIRCLE_VERTICES // 4)
        assert self.box_nm is not None
        half = self.box_nm * NM_M / 2.0
        # Sides along the track direction t (clockwise from north) and across it.
        t = math.radians(self.angle_deg)
        along = (math.sin(t) * half, math.cos(t) * half)
        across = (math.cos(t) * half, -math.sin(t) * half)
        corners = [
            (sa * along[0] + sc * across[0], sa * along[1] + sc * across[1])
            for sa, sc in ((1, 1), (1, -1), (-1, -1), (-1, 1))
        ]
        return orient(shapely.Polygon(corners))
