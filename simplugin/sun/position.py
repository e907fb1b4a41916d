"""The sun's position for a frame: astral's geometric elevation and azimuth, plus
refraction (see :mod:`simplugin.sun`)."""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from datetime import date, datetime, timezone
from functools import lru_cache

import numpy as np
from astral import Observer
from astral import sun as _astral

from ..scene.model import Airport, enu_to_world

log = logging.getLogger(__name__)

#: A date at which, with ``mode="sun"`` at the default airport (LOWW), the paper's
#: figure times fall in the right phases: 05:00 night, 06:20 dawn blend, 12:00 day,
#: 19:30 dusk blend, 22:30 night (tested in tests/test_sun.py).
DEFAULT_DATE = date(2024, 5, 1)


@dataclass(frozen=True)
class SunState:
    azimuth_deg: float  # clockwise from true north
    elevation_deg: float  # apparent (with refraction), degrees above the horizon
    direction: np.ndarray  # (3,) unit vector towards the sun, world axes (+X E, +Y up, -Z N)
    elevation_geometric_deg: float = 0.0  # without refraction (what the keyframes use)


def refraction_deg(geometric_deg: float) -> float:
    """Atmospheric refraction (deg) for a geometric elevation (Saemundsson, 1013 hPa, 10 C).

    Tapered linearly to zero between -1 and -3 deg geometric, where the sun is gone
    anyway, so the apparent elevation stays continuous and monotone.
    """
    h = max(float(geometric_deg), -1.0)
    r = 1.02 / math.tan(math.radians(h + 10.3 / (h + 5.11))) / 60.0
    if geometric_deg < -1.0:
        r *= max(0.0, (geometric_deg + 3.0) / 2.0)
    return r


def _observer(lat: float, lon: float) -> Observer:
    if not (-90.0 <= lat <= 90.0) or not (-180.0 <= lon <= 180.0):
        raise ValueError(f"latitude/longitude out of range: {lat}, {lon}")
    return Observer(latitude=lat, longitude=lon, elevation=0.0)  # no horizon dip


def _check_aware(utc: datetime) -> datetime:
    if utc.tzinfo is None:
        raise ValueError("utc must be a timezone-aware datetime")
    return utc.astimezone(timezone.utc)


def geometric_elevation(utc: datetime, lat: float, lon: float) -> float:
    """Geometric (unrefracted) solar elevation in degrees (astral/NOAA)."""
    return float(_astral.elevation(_observer(lat, lon), _check_aware(utc), with_refraction=False))


def elevations_unix(unix_s: np.ndarray, lat: float, lon: float) -> np.ndarray:
    """Geometric elevations (deg) for many UTC instants (POSIX seconds), vectorised.

    The same NOAA formulas that astral evaluates one instant at a time (tested to agree
    within 0.001 deg), for bakes that need thousands of instants in a millisecond.
    """
    _observer(lat, lon)
    u = np.asarray(unix_s, dtype=np.float64)
    jd = u / 86400.0 + 2440587.5
    t = (jd - 2451545.0) / 36525.0
    l0 = np.radians((280.46646 + t * (36000.76983 + 0.0003032 * t)) % 360.0)
    m = np.radians(357.52911 + t * (35999.05029 - 0.0001537 * t))
    ecc = 0.016708634 - t * (0.000042037 + 0.0000001267 * t)
    c = (
        np.sin(m) * (1.914602 - t * (0.004817 + 0.000014 * t))
        + np.sin(2 * m) * (0.019993 - 0.000101 * t)
        + np.sin(3 * m) * 0.000289
    )
    om = np.radians(125.04 - 1934.136 * t)
    lam = l0 + np.radians(c - 0.00569 - 0.00478 * np.sin(om))
    eps0 = 23.0 + (26.0 + (21.448 - t * (46.815 + t * (0.00059 - t * 0.001813))) / 60.0) / 60.0
    eps = np.radians(eps0 + 0.00256 * np.cos(om))
    decl = np.arcsin(np.sin(eps) * np.sin(lam))
    y = np.tan(eps / 2.0) ** 2
    eqt = 4.0 * np.degrees(
        y * np.sin(2 * l0)
        - 2 * ecc * np.sin(m)
        + 4 * ecc * y * np.sin(m) * np.cos(2 * l0)
        - 0.5 * y * y * np.sin(4 * l0)
        - 1.25 * ecc * ecc * np.sin(2 * m)
    )
    minutes = (u % 86400.0) / 60.0
    ha = np.radians(((minutes + eqt + 4.0 * lon) % 1440.0) / 4.0 - 180.0)
    la = math.radians(min(max(lat, -89.8), 89.8))
    cz = math.sin(la) * np.sin(decl) + math.cos(la) * np.cos(decl) * np.cos(ha)
    out: np.ndarray = 90.0 - np.degrees(np.arccos(np.clip(cz, -1.0, 1.0)))
    return out


@lru_cache(maxsize=16)
def _whole_second(unix_s: int, lat: float, lon: float) -> tuple[float, float]:
    """Geometric elevation and azimuth (deg) at a whole second: astral reads the time to
    the second only (it drops the microseconds)."""
    obs = _observer(lat, lon)
    utc = datetime.fromtimestamp(unix_s, timezone.utc)
    return (
        float(_astral.elevation(obs, utc, with_refraction=False)),
        float(_astral.azimuth(obs, utc)),
    )


def sun_state(utc: datetime, airport: Airport) -> SunState:
    """Sun azimuth, apparent elevation and world direction at ``utc`` for ``airport``.

    Between whole seconds the position is interpolated linearly: astral ignores the
    microseconds, and as a step once a second the sun's light changed by 0.6 of the
    static layer's tolerance at dawn (render/staticlayer.py), every second."""
    utc = _check_aware(utc)
    ts = utc.timestamp()
    whole = math.floor(ts)
    geo, az = _whole_second(whole, airport.lat, airport.lon)
    f = ts - whole
    if f > 0.0:
        geo1, az1 = _whole_second(whole + 1, airport.lat, airport.lon)
        geo += (geo1 - geo) * f
        az = (az + (((az1 - az + 180.0) % 360.0) - 180.0) * f) % 360.0
    el = geo + refraction_deg(geo)
    ce, se = math.cos(math.radians(el)), math.sin(math.radians(el))
    d = enu_to_world(ce * math.sin(math.radians(az)), ce * math.cos(math.radians(az)), se)
    return SunState(
        azimuth_deg=az,
        elevation_deg=el,
        direction=d / np.linalg.norm(d),
        elevation_geometric_deg=geo,
    )
