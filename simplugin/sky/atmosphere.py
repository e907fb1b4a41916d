"""The clear atmosphere of the sky model: its parameters, air/aerosol/ozone densities,
scattering and phase functions, and the transmittance table (see :mod:`simplugin.sky`)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

LUMA = np.array([0.2126, 0.7152, 0.0722])  # linear sRGB (Rec. 709) luminance weights
R_GROUND = 6360e3
R_TOP = 6420e3
WAVELENGTHS_NM = (680.0, 550.0, 440.0)
SUN_SEMIDIAMETER_DEG = 0.2667  # the disc's angular radius (simplugin.sun uses it too)


def luminance(rgb: np.ndarray) -> np.ndarray:
    """Luminance of linear RGB along the last axis."""
    out: np.ndarray = np.asarray(rgb, dtype=np.float64) @ LUMA
    return out


def _bilinear(table: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Bilinear lookup of ``table`` (NX, NY, C) at fractional indices ``x``, ``y`` (clamped)."""
    nx, ny = table.shape[:2]
    i0 = np.clip(np.floor(x).astype(int), 0, nx - 2)
    j0 = np.clip(np.floor(y).astype(int), 0, ny - 2)
    fi = (x - i0)[..., None]
    fj = (y - j0)[..., None]
    out: np.ndarray = (
        table[i0, j0] * (1 - fi) * (1 - fj)
        + table[i0 + 1, j0] * fi * (1 - fj)
        + table[i0, j0 + 1] * (1 - fi) * fj
        + table[i0 + 1, j0 + 1] * fi * fj
    )
    return out


@dataclass(frozen=True)
class SkyParams:
    """Atmosphere of the clear sky (defaults: see :mod:`simplugin.sky`)."""

    rayleigh_scattering: tuple[float, float, float] = (5.802e-6, 13.558e-6, 33.1e-6)
    rayleigh_height_m: float = 8000.0
    aerosol_od_550: float = 0.06
    angstrom: float = 1.3
    aerosol_height_m: float = 1200.0
    aerosol_ssa: float = 0.9
    aerosol_g: float = 0.7
    ozone_absorption: tuple[float, float, float] = (0.650e-6, 1.881e-6, 0.085e-6)
    ground_albedo: float = 0.15
    white_elevation_deg: float = 60.0

    def aerosol_extinction(self) -> np.ndarray:
        lam = np.array(WAVELENGTHS_NM)
        tau = self.aerosol_od_550 * (lam / 550.0) ** (-self.angstrom)
        return np.asarray(tau / self.aerosol_height_m)  # per metre at the ground


# --------------------------------------------------------------------------- densities


def _densities(r: np.ndarray, p: SkyParams) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    h = np.maximum(r - R_GROUND, 0.0)
    d_r = np.exp(-h / p.rayleigh_height_m)
    d_m = np.exp(-h / p.aerosol_height_m)
    d_o = np.maximum(0.0, 1.0 - np.abs(h - 25e3) / 15e3)
    return d_r, d_m, d_o


def _extinction(r: np.ndarray, p: SkyParams) -> np.ndarray:
    """(..., 3) extinction coefficient per metre at radius r."""
    d_r, d_m, d_o = _densities(r, p)
    br = np.array(p.rayleigh_scattering)
    bm = p.aerosol_extinction()
    bo = np.array(p.ozone_absorption)
    out: np.ndarray = d_r[..., None] * br + d_m[..., None] * bm + d_o[..., None] * bo
    return out


def _scattering(r: np.ndarray, p: SkyParams) -> tuple[np.ndarray, np.ndarray]:
    """Rayleigh and aerosol scattering coefficients (..., 3) at radius r."""
    d_r, d_m, _ = _densities(r, p)
    sr = d_r[..., None] * np.array(p.rayleigh_scattering)
    sm = d_m[..., None] * (p.aerosol_extinction() * p.aerosol_ssa)
    return sr, sm


def _phase_rayleigh(c: np.ndarray) -> np.ndarray:
    out: np.ndarray = 3.0 / (16.0 * math.pi) * (1.0 + c * c)
    return out


def _phase_mie(c: np.ndarray, g: float) -> np.ndarray:
    k = 3.0 / (8.0 * math.pi) * (1.0 - g * g) / (2.0 + g * g)
    out: np.ndarray = k * (1.0 + c * c) / np.power(1.0 + g * g - 2.0 * g * c, 1.5)
    return out


