"""The adapt policy's upscale on a real GL context: the picture against a numpy bilinear
reference, the colour-only target it draws into, and the BGRA colour textures it reads
and writes (simplugin.render.offscreen.ScaledRender, simplugin.render.textures)."""

from __future__ import annotations

import numpy as np
import pytest

from simplugin.render.offscreen import OffscreenTarget, ScaledRender, read_rgb
from simplugin.render.textures import colour_texture

# llvmpipe's fast copy path filters with 8-bit weights: 1.26-1.35 of 255 off float bilinear
UPSCALE_TOL = 2


class PatternRenderer:
    """Stands in for the scene renderer: writes a fixed image into the viewport it is given."""

    def __init__(self, image: np.ndarray):
        self.image = image  # (h, w, 4) uint8, row 0 at the bottom (GL order)
        self.viewports: list[tuple[int, int, int, int]] = []

    def render(self, fbo, camera, viewport, inputs, sim_time_s=0.0, **matrices):
        x, y, w, h = viewport
        assert (h, w) == self.image.shape[:2]
        fbo.color_attachments[0].write(self.image.tobytes(), viewport=(x, y, w, h))
        self.viewports.append(viewport)


class Camera:
    def projection_matrix(self, aspect):
        return np.eye(4, dtype=np.float32)


def bilinear_reference(small: np.ndarray, out_w: int, out_h: int) -> np.ndarray:
    """The upscale's sampling in numpy: output pixel centre i maps to texel coordinate
    (sw - 1) * (i + 0.5) / W (the scaled part's outer texel centres on the output's edges)."""
    sh, sw = small.shape[:2]
    xs = (sw - 1) * (np.arange(out_w) + 0.5) / out_w
    ys = (sh - 1) * (np.arange(out_h) + 0.5) / out_h
    x0 = np.clip(np.floor(xs).astype(int), 0, sw - 1)
    y0 = np.clip(np.floor(ys).astype(int), 0, sh - 1)
    x1, y1 = np.minimum(x0 + 1, sw - 1), np.minimum(y0 + 1, sh - 1)
    fx, fy = (xs - x0)[None, :, None], (ys - y0)[:, None, None]
    s = small.astype(np.float64)
    top = s[y0][:, x0] * (1 - fx) + s[y0][:, x1] * fx
    bottom = s[y1][:, x0] * (1 - fx) + s[y1][:, x1] * fx
    return top * (1 - fy) + bottom * fy


@pytest.mark.parametrize("scale", [0.25, 0.5, 0.37])
def test_the_upscale_is_the_bilinear_stretch_of_the_scaled_render(gl_handle, scale):
    ctx = gl_handle.ctx
    w, h = 160, 96
    sw, sh = max(1, round(w * scale)), max(1, round(h * scale))
    rng = np.random.default_rng(7)
    small = rng.integers(0, 256, (sh, sw, 4), dtype=np.uint8)
    small[..., 3] = 255
    target = OffscreenTarget(ctx, (w, h))  # colour + depth, as the loop's output
    scaled = ScaledRender(ctx)
    fake = PatternRenderer(small)
    try:
        got = scaled.render(fake, target.fbo, (0, 0, w, h), Camera(), None, 0.0, scale=scale)
        assert got == (sw, sh) and fake.viewports == [(0, 0, sw, sh)]
        img = target.read()[::-1].astype(np.float64)  # back to GL order, row 0 at the bottom
        ref = bilinear_reference(small[..., :3], w, h)
        err = np.abs(img - ref)
        assert err.max() <= UPSCALE_TOL, f"max error {err.max():.2f} of 255"
        # the channels are where they belong (BGRA storage must not swap red and blue)
        assert np.abs(img.mean(axis=(0, 1)) - ref.mean(axis=(0, 1))).max() < 1.0
    finally:
        scaled.release()
        target.release()


class SequenceRenderer(PatternRenderer):
    """A new image each frame: frame k is ``images[k]``."""

    def __init__(self, images: list[np.ndarray]):
        super().__init__(images[0])
        self.images, self.k = images, 0

    def render(self, fbo, camera, viewport, inputs, sim_time_s=0.0, **matrices):
        self.image = self.images[self.k]
        self.k += 1
        super().render(fbo, camera, viewport, inputs, sim_time_s, **matrices)


