"""What one :meth:`Renderer.render <simplugin.render.renderer.Renderer.render>` call drew
and what it cost on the calling thread (``Renderer.stats``)."""

from __future__ import annotations

import time
from dataclasses import dataclass


@dataclass
class DrawStats:
    draw_calls: int = 0
    triangles: int = 0  # submitted this frame
    cells_visible: int = 0
    cpu_s: float = 0.0  # wall time of the whole render() call on this thread
    draw_s: float = 0.0  # of which inside the driver's draw calls (llvmpipe shades vertices there)
    thread_s: float = 0.0  # CPU time of this thread in render() (time.thread_time)
    draw_thread_s: float = 0.0  # of which inside the driver's draw calls
    # the static layer (render/staticlayer.py): "drawn" this frame, "copied" (kept from an
    # earlier frame), or "" (off, or a framebuffer it cannot be copied into)
    layer: str = ""
    size: tuple[int, int] = (0, 0)  # the size drawn (fit_layer: the old layer's while it lags)
    planned: bool = False  # a refresh plan worked out this frame (StaticLayer.plan)
    transition: bool = False  # a refresh for a new scale or level (StaticLayer.in_transition)
    jump: bool = False  # the layer relit whole for a light that jumped (StaticLayer.relit_once)
    lit_into: bool = False  # a light that moves every frame lit into it (StaticLayer.relit_moving)

    @property
    def one_off(self) -> bool:
        """A cost that does not recur (FrameMonitor.mark_one_off): the layer drawn whole,
        or relit whole for a light that jumped (not one that moves every frame), a refresh
        planned for a new view or size (its triangles' pixels estimated), or a part of a
        refresh for a new render scale or detail level while the old one is shown."""
        return self.layer == "drawn" or self.jump or self.planned or self.transition

    @property
    def view_kind(self) -> str:
        """What the frame's cost was, for the adapt policy (FrameMonitor.mark_view):
        ``"still"``, a still view's static layer copied, or with a part of its refresh;
        ``"lit"``, a still view under a light that moves every frame, lit into the frame
        from the layer's G-buffer (its cost the pixels'); else ``""``, drawn."""
        if self.layer in ("copied", "refresh"):
            return "still"
        return "lit" if self.lit_into else ""

    @property
    def python_s(self) -> float:
        """Our own per-frame work, wall time: render() minus the time inside draw calls."""
        return max(self.cpu_s - self.draw_s, 0.0)

    @property
    def python_thread_s(self) -> float:
        """Our own per-frame work, CPU time of this thread: unlike :attr:`python_s` it does not
        grow when the rasterizer's threads take the core away (2-core llvmpipe)."""
        return max(self.thread_s - self.draw_thread_s, 0.0)

    def timed(self, call, *args, **kwargs):
        """Run one driver call (draw or clear), adding its wall and thread time to draw_s;
        returns what the call returns."""
        t0, c0 = time.perf_counter(), time.thread_time()
        out = call(*args, **kwargs)
        self.draw_s += time.perf_counter() - t0
        self.draw_thread_s += time.thread_time() - c0
        return out
