"""The renderer and the numpy oracle against values computed by hand (issue 17).

``tests/test_render_oracle.py`` compares the GPU with ``simplugin.lighting``, which
follows the shader step by step: a mistake made in both (Phong for Blinn-Phong, a
dropped texel-centre offset) passes there. Here the expected numbers come from the
paper's equations written out for exact cases, with sRGB encoded by the IEC 61966-2-1
formula written out below, not by the project's code. Each case is checked against
both the oracle and read-back pixels.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from simplugin.frame import LightingInputs
from simplugin.lighting import day_diff, day_weight, sample_ambient, shade
from simplugin.render.offscreen import OffscreenTarget
from simplugin.render.renderer import Renderer
from simplugin.scene.model import Airport, Camera, Material, Node, Scene
from simplugin.scene.primitives import quad
from simplugin.sun import PAPER_KEYFRAMES

H = 3600.0
TOL = 2  # /255, the oracle tests' tolerance
NOON_KEYS = (5.5 * H, 7.5 * H, 18.5 * H, 20.5 * H)


def srgb_encode(c: float) -> float:
    """IEC 61966-2-1, written out here on purpose (independent of simplugin.colour)."""
    c = min(max(c, 0.0), 1.0)
    return 12.92 * c if c <= 0.0031308 else 1.055 * c ** (1 / 2.4) - 0.055


def srgb_decode(v8: int) -> float:
    v = v8 / 255.0
    return v / 12.92 if v <= 0.04045 else ((v + 0.055) / 1.055) ** 2.4


def u8(linear) -> np.ndarray:
    return np.array([round(srgb_encode(float(c)) * 255) for c in linear])


def hhmm(s: str) -> float:
    h, m = s.split(":")
    return int(h) * H + int(m) * 60.0


# --------------------------------------------------------------------------- the rig

EYE_DIST = 200.0  # far eye, orthographic view: V = +Z within 0.05 degree at the centre
SIZE = (32, 32)
CENTRE = (slice(12, 20), slice(12, 20))  # the middle 8x8 pixels


def _ortho(half: float = 1.0, n: float = 1.0, f: float = 400.0) -> np.ndarray:
    m = np.eye(4)
    m[0, 0] = m[1, 1] = 1.0 / half
    m[2, 2], m[2, 3] = -2.0 / (f - n), -(f + n) / (f - n)
    return m


def _solid(rgb) -> np.ndarray:
    img = np.empty((8, 8, 4), np.uint8)
    img[..., :3] = rgb
    img[..., 3] = 255
    return img


def _scene(normal, day_rgb, night_rgb, **mat) -> Scene:
    """A 2x2 quad through the origin facing ``normal``, seen along -Z from far away."""
    n = np.asarray(normal, float)
    n /= np.linalg.norm(n)
    right = np.cross((0.0, 1.0, 0.0), n)
    right /= np.linalg.norm(right)
    up = np.cross(n, right)
    m = Material("m", _solid(day_rgb), _solid(night_rgb), **mat)
    cam = Camera(
        "c", np.array([0.0, 0.0, EYE_DIST]), np.zeros(3), yfov_deg=40, znear=1.0, zfar=400.0
    )
    return Scene(
        [m], [quad((0, 0, 0), right * 1.5, up * 1.5, 0)], [Node("n", 0)], [cam], {}, Airport()
    )


def _inputs(t, keys, sun_dir, ipd, ips) -> LightingInputs:
    return LightingInputs(
        t_local_s=t,
        keyframes=keys,
        sun_dir=np.asarray(sun_dir, float) / np.linalg.norm(sun_dir),
        ipd=np.asarray(ipd, float),
        ips=np.asarray(ips, float),
    )


def _render_centre(ctx, scene, rows, li) -> np.ndarray:
    r = Renderer(ctx, scene, rows)
    target = OffscreenTarget(ctx, SIZE)
    try:
        r.render(target.fbo, scene.cameras[0], (0, 0, *SIZE), li, projection=_ortho())
        img = target.read().astype(int)
    finally:
        target.release()
        r.release()
    centre = img[CENTRE].reshape(-1, 3)
    assert np.ptp(centre, axis=0).max() <= 1, "the centre of the quad should be uniform"
    return centre[0]


def _const_rows(ipa, n: int = 24) -> np.ndarray:
    return np.broadcast_to(np.asarray(ipa, np.float32), (5, n, 3)).copy()


# --------------------------------------------------------------------------- Eq. 5 by hand

# Day albedo sRGB (200, 160, 120); its linear values from the formula above.
DAY = (200, 160, 120)
ALBEDO = np.array([srgb_decode(v) for v in DAY])
IPA = np.array([0.20, 0.22, 0.25])
IPD = np.array([0.60, 0.55, 0.50])
IPS = np.array([0.70, 0.70, 0.60])
KA, KD, KS, N_EXP = 0.5, 0.8, 0.5, 4.0

# (name, surface normal, sun direction, N.L, N.H) with V = +Z (towards the far eye).
# Blinn-Phong: H = normalize(L + V). For the sun 60 degrees off the normal, H lies
# half-way, 30 degrees off: N.H = cos 30 (Phong's R.V would be cos 60 = 0.5).
# For the normal along the half vector of L (60 deg) and V, N.L = cos 30 and N.H = 1.
S60 = (math.sin(math.radians(60)), 0.0, math.cos(math.radians(60)))
H30 = (math.sin(math.radians(30)), 0.0, math.cos(math.radians(30)))
EQ5_CASES = [
    ("sun along the normal", (0, 0, 1), (0, 0, 1), 1.0, 1.0),
    ("sun 60 degrees off the normal", (0, 0, 1), S60, 0.5, math.cos(math.radians(30))),
    ("normal on the half vector", H30, S60, math.cos(math.radians(30)), 1.0),
    # Eq. 5 as the paper writes it has no N.L > 0 gate on the specular term:
    # L + V = (0, 0.6, 0.2), so N.H = 0.2 / sqrt(0.4) while N.L clamps to 0.
    ("sun behind the surface", (0, 0, 1), (0.0, 0.6, -0.8), 0.0, 0.2 / math.sqrt(0.4)),
]


def _eq5_by_hand(ndotl: float, ndoth: float) -> np.ndarray:
    return KA * IPA * ALBEDO + KD * IPD * ndotl * ALBEDO + KS * IPS * ndoth**N_EXP


@pytest.mark.parametrize("name,normal,sun,ndotl,ndoth", EQ5_CASES, ids=[c[0] for c in EQ5_CASES])
def test_eq5_oracle_equals_hand_values(name, normal, sun, ndotl, ndoth):
    want = _eq5_by_hand(ndotl, ndoth)
    got = day_diff(ALBEDO, normal, (0, 0, 1), sun, IPA, IPD, IPS, KA, KD, KS, N_EXP)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)


@pytest.mark.gl
@pytest.mark.parametrize("name,normal,sun,ndotl,ndoth", EQ5_CASES, ids=[c[0] for c in EQ5_CASES])
def test_eq5_gpu_equals_hand_values(ctx, name, normal, sun, ndotl, ndoth):
    want = u8(_eq5_by_hand(ndotl, ndoth))
    scene = _scene(normal, DAY, (0, 0, 0), ka=KA, kd=KD, ks=KS, shininess=N_EXP)
    li = _inputs(12 * H, NOON_KEYS, sun, IPD, IPS)  # noon: Eq. 6 weight 1, day colour only
    got = _render_centre(ctx, scene, _const_rows(IPA), li)
    assert np.abs(got - want).max() <= TOL, f"{name}: GPU {got}, by hand {want}"


def test_phong_would_differ_from_blinn_phong_in_these_cases():
    """Guard the guard: the 60-degree case separates the two models by far more than
    the tolerance, so a switch to Phong (R.V = cos 60) cannot pass the tests above."""
    phong = KA * IPA * ALBEDO + KD * IPD * 0.5 * ALBEDO + KS * IPS * 0.5**N_EXP
    assert np.abs(u8(phong) - u8(_eq5_by_hand(0.5, math.cos(math.radians(30))))).max() > 20


# --------------------------------------------------------------------------- ambient texel centres

N_COL = 24  # one column an hour: column j is centred at (j + 0.5) hours


def _stripe_rows() -> np.ndarray:
    """Alternate columns bright and dark, and every column a distinct value, so both a
    missing half-texel offset and an off-by-one column show."""
    rows = np.zeros((5, N_COL, 3), np.float32)
    j = np.arange(N_COL)
    rows[0, :, 0] = 0.05 + 0.5 * (j % 2) + 0.01 * j
    rows[0, :, 1] = 0.10 + 0.3 * (j % 2)
    rows[0, :, 2] = 0.02 + 0.02 * j
    return rows


# (time of day, expected Ipa of row 0 as an expression of the table's columns)
AMBIENT_CASES = [
    ("centre of column 0", 0.5 * H, lambda r: r[0]),
    ("centre of column 7", 7.5 * H, lambda r: r[7]),
    ("centre of column 23", 23.5 * H, lambda r: r[23]),
    ("midpoint of columns 7 and 8", 8.0 * H, lambda r: 0.5 * (r[7] + r[8])),
    ("quarter from column 12 to 13", 12.75 * H, lambda r: 0.75 * r[12] + 0.25 * r[13]),
    ("midnight, between columns 23 and 0", 0.0, lambda r: 0.5 * (r[23] + r[0])),
]


@pytest.mark.parametrize("name,t,expect", AMBIENT_CASES, ids=[c[0] for c in AMBIENT_CASES])
def test_ambient_lookup_oracle_at_centres_and_midpoints(name, t, expect):
    rows = _stripe_rows()
    np.testing.assert_allclose(sample_ambient(rows, t, 0), expect(rows[0]), atol=1e-6)
    every = sample_ambient(rows, t, slice(None))  # all the rows at once (the frame's sky)
    np.testing.assert_array_equal(every, [sample_ambient(rows, t, r) for r in range(len(rows))])


@pytest.mark.gl
@pytest.mark.parametrize("name,t,expect", AMBIENT_CASES, ids=[c[0] for c in AMBIENT_CASES])
def test_ambient_lookup_gpu_at_centres_and_midpoints(ctx, name, t, expect):
    rows = _stripe_rows()
    # White albedo, ambient only: the pixel is sRGB(Ipa). Keyframes that make every
    # time of day full day (polar day), so Eq. 6 does not mix the night texture in.
    scene = _scene((0, 0, 1), (255, 255, 255), (0, 0, 0), ka=1.0, kd=0.0, ks=0.0, shininess=8.0)
    li = _inputs(t, (0.0, 0.0, 86400.0, 86400.0), (0, 0, 1), (0, 0, 0), (0, 0, 0))
    got = _render_centre(ctx, scene, rows, li)
    want = u8(expect(rows[0]))
    assert np.abs(got - want).max() <= TOL, f"{name}: GPU {got}, by hand {want}"


# --------------------------------------------------------------------------- the paper's figures

# The paper's clock keyframes (05:30, 07:30, 18:30, 20:30) and its five figure times,
# with the Eq. 6 day weight worked out by hand.
PAPER_TIMES = [
    ("05:00", 0.0),  # before t2: night texture only
    ("06:20", 50 / 120),  # 50 of the 120 dawn minutes
    ("12:00", 1.0),  # between t4 and t6: lit day colour only
    ("19:30", 60 / 120),  # 60 of the 120 dusk minutes left
    ("22:30", 0.0),  # after t7: night texture only
]
PAPER_KEYS = tuple(hhmm(PAPER_KEYFRAMES[k]) for k in ("t2", "t4", "t6", "t7"))


def test_paper_keyframes_are_the_stated_clock_times():
    assert PAPER_KEYS == (5.5 * H, 7.5 * H, 18.5 * H, 20.5 * H)


@pytest.mark.parametrize("clock,weight", PAPER_TIMES, ids=[c[0] for c in PAPER_TIMES])
def test_paper_figure_times_oracle_weight(clock, weight):
    assert day_weight(hhmm(clock), *PAPER_KEYS) == pytest.approx(weight, abs=1e-12)


NIGHT = (250, 190, 60)


@pytest.mark.gl
@pytest.mark.parametrize("clock,weight", PAPER_TIMES, ids=[c[0] for c in PAPER_TIMES])
def test_paper_figure_times_gpu_blend(ctx, clock, weight):
    # Ambient only with Ipa = 1 and ka = 1: the lit day colour is the albedo itself,
    # so the pixel is sRGB(night * (1 - w) + day * w) with w stated above.
    day = np.array([srgb_decode(v) for v in DAY])
    night = np.array([srgb_decode(v) for v in NIGHT])
    want = u8(night * (1 - weight) + day * weight)
    scene = _scene((0, 0, 1), DAY, NIGHT, ka=1.0, kd=0.0, ks=0.0, shininess=8.0)
    li = _inputs(hhmm(clock), PAPER_KEYS, (0, 0, 1), (0, 0, 0), (0, 0, 0))
    got = _render_centre(ctx, scene, _const_rows((1.0, 1.0, 1.0)), li)
    assert np.abs(got - want).max() <= TOL, f"{clock}: GPU {got}, by hand {want}"
    oracle = shade(
        day,
        night,
        (0, 0, 1),
        (0, 0, 1),
        t_local_s=hhmm(clock),
        keyframes=PAPER_KEYS,
        sun_dir=(0, 0, 1),
        ipa=np.ones(3),
        ipd=np.zeros(3),
        ips=np.zeros(3),
        ka=1.0,
        kd=0.0,
        ks=0.0,
    )
    assert np.abs(np.round(oracle * 255) - want).max() <= 1
