"""The sky per view direction (shaders/sky.glsl) against its numpy oracle
(simplugin.sky.sky_colour), the dome table against the sky model it was baked from, and the
haze law along view rays (simplugin.weather.fog_path_m, shaders/include/fog.glsl)."""

from __future__ import annotations

import math
from datetime import datetime, timezone

import numpy as np
import pytest

from simplugin.colour import linear_to_srgb
from simplugin.frame import FrameComposer, LightingInputs, to_utc
from simplugin.render.offscreen import OffscreenTarget
from simplugin.render.renderer import Renderer
from simplugin.scene.model import Airport, Camera, Material, Node, Scene
from simplugin.scene.primitives import quad
from simplugin.sky import (
    SkyModel,
    default_dome,
    default_lut,
    dome_direction,
    luminance,
    sky_colour,
    sky_fog_beta,
)
from simplugin.state import typical_weather
from simplugin.sun import DEFAULT_DATE
from simplugin.weather import FOG_LAYER_TOP_M, KOSCHMIEDER, fog_path_m, fog_transmittance

TOL = 2  # /255 per channel
SKY_DOME = True
SIZE = (24, 24)
TIMES = ("05:00", "06:00", "09:00", "12:00", "18:00", "21:00")
# five view directions (azimuth from north through east, elevation), degrees
VIEWS = ((0.0, 2.0), (90.0, 12.0), (180.0, 35.0), (250.0, 8.0), (120.0, 75.0))


def _look(az_deg: float, el_deg: float) -> np.ndarray:
    a, e = math.radians(az_deg), math.radians(el_deg)
    return np.array([math.cos(e) * math.sin(a), math.sin(e), -math.cos(e) * math.cos(a)])


def _scene(eye, yfov: float = 40.0) -> Scene:
    """A scene whose only quad lies behind the camera: every pixel is sky."""
    px = np.full((4, 4, 4), 128, np.uint8)
    m = Material("m", px, px)
    mesh = quad((0.0, -500.0, 0.0), (1.0, 0.0, 0.0), (0.0, 0.0, 1.0), 0)
    e = np.asarray(eye, float)
    cam = Camera("c", e, e + (0, 0, -1.0), yfov_deg=yfov, znear=0.5, zfar=5e4)
    return Scene([m], [mesh], [Node("n", 0)], [cam], {}, Airport())


def _pixel_dirs(P, V, size) -> np.ndarray:
    inv = np.linalg.inv(P @ V)
    w, h = size
    xs = (np.arange(w) + 0.5) / w * 2 - 1
    ys = (np.arange(h) + 0.5) / h * 2 - 1
    X, Y = np.meshgrid(xs, -ys)  # image row 0 is the top
    near = np.stack([X, Y, -np.ones_like(X), np.ones_like(X)], -1) @ inv.T
    far = np.stack([X, Y, np.ones_like(X), np.ones_like(X)], -1) @ inv.T
    d = far[..., :3] / far[..., 3:] - near[..., :3] / near[..., 3:]
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def _render_sky(ctx, li: LightingInputs, eye, look, size=SIZE, yfov: float = 40.0):
    scene = _scene(eye, yfov)
    cam = scene.cameras[0]
    cam.target = np.asarray(eye, float) + look
    r = Renderer(ctx, scene, np.full((5, 24, 3), 0.2, np.float32), sky_dome=SKY_DOME)
    target = OffscreenTarget(ctx, size)
    r.render(target.fbo, cam, (0, 0, *size), li)
    img = target.read().astype(int)
    target.release()
    r.release()
    return img, _pixel_dirs(cam.projection_matrix(size[0] / size[1]), cam.view_matrix(), size)


def _oracle(li: LightingInputs, eye, dirs) -> np.ndarray:
    from simplugin.sky import gradient_dome

    table = li.sky if li.sky is not None else gradient_dome(li.zenith, li.horizon)
    lin = sky_colour(
        dirs, np.asarray(eye, float), table, sun_dir=li.sun_dir, sun_colour=li.sun_colour,
        ground=li.ground, fog_beta=li.fog_beta, fog_colour=li.fog_colour,
        fog_top_m=li.fog_top_m, moon_dir=li.moon_dir, moon_colour=li.moon_colour,
        moon_phase=li.moon_phase,
    )  # fmt: skip
    return np.round(linear_to_srgb(np.clip(lin, 0, 1)) * 255).astype(int)


@pytest.fixture(scope="module")
def composer():
    return FrameComposer(Airport(), fade_s=0.0)


