"""The HUD: lines of text rendered with Pillow into a texture, drawn as an overlay.

Text is rasterised off the render thread: :meth:`Hud.set_lines` hands the newest lines to a
worker thread (latest wins, never blocks), the worker draws them with Pillow into a
premultiplied RGBA image, and :meth:`Hud.draw` (render thread, the only GL) uploads a finished
image when there is one and draws it with ``shaders/hud.glsl``. ``threaded=False`` draws the
text synchronously in ``set_lines`` (tests, screenshots).

:class:`Overlay` is the textured-rectangle program the HUD and the render-scale upscale share.
"""

from __future__ import annotations

import logging
import math
import threading
from functools import lru_cache
from pathlib import Path

import moderngl
import numpy as np

from .render.context import gl_scope
from .render.shaders import load_program

log = logging.getLogger(__name__)

_FONT_CANDIDATES = (
    "/usr/share/fonts/truetype/dejavu/DejaVuSansMono.ttf",
    "/usr/share/fonts/dejavu/DejaVuSansMono.ttf",
    "/Library/Fonts/Menlo.ttc",
    "C:/Windows/Fonts/consola.ttf",
)


@lru_cache(maxsize=8)
def _font(size: int):
    from PIL import ImageFont

    for path in _FONT_CANDIDATES:
        if Path(path).is_file():
            try:
                return ImageFont.truetype(path, size)
            except OSError:
                continue
    try:  # Pillow >= 10.1 scales its built-in font
        return ImageFont.load_default(size=size)
    except TypeError:  # pragma: no cover - older Pillow
        return ImageFont.load_default()


# Glyphs and lines are cached beside Pillow, which draws them: Pillow's ImageDraw.text
# rasterises every glyph anew at each call (the demo's eight lines, four times a second:
# 6.1 ms of CPU, holding the GIL the render thread needs); cached, about 1 ms for a panel
# of new lines and nothing for a line seen before (tests/test_demo_hud.py compares both).
@lru_cache(maxsize=1024)
def _glyph(font_px: int, ch: str) -> tuple[np.ndarray, int, float]:
    """A character's coverage (float32 0-1, from the line's top), the column of its
    left edge from the pen, and the pen's advance."""
    from PIL import Image, ImageDraw

    font = _font(font_px)
    x0, _, x1, y1 = font.getbbox(ch)
    left = min(0, math.floor(x0))
    img = Image.new("L", (max(1, math.ceil(x1) - left), max(1, math.ceil(y1))))
    ImageDraw.Draw(img).text((-left, 0), ch, font=font, fill=255)
    coverage = np.asarray(img, np.float32) / 255.0
    coverage.setflags(write=False)  # shared by every line that has the character
    return coverage, left, float(font.getlength(ch))


@lru_cache(maxsize=256)
def _line(font_px: int, text: str) -> np.ndarray:
    """A line's coverage (float32 0-1), its glyphs at the pen's rounded positions."""
    placed, x = [], 0.0
    for ch in text:
        g, left, advance = _glyph(font_px, ch)
        placed.append((g, max(0, int(round(x)) + left)))
        x += advance
    h = max((g.shape[0] for g, _ in placed), default=1)
    mask = np.zeros((h, max((x + g.shape[1] for g, x in placed), default=0)), np.float32)
    for g, x in placed:
        view = mask[: g.shape[0], x : x + g.shape[1]]
        np.maximum(view, g, out=view)
    mask.setflags(write=False)
    return mask


