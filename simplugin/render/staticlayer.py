"""The static layer: what a still view shows of the airport, drawn once and copied.

A tower cab's channels look out of fixed windows: from frame to frame their view matrix does
not change, and at the simulated rate of 1 the light changes so slowly that the buildings,
the pavement, the parked aircraft and the sky come out the same for seconds. The renderer
(``Renderer(static_layer=True)``, the default) draws them once into this layer's colour and
depth buffer and, while the view and the light stay, starts each frame with a copy of both
(``glBlitFramebuffer``, same size, nearest: llvmpipe does it as a memory copy, about 0.1 ms
at 640x360, against 5-10 ms to draw them). Only the movers (the traffic) and the light
points are drawn every frame, depth-tested against the copy.

The layer is drawn when anything it was drawn with changes: the view or projection,
the viewport's size, the program variant (Eq. 6 regime, detail level), the detail settings,
or a lighting value (simplugin.frame.LightingInputs, and the frame constants ``w`` and
``Ipa``) by more than :data:`LIGHT_TOLERANCE`, and only once the frame before was the same
(within the tolerance) as this one: a moving eyepoint (a flight simulator's, a tower camera
being panned) or a fast clock (the demo's day in two minutes) changes every frame, and
those frames are drawn straight into the output as without the layer, so they pay nothing
for it but the comparison (docs/performance.md, "Session 10").

The tolerance keeps a kept layer within 1/255 of a frame drawn afresh: sRGB's steepest slope
is 12.92 (linear values under 0.0031), so a linear colour off by 2.5e-4 is off by at most
0.0032 = 0.8/255 after the encode (tests/test_static_layer.py draws both and compares).
"""

from __future__ import annotations

import moderngl
import numpy as np

from .textures import _libgl, colour_texture

# the largest change of any lighting value (linear colour, unit vector component, Eq. 6
# weight, the moon's phase; the fog's extinction per km and its top in km) that keeps the layer
LIGHT_TOLERANCE = 2.5e-4

GL_READ_FRAMEBUFFER, GL_DRAW_FRAMEBUFFER = 0x8CA8, 0x8CA9
GL_COLOR_BUFFER_BIT, GL_DEPTH_BUFFER_BIT, GL_NEAREST = 0x4000, 0x100, 0x2600


def lighting_signature(li, w: float, ipa) -> np.ndarray:
    """Every lighting value the scene and sky programs read, as one float64 vector:
    compared with :data:`LIGHT_TOLERANCE` to decide whether a kept layer still holds."""
    parts = [
        (w, li.fog_beta * 1000.0, li.fog_top_m / 1000.0, li.moon_phase),
        ipa,
        li.sun_dir,
        li.ipd,
        li.ips,
        li.fog_colour,
        li.moon_ambient,
        li.zenith,
        li.horizon,
        li.ground,
        li.sun_colour,
        li.moon_dir,
        li.moon_colour,
    ]
    vec = np.concatenate([np.asarray(p, np.float64).ravel() for p in parts])
    if li.sky is not None:
        vec = np.concatenate([vec, np.asarray(li.sky, np.float64).ravel()])
    return vec


def can_copy_into(fbo: moderngl.Framebuffer) -> bool:
    """True when ``fbo`` takes the layer's copy: one colour buffer and a depth buffer, both
    made by moderngl (so of known formats: a depth blit needs the same depth format), not
    multisampled (a blit into a multisampled buffer is an error in GL 3.3). A window's or
    a host's framebuffer does not; the caller renders into a texture of its own instead."""
    depth = fbo.depth_attachment
    colours = fbo.color_attachments
    if depth is None or len(colours) != 1:
        return False
    return all(getattr(a, "samples", 1) == 0 for a in (depth, colours[0]))


class StaticLayer:
    """A colour (BGRA8) and depth buffer of the viewport's size, with what it was drawn for."""

    def __init__(self, ctx: moderngl.Context):
        self.ctx = ctx
        self.fbo: moderngl.Framebuffer | None = None
        self._key: tuple | None = None
        self._light: np.ndarray | None = None
        self._prev: tuple[tuple, np.ndarray] | None = None  # the frame before's key, light
        # frames that drew the layer, copied it, or went without it (a view that changed)
        self.counts = {"drawn": 0, "copied": 0, "direct": 0}

    @staticmethod
    def _same(key_a, light_a, key_b, light_b) -> bool:
        if key_a != key_b or light_a is None or light_a.shape != light_b.shape:
            return False
        return float(np.max(np.abs(light_a - light_b), initial=0.0)) <= LIGHT_TOLERANCE

    def holds(self, key: tuple, light: np.ndarray) -> bool:
        """Whether the layer was drawn for ``key`` and lighting within the tolerance."""
        return self._same(self._key, self._light, key, light)

    def decide(self, key: tuple, light: np.ndarray) -> str:
        """This frame's use of the layer: ``"copied"`` (it holds), ``"drawn"`` (draw it, then
        copy: the view was the same the frame before), or ``"direct"`` (the view or the
        light is moving: draw the frame without it). Counted in :attr:`counts`."""
        prev, self._prev = self._prev, (key, np.array(light, np.float64))
        if self.holds(key, light):
            use = "copied"
        elif prev is not None and self._same(prev[0], prev[1], key, light):
            use = "drawn"
        else:
            use = "direct"
        self.counts[use] += 1
        return use

    def target(self, size: tuple[int, int]) -> moderngl.Framebuffer:
        """The layer's framebuffer, made (again) for ``size``; the caller draws into it and
        then calls :meth:`drawn`."""
        size = (int(size[0]), int(size[1]))
        if self.fbo is None or self.fbo.size != size:
            self._release()
            self.fbo = self.ctx.framebuffer(
                [colour_texture(self.ctx, size)], self.ctx.depth_renderbuffer(size)
            )
        self._key = self._light = None  # invalid until drawn
        return self.fbo

    def drawn(self) -> None:
        """The caller drew the layer for the frame :meth:`decide` was last asked about."""
        assert self._prev is not None, "drawn() before decide()"
        self._key, self._light = self._prev

    def invalidate(self) -> None:
        """Forget the layer (the next still frame draws it again)."""
        self._key = self._light = self._prev = None

    def copy_to(self, fbo: moderngl.Framebuffer, viewport: tuple[int, int, int, int]) -> None:
        """Colour and depth of the layer into ``viewport`` of ``fbo`` (same size, nearest).
        The draw binding is left on ``fbo``."""
        assert self.fbo is not None, "copy_to before the layer was drawn"
        x, y, w, h = viewport
        gl = _libgl()
        fbo.use()
        gl.glBindFramebuffer(GL_READ_FRAMEBUFFER, self.fbo.glo)
        gl.glBindFramebuffer(GL_DRAW_FRAMEBUFFER, fbo.glo)
        gl.glBlitFramebuffer(
            0, 0, w, h, x, y, x + w, y + h,
            GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT, GL_NEAREST,
        )  # fmt: skip
        gl.glBindFramebuffer(GL_READ_FRAMEBUFFER, fbo.glo)

    def _release(self) -> None:
        if self.fbo is not None:
            for a in (*self.fbo.color_attachments, self.fbo.depth_attachment):
                if a is not None:
                    a.release()
            self.fbo.release()
        self.fbo = None

    def release(self) -> None:
        self._release()
        self.invalidate()
