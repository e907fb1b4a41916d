"""The one place that makes or attaches an OpenGL context.

Three modes:

* ``egl``: a standalone, offscreen EGL context (no display needed; Mesa llvmpipe on
  machines without a GPU). The default when there is no display.
* ``window``: a glfw window with an OpenGL 3.3 core context (needs a display, e.g. Xvfb).
* ``attach``: the host's context that is current on this thread (embedding): nothing
  is created; the renderer draws into whatever framebuffer the host gives it.

``auto`` picks ``window`` when a display is available and glfw can open one, else
``egl``, and records why in :attr:`GLHandle.reason`.
"""

from __future__ import annotations

import logging
import os
from contextlib import contextmanager
from dataclasses import dataclass, field

import moderngl

from ..errors import ContextError

log = logging.getLogger(__name__)

GL_REQUIRE = 330


@dataclass
class GLHandle:
    ctx: moderngl.Context
    mode: str  # "egl" | "window" | "attach"
    window: object | None = None  # glfw window handle
    reason: str = ""
    size: tuple[int, int] = (0, 0)
    _owns: bool = field(default=True, repr=False)

    @property
    def offscreen(self) -> bool:
        return self.mode == "egl"

    @property
    def screen(self) -> moderngl.Framebuffer:
        """The default framebuffer (the window, or the host's current one)."""
        return self.ctx.detect_framebuffer() if self.mode == "attach" else self.ctx.screen

    def release(self) -> None:
        if not self._owns:
            return
        self._owns = False
        if self.window is not None:
            import glfw

            glfw.destroy_window(self.window)  # type: ignore[arg-type]  # a glfw window (object here: no glfw import at module level)
            glfw.terminate()
        else:
            self.ctx.release()


def has_display() -> bool:
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def create_egl() -> GLHandle:
    try:
        # moderngl's stub types backend as a dict; it takes the name (moderngl 5.8+ docs)
        ctx = moderngl.create_standalone_context(require=GL_REQUIRE, backend="egl")  # type: ignore[arg-type]
    except Exception as exc:
        raise ContextError(f"cannot create an EGL context: {exc}") from exc
    return GLHandle(ctx=ctx, mode="egl")


def create_window(
    size: tuple[int, int],
    title: str = "simplugin",
    vsync: bool = False,
    visible: bool = True,
    depth: bool = True,
) -> GLHandle:
    """A glfw window and its context. ``depth`` False: a window with no depth or stencil
    buffer, for a frame loop that renders every frame into a texture of its own and copies
    it in (the adapt policy: on llvmpipe a copy into a framebuffer with a depth buffer takes
    the slow path, 4.8 against 2.2 ms at 1280x720, docs/performance.md "Session 9")."""
    import glfw

    if not glfw.init():
        raise ContextError("glfw could not initialise (no display?)")
    glfw.window_hint(glfw.CONTEXT_VERSION_MAJOR, 3)
    glfw.window_hint(glfw.CONTEXT_VERSION_MINOR, 3)
    glfw.window_hint(glfw.OPENGL_PROFILE, glfw.OPENGL_CORE_PROFILE)
    glfw.window_hint(glfw.OPENGL_FORWARD_COMPAT, True)
    glfw.window_hint(glfw.VISIBLE, visible)
    glfw.window_hint(glfw.DEPTH_BITS, 24 if depth else 0)
    glfw.window_hint(glfw.STENCIL_BITS, 8 if depth else 0)
    window = glfw.create_window(size[0], size[1], title, None, None)
    if not window:
        glfw.terminate()
        raise ContextError("glfw could not open an OpenGL 3.3 core window")
    glfw.make_context_current(window)
    glfw.swap_interval(1 if vsync else 0)
    try:
        ctx = moderngl.create_context(require=GL_REQUIRE)
    except Exception as exc:
        glfw.destroy_window(window)
        glfw.terminate()
        raise ContextError(f"cannot use the glfw window's context: {exc}") from exc
    return GLHandle(ctx=ctx, mode="window", window=window, size=(int(size[0]), int(size[1])))


def attach() -> GLHandle:
    """Use the host's GL context, current on this thread. The host keeps ownership."""
    try:
        ctx = moderngl.create_context(require=GL_REQUIRE)
    except Exception as exc:
        raise ContextError(
            f"no current OpenGL {GL_REQUIRE // 100}.3 context to attach to: {exc}"
        ) from exc
    return GLHandle(ctx=ctx, mode="attach", _owns=False)


def create_context(
    mode: str = "auto",
    size: tuple[int, int] = (1280, 720),
    title: str = "simplugin",
    vsync: bool = False,
    visible: bool = True,
    depth: bool = True,
) -> GLHandle:
    """Make (or attach to) the context for ``mode``: auto | egl | window | attach.
    ``depth``: whether a window gets a depth buffer (:func:`create_window`)."""
    if mode == "egl":
        return create_egl()
    if mode == "window":
        return create_window(size, title, vsync, visible, depth)
    if mode == "attach":
        return attach()
    if mode != "auto":
        raise ValueError(f"unknown context mode {mode!r}: auto, egl, window or attach")
    if not has_display():
        h = create_egl()
        h.reason = "no display (DISPLAY is not set): rendering offscreen through EGL"
        return h
    try:
        return create_window(size, title, vsync, visible, depth)
    except ContextError as exc:
        h = create_egl()
        h.reason = f"{exc}: rendering offscreen through EGL"
        return h


@contextmanager
def gl_scope(ctx: moderngl.Context, fbo: moderngl.Framebuffer, enable_only: int):
    """``ctx.scope(fbo, enable_only)`` that releases the scope object afterwards.

    moderngl (gc_mode None, its default) never frees a Scope that is only dropped:
    one ``with ctx.scope(...)`` per frame leaked about 230 bytes of native memory a
    frame, 22 MB over 30,000 demo frames (bench/bench_memory.py).
    """
    scope = ctx.scope(fbo, enable_only=enable_only)
    try:
        with scope:
            yield
    finally:
        scope.release()
