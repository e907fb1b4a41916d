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

**The refresh.** Drawing the layer again costs a whole frame (15 ms at 640x360 on llvmpipe,
30 ms at 1280x720), and through dawn and dusk the light drifts past the tolerance about once
a second at the simulated rate of 1. So once the light has drifted by half the tolerance the
layer is drawn again in the background, in :attr:`StaticLayer.parts` parts over as many
frames, into a second buffer, with the light of the frame the refresh began on; the frames
meanwhile copy the first buffer (still within the tolerance), and the two swap when the
last part is drawn. Only a light that jumps (a time step, a new weather) or a new view
draws the layer whole in one frame.

**The relight.** The layer's draws also write a G-buffer (the two textures' colours, the
normal, the material, the vector to the eye: what the lighting needs of a pixel that does
not depend on the light; render/relight.py). With it, a drift is refreshed by lighting the
front buffer anew in place, a strip of rows a frame (:attr:`StaticLayer.relighting`), and a
light that jumps, a new Eq. 6 regime or ambient table, or a light that moves every frame
(a fast clock) is relit whole (``"relit"``) rather than drawn: no triangle is drawn again
while the view, the size and the detail level stand. A layer made without the G-buffer
(``StaticLayer(gbuffer=False)``) refreshes as above.
"""

from __future__ import annotations

from typing import Any

import moderngl
import numpy as np

from .layerlight import LIGHT_TOLERANCE, SCENE_VALUES, lighting_signature
from .layerplan import TRIANGLE_PIXELS, part_plan, tail_parts, triangle_pixels
from .relight import parts_for as relight_parts_for
from .textures import _libgl, colour_texture, release_framebuffer

# the G-buffer's targets beside the colour (shaders/scene.glsl, GBUFFER), RGBA of these:
# half floats but for the normal (in half floats the specular term's power took the
# rounding to 2/255 at noon, 1280x720; docs/relight_figure.py): a relit layer is within
# 1/255 of the layer drawn at that light (tests/test_relight.py)
GBUFFER_TARGETS = ("f2", "f2", "f4", "f2")

__all__ = [
    "GBUFFER_TARGETS", "LIGHT_TOLERANCE", "SCENE_VALUES", "StaticLayer", "TRIANGLE_PIXELS",
    "can_copy_into", "lighting_signature", "part_plan", "tail_parts", "triangle_pixels",
]  # fmt: skip


GL_READ_FRAMEBUFFER, GL_DRAW_FRAMEBUFFER = 0x8CA8, 0x8CA9
GL_COLOR_BUFFER_BIT, GL_DEPTH_BUFFER_BIT, GL_NEAREST, GL_LINEAR = 0x4000, 0x100, 0x2600, 0x2601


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
    """Two colour (BGRA8) and depth buffers of the viewport's size: the front one, copied
    into the frames, and the back one, being drawn in parts by a refresh."""

    def __init__(self, ctx: moderngl.Context, parts: int = 16, gbuffer: bool = True):
        """``parts``: the parts of a refresh at 640x360 or less; more in proportion to the
        pixels above that (:meth:`parts_for`), up to 16x. ``gbuffer``: the buffers have
        the G-buffer's targets too (:data:`GBUFFER_TARGETS`), and a drift whose layer was
        drawn with them is relit (render/relight.py) rather than drawn again."""
        if parts < 3:
            raise ValueError(f"a refresh needs at least 3 parts, got {parts}")
        self.base_parts = int(parts)
        self.ctx = ctx
        self.gbuffer = bool(gbuffer)
        # the front buffer's G-buffer was written with it (every triangle drawn with the
        # GBUFFER program), the back's so far in the refresh under way; a refresh relights
        self.front_g = self._back_g = self.relighting = self.relit_once = False
        self.relit_moving = self.relit_sky_only = False
        self._gkey: Any = None  # what the front buffer's G-buffer was drawn for
        self._decided_g: Any = None  # this frame's gkey, and that of the refresh under way
        self._refresh_g: Any = None
        self.parts = int(parts)
        self.fbo: moderngl.Framebuffer | None = None  # the front buffer
        self._back: moderngl.Framebuffer | None = None
        self.back_clean = False  # the back buffer is cleared, its refresh's first part need not
        self._key: tuple | None = None  # what the front buffer was drawn for
        self._light: np.ndarray | None = None
        self._view: Any = None  # the view part of that key
        self._prev: tuple[Any, np.ndarray] | None = None  # the frame before's view, light
        self._decided: tuple[tuple, np.ndarray, Any] | None = None  # this frame's key, light, view
        # a refresh under way: the key, light and inputs it draws with (and the view of the
        # frame it began on), the next part
        self._refresh: tuple[tuple, np.ndarray, Any] | None = None
        self.part = 0
        self._last_use = "direct"
        self._age, self._step = 0, 0.0  # frames since the front buffer's light; see _due
        self._since: tuple[int, float] = (0, 0.0)  # (age, drift) the rate is measured from
        # what each part of a refresh draws (plan): the triangles' pixels for a view and size,
        # and the plan for a number of parts
        self._px: np.ndarray = np.zeros(0)
        self._px_key: tuple | None = None
        self._plan: list[list] = []
        self._plan_parts = 0
        self.replanned = False  # the last plan() estimated the pixels anew (a one-off cost)
        # frames that drew the layer whole, relit it whole, drew or relit a part of its
        # refresh, copied it, or went without it (a view that changed)
        self.counts = {"drawn": 0, "relit": 0, "refresh": 0, "copied": 0, "direct": 0}
        self._lit: dict[int, tuple] = {}  # a buffer's relight target and G-buffer (_made)

    @staticmethod
    def _drift(key_a, light_a, key_b, light_b) -> float:
        """The largest lighting difference of two frames of the same key (inf otherwise)."""
        if key_a != key_b or light_a is None or light_a.shape != light_b.shape:
            return float("inf")
        return float(np.max(np.abs(light_a - light_b), initial=0.0))

    def holds(self, key: tuple, light: np.ndarray) -> bool:
        """Whether the front buffer was drawn for ``key`` and lighting within the tolerance."""
        return self._drift(self._key, self._light, key, light) <= LIGHT_TOLERANCE

    def decide(
        self,
        key: tuple,
        light: np.ndarray,
        inputs: Any = None,
        view: Any = None,
        size: tuple[int, int] | None = None,
        gkey: Any = None,
    ) -> str:
        """This frame's use of the layer, counted in :attr:`counts`:

        ``"copied"``: the front buffer holds; ``"refresh"``: the caller draws part
        :attr:`part` of the back buffer with :attr:`refresh_inputs` (``inputs`` of the
        frame the refresh began on), then copies the front one, which holds, or was drawn
        for the same view and light at another render scale or detail level (then the
        frame is drawn at the front buffer's size where the caller allows it,
        ``Renderer.render(fit_layer=True)``, else the front buffer is stretched over the
        viewport, until the refresh ends); ``"drawn"``: the layer does
        not hold, but the view and the light are those of the frame before (or the view is,
        and the frame before copied the layer: the light jumped once), so the caller draws
        it whole, then copies; ``"relit"``: the front buffer's G-buffer was drawn for
        ``gkey`` but its light or ``key`` is not this frame's, so the caller lights it anew
        whole (render/relight.py), then copies; ``"direct"``: the view or the light is
        moving, the frame is drawn without it. A drift of the light within the front
        buffer's ``key`` is refreshed by relighting when its G-buffer holds (:attr:`relighting`).

        ``key`` is all the layer is drawn for, ``view`` (default: ``key``) the part of it
        that moves with the eyepoint, ``size`` the viewport's (for the number of parts),
        ``gkey`` the part of ``key`` the G-buffer depends on (None: the caller draws the
        layer without it, no relight)."""
        light = np.array(light, np.float64)
        view = key if view is None else view
        prev, self._prev = self._prev, (view, light)
        step = self._drift(prev[0], prev[1], view, light) if prev is not None else np.inf
        # a drift, not a jump: the largest step of late, from frames of the usual length (a
        # frame after one drawn whole, or direct, is long: its light moved for 10x longer)
        if step <= LIGHT_TOLERANCE and self._last_use in ("copied", "refresh"):
            self._step = max(step, self._step * 0.995)
        self._age += 1
        drift = self._drift(self._key, self._light, key, light)
        if self._age == 1:  # the first frame after the layer was drawn: its drift is that
            self._since = (1, drift)  # long frame's, and the rate is measured from here
        # the front buffer's light against this frame's, also when it was drawn for another
        # render scale or detail level of the same view (its key differs, its view does not)
        near = drift if drift < np.inf else self._drift(self._view, self._light, view, light)
        keep = self._keeps_transition(key, near, step)
        if self._refresh is not None and (self._refresh[0] != key or near > LIGHT_TOLERANCE):
            if not keep:  # the view changed, the light jumped, or a new scale again
                self._refresh = None
        # the G-buffer holds this view at this size and level: a light that jumped or moves
        # fast, or a new Eq. 6 regime or ambient table, is lit anew whole
        self.relit_once = False
        relightable = self.gbuffer and gkey is not None
        if relightable and self.front_g and gkey == self._gkey and drift > LIGHT_TOLERANCE:
            self._refresh, use = None, "relit"
            self.relit_once = self._last_use != "relit"  # a jump, not a fast light (one-off)
            # a light that goes on moving (a fast clock: relit the frame before too): lit
            # straight into the frame, the front buffer kept as it was (relit into it
            # once the light holds); a jump's first frame is relit into the front buffer
            self.relit_moving = step > LIGHT_TOLERANCE and not self.relit_once
            # only the sky's values moved (its table, remade every 30 s): the sky redrawn
            self.relit_sky_only = not self.relit_moving and self._scene_holds(key, light)
        elif near <= LIGHT_TOLERANCE or keep:
            if self._refresh is None:
                self._maybe_refresh(key, light, inputs, drift, size, gkey)
            use = "copied" if self._refresh is None else "refresh"
        elif prev is not None and (
            step <= LIGHT_TOLERANCE
            # a still view whose light jumped once (a time step, a new weather, the
            # ambient table replaced): drawn at once, one whole frame rather than two;
            # or whose light moves every frame, when the G-buffer can be drawn: relit after
            or (prev[0] == view and (self._last_use in ("copied", "refresh") or relightable))
        ):
            use = "drawn"
        else:
            use = "direct"
        self._decided, self._decided_g, self._last_use = (key, light, view), gkey, use
        self.counts[use] += 1
        return use

    def _scene_holds(self, key, light: np.ndarray) -> bool:
        """Whether the front buffer's scene values (:data:`SCENE_VALUES`) are within the
        tolerance of ``light``'s, for the same ``key``."""
        if key != self._key or self._light is None or self._light.shape != light.shape:
            return False
        d = np.abs(self._light[:SCENE_VALUES] - light[:SCENE_VALUES])
        return float(np.max(d, initial=0.0)) <= LIGHT_TOLERANCE

    def sky_drawn(self) -> None:
        """The caller drew the sky anew into the front buffer for the frame :meth:`decide`
        was last asked about (``relit_sky_only``): its sky's values are that frame's, its
        scene's stay those it was lit with."""
        assert self._decided is not None and self._light is not None
        light = self._decided[1]
        self._light = np.concatenate([self._light[:SCENE_VALUES], light[SCENE_VALUES:]])

    def _keeps_transition(self, key, near: float, step: float) -> bool:
        """Whether a refresh for a new render scale or detail level (this frame's ``key``)
        goes on although the front buffer shown meanwhile has drifted past the tolerance:
        when its parts write the G-buffer (which does not depend on the light) and the
        light drifts (a step within the tolerance, the same view). Once swapped in, the
        layer is relit whole. At 1280x720 dawn, such a refresh of 52 parts dropped at its
        37th made the layer drawn whole: 66-123 ms (bench/bench_layer_use.py --trace)."""
        r = self._refresh
        return (
            r is not None
            and r[0] == key
            and key != self._key
            and self._refresh_g is not None
            and near < np.inf
            and step <= LIGHT_TOLERANCE
        )

    def _maybe_refresh(self, key, light, inputs, drift: float, size, gkey) -> None:
        """Begin a refresh if one is due (:meth:`_due`): of the front buffer's own key, by
        relighting it in place, strip by strip, when its G-buffer holds; else by drawing."""
        size = size or (self.fbo.size if self.fbo else (1, 1))
        relight = self.front_g and drift < np.inf
        parts = relight_parts_for(size) if relight else self.parts_for(size)
        rate = self._rate(drift)
        if self._due(drift, rate, parts):
            # a front buffer is P frames old when it is swapped in and shown P more: a light
            # drifting at r per frame needs 2 r P within the tolerance, so a fast drift
            # (dawn) gets fewer, bigger parts rather than a whole frame
            if rate > 0.0:
                parts = max(min(4, parts), min(parts, int(0.4 * LIGHT_TOLERANCE / rate)))
            self._refresh, self.part, self.parts = (key, light, inputs), 0, parts
            self.relighting, self._refresh_g = relight, (gkey if self.gbuffer else None)

    def _rate(self, drift: float) -> float:
        """The drift a frame since the front buffer's light (0 while unknown: a new scale or
        level, or one frame only). At start-up the rate of the one long frame after the
        first layer, put over 64 parts, began a refresh at once, and again after it, for a
        second of heavier frames that made the adapt policy step down."""
        age0, drift0 = self._since
        if drift == np.inf or self._age <= age0:
            return 0.0
        return max(drift - drift0, 0.0) / (self._age - age0)

    def _due(self, drift: float, rate: float, parts: int) -> bool:
        """Whether a refresh must begin now for the front buffer to be still within the
        tolerance when it ends ``parts`` frames on: at ``rate``, the drift per frame since
        the front buffer's light (with a margin), plus the largest step of late (values
        that come in steps: the sky table, remade every 30 s). A new scale or level
        (``drift`` inf) begins at once; before the rate is known, at half the tolerance.
        Through dawn at 1280x720 (64 parts) a refresh begun at half the tolerance ended
        beyond it, and the layer was drawn whole every second: hence the rate."""
        if rate == 0.0 and drift >= 0.5 * LIGHT_TOLERANCE:  # no rate yet: at half of it
            return True
        return drift + 1.25 * rate * parts + self._step >= LIGHT_TOLERANCE

    def lags(self, size: tuple[int, int]) -> bool:
        """Whether a frame of ``size`` would find the front buffer of another size while the
        view stands still (the frame before used the layer): a new render scale, whose
        frames are best drawn at the front buffer's size until the refresh ends
        (``Renderer.render(fit_layer=True)``) rather than stretch it."""
        if self.fbo is None or self._last_use == "direct":
            return False
        return self.fbo.size != (int(size[0]), int(size[1]))

    @property
    def in_transition(self) -> bool:
        """A refresh is under way for another render scale or detail level than the front
        buffer's (not for a drift of the light): the frames meanwhile show the old level
        and pay for the new one's parts, so they tell nothing of either (one-off)."""
        return self._refresh is not None and self._refresh[0] != self._key

    def parts_for(self, size: tuple[int, int]) -> int:
        """The parts of a refresh of a layer of ``size``: the pixels cost most, so in
        proportion to them above 640x360 (64 at 1280x720), at least the base number."""
        scale = size[0] * size[1] / (640 * 360)
        return int(min(16 * self.base_parts, max(self.base_parts, round(self.base_parts * scale))))

    @property
    def refresh_inputs(self) -> Any:
        """The inputs the refresh under way draws with (those of the frame it began on)."""
        return None if self._refresh is None else self._refresh[2]

    def _made(self, fbo: moderngl.Framebuffer | None, size) -> moderngl.Framebuffer:
        if fbo is not None and fbo.size == size:
            return fbo
        self._release(fbo)
        ctx = self.ctx
        colour, depth = colour_texture(ctx, size), ctx.depth_renderbuffer(size)
        g = [ctx.texture(size, 4, dtype=dtype) for dtype in GBUFFER_TARGETS]
        for tex in g:
            tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
        made = ctx.framebuffer([colour, *g] if self.gbuffer else [colour], depth)
        if self.gbuffer:  # the relight's: the colour only, the depth tested, not written
            lit = ctx.framebuffer([colour], depth)
            lit.depth_mask = False
            self._lit[made.glo] = (lit, g)
        return made

    def relight_target(self, fbo: moderngl.Framebuffer | None = None) -> tuple:
        """The colour and depth (depth writes off) of the front buffer, or of ``fbo`` (one
        of the layer's, from :meth:`target`), for the relight pass, and its G-buffer's
        textures."""
        fbo = self.fbo if fbo is None else fbo
        assert fbo is not None and self.gbuffer, "relight_target without a G-buffer"
        return self._lit[fbo.glo]

    def target(self, size: tuple[int, int], use: str = "drawn") -> moderngl.Framebuffer:
        """The buffer to draw into this frame (made again for a new ``size``): the front one
        for ``"drawn"``, invalid until :meth:`drawn`; the back one for ``"refresh"``."""
        size = (int(size[0]), int(size[1]))
        if use == "refresh":
            if self._back is None or self._back.size != size:
                self._back, self.back_clean = self._made(self._back, size), False
            return self._back
        self.fbo = self._made(self.fbo, size)
        self._key = self._light = None
        if self._back is None or self._back.size != size:
            # the back buffer too, now, in this one-off frame: made and first written in a
            # refresh's first part, its pages took that frame from 4 to 11-14 ms (1280x720)
            self._back = self._made(self._back, size)
            self._back.clear(0.0, 0.0, 0.0, 1.0, depth=1.0)
            self.back_clean = True
        return self.fbo

    def clear_back(self, timed) -> bool:
        """Clear the back buffer now, if it is not yet, so that the next refresh's first
        part need not: called on a copied frame, which has the time (at 1920x1080 the clear
        made the first part 4.2 ms against 3.3 ms for the others). ``timed`` runs the call
        (``DrawStats.timed``). Returns whether it cleared."""
        if self._back is None or self.back_clean or self._refresh is not None:
            return False
        timed(self._back.clear, 0.0, 0.0, 0.0, 1.0, depth=1.0)
        self.back_clean = True
        return True

    def begin_part(self, timed, gbuffer: bool = False) -> None:
        """Before part :attr:`part` of the refresh is drawn into the back buffer: the first
        part clears it unless a copied frame did (:meth:`clear_back`); after any part it is
        no longer clean. ``timed`` runs the clear (``DrawStats.timed``); ``gbuffer``: the
        part is drawn with the GBUFFER program."""
        if self.part == 0 and not self.back_clean and self._back is not None:
            timed(self._back.clear, 0.0, 0.0, 0.0, 1.0, depth=1.0)
        self.back_clean = False
        self._back_g = gbuffer and (self.part == 0 or self._back_g)

    def drawn(self, gbuffer: bool = False) -> None:
        """The caller drew the front buffer whole for the frame :meth:`decide` was last
        asked about (a refresh under way is dropped); ``gbuffer``: with the GBUFFER
        program, so that a drift of its light is relit."""
        assert self._decided is not None, "drawn() before decide()"
        self._key, self._light, self._view = self._decided
        self._refresh, self._age = None, 0
        self.front_g = self.gbuffer and gbuffer
        self._gkey = self._decided_g if self.front_g else None

    def part_drawn(self) -> None:
        """The caller drew part :attr:`part` of the refresh; after the last, the buffers swap."""
        assert self._refresh is not None, "part_drawn() without a refresh"
        self.part += 1
        if self.part >= self.parts and self.relighting:  # lit anew in place: no swap
            self._light = self._refresh[1]
            self._refresh, self._age, self._since = None, self.parts, (0, 0.0)
            self.relighting = False
        elif self.part >= self.parts:
            self.fbo, self._back = self._back, self.fbo
            self.front_g = self.gbuffer and self._back_g
            self._gkey = self._refresh_g if self.front_g else None
            self.back_clean = False  # the old front buffer
            self._key, self._light = self._refresh[0], self._refresh[1]
            self._view = self._prev[0] if self._prev is not None else None
            self._refresh, self._age = None, self.parts
            self._since = (0, 0.0)  # the light the refresh began with: its drift from there

    def plan(self, key: Any, ranges: list, batch: Any, VP: np.ndarray, size) -> list[list]:
        """What each part of a refresh draws of the static batch's ``ranges``
        (:func:`part_plan`). The triangles' pixels (:func:`triangle_pixels` of
        ``batch.static_indices`` and ``batch.static_positions``, about 2 ms for 20,000
        triangles) are worked out once for a view's ranges (``key``) and size, on the frame
        that draws the layer whole or begins a refresh for a new size (a one-off cost:
        :attr:`replanned`), and kept for its refreshes; the plan itself (0.1 ms) once for
        each number of parts."""
        px_key = (key, tuple(size))
        self.replanned = px_key != self._px_key
        if self.replanned:
            self._px = triangle_pixels(
                ranges, batch.static_indices, batch.static_positions, VP, size
            )
            self._px_key, self._plan_parts = px_key, 0
        if self._plan_parts != self.parts:
            self._plan, self._plan_parts = part_plan(ranges, self.parts, self._px), self.parts
        return self._plan

    def invalidate(self) -> None:
        """Forget the layer (the next still frame draws it again)."""
        self._key = self._light = self._view = self._prev = self._refresh = self._decided = None
        self.front_g = self.relighting = False
        self._gkey = None
        self._last_use, self._age, self._step, self._since = "direct", 0, 0.0, (0, 0.0)

    def copy_to(self, fbo: moderngl.Framebuffer, viewport, depth_only: bool = False) -> None:
        """Colour and depth of the front buffer into ``viewport`` of ``fbo``: same size,
        nearest (a memory copy on llvmpipe); into a viewport of another size (a refresh for
        a new render scale under way, a caller that cannot draw at the old size),
        stretched (colour linear, depth nearest: llvmpipe's slow path, 5-10 ms at 1280x720
        and a shader compiled on first use). The draw binding is left on ``fbo``."""
        assert self.fbo is not None, "copy_to before the layer was drawn"
        x, y, w, h = viewport
        sw, sh = self.fbo.size
        gl = _libgl()
        fbo.use()
        gl.glBindFramebuffer(GL_READ_FRAMEBUFFER, self.fbo.glo)
        gl.glBindFramebuffer(GL_DRAW_FRAMEBUFFER, fbo.glo)
        if depth_only:  # the colour is lit into ``fbo`` after (render/relight.py)
            bits = [(GL_DEPTH_BUFFER_BIT, GL_NEAREST)]
        elif (sw, sh) == (w, h):
            bits = [(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT, GL_NEAREST)]
        else:
            bits = [(GL_COLOR_BUFFER_BIT, GL_LINEAR), (GL_DEPTH_BUFFER_BIT, GL_NEAREST)]
        for mask, filt in bits:
            gl.glBlitFramebuffer(0, 0, sw, sh, x, y, x + w, y + h, mask, filt)
        gl.glBindFramebuffer(GL_READ_FRAMEBUFFER, fbo.glo)

    def release(self) -> None:
        self._release(self.fbo)
        self._release(self._back)
        self.fbo = self._back = None
        self.invalidate()

    def _release(self, fbo: moderngl.Framebuffer | None) -> None:
        if fbo is not None:
            lit = self._lit.pop(fbo.glo, None)
            if lit is not None:
                release_framebuffer(lit[0])
            for a in (*fbo.color_attachments, fbo.depth_attachment):
                if a is not None:
                    a.release()
            release_framebuffer(fbo)
