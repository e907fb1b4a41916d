"""Airport light points (simplugin.render.lights, shaders/lightpoints.glsl): real EGL
renders read back, against Allard's law in numpy; the lights in the committed airport."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from simplugin.errors import SceneError
from simplugin.frame import LightingInputs
from simplugin.render.lights import (
    THRESHOLD_NIGHT_LUX,
    light_state,
    point_brightness,
    visual_range_m,
)
from simplugin.render.offscreen import OffscreenTarget
from simplugin.render.renderer import Renderer
from simplugin.scene.lights import LightGroup, lights_from_json
from simplugin.scene.model import Airport, Camera, Material, Node, Scene
from simplugin.scene.primitives import quad
from simplugin.weather import KOSCHMIEDER

H = 3600.0
KEYS = (5.5 * H, 7.5 * H, 18.5 * H, 20.5 * H)  # t2, t4, t6, t7
SIZE = (640, 360)
EYE = np.array([0.0, 30.0, 0.0])


def _li(t: float, visibility_m: float | None = None) -> LightingInputs:
    return LightingInputs(
        t_local_s=t, keyframes=KEYS, sun_dir=np.array([0.0, 1.0, 0.0]), ipd=np.zeros(3),
        ips=np.zeros(3), fog_beta=0.0 if visibility_m is None else KOSCHMIEDER / visibility_m,
        fog_colour=np.zeros(3), zenith=np.zeros(3), horizon=np.zeros(3),
    )  # fmt: skip


def _scene(lights: list[LightGroup]) -> Scene:
    """A dark ground 8 km x 8 km, a camera 30 m up looking north (-Z), light points."""
    px = np.full((4, 4, 4), (40, 40, 40, 255), np.uint8)
    night = np.full((4, 4, 4), (0, 0, 0, 255), np.uint8)
    m = Material("g", px, night)
    mesh = quad((0.0, 0.0, -3000.0), (4000.0, 0.0, 0.0), (0.0, 0.0, 4000.0), 0)
    cam = Camera("c", EYE, np.array([0.0, 25.0, -1000.0]), yfov_deg=40.0, znear=1.0, zfar=2e4)
    return Scene([m], [mesh], [Node("g", 0)], [cam], {}, Airport(), lights=lights)


def _render(ctx, scene, li, sim_time_s=0.0) -> np.ndarray:
    r = Renderer(ctx, scene, np.full((5, 24, 3), 0.05, np.float32))
    target = OffscreenTarget(ctx, SIZE)
    r.render(target.fbo, scene.cameras[0], (0, 0, *SIZE), li, sim_time_s)
    img = target.read().astype(int)
    calls = r.stats.draw_calls
    target.release()
    r.release()
    return img, calls


def _edge_light(dist_m: float, cd: float = 2000.0) -> LightGroup:
    return LightGroup("runway_edge", [[8.0, 0.35, -dist_m]], (1.0, 0.93, 0.78), cd, 3.0)


@pytest.fixture(scope="module")
def dark(gl_handle):
    img, _ = _render(gl_handle.ctx, _scene([]), _li(23 * H))
    return img


@pytest.mark.gl
@pytest.mark.parametrize("dist", [500.0, 1000.0, 2000.0, 3000.0])
def test_light_visible_as_a_point_in_clear_night_air(ctx, dark, dist):
    img, calls = _render(ctx, _scene([_edge_light(dist)]), _li(23 * H))
    lit = np.abs(img - dark).sum(-1) > 30
    assert 1 <= lit.sum() <= 30, f"{dist} m: {lit.sum()} pixels lit"  # a point, not a smear
    ys, xs = np.nonzero(lit)
    assert xs.max() - xs.min() <= 4 and ys.max() - ys.min() <= 4
    b = point_brightness([[8.0, 0.35, -dist]], 2000.0, EYE, 0.0, 1000.0, THRESHOLD_NIGHT_LUX)
    assert b[0] > 0.5  # Allard: 2000 cd at 3 km is 2.2e-4 lx, 280x the night threshold
    assert int(img[lit].max()) >= 120


@pytest.mark.gl
def test_off_at_noon_in_clear_weather_on_in_fog(ctx):
    scene = _scene([_edge_light(150.0)])
    noon_clear = _li(12 * H, 30000.0)
    on, _, _ = light_state(noon_clear)
    assert not on
    img, calls = _render(ctx, scene, noon_clear)
    ref, calls0 = _render(ctx, _scene([]), noon_clear)
    assert np.array_equal(img, ref) and calls == calls0  # not drawn at all
    # low visibility: on all day, at the day brightness step against the day threshold
    fog = _li(12 * H, 200.0)
    assert light_state(fog)[0]
    img, _ = _render(ctx, scene, fog)
    ref, _ = _render(ctx, _scene([]), fog)
    assert (np.abs(img - ref).sum(-1) > 30).sum() >= 1


@pytest.mark.gl
def test_one_km_visibility_far_lights_gone(ctx, dark):
    """At 1 km visibility Allard gives a 2000 cd light a visual range of about 1.7 km at
    night: the light at 1 km shows, the ones at 2.5 and 3 km are gone."""
    rng = visual_range_m(2000.0, 1000.0, THRESHOLD_NIGHT_LUX)
    assert 1500.0 < rng < 1900.0
    li = _li(23 * H, 1000.0)
    img, _ = _render(ctx, _scene([_edge_light(1000.0)]), li)
    assert (np.abs(img - dark).sum(-1) > 30).sum() >= 1
    for dist in (2500.0, 3000.0):
        img, _ = _render(ctx, _scene([_edge_light(dist)]), li)
        assert np.array_equal(img, dark), dist
    b = point_brightness([[0, 0.35, -2500.0]], 2000.0, EYE, KOSCHMIEDER / 1000, 1000.0, 8e-7)
    assert b[0] == 0.0


@pytest.mark.gl
def test_dusk_weight_fades_the_lights_in(ctx, dark):
    """Through dusk (Eq. 6 weight 1 -> 0) the threshold falls from day to night: a far
    light appears as the sky darkens."""
    scene = _scene([_edge_light(3000.0, cd=200.0)])
    seen = []
    for t in (18.6 * H, 19.5 * H, 20.4 * H, 21 * H):
        img, _ = _render(ctx, scene, _li(t))
        seen.append(int((np.abs(img - dark).sum(-1) > 30).sum()))
    assert seen[0] == 0 and seen[-1] >= 1 and seen == sorted(seen), seen


@pytest.mark.gl
def test_beacon_flashes(ctx, dark):
    """The rotating beacon lights the eye only while its beam points at it (12 rpm)."""
    beacon = LightGroup("beacon", [[0.0, 30.0, -2000.0]], (1.0, 1.0, 1.0), 20000.0, 6.0,
                        {"rpm": 12.0, "phase_deg": 0.0, "beam_deg": 6.0})  # fmt: skip
    scene = _scene([beacon])
    # the eye is due south of the beacon (+Z): beam azimuth atan2(z, x) = 90 deg
    t_on = (math.pi / 2) / (12.0 * 2 * math.pi / 60.0)
    img_on, _ = _render(ctx, scene, _li(23 * H), sim_time_s=t_on)
    img_off, _ = _render(ctx, scene, _li(23 * H), sim_time_s=t_on + 1.25)  # 90 deg later
    assert (np.abs(img_on - dark).sum(-1) > 30).sum() >= 1
    assert np.array_equal(img_off, dark)


def test_committed_airport_carries_its_lights():
    from simplugin.paths import asset_path
    from simplugin.scene.gltf import load_gltf

    sc = load_gltf(asset_path("airport.glb"))
    kinds = {g.kind for g in sc.lights}
    for k in ("runway_edge", "runway_threshold", "runway_end", "runway_centreline",
              "runway_tdz", "approach", "taxiway_edge", "taxiway_centreline", "apron_flood",
              "obstruction", "beacon"):  # fmt: skip
        assert k in kinds, k
    n = sum(len(g.positions) for g in sc.lights)
    assert 1000 < n < 3000
    edge = np.concatenate([g.positions for g in sc.lights if g.kind == "runway_edge"])
    assert edge[:, 0].min() == pytest.approx(-1440.0) and edge[:, 0].max() == pytest.approx(1440.0)


def test_bad_light_extras_are_clear_errors():
    good = {"kind": "x", "positions": [[0, 0, 0]]}
    assert len(lights_from_json([good])) == 1
    for bad, msg in (
        ({"kind": "x", "positions": [[0, 0]]}, "positions"),
        ({"kind": "", "positions": [[0, 0, 0]]}, "kind"),
        ({"kind": "x", "positions": [[0, 0, float("nan")]]}, "positions"),
        ({"kind": "x", "positions": [[0, 0, 0]], "intensity_cd": -1}, "intensity_cd"),
        ({"kind": "x", "positions": [[0, 0, 0]], "colour": [1, 2]}, "colour"),
        ({"kind": "x", "positions": [[0, 0, 0]], "flash": {"rpm": "fast"}}, "rpm"),
    ):
        with pytest.raises(ValueError, match=msg):
            lights_from_json([bad])
    with pytest.raises(ValueError):
        lights_from_json({"kind": "x"})
    assert json.loads(json.dumps(LightGroup("k", [[1, 2, 3]]).to_json()))["positions"] == [
        [1, 2, 3]
    ]


def test_bad_lights_in_a_gltf_are_a_scene_error(tmp_path):
    """A file whose lights are malformed fails to load with a SceneError naming the field."""
    from simplugin.paths import asset_path
    from simplugin.scene.gltf import load_gltf

    data = bytearray(asset_path("airport.glb").read_bytes())
    jlen = int.from_bytes(data[12:16], "little")
    doc = json.loads(data[20 : 20 + jlen])
    doc["scenes"][0]["extras"]["simplugin"]["lights"][0]["positions"] = [[0, 0]]
    js = json.dumps(doc).encode()
    js += b" " * (-len(js) % 4)
    out = data[:12] + len(js).to_bytes(4, "little") + data[16:20] + js + data[20 + jlen :]
    out[8:12] = len(out).to_bytes(4, "little")
    p = tmp_path / "bad_lights.glb"
    p.write_bytes(bytes(out))
    with pytest.raises(SceneError, match="positions"):
        load_gltf(p)
