"""The HUD: text rasterised off the render thread, uploaded and drawn as an overlay."""

from __future__ import annotations

import numpy as np
import pytest

from simplugin.hud import Hud, render_text

pytestmark = pytest.mark.gl


def test_render_text_is_premultiplied_rgba():
    img = render_text(["12:00 local", "p99 8.7 ms"], font_px=14)
    assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 4
    assert img.shape[0] > 2 * 14 and img.shape[1] > 50
    a = img[..., 3:4].astype(int)
    assert np.all(img[..., :3].astype(int) <= a)  # premultiplied: colour <= alpha
    assert (img[..., 0] > 200).mean() > 0.01  # white text is there


def _pillow_text(lines: list[str], font_px: int, pad: int = 8) -> np.ndarray:
    """The HUD's panel drawn by Pillow alone, each line with ImageDraw.text (what
    render_text did before its glyph cache), premultiplied."""
    from PIL import Image, ImageDraw

    from simplugin.hud import _font

    font = _font(font_px)
    probe = ImageDraw.Draw(Image.new("L", (1, 1)))
    boxes = [probe.textbbox((0, 0), t, font=font) for t in lines]
    line_h = int(max(int(np.ceil(b[3])) for b in boxes) * 1.15) + 1
    w = max(int(np.ceil(b[2])) for b in boxes) + 2 * pad
    img = Image.new("RGBA", (w, line_h * len(lines) + 2 * pad), (0, 0, 0, 150))
    draw = ImageDraw.Draw(img)
    for i, text in enumerate(lines):
        draw.text((pad + 1, pad + i * line_h + 1), text, font=font, fill=(0, 0, 0, 255))
        draw.text((pad, pad + i * line_h), text, font=font, fill=(255, 255, 255, 255))
    a = np.asarray(img, dtype=np.uint16)
    out = a.copy()
    out[..., :3] = (a[..., :3] * a[..., 3:4] + 127) // 255
    return out.astype(np.uint8)


@pytest.mark.parametrize("font_px", [12, 16])
def test_render_text_gives_pillows_panel(font_px):
    # the glyph and line caches lay the glyphs Pillow draws where its ImageDraw.text lays
    # them: the same panel but at a few glyph edges (a pen position rounded the other way;
    # at 12 px the panel one column narrower)
    lines = [
        "simplugin demo  LOWW  2026-06-21 05:17:33 local  x720",
        "frame 4.21 ms  p95 9.8 ms  overruns 12 %  100 fps",
        "keys: c camera  h hud  s screenshot  q quit  {}[]|_gy",
    ]
    ours, pillow = render_text(lines, font_px), _pillow_text(lines, font_px)
    assert ours.shape[0] == pillow.shape[0] and abs(ours.shape[1] - pillow.shape[1]) <= 1
    w = min(ours.shape[1], pillow.shape[1])  # (a last glyph's edge a pixel apart)
    off = np.abs(ours[:, :w].astype(int) - pillow[:, :w].astype(int)).max(axis=2)
    assert (off > 8).mean() < 0.01 and (off > 0).mean() < 0.05
    assert render_text(lines, font_px) is not ours  # a new image each call
    assert np.array_equal(render_text(lines, font_px), ours)


def test_hud_drawn_over_a_frame_on_a_worker_thread(ctx):
    # (not fbo.use(): moderngl's scopes rebind the framebuffer last used, which must not be
    # one this test releases; clear/read/draw bind it for themselves)
    fbo = ctx.simple_framebuffer((200, 100))
    fbo.clear(0.0, 0.0, 1.0, 1.0)
    hud = Hud(ctx, font_px=12, margin=4, threaded=True)
    try:
        hud.draw(fbo)  # nothing yet: no image, nothing drawn
        hud.set_lines(["LOWW 19:30 local", "8.3 fps"])
        assert hud.wait_idle(5.0)
        hud.set_lines(["LOWW 19:30 local", "8.3 fps"])  # same lines: no new image
        assert hud.wait_idle(5.0) and hud.images == 1
        hud.draw(fbo)
        img = np.frombuffer(fbo.read(components=3), np.uint8).reshape(100, 200, 3)[::-1]
        panel = img[4:40, 4:100].astype(int)
        assert (np.all(panel > 200, axis=-1)).mean() > 0.02  # text
        assert np.all(img[60:, :] == [0, 0, 255])  # below the panel: the frame as it was
        # translucent: the blue shows through the panel's background
        dark = panel[np.all(panel < 200, axis=-1)]
        assert dark[:, 2].mean() > dark[:, 0].mean() + 20
        hud.visible = False
        fbo.clear(0.0, 0.0, 1.0, 1.0)
        hud.draw(fbo)
        img = np.frombuffer(fbo.read(components=3), np.uint8).reshape(100, 200, 3)
        assert np.all(img == [0, 0, 255])
    finally:
        hud.close()
        fbo.release()


