"""The clear-sky model against the numbers in LIGHTING.md section 4."""

from __future__ import annotations

import time

import numpy as np
import pytest

from simplugin.ambient import chroma
from simplugin.paths import asset_path
from simplugin.sky import DEFAULT_LUT_ASSET, SkyLUT, SkyModel, SkyParams, default_lut, luminance

# LIGHTING.md section 4 (pvlib Ineichen, Linke 3, sea level): elevation -> diffuse share
SHARE_TABLE = {2: 0.72, 5: 0.51, 10: 0.33, 20: 0.21, 30: 0.16, 60: 0.11, 90: 0.11}
# The table is broadband (W/m2); the model's share is in luminance (visible light).
# Through a low-sun path the near-infrared direct beam survives far better than green
# light, so the visible share is higher near the horizon (the model misses by 0.20 at
# 2 deg, 0.15 at 5 deg). Tolerance: 0.25 absolute at 2 deg, 0.20 at 5 deg, 0.10 at 10 deg,
# 0.06 from 20 deg up, and the same shape (decreasing to 60 deg, flat above).
SHARE_TOL = {2: 0.25, 5: 0.20, 10: 0.10, 20: 0.06, 30: 0.06, 60: 0.06, 90: 0.06}


@pytest.fixture(scope="module")
def lut() -> SkyLUT:
    return default_lut()


def _share(lut, e):
    sky = luminance(lut.sky(e))
    return sky / (sky + luminance(lut.direct_horizontal(e)))


def test_diffuse_share_follows_the_clear_sky_table(lut):
    shares = []
    for e, want in SHARE_TABLE.items():
        got = float(_share(lut, e))
        assert abs(got - want) <= SHARE_TOL[e], (e, got, want)
        shares.append(got)
    assert np.all(np.diff(shares[:-1]) < 0)  # falls with elevation up to 60 deg
    assert abs(shares[-1] - shares[-2]) < 0.03  # and is flat from 60 to 90 deg
    # after sunset the sky is all of the light
    assert float(_share(lut, -1.0)) == pytest.approx(1.0)


def test_twilight_illuminance(lut):
    # LIGHTING.md: about 400 lx at clear sunrise, about 3.4 lx at the end of civil
    # twilight, with a clear noon of about 100 klx (sun at 90 deg here)
    g90 = float(luminance(lut.sky(90.0) + lut.direct_horizontal(90.0)))
    lx = lambda e: float(luminance(lut.sky(e) + lut.direct_horizontal(e))) / g90 * 1e5  # noqa: E731
    assert 400 / 2 < lx(-0.833) < 400 * 2
    assert 3.4 / 2 < lx(-6.0) < 3.4 * 2
    assert 1e-4 < lx(-12.0) < 0.1  # nautical twilight: dark, but not zero
    es = lut.elevation_deg[lut.elevation_deg >= -15.0]
    sky = luminance(lut.sky(es))
    assert np.all(np.diff(sky) > 0)  # more sky light as the sun rises, all the way


def test_colours(lut):
    # the white balance: clear global light at 60 deg is neutral
    glob = lut.sky(60.0) + lut.direct_horizontal(60.0)
    assert chroma(glob) < 0.01
    sky = lut.sky(45.0)
    assert sky[2] > sky[1] > sky[0]  # skylight is blue
    z = lut.zenith_at(45.0)
    assert z[2] > 1.5 * z[0]  # blue zenith by day
    h = lut.horizon_at(0.5)
    assert h[0] > h[1] > h[2]  # red/orange horizon at sunset
    d = lut.direct_normal(2.0)
    assert d[0] > 4 * d[2]  # the low sun is red


def test_multiple_scattering_matters_in_twilight():
    es = np.array([-8.0, -6.0, 0.0, 30.0])
    lut_full = SkyModel().compute(es)
    single = SkyModel()
    single._ms = np.zeros_like(single._ms)
    lut_single = single.compute(es)
    ratio = luminance(lut_full.sky_irradiance) / luminance(lut_single.sky_irradiance)
    # single scattering alone is far too dark in twilight, a modest miss by day
    assert ratio[0] > 2.5 and ratio[1] > 1.5
    assert 1.05 < ratio[3] < 1.6
    # and too saturated: the sunset horizon is almost pure red without it
    assert chroma(lut_full.horizon[2]) < chroma(lut_single.horizon[2]) - 0.1


def test_bake_matches_the_committed_table():
    t0 = time.perf_counter()
    fresh = SkyModel().compute()
    secs = time.perf_counter() - t0
    print(f"sky table computed in {secs:.2f} s")  # a figure, not a threshold (issue 17)
    committed = SkyLUT.load(asset_path(DEFAULT_LUT_ASSET))
    assert committed.params == fresh.params
    for name in ("direct_normal_rgb", "sky_irradiance", "zenith", "horizon", "sky_mean"):
        assert np.allclose(getattr(committed, name), getattr(fresh, name), rtol=1e-6, atol=1e-9)


def test_turbidity_changes_the_sky():
    hazy = SkyModel(SkyParams(aerosol_od_550=0.3)).compute(np.array([5.0, 30.0]))
    clean = SkyModel(SkyParams(aerosol_od_550=0.03)).compute(np.array([5.0, 30.0]))
    # more aerosol: more diffuse light, less direct, whiter sky
    assert np.all(luminance(hazy.sky_irradiance) > luminance(clean.sky_irradiance))
    assert np.all(luminance(hazy.direct_normal_rgb) < luminance(clean.direct_normal_rgb))
    assert chroma(hazy.zenith[1]) < chroma(clean.zenith[1])


def test_one_elevation_reads_the_table_as_np_interp_does(lut):
    """The scalar path (every frame's sun) gives np.interp's value over the table, between
    its rows, on them, and clamped beyond both ends."""
    xs = lut.elevation_deg
    es = np.concatenate([np.linspace(xs[0] - 10.0, xs[-1] + 10.0, 4001), xs])
    for arr in (lut.direct_normal_rgb, lut.zenith, lut.horizon, lut.sky_irradiance):
        ref = np.stack([np.interp(np.clip(es, xs[0], xs[-1]), xs, arr[:, c]) for c in range(3)], -1)
        got = np.array([lut._interp(arr, float(e)) for e in es])
        np.testing.assert_allclose(got, ref, rtol=1e-13, atol=0.0)
    assert lut.direct_normal(np.array([5.0, 6.0])).shape == (2, 3)  # arrays: np.interp itself
