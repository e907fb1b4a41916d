"""Offscreen output: the framebuffer read back as RGB (:class:`OffscreenTarget`, :func:`read_rgb`),
dynamic-resolution rendering (:class:`ScaledRender`), the PNG writer thread
(:class:`ImageWriter`) and single frames (:func:`render_image`: the ``render`` command,
timelapses, tests)."""

from __future__ import annotations

import logging
import queue
import threading
from datetime import date, datetime
from pathlib import Path
from typing import Any

import moderngl
import numpy as np

from ..frame import FrameComposer
from ..hud import Overlay
from ..outputs import OutputError, save_image
from ..state import Weather
from ..sun import DEFAULT_DATE
from ..timeofday import sim_seconds
from .context import create_egl
from .detail import detail_at
from .renderer import Renderer
from .staticlayer import can_copy_into
from .textures import blit_framebuffer, colour_texture, release_framebuffer

log = logging.getLogger(__name__)


def read_rgb(
    fbo: moderngl.Framebuffer, viewport: tuple[int, int, int, int] | None = None
) -> np.ndarray:
    """Pixels of ``fbo`` (or a viewport of it) as ``(H, W, 3) uint8``, top row first."""
    vp = viewport or (0, 0, *fbo.size)
    raw = fbo.read(viewport=vp, components=3, alignment=1)
    return np.frombuffer(raw, np.uint8).reshape(vp[3], vp[2], 3)[::-1].copy()


class OffscreenTarget:
    """An 8-bit RGBA colour + depth framebuffer of a given size (multisampled when
    ``samples``), read back as ``(H, W, 3) uint8``, top row first: the loop's output when
    there is no window, and the target of single frames. Without multisampling the colour
    buffer is a :func:`~simplugin.render.textures.colour_texture` (BGRA storage)."""

    def __init__(self, ctx: moderngl.Context, size: tuple[int, int], samples: int = 0):
        self.ctx = ctx
        self.size: tuple[int, int] = (int(size[0]), int(size[1]))
        self.samples = samples
        self.colour: moderngl.Texture | moderngl.Renderbuffer
        if samples:
            self.colour = ctx.renderbuffer(self.size, 4, samples=samples)
        else:  # BGRA storage: the upscale into it takes llvmpipe's fast copy path
            self.colour = colour_texture(ctx, self.size)
        self.depth = ctx.depth_renderbuffer(self.size, samples=samples)
        self.fbo = ctx.framebuffer([self.colour], self.depth)
        if samples:
            self._resolve_rb = ctx.renderbuffer(self.size, 4)
            self._resolve = ctx.framebuffer([self._resolve_rb])

    def read(self) -> np.ndarray:
        src = self.fbo
        if self.samples:
            self.ctx.copy_framebuffer(self._resolve, self.fbo)
            src = self._resolve
        return read_rgb(src)

    def release(self) -> None:
        release_framebuffer(self.fbo)
        for o in (self.colour, self.depth):
            o.release()
        if self.samples:
            self._resolve.release()
            self._resolve_rb.release()


def render_image(
    scene,
    utc: datetime,
    weather: Weather | None = None,
    size: tuple[int, int] = (1280, 720),
    camera_name: str | None = None,
    *,
    keyframes="sun",
    ambient=None,
    samples: int = 4,
    handle=None,
) -> np.ndarray:
    """Render one frame of ``scene`` at ``utc`` offscreen; returns (H, W, 3) uint8 sRGB."""
    weather = weather or Weather()
    own = handle is None
    handle = handle or create_egl()
    try:
        ctx = handle.ctx
        composer = FrameComposer(scene.airport, ambient, keyframes=keyframes, fade_s=0.0)
        inputs = composer.inputs(utc, weather, wall=0.0)
        renderer = Renderer(ctx, scene)  # the ambient table travels in the inputs
        target = OffscreenTarget(ctx, size, samples=samples)
        renderer.render(
            target.fbo,
            scene.camera(camera_name),
            (0, 0, *size),
            inputs,
            sim_time_s=sim_seconds(utc),
        )
        img = target.read()
        err = ctx.error
        if err != "GL_NO_ERROR":
            raise RuntimeError(f"OpenGL error after rendering: {err}")
        target.release()
        renderer.release()
        return img
    finally:
        if own:
            handle.release()