def _inputs(composer, hhmm: str, weather: str = "clear") -> LightingInputs:
    h, m = (int(x) for x in hhmm.split(":"))
    utc = to_utc(DEFAULT_DATE, h * 3600.0 + m * 60.0, "Europe/Vienna")
    return composer.inputs(utc, typical_weather(weather))


def _sun_edge(li, dirs) -> np.ndarray:
    """Pixels on the smooth edge of the sun or moon disc (float32 vs float64 cosines)."""
    c = dirs @ np.asarray(li.sun_dir)
    cm = dirs @ np.asarray(li.moon_dir)
    return ((c > 0.99990) & (c < 0.999995)) | ((cm > 0.999985) & (cm < 0.999994))


@pytest.mark.gl
@pytest.mark.parametrize("hhmm", TIMES)
def test_sky_matches_oracle_5_views(ctx, composer, hhmm):
    li = _inputs(composer, hhmm)
    eye = (0.0, 70.0, 0.0)
    worst = 0
    for az, el in VIEWS:
        img, dirs = _render_sky(ctx, li, eye, _look(az, el))
        ref = _oracle(li, eye, dirs)
        ok = ~_sun_edge(li, dirs)
        diff = np.abs(img - ref)[ok]
        worst = max(worst, int(diff.max()))
        assert diff.max() <= TOL, f"{hhmm} view {az, el}: {diff.max()}/255"
    print(f"{hhmm}: worst {worst}/255 over {len(VIEWS)} views of {SIZE[0]}x{SIZE[1]}")


@pytest.mark.gl
@pytest.mark.parametrize("weather", ["overcast", "fog"])
def test_sky_matches_oracle_in_weather(ctx, composer, weather):
    li = _inputs(composer, "12:00", weather)
    eye = (0.0, 70.0, 0.0)
    for az, el in VIEWS[:3]:
        img, dirs = _render_sky(ctx, li, eye, _look(az, el))
        diff = np.abs(img - _oracle(li, eye, dirs))
        assert diff.max() <= TOL, f"{weather} view {az, el}: {diff.max()}/255"


def test_clear_noon_sky_is_blue_with_a_gradient(composer):
    li = _inputs(composer, "12:00")
    eye = np.array([0.0, 70.0, 0.0])
    col = {el: _oracle(li, eye, _look(0.0, el)[None])[0] for el in (1.0, 10.0, 30.0, 80.0)}
    for el in (10.0, 30.0, 80.0):
        r, g, b = col[el]
        assert b > g > r and b - r > 40, (el, col[el])  # blue, not grey
    assert np.sum(col[80.0]) < np.sum(col[10.0]) < np.sum(col[1.0])  # darker up, paler down
    # brighter and warmer towards the sun than away from it at the same elevation
    s = np.asarray(li.sun_dir)
    az_sun = math.degrees(math.atan2(s[0], -s[2]))
    el_sun = math.degrees(math.asin(s[1]))
    near = _oracle(li, eye, _look(az_sun, el_sun - 12.0)[None])[0]
    away = _oracle(li, eye, _look(az_sun + 180.0, el_sun - 12.0)[None])[0]
    assert near.sum() > away.sum() + 60 and near[0] - near[2] > away[0] - away[2]


def test_low_sun_reddens_and_twilight_is_dark_blue(composer):
    eye = np.array([0.0, 70.0, 0.0])
    li = _inputs(composer, "05:45")  # sun about 0-1 deg up, in the east-north-east
    s = np.asarray(li.sun_dir)
    az_sun = math.degrees(math.atan2(s[0], -s[2]))
    low = _oracle(li, eye, _look(az_sun, 3.0)[None])[0]
    assert low[0] > low[1] > low[2], low  # red-orange glow over the sun
    li = _inputs(composer, "21:05")  # sun about -8 deg: nautical twilight
    assert li.sun_elevation_deg < -6.0
    zen = _oracle(li, eye, _look(0.0, 89.0)[None])[0]
    assert zen[2] > zen[0] and zen.max() < 60, zen  # dark blue


