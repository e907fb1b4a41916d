"""Embedding: a host's own glfw window and GL context (under Xvfb); simplugin attaches,
renders into the host's framebuffer at the host's viewport, and leaves the GL state as found.

Each check runs as a host *process* (``python tests/test_embed.py CHECK`` with DISPLAY set):
on Mesa, once a process has made an EGL context (the rest of the suite does), GLX
make-current fails in it with BadAccess, so a window cannot share the pytest process.
"""

from __future__ import annotations

import ctypes
import os
import subprocess
import sys
from datetime import datetime, timezone
from pathlib import Path

import numpy as np
import pytest
from xvfb import start_xvfb

REPO = Path(__file__).resolve().parents[1]
pytestmark = [pytest.mark.gl, pytest.mark.window]


# ------------------------------------------------------------------ Xvfb on a free display


@pytest.fixture(scope="module")
def display():
    """An Xvfb display for the host processes (not set in this process: see the docstring)."""
    proc, disp = start_xvfb("1024x768x24")
    yield disp
    proc.terminate()
    proc.wait(10)


# ------------------------------------------------------------------ an independent GL reader

GL = None  # libGL.so.1, loaded in the host process (see _load_gl)


def _load_gl():
    global GL
    GL = ctypes.CDLL("libGL.so.1")
    GL.glIsEnabled.restype = ctypes.c_ubyte


def geti(pname: int, n: int = 1):
    buf = (ctypes.c_int * 4)()
    GL.glGetIntegerv(ctypes.c_uint(pname), buf)
    return tuple(buf[:n]) if n > 1 else buf[0]


def enabled(cap: int) -> bool:
    return bool(GL.glIsEnabled(ctypes.c_uint(cap)))


GL_BLEND, GL_DEPTH_TEST, GL_CULL_FACE, GL_SCISSOR_TEST = 0x0BE2, 0x0B71, 0x0B44, 0x0C11
GL_FRAMEBUFFER_SRGB = 0x8DB9
GL_VIEWPORT, GL_DRAW_FBO, GL_PROGRAM, GL_VAO = 0x0BA2, 0x8CA6, 0x8B8D, 0x85B5
GL_ACTIVE_TEXTURE, GL_TEXTURE_BINDING_2D, GL_DEPTH_FUNC = 0x84E0, 0x8069, 0x0B74
GL_BLEND_SRC_RGB, GL_UNPACK_ALIGNMENT, GL_CULL_FACE_MODE = 0x80C9, 0x0CF5, 0x0B45


def host_window(depth: bool = True):
    """The host's window and its own moderngl context (current on this thread)."""
    import glfw
    import moderngl

    assert glfw.init(), "glfw could not initialise on the Xvfb display"
    glfw.window_hint(glfw.CONTEXT_VERSION_MAJOR, 3)
    glfw.window_hint(glfw.CONTEXT_VERSION_MINOR, 3)
    glfw.window_hint(glfw.OPENGL_PROFILE, glfw.OPENGL_CORE_PROFILE)
    glfw.window_hint(glfw.OPENGL_FORWARD_COMPAT, True)
    glfw.window_hint(glfw.DEPTH_BITS, 24 if depth else 0)
    glfw.window_hint(glfw.STENCIL_BITS, 8 if depth else 0)
    window = glfw.create_window(320, 240, "host", None, None)
    assert window, "no OpenGL 3.3 core window under Xvfb"
    glfw.make_context_current(window)
    return window, moderngl.create_context(require=330)


def set_odd_host_state(host, fbo):
    """A host's state that is nothing like the defaults the renderer assumes."""
    import moderngl

    fbo.use()
    GL.glViewport(3, 4, 50, 60)
    host.enable(moderngl.BLEND | moderngl.CULL_FACE)
    GL.glEnable(ctypes.c_uint(GL_SCISSOR_TEST))
    GL.glScissor(1, 2, 30, 40)
    GL.glEnable(ctypes.c_uint(GL_FRAMEBUFFER_SRGB))
    GL.glBlendFunc(ctypes.c_uint(0x0302), ctypes.c_uint(0x0304))  # SRC_COLOR, SRC_ALPHA
    GL.glCullFace(ctypes.c_uint(0x0404))  # FRONT
    GL.glDepthFunc(ctypes.c_uint(0x0207))  # ALWAYS
    GL.glPixelStorei(ctypes.c_uint(GL_UNPACK_ALIGNMENT), ctypes.c_int(2))
    prog = host.program(
        vertex_shader="#version 330\nvoid main(){gl_Position=vec4(0.0);}",
        fragment_shader="#version 330\nout vec4 c; void main(){c=vec4(1.0);}",
    )
    vao = host.vertex_array(prog, [])
    GL.glUseProgram(ctypes.c_uint(prog.glo))
    GL.glBindVertexArray(ctypes.c_uint(vao.glo))
    tex = host.texture((4, 4), 4)
    GL.glActiveTexture(ctypes.c_uint(0x84C0 + 3))
    GL.glBindTexture(ctypes.c_uint(0x0DE1), ctypes.c_uint(tex.glo))
    return prog, vao, tex


