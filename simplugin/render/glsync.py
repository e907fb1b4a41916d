"""Frames in flight: let the rasterizer finish one frame while the next is drawn.

The loop used to wait for every frame (``ctx.finish()``) before it started the next. On
llvmpipe a frame is two stages in turn: the render thread shades the vertices and bins the
triangles (3-4 ms at 640x360), then llvmpipe's raster threads shade the fragments (5-6 ms),
and each stage leaves a core idle while the other runs. :class:`FrameFences` with two frames
in flight ends a frame with ``glFlush`` (the raster threads start on it at once) and a fence,
and waits for the fence of the frame *before*, so frame N's fragments are shaded while
frame N+1's draw calls are made. The price is one frame of latency: the frame a loop
iteration ends with is complete one iteration later (10 ms at 100 fps). With one frame in
flight it is ``ctx.finish()``, as before; with three the loop waits for the frame two
before, which absorbs a slow frame's rasterization at the price of a second frame of
latency. docs/performance.md ("Session 7") has the measurements, docs/budget.md ("Frames in
flight") what ``frame_ms`` means in each mode.

moderngl has neither ``glFlush`` nor sync objects, so they are called through ctypes from
the system GL library the current context dispatches through
(:func:`~simplugin.render.glstate.system_gl`: glvnd's ``libOpenGL``, or ``libGL``);
``glFenceSync``, ``glClientWaitSync`` and ``glDeleteSync`` are core since OpenGL 3.2, below
the 3.3 this product requires. :func:`load_gl_sync` checks that the library answers for the
same context as moderngl (the same ``GL_RENDERER`` string) before any of it is used; when
it cannot, the loop keeps one frame in flight and says why. In a window the buffer swap
ends the frame, as before (the driver keeps its own queue; on llvmpipe the swap waits for
the frame).
"""

from __future__ import annotations

import ctypes
import logging
from dataclasses import dataclass
from typing import Any

from .glstate import system_gl

log = logging.getLogger(__name__)

GL_RENDERER = 0x1F01
GL_SYNC_GPU_COMMANDS_COMPLETE = 0x9117
GL_SYNC_FLUSH_COMMANDS_BIT = 0x00000001
GL_ALREADY_SIGNALED = 0x911A
GL_TIMEOUT_EXPIRED = 0x911B
GL_CONDITION_SATISFIED = 0x911C
GL_WAIT_FAILED = 0x911D

IN_FLIGHT = (1, 2, 3)  # the choices: one frame of latency more for each

# a wait longer than this is reported (and the fence waited for again): never a silent hang
WAIT_SLICE_NS = 1_000_000_000


@dataclass
class GLSync:
    """The four GL entry points, bound to one shared library."""

    library: str
    flush: Any
    fence: Any
    client_wait: Any
    delete: Any


def _bind(lib: ctypes.CDLL, name: str) -> GLSync:
    fence = lib.glFenceSync
    fence.restype = ctypes.c_void_p
    fence.argtypes = [ctypes.c_uint, ctypes.c_uint]
    wait = lib.glClientWaitSync
    wait.restype = ctypes.c_uint
    wait.argtypes = [ctypes.c_void_p, ctypes.c_uint, ctypes.c_uint64]
    delete = lib.glDeleteSync
    delete.restype = None
    delete.argtypes = [ctypes.c_void_p]
    flush = lib.glFlush
    flush.restype = None
    flush.argtypes = []
    return GLSync(name, flush, fence, wait, delete)


def load_gl_sync(ctx: Any, lib: ctypes.CDLL | None = None) -> tuple[GLSync | None, str]:
    """The sync entry points for ``ctx`` (current on this thread), or None and why not.
    ``lib``: the GL library (default: :func:`~simplugin.render.glstate.system_gl`)."""
    lib = system_gl() if lib is None else lib
    if lib is None:
        return None, "no system GL library found"
    want = str(ctx.info.get("GL_RENDERER", ""))
    try:
        get_string = lib.glGetString
        get_string.restype = ctypes.c_char_p
        get_string.argtypes = [ctypes.c_uint]
        got = (get_string(GL_RENDERER) or b"").decode(errors="replace")
        sync = _bind(lib, lib._name)
    except (OSError, AttributeError) as exc:
        return None, f"{lib._name}: {exc}"
    if got != want:  # another dispatch (or none): not this context's driver
        return None, f"{lib._name} answers for {got or 'no context'!r}, not {want!r}"
    return sync, lib._name


class FrameFences:
    """Ends each frame and waits for the one ``in_flight - 1`` frames before it.

    ``end_frame()`` is the loop's ``present`` offscreen. With ``in_flight`` 1 (or no
    :class:`GLSync`) it is ``ctx.finish()``. With 2 it flushes, fences the frame, and waits
    for the previous frame's fence (with 3, the fence of the frame before that);
    ``drain()`` waits for everything (teardown)."""

    def __init__(self, ctx: Any, in_flight: int = 2, sync: GLSync | None = None):
        if in_flight not in IN_FLIGHT:
            raise ValueError(f"frames in flight must be 1, 2 or 3, not {in_flight!r}")
        self.ctx = ctx
        self.sync = sync
        self.in_flight = in_flight if sync is not None else 1
        self._pending: list[int] = []  # fences (GLsync handles) not yet waited for
        self.slow_waits = 0  # waits that took longer than WAIT_SLICE_NS

    def end_frame(self) -> None:
        if self.in_flight == 1 or self.sync is None:
            self.ctx.finish()
            return
        s = self.sync
        fence = s.fence(GL_SYNC_GPU_COMMANDS_COMPLETE, 0)
        s.flush()  # the raster threads start on this frame now
        if not fence:  # the driver gave no fence (out of memory?): wait for this frame
            self.drain()
            self.ctx.finish()
            return
        self._pending.append(fence)
        while len(self._pending) >= self.in_flight:
            self._wait(self._pending.pop(0))

    def _wait(self, fence: int) -> None:
        s = self.sync
        assert s is not None
        while True:
            r = s.client_wait(fence, GL_SYNC_FLUSH_COMMANDS_BIT, WAIT_SLICE_NS)
            if r != GL_TIMEOUT_EXPIRED:
                break
            self.slow_waits += 1
            log.warning(
                "a frame has not completed after %.0f s; still waiting", WAIT_SLICE_NS / 1e9
            )
        s.delete(fence)
        if r == GL_WAIT_FAILED:
            self.ctx.finish()

    def drain(self) -> None:
        """Wait for every frame in flight."""
        while self._pending:
            self._wait(self._pending.pop(0))

    def release(self) -> None:
        self.drain()


_WHICH = {2: "the previous frame's fence", 3: "the fence of the frame before the previous one"}


def frame_fences(ctx: Any, in_flight: int) -> tuple[FrameFences, str]:
    """The offscreen loop's frame end, and the report's words for it (its ``sync``)."""
    if in_flight == 1:
        return FrameFences(ctx, 1), "ctx.finish() (1 frame in flight)"
    sync, where = load_gl_sync(ctx)
    if sync is None:
        log.warning(
            "%d frames in flight unavailable (%s): waiting for each frame", in_flight, where
        )
        return FrameFences(ctx, 1), f"ctx.finish() (1 frame in flight: no glFenceSync, {where})"
    return (
        FrameFences(ctx, in_flight, sync),
        f"glFlush + {_WHICH[in_flight]} ({in_flight} frames in flight, {where})",
    )
