"""Read-back pixels of the GL renderer against the numpy oracle (simplugin.lighting):
paper Eq. 5 and Eq. 6, flat quads and spheres, many times of day."""

from __future__ import annotations

import numpy as np
import pytest

from simplugin.colour import u8_to_linear
from simplugin.frame import LightingInputs
from simplugin.lighting import ambient_at, day_weight, day_weight_at, shade
from simplugin.render.offscreen import OffscreenTarget
from simplugin.render.renderer import Renderer
from simplugin.scene.model import Airport, Camera, Material, Node, Scene
from simplugin.scene.primitives import quad, uv_sphere

H = 3600.0
KEYS = (5.5 * H, 7.5 * H, 18.5 * H + 600, 20.5 * H)  # t2, t4, t6, t7
TOL = 2  # /255 per channel

# Day and night textures: four flat quadrants with different colours (sRGB uint8).
DAY_Q = [(200, 180, 150), (90, 140, 210), (240, 240, 240), (30, 120, 60)]
NIGHT_Q = [(255, 210, 130), (10, 10, 20), (60, 40, 20), (0, 0, 0)]
TEX = 64


def _quadrants(cols) -> np.ndarray:
    img = np.empty((TEX, TEX, 4), np.uint8)
    img[..., 3] = 255
    h = TEX // 2
    img[:h, :h, :3], img[:h, h:, :3] = cols[0], cols[1]
    img[h:, :h, :3], img[h:, h:, :3] = cols[2], cols[3]
    return img


def _ambient_rows(n: int = 96, detail: float = 0.05) -> np.ndarray:
    """A synthetic 24 h ambient table, 5 weather rows, linear RGB, with texel-scale
    detail (alternate columns differ) so a misplaced texel centre shows."""
    t = (np.arange(n) + 0.5) / n
    base = np.clip(np.sin(np.pi * (t - 0.25) * 2) * 0.5 + 0.25, 0.0, None)
    rows = np.empty((5, n, 3), np.float32)
    for r in range(5):
        k = 1.0 - 0.15 * r
        rows[r, :, 0] = base * k * (1.0 + 0.2 * np.cos(2 * np.pi * t))
        rows[r, :, 1] = base * k
        rows[r, :, 2] = base * k * (0.8 + 0.1 * r)
    rows += 0.002 + detail * (np.arange(n) % 2)[None, :, None]
    return rows


def _inputs(t: float, sun_dir, weather=(0, 0, 0.0), fog_beta=0.0) -> LightingInputs:
    sd = np.asarray(sun_dir, float)
    return LightingInputs(
        t_local_s=t,
        keyframes=KEYS,
        sun_dir=sd / np.linalg.norm(sd),
        ipd=np.array([0.9, 0.85, 0.75]),
        ips=np.array([0.8, 0.8, 0.7]),
        weather=weather,
        fog_beta=fog_beta,
        fog_colour=np.array([0.3, 0.32, 0.35]),
    )


MAT = dict(ka=0.8, kd=0.9, ks=0.3, shininess=24.0)


def _scene(mesh) -> Scene:
    m = Material("m", _quadrants(DAY_Q), _quadrants(NIGHT_Q), **MAT)
    cam = Camera("c", np.array([0.0, 0.0, 5.0]), np.zeros(3), yfov_deg=40, znear=0.1, zfar=100)
    return Scene([m], [mesh], [Node("n", 0)], [cam], {}, Airport())


def _ortho(half: float, n: float = 0.1, f: float = 100.0) -> np.ndarray:
    m = np.eye(4)
    m[0, 0] = m[1, 1] = 1.0 / half
    m[2, 2], m[2, 3] = -2.0 / (f - n), -(f + n) / (f - n)
    return m


@pytest.fixture(scope="module")
def rows():
    return _ambient_rows()


def _render(ctx, scene, rows, inputs, size, projection=None):
    r = Renderer(ctx, scene, rows)
    target = OffscreenTarget(ctx, size)
    cam = scene.cameras[0]
    r.render(target.fbo, cam, (0, 0, *size), inputs, projection=projection)
    img = target.read().astype(int)
    target.release()
    r.release()
    return img


# 48 times spread over the day, plus each keyframe, one second either side, and midnight.
TIMES = sorted(
    set(
        [i * 1800.0 + 17.0 for i in range(48)]
        + [k + d for k in KEYS for d in (-1.0, 0.0, 1.0)]
        + [86399.9, 0.0]
    )
)


