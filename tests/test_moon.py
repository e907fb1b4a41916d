"""The moon (simplugin.moon): position against Meeus and an independent series, phase,
moonlight, the moonlit night in the ambient texture, the disc in the sky (GL readback)."""

from __future__ import annotations

import math
from datetime import date, datetime, timedelta, timezone

import numpy as np
import pytest

from simplugin import moon
from simplugin.ambient import NIGHT_FLOOR, bake, column_times
from simplugin.scene.model import Airport
from simplugin.sky import luminance

LOWW = Airport()
FULL = date(2024, 4, 23)  # full moon 2024-04-23 23:49 UTC
NEW = date(2024, 5, 8)  # new moon 2024-05-08 03:22 UTC


# --------------------------------------------------------------------------- a reference


def _rev(x):
    return x % 360.0


def schlyter(utc: datetime, lat: float, lon: float) -> tuple[float, float, float]:
    """Independent lunar position: P. Schlyter, "How to compute planetary positions"
    (mean elements plus the 17 largest perturbations, ~2 arcmin), topocentric by the
    parallax in elevation. Returns (azimuth deg, elevation deg, distance Earth radii)."""
    t = utc.astimezone(timezone.utc)
    d = (t - datetime(1999, 12, 31, 0, 0, tzinfo=timezone.utc)).total_seconds() / 86400.0
    r_ = math.radians
    N = _rev(125.1228 - 0.0529538083 * d)
    i = 5.1454
    w = _rev(318.0634 + 0.1643573223 * d)
    a = 60.2666
    e = 0.054900
    M = _rev(115.3654 + 13.0649929509 * d)
    ws = _rev(282.9404 + 4.70935e-5 * d)
    Ms = _rev(356.0470 + 0.9856002585 * d)
    E = M + math.degrees(e * math.sin(r_(M)) * (1 + e * math.cos(r_(M))))
    for _ in range(10):
        E = E - (E - math.degrees(e * math.sin(r_(E))) - M) / (1 - e * math.cos(r_(E)))
    xv = a * (math.cos(r_(E)) - e)
    yv = a * math.sqrt(1 - e * e) * math.sin(r_(E))
    v = math.degrees(math.atan2(yv, xv))
    r = math.hypot(xv, yv)
    vw = r_(v + w)
    xh = r * (math.cos(r_(N)) * math.cos(vw) - math.sin(r_(N)) * math.sin(vw) * math.cos(r_(i)))
    yh = r * (math.sin(r_(N)) * math.cos(vw) + math.cos(r_(N)) * math.sin(vw) * math.cos(r_(i)))
    zh = r * math.sin(vw) * math.sin(r_(i))
    lon_m = math.degrees(math.atan2(yh, xh))
    lat_m = math.degrees(math.atan2(zh, math.hypot(xh, yh)))
    Ls = _rev(Ms + ws)
    Lm = _rev(M + w + N)
    D = _rev(Lm - Ls)
    F = _rev(Lm - N)
    s = lambda x: math.sin(r_(x))  # noqa: E731
    c = lambda x: math.cos(r_(x))  # noqa: E731
    lon_m += (-1.274 * s(M - 2 * D) + 0.658 * s(2 * D) - 0.186 * s(Ms) - 0.059 * s(2 * M - 2 * D)
              - 0.057 * s(M - 2 * D + Ms) + 0.053 * s(M + 2 * D) + 0.046 * s(2 * D - Ms)
              + 0.041 * s(M - Ms) - 0.035 * s(D) - 0.031 * s(M + Ms) - 0.015 * s(2 * F - 2 * D)
              + 0.011 * s(M - 4 * D))  # fmt: skip
    lat_m += (-0.173 * s(F - 2 * D) - 0.055 * s(M - F - 2 * D) - 0.046 * s(M + F - 2 * D)
              + 0.033 * s(F + 2 * D) + 0.017 * s(2 * M + F))  # fmt: skip
    r += -0.58 * c(M - 2 * D) - 0.46 * c(2 * D)
    ecl = r_(23.4393 - 3.563e-7 * d)
    xg = math.cos(r_(lon_m)) * math.cos(r_(lat_m))
    yg = math.sin(r_(lon_m)) * math.cos(r_(lat_m))
    zg = math.sin(r_(lat_m))
    xe, ye, ze = (
        xg,
        yg * math.cos(ecl) - zg * math.sin(ecl),
        yg * math.sin(ecl) + zg * math.cos(ecl),
    )
    ra = math.degrees(math.atan2(ye, xe))
    dec = math.degrees(math.atan2(ze, math.hypot(xe, ye)))
    ut_h = t.hour + t.minute / 60 + t.second / 3600
    lst = _rev(Ls + 180.0 + ut_h * 15.0 + lon)
    ha = r_(lst - ra)
    la = r_(lat)
    x = math.cos(ha) * math.cos(r_(dec))
    y = math.sin(ha) * math.cos(r_(dec))
    z = math.sin(r_(dec))
    xhor = x * math.sin(la) - z * math.cos(la)
    zhor = x * math.cos(la) + z * math.sin(la)
    az = _rev(math.degrees(math.atan2(y, xhor)) + 180.0)
    alt = math.degrees(math.asin(zhor))
    alt -= math.degrees(math.asin(1 / r)) * math.cos(r_(alt))  # parallax
    return az, alt, r