def test_a_deferred_upscale_shows_the_frame_before(gl_handle):
    """``ScaledRender(defer=True)``: each frame's upscale is drawn in the next frame (its
    scene rasterised meanwhile), so the output shows the frame before; the first frame, a
    frame drawn at scale 1, or ``defer=False`` for one call (a capture) show their own. Each
    output is compared with the bilinear reference of the frame it must show."""
    ctx = gl_handle.ctx
    w, h, scale = 96, 64, 0.5
    sw, sh = round(w * scale), round(h * scale)
    rng = np.random.default_rng(11)
    images = [rng.integers(0, 256, (sh, sw, 4), dtype=np.uint8) for _ in range(6)]
    for im in images:
        im[..., 3] = 255
    target = OffscreenTarget(ctx, (w, h))
    seq = SequenceRenderer(images)
    scaled = ScaledRender(ctx, defer=True)
    shown = []
    # frames 0-2 deferred, 3 not (a capture), 4-5 deferred again
    for k, defer in enumerate((None, None, None, False, None, None)):
        scaled.render(seq, target.fbo, (0, 0, w, h), Camera(), None, 0.0, scale, defer=defer)
        out = read_rgb(target.fbo).astype(np.float64)
        diffs = [np.abs(out - bilinear_reference(im, w, h)[::-1, :, :3]).max() for im in images]
        shown.append(int(np.argmin(diffs)))
        assert min(diffs) <= UPSCALE_TOL, (k, min(diffs))
    assert shown == [0, 0, 1, 3, 4, 4]
    scaled.release()
    target.release()


def test_the_upscale_draws_into_the_colour_buffer_alone(gl_handle):
    """A bound depth buffer takes llvmpipe off its fast copy path even with the depth test
    off, so the upscale gets a framebuffer of the output's colour buffer, made once."""
    ctx = gl_handle.ctx
    target = OffscreenTarget(ctx, (64, 32))
    scaled = ScaledRender(ctx)
    try:
        fbo = scaled.upscale_target(target.fbo)
        assert fbo is not target.fbo and fbo.depth_attachment is None
        assert fbo.color_attachments[0].glo == target.colour.glo
        assert scaled.upscale_target(target.fbo) is fbo  # cached for the same output
        colour_only = ctx.framebuffer([colour_texture(ctx, (64, 32))])
        assert scaled.upscale_target(colour_only) is colour_only
    finally:
        scaled.release()
        target.release()


