"""The moon: where it is, how much of it is lit, how much light it gives, and the moonlit
night's ambient.

Position: astral's lunar ephemeris (``astral.moon.moon_position``: the van Flandern and
Pulkkinen series, geocentric right ascension, declination and distance), turned into a
*topocentric* azimuth and elevation here: astral's own ``moon.elevation`` is geocentric,
and the moon's parallax (up to 0.95 deg at the horizon) matters at the one-degree level.
Checked in tests/test_moon.py against Meeus' worked example 47.a (RA, Dec to 0.05 deg)
and against an independent series (Schlyter's, with its 17 perturbation terms) over a
year of hours: within 0.3 deg in elevation and azimuth (stated accuracy: 1 deg).

Phase: the illuminated fraction ``k = (1 - cos psi) / 2`` from the elongation ``psi``
between the moon and the sun; the phase angle is ``180 - psi``.

Light (Krisciunas and Schaefer 1991): the moon's magnitude
``m = -12.73 + 0.026 |a| + 4e-9 a**4`` (phase angle ``a`` in degrees), illuminance above
the air ``2.54e-6 lx * 10 ** (-0.4 m)`` (0.31 lx at full moon), times the extinction
``10 ** (-0.4 * 0.2 * X)`` (airmass X, Kasten and Young) and ``sin(elevation)`` on
horizontal ground: about 0.2 lx for a full moon 60 deg up, against :data:`STARLIGHT_LUX`
(0.001 lx, starlight and airglow) on a moonless clear night.

Display: the ambient texture's night floor (``simplugin.ambient.NIGHT_FLOOR``) is the
starlit night as shown (an exposure adapted to the dark, not a photometric level). The
moonlight scales it by the eye's compressive brightness response to the night's light,
``((E_star + E_moon) / E_star) ** NIGHT_GAMMA`` (Stevens' power law, exponent 1/3 for the
dark-adapted eye): a full moon high in a clear sky (~250x the light) shows about 6x
brighter than a moonless night, a quarter moon about 3x.
"""

from __future__ import annotations

import math
from datetime import datetime, timezone

import numpy as np
from astral import moon as _moon
from astral.julian import julianday, julianday_2000

from .scene.model import enu_to_world

STARLIGHT_LUX = 1.0e-3
#: The starlit night's ambient light (linear RGB, luminance 0.002, slightly blue): the
#: ambient texture's floor (simplugin.ambient, which re-exports it); moonlight adds to it.
NIGHT_FLOOR = np.array([0.0018, 0.0020, 0.0026])
ZERO_MAG_LUX = 2.54e-6  # illuminance of a star of magnitude 0
EXTINCTION_MAG = 0.2  # V-band extinction per airmass, a clear lowland night
NIGHT_GAMMA = 1.0 / 3.0
SEMIDIAMETER_DEG = 0.26


def _lmst_rad(utc: datetime, lon: float) -> float:
    """Local mean sidereal time (rad), Meeus 12.4."""
    jd = julianday(utc)
    t = (jd - 2451545.0) / 36525.0
    gmst = (
        280.46061837 + 360.98564736629 * (jd - 2451545.0) + 0.000387933 * t * t
        - t**3 / 38710000.0
    )  # fmt: skip
    return math.radians((gmst + lon) % 360.0)


def equatorial(utc: datetime) -> tuple[float, float, float]:
    """Geocentric (right ascension rad, declination rad, distance in Earth radii)."""
    p = _moon.moon_position(julianday_2000(utc.astimezone(timezone.utc)))
    return float(p.right_ascension) % (2 * math.pi), float(p.declination), float(p.distance)


def position(utc: datetime, lat: float, lon: float, eq=None) -> tuple[float, float]:
    """Topocentric (azimuth deg clockwise from north, elevation deg, geometric) at ``utc``;
    ``eq`` is :func:`equatorial` if already known (it changes by 0.1 deg in 10 minutes)."""
    if utc.tzinfo is None:
        raise ValueError("utc must be timezone-aware")
    ra, dec, dist = eq if eq is not None else equatorial(utc)
    ha = _lmst_rad(utc.astimezone(timezone.utc), lon) - ra
    la = math.radians(lat)
    # geocentric unit vector in the local east-north-up frame
    e = -math.cos(dec) * math.sin(ha)
    n = math.sin(dec) * math.cos(la) - math.cos(dec) * math.cos(ha) * math.sin(la)
    u = math.sin(dec) * math.sin(la) + math.cos(dec) * math.cos(ha) * math.cos(la)
    # topocentric: subtract the observer's position (1 Earth radius up, spherical Earth)
    x, y, z = e * dist, n * dist, u * dist - 1.0
    r = math.sqrt(x * x + y * y + z * z)
    return math.degrees(math.atan2(x, y)) % 360.0, math.degrees(math.asin(z / r))


