"""WGS84 geodetic coordinates to a local east-north-up frame at the airport.

Exact, not a flat-earth approximation: geodetic (lat, lon, h) -> ECEF with the WGS84
ellipsoid, then the rotation of ECEF into the ENU frame at the reference point. Done in
numpy (a few lines) rather than with pyproj (a 20 MB install) for the importer at run
time; the tests check it against pyproj's ``+proj=topocentric``.

The scene is flat: ground features use the ENU east and north and are laid at up = 0
(the tangent plane at the reference point; the Earth's surface falls below it by
``d**2 / 2R``, 0.3 m at 2 km), as an airport is drawn on a plane.
"""

from __future__ import annotations

import math

import numpy as np

A = 6378137.0  # WGS84 semi-major axis (m)
F = 1.0 / 298.257223563  # WGS84 flattening
E2 = F * (2.0 - F)  # first eccentricity squared


def geodetic_to_ecef(lat_deg, lon_deg, h_m=0.0) -> np.ndarray:
    """(..., 3) ECEF metres of geodetic latitude/longitude (degrees) and height (m)."""
    lat = np.radians(np.asarray(lat_deg, np.float64))
    lon = np.radians(np.asarray(lon_deg, np.float64))
    h = np.asarray(h_m, np.float64)
    s, c = np.sin(lat), np.cos(lat)
    n = A / np.sqrt(1.0 - E2 * s * s)
    x = (n + h) * c * np.cos(lon)
    y = (n + h) * c * np.sin(lon)
    z = (n * (1.0 - E2) + h) * s
    return np.stack(np.broadcast_arrays(x, y, z), axis=-1)


class LocalFrame:
    """East-north-up metres at a reference point (lat0, lon0, h0)."""

    def __init__(self, lat0: float, lon0: float, h0: float = 0.0):
        self.lat0, self.lon0, self.h0 = float(lat0), float(lon0), float(h0)
        la, lo = math.radians(self.lat0), math.radians(self.lon0)
        self._origin = geodetic_to_ecef(self.lat0, self.lon0, self.h0)
        # rows: the east, north and up unit vectors in ECEF
        self._rot = np.array(
            [
                [-math.sin(lo), math.cos(lo), 0.0],
                [-math.sin(la) * math.cos(lo), -math.sin(la) * math.sin(lo), math.cos(la)],
                [math.cos(la) * math.cos(lo), math.cos(la) * math.sin(lo), math.sin(la)],
            ]
        )

    def enu(self, lat_deg, lon_deg, h_m=0.0) -> np.ndarray:
        """(..., 3) east, north, up metres of geodetic points."""
        d = geodetic_to_ecef(lat_deg, lon_deg, h_m) - self._origin
        return d @ self._rot.T

    def en(self, lat_deg, lon_deg) -> np.ndarray:
        """(..., 2) east and north metres (points at the reference height)."""
        return self.enu(lat_deg, lon_deg, self.h0)[..., :2]

    def north_offset_rad(self, lat_deg: float, lon_deg: float) -> float:
        """Angle (radians, counter-clockwise seen from above) from the frame's north to
        true north at the point (the meridian convergence; about 0.03 deg 3 km east of the
        reference at 48 N). A compass heading at the point is ``heading - offset`` in the frame."""
        p = self.en(lat_deg, lon_deg)
        q = self.en(lat_deg + 1e-4, lon_deg)
        d = q - p
        return math.atan2(-d[0], d[1])

    def bearing_deg(self, lat1, lon1, lat2, lon2) -> float:
        """True bearing (degrees clockwise from north at point 1) from point 1 to point 2."""
        p, q = self.en(lat1, lon1), self.en(lat2, lon2)
        d = q - p
        az = math.degrees(math.atan2(d[0], d[1]))
        az += math.degrees(self.north_offset_rad(lat1, lon1))
        return az % 360.0
