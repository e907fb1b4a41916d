"""A clear-sky model: sky colour and sky light on the ground versus sun elevation.

Physics (numpy, vectorised; one bake of the elevation table takes a few seconds):

* A spherical Earth (radius 6360 km) with a 60 km atmosphere of air (Rayleigh,
  scale height 8 km), aerosol (Mie, scale height 1.2 km, Cornette-Shanks phase with
  g = 0.7, single-scattering albedo 0.9, Angstrom exponent 1.3) and ozone (absorption
  only, a tent 10-40 km). Rayleigh and ozone coefficients are Bruneton's (2017) at
  680/550/440 nm for R/G/B; the aerosol optical depth at 550 nm defaults to 0.06
  (a clean day; chosen so the sky's share of the light follows LIGHTING.md section 4
  from 10 deg up, see docs/lighting.md).
* Single scattering is ray-marched along view rays with the sun's transmittance taken
  from a precomputed transmittance table; the Earth's shadow is exact, so the upper
  sky stays lit through twilight.
* Multiple scattering uses Hillaire's (2020) isotropic approximation: a table
  Psi_ms(altitude, sun zenith) of second-order light times 1 / (1 - f_ms), including
  light reflected by the ground (albedo 0.15). This is what keeps twilight bright and
  desaturated enough (single scattering alone is 1.7x too dark at -6 deg, 3.5x at -8 deg,
  with an almost pure red sunset horizon; LIGHTING.md section 4), and it holds for sun
  elevations down to -18 deg and below.

Outputs per sun elevation (:class:`SkyLUT`): the direct normal beam, the sky (diffuse)
irradiance on a horizontal ground, the zenith radiance and the horizon radiance
(view 3 deg above the horizon, averaged over azimuth). Units and colour:

* The RGB of the model is white-balanced so that the clear-sky *global* horizontal
  light (sun plus sky) with the sun at 60 deg is neutral (an eye or camera adapted to
  daylight: this is why noon is white, not sky blue), and scaled so that the direct
  beam with the sun at the zenith has luminance 1.0. ``sun.sun_light`` and the ambient
  table use these units, so ``kd * Ipd`` and ``ka * Ipa`` add up on the same scale.
* Radiances are given as ``pi * L`` ("display units": a white Lambertian surface lit
  by irradiance E shows E), so a sky colour can be drawn next to a lit ground.

The package: ``atmosphere`` (parameters, densities, transmittance), ``lut`` (:class:`SkyLUT`),
``model`` (:class:`SkyModel`, :func:`default_lut`), ``dome`` (:class:`SkyDome`, the frame's
weather dome), ``oracle`` (:func:`sky_colour`, the numpy reference of ``shaders/sky.glsl``).
"""

from __future__ import annotations

from .atmosphere import (
    LUMA,
    R_GROUND,
    R_TOP,
    SUN_SEMIDIAMETER_DEG,
    WAVELENGTHS_NM,
    SkyParams,
    luminance,
)
from .dome import (
    CIE_OVERCAST_ZENITH_RATIO,
    DEFAULT_DOME_ASSET,
    DOME_N_ELEV,
    DOME_N_GAMMA,
    DOME_SUN_ELEVATIONS,
    SkyDome,
    air_extinction_550,
    bake_dome,
    default_dome,
    dome_direction,
    dome_directions,
    dome_gamma,
    dome_view_elevation,
    gradient_dome,
    sky_fog_beta,
    weather_dome,
)
from .lut import DEFAULT_LUT_ASSET, SkyLUT, default_elevations
from .model import SkyModel, default_lut
from .oracle import (
    MOON_DISC_COS,
    SUN_DISC_COS,
    SUN_DISC_GAIN,
    SUN_GLOW_GAIN,
    SUN_GLOW_POWER,
    moon_disc,
    moon_frame,
    sky_colour,
)

__all__ = [
    "CIE_OVERCAST_ZENITH_RATIO",
    "DEFAULT_DOME_ASSET",
    "DEFAULT_LUT_ASSET",
    "DOME_N_ELEV",
    "DOME_N_GAMMA",
    "DOME_SUN_ELEVATIONS",
    "LUMA",
    "MOON_DISC_COS",
    "R_GROUND",
    "R_TOP",
    "SUN_DISC_COS",
    "SUN_DISC_GAIN",
    "SUN_GLOW_GAIN",
    "SUN_GLOW_POWER",
    "SUN_SEMIDIAMETER_DEG",
    "SkyDome",
    "SkyLUT",
    "SkyModel",
    "SkyParams",
    "WAVELENGTHS_NM",
    "air_extinction_550",
    "bake_dome",
    "default_dome",
    "default_elevations",
    "default_lut",
    "dome_direction",
    "dome_directions",
    "dome_gamma",
    "dome_view_elevation",
    "gradient_dome",
    "luminance",
    "moon_disc",
    "moon_frame",
    "sky_colour",
    "sky_fog_beta",
    "weather_dome",
]
