"""The weather rows' light against sun elevation: the clear sky's ambient, zenith and
horizon from the sky table, and the cloud, rain, snow and fog rows made from them (see
:mod:`simplugin.ambient` for the physics)."""

from __future__ import annotations

import logging
import math
from typing import Any

import numpy as np

from ..colour import linear_to_u8, u8_to_linear
from ..moon import NIGHT_FLOOR
from ..sky import SkyLUT, luminance
from ..state import WEATHERS

log = logging.getLogger(__name__)

SKY_NIGHT_FLOOR = np.array([0.0012, 0.0014, 0.0022])
GROUND_ALBEDO = 0.2
WHITE_ELEVATION_DEG = 60.0
CIE_OVERCAST_HORIZON = (1.0 + 2.0 * math.sin(math.radians(3.0))) / 3.0  # L(3 deg) / L_z
CIE_OVERCAST_MEAN = 9.0 / 7.0 * (2.0 / 3.0)  # pi * mean radiance / E for the CIE sky

#: Physical parameters of the weather rows (documented in the module docstring).
WEATHER_PARAMS: dict[str, dict[str, Any]] = {
    "clear": {"ground_albedo": GROUND_ALBEDO},
    "overcast": {"transmission": 0.25, "ground_albedo": GROUND_ALBEDO, "tint": (1.0, 1.0, 1.0)},
    "rain": {"transmission": 0.12, "ground_albedo": 0.12, "tint": (0.98, 1.0, 1.03)},
    "snow": {
        "transmission": 0.25,
        "ground_albedo": 0.8,
        "cloud_albedo": 0.5,
        "tint": (1.0, 1.0, 1.02),
    },
    "fog": {"transmission": 0.45, "ground_albedo": GROUND_ALBEDO, "tint": (1.0, 1.0, 1.0)},
}
#: How much of the clear-sky colour survives under a cloud deck (twilight tint).
CLOUD_COLOUR_KEEP = 0.25


# --------------------------------------------------------------------------- colour


def _to_u8(lin: np.ndarray) -> np.ndarray:
    return linear_to_u8(lin)


def _from_u8(img: np.ndarray) -> np.ndarray:
    return u8_to_linear(img).astype(np.float32)


def chroma(rgb: np.ndarray) -> np.ndarray:
    """(max - min) / max over the last axis: 0 for grey, 1 for a pure primary."""
    rgb = np.asarray(rgb, dtype=np.float64)
    mx = rgb.max(axis=-1)
    out: np.ndarray = (mx - rgb.min(axis=-1)) / np.maximum(mx, 1e-12)
    return out


# --------------------------------------------------------------------------- the rows


def _neutralise(rgb: np.ndarray, keep: float) -> np.ndarray:
    lum = luminance(rgb)[..., None]
    out: np.ndarray = lum + keep * (rgb - lum)
    return out


def clear_white_balance(lut: SkyLUT) -> np.ndarray:
    """Per-channel gains that make the clear ambient at 60 deg neutral."""
    a = _clear_raw(lut, np.array([WHITE_ELEVATION_DEG]))[0]
    gains: np.ndarray = luminance(a) / a
    return gains


def _clear_raw(lut: SkyLUT, e: np.ndarray) -> np.ndarray:
    glob = lut.sky(e) + lut.direct_horizontal(e)
    out: np.ndarray = 0.5 * (lut.sky_mean_at(e) + GROUND_ALBEDO * glob)
    return out


def weather_light(lut: SkyLUT, elevation_deg: np.ndarray) -> dict[str, np.ndarray]:
    """Ambient, zenith and horizon (linear, (5, M, 3) each) at geometric elevations."""
    e = np.atleast_1d(np.asarray(elevation_deg, dtype=np.float64))
    wb = clear_white_balance(lut)
    glob_clear = lut.sky(e) + lut.direct_horizontal(e)  # white-balanced to daylight
    amb = np.zeros((len(WEATHERS), len(e), 3))
    zen = np.zeros_like(amb)
    hor = np.zeros_like(amb)
    for w, name in enumerate(WEATHERS):
        par = WEATHER_PARAMS[name]
        if name == "clear":
            amb[w] = _clear_raw(lut, e) * wb
            zen[w] = lut.zenith_at(e)
            hor[w] = lut.horizon_at(e)
            continue
        keep = 0.0 if name == "fog" else CLOUD_COLOUR_KEEP  # fog: grey at every hour
        under = _neutralise(glob_clear, keep) * par["transmission"]
        under = under * np.asarray(par["tint"])
        if name == "snow":
            under = under / (1.0 - par["ground_albedo"] * par["cloud_albedo"])
        rho = par["ground_albedo"]
        if name == "fog":  # uniform luminous fog: pi L = E everywhere
            amb[w] = 0.5 * (under + rho * under)
            zen[w] = under
            hor[w] = under
        else:  # CIE overcast sky
            amb[w] = 0.5 * (CIE_OVERCAST_MEAN * under + rho * under)
            zen[w] = under * 9.0 / 7.0
            hor[w] = under * 9.0 / 7.0 * CIE_OVERCAST_HORIZON
    return {
        "ambient": amb + NIGHT_FLOOR,
        "zenith": zen + SKY_NIGHT_FLOOR,
        "horizon": hor + SKY_NIGHT_FLOOR,
    }
