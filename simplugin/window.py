"""The frame loop's output behind one small interface (as moderngl-window separates its window
backends from the application): :class:`GlfwWindow` (a window on the display) and
:class:`OffscreenWindow` (an EGL colour + depth target, when there is no display).

Both have ``poll`` (input events since the last call), ``should_close``, ``target`` (the
framebuffer and viewport to draw into), ``present`` (swap, or wait for the frame) and
``capture_after_present`` (whether this frame's pixels can still be read after
``present``), so the loop holds no branch on the mode and no glfw constant; it talks in named
actions (:data:`KEY_ACTIONS`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import glfw

if TYPE_CHECKING:
    import moderngl

    from .render.glsync import FrameFences
    from .render.offscreen import OffscreenTarget

# key -> action name (the demo's keys; "quit" works in every mode)
KEY_ACTIONS: dict[int, str] = {
    glfw.KEY_ESCAPE: "quit",
    glfw.KEY_Q: "quit",
    glfw.KEY_SPACE: "pause",
    glfw.KEY_EQUAL: "faster",
    glfw.KEY_KP_ADD: "faster",
    glfw.KEY_RIGHT_BRACKET: "faster",
    glfw.KEY_MINUS: "slower",
    glfw.KEY_KP_SUBTRACT: "slower",
    glfw.KEY_LEFT_BRACKET: "slower",
    glfw.KEY_1: "time:0",
    glfw.KEY_2: "time:1",
    glfw.KEY_3: "time:2",
    glfw.KEY_4: "time:3",
    glfw.KEY_5: "time:4",
    glfw.KEY_W: "weather",
    glfw.KEY_C: "camera",
    glfw.KEY_R: "reset_view",
    glfw.KEY_S: "screenshot",
    glfw.KEY_H: "hud",
}


@dataclass(frozen=True)
class WindowEvent:
    """One input event: ``kind`` is "key" (``key``), "drag" (``pressed``), "cursor" (``x``,
    ``y``) or "scroll" (``y``)."""

    kind: str
    key: int = 0
    pressed: bool = False
    x: float = 0.0
    y: float = 0.0


class GlfwWindow:
    """A glfw window's events queued by its callbacks, drained once per frame by :meth:`poll`."""

    #: a window's back buffer is undefined after the swap: a capture reads it before
    capture_after_present = False

    def __init__(self, window: Any, ctx: moderngl.Context):
        self.window = window
        self.ctx = ctx
        self._events: list[WindowEvent] = []
        glfw.set_key_callback(window, self._on_key)
        glfw.set_mouse_button_callback(window, self._on_button)
        glfw.set_cursor_pos_callback(window, self._on_cursor)
        glfw.set_scroll_callback(window, self._on_scroll)

    def _on_key(self, _w: Any, key: int, _scancode: int, action: int, _mods: int) -> None:
        if action in (glfw.PRESS, glfw.REPEAT):
            self._events.append(WindowEvent("key", key=key))

    def _on_button(self, _w: Any, button: int, action: int, _mods: int) -> None:
        if button == glfw.MOUSE_BUTTON_LEFT:
            self._events.append(WindowEvent("drag", pressed=action == glfw.PRESS))

    def _on_cursor(self, _w: Any, x: float, y: float) -> None:
        self._events.append(WindowEvent("cursor", x=x, y=y))

    def _on_scroll(self, _w: Any, _dx: float, dy: float) -> None:
        self._events.append(WindowEvent("scroll", y=dy))

    def poll(self) -> list[WindowEvent]:
        """Process the window system's events; returns those queued since the last call."""
        glfw.poll_events()
        events, self._events = self._events, []
        return events

    def should_close(self) -> bool:
        return bool(glfw.window_should_close(self.window))

    def framebuffer_size(self) -> tuple[int, int]:
        w, h = glfw.get_framebuffer_size(self.window)
        return max(1, w), max(1, h)

    def target(self) -> tuple[moderngl.Framebuffer, tuple[int, int, int, int]]:
        return self.ctx.screen, (0, 0, *self.framebuffer_size())

    def present(self) -> None:
        glfw.swap_buffers(self.window)

    def release(self) -> None:
        """Nothing: the window belongs to the context handle."""


class OffscreenWindow:
    """No display: the frame goes into an offscreen target. No events, never closes;
    ``present`` ends the frame through :class:`~simplugin.render.glsync.FrameFences` (waits
    for it, or with two frames in flight for the one before it), and its pixels stay
    readable (a read-back waits for the frame), so a capture is read after the frame's
    measured span."""

    capture_after_present = True

    def __init__(self, output: OffscreenTarget, fences: FrameFences | None = None):
        self.output = output
        self.fences = fences

    def poll(self) -> list[WindowEvent]:
        return []

    def should_close(self) -> bool:
        return False

    def target(self) -> tuple[moderngl.Framebuffer, tuple[int, int, int, int]]:
        return self.output.fbo, (0, 0, *self.output.size)

    def present(self) -> None:
        if self.fences is None:
            self.output.ctx.finish()
        else:
            self.fences.end_frame()

    def release(self) -> None:
        if self.fences is not None:
            self.fences.release()
        self.output.release()