def render_text(lines: list[str], font_px: int = 16, pad: int = 8) -> np.ndarray:
    """Lines of text on a translucent dark panel: ``(H, W, 4) uint8``, premultiplied alpha,
    row 0 at the top: white text with a black shadow one pixel down and right, laid over
    the panel as Pillow lays text (each channel towards the ink by the coverage)."""
    masks = [_line(font_px, text) for text in lines or [""]]
    line_h = int(max(m.shape[0] for m in masks) * 1.15) + 1
    w = max(m.shape[1] for m in masks) + 2 * pad
    h = line_h * max(1, len(lines)) + 2 * pad
    text = np.zeros((h, w), np.float32)
    for i, m in enumerate(masks):
        y = pad + i * line_h
        text[y : y + m.shape[0], pad : pad + m.shape[1]] = m
    shadow = np.zeros_like(text)
    shadow[1:, 1:] = text[:-1, :-1]
    alpha = 150.0 / 255.0 * (1.0 - shadow) + shadow  # the panel, then the shadow (black)
    alpha += (1.0 - alpha) * text  # then the text (white): colour = text, alpha over
    out = np.empty((h, w, 4), np.uint8)
    out[..., 3] = np.rint(alpha * 255.0)
    out[..., :3] = np.rint(text * alpha * 255.0)[..., None]
    return out


class Overlay:
    """Draws a texture into a rectangle of a framebuffer (``shaders/hud.glsl``).

    ``copy=True``: the texels as they are, opaque (no opacity, no blending): the upscale's
    variant, which llvmpipe can run on its fast copy path (``shaders/hud.glsl``, COPY)."""

    def __init__(self, ctx: moderngl.Context, *, copy: bool = False):
        self.ctx = ctx
        self.copy = copy
        self.program = load_program(ctx, "hud.glsl", ("COPY",) if copy else ())
        self.program["u_tex"] = 0
        self.vao = ctx.vertex_array(self.program, [])
        self._u: dict[str, moderngl.Uniform] = {}
        for name in ("u_rect", "u_uv") if copy else ("u_rect", "u_uv", "u_opacity"):
            member = self.program[name]
            assert isinstance(member, moderngl.Uniform), name
            self._u[name] = member

    def draw(
        self,
        fbo: moderngl.Framebuffer,
        texture: moderngl.Texture,
        rect_px: tuple[int, int, int, int],
        *,
        uv: tuple[float, float, float, float] = (0.0, 0.0, 1.0, 1.0),
        blend: bool = True,
        opacity: float = 1.0,
        viewport: tuple[int, int, int, int] | None = None,
    ) -> None:
        """``rect_px`` = (x, y, w, h) in pixels of ``viewport`` (default: the whole ``fbo``),
        y up from the bottom."""
        ctx = self.ctx
        vx, vy, vw, vh = viewport or (0, 0, *fbo.size)
        x, y, w, h = rect_px
        x0, x1 = 2.0 * x / vw - 1.0, 2.0 * (x + w) / vw - 1.0
        y0, y1 = 2.0 * y / vh - 1.0, 2.0 * (y + h) / vh - 1.0
        self._u["u_rect"].value = (x0, y0, x1, y1)
        self._u["u_uv"].value = tuple(float(c) for c in uv)
        if self.copy:
            if blend or opacity != 1.0:
                raise ValueError("a copy overlay draws opaque texels: no blend, opacity 1")
        else:
            self._u["u_opacity"].value = float(opacity)
        with gl_scope(ctx, fbo, moderngl.BLEND if blend else moderngl.NOTHING):
            prev_viewport = ctx.viewport
            ctx.viewport = (vx, vy, vw, vh)
            if blend:
                ctx.blend_func = moderngl.ONE, moderngl.ONE_MINUS_SRC_ALPHA
            texture.use(0)
            self.vao.render(moderngl.TRIANGLE_STRIP, vertices=4)
            if blend:
                ctx.blend_func = moderngl.DEFAULT_BLENDING  # type: ignore[assignment]  # the stub types it as a pair; moderngl takes this constant
            ctx.viewport = prev_viewport

    def release(self) -> None:
        self.vao.release()
        self.program.release()


