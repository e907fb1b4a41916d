"""The numpy oracle of the paper's lighting: Eq. 5 (Blinn-Phong with an ambient
texture) and Eq. 6 (the piecewise-linear day/night blend).

This is the reference the GL tests compare read-back pixels against, so it follows
the shader (``shaders/scene.glsl``) step by step, with the same inputs and the same
colour handling: albedo and night colour are *linear* (decoded from sRGB), the
blend is done in linear light, and the result is encoded to sRGB once.

Eq. 5, per fragment::

    dayDiff = ka*Ipa*albedo + kd*Ipd*max(L.N, 0)*albedo + ks*Ips*max(N.H, 0)^n,
    H = normalize(L + V)

Eq. 6, with ``t`` the local time of day in seconds and keyframes
``t2 <= t4 <= t6 <= t7 <= t2 + 86400`` (see :func:`day_weight`)::

    t <  t2 or t >= t7 : nightTex
    t2 <= t < t4       : nightTex*(t4-t)/(t4-t2) + dayDiff*(t-t2)/(t4-t2)
    t4 <= t < t6       : dayDiff
    t6 <= t < t7       : nightTex*(t-t6)/(t7-t6) + dayDiff*(t7-t)/(t7-t6)
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .colour import linear_to_srgb
from .timeofday import SECONDS_PER_DAY as DAY_S


def day_weight(t: ArrayLike, t2: float, t4: float, t6: float, t7: float) -> NDArray[np.float64]:
    """Weight of the lit day colour in Eq. 6 (0 = night texture only, 1 = day only).

    ``t`` (scalar or array) is folded into ``[t2, t2 + 86400)`` so the function is
    periodic and continuous across midnight. Polar day is ``t4 == t2`` and
    ``t6 == t7 == t2 + 86400``; polar night is all four equal.
    """
    if not (t2 <= t4 <= t6 <= t7 <= t2 + DAY_S):
        raise ValueError(f"keyframes must satisfy t2<=t4<=t6<=t7<=t2+86400, got {t2, t4, t6, t7}")
    t = np.asarray(t, dtype=np.float64)
    tt = t2 + np.mod(t - t2, DAY_S)
    w = np.zeros_like(tt)
    dawn = tt < t4
    if t4 > t2:
        w = np.where(dawn, (tt - t2) / (t4 - t2), w)
    day = (tt >= t4) & (tt < t6)
    w = np.where(day, 1.0, w)
    dusk = (tt >= t6) & (tt < t7)
    if t7 > t6:
        w = np.where(dusk, (t7 - tt) / (t7 - t6), w)
    return w


def day_weight_at(t: float, keyframes: tuple[float, float, float, float]) -> float:
    """:func:`day_weight` of one time in plain floats (the renderer needs it every frame, where
    numpy's per-call cost on a scalar is ten times the arithmetic); the keyframes unchecked."""
    t2, t4, t6, t7 = (float(k) for k in keyframes)
    tt = t2 + (float(t) - t2) % DAY_S
    if tt < t4:
        return (tt - t2) / (t4 - t2)
    if tt < t6:
        return 1.0
    if tt < t7:
        return (t7 - tt) / (t7 - t6)
    return 0.0


def sample_ambient(
    rows: NDArray[Any], t_local_s: ArrayLike, row: int | slice
) -> NDArray[np.float64]:
    """Linear interpolation of the ambient texture in time, wrapping across midnight.

    ``rows`` is ``(n_weather, N, 3)`` linear RGB; column ``j`` holds the value at
    ``(j + 0.5) * 86400 / N`` seconds. Matches the shader's two ``texelFetch``. ``row`` a
    slice: those rows at once, (rows, 3) for one time.
    """
    n = rows.shape[1]
    x = np.asarray(t_local_s, dtype=np.float64) / DAY_S * n - 0.5
    i0 = np.floor(x)
    f = (x - i0)[..., None]
    i0 = np.mod(i0.astype(np.int64), n)
    i1 = np.mod(i0 + 1, n)
    out: NDArray[np.float64] = rows[row, i0] * (1.0 - f) + rows[row, i1] * f
    return out


def ambient_at(
    rows: NDArray[Any], t_local_s: ArrayLike, row_a: int, row_b: int, mix: float, gain: float = 1.0
) -> np.ndarray:
    """Ambient colour with the weather cross-fade, mix(row_a, row_b, mix), times the
    weather exposure gain (``LightingInputs.ambient_gain``)."""
    a = sample_ambient(rows, t_local_s, row_a)
    b = sample_ambient(rows, t_local_s, row_b)
    return (a * (1.0 - mix) + b * mix) * gain


def _normalize(v: ArrayLike) -> NDArray[np.float64]:
    a = np.asarray(v, dtype=np.float64)
    out: NDArray[np.float64] = a / np.linalg.norm(a, axis=-1, keepdims=True)
    return out


def day_diff(
    albedo: ArrayLike,
    normal: ArrayLike,
    view_dir: ArrayLike,
    sun_dir: ArrayLike,
    ipa: ArrayLike,
    ipd: ArrayLike,
    ips: ArrayLike,
    ka: ArrayLike,
    kd: ArrayLike,
    ks: ArrayLike,
    n: ArrayLike,
) -> NDArray[np.float64]:
    """Eq. 5. All colours linear; ``normal``, ``view_dir`` (towards the eye) and
    ``sun_dir`` (towards the sun) are broadcastable ``(..., 3)`` vectors."""
    N = _normalize(normal)
    V = _normalize(view_dir)
    L = _normalize(np.broadcast_to(sun_dir, N.shape))
    H = _normalize(L + V)
    ndotl = np.maximum(np.sum(L * N, axis=-1, keepdims=True), 0.0)
    ndoth = np.maximum(np.sum(N * H, axis=-1, keepdims=True), 0.0)
    albedo = np.asarray(albedo, dtype=np.float64)
    lit: NDArray[np.float64] = (
        ka * np.asarray(ipa) * albedo
        + kd * np.asarray(ipd) * ndotl * albedo
        + ks * np.asarray(ips) * ndoth**n
    )
    return lit


def shade(
    albedo: ArrayLike,
    night: ArrayLike,
    normal: ArrayLike,
    view_dir: ArrayLike,
    *,
    t_local_s: ArrayLike,
    keyframes: tuple[float, float, float, float],
    sun_dir: ArrayLike,
    ipa: ArrayLike,
    ipd: ArrayLike,
    ips: ArrayLike,
    ka: ArrayLike = 1.0,
    kd: ArrayLike = 1.0,
    ks: ArrayLike = 0.1,
    n: ArrayLike = 32.0,
    fog_factor: ArrayLike = 1.0,
    fog_colour: ArrayLike = (0.0, 0.0, 0.0),
    moon_ambient: ArrayLike = (0.0, 0.0, 0.0),
    moon_albedo: ArrayLike | None = None,
) -> NDArray[np.float64]:
    """Full per-fragment colour, sRGB-encoded in [0, 1]: Eq. 5, Eq. 6, then fog.

    ``albedo`` and ``night`` are linear; ``moon_ambient`` is the moonlight the night term adds
    on ``ka * moon_albedo`` (the material's mean albedo, simplugin.moon.mean_albedo; default
    ``albedo``; zero light on a moonless night). ``fog_factor`` is the transmittance
    ``exp(-beta * distance)`` (1 = no fog); ``fog_colour`` is linear.
    """
    lit = day_diff(albedo, normal, view_dir, sun_dir, ipa, ipd, ips, ka, kd, ks, n)
    w = np.asarray(day_weight(t_local_s, *keyframes))[..., None]
    moon_rho = np.asarray(albedo if moon_albedo is None else moon_albedo, dtype=np.float64)
    moonlit = np.asarray(moon_ambient) * np.asarray(ka, dtype=np.float64) * moon_rho
    dark = np.asarray(night, dtype=np.float64) + moonlit
    colour = dark * (1.0 - w) + lit * w
    f = np.asarray(fog_factor, dtype=np.float64)
    if f.ndim:
        f = f[..., None]
    colour = np.asarray(fog_colour, dtype=np.float64) * (1.0 - f) + colour * f
    return linear_to_srgb(colour)
