"""Two frames in flight (simplugin.render.glsync): fences on a real GL context, the same
pixels as waiting for every frame, the fallback when the GL library cannot be used, and what
the report and the command line say."""

from __future__ import annotations

import json

import numpy as np
import pytest
from PIL import Image

from simplugin.cli import main
from simplugin.errors import ConfigError
from simplugin.frameloop import FrameLoop, LoopOptions
from simplugin.render import glsync
from simplugin.render.context import create_egl
from simplugin.settings import Settings

pytestmark = pytest.mark.gl


@pytest.fixture(scope="module")
def ctx():
    h = create_egl()
    yield h.ctx
    h.release()


def offscreen(**kw) -> Settings:
    base = {
        "scene.path": "test",
        "display.mode": "offscreen",
        "display.size": (160, 90),
        "clock.rate": 0.0,  # every frame the same instant: captures comparable across runs
        "clock.time": 6 * 3600.0 + 20 * 60.0,
    }
    base.update(kw)
    return Settings().override(base)


def test_the_sync_library_answers_for_this_context(ctx):
    sync, where = glsync.load_gl_sync(ctx)
    assert sync is not None, where
    fences = glsync.FrameFences(ctx, 2, sync)
    fbo = ctx.simple_framebuffer((32, 32))
    fbo.use()
    for i in range(4):
        ctx.clear(i / 4, 0.0, 0.0)
        fences.end_frame()
        assert len(fences._pending) == 1  # this frame still in flight, the one before done
    fences.drain()
    assert fences._pending == [] and fences.slow_waits == 0
    assert fbo.read(components=3)[0] == round(0.75 * 255)  # the last frame's pixels
    fbo.release()


def test_three_frames_in_flight_keep_two_pending(ctx):
    sync, _ = glsync.load_gl_sync(ctx)
    fences = glsync.FrameFences(ctx, 3, sync)
    for _ in range(5):
        ctx.clear(0.2, 0.2, 0.2)
        fences.end_frame()
        assert len(fences._pending) <= 2
    assert len(fences._pending) == 2
    fences.drain()
    assert fences._pending == []


def test_a_library_that_answers_for_another_context_is_not_used(ctx):
    class Other:
        info = {"GL_RENDERER": "some other driver"}

    sync, why = glsync.load_gl_sync(Other())
    assert sync is None and "not 'some other driver'" in why

    class NoSync:  # a GL library without the entry points
        _name = "libnothing.so"

    sync, why = glsync.load_gl_sync(ctx, NoSync())
    assert sync is None and "libnothing.so" in why
    fences, text = glsync.frame_fences(Other(), 2)
    assert fences.in_flight == 1 and "1 frame in flight" in text


def test_one_frame_in_flight_is_a_finish(ctx):
    class Counting:
        info = ctx.info
        finishes = 0

        def finish(self):
            Counting.finishes += 1

    fences, text = glsync.frame_fences(Counting(), 1)
    fences.end_frame()
    fences.end_frame()
    assert Counting.finishes == 2 and text.startswith("ctx.finish()")
    with pytest.raises(ValueError, match="1, 2 or 3"):
        glsync.FrameFences(ctx, 4)


def _captures(tmp_path, in_flight: int) -> list[np.ndarray]:
    out = tmp_path / f"f{in_flight}"
    out.mkdir()
    s = offscreen(**{"display.frames_in_flight": in_flight, "report.json": str(out / "r.json")})
    opts = LoopOptions(frames=12, capture_frames=(3, 7, 11), screenshot_dir=str(out))
    FrameLoop(s, opts, say=lambda m: None).run()
    rep = json.loads((out / "r.json").read_text())
    assert rep["frames_in_flight"] == in_flight and rep["frames_rendered"] == 12
    return [np.asarray(Image.open(out / f"frame_{i:05d}.png")) for i in (3, 7, 11)]


def test_two_frames_in_flight_give_the_same_pixels_as_one(tmp_path):
    # a capture reads the frame it belongs to (the read-back waits for it), so the saved
    # frames are the same whether the loop waited for each frame or let one overlap
    one = _captures(tmp_path, 1)
    two = _captures(tmp_path, 2)
    for a, b in zip(one, two, strict=True):
        assert a.shape == (90, 160, 3) and a.std() > 5  # a picture, not a blank frame
        assert np.array_equal(a, b)


class FrameNumberRenderer:
    """Paints frame k of the run with red = 20 k, so a capture shows which frame it read."""

    def __init__(self, ctx, scene, ambient):
        self.ctx = ctx
        self.frames = 0
        self.triangles_in_scene = 0

    def set_ambient(self, table):
        pass

    def render(self, fbo, camera, viewport, inputs, sim_time_s=0.0, **kw):
        fbo.use()
        self.ctx.clear(20 * self.frames / 255.0, 0.5, 0.0)
        self.frames += 1

    def release(self):
        pass


def test_a_capture_with_two_frames_in_flight_reads_its_own_frame(tmp_path):
    s = offscreen(**{"display.frames_in_flight": 2})
    opts = LoopOptions(frames=9, capture_frames=(3, 8), screenshot_dir=str(tmp_path))
    FrameLoop(s, opts, renderer_factory=FrameNumberRenderer, say=lambda m: None).run()
    for k in (3, 8):
        img = np.asarray(Image.open(tmp_path / f"frame_{k:05d}.png"))
        assert (img[..., 0] == 20 * k).all(), (k, img[0, 0])


def test_the_loop_falls_back_to_one_frame_when_fences_are_unavailable(tmp_path, monkeypatch):
    monkeypatch.setattr(glsync, "system_gl", lambda: None)
    s = offscreen(**{"report.json": str(tmp_path / "r.json")})
    FrameLoop(s, LoopOptions(frames=6), say=lambda m: None).run()
    rep = json.loads((tmp_path / "r.json").read_text())
    assert rep["frames_in_flight"] == 1
    assert "1 frame in flight: no glFenceSync" in rep["timing_source"]
    assert "no system GL library" in rep["timing_source"]


def test_frames_in_flight_on_the_command_line_and_in_settings(tmp_path, capsys):
    report = tmp_path / "r.json"
    rc = main(
        ["run", "--scene", "test", "--source", "none", "--offscreen", "--size", "64x36"]
        + ["--frames", "5", "--frames-in-flight", "1", "--report", str(report)]
    )
    assert rc == 0
    rep = json.loads(report.read_text())
    assert (
        rep["frames_in_flight"] == 1
        and "ctx.finish() (1 frame in flight)" in (rep["timing_source"])
    )
    with pytest.raises(SystemExit) as exc:
        main(["run", "--source", "none", "--offscreen", "--frames-in-flight", "4"])
    assert exc.value.code == 2
    assert "--frames-in-flight" in capsys.readouterr().err
    with pytest.raises(ConfigError, match="frames_in_flight"):
        Settings().override({"display.frames_in_flight": 0})
