"""The sky dome: clear-sky radiance over the whole dome per sun elevation (:class:`SkyDome`),
its bake and asset, and the frame's sky table for a weather mix."""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from .atmosphere import SkyParams
from .lut import SkyLUT
from .model import SkyModel, default_lut

log = logging.getLogger(__name__)


#: Grid of the sky-dome table (see :class:`SkyDome`).
DOME_SUN_ELEVATIONS = np.concatenate(
    [np.arange(-20.0, -6.0, 2.0), np.arange(-6.0, 10.0, 1.0), np.arange(10.0, 90.001, 5.0)]
)  # fmt: skip
DOME_N_ELEV = 24  # view elevation 0..90 deg: v = sqrt(elevation / 90 deg)
DOME_N_GAMMA = 32  # angle to the sun 0..180 deg: u = sqrt(sin(gamma / 2))
DEFAULT_DOME_ASSET = "ambient/sky_dome.npz"


def dome_view_elevation(v: np.ndarray) -> np.ndarray:
    """View elevation (rad) at table coordinate ``v`` in [0, 1]: ``v = sqrt(e / 90 deg)``,
    dense at the horizon (0.16 deg to the first node), 7.6 deg between the last two."""
    return np.asarray(v, np.float64) ** 2 * (math.pi / 2)


def dome_gamma(u: np.ndarray) -> np.ndarray:
    """Angle to the sun (rad) at table coordinate ``u`` in [0, 1]: ``u = sqrt(sin(g / 2))`` =
    ``((1 - cos g) / 2) ** 0.25``, dense at the sun; two square roots in the shader."""
    return 2.0 * np.arcsin(np.asarray(u, np.float64) ** 2)


@dataclass
class SkyDome:
    """Clear-sky radiance over the whole dome, per sun elevation (white-balanced ``pi*L``).

    ``rgb[s, i, j]`` is the colour seen at view elevation ``dome_view_elevation(i / (NE - 1))``
    and angle to the sun ``dome_gamma(j / (NG - 1))`` with the sun at ``sun_elevation_deg[s]``:
    the same Rayleigh + Mie + ozone model (single scattering ray-marched, Hillaire's multiple
    scattering) and the same units as :class:`SkyLUT`. The sky is symmetric about the sun's
    vertical, so (view elevation, angle to the sun) names a direction; where a pair cannot
    occur for a sun elevation the nearest possible direction is stored (the table stays
    smooth for the GPU's bilinear filter). The renderer interpolates it to the frame's sun
    elevation on the CPU (a few microseconds) and draws the sky with one texture lookup.
    """

    sun_elevation_deg: np.ndarray  # (S,)
    rgb: np.ndarray  # (S, NE, NG, 3) float32
    seconds: float = 0.0

    def __post_init__(self) -> None:
        self._log = np.log(np.maximum(np.asarray(self.rgb, np.float32), np.float32(1e-12)))

    def at(self, sun_elevation_deg: float) -> np.ndarray:
        """The (NE, NG, 3) table at one sun elevation, clamped to the grid. Geometric
        interpolation between the two nearest sun elevations: through twilight the sky
        dims by about a factor 1.5 per degree, which a linear blend would overestimate."""
        s = self.sun_elevation_deg
        e = float(np.clip(sun_elevation_deg, s[0], s[-1]))
        i = int(np.clip(np.searchsorted(s, e) - 1, 0, len(s) - 2))
        f = np.float32((e - s[i]) / (s[i + 1] - s[i]))
        out: np.ndarray = np.exp(self._log[i] + (self._log[i + 1] - self._log[i]) * f)
        return out

    def save(self, path: Path) -> None:
        np.savez_compressed(
            path, sun_elevation_deg=self.sun_elevation_deg, rgb=self.rgb.astype(np.float32)
        )

    @classmethod
    def load(cls, path: Path) -> SkyDome:
        with np.load(path) as z:
            return cls(np.asarray(z["sun_elevation_deg"], np.float64), np.asarray(z["rgb"]))


def dome_directions(sun_elevation_deg: float, n_elev: int = DOME_N_ELEV,
                    n_gamma: int = DOME_N_GAMMA) -> np.ndarray:  # fmt: skip
    """(NE, NG, 3) unit view vectors (y up, sun in the +x/y plane) of the table's nodes."""
    return dome_direction(
        np.linspace(0.0, 1.0, n_gamma)[None, :], np.linspace(0.0, 1.0, n_elev)[:, None],
        sun_elevation_deg,
    )  # fmt: skip


def dome_direction(u: ArrayLike, v: ArrayLike, sun_elevation_deg: float) -> np.ndarray:
    """Unit view vectors (y up, sun in the +x/y plane) at table coordinates (u, v); where
    the pair cannot occur at this sun elevation, the nearest direction that can."""
    e = dome_view_elevation(np.asarray(v, np.float64))
    g = dome_gamma(np.asarray(u, np.float64))
    e, g = np.broadcast_arrays(e, g)
    s = math.radians(sun_elevation_deg)
    ce = np.maximum(np.cos(e), 1e-9)
    cos_daz = (np.cos(g) - np.sin(e) * math.sin(s)) / (ce * math.cos(s))
    daz = np.arccos(np.clip(cos_daz, -1.0, 1.0))
    return np.stack([np.cos(e) * np.cos(daz), np.sin(e), np.cos(e) * np.sin(daz)], -1)