def test_the_upscale_leaves_the_depth_buffer_alone(gl_handle):
    ctx = gl_handle.ctx
    w, h = 64, 32
    target = OffscreenTarget(ctx, (w, h))
    target.fbo.clear(depth=0.25)
    scaled = ScaledRender(ctx)
    small = np.full((h // 2, w // 2, 4), 200, np.uint8)
    try:
        scaled.render(PatternRenderer(small), target.fbo, (0, 0, w, h), Camera(), None, 0.0, 0.5)
        depth = np.frombuffer(target.fbo.read(components=1, attachment=-1, dtype="f4"), np.float32)
        assert np.allclose(depth, 0.25)
        assert (target.read() == 200).all()
    finally:
        scaled.release()
        target.release()


def test_colour_textures_keep_rgba_order_for_reads_writes_and_rendering(gl_handle):
    ctx = gl_handle.ctx
    tex = colour_texture(ctx, (8, 4))
    fbo = ctx.framebuffer([tex])
    try:
        data = np.arange(8 * 4 * 4, dtype=np.uint8).reshape(4, 8, 4)
        tex.write(data.tobytes())
        assert np.frombuffer(tex.read(), np.uint8).reshape(4, 8, 4).tolist() == data.tolist()
        fbo.clear(1.0, 0.0, 0.0, 1.0)  # red
        assert (read_rgb(fbo) == [255, 0, 0]).all()
        assert ctx.error == "GL_NO_ERROR"
    finally:
        fbo.release()
        tex.release()


def test_a_colour_texture_without_the_system_library_is_moderngls_own(gl_handle, monkeypatch):
    import simplugin.render.textures as textures

    monkeypatch.setattr(textures, "system_gl", lambda: None)
    tex = colour_texture(gl_handle.ctx, (4, 4))
    try:
        assert tex.size == (4, 4) and tex.components == 4
        tex.write(bytes(range(64)))
        assert tex.read() == bytes(range(64))
    finally:
        tex.release()


def test_a_copy_overlay_refuses_blending(gl_handle):
    from simplugin.hud import Overlay

    ov = Overlay(gl_handle.ctx, copy=True)
    tex = colour_texture(gl_handle.ctx, (4, 4))
    fbo = gl_handle.ctx.framebuffer([colour_texture(gl_handle.ctx, (4, 4))])
    try:
        with pytest.raises(ValueError, match="opaque"):
            ov.draw(fbo, tex, (0, 0, 4, 4), blend=True)
        ov.draw(fbo, tex, (0, 0, 4, 4), blend=False)
        assert gl_handle.ctx.error == "GL_NO_ERROR"
    finally:
        ov.release()
        tex.release()
        fbo.release()


def _scene_frame_inputs():
    from simplugin.frame import FrameComposer, to_utc
    from simplugin.scene import load_scene_named
    from simplugin.state import Weather
    from simplugin.sun import DEFAULT_DATE
    from simplugin.timeofday import parse_hhmm

    scene = load_scene_named(None)
    comp = FrameComposer(scene.airport, None, keyframes="sun", fade_s=0.0)
    utc = to_utc(DEFAULT_DATE, parse_hhmm("12:00"), scene.airport.timezone)
    return scene, comp, comp.inputs(utc, Weather("clear", visibility_m=30000.0), wall=0.0)


def test_has_depth_buffer_tells_framebuffers_apart(gl_handle):
    from simplugin.render.offscreen import has_depth_buffer

    ctx = gl_handle.ctx
    rb = ctx.renderbuffer((8, 8))
    with_depth = ctx.framebuffer([rb], ctx.depth_renderbuffer((8, 8)))
    without = ctx.framebuffer([rb])
    assert has_depth_buffer(with_depth) and not has_depth_buffer(without)
    # a host's framebuffer (attachments unknown) is drawn into as it is
    assert has_depth_buffer(ctx.detect_framebuffer(without.glo))


def test_full_scale_into_an_output_without_depth_goes_through_the_texture(gl_handle):
    # the airport at full scale into a colour-only output: the same picture as into an
    # output with a depth buffer (the scene depth-tested in ScaledRender's own target,
    # then copied one to one), where drawing straight into it would not depth-test at all
    from simplugin.render.renderer import Renderer

    ctx = gl_handle.ctx
    scene, comp, inputs = _scene_frame_inputs()
    r = Renderer(ctx, scene, comp.ambient)
    cam = scene.camera("tower_cab")
    w, h = 192, 108
    ref = OffscreenTarget(ctx, (w, h))
    ScaledRender(ctx).render(r, ref.fbo, (0, 0, w, h), cam, inputs, 0.0, scale=1.0)
    want = read_rgb(ref.fbo, (0, 0, w, h)).astype(int)
    colour = colour_texture(ctx, (w, h))
    out = ctx.framebuffer([colour])
    scaled = ScaledRender(ctx)
    assert scaled.render(r, out, (0, 0, w, h), cam, inputs, 0.0, scale=1.0) == (w, h)
    got = read_rgb(out, (0, 0, w, h)).astype(int)
    assert np.abs(got - want).max() == 0  # texel for pixel
    r.render(out, cam, (0, 0, w, h), inputs, 0.0)  # straight in: no depth test
    wrong = read_rgb(out, (0, 0, w, h)).astype(int)
    assert (np.abs(wrong - want).max(axis=-1) > 16).mean() > 0.01


WINDOW_SCRIPT = r"""
import json, sys
import numpy as np
from simplugin.render.context import create_window
from simplugin.render.offscreen import OffscreenTarget, ScaledRender, read_rgb
from simplugin.render.renderer import Renderer
sys.path.insert(0, sys.argv[1])
from test_upscale import _scene_frame_inputs
h = create_window((192, 108), visible=False, depth=False)
ctx = h.ctx
scene, comp, inputs = _scene_frame_inputs()
r = Renderer(ctx, scene, comp.ambient)
cam = scene.camera("tower_cab")
res = {"depth_bits": ctx.screen.bits["depth"]}
for scale in (1.0, 0.5):
    ref = OffscreenTarget(ctx, (192, 108))
    ScaledRender(ctx).render(r, ref.fbo, (0, 0, 192, 108), cam, inputs, 0.0, scale=scale)
    want = read_rgb(ref.fbo, (0, 0, 192, 108)).astype(int)
    ScaledRender(ctx).render(r, ctx.screen, (0, 0, 192, 108), cam, inputs, 0.0, scale=scale)
    got = read_rgb(ctx.screen, (0, 0, 192, 108)).astype(int)
    res[str(scale)] = int(np.abs(got - want).max())
h.release()
print(json.dumps(res))
"""


@pytest.mark.window
def test_a_window_without_depth_shows_the_offscreen_picture(tmp_path):
    # the adapt policy's window (frameloop.py): no depth buffer, every frame copied in
    import json
    import os
    import subprocess
    import sys
    from pathlib import Path

    from xvfb import start_xvfb

    proc, display = start_xvfb("640x480x24")
    try:
        tests = str(Path(__file__).resolve().parent)
        res = subprocess.run(
            [sys.executable, "-c", WINDOW_SCRIPT, tests],
            capture_output=True, text=True, timeout=120, env=dict(os.environ, DISPLAY=display),
        )  # fmt: skip
    finally:
        proc.terminate()
        proc.wait(10)
    assert res.returncode == 0, res.stderr[-3000:]
    got = json.loads(res.stdout.strip().splitlines()[-1])
    assert got["depth_bits"] == 0
    assert got["1.0"] == 0 and got["0.5"] <= UPSCALE_TOL, got
