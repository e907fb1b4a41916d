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
"""

from __future__ import annotations

import json
import logging
import math
import time
from dataclasses import asdict, dataclass, field
from functools import lru_cache
from pathlib import Path

import numpy as np

log = logging.getLogger(__name__)

LUMA = np.array([0.2126, 0.7152, 0.0722])  # linear sRGB (Rec. 709) luminance weights
R_GROUND = 6360e3
R_TOP = 6420e3
WAVELENGTHS_NM = (680.0, 550.0, 440.0)
SUN_SEMIDIAMETER_DEG = 0.2667  # the disc's angular radius (simplugin.sun uses it too)


def luminance(rgb: np.ndarray) -> np.ndarray:
    """Luminance of linear RGB along the last axis."""
    return np.asarray(rgb, dtype=np.float64) @ LUMA


def _bilinear(table: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Bilinear lookup of ``table`` (NX, NY, C) at fractional indices ``x``, ``y`` (clamped)."""
    nx, ny = table.shape[:2]
    i0 = np.clip(np.floor(x).astype(int), 0, nx - 2)
    j0 = np.clip(np.floor(y).astype(int), 0, ny - 2)
    fi = (x - i0)[..., None]
    fj = (y - j0)[..., None]
    return (
        table[i0, j0] * (1 - fi) * (1 - fj)
        + table[i0 + 1, j0] * fi * (1 - fj)
        + table[i0, j0 + 1] * (1 - fi) * fj
        + table[i0 + 1, j0 + 1] * fi * fj
    )


@dataclass(frozen=True)
class SkyParams:
    """Atmosphere of the clear sky (defaults: see the module docstring)."""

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
        return tau / self.aerosol_height_m  # per metre at the ground


# --------------------------------------------------------------------------- densities


def _densities(r: np.ndarray, p: SkyParams):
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
    return d_r[..., None] * br + d_m[..., None] * bm + d_o[..., None] * bo


def _scattering(r: np.ndarray, p: SkyParams):
    """Rayleigh and aerosol scattering coefficients (..., 3) at radius r."""
    d_r, d_m, _ = _densities(r, p)
    sr = d_r[..., None] * np.array(p.rayleigh_scattering)
    sm = d_m[..., None] * (p.aerosol_extinction() * p.aerosol_ssa)
    return sr, sm


def _phase_rayleigh(c):
    return 3.0 / (16.0 * math.pi) * (1.0 + c * c)


def _phase_mie(c, g):
    k = 3.0 / (8.0 * math.pi) * (1.0 - g * g) / (2.0 + g * g)
    return k * (1.0 + c * c) / np.power(1.0 + g * g - 2.0 * g * c, 1.5)


def _dist_top(r, mu):
    return -r * mu + np.sqrt(np.maximum(r * r * (mu * mu - 1.0) + R_TOP * R_TOP, 0.0))


def _mu_horizon(r):
    return -np.sqrt(np.maximum(1.0 - (R_GROUND / r) ** 2, 0.0))


# --------------------------------------------------------------------------- transmittance


class _Transmittance:
    """Optical depth to the top of the atmosphere, table over (altitude, zenith angle).

    Rays that would hit the ground use the grazing ray instead; the caller multiplies
    by the visible part of the sun disc (:meth:`sun`).
    """

    NR, NA, NS = 48, 541, 64

    def __init__(self, p: SkyParams):
        self.p = p
        x = np.linspace(0.0, 1.0, self.NR)
        self.h = (R_TOP - R_GROUND) * x * x
        self.ang = np.linspace(0.0, math.pi, self.NA)  # zenith angle of the ray
        r = (R_GROUND + self.h)[:, None] * np.ones((1, self.NA))
        mu = np.cos(self.ang)[None, :] * np.ones((self.NR, 1))
        mu = np.maximum(mu, _mu_horizon(r) + 1e-9)
        self.tau = self._optical_depth(r, mu)  # (NR, NA, 3)

    def _optical_depth(self, r, mu):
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

    def depth(self, r, mu):
        """Optical depth (..., 3) by bilinear lookup."""
        r = np.asarray(r, dtype=np.float64)
        mu = np.asarray(mu, dtype=np.float64)
        nr, na = self.tau.shape[:2]
        xh = np.sqrt(np.clip((r - R_GROUND) / (R_TOP - R_GROUND), 0.0, 1.0)) * (nr - 1)
        mh = _mu_horizon(np.maximum(r, R_GROUND))
        xa = np.arccos(np.clip(np.maximum(mu, mh), -1.0, 1.0)) / math.pi * (na - 1)
        return _bilinear(self.tau, xh, xa)

    def sun(self, r, mu_s):
        """Transmittance of sunlight to (r, mu_s), times the visible part of the disc."""
        r = np.asarray(r, dtype=np.float64)
        mh = _mu_horizon(np.maximum(r, R_GROUND))
        above = np.arcsin(np.clip(mu_s, -1, 1)) - np.arcsin(np.clip(mh, -1, 1))
        sd = math.radians(0.2667)
        x = np.clip((above + sd) / (2 * sd), 0.0, 1.0)
        vis = x * x * (3.0 - 2.0 * x)
        return np.exp(-self.depth(r, mu_s)) * vis[..., None]