def direction(az_deg: float, el_deg: float) -> np.ndarray:
    ce, se = math.cos(math.radians(el_deg)), math.sin(math.radians(el_deg))
    d = enu_to_world(ce * math.sin(math.radians(az_deg)), ce * math.cos(math.radians(az_deg)), se)
    return np.asarray(d, np.float64) / np.linalg.norm(d)


def illuminated_fraction(moon_dir, sun_dir) -> float:
    """k = (1 - cos(elongation)) / 2 from unit vectors towards the moon and the sun."""
    c = float(np.clip(np.dot(moon_dir, sun_dir), -1.0, 1.0))
    return 0.5 * (1.0 - c)


def airmass(el_deg) -> np.ndarray:
    """Kasten and Young (1989) relative airmass; large but finite at the horizon."""
    h = np.maximum(np.asarray(el_deg, np.float64), -0.5)
    return 1.0 / (np.sin(np.radians(h)) + 0.50572 * (h + 6.07995) ** -1.6364)


def illuminance_lux(el_deg, phase_angle_deg) -> np.ndarray:
    """Moonlight on horizontal ground (lux) for a moon ``el_deg`` up at a phase angle."""
    a = np.abs(np.asarray(phase_angle_deg, np.float64))
    m = -12.73 + 0.026 * a + 4e-9 * a**4
    e0 = ZERO_MAG_LUX * 10.0 ** (-0.4 * m)
    el = np.asarray(el_deg, np.float64)
    t = 10.0 ** (-0.4 * EXTINCTION_MAG * airmass(el))
    # the disc sets over its own diameter
    x = np.clip((el + SEMIDIAMETER_DEG) / (2 * SEMIDIAMETER_DEG), 0.0, 1.0)
    return e0 * t * np.maximum(np.sin(np.radians(el)), 0.0) * x * x * (3 - 2 * x)


def night_factor(moon_lux) -> np.ndarray:
    """Multiplier of the night floor for the moonlight: ((E_star + E_moon) / E_star) ** gamma."""
    return ((STARLIGHT_LUX + np.asarray(moon_lux, np.float64)) / STARLIGHT_LUX) ** NIGHT_GAMMA


def track_unix(unix_s: np.ndarray, lat: float, lon: float, step_s: float = 10800.0) -> dict:
    """Moon elevation (deg), phase angle (deg) and moonlight (lux, clear air) at many
    instants (POSIX seconds), vectorised: astral's series gives the geocentric RA, Dec and
    distance every ``step_s`` (3 h: 9 evaluations for a day, ~15 ms), linearly
    interpolated (the moon's RA and Dec curve off a straight line by under 0.05 deg in
    3 h); hour angle, parallax and elevation are then numpy for every instant. The phase
    angle (it changes by 12 deg a day) is interpolated the same way."""
    from astral import Observer
    from astral import sun as asun

    from .sun import elevations_unix

    u = np.asarray(unix_s, np.float64)
    lo, hi = float(u.min()), float(u.max())
    n = max(int(math.ceil((hi - lo) / step_s)), 1)
    ts = np.linspace(lo, hi, n + 1)
    ra = np.empty(len(ts))
    dec = np.empty(len(ts))
    dist = np.empty(len(ts))
    pa = np.empty(len(ts))
    obs = Observer(latitude=lat, longitude=lon, elevation=0.0)
    s_el = elevations_unix(ts, lat, lon)
    for j, x in enumerate(ts):
        t = datetime.fromtimestamp(float(x), timezone.utc)
        ra[j], dec[j], dist[j] = equatorial(t)
        az, el = position(t, lat, lon)
        sun = direction(float(asun.azimuth(obs, t)), float(s_el[j]))
        k = illuminated_fraction(direction(az, el), sun)
        pa[j] = 180.0 - math.degrees(math.acos(float(np.clip(1.0 - 2.0 * k, -1.0, 1.0))))
    ra_u = np.interp(u, ts, np.unwrap(ra))
    dec_u = np.interp(u, ts, dec)
    dist_u = np.interp(u, ts, dist)
    jd = u / 86400.0 + 2440587.5
    tc = (jd - 2451545.0) / 36525.0
    gmst = (
        280.46061837 + 360.98564736629 * (jd - 2451545.0) + 0.000387933 * tc**2 - tc**3 / 38710000.0
    )
    ha = np.radians((gmst + lon) % 360.0) - ra_u
    la = math.radians(lat)
    e = -np.cos(dec_u) * np.sin(ha)
    nn = np.sin(dec_u) * math.cos(la) - np.cos(dec_u) * np.cos(ha) * math.sin(la)
    up = np.sin(dec_u) * math.sin(la) + np.cos(dec_u) * np.cos(ha) * math.cos(la)
    x, y, z = e * dist_u, nn * dist_u, up * dist_u - 1.0
    el_all = np.degrees(np.arcsin(z / np.sqrt(x * x + y * y + z * z)))
    pa_all = np.interp(u, ts, pa)
    lux = illuminance_lux(el_all, pa_all)
    return {"elevation_deg": el_all, "phase_angle_deg": pa_all, "lux": lux}