# --------------------------------------------------------------------------- position


def test_meeus_example_47a():
    """Meeus, Astronomical Algorithms, example 47.a: 1992 April 12, 0h TD (about 59 s
    after 0h UT): apparent RA 134.688470 deg, Dec 13.768368 deg, 368409.7 km."""
    ra, dec, dist = moon.equatorial(datetime(1992, 4, 11, 23, 59, 1, tzinfo=timezone.utc))
    assert math.degrees(ra) == pytest.approx(134.688470, abs=0.05)
    assert math.degrees(dec) == pytest.approx(13.768368, abs=0.05)
    assert dist * 6378.14 == pytest.approx(368409.7, rel=2e-3)


def test_position_matches_an_independent_series_to_a_degree():
    rng = np.random.default_rng(7)
    t0 = datetime(2024, 1, 1, tzinfo=timezone.utc)
    worst_el = worst_az = 0.0
    for h in rng.uniform(0, 366 * 24, 150):
        t = t0 + timedelta(hours=float(h))
        az, el = moon.position(t, LOWW.lat, LOWW.lon)
        raz, rel, _ = schlyter(t, LOWW.lat, LOWW.lon)
        worst_el = max(worst_el, abs(el - rel))
        if rel > 5.0:
            worst_az = max(
                worst_az, abs((az - raz + 180.0) % 360.0 - 180.0) * math.cos(math.radians(rel))
            )
    assert worst_el < 0.5 and worst_az < 0.5, (worst_el, worst_az)  # stated: 1 deg


def test_phase_full_and_new():
    import astral.moon

    from simplugin.sun import sun_state

    for d, hh, want in ((FULL, 23, 1.0), (NEW, 3, 0.0)):
        t = datetime(d.year, d.month, d.day, hh, 30, tzinfo=timezone.utc)
        az, el = moon.position(t, LOWW.lat, LOWW.lon)
        k = moon.illuminated_fraction(moon.direction(az, el), sun_state(t, LOWW).direction)
        assert k == pytest.approx(want, abs=0.02)
    assert astral.moon.phase(FULL) == pytest.approx(14.0, abs=1.0)  # astral's age: 14 = full
    assert astral.moon.phase(NEW) == pytest.approx(0.0, abs=1.0) or astral.moon.phase(NEW) > 27


def test_moonlight_levels():
    """Full moon high in a clear sky: 0.1-0.3 lx (LIGHTING.md, the issue); quarter ~10 x less."""
    full_zenith = float(moon.illuminance_lux(90.0, 0.0))
    assert 0.2 < full_zenith < 0.3
    assert 0.1 < float(moon.illuminance_lux(45.0, 5.0)) < 0.3
    quarter = float(moon.illuminance_lux(45.0, 90.0))
    assert 8 < float(moon.illuminance_lux(45.0, 0.0)) / quarter < 14
    assert float(moon.illuminance_lux(-1.0, 0.0)) == 0.0
    assert full_zenith / moon.STARLIGHT_LUX > 100  # "about a hundred times starlight"


# --------------------------------------------------------------------------- the texture


def test_full_moon_night_ambient_brighter_by_the_expected_factor():
    """The clear row of the ambient texture at local 01:00 on the full-moon night of
    2024-04-23 against the new-moon night of 2024-05-08 at LOWW. Expected: the night floor
    times ((E_star + E_moon) / E_star) ** (1/3) with E_moon from the independent series and
    Krisciunas-Schaefer (0.09 lx, the moon 27 deg up): 4.5x, within 5 %."""
    full, new = bake(LOWW, FULL), bake(LOWW, NEW)
    col = int(np.argmin(np.abs(column_times(full.columns) - 3600.0)))
    t_utc = datetime(2024, 4, 23, 23, 0, 30, tzinfo=timezone.utc)  # 01:00:30 CEST
    _, el, _ = schlyter(t_utc, LOWW.lat, LOWW.lon)
    lux = float(moon.illuminance_lux(el, 2.5))
    want = float(moon.night_factor(lux))
    got = luminance(full.rows[0, col]) / luminance(new.rows[0, col])
    assert new.rows[0, col] == pytest.approx(NIGHT_FLOOR, rel=0.01)  # moonless: the floor
    assert 3.0 < want < 6.0
    assert got == pytest.approx(want, rel=0.05), (got, want, el, lux)
    # the sky brightens with it; under overcast (25 % of the light) the gain is smaller
    assert luminance(full.sky[0, 0, col]) > 3.0 * luminance(new.sky[0, 0, col])
    over = luminance(full.rows[1, col]) / luminance(new.rows[1, col])
    assert 1.5 < over < got
    assert full.meta["moon"]["max_lux_clear"] == pytest.approx(0.09, abs=0.02)