def test_dome_table_matches_the_sky_model():
    """The committed table against a fresh ray-march of the same model at directions off
    the table's nodes, interpolated in view elevation, angle to the sun and sun elevation."""
    model = SkyModel()
    dome, lut = default_dome(), default_lut()
    native_zen = model.radiance(np.array([45.0]), np.array([[0.0, 1.0, 0.0]]))[0, 0] * math.pi
    k = lut.zenith_at(45.0) / native_zen
    rng = np.random.default_rng(3)
    for sun_el in (-4.5, 2.5, 25.0, 55.0):
        table = dome.at(sun_el)
        views = dome_direction(rng.uniform(0, 1, 80), rng.uniform(0.2, 1, 80), sun_el)
        want = model.radiance(np.array([sun_el]), views)[0] * math.pi * k
        from simplugin.sky.oracle import _bilinear_clamped

        c = views @ np.array([math.cos(math.radians(sun_el)), math.sin(math.radians(sun_el)), 0])
        u = np.sqrt(np.sqrt(np.maximum(0.5 - 0.5 * c, 0)))
        got = _bilinear_clamped(table, u, np.sqrt(np.arcsin(views[:, 1]) / (math.pi / 2)))
        rel = np.abs(luminance(got) - luminance(want)) / luminance(want)
        assert np.median(rel) < 0.03 and rel.max() < 0.15, (sun_el, np.median(rel), rel.max())
    # the dome's zenith is the ambient model's zenith (same model, same units)
    for e in (-6.0, 0.0, 10.0, 60.0):
        assert np.allclose(dome.at(e)[-1, 0], lut.zenith_at(e), rtol=0.03)


# --------------------------------------------------------------------------- the haze law


def test_fog_path_length_zenith_crosses_the_layer_horizon_the_visibility():
    eye = np.array([0.0, 30.0, 0.0])
    vis = 5000.0
    beta = KOSCHMIEDER / vis
    # straight up: only the layer above the eye, however far the ray goes
    assert fog_path_m(eye, eye + (0, 1e7, 0)) == pytest.approx(FOG_LAYER_TOP_M - 30.0)
    assert fog_transmittance(eye, eye + (0, 1e7, 0), beta) == pytest.approx(
        math.exp(-beta * (FOG_LAYER_TOP_M - 30.0))
    )
    # 30 deg up: the layer's thickness over sin(30 deg)
    d30 = np.array([math.cos(math.radians(30)), 0.5, 0.0])
    assert fog_path_m(eye, eye + d30 * 1e7) == pytest.approx((FOG_LAYER_TOP_M - 30.0) / 0.5)
    # along the ground: the whole distance; at the visibility 2 % of the contrast is left
    far = eye + (vis, 0.0, 0.0)
    assert fog_path_m(eye, far) == pytest.approx(vis)
    assert fog_transmittance(eye, far, beta) == pytest.approx(0.02, rel=1e-3)
    # an aircraft above the layer looking down crosses the layer only
    high = np.array([0.0, 3000.0, 0.0])
    ground = np.array([4000.0, 0.0, 0.0])
    frac = FOG_LAYER_TOP_M / 3000.0
    assert fog_path_m(high, ground) == pytest.approx(frac * 5000.0)
    assert fog_path_m(high, high + (100.0, 0.0, 0.0)) == 0.0  # level flight above the haze