def snapshot():
    return {
        "fbo": geti(GL_DRAW_FBO),
        "viewport": geti(GL_VIEWPORT, 4),
        "blend": enabled(GL_BLEND),
        "cull": enabled(GL_CULL_FACE),
        "depth": enabled(GL_DEPTH_TEST),
        "scissor": enabled(GL_SCISSOR_TEST),
        "srgb": enabled(GL_FRAMEBUFFER_SRGB),
        "program": geti(GL_PROGRAM),
        "vao": geti(GL_VAO),
        "active_texture": geti(GL_ACTIVE_TEXTURE),
        "texture_unit3": geti(GL_TEXTURE_BINDING_2D),
        "depth_func": geti(GL_DEPTH_FUNC),
        "blend_src": geti(GL_BLEND_SRC_RGB),
        "unpack": geti(GL_UNPACK_ALIGNMENT),
        "cull_mode": geti(GL_CULL_FACE_MODE),
    }


def check_state_and_pixels():
    import moderngl

    from simplugin.plugin import SimPlugin
    from simplugin.render.glstate import GLState
    from simplugin.settings import Settings
    from simplugin.state import Weather

    window, host = host_window()
    # the host's own framebuffer: 200x150, filled with its own colour
    colour = host.texture((200, 150), 4)
    depth = host.depth_renderbuffer((200, 150))
    fbo = host.framebuffer([colour], depth)
    fbo.use()
    host.scissor = None
    fbo.clear(0.0, 1.0, 0.0, 1.0)  # pure green
    keep = set_odd_host_state(host, fbo)
    before = snapshot()
    full_before = GLState().capture()
    assert before["fbo"] == fbo.glo and before["viewport"] == (3, 4, 50, 60)
    assert before["blend"] and before["scissor"] and before["srgb"] and not before["depth"]

    plugin = SimPlugin(Settings().override({"scene.path": "test"}), monitor_mode="render")
    assert snapshot() == before, "attaching changed the host's state"
    viewport = (20, 30, 160, 90)
    utc = datetime(2024, 5, 1, 10, 0, tzinfo=timezone.utc)  # 12:00 at LOWW: day
    plugin.update(utc=utc, weather=Weather("clear"))
    for _ in range(3):
        tick = plugin.render(framebuffer=fbo.glo, viewport=viewport)
    after = snapshot()
    assert after == before, {k: (before[k], after[k]) for k in before if before[k] != after[k]}
    assert GLState().capture() == full_before
    assert host.error == "GL_NO_ERROR"
    assert tick.reading.utc == utc and abs(tick.inputs.t_local_s - 12 * 3600) < 1e-6

    # pixels: the viewport holds the airport test scene, outside it the host's green is intact
    raw = fbo.read(components=3, alignment=1)
    img = np.frombuffer(raw, np.uint8).reshape(150, 200, 3)  # row 0 = bottom
    x, y, w, h = viewport
    inside = img[y : y + h, x : x + w].astype(int)
    outside = np.concatenate([img[:y].reshape(-1, 3), img[y + h :].reshape(-1, 3)])
    assert np.all(outside == [0, 255, 0]), "simplugin drew outside the host's viewport"
    green = np.all(inside == [0, 255, 0], axis=-1).mean()
    assert green < 0.01, "the viewport was not drawn"
    assert inside.std() > 5.0, "the viewport is flat: no scene"

    # the monitor counted the renders (the host could drive it instead)
    assert plugin.monitor.frames == 3
    plugin.close()
    assert snapshot() == before
    GL.glUseProgram(ctypes.c_uint(0))  # a deleted program that is current stays alive
    GL.glBindVertexArray(ctypes.c_uint(0))
    for o in keep:
        o.release()
    fbo.release()
    colour.release()
    depth.release()
    host.enable_only(moderngl.NOTHING)