@pytest.mark.gl
def test_scene_at_night_takes_the_moonlight_on_its_albedo(ctx):
    """scene.glsl's night term plus the moonlit ambient on ka * the material's mean albedo,
    against the oracle (simplugin.lighting.shade); zero moon: the night texture alone."""
    from simplugin.colour import u8_to_linear
    from simplugin.frame import LightingInputs
    from simplugin.lighting import shade
    from simplugin.render.offscreen import OffscreenTarget
    from simplugin.render.renderer import Renderer
    from simplugin.scene.model import Camera, Material, Node, Scene
    from simplugin.scene.primitives import quad

    day = np.full((4, 4, 4), (180, 170, 150, 255), np.uint8)
    day[:, :2] = (60, 90, 40, 255)  # two colours: the moonlight takes their mean
    night = np.full((4, 4, 4), (20, 18, 30, 255), np.uint8)
    m = Material("m", day, night, ka=0.8, kd=1.0, ks=0.0)
    mesh = quad((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), 0)
    cam = Camera("c", np.array([0.0, 0.0, 5.0]), np.zeros(3), yfov_deg=10.0, znear=0.1, zfar=100)
    scene = Scene([m], [mesh], [Node("n", 0)], [cam], {}, Airport())
    rows = np.full((5, 24, 3), 0.002, np.float32)
    r = Renderer(ctx, scene, rows)
    target = OffscreenTarget(ctx, (16, 16))
    for amb in (np.zeros(3), NIGHT_FLOOR * 3.5, np.array([0.02, 0.022, 0.03])):
        li = LightingInputs(
            t_local_s=1 * 3600.0, keyframes=(5 * 3600.0, 7 * 3600.0, 18 * 3600.0, 20 * 3600.0),
            sun_dir=np.array([0.0, -1.0, 0.0]), ipd=np.zeros(3), ips=np.zeros(3),
            moon_ambient=amb,
        )  # fmt: skip
        r.render(target.fbo, cam, (0, 0, 16, 16), li)
        px = target.read().astype(int)[8, 8]
        want = shade(u8_to_linear(np.array([180, 170, 150])), u8_to_linear(np.array([20, 18, 30])),
                     [0, 0, 1], [0, 0, 5], t_local_s=li.t_local_s, keyframes=li.keyframes,
                     sun_dir=li.sun_dir, ipa=rows[0, 0], ipd=li.ipd, ips=li.ips, ka=0.8, kd=1.0,
                     ks=0.0, moon_ambient=amb, moon_albedo=moon.mean_albedo([m])[0])  # fmt: skip
        assert np.abs(px - np.round(np.asarray(want) * 255)).max() <= 2, (amb, px, want)
    target.release()
    r.release()


def test_the_moon_moves_smoothly_from_frame_to_frame():
    """Frames 10 ms apart over a 10 s step and a 5-minute boundary of the equatorial
    series: the direction changes by far less than the static layer's tolerance each
    frame (a step of 7e-4 every 10 s drew a still view's layer whole), and it still
    follows the 10 s samples."""
    from simplugin.render.staticlayer import LIGHT_TOLERANCE

    lat, lon = 48.11, 16.57
    t0 = datetime(2024, 5, 1, 21, 54, 55, tzinfo=timezone.utc)  # 5 s before 21:55:00
    dirs = [
        moon.frame_moon(t0 + timedelta(milliseconds=10 * i), lat, lon, (0, 0, 1), 0.0, 1.0)[0]
        for i in range(1000)
    ]
    steps = np.abs(np.diff(np.asarray(dirs), axis=0)).max()
    assert steps < LIGHT_TOLERANCE / 20
    # on a 10 s step the interpolation is the sample itself
    on_step = datetime(2024, 5, 1, 21, 55, 0, tzinfo=timezone.utc)
    d_step, _ = moon._disc_state(int(on_step.timestamp()) // 10, lat, lon)
    got = moon.frame_moon(on_step, lat, lon, (0, 0, 1), 0.0, 1.0)[0]
    assert np.allclose(got, d_step, atol=1e-9)