@pytest.mark.gl
def test_sky_fog_zenith_clear_horizon_fogged(ctx, composer):
    """In the render: at 30 km the zenith keeps nearly all of the dome's colour, the
    horizon is the fog colour; in 200 m fog the zenith is fog too."""
    eye = (0.0, 70.0, 0.0)
    li = _inputs(composer, "12:00")
    t_zen = math.exp(-sky_fog_beta(li.fog_beta) * (FOG_LAYER_TOP_M - 70.0))
    assert t_zen > 0.9
    img, dirs = _render_sky(ctx, li, eye, _look(0.0, 90.0 - 1e-3))
    mid = img[SIZE[1] // 2, SIZE[0] // 2]
    dome_zen = np.round(linear_to_srgb(np.clip(li.sky[-1, -1], 0, 1)) * 255)
    fog = np.round(linear_to_srgb(np.clip(li.fog_colour, 0, 1)) * 255)
    assert np.abs(mid - dome_zen).sum() < np.abs(mid - fog).sum()  # the blue dome shows
    img, dirs = _render_sky(ctx, li, eye, _look(0.0, 0.0))
    row = np.argmin(np.abs(dirs[:, 0, 1]))  # the row closest to the horizon
    assert abs(dirs[row, 0, 1]) < 0.02
    assert np.abs(img[row].mean(0) - fog).max() <= 3  # the horizon is the fog colour
    li = _inputs(composer, "12:00", "fog")
    img, _ = _render_sky(ctx, li, eye, _look(0.0, 90.0 - 1e-3))
    fog = np.round(linear_to_srgb(np.clip(li.fog_colour, 0, 1)) * 255)
    assert np.abs(img[SIZE[1] // 2, SIZE[0] // 2] - fog).max() <= 2


@pytest.mark.gl
def test_geometry_haze_from_above_the_layer(ctx):
    """Scene geometry takes the same law: from 3 km up, a ground quad 5 km away along the
    ray is fogged by the 1 km of layer only."""
    from simplugin.lighting import shade

    grey = np.full((4, 4, 4), 200, np.uint8)
    m = Material("m", grey, grey, ka=1.0, kd=0.0, ks=0.0)
    mesh = quad((4000.0, 0.0, 0.0), (0.0, 0.0, 400.0), (400.0, 0.0, 0.0), 0)
    eye = np.array([0.0, 3000.0, 0.0])
    cam = Camera("c", eye, np.array([4000.0, 0.0, 0.0]), yfov_deg=10.0, znear=10.0, zfar=2e4)
    scene = Scene([m], [mesh], [Node("n", 0)], [cam], {}, Airport())
    beta = KOSCHMIEDER / 2000.0
    li = LightingInputs(
        t_local_s=12 * 3600.0, keyframes=(0.0, 1.0, 86398.0, 86399.0),
        sun_dir=np.array([0.0, 1.0, 0.0]), ipd=np.zeros(3), ips=np.zeros(3),
        fog_beta=beta, fog_colour=np.array([0.6, 0.6, 0.6]),
    )  # fmt: skip
    rows = np.full((5, 24, 3), 0.3, np.float32)
    r = Renderer(ctx, scene, rows)
    target = OffscreenTarget(ctx, (16, 16))
    r.render(target.fbo, cam, (0, 0, 16, 16), li)
    px = target.read().astype(int)[8, 8]
    target.release()
    r.release()
    t = float(fog_transmittance(eye, [4000.0, 0.0, 0.0], beta))
    assert t == pytest.approx(math.exp(-beta * 5000.0 / 3.0), rel=1e-6)
    alb = (200 / 255) ** 2.2  # roughly; the oracle uses the exact decode
    from simplugin.colour import u8_to_linear

    alb = u8_to_linear(np.array([200, 200, 200]))
    want = shade(alb, alb, [0, 1, 0], eye, t_local_s=li.t_local_s, keyframes=li.keyframes,
                 sun_dir=li.sun_dir, ipa=rows[0, 0], ipd=li.ipd, ips=li.ips, ka=1.0, kd=0.0,
                 ks=0.0, fog_factor=t, fog_colour=li.fog_colour)  # fmt: skip
    assert np.abs(px - np.round(np.asarray(want) * 255)).max() <= TOL, (px, want)


def test_sky_unchanged_timestamp_reuses_the_table(composer):
    a = composer.inputs(datetime(2024, 5, 1, 10, 0, tzinfo=timezone.utc), typical_weather("clear"))
    b = composer.inputs(datetime(2024, 5, 1, 10, 0, tzinfo=timezone.utc), typical_weather("clear"))
    assert a.sky is b.sky  # the renderer skips the upload


# --------------------------------------------------------------------------- the disc


@pytest.mark.gl
def test_moon_disc_in_the_sky_matches_oracle(ctx):
    from datetime import date

    comp = FrameComposer(Airport(), fade_s=0.0)
    full = date(2024, 4, 23)  # full moon 2024-04-23 23:49 UTC
    li = comp.inputs(to_utc(full, 3600.0 * 23.5, "Europe/Vienna"), typical_weather("clear"))
    assert li.moon_dir[1] > 0.2 and li.moon_colour.max() > 0.5 and li.moon_phase > 0.97
    eye = (0.0, 70.0, 0.0)
    img, dirs = _render_sky(ctx, li, eye, li.moon_dir, size=SIZE, yfov=2.0)  # 0.08 deg/px
    ok = ~_sun_edge(li, dirs)
    diff = np.abs(img - _oracle(li, eye, dirs))[ok]
    assert diff.max() <= 2
    centre = img[SIZE[1] // 2 - 1 : SIZE[1] // 2 + 1, SIZE[0] // 2 - 1 : SIZE[0] // 2 + 1]
    assert centre.min() > 150  # the disc is bright against the night sky
    assert img[0, 0].max() < 60


# --------------------------------------------------------------------------- the dome mesh

# where the per-vertex dome is hardest to hold (found by sweeping 12 azimuths x 8
# elevations x 9 times of day at 48x48): just outside the sun's cap near a low sun, at the
# horizon, and high up near a high sun
HARD_VIEWS = (
    ("19:00", 270.0, 2.0),
    ("19:00", 300.0, 20.0),
    ("18:00", 300.0, 2.0),
    ("07:00", 90.0, 2.0),
    ("12:00", 210.0, 60.0),
    ("12:00", 330.0, 85.0),
)


@pytest.mark.gl
@pytest.mark.parametrize("hhmm,az,el", HARD_VIEWS)
def test_sky_dome_holds_the_oracle_where_it_changes_fastest(ctx, composer, hhmm, az, el):
    li = _inputs(composer, hhmm)
    eye = (0.0, 70.0, 0.0)
    img, dirs = _render_sky(ctx, li, eye, _look(az, el), size=(48, 48), yfov=60.0)
    ok = ~_sun_edge(li, dirs)
    diff = np.abs(img - _oracle(li, eye, dirs))[ok]
    assert diff.max() <= TOL, f"{hhmm} view {az, el}: {diff.max()}/255"


@pytest.mark.gl
def test_sky_dome_culls_no_chunk_that_shows(ctx, composer):
    """The dome's chunks outside the frustum are skipped: the same pixels as drawing all."""
    from simplugin.render import skypass

    li = _inputs(composer, "09:00")
    eye = (0.0, 70.0, 0.0)
    everything = skypass.DomeMesh.visible_runs
    for az, el, yfov in ((0.0, 0.0, 40.0), (135.0, 45.0, 90.0), (250.0, -30.0, 60.0),
                         (10.0, 89.0, 100.0), (300.0, 5.0, 20.0)):  # fmt: skip
        culled, _ = _render_sky(ctx, li, eye, _look(az, el), size=(64, 36), yfov=yfov)
        skypass.DomeMesh.visible_runs = lambda self, vp: [(0, len(self.indices))]
        try:
            full, _ = _render_sky(ctx, li, eye, _look(az, el), size=(64, 36), yfov=yfov)
        finally:
            skypass.DomeMesh.visible_runs = everything
        np.testing.assert_array_equal(culled, full, err_msg=f"view {az, el, yfov}")


def test_sky_dome_mesh_is_closed_and_its_cones_bound_their_chunks():
    from simplugin.render.skypass import DOME_AZIMUTHS, DOME_RINGS_DEG, dome_mesh

    d = dome_mesh()
    assert int(d.count.sum()) == len(d.indices) == (len(DOME_RINGS_DEG) - 1) * DOME_AZIMUTHS * 6
    assert np.allclose(np.linalg.norm(d.vertices, axis=1), 1.0, atol=1e-6)
    for f, c, axis, s in zip(d.first, d.count, d.axis, d.sin_radius, strict=True):
        v = d.vertices[d.indices[f : f + c]]
        cos_r = math.sqrt(1.0 - s * s) if s < 1.0 else -1.0
        assert (v @ axis).min() >= cos_r - 1e-6


@pytest.mark.gl
def test_the_suns_fan_is_kept_while_the_sun_moves_less_than_its_slack(ctx, composer):
    """A cap's fan is made again only once the sun has moved CAP_SLACK_DEG from its centre
    (render/skypass.py); the fan held meanwhile still covers the glow: every frame, looking
    at the sun while it moves 0.02 deg a frame, matches the oracle."""
    import dataclasses

    from simplugin.render.skypass import CAP_SLACK_DEG, SUN_CAP_DEG

    li0 = _inputs(composer, "19:30")  # a low sun, shining
    assert float(np.max(li0.sun_colour)) > 0.0
    sun0 = np.asarray(li0.sun_dir, float)
    eye = np.array([0.0, 70.0, 0.0])
    scene = _scene(eye)
    cam = scene.cameras[0]
    cam.target = eye + sun0
    r = Renderer(ctx, scene, np.full((5, 24, 3), 0.2, np.float32), sky_dome=SKY_DOME)
    target = OffscreenTarget(ctx, SIZE)
    slack = math.radians(CAP_SLACK_DEG[SUN_CAP_DEG])
    fans = []
    for k in range(12):
        a = math.radians(0.02 * k)  # about the vertical axis
        c, s = math.cos(a), math.sin(a)
        sun = np.array([c * sun0[0] + s * sun0[2], sun0[1], -s * sun0[0] + c * sun0[2]])
        li = dataclasses.replace(li0, sun_dir=sun)
        r.render(target.fbo, cam, (0, 0, *SIZE), li)
        centre = np.asarray(r.sky._fans[0][0])
        assert math.acos(min(1.0, float(centre @ sun))) <= slack + 1e-9
        if not any(f is r.sky._fans for f in fans):
            fans.append(r.sky._fans)
        img = target.read().astype(int)
        dirs = _pixel_dirs(cam.projection_matrix(SIZE[0] / SIZE[1]), cam.view_matrix(), SIZE)
        diff = np.abs(img - _oracle(li, eye, dirs))[~_sun_edge(li, dirs)]
        assert diff.max() <= TOL, f"frame {k}: {diff.max()}/255"
    # made at 0, 0.06, 0.12 and 0.18 deg: the first step past 0.05 deg each time
    assert len(fans) == 4
    target.release()
    r.release()