def _fibonacci_sphere(n: int) -> np.ndarray:
    i = np.arange(n) + 0.5
    z = 1.0 - 2.0 * i / n
    phi = math.pi * (1.0 + 5**0.5) * i
    s = np.sqrt(1.0 - z * z)
    return np.stack([s * np.cos(phi), z, s * np.sin(phi)], axis=-1)  # y is up


# --------------------------------------------------------------------------- the model


@dataclass
class SkyLUT:
    """Sky quantities against sun elevation (white-balanced units, see module doc)."""

    elevation_deg: np.ndarray  # (M,) increasing
    direct_normal_rgb: np.ndarray  # (M, 3) direct beam on a surface facing the sun
    sky_irradiance: np.ndarray  # (M, 3) diffuse light on horizontal ground
    zenith: np.ndarray  # (M, 3) pi * radiance of the zenith
    horizon: np.ndarray  # (M, 3) pi * radiance 3 deg above the horizon, azimuth mean
    sky_mean: np.ndarray  # (M, 3) pi * mean radiance over the sky hemisphere (solid angle)
    params: dict = field(default_factory=dict)
    seconds: float = 0.0  # time the bake of this table took

    def _interp(self, arr: np.ndarray, elevation_deg) -> np.ndarray:
        e = np.asarray(elevation_deg, dtype=np.float64)
        e = np.clip(e, self.elevation_deg[0], self.elevation_deg[-1])
        return np.stack([np.interp(e, self.elevation_deg, arr[:, c]) for c in range(3)], -1)

    def direct_normal(self, elevation_deg) -> np.ndarray:
        """Direct beam RGB through the clear air at this elevation (no disc cut-off)."""
        return self._interp(self.direct_normal_rgb, elevation_deg)

    def direct_horizontal(self, elevation_deg) -> np.ndarray:
        """Direct light on horizontal ground: the beam times sin(e) times the visible disc."""
        e = np.asarray(elevation_deg, dtype=np.float64)
        x = np.clip((e + SUN_SEMIDIAMETER_DEG) / (2.0 * SUN_SEMIDIAMETER_DEG), 0.0, 1.0)
        frac = x * x * (3.0 - 2.0 * x) * np.maximum(np.sin(np.radians(e)), 0.0)
        return self.direct_normal(e) * np.asarray(frac)[..., None]

    def sky(self, elevation_deg) -> np.ndarray:
        return self._interp(self.sky_irradiance, elevation_deg)

    def zenith_at(self, elevation_deg) -> np.ndarray:
        return self._interp(self.zenith, elevation_deg)

    def horizon_at(self, elevation_deg) -> np.ndarray:
        return self._interp(self.horizon, elevation_deg)

    def sky_mean_at(self, elevation_deg) -> np.ndarray:
        return self._interp(self.sky_mean, elevation_deg)

    def to_json(self) -> dict:
        return {
            "model": "simplugin.sky: Rayleigh+Mie+ozone, single scattering ray-marched, "
            "Hillaire 2020 multiple scattering",
            "params": self.params,
            "bake_seconds": round(self.seconds, 3),
            "elevation_deg": self.elevation_deg.round(4).tolist(),
            "direct_normal_rgb": self.direct_normal_rgb.tolist(),
            "sky_irradiance": self.sky_irradiance.tolist(),
            "zenith": self.zenith.tolist(),
            "horizon": self.horizon.tolist(),
            "sky_mean": self.sky_mean.tolist(),
        }

    @classmethod
    def from_json(cls, d: dict) -> SkyLUT:
        return cls(
            elevation_deg=np.asarray(d["elevation_deg"], dtype=np.float64),
            direct_normal_rgb=np.asarray(d["direct_normal_rgb"], dtype=np.float64),
            sky_irradiance=np.asarray(d["sky_irradiance"], dtype=np.float64),
            zenith=np.asarray(d["zenith"], dtype=np.float64),
            horizon=np.asarray(d["horizon"], dtype=np.float64),
            sky_mean=np.asarray(d["sky_mean"], dtype=np.float64),
            params=dict(d.get("params", {})),
            seconds=float(d.get("bake_seconds", 0.0)),
        )

    def save(self, path: Path) -> None:
        from .outputs import write_text

        write_text(path, json.dumps(self.to_json(), separators=(",", ":")))

    @classmethod
    def load(cls, path: Path) -> SkyLUT:
        return cls.from_json(json.loads(Path(path).read_text()))