#: Share of the clear-sky moonlight that reaches the ground under each weather row
#: (the rows' cloud transmission, simplugin.ambient.WEATHER_PARAMS).
def weather_moon_lux(lux_clear: np.ndarray, transmissions: list[float]) -> np.ndarray:
    """(rows, N) moonlight per weather row from the clear-air moonlight (N,)."""
    return np.asarray(transmissions, np.float64)[:, None] * np.asarray(lux_clear)[None, :]


MOON_RGB = np.array([0.95, 0.93, 0.86])  # the disc's colour (linear, max ~1)
DAY_DISC = 0.08  # the disc by day: ~2500 cd/m2 full-moon surface in the display's units


_EQ: dict = {}


def _disc_state(unix10: int, lat: float, lon: float):
    """Direction and elevation at a 10 s step; astral's series once per 5 minutes (the
    RA and Dec move 0.05 deg in 5 minutes), the rest is a few trigonometric calls."""
    t = datetime.fromtimestamp(unix10 * 10.0, timezone.utc)
    k5 = unix10 // 30
    eq = _EQ.get(k5)
    if eq is None:
        if len(_EQ) > 16:
            _EQ.clear()
        eq = _EQ[k5] = equatorial(datetime.fromtimestamp(k5 * 300.0 + 150.0, timezone.utc))
    az, el = position(t, lat, lon, eq)
    return direction(az, el), el


_CACHE: dict = {}


def _step_state(step: int, lat: float, lon: float):
    """:func:`_disc_state` of one 10 s step, memoised."""
    key = (step, round(lat, 5), round(lon, 5))
    hit = _CACHE.get(key)
    if hit is None:
        if len(_CACHE) > 64:
            _CACHE.clear()
        hit = _CACHE[key] = _disc_state(step, lat, lon)
    return hit


def frame_moon(utc: datetime, lat: float, lon: float, sun_dir, day_weight: float,
               clear_share: float, transmission: float = 1.0):  # fmt: skip
    """(direction, disc colour, illuminated fraction, moonlit ambient) of the moon for a
    frame. The moonlit ambient is the night floor's moonlit part,
    ``NIGHT_FLOOR * (night_factor(E_moon * transmission) - 1)``: the scene adds it on the
    albedo at night (the night textures hold the starlit night only).

    The position is evaluated at 10 s steps of clock time and interpolated linearly
    between them: the moon moves 0.04 deg in 10 s, and as a step that change of the
    direction (7e-4) would exceed the static layer's tolerance (render/staticlayer.py),
    which would draw a still view's layer whole every 10 s. The
    disc is bright (near white) at night and :data:`DAY_DISC` by day, blended by the Eq. 6
    weight; it dims with the extinction of the air, and only the clear-sky share of the
    weather shows it (a cloud deck hides it; fog dims it in the sky shader's haze).
    """
    u = utc.timestamp() / 10.0
    step = math.floor(u)
    (d0, el0), (d1, el1) = (_step_state(step + i, lat, lon) for i in (0, 1))
    f = u - step
    d = d0 + (d1 - d0) * f
    d = d / np.linalg.norm(d)
    el = el0 + (el1 - el0) * f
    k = illuminated_fraction(d, sun_dir)
    if el < -SEMIDIAMETER_DEG:
        return d, np.zeros(3), k, np.zeros(3)
    pa = 180.0 - math.degrees(math.acos(1.0 - 2.0 * k))
    lux = float(illuminance_lux(el, pa)) * transmission
    amb = NIGHT_FLOOR * (float(night_factor(lux)) - 1.0)
    t = 10.0 ** (-0.4 * EXTINCTION_MAG * float(airmass(el)))
    level = (1.0 - day_weight) * 1.0 + day_weight * DAY_DISC
    return d, MOON_RGB * (level * t * clear_share), k, amb


def mean_albedo(materials, n: int = 32) -> np.ndarray:
    """(n, 3) float32: the linear mean of each material's day texture, the albedo the
    scene shader lights with the moon at night (no texture fetch: the night texture
    carries the detail, the moonlight is a dim, even wash)."""
    from .colour import u8_to_linear

    out = np.zeros((n, 3), np.float32)
    for i, m in enumerate(materials[:n]):
        day = np.asarray(m.day)
        step = max(1, max(day.shape[:2]) // 256)  # a 256-texel sample is the same mean
        out[i] = u8_to_linear(day[::step, ::step, :3]).reshape(-1, 3).mean(axis=0)
    return out
