"""The numpy oracle of ``shaders/sky.glsl``: the sky seen along view rays, the sun disc and
glow, the moon disc (the reference the GL tests compare to)."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from .dome import sky_fog_beta

SUN_DISC_COS = (0.99996, 0.99999)  # smoothstep edges of the sun disc (cos of the angle)
SUN_DISC_GAIN = 20.0
SUN_GLOW_POWER, SUN_GLOW_GAIN = 400.0, 0.25


def _bilinear_clamped(table: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """GL_LINEAR sampling of an (H, W, 3) texture at node coordinates u, v in [0, 1]
    (u = 0 / 1 on the first / last texel centre), clamped to the edge."""
    h, w = table.shape[:2]
    x = np.clip(u, 0.0, 1.0) * (w - 1)
    y = np.clip(v, 0.0, 1.0) * (h - 1)
    x0 = np.clip(np.floor(x).astype(int), 0, w - 2)
    y0 = np.clip(np.floor(y).astype(int), 0, h - 2)
    fx, fy = (x - x0)[..., None], (y - y0)[..., None]
    t = table.astype(np.float64)
    out: np.ndarray = (
        t[y0, x0] * (1 - fx) * (1 - fy)
        + t[y0, x0 + 1] * fx * (1 - fy)
        + t[y0 + 1, x0] * (1 - fx) * fy
        + t[y0 + 1, x0 + 1] * fx * fy
    )
    return out


def sky_colour(
    dirs: np.ndarray,
    eye: np.ndarray,
    table: np.ndarray,
    *,
    sun_dir: ArrayLike,
    sun_colour: ArrayLike,
    ground: ArrayLike,
    fog_beta: float,
    fog_colour: ArrayLike,
    fog_top_m: float,
    moon_dir: ArrayLike | None = None,
    moon_colour: ArrayLike | None = None,
    moon_phase: float = 0.0,
) -> np.ndarray:
    """The numpy oracle of ``shaders/sky.glsl``: linear colour (..., 3) seen along unit view
    vectors ``dirs`` from ``eye`` (world, y up), before the sRGB encode.

    Sky from the frame's dome table at (angle to the sun, view elevation); below the horizon
    the horizon colour fading to ``ground``; the sun disc and its glow; then the haze along
    the view ray (:func:`simplugin.weather.fog_transmittance` with an unbounded path and
    the extinction of :func:`sky_fog_beta`).
    """
    from ..weather import SKY_RAY_M, fog_transmittance

    d = np.asarray(dirs, np.float64)
    up = d[..., 1]
    sd = np.asarray(sun_dir, np.float64)
    c = np.clip(d @ sd, -1.0, 1.0)
    u = np.sqrt(np.sqrt(np.maximum(0.5 - 0.5 * c, 0.0)))
    v = np.sqrt(np.arcsin(np.clip(up, 0.0, 1.0)) / (math.pi / 2))
    col = _bilinear_clamped(table, u, v)
    below = up < 0.0
    g = np.clip(-up * 8.0, 0.0, 1.0)[..., None]
    col = np.where(below[..., None], col * (1 - g) + np.asarray(ground) * g, col)
    x = np.clip((c - SUN_DISC_COS[0]) / (SUN_DISC_COS[1] - SUN_DISC_COS[0]), 0.0, 1.0)
    disc = x * x * (3 - 2 * x)
    glow = np.maximum(c, 0.0) ** SUN_GLOW_POWER * SUN_GLOW_GAIN
    add = (disc * SUN_DISC_GAIN + glow)[..., None] * np.asarray(sun_colour)
    col = col + np.where(below[..., None], 0.0, add)
    if moon_dir is not None and moon_colour is not None:
        col = col + np.where(
            below[..., None], 0.0, moon_disc(d, moon_dir, moon_phase, sun_dir) * moon_colour
        )
    beta = sky_fog_beta(fog_beta)
    t = fog_transmittance(eye, np.asarray(eye) + d * SKY_RAY_M, beta, fog_top_m)[..., None]
    return np.asarray(np.asarray(fog_colour) * (1 - t) + col * t)


MOON_DISC_COS = (0.99998806, 0.99999123)  # smoothstep edges: cos(0.28 deg), cos(0.24 deg)


def moon_disc(dirs: ArrayLike, moon_dir: ArrayLike, phase: float, sun_dir: ArrayLike) -> np.ndarray:
    """Lit part of the moon disc (0..1) along ``dirs``: the disc, lit on the sun's side.

    ``phase`` is the illuminated fraction k in [0, 1]. A point on the disc at offset ``q``
    from the centre (in the disc's tangent plane, unit radius) is lit when its component
    along the direction to the sun, ``s``, exceeds ``-(2k - 1) * sqrt(1 - t^2)`` with ``t``
    the component across (the terminator is an ellipse).
    """
    d = np.asarray(dirs, np.float64)
    m = np.asarray(moon_dir, np.float64)
    c = d @ m
    x = np.clip((c - MOON_DISC_COS[0]) / (MOON_DISC_COS[1] - MOON_DISC_COS[0]), 0.0, 1.0)
    disc = np.where(c > MOON_DISC_COS[0], x * x * (3 - 2 * x), 0.0)
    towards, across = moon_frame(m, sun_dir)
    r = 0.0048869  # sin(0.28 deg), as in the shader
    s = (d @ towards) / r
    t = (d @ across) / r
    lit = s > -(2.0 * phase - 1.0) * np.sqrt(np.maximum(1.0 - t * t, 0.0))
    out: np.ndarray = (disc * lit)[..., None]
    return out


def moon_frame(moon_dir: ArrayLike, sun_dir: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Unit vectors in the moon disc's plane: towards the sun, and across."""
    m = np.asarray(moon_dir, np.float64)
    sd = np.asarray(sun_dir, np.float64)
    towards = sd - m * (sd @ m)
    nt = np.linalg.norm(towards)
    if nt < 1e-9:  # sun behind or in front of the moon: any direction in the plane
        towards = np.cross(m, [0.0, 0.0, 1.0] if abs(m[2]) < 0.9 else [1.0, 0.0, 0.0])
        nt = np.linalg.norm(towards)
    towards = towards / nt
    return towards, np.cross(m, towards)
