"""The sky model: single scattering ray-marched, Hillaire's multiple scattering, baked into
a :class:`~simplugin.sky.lut.SkyLUT`; :func:`default_lut` (the committed asset, else baked)."""

from __future__ import annotations

import logging
import math
import time
from functools import lru_cache

import numpy as np

from .atmosphere import (
    R_GROUND,
    R_TOP,
    SkyParams,
    _bilinear,
    _dist_top,
    _extinction,
    _fibonacci_sphere,
    _phase_mie,
    _phase_rayleigh,
    _scattering,
    _Transmittance,
    luminance,
)
from .lut import DEFAULT_LUT_ASSET, SkyLUT, _params_json, default_elevations

log = logging.getLogger(__name__)


class SkyModel:
    """Computes a :class:`SkyLUT` for :class:`SkyParams` (see :mod:`simplugin.sky`)."""

    N_MU, N_PHI, N_STEPS = 16, 16, 48
    MS_R, MS_MU, MS_DIRS, MS_STEPS = 16, 96, 64, 32

    def __init__(self, params: SkyParams | None = None) -> None:
        self.p = params or SkyParams()
        self.tr = _Transmittance(self.p)
        self._ms = self._multiple_scattering_table()

    # ---- multiple scattering (Hillaire 2020) ----
    def _multiple_scattering_table(self) -> np.ndarray:
        p, tr = self.p, self.tr
        x = np.linspace(0.0, 1.0, self.MS_R)
        self.ms_h = (R_TOP - R_GROUND - 1.0) * x * x
        self.ms_mu = np.linspace(-1.0, 1.0, self.MS_MU)
        dirs = _fibonacci_sphere(self.MS_DIRS)  # (D, 3)
        r0 = R_GROUND + self.ms_h  # (R,)
        # geometry: point at (0, r0, 0); sun at (sqrt(1-mu^2), mu, 0)
        mu_s = self.ms_mu
        sun = np.stack([np.sqrt(1 - mu_s**2), mu_s, np.zeros_like(mu_s)], -1)  # (S,3)
        vy = dirs[:, 1]  # cos zenith of each direction
        rr = r0[:, None]  # (R,1)
        # distance to ground or top for each (R, D)
        disc = rr**2 * (vy[None, :] ** 2 - 1.0) + R_GROUND**2
        hits = (vy[None, :] < 0) & (disc >= 0)
        t_ground = -rr * vy[None, :] - np.sqrt(np.maximum(disc, 0.0))
        t_end = np.where(hits, t_ground, _dist_top(rr, vy[None, :]))  # (R, D)
        u = (np.arange(self.MS_STEPS) + 0.5) / self.MS_STEPS
        t = t_end[..., None] * u  # (R, D, K) uniform
        dt = t_end / self.MS_STEPS  # (R, D)
        # sample positions
        px = t * dirs[None, :, 0, None]
        py = rr[..., None] + t * vy[None, :, None]
        pz = t * dirs[None, :, 2, None]
        rp = np.sqrt(px * px + py * py + pz * pz)  # (R, D, K)
        ext = _extinction(rp, p)  # (R, D, K, 3)
        tau = np.cumsum(ext * dt[..., None, None], axis=2) - 0.5 * ext * dt[..., None, None]
        t_view = np.exp(-tau)
        sr, sm = _scattering(rp, p)
        s_tot = sr + sm
        # f_ms: integral of scattering-weighted transmittance over the sphere, isotropic
        f_ms = np.sum(s_tot * t_view * dt[..., None, None], axis=2).mean(axis=1)  # (R,3)
        # second order, for each sun direction (isotropic phase p_u)
        p_u = 1.0 / (4.0 * math.pi)
        gx, gy, gz = px[..., -1], py[..., -1], pz[..., -1]
        gr = np.sqrt(gx**2 + gy**2 + gz**2)
        t_end_v = np.exp(-(tau[:, :, -1] + 0.5 * ext[:, :, -1] * dt[..., None]))  # (R,D,3)
        w_single = s_tot * t_view * p_u * dt[..., None, None]  # (R, D, K, 3)
        l2 = np.zeros((len(r0), len(mu_s), 3))
        for k, sv in enumerate(sun):
            mu_pt = (px * sv[0] + py * sv[1]) / rp  # (R, D, K)
            l_single = np.sum(w_single * tr.sun(rp, mu_pt), axis=2)  # (R, D, 3)
            mu_g = (gx * sv[0] + gy * sv[1]) / gr
            e_g = tr.sun(np.full_like(mu_g, R_GROUND), mu_g) * np.maximum(mu_g, 0.0)[..., None]
            l_ground = np.where(hits[..., None], t_end_v * e_g * p.ground_albedo / math.pi, 0.0)
            l2[:, k] = np.mean(l_single + l_ground, axis=1)  # mean over the sphere = * p_u
        psi: np.ndarray = l2 / (1.0 - f_ms[:, None, :])
        return psi  # (R, S, 3)

    def _psi(self, r: np.ndarray, mu_s: np.ndarray) -> np.ndarray:
        xh = np.sqrt(np.clip((r - R_GROUND) / (R_TOP - R_GROUND - 1.0), 0, 1)) * (self.MS_R - 1)
        xm = (np.clip(mu_s, -1, 1) + 1.0) / 2.0 * (self.MS_MU - 1)
        return _bilinear(self._ms, xh, xm)

    # ---- sky radiance from the ground ----
    def radiance(self, elevation_deg: np.ndarray, view: np.ndarray) -> np.ndarray:
        """Native-unit radiance (E, V, 3) for sun elevations (E,) and views (V, 3).

        View vectors are in a frame with +y up and the sun in the x-y plane (+x).
        """
        p, tr = self.p, self.tr
        e = np.radians(np.asarray(elevation_deg, dtype=np.float64))
        sun = np.stack([np.cos(e), np.sin(e), np.zeros_like(e)], -1)  # (E, 3)
        vy = view[:, 1]
        length = _dist_top(R_GROUND + 1.0, vy)  # (V,)
        u = (np.arange(self.N_STEPS) + 0.5) / self.N_STEPS
        t = length[:, None] * u * u  # (V, K) dense near the ground
        dt = length[:, None] * 2.0 * u / self.N_STEPS
        py = R_GROUND + 1.0 + t * vy[:, None]
        px = t * view[:, 0, None]
        pz = t * view[:, 2, None]
        rp = np.sqrt(px * px + py * py + pz * pz)
        ext = _extinction(rp, p)
        tau = np.cumsum(ext * dt[..., None], axis=1) - 0.5 * ext * dt[..., None]
        t_view = np.exp(-tau)  # (V, K, 3)
        sr, sm = _scattering(rp, p)
        out = np.zeros((len(e), len(view), 3))
        for i in range(len(e)):
            s = sun[i]
            cos_th = view @ s  # (V,)
            mu_s = (px * s[0] + py * s[1]) / rp  # (V, K)
            ts = tr.sun(rp, mu_s)
            single = (
                sr * _phase_rayleigh(cos_th)[:, None, None]
                + sm * _phase_mie(cos_th, p.aerosol_g)[:, None, None]
            ) * ts
            multi = (sr + sm) * self._psi(rp, mu_s)
            out[i] = np.sum(t_view * (single + multi) * dt[..., None], axis=1)
        return out

    def compute(self, elevations: np.ndarray | None = None) -> SkyLUT:
        t0 = time.perf_counter()
        el = default_elevations() if elevations is None else np.asarray(elevations, float)
        wref = self.p.white_elevation_deg
        el_all = np.append(el, wref)
        # hemisphere quadrature: Gauss-Legendre in mu = cos(zenith) on (0, 1), phi on (0, pi)
        gx, gw = np.polynomial.legendre.leggauss(self.N_MU)
        mu = 0.5 * (gx + 1.0)
        wmu = 0.5 * gw
        phi = (np.arange(self.N_PHI) + 0.5) / self.N_PHI * math.pi
        wphi = math.pi / self.N_PHI * 2.0  # symmetric about the sun's vertical
        mm, pp = np.meshgrid(mu, phi, indexing="ij")
        sm_ = np.sqrt(1 - mm * mm)
        views = np.stack([sm_ * np.cos(pp), mm, sm_ * np.sin(pp)], -1).reshape(-1, 3)
        weights = (wmu[:, None] * mm * wphi).reshape(-1)  # cos-weighted: irradiance
        wmean = (wmu[:, None] * np.ones_like(mm) * wphi).reshape(-1) / (2.0 * math.pi)
        # zenith and horizon (3 deg) views
        hz = math.radians(3.0)
        hphi = (np.arange(24) + 0.5) / 24 * math.pi
        hviews = np.stack(
            [math.cos(hz) * np.cos(hphi), np.full(24, math.sin(hz)), math.cos(hz) * np.sin(hphi)],
            -1,
        )
        allv = np.concatenate([views, hviews, [[0.0, 1.0, 0.0]]])
        rad = self.radiance(el_all, allv)  # (E, V, 3)
        nv = len(views)
        sky_e = np.einsum("evc,v->ec", rad[:, :nv], weights)
        sky_mean = np.einsum("evc,v->ec", rad[:, :nv], wmean) * math.pi
        horizon = rad[:, nv : nv + 24].mean(axis=1) * math.pi
        zenith = rad[:, -1] * math.pi
        mu_sun = np.sin(np.radians(el_all))
        direct_n = np.exp(-self.tr.depth(np.full_like(mu_sun, R_GROUND), mu_sun))
        # white balance: global horizontal at the reference elevation is neutral
        glob = sky_e[-1] + direct_n[-1] * mu_sun[-1]
        wb = luminance(glob) / glob
        norm = 1.0 / luminance(np.exp(-self.tr.depth(R_GROUND, 1.0)) * wb)
        k = wb * norm
        lut = SkyLUT(
            elevation_deg=el,
            direct_normal_rgb=(direct_n[:-1] * k),
            sky_irradiance=(sky_e[:-1] * k),
            zenith=zenith[:-1] * k,
            horizon=horizon[:-1] * k,
            sky_mean=sky_mean[:-1] * k,
            params=_params_json(self.p),
        )
        lut.seconds = time.perf_counter() - t0
        log.info("sky table: %d elevations in %.2f s", len(el), lut.seconds)
        return lut


@lru_cache(maxsize=1)
def default_lut() -> SkyLUT:
    """The sky table for the default :class:`SkyParams`: the committed asset, else baked.

    Loading the asset takes milliseconds; baking takes a few seconds (logged).
    """
    from ..paths import asset_path

    try:
        path = asset_path(DEFAULT_LUT_ASSET)
    except FileNotFoundError:
        path = None
    if path is not None and path.is_file():
        lut = SkyLUT.load(path)
        if lut.params == _params_json(SkyParams()):
            return lut
        log.warning("%s was made with other sky parameters; baking afresh", path)
    return SkyModel().compute()
