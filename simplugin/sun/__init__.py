"""The sun: position for a frame, colour of its direct light, and the keyframes t2..t7.

Position
    :func:`sun_state` uses ``astral`` (the NOAA algorithm, about 0.01 deg) for the
    *geometric* elevation and the azimuth, and adds atmospheric refraction
    (Saemundsson's formula, tapered to zero below -1 deg geometric) to give the
    *apparent* elevation that the sun disc and ``L`` use. Events (sunrise and the
    keyframes) are found by root finding on astral's geometric elevation with the
    standard -0.833 deg for sunrise/sunset (refraction plus semi-diameter) and **no**
    observer-height dip (a flat airport; see LIGHTING.md section 3).

Direct light
    :func:`sun_light` gives ``(Ipd, Ips)`` in linear RGB from the clear-sky direct
    beam of :mod:`simplugin.sky` (Rayleigh, aerosol and ozone extinction along the
    path, so it reddens near the horizon), faded smoothly as the disc sets and
    dimmed by the weather. Unit: the clear-sky direct beam with the sun at the
    zenith has luminance 1.0 (about 1.0 at a clear noon in summer).

Keyframes (paper Eq. 6), all in seconds of the airport's *local* clock day
    ``mode="sun"`` (default), for the local calendar date:

    * t2 -- sunrise: geometric elevation -0.833 deg, rising;
    * t4 -- elevation +10 deg, rising (:data:`T4_T6_ELEVATION_DEG`);
    * t6 -- elevation +10 deg, setting;
    * t7 -- sunset: -0.833 deg, setting.

    If the sun rises but never reaches +10 deg, t4 = t6 = the time of the highest
    sun (the image blends towards day and straight back). Polar day (no sunset
    and no sunrise, sun up): t2 = t4 = 0, t6 = t7 = 86400 (always day). Polar
    night: all four 0 (always night).

    ``mode="paper"``: fixed local clock times :data:`PAPER_KEYFRAMES` (05:30,
    07:30, 18:30, 20:30), consistent with the paper's figures (05:00 and 22:30 pure
    night, 06:20 dawn blend, 12:00 day, 19:30 dusk blend).

    ``mode={"t2": "HH:MM", "t4": ..., "t6": ..., "t7": ...}``: explicit local times,
    in cyclic order (t7 may be after midnight).

    The values are unwrapped so ``t2 <= t4 <= t6 <= t7 <= t2 + 86400``; a consumer
    compares ``t' = t if t >= t2 else t + 86400`` with them (so a dusk that lasts past
    midnight stays continuous).

The package: ``position`` (:func:`sun_state`), ``light`` (:func:`sun_light`), ``keyframes``
(:func:`keyframes_for` and the per-frame :func:`keyframes_on`).
"""

from __future__ import annotations

from .keyframes import (
    PAPER_KEYFRAMES,
    SUNRISE_ELEVATION_DEG,
    T4_T6_ELEVATION_DEG,
    Keyframes,
    keyframes_at,
    keyframes_cached,
    keyframes_for,
    keyframes_on,
)
from .light import FOG_LAYER_M, disc_fraction, sun_light, weather_direct_factor
from .position import (
    DEFAULT_DATE,
    SunState,
    elevations_unix,
    geometric_elevation,
    refraction_deg,
    sun_state,
)

__all__ = [
    "DEFAULT_DATE",
    "FOG_LAYER_M",
    "Keyframes",
    "PAPER_KEYFRAMES",
    "SUNRISE_ELEVATION_DEG",
    "SunState",
    "T4_T6_ELEVATION_DEG",
    "disc_fraction",
    "elevations_unix",
    "geometric_elevation",
    "keyframes_at",
    "keyframes_cached",
    "keyframes_for",
    "keyframes_on",
    "refraction_deg",
    "sun_light",
    "sun_state",
    "weather_direct_factor",
]