def default_elevations() -> np.ndarray:
    """Elevation grid: fine near the horizon where everything changes fast."""
    return np.unique(
        np.concatenate(
            [
                np.arange(-24.0, -6.0, 1.0),
                np.arange(-6.0, 12.0, 0.25),
                np.arange(12.0, 30.0, 1.0),
                np.arange(30.0, 90.001, 3.0),
            ]
        )
    )


class SkyModel:
    """Computes a :class:`SkyLUT` for :class:`SkyParams` (see the module docstring)."""

    N_MU, N_PHI, N_STEPS = 16, 16, 48
    MS_R, MS_MU, MS_DIRS, MS_STEPS = 16, 96, 64, 32

    def __init__(self, params: SkyParams | None = None):
        self.p = params or SkyParams()
        self.tr = _Transmittance(self.p)
        self._ms = self._multiple_scattering_table()

    # ---- multiple scattering (Hillaire 2020) ----
    def _multiple_scattering_table(self):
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
        psi = l2 / (1.0 - f_ms[:, None, :])
        return psi  # (R, S, 3)

    def _psi(self, r, mu_s):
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


DEFAULT_LUT_ASSET = "ambient/sky_lut.json"


def _params_json(p: SkyParams) -> dict:
    return json.loads(json.dumps(asdict(p)))


@lru_cache(maxsize=1)
def default_lut() -> SkyLUT:
    """The sky table for the default :class:`SkyParams`: the committed asset, else baked.

    Loading the asset takes milliseconds; baking takes a few seconds (logged).
    """
    from .paths import asset_path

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


# --------------------------------------------------------------------------- the sky dome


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

    def __post_init__(self):
        self._log = np.log(np.maximum(np.asarray(self.rgb, np.float32), np.float32(1e-12)))

    def at(self, sun_elevation_deg: float) -> np.ndarray:
        """The (NE, NG, 3) table at one sun elevation, clamped to the grid. Geometric
        interpolation between the two nearest sun elevations: through twilight the sky
        dims by about a factor 1.5 per degree, which a linear blend would overestimate."""
        s = self.sun_elevation_deg
        e = float(np.clip(sun_elevation_deg, s[0], s[-1]))
        i = int(np.clip(np.searchsorted(s, e) - 1, 0, len(s) - 2))
        f = np.float32((e - s[i]) / (s[i + 1] - s[i]))
        return np.exp(self._log[i] + (self._log[i + 1] - self._log[i]) * f)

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


def dome_direction(u, v, sun_elevation_deg: float) -> np.ndarray:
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
    from .paths import asset_path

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


def gradient_dome(zenith, horizon, ne: int = DOME_N_ELEV, ng: int = DOME_N_GAMMA) -> np.ndarray:
    """A dome table with the plain horizon-to-zenith gradient ``mix(h, z, sqrt(sin e))`` (the
    old sky's law, for inputs that carry only a zenith and a horizon colour)."""
    v = np.sqrt(np.sin(dome_view_elevation(np.linspace(0.0, 1.0, ne))))[:, None, None]
    z, h = np.asarray(zenith, np.float32), np.asarray(horizon, np.float32)
    return np.ascontiguousarray(np.broadcast_to(h + (z - h) * v, (ne, ng, 3)), np.float32)


# --------------------------------------------------------------------------- the sky oracle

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
    return (
        t[y0, x0] * (1 - fx) * (1 - fy)
        + t[y0, x0 + 1] * fx * (1 - fy)
        + t[y0 + 1, x0] * (1 - fx) * fy
        + t[y0 + 1, x0 + 1] * fx * fy
    )


def sky_colour(
    dirs: np.ndarray,
    eye: np.ndarray,
    table: np.ndarray,
    *,
    sun_dir,
    sun_colour,
    ground,
    fog_beta: float,
    fog_colour,
    fog_top_m: float,
    moon_dir=None,
    moon_colour=None,
    moon_phase: float = 0.0,
) -> np.ndarray:
    """The numpy oracle of ``shaders/sky.glsl``: linear colour (..., 3) seen along unit view
    vectors ``dirs`` from ``eye`` (world, y up), before the sRGB encode.

    Sky from the frame's dome table at (angle to the sun, view elevation); below the horizon
    the horizon colour fading to ``ground``; the sun disc and its glow; then the haze along
    the view ray (:func:`simplugin.weather.fog_transmittance` with an unbounded path and
    the extinction of :func:`sky_fog_beta`).
    """
    from .weather import SKY_RAY_M, fog_transmittance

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
    return np.asarray(fog_colour) * (1 - t) + col * t


MOON_DISC_COS = (0.99998806, 0.99999123)  # smoothstep edges: cos(0.28 deg), cos(0.24 deg)


def moon_disc(dirs, moon_dir, phase: float, sun_dir) -> np.ndarray:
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
    return (disc * lit)[..., None]


def moon_frame(moon_dir, sun_dir) -> tuple[np.ndarray, np.ndarray]:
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