class QuadRig:
    """A 64x64 orthographic view of a 2x2 quad tilted 35 degrees about X, sun from the upper right."""

    size = (64, 64)
    sun = (0.5, 0.6, 0.62)

    def __init__(self):
        a = np.radians(35)
        self.right = np.array([1.0, 0.0, 0.0])
        self.up = np.array([0.0, np.cos(a), np.sin(a)])
        self.mesh = quad((0, 0, 0), self.right, self.up, 0)
        self.normal = np.cross(self.right, self.up)
        # The quad's projection fills x in [-1, 1] and y in [-cos a, cos a]; the ortho
        # box of half-size 1 maps pixel centres back onto the quad's (s, t) in [-1, 1].
        px = (np.arange(64) + 0.5) / 64 * 2 - 1
        X, Y = np.meshgrid(px, -px)  # image row 0 is the top
        self.s, self.t = X, Y / np.cos(a)
        self.inside = (np.abs(self.t) < 0.97) & (np.abs(self.s) < 0.97)
        # Keep away from quadrant seams where texture filtering mixes colours.
        self.inside &= (np.abs(self.s) > 0.08) & (np.abs(self.t) > 0.08)
        self.world = X[..., None] * self.right + self.t[..., None] * self.up
        # Texture coordinates u = (s+1)/2, v = (t+1)/2; v = 0 at the image bottom.
        q = np.where(self.t > 0, 0, 2) + np.where(self.s > 0, 1, 0)
        self.day = u8_to_linear(np.array(DAY_Q)[q])
        self.night = u8_to_linear(np.array(NIGHT_Q)[q])

    def oracle(self, rows, li: LightingInputs, eye) -> np.ndarray:
        ipa = ambient_at(rows, li.t_local_s, *li.weather)
        dist = np.linalg.norm(eye - self.world, axis=-1)
        out = shade(
            self.day,
            self.night,
            np.broadcast_to(self.normal, self.world.shape),
            eye - self.world,
            t_local_s=li.t_local_s,
            keyframes=li.keyframes,
            sun_dir=li.sun_dir,
            ipa=ipa,
            ipd=li.ipd,
            ips=li.ips,
            ka=MAT["ka"],
            kd=MAT["kd"],
            ks=MAT["ks"],
            n=MAT["shininess"],
            fog_factor=np.exp(-li.fog_beta * dist),
            fog_colour=li.fog_colour,
        )
        return np.round(out * 255).astype(int)


@pytest.fixture(scope="module")
def quad_rig():
    return QuadRig()


@pytest.mark.gl
def test_quad_matches_oracle_through_the_day(ctx, rows, quad_rig):
    scene = _scene(quad_rig.mesh)
    eye = scene.cameras[0].eye
    r = Renderer(ctx, scene, rows)
    target = OffscreenTarget(ctx, quad_rig.size)
    worst = 0
    for t in TIMES:
        li = _inputs(t, quad_rig.sun)
        r.render(target.fbo, scene.cameras[0], (0, 0, 64, 64), li, projection=_ortho(1.0))
        img = target.read().astype(int)
        ref = quad_rig.oracle(rows, li, eye)
        diff = np.abs(img - ref)[quad_rig.inside]
        worst = max(worst, int(diff.max()))
        assert diff.max() <= TOL, f"t={t:.1f}s: max diff {diff.max()}/255"
    target.release()
    r.release()
    assert quad_rig.inside.sum() > 2000  # the comparison covered most of the quad
    print(f"worst difference over {len(TIMES)} times: {worst}/255")


@pytest.mark.gl
def test_quad_weather_crossfade_and_fog_match_oracle(ctx, rows, quad_rig):
    scene = _scene(quad_rig.mesh)
    eye = scene.cameras[0].eye
    for t, weather, beta in [
        (12 * H, (0, 3, 0.25), 0.0),
        (6.5 * H, (1, 2, 0.7), 0.0),
        (12 * H, (4, 4, 0.0), 3.912 / 8.0),  # 8 m visibility: strong fog at ~5 m
        (19.4 * H, (0, 4, 0.5), 3.912 / 20.0),
    ]:
        li = _inputs(t, quad_rig.sun, weather, beta)
        img = _render(ctx, scene, rows, li, quad_rig.size, projection=_ortho(1.0))
        ref = quad_rig.oracle(rows, li, eye)
        diff = np.abs(img - ref)[quad_rig.inside]
        assert diff.max() <= TOL, f"t={t}, weather={weather}, beta={beta}: {diff.max()}/255"


