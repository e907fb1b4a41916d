"""The per-frame constants of the scene program (Eq. 6 weight, ambient light Ipa) are
computed once per frame on the CPU (Renderer.frame_constants). The ambient texture stays the
single source: a GL program that samples the renderer's own texture with
shaders/include/timeofday.glsl must give the same values, read back from a real EGL context."""

from __future__ import annotations

import moderngl
import numpy as np
import pytest

from simplugin.frame import LightingInputs
from simplugin.lighting import ambient_at, day_weight
from simplugin.render import shaders
from simplugin.render.context import gl_scope
from simplugin.render.renderer import Renderer
from simplugin.scene.model import Airport, Camera, Material, Node, Scene
from simplugin.scene.primitives import quad

H = 3600.0
KEYS = (5.5 * H, 7.5 * H, 18.5 * H + 600, 20.5 * H)

PROBE = """#version 330 core
#if defined VERTEX_SHADER
void main() {
    vec2 p = vec2(float((gl_VertexID & 1) * 4 - 1), float((gl_VertexID & 2) * 2 - 1));
    gl_Position = vec4(p, 0.0, 1.0);
}
#else
#include "include/timeofday.glsl"
uniform sampler2D u_ambient;
uniform float u_t[64];
uniform vec4 u_keyframes;
uniform vec3 u_weather;
uniform float u_gain;
out vec4 f_out;
void main() {
    float t = u_t[int(gl_FragCoord.x)];
    f_out = vec4(ambient_at(u_ambient, t, u_weather) * u_gain, day_weight(t, u_keyframes));
}
#endif
"""


def _rows(n: int = 96) -> np.ndarray:
    """Five weathers, texel-scale detail (alternate columns differ) so a misplaced texel
    centre or a wrong wrap at midnight shows."""
    t = (np.arange(n) + 0.5) / n
    base = np.clip(np.sin(np.pi * (t - 0.25) * 2) * 0.5 + 0.25, 0.0, None)
    rows = np.stack(
        [
            np.stack([base * (1 - 0.15 * r), base * 0.9, base * (0.7 + 0.1 * r)], -1)
            for r in range(5)
        ]
    )
    return (rows + 0.003 + 0.05 * (np.arange(n) % 2)[None, :, None]).astype(np.float32)


def _scene() -> Scene:
    img = np.full((4, 4, 4), 128, np.uint8)
    cam = Camera("c", np.array([0.0, 0.0, 5.0]), np.zeros(3))
    mesh = quad((0, 0, 0), np.array([1.0, 0, 0]), np.array([0, 1.0, 0]), 0)
    return Scene([Material("m", img, img)], [mesh], [Node("n", 0)], [cam], {}, Airport())


def _probe(ctx, tmp_path):
    src = tmp_path / "probe.glsl"
    src.write_text(PROBE)
    lines = shaders._expand(src, [])
    vs = "\n".join([lines[0], "#define VERTEX_SHADER", *lines[1:]])
    fs = "\n".join([lines[0], "#define FRAGMENT_SHADER", *lines[1:]])
    return ctx.program(vertex_shader=vs, fragment_shader=fs)


def _inputs(t: float, weather, gain: float = 1.0) -> LightingInputs:
    return LightingInputs(
        t_local_s=t,
        keyframes=KEYS,
        sun_dir=np.array([0.0, 1.0, 0.0]),
        ipd=np.ones(3),
        ips=np.ones(3),
        weather=weather,
        ambient_gain=gain,
    )


# 64 times: 48 spread over the day, the keyframes +-1 s, midnight either side
TIMES = sorted(
    {i * 1800.0 + 17.0 for i in range(48)}
    | {k + d for k in KEYS for d in (-1.0, 1.0)}
    | {0.0, 86399.9, 450.0, 85950.0, 43200.0, 3.0 * H}
)[:64]


@pytest.mark.gl
@pytest.mark.parametrize(
    "weather,gain",
    [((0, 0, 0.0), 1.0), ((1, 3, 0.37), 0.8), ((4, 2, 1.0), 1.3), ((2, 4, 0.999), 1.0)],
)
def test_cpu_frame_constants_match_the_gpu_texture_lookup(ctx, tmp_path, weather, gain):
    assert len(TIMES) >= 48
    r = Renderer(ctx, _scene(), _rows())
    prog = _probe(ctx, tmp_path)
    n = len(TIMES)
    tex = ctx.texture((n, 1), 4, dtype="f4")
    fbo = ctx.framebuffer([tex])
    vao = ctx.vertex_array(prog, [])
    try:
        t = np.zeros(64, np.float32)
        t[:n] = TIMES
        prog["u_t"].write(t.tobytes())
        prog["u_keyframes"].write(np.asarray(KEYS, np.float32).tobytes())
        prog["u_weather"].write(np.asarray(weather, np.float32).tobytes())
        prog["u_gain"].value = gain
        prog["u_ambient"] = 0
        r.ambient_texture.use(0)  # the renderer's own texture: the single source of Ipa
        with gl_scope(ctx, fbo, moderngl.NOTHING):
            prev = ctx.viewport
            ctx.viewport = (0, 0, n, 1)
            vao.render(vertices=3)
            ctx.viewport = prev
        gpu = np.frombuffer(fbo.read(components=4, dtype="f4"), np.float32).reshape(n, 4)
        cpu = np.array([[*r.frame_constants(_inputs(tt, weather, gain))[1], 0.0] for tt in TIMES])
        cpu[:, 3] = [r.frame_constants(_inputs(tt, weather, gain))[0] for tt in TIMES]
        assert np.abs(gpu - cpu).max() <= 1 / 255, np.abs(gpu - cpu).max()
        # and both equal the numpy oracle of the tests (simplugin.lighting)
        oracle = ambient_at(_rows().astype(np.float64), np.array(TIMES), *weather, gain)
        np.testing.assert_allclose(cpu[:, :3], oracle, atol=1e-9)
        np.testing.assert_allclose(cpu[:, 3], day_weight(np.array(TIMES), *KEYS), atol=1e-12)
        # and the lookup is not trivially constant: the probe sees the day's variation
        assert np.ptp(gpu[:, 0]) > 0.1 and 0.0 in gpu[:, 3] and 1.0 in gpu[:, 3]
    finally:
        for o in (vao, fbo, tex, prog):
            o.release()
        r.release()


@pytest.mark.gl
def test_frame_constants_follow_the_weather_crossfade(ctx):
    """Across a cross-fade from row 1 to row 3 the CPU Ipa moves linearly between the rows."""
    rows = _rows()
    r = Renderer(ctx, _scene(), rows)
    try:
        t = 10.3 * H
        a = r.frame_constants(_inputs(t, (1, 1, 0.0)))[1]
        b = r.frame_constants(_inputs(t, (3, 3, 0.0)))[1]
        for mix in np.linspace(0.0, 1.0, 11):
            m = r.frame_constants(_inputs(t, (1, 3, float(mix))))[1]
            np.testing.assert_allclose(m, np.add(a, 0) * (1 - mix) + np.add(b, 0) * mix, atol=1e-6)
        assert np.abs(np.subtract(a, b)).max() > 0.01
    finally:
        r.release()