def test_each_new_hud_image_goes_into_a_new_texture_and_the_old_one_is_released(ctx):
    # Writing the texture the HUD already had waited for every frame in flight on llvmpipe
    # (Hud.upload); a new texture does not. The new lines show, and no texture piles up.
    fbo = ctx.simple_framebuffer((200, 100))
    hud = Hud(ctx, font_px=12, margin=4, threaded=False)
    try:
        seen = []
        for lines in (["first"], ["second, longer line"], ["third"]):
            hud.set_lines(lines)  # unthreaded: the image is made now
            hud.upload()
            seen.append(hud._tex)
            fbo.clear(0.0, 0.0, 0.0, 1.0)
            hud.draw(fbo)  # nothing left to upload: draws the texture just made
            assert hud._tex is seen[-1]
        assert len({id(t) for t in seen}) == 3
        released = [type(t.mglo).__name__ == "InvalidObject" for t in seen]  # moderngl's mark
        assert released == [True, True, False]
        img = np.frombuffer(fbo.read(components=3), np.uint8).reshape(100, 200, 3)[::-1]
        assert (np.all(img[4:40, 4:60] > 200, axis=-1)).mean() > 0.02  # "third" is drawn
    finally:
        hud.close()
        fbo.release()


# ------------------------------------------------------------------ the demo's keys and mouse


def test_orbit_camera_keeps_the_target_and_distance():
    from simplugin.scene.model import Camera
    from simplugin.scene.orbit import OrbitCamera

    base = Camera("c", eye=np.array([0.0, 50.0, 200.0]), target=np.array([10.0, 0.0, -20.0]))
    orbit = OrbitCamera(base)
    assert np.allclose(orbit.camera().eye, base.eye)
    d0 = np.linalg.norm(base.eye - base.target)
    orbit.orbit(120.0, 40.0)
    cam = orbit.camera()
    assert np.allclose(cam.target, base.target)
    assert np.linalg.norm(cam.eye - cam.target) == pytest.approx(d0)
    assert not np.allclose(cam.eye, base.eye)
    orbit.zoom(2)
    assert np.linalg.norm(orbit.camera().eye - base.target) == pytest.approx(d0 * 0.81)
    orbit.orbit(0.0, 10_000.0)  # pitch is clamped: never under the ground or over the top
    assert 0.0 < orbit.camera().eye[1] - base.target[1] < orbit.distance
    orbit.reset()
    assert np.allclose(orbit.camera().eye, base.eye)


def test_demo_keys_drive_the_host_emulator():
    """The keys act on the host (the host owns time and weather), over the virtual bus."""
    import os
    from datetime import datetime, timezone
    from types import SimpleNamespace
    from zoneinfo import ZoneInfo

    from bus_adapters.emulator import HostEmulator
    from simplugin.commands.demo import EmulatorControl
    from simplugin.scene.model import Airport
    from simplugin.settings import Settings
    from simplugin.simulation import Simulation

    channel = f"test-demo-keys-{os.getpid()}"
    emu = HostEmulator(f"can://virtual/{channel}", speed=720.0,
                       start=datetime(2024, 5, 1, 10, 0, tzinfo=timezone.utc))  # fmt: skip
    try:
        airport = Airport()
        loop = SimpleNamespace(sim=Simulation(Settings(), airport), airport=airport)
        keys = EmulatorControl(emu, loop)
        keys.toggle_pause()
        assert emu.speed == 0.0
        keys.toggle_pause()
        assert emu.speed == 720.0
        keys.faster()
        assert emu.speed == 1440.0
        keys.slower()
        keys.slower()
        assert emu.speed == 360.0
        keys.jump_local("19:30")
        local = emu.sim_time().astimezone(ZoneInfo(airport.timezone))
        assert (local.hour, local.minute) == (19, 30)
        before = emu.current_weather().weather.condition
        keys.cycle_weather()
        after = emu.current_weather().weather
        assert after.condition != before and emu.weather_cycle is False
    finally:
        emu.close()


def test_keys_are_dispatched_to_the_control():
    import glfw

    from simplugin.frameloop import FrameLoop, LoopOptions

    calls = []

    class Recorder:
        def __getattr__(self, name):
            return lambda *a: calls.append((name, *a))

    loop = FrameLoop.__new__(FrameLoop)
    loop.options = LoopOptions(demo_keys=True)
    loop.control = Recorder()
    loop.hud = None
    loop._stop = None
    loop._want_screenshot = False
    for key in (glfw.KEY_SPACE, glfw.KEY_EQUAL, glfw.KEY_MINUS, glfw.KEY_1, glfw.KEY_5, glfw.KEY_W):
        loop._on_key(key)
    assert calls == [
        ("toggle_pause",),
        ("faster",),
        ("slower",),
        ("jump_local", "05:00"),
        ("jump_local", "22:30"),
        ("cycle_weather",),
    ]
    loop._on_key(glfw.KEY_S)
    assert loop._want_screenshot
    loop._on_key(glfw.KEY_ESCAPE)
    assert loop._stop == "quit key"