class Hud:
    """Text overlay in the top-left corner. ``set_lines`` from the loop (cheap), ``draw`` each
    frame after the scene."""

    def __init__(
        self,
        ctx: moderngl.Context,
        *,
        font_px: int = 16,
        margin: int = 10,
        threaded: bool = True,
        overlay: Overlay | None = None,
    ):
        self.ctx = ctx
        self.font_px = font_px
        self.margin = margin
        self._own_overlay = overlay is None  # released by close()
        self.overlay = overlay or Overlay(ctx)
        self.visible = True
        self._tex: moderngl.Texture | None = None
        self._lines: list[str] | None = None
        self._ready: np.ndarray | None = None  # a finished image waiting for upload
        self._lock = threading.Lock()
        self._wake = threading.Event()
        self._stop = False
        self._pending: list[str] | None = None
        self._busy = False  # the worker is drawing lines it took
        self.images = 0  # images drawn by the worker (for tests and the report)
        self._thread: threading.Thread | None = None
        if threaded:
            self._thread = threading.Thread(target=self._work, name="simplugin-hud", daemon=True)
            self._thread.start()

    @property
    def lines(self) -> list[str]:
        """The lines last set (what the HUD shows, or is about to)."""
        return list(self._lines or [])

    def set_lines(self, lines: list[str]) -> None:
        """Show these lines from the next finished image on. Never blocks on the text work."""
        if lines == self._lines:
            return
        self._lines = list(lines)
        if self._thread is None:
            self._publish(render_text(self._lines, self.font_px))
            return
        with self._lock:
            self._pending = self._lines
        self._wake.set()

    def _publish(self, img: np.ndarray) -> None:
        with self._lock:
            self._ready = img
            self.images += 1
            self._busy = False

    def _work(self) -> None:
        while True:
            self._wake.wait()
            self._wake.clear()
            if self._stop:
                return
            with self._lock:
                lines, self._pending = self._pending, None
                self._busy = lines is not None
            if lines is None:
                continue
            try:
                img = render_text(lines, self.font_px)
            except Exception:  # noqa: BLE001 - a font problem must not kill the loop
                log.exception("HUD text rendering failed")
                with self._lock:
                    self._busy = False
                continue
            self._publish(img)

    def wait_idle(self, timeout: float = 2.0) -> bool:
        """Wait until the worker has finished the latest lines (tests, screenshots)."""
        import time

        end = time.perf_counter() + timeout
        while time.perf_counter() < end:
            with self._lock:
                if self._pending is None and not self._busy and not self._wake.is_set():
                    return True
            time.sleep(0.002)
        return False

    def upload(self) -> None:
        """Upload a newly finished image, if any (render thread only), into a new texture.

        Writing into the texture the HUD already had waited on llvmpipe for the frames in
        flight: with two (the default) 3.1-3.4 ms a write at 1280x720 against 0.5-2.0 ms
        for a new texture (``python bench/bench_hud_upload.py``); in the README demo, median
        3.6-4.1 ms and worst 24-34 ms against 0.43-0.46 and 1.5 ms, about 40 uploads in 600
        frames. The old texture is released at once: the driver keeps it until the frames
        that read it are done. The loop calls this at the start of a frame."""
        with self._lock:
            img, self._ready = self._ready, None
        if img is None:
            return
        h, w = img.shape[:2]
        data = np.ascontiguousarray(img[::-1]).tobytes()  # GL rows go bottom-up
        tex = self.ctx.texture((w, h), 4, data)
        tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
        if self._tex is not None:
            self._tex.release()
        self._tex = tex

    def draw(self, fbo: moderngl.Framebuffer, viewport: tuple[int, int, int, int] | None = None):
        """Upload a newly finished image (if :meth:`upload` has not) and draw the panel
        (render thread only)."""
        self.upload()
        if not self.visible or self._tex is None:
            return
        vx, vy, vw, vh = viewport or (0, 0, *fbo.size)
        w, h = self._tex.size
        rect = (self.margin, vh - self.margin - h, w, h)
        self.overlay.draw(fbo, self._tex, rect, viewport=(vx, vy, vw, vh))

    def close(self) -> None:
        self._stop = True
        self._wake.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
        if self._tex is not None:
            self._tex.release()
            self._tex = None
        if self._own_overlay:
            self.overlay.release()
            self._own_overlay = False