def default_date() -> date:
    return DEFAULT_DATE


def has_depth_buffer(out: moderngl.Framebuffer) -> bool:
    """Whether the scene can be drawn straight into ``out``: it has a depth buffer. A window's
    default framebuffer says so in its bits; a framebuffer a host hands over
    (``detect_framebuffer``: its attachments unknown) is taken to have one, as before."""
    if out.glo == 0:
        try:
            return int(out.bits["depth"]) > 0
        except Exception:  # a context that cannot tell: draw into it, as before
            return True
    if out.color_attachments is None:
        return True
    return out.depth_attachment is not None


class ScaledRender:
    """Renders at a scale of the output size and upscales (dynamic resolution).

    At scale 1.0 the renderer draws straight into the output, unless the output has no depth
    buffer (:func:`has_depth_buffer`): then, as below scale 1, through the texture and a
    one-to-one copy. Below, it draws into the
    lower-left ``scale`` part of a texture the size of the output (so no reallocation as the
    scale moves), and a copy overlay (:class:`~simplugin.hud.Overlay`, ``copy=True``)
    stretches that part over the output viewport with linear filtering.

    The upscale is the cheapest copy llvmpipe has (docs/performance.md, "Session 8"): the
    texture is stored BGRA (:func:`~simplugin.render.textures.colour_texture`), the shader
    only samples it, and when the output has a depth buffer the copy draws into a
    framebuffer of the output's colour buffer alone (a bound depth buffer takes llvmpipe
    off its fast path even with the depth test off). 1280x720 from scale 0.25: 1.2-1.3 ms,
    against 3.2-3.5 ms before (bench/bench_upscale.py).

    ``defer``: the upscale of a frame is drawn in the next one, after that frame's scene, so
    that on a software rasterizer the scene's rasterization overlaps the next frame's draw
    calls instead of being waited for by the upscale, which samples it (at 1280x720, scale
    0.25, the upscale took 3.0 ms in the frame, 1.1-1.3 ms alone). The output then shows
    the frame before: one frame more latency. Two textures take turns; a frame drawn
    straight into the output (scale 1), another output or viewport, or ``defer=False``
    for one call (:meth:`render`: a frame to be captured) upscales its own scene at once.
    """

    # The upscale, chosen by measurement (bench/bench_upscale.py, docs/performance.md): on
    # llvmpipe glBlitFramebuffer with GL_LINEAR takes longer than the textured pass.
    UPSCALES = ("shader", "blit")

    def __init__(self, ctx: moderngl.Context, upscale: str = "shader", defer: bool = False):
        if upscale not in self.UPSCALES:
            raise ValueError(f"upscale must be one of {self.UPSCALES}, not {upscale!r}")
        self.upscale = upscale
        self.defer = bool(defer)
        self.ctx = ctx
        self._copy: Overlay | None = None
        # the scaled targets, (texture, depth, framebuffer) each: one, or two with defer
        self._targets: list[tuple[moderngl.Texture, moderngl.Renderbuffer, moderngl.Framebuffer]]
        self._targets = []
        self._turn = 0  # the target the next frame draws into
        # the frame drawn but not yet upscaled (defer): its target, size, output, viewport
        self._pending: tuple[int, tuple[int, int], int, tuple] | None = None
        # the output last upscaled into, and the colour-only framebuffer made for it
        self._out: moderngl.Framebuffer | None = None
        self._out_colour: moderngl.Framebuffer | None = None
        self.last_size = (0, 0)

    def _ensure(self, size: tuple[int, int], count: int) -> None:
        sz = (int(size[0]), int(size[1]))
        if self._targets and self._targets[0][0].size != sz:
            self._release_scaled()
        while len(self._targets) < count:
            tex = colour_texture(self.ctx, sz)
            tex.filter = (moderngl.LINEAR, moderngl.LINEAR)
            tex.repeat_x = tex.repeat_y = False
            depth = self.ctx.depth_renderbuffer(sz)
            self._targets.append((tex, depth, self.ctx.framebuffer([tex], depth)))

    @property
    def overlay(self) -> Overlay:
        if self._copy is None:
            self._copy = Overlay(self.ctx, copy=True)
        return self._copy

    def upscale_target(self, out: moderngl.Framebuffer) -> moderngl.Framebuffer:
        """``out``, or when it has a depth buffer (and one colour buffer of its own), a
        framebuffer of that colour buffer alone, made once per output."""
        if out.depth_attachment is None or len(out.color_attachments) != 1:
            return out
        if self._out is not out or self._out_colour is None:
            if self._out_colour is not None:
                self._out_colour.release()
            self._out = out
            self._out_colour = self.ctx.framebuffer(list(out.color_attachments))
        return self._out_colour

    def render(
        self,
        renderer,
        out: moderngl.Framebuffer,
        viewport: tuple[int, int, int, int],
        camera,
        inputs,
        sim_time_s: float,
        scale: float = 1.0,
        detail_level: int = 0,
        *,
        defer: bool | None = None,
        **matrices: Any,
    ) -> tuple[int, int]:
        """Draw one frame into ``out`` at ``viewport``; returns the size actually rendered.

        ``detail_level``: the adapt policy's level below the lowest scale
        (simplugin.render.detail), applied with ``renderer.set_detail``. ``defer``: this
        call's choice (default: :attr:`defer`); False shows this frame's own scene."""
        if hasattr(renderer, "set_detail"):
            renderer.set_detail(**detail_at(detail_level)._asdict())
        x, y, w, h = viewport
        layer = getattr(renderer, "static_layer", None)
        if scale >= 0.999 and has_depth_buffer(out) and not (layer and layer.lags((w, h))):
            renderer.render(out, camera, viewport, inputs, sim_time_s=sim_time_s, **matrices)
            self._pending = None
            self.last_size = (w, h)
            return self.last_size
        # below scale 1, or an output with no depth buffer to test against (a window made
        # without one for the adapt policy: frameloop.py): into the texture, then the copy
        defer = self.defer if defer is None else defer
        scale = min(scale, 1.0)
        sw, sh = max(1, round(w * scale)), max(1, round(h * scale))
        if matrices.get("projection") is None:
            # the aspect of the scaled viewport differs from the output's by rounding only;
            # keep the output's so the picture does not breathe as the scale moves
            matrices["projection"] = camera.projection_matrix(w / max(h, 1))
        if layer is not None and _from_full_layer(layer, out, (w, h), (sw, sh)):
            return self._over_full_layer(renderer, out, viewport, (sw, sh), camera, inputs,
                                         sim_time_s, matrices)  # fmt: skip
        self._ensure((w, h), 2 if self.defer else 1)
        turn = self._turn % len(self._targets)
        fbo = self._targets[turn][2]
        # a still view's new scale is drawn at the old one's until its static layer is ready
        # (render/staticlayer.py): then stats.size is the old size
        extra = {"fit_layer": True} if layer is not None else {}
        stats = renderer.render(
            fbo, camera, (0, 0, sw, sh), inputs, sim_time_s=sim_time_s, **matrices, **extra
        )
        if extra and stats.size != (0, 0):
            sw, sh = stats.size
        shown, size = turn, (sw, sh)
        pending, self._pending = self._pending, None
        if defer and len(self._targets) > 1:
            if pending is not None and pending[2:] == (out.glo, tuple(viewport)):
                shown, size = pending[0], pending[1]  # the frame before's scene
            self._pending, self._turn = (turn, (sw, sh), out.glo, tuple(viewport)), turn + 1
        self._upscale(shown, size, out, viewport)
        self.last_size = (sw, sh)
        return self.last_size

    def _over_full_layer(self, renderer, out, viewport, size, camera, inputs, t, matrices):
        """A still view's step down from scale 1 while its new layer is drawn in parts: the
        frames copy the old layer, of the output's size, straight into ``out`` (no copy
        into the texture and no upscale: at 1920x1080 those made these frames 9-16 ms).
        The frame whose part ends the refresh copies the new layer, of ``size``, into the
        corner: that picture is copied into the texture and upscaled."""
        x, y, w, h = viewport
        self._pending = None
        stats = renderer.render(
            out, camera, (x, y, *size), inputs, sim_time_s=t, fit_layer=True, **matrices
        )
        drawn = tuple(stats.size) if stats.size != (0, 0) else size
        if drawn != (w, h):
            self._ensure((w, h), 2 if self.defer else 1)
            turn = self._turn % len(self._targets)
            dw, dh = drawn
            bound = self.ctx.fbo  # blit_framebuffer leaves the binding on its target
            blit_framebuffer(self.ctx, out, (x, y, dw, dh), self._targets[turn][2],
                             (0, 0, dw, dh), linear=False)  # fmt: skip
            bound.use()
            self._upscale(turn, drawn, out, viewport)
        self.last_size = drawn
        return self.last_size

    def _upscale(self, index: int, size: tuple[int, int], out, viewport) -> None:
        """Target ``index``'s lower-left ``size`` over ``viewport`` of ``out``."""
        tex, _, fbo = self._targets[index]
        sw, sh = size
        w, h = viewport[2:]
        if self.upscale == "blit":
            blit_framebuffer(self.ctx, fbo, (0, 0, sw, sh), out, viewport)
            return
        # the scaled part's outer texel centres on the output's edges; at scale 1 (an
        # output without depth) texel for pixel
        full = (sw, sh) == (w, h)
        uv = (0.0, 0.0, 1.0, 1.0) if full else (0.5 / w, 0.5 / h, (sw - 0.5) / w, (sh - 0.5) / h)
        target = self.upscale_target(out)  # its scope gives the binding back after
        self.overlay.draw(target, tex, (0, 0, w, h), uv=uv, blend=False, viewport=viewport)

    def _release_scaled(self) -> None:
        for tex, depth, fbo in self._targets:
            release_framebuffer(fbo)
            tex.release()
            depth.release()
        self._targets, self._pending, self._turn = [], None, 0

    def release(self) -> None:
        self._release_scaled()
        if self._out_colour is not None:
            self._out_colour.release()
        self._out = self._out_colour = None
        if self._copy is not None:
            self._copy.release()
            self._copy = None


