"""WGS84 -> local ENU at the airport against an independent implementation (pyproj's
topocentric conversion), and runway bearings against pyproj's geodesic azimuths."""

from __future__ import annotations

import numpy as np
import pytest

from simplugin.geodesy import LocalFrame, geodetic_to_ecef

pyproj = pytest.importorskip("pyproj", reason="pyproj (test extra) is the reference")


def _pyproj_enu(lat0, lon0, h0, lat, lon, h):
    t = pyproj.Transformer.from_pipeline(
        "+proj=pipeline +step +proj=cart +ellps=WGS84 "
        f"+step +proj=topocentric +ellps=WGS84 +lat_0={lat0} +lon_0={lon0} +h_0={h0}"
    )
    return np.stack(t.transform(lon, lat, h), axis=-1)


@pytest.mark.parametrize("lat0, lon0", [(48.1103, 16.5697), (69.6833, 18.9189), (37.62, -122.38)])
def test_enu_matches_pyproj_within_5cm_over_5km(lat0, lon0):
    rng = np.random.default_rng(1)
    # points up to 5 km away in every direction, heights -50..300 m
    az = rng.uniform(0, 2 * np.pi, 400)
    r = rng.uniform(0, 5000, 400)
    dlat = r * np.cos(az) / 111_000.0
    dlon = r * np.sin(az) / (111_000.0 * np.cos(np.radians(lat0)))
    lat, lon = lat0 + dlat, lon0 + dlon
    h = rng.uniform(-50, 300, 400)
    f = LocalFrame(lat0, lon0, 183.0)
    ours = f.enu(lat, lon, h)
    ref = _pyproj_enu(lat0, lon0, 183.0, lat, lon, h)
    assert np.max(np.linalg.norm(ours - ref, axis=1)) < 0.05
    assert np.max(np.linalg.norm(ours[:, :2], axis=1)) > 4000  # really 5 km out


def test_ecef_matches_pyproj():
    t = pyproj.Transformer.from_crs("EPSG:4979", "EPSG:4978", always_xy=True)
    ref = np.array(t.transform(16.5697, 48.1103, 183.0))
    np.testing.assert_allclose(geodetic_to_ecef(48.1103, 16.5697, 183.0), ref, atol=1e-3)


def test_bearing_matches_geodesic_azimuth():
    g = pyproj.Geod(ellps="WGS84")
    f = LocalFrame(48.1103, 16.5697)
    # LOWW runway 11/29 thresholds from apt.dat
    a = (48.12281500, 16.53337475)
    b = (48.10904700, 16.57563875)
    az, _, _ = g.inv(a[1], a[0], b[1], b[0])
    assert abs(f.bearing_deg(*a, *b) - az % 360) < 0.01
    # convergence of meridians 10 km east at 48 N: about dlon * sin(lat)
    off = np.degrees(f.north_offset_rad(48.1103, 16.5697 + 0.134))
    assert abs(off - 0.134 * np.sin(np.radians(48.11))) < 0.005