def _dist_top(r: np.ndarray | float, mu: np.ndarray) -> np.ndarray:
    out: np.ndarray = -r * mu + np.sqrt(np.maximum(r * r * (mu * mu - 1.0) + R_TOP * R_TOP, 0.0))
    return out


def _mu_horizon(r: np.ndarray) -> np.ndarray:
    out: np.ndarray = -np.sqrt(np.maximum(1.0 - (R_GROUND / r) ** 2, 0.0))
    return out


# --------------------------------------------------------------------------- transmittance


class _Transmittance:
    """Optical depth to the top of the atmosphere, table over (altitude, zenith angle).

    Rays that would hit the ground use the grazing ray instead; the caller multiplies
    by the visible part of the sun disc (:meth:`sun`).
    """

    NR, NA, NS = 48, 541, 64

    def __init__(self, p: SkyParams) -> None:
        self.p = p
        x = np.linspace(0.0, 1.0, self.NR)
        self.h = (R_TOP - R_GROUND) * x * x
        self.ang = np.linspace(0.0, math.pi, self.NA)  # zenith angle of the ray
        r = (R_GROUND + self.h)[:, None] * np.ones((1, self.NA))
        mu = np.cos(self.ang)[None, :] * np.ones((self.NR, 1))
        mu = np.maximum(mu, _mu_horizon(r) + 1e-9)
        self.tau = self._optical_depth(r, mu)  # (NR, NA, 3)

    def _optical_depth(self, r: np.ndarray, mu: np.ndarray) -> np.ndarray:
        """Integrate extinction from (r, mu) to the top; dense near the perigee/start."""
        p = self.p
        length = _dist_top(r, mu)
        tp = np.clip(-r * mu, 0.0, length)  # distance to the perigee (0 if rising)
        u = (np.arange(self.NS) + 0.5) / self.NS
        tau = np.zeros(r.shape + (3,))
        # start -> perigee (dense at the perigee), perigee -> top (dense at the perigee)
        for t0, t1, dense_at_start in ((np.zeros_like(tp), tp, False), (tp, length, True)):
            seg = t1 - t0
            if dense_at_start:
                w, dw = u * u, 2.0 * u / self.NS
            else:
                w, dw = 1.0 - (1.0 - u) ** 2, 2.0 * (1.0 - u) / self.NS
            t = t0[..., None] + seg[..., None] * w
            rr = np.sqrt(r[..., None] ** 2 + t * t + 2.0 * r[..., None] * mu[..., None] * t)
            ext = _extinction(rr, p)
            tau += np.sum(ext * (seg[..., None] * dw)[..., None], axis=-2)
        return tau

    def depth(self, r: Any, mu: Any) -> np.ndarray:
        """Optical depth (..., 3) by bilinear lookup."""
        r = np.asarray(r, dtype=np.float64)
        mu = np.asarray(mu, dtype=np.float64)
        nr, na = self.tau.shape[:2]
        xh = np.sqrt(np.clip((r - R_GROUND) / (R_TOP - R_GROUND), 0.0, 1.0)) * (nr - 1)
        mh = _mu_horizon(np.maximum(r, R_GROUND))
        xa = np.arccos(np.clip(np.maximum(mu, mh), -1.0, 1.0)) / math.pi * (na - 1)
        return _bilinear(self.tau, xh, xa)

    def sun(self, r: Any, mu_s: Any) -> np.ndarray:
        """Transmittance of sunlight to (r, mu_s), times the visible part of the disc."""
        r = np.asarray(r, dtype=np.float64)
        mh = _mu_horizon(np.maximum(r, R_GROUND))
        above = np.arcsin(np.clip(mu_s, -1, 1)) - np.arcsin(np.clip(mh, -1, 1))
        sd = math.radians(0.2667)
        x = np.clip((above + sd) / (2 * sd), 0.0, 1.0)
        vis = x * x * (3.0 - 2.0 * x)
        out: np.ndarray = np.exp(-self.depth(r, mu_s)) * vis[..., None]
        return out


def _fibonacci_sphere(n: int) -> np.ndarray:
    i = np.arange(n) + 0.5
    z = 1.0 - 2.0 * i / n
    phi = math.pi * (1.0 + 5**0.5) * i
    s = np.sqrt(1.0 - z * z)
    return np.stack([s * np.cos(phi), z, s * np.sin(phi)], axis=-1)  # y is up