def bake_dome(model: SkyModel | None = None, lut: SkyLUT | None = None) -> SkyDome:
    """Bake :class:`SkyDome` from the sky model (a few seconds; committed as an asset)."""
    t0 = time.perf_counter()
    model = model or SkyModel()
    lut = lut or model.compute()
    # white-balanced units: the LUT's zenith over the model's native zenith at 45 deg
    native_zen = model.radiance(np.array([45.0]), np.array([[0.0, 1.0, 0.0]]))[0, 0] * math.pi
    k = lut.zenith_at(45.0) / native_zen
    els = DOME_SUN_ELEVATIONS
    out = np.empty((len(els), DOME_N_ELEV, DOME_N_GAMMA, 3), np.float32)
    for i, s in enumerate(els):
        d = dome_directions(float(s))
        # a view exactly on the horizon would graze the ground: 0.25 deg up instead
        flat = d.reshape(-1, 3).copy()
        low = flat[:, 1] < math.sin(math.radians(0.25))
        flat[low, 1] = math.sin(math.radians(0.25))
        flat /= np.linalg.norm(flat, axis=1, keepdims=True)
        rad = model.radiance(np.array([s]), flat)[0] * math.pi * k
        out[i] = rad.reshape(d.shape).astype(np.float32)
    dome = SkyDome(els.astype(np.float64), out, time.perf_counter() - t0)
    log.info("sky dome: %d sun elevations in %.2f s", len(els), dome.seconds)
    return dome


@lru_cache(maxsize=1)
def default_dome() -> SkyDome:
    """The committed sky-dome table (``assets/ambient/sky_dome.npz``), else baked."""
    from ..paths import asset_path

    try:
        path = asset_path(DEFAULT_DOME_ASSET)
    except FileNotFoundError:
        path = None
    if path is not None and path.is_file():
        return SkyDome.load(path)
    log.warning("no %s: baking the sky dome (a few seconds)", DEFAULT_DOME_ASSET)
    return bake_dome(lut=default_lut())


# --------------------------------------------------------------------------- the frame's sky

CIE_OVERCAST_ZENITH_RATIO = 3.0  # CIE standard overcast sky: L(e) = L_z (1 + 2 sin e) / 3


def air_extinction_550(p: SkyParams | None = None) -> float:
    """Extinction (1/m) of the clear air of the model at the ground, 550 nm (Rayleigh plus
    aerosol): the haze the dome table already contains (its own visibility is
    3.912 / this = 61 km for the default parameters)."""
    p = p or SkyParams()
    return float(p.rayleigh_scattering[1] + p.aerosol_extinction()[1])


def sky_fog_beta(fog_beta: float, p: SkyParams | None = None) -> float:
    """The haze extinction to apply on top of the dome along view rays to the sky: the
    weather's Koschmieder extinction less what the dome's own air already scatters (else
    a 30 km day would show the sky through the haze twice). Geometry has no air of its
    own and takes the full ``fog_beta``."""
    return max(float(fog_beta) - air_extinction_550(p), 0.0)


def weather_dome(
    clear: np.ndarray, zenith: np.ndarray, weather: tuple[int, int, float], gain: float = 1.0
) -> np.ndarray:
    """The frame's (NE, NG, 3) sky table for a weather mix, linear, times the exposure gain.

    ``clear`` is :meth:`SkyDome.at` the sun's elevation plus the clear row's night floor;
    ``zenith`` is (5, 3), each weather row's zenith colour now (the ambient table's sky
    texture). Row 0 (clear) is the dome; the cloud rows (overcast, rain, snow) are the CIE
    overcast sky in their own zenith colour; fog (row 4) is uniform.
    """
    ne, ng = clear.shape[:2]
    sin_e = np.sin(dome_view_elevation(np.linspace(0.0, 1.0, ne)))
    cie = ((1.0 + 2.0 * sin_e) / 3.0)[:, None, None]

    def row(r: int) -> np.ndarray:
        if r == 0:
            return clear
        z = np.asarray(zenith[r], np.float32)
        if r == 4:
            return np.broadcast_to(z, clear.shape)
        return np.broadcast_to(cie * z, clear.shape)

    a, b, k = weather
    out = row(int(a))
    if k > 0.0 and int(b) != int(a):
        out = out * np.float32(1.0 - k) + row(int(b)) * np.float32(k)
    return np.ascontiguousarray(out * np.float32(gain), dtype=np.float32)


def gradient_dome(
    zenith: ArrayLike, horizon: ArrayLike, ne: int = DOME_N_ELEV, ng: int = DOME_N_GAMMA
) -> np.ndarray:
    """A dome table with the plain horizon-to-zenith gradient ``mix(h, z, sqrt(sin e))`` (the
    old sky's law, for inputs that carry only a zenith and a horizon colour)."""
    v = np.sqrt(np.sin(dome_view_elevation(np.linspace(0.0, 1.0, ne))))[:, None, None]
    z, h = np.asarray(zenith, np.float32), np.asarray(horizon, np.float32)
    return np.ascontiguousarray(np.broadcast_to(h + (z - h) * v, (ne, ng, 3)), np.float32)