def check_adapt_scale_and_default_framebuffer():
    """At a render scale below 1 the frame is drawn small and upscaled into the host's
    default framebuffer viewport; state is still left as found."""
    from simplugin.plugin import SimPlugin
    from simplugin.settings import Settings

    window, host = host_window()
    host.screen.use()
    GL.glViewport(0, 0, 320, 240)
    host.clear(0.0, 0.0, 1.0, 1.0)
    GL.glEnable(ctypes.c_uint(GL_BLEND))
    before = snapshot()
    plugin = SimPlugin(Settings().override({"scene.path": "test", "budget.policy": "adapt"}))
    plugin.update(utc=datetime(2024, 5, 1, 10, 0, tzinfo=timezone.utc))
    plugin.render(framebuffer=None, viewport=(0, 0, 320, 240))
    assert snapshot() == before
    full = host.screen.read(components=3, alignment=1)  # (moderngl's read sets alignment)
    before = snapshot()
    plugin.monitor.scale = 0.5
    plugin.render(framebuffer=None, viewport=(0, 0, 320, 240))
    assert snapshot() == before, "the scaled path (texture + upscale) changed the state"
    half = host.screen.read(components=3, alignment=1)
    assert plugin.scaled.last_size == (160, 120)
    a = np.frombuffer(full, np.uint8).reshape(240, 320, 3).astype(float)
    b = np.frombuffer(half, np.uint8).reshape(240, 320, 3).astype(float)
    assert not np.all(b == [0, 0, 255]), "nothing drawn at scale 0.5"
    # the same picture, softer: close on average, not identical
    assert np.abs(a - b).mean() < 12.0
    assert np.abs(a - b).max() > 0
    plugin.close()
    GL.glDisable(ctypes.c_uint(GL_BLEND))


def check_default_framebuffer_without_depth():
    """A host window with no depth buffer: at full scale the frame is depth-tested in the
    renderer's own target and copied in, the same picture as into a host framebuffer
    object with a depth buffer; state is still left as found."""
    from simplugin.plugin import SimPlugin
    from simplugin.settings import Settings

    window, host = host_window(depth=False)
    assert host.screen.bits["depth"] == 0
    fbo = host.framebuffer([host.renderbuffer((320, 240))], host.depth_renderbuffer((320, 240)))
    plugin = SimPlugin(Settings().override({"scene.path": "test", "budget.policy": "report"}))
    plugin.update(utc=datetime(2024, 5, 1, 10, 0, tzinfo=timezone.utc))
    plugin.render(framebuffer=fbo.glo, viewport=(0, 0, 320, 240))
    want = np.frombuffer(fbo.read(components=3, alignment=1), np.uint8).astype(int)
    host.screen.use()
    GL.glViewport(0, 0, 320, 240)
    before = snapshot()
    plugin.render(framebuffer=None, viewport=(0, 0, 320, 240))
    assert snapshot() == before, "the copy into a depthless window changed the state"
    got = np.frombuffer(host.screen.read(components=3, alignment=1), np.uint8).astype(int)
    assert plugin.scaled.last_size == (320, 240)
    assert np.abs(got - want).max() <= 1, np.abs(got - want).max()
    plugin.close()


CHECKS = {
    "state_and_pixels": check_state_and_pixels,
    "adapt_default_framebuffer": check_adapt_scale_and_default_framebuffer,
    "default_framebuffer_without_depth": check_default_framebuffer_without_depth,
}


def run_host(display, check: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, DISPLAY=display)
    return subprocess.run(
        [sys.executable, __file__, check],
        capture_output=True, text=True, timeout=120, env=env, cwd=REPO,
    )  # fmt: skip


def test_embedded_render_into_the_hosts_framebuffer_leaves_state_as_found(display):
    res = run_host(display, "state_and_pixels")
    assert res.returncode == 0 and "ok state_and_pixels" in res.stdout, res.stderr[-3000:]


def test_embedded_adapt_scale_and_default_framebuffer(display):
    res = run_host(display, "adapt_default_framebuffer")
    assert res.returncode == 0 and "ok adapt_default_framebuffer" in res.stdout, res.stderr[-3000:]


def test_embedded_into_a_window_without_depth_is_depth_tested(display):
    res = run_host(display, "default_framebuffer_without_depth")
    assert res.returncode == 0 and "ok default_framebuffer_without_depth" in res.stdout, res.stderr[
        -3000:
    ]


def test_a_failing_check_fails_the_test(display):
    """The harness itself: an assertion in the host process is a non-zero exit."""
    res = run_host(display, "no_such_check")
    assert res.returncode != 0 and "unknown check" in res.stderr


def test_example_program_runs(display, tmp_path):
    shot = tmp_path / "embed.png"
    env = dict(os.environ, DISPLAY=display)
    res = subprocess.run(
        [sys.executable, str(REPO / "docs" / "example_embed.py"), "--frames", "30",
         "--size", "320x200", "--scene", "test", "--screenshot", str(shot)],
        capture_output=True, text=True, timeout=120, env=env, cwd=tmp_path,
    )  # fmt: skip
    assert res.returncode == 0, res.stderr[-2000:]
    assert "30 host frames" in res.stdout
    from PIL import Image

    img = np.asarray(Image.open(shot).convert("RGB")).astype(int)
    assert img.shape == (200, 320, 3)
    assert img[:100].std() > 5.0  # the airport in the upper part


if __name__ == "__main__":  # the host process: python tests/test_embed.py CHECK
    sys.path.insert(0, str(REPO))
    name = sys.argv[1]
    if name not in CHECKS:
        sys.exit(f"unknown check {name!r}; checks: {', '.join(CHECKS)}")
    _load_gl()
    CHECKS[name]()
    print(f"ok {name}")
