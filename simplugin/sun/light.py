"""The colour of the sun's direct light (Ipd, Ips) in a weather (see :mod:`simplugin.sun`)."""

from __future__ import annotations

import logging
import math

import numpy as np

from ..sky import SUN_SEMIDIAMETER_DEG, default_lut
from ..state import Weather
from ..weather import fog_extinction

log = logging.getLogger(__name__)


#: Direct beam multiplier per condition (before cloud_cover/intensity): overcast, rain
#: and snow hide the disc (a trace of 3 % for thin spots in overcast); fog is handled
#: by its extinction through a ground layer, see :func:`weather_direct_factor`.
_CONDITION_DIRECT = {"clear": 1.0, "overcast": 0.03, "rain": 0.0, "snow": 0.0, "fog": 1.0}
FOG_LAYER_M = 150.0  # thickness of a radiation-fog layer the sun shines through


def weather_direct_factor(elevation_deg: float, weather: Weather) -> float:
    """Fraction of the clear-sky direct beam that reaches the ground in ``weather``."""
    f = _CONDITION_DIRECT[weather.condition]
    cc = min(max(float(weather.cloud_cover), 0.0), 1.0)
    f *= 1.0 - 0.95 * cc**3  # broken clouds: mostly a partial shadow only near 8/8
    if weather.condition in ("rain", "snow"):
        f *= 1.0 - 0.5 * min(max(float(weather.intensity), 0.0), 1.0)
    if weather.condition == "fog":
        sin_e = max(math.sin(math.radians(max(elevation_deg, 0.5))), 0.05)
        f *= math.exp(-fog_extinction(weather.visibility_m) * FOG_LAYER_M / sin_e)
    return f


def disc_fraction(elevation_deg: float) -> float:
    """Visible part of the sun disc (smooth), from the *apparent* elevation of its centre."""
    x = (float(elevation_deg) + SUN_SEMIDIAMETER_DEG) / (2.0 * SUN_SEMIDIAMETER_DEG)
    x = min(max(x, 0.0), 1.0)
    return x * x * (3.0 - 2.0 * x)


def sun_light(elevation_deg: float, weather: Weather) -> tuple[np.ndarray, np.ndarray]:
    """(Ipd, Ips): linear RGB of the direct sun for Eq. 5 at an apparent elevation.

    Reddened by the clear-sky path (see :mod:`simplugin.sky`), zero once the disc has
    set (smoothly over its diameter), multiplied by :func:`weather_direct_factor`.
    ``Ips`` is the same light (the specular highlight is the sun's reflection).
    """
    if not math.isfinite(elevation_deg):
        raise ValueError(f"elevation must be finite, got {elevation_deg}")
    rgb = default_lut().direct_normal(elevation_deg)
    rgb = rgb * disc_fraction(elevation_deg) * weather_direct_factor(elevation_deg, weather)
    ipd = np.asarray(rgb, dtype=np.float64)
    return ipd, ipd.copy()