@pytest.mark.gl
def test_sphere_matches_oracle(ctx, rows):
    """A lit sphere in perspective: per-pixel normals, view vectors and specular highlights."""
    size = (96, 96)
    radius = 1.2
    scene = _scene(uv_sphere(radius, 0, segments=160, rings=80))
    # Single-colour textures so texture filtering at the poles does not matter.
    scene.materials[0].day = np.full((8, 8, 4), (180, 150, 120, 255), np.uint8)
    scene.materials[0].night = np.full((8, 8, 4), (250, 200, 90, 255), np.uint8)
    cam = scene.cameras[0]
    P = cam.projection_matrix(1.0)
    Vm = cam.view_matrix()
    inv = np.linalg.inv(P @ Vm)
    px = (np.arange(size[0]) + 0.5) / size[0] * 2 - 1
    X, Y = np.meshgrid(px, -px)
    near = np.stack([X, Y, -np.ones_like(X), np.ones_like(X)], -1) @ inv.T
    far = np.stack([X, Y, np.ones_like(X), np.ones_like(X)], -1) @ inv.T
    near, far = near[..., :3] / near[..., 3:], far[..., :3] / far[..., 3:]
    d = far - near
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    o = cam.eye
    b = np.sum(d * o, -1)
    c = o @ o - radius**2
    disc = b**2 - c
    hit = disc > 0
    tt = -b - np.sqrt(np.where(hit, disc, 0))
    pts = o + d * tt[..., None]
    n = pts / radius
    facing = np.sum(n * -d, -1)
    mask = hit & (facing > 0.3)  # away from the silhouette
    day = u8_to_linear(np.array([180, 150, 120]))
    night = u8_to_linear(np.array([250, 200, 90]))
    sun = (0.4, 0.5, 0.75)
    for t in [4 * H, 6.0 * H, 7.5 * H, 12 * H, 15.25 * H, 19.0 * H, 21 * H]:
        li = _inputs(t, sun)
        img = _render(ctx, scene, rows, li, size)
        ipa = ambient_at(rows, t, 0, 0, 0.0)
        ref = shade(
            day,
            night,
            n,
            o - pts,
            t_local_s=t,
            keyframes=KEYS,
            sun_dir=li.sun_dir,
            ipa=ipa,
            ipd=li.ipd,
            ips=li.ips,
            ka=MAT["ka"],
            kd=MAT["kd"],
            ks=MAT["ks"],
            n=MAT["shininess"],
        )
        ref = np.round(ref * 255).astype(int)
        diff = np.abs(img - ref)[mask]
        assert mask.sum() > 3000
        assert diff.max() <= TOL, f"t={t / H:.2f} h: max diff {diff.max()}/255"


def test_day_weight_is_continuous_and_periodic():
    minutes = np.arange(0, 24 * 60 + 1) * 60.0
    w = day_weight(minutes, *KEYS)
    steps = np.abs(np.diff(w))
    slope = 60.0 / min(KEYS[1] - KEYS[0], KEYS[3] - KEYS[2])
    # No jump anywhere: the largest change between consecutive minutes is the ramp's slope.
    assert steps.max() <= slope + 1e-12
    assert w[0] == w[-1] == 0.0  # 00:00 and 24:00 agree (night)
    assert day_weight(86399.999, *KEYS) == pytest.approx(day_weight(0.0, *KEYS), abs=1e-6)
    for k in KEYS:
        assert abs(day_weight(k - 1e-6, *KEYS) - day_weight(k, *KEYS)) < 1e-6
    assert day_weight(12 * H, *KEYS) == 1.0
    assert day_weight(3 * H, *KEYS) == 0.0


def test_the_scalar_day_weight_equals_the_array_one():
    """day_weight_at (plain floats, per frame) against day_weight at every minute of the day
    and beyond it, for an ordinary day, a dusk ramp past midnight, polar day and polar night."""
    t = np.arange(-24 * 60, 48 * 60 + 1) * 60.0 + 0.5
    for keys in (KEYS, (5 * H, 7 * H, 22 * H, 25 * H), (0.0, 0.0, 24 * H, 24 * H), (3 * H,) * 4):
        expected = day_weight(t, *keys)
        got = np.array([day_weight_at(x, keys) for x in t])
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12)


def test_day_weight_wraps_midnight_and_polar_cases():
    # Dusk ramp crossing midnight (a high-latitude summer): t7 after 24:00.
    keys = (3 * H, 5 * H, 22 * H, 25 * H)
    assert day_weight(23.5 * H, *keys) == pytest.approx(0.5)
    assert day_weight(0.5 * H, *keys) == pytest.approx(1 / 6)
    assert day_weight(2 * H, *keys) == 0.0
    # Polar day and polar night.
    assert np.all(day_weight(np.arange(0, 86400, 600.0), 0.0, 0.0, 86400.0, 86400.0) == 1.0)
    assert np.all(day_weight(np.arange(0, 86400, 600.0), 7 * H, 7 * H, 7 * H, 7 * H) == 0.0)
    with pytest.raises(ValueError):
        day_weight(0.0, 5 * H, 4 * H, 18 * H, 20 * H)


@pytest.mark.gl
def test_gpu_blend_follows_eq6_minute_by_minute_through_dawn(ctx, quad_rig):
    """Consecutive minutes through the dawn ramp: the rendered colour moves by at most
    the ramp's slope times the day/night difference (no jumps at t2 or t4)."""
    rows = _ambient_rows(1440, detail=0.0)
    scene = _scene(quad_rig.mesh)
    eye = scene.cameras[0].eye
    r = Renderer(ctx, scene, rows)
    target = OffscreenTarget(ctx, quad_rig.size)
    prev = None
    for minute in range(int(KEYS[0] // 60) - 3, int(KEYS[1] // 60) + 4, 3):
        li = _inputs(minute * 60.0, quad_rig.sun)
        r.render(target.fbo, scene.cameras[0], (0, 0, 64, 64), li, projection=_ortho(1.0))
        img = target.read().astype(int)
        ref = quad_rig.oracle(rows, li, eye)
        assert np.abs(img - ref)[quad_rig.inside].max() <= TOL
        if prev is not None:
            # 3 minutes at 1/120 per minute: at most 2.5% of the full 255 range, plus rounding.
            assert np.abs(img - prev)[quad_rig.inside].max() <= 0.025 * 255 + 2
        prev = img
    target.release()
    r.release()