def _from_full_layer(layer, out, size: tuple[int, int], scaled: tuple[int, int]) -> bool:
    """Whether a still view's static layer is of the output's ``size`` while the frame is
    drawn at ``scaled`` (a step down from scale 1 is under way), into an output it is
    copied into (render/staticlayer.py)."""
    front = getattr(layer, "fbo", None)
    return (
        front is not None
        and front.size == tuple(size)
        and layer.lags(scaled)
        and can_copy_into(out)
    )


class ImageWriter:
    """Writes PNG files on a worker thread (the render loop only hands arrays over)."""

    def __init__(self) -> None:
        self._q: queue.Queue = queue.Queue(maxsize=64)
        self.written: list[str] = []
        self.errors = 0
        self.dropped = 0
        self._thread = threading.Thread(target=self._work, name="simplugin-png", daemon=True)
        self._thread.start()

    def put(self, path: str | Path, image: np.ndarray) -> bool:
        try:
            self._q.put_nowait((str(path), image))
            return True
        except queue.Full:
            self.dropped += 1
            log.warning("image writer busy: %s not written", path)
            return False

    def _work(self) -> None:
        while True:
            item = self._q.get()
            if item is None:
                return
            path, image = item
            try:  # simplugin.outputs: temp file and rename, regular files only, no new folders
                save_image(path, image, "PNG", what="screenshot")
                self.written.append(path)
                log.info("wrote %s", path)
            except (OSError, OutputError) as exc:
                self.errors += 1
                log.error("cannot write %s: %s", path, exc)

    def close(self, timeout: float = 30.0) -> None:
        self._q.put(None)
        self._thread.join(timeout)
