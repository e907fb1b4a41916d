"""The renderer's passes through the static layer (render/staticlayer.py): how a frame uses
it, and the layer drawn whole, a part of its refresh drawn, or the layer relit from its
G-buffer (render/relight.py), before the copy and the movers.

A mixin of :class:`simplugin.render.renderer.Renderer`, kept apart so that each module
stays readable; it uses the renderer's buffers, variants, sky and relight passes.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any

from ..frame import LightingInputs
from .layerplan import tail_parts
from .relight import strip as relight_strip
from .staticlayer import StaticLayer, can_copy_into, lighting_signature


class LayerPasses:
    """The static layer's part of :meth:`Renderer.render`."""

    # the renderer's, which this mixin uses
    ctx: Any
    static_layer: StaticLayer | None
    buffers: Any
    variants: Any
    relight: Any
    min_pixels: float
    cull: bool
    lod: bool
    cull_faces: bool
    _view: Any
    _static_key: Any
    _ambient_src: Any
    _draw_instanced: Callable[..., None]
    _draw_sky: Callable[..., None]
    _draw_static: Callable[..., None]
    _enable_scene_state: Callable[[], None]
    _scene_uniform_bytes: Callable[..., list]
    _specular: Callable[[LightingInputs], bool]
    _static_ranges_for: Callable[..., list]
    _variant: Callable[..., tuple]
    _warm: Callable[[Any], None]
    _write_frame_uniforms: Callable[..., None]

    def _layer_use(
        self, fbo, viewport, prog, lod_d, mpp, inputs, fc
    ) -> tuple[str, StaticLayer | None]:
        """How this frame uses the static layer (StaticLayer.decide), and the layer: "direct"
        with None when it is off or ``fbo`` cannot take its copy."""
        layer = self.static_layer
        if layer is None or not can_copy_into(fbo):
            return "direct", None
        key = (
            self._view.key, tuple(viewport[2:]), id(prog), id(self._ambient_src), lod_d, mpp,
            self.min_pixels, self.cull, self.lod, self.cull_faces,
        )  # fmt: skip
        light = lighting_signature(inputs, *fc)
        gkey = key[:2] + key[4:]  # the G-buffer's: not the program variant, not the table
        use = layer.decide(key, light, inputs, view=self._view.key, size=viewport[2:], gkey=gkey)
        return use, layer

    def _layer_then_movers(self, layer, use, fbo, viewport, draw, sim_time_s, ivao, fit) -> tuple:
        """The static layer (drawn or relit whole first when ``use`` is "drawn" or "relit",
        one part of its refresh drawn first when "refresh"), copied into ``viewport`` of
        ``fbo``; then the movers; then, for a refresh that relights, one strip of the
        front buffer (shown from the next frame on: relit before the copy, the copy waited
        for it, and a strip frame cost 8.5-9.3 ms against 4.8 ms copied at 1280x720).
        Returns the viewport drawn: with ``fit``, while the layer copied is of another
        size (a refresh for a new one is under way), the layer's own from the same corner;
        ``fbo`` is bound again, with that viewport."""
        stats, VP, eye, lod_d, mpp, bias, planes, inputs, svao = draw
        w, h = viewport[2:]
        if use == "relit" and layer.relit_moving:  # lit into the frame: see _relit_into
            return self._relit_into(layer, fbo, viewport, draw, sim_time_s, ivao)
        if use == "relit" and layer.relit_sky_only:
            pass  # the sky's values only: the sky redrawn after the movers (below)
        elif use == "relit":  # the G-buffer holds this view: lit anew whole, this frame's light
            self._relight(layer, stats, VP, eye, inputs, None)
            layer.drawn(True)
        elif use == "drawn" or (use == "refresh" and not layer.relighting):
            self._draw_layer(layer, use, draw, (w, h), sim_time_s)
        elif use == "copied":
            layer.clear_back(stats.timed)  # for the next refresh's first part
        lw, lh = layer.fbo.size
        if (
            fit
            and (lw, lh) != (w, h)
            and viewport[0] + lw <= fbo.width
            and viewport[1] + lh <= fbo.height
        ):
            viewport = (viewport[0], viewport[1], lw, lh)  # a same-size copy, not a stretch
            lod_d, mpp = lod_d * lh / h, mpp * h / lh  # the movers' levels for that size
        stats.timed(layer.copy_to, fbo, viewport)
        self.ctx.viewport = viewport
        self._draw_instanced(
            stats, VP, eye, lod_d, mpp * bias, mpp, planes, sim_time_s, ivao, lods=False
        )
        if use == "refresh" and layer.relighting:  # one strip, the refresh's light
            self._relight(layer, stats, VP, eye, layer.refresh_inputs, layer.part)
            layer.part_drawn()
            fbo.use()
            self.ctx.viewport = viewport
        elif use == "relit" and layer.relit_sky_only:  # shown from the next frame, as a strip
            target, _ = layer.relight_target()
            target.use()  # (its depth writes off)
            self.ctx.viewport = (0, 0, *target.size)
            self._draw_sky(stats, VP, eye, inputs)
            layer.sky_drawn()
            self._enable_scene_state()
            fbo.use()
            self.ctx.viewport = viewport
        return viewport

    def _relit_into(self, layer, fbo, viewport, draw, sim_time_s, ivao) -> tuple:
        """A still view whose light moves every frame (a fast clock): the layer's depth
        copied into ``viewport`` of ``fbo``, the frame's light lit from the G-buffer
        straight into it, then the movers. The front buffer is left as it was: lit into
        it, the copy had to wait for the relight (the demo's frames spent 3.8 ms there)."""
        stats, VP, eye, lod_d, mpp, bias, planes, inputs, _ = draw
        stats.lit_into = True
        stats.timed(layer.copy_to, fbo, viewport, depth_only=True)
        _, gbuffer = layer.relight_target()
        self._relight_pass(stats, VP, eye, inputs, fbo, gbuffer, viewport, viewport)
        self.ctx.viewport = viewport
        self._draw_instanced(
            stats, VP, eye, lod_d, mpp * bias, mpp, planes, sim_time_s, ivao, lods=False
        )
        return viewport

    def _relight(self, layer, stats, VP, eye, li: LightingInputs, part: int | None) -> None:
        """The layer's front buffer lit anew for ``li`` from its G-buffer, whole (``part``
        None) or one strip of its refresh (render/relight.py), the sky with it."""
        target, gbuffer = layer.relight_target()
        size = target.size
        box = (0, 0, *size) if part is None else relight_strip(part, layer.parts, size)
        self._relight_pass(stats, VP, eye, li, target, gbuffer, box)
        stats.jump = layer.relit_once

    def _relight_pass(self, stats, VP, eye, li, target, gbuffer, box, viewport=None) -> None:
        """``box`` of ``target`` lit for ``li`` from ``gbuffer`` (Relight.draw: the sky, then
        the relight pass; ``viewport``: where the G-buffer's pixels go), the scene's state
        back after."""
        spec = self._specular(li)
        self.relight.write(self._scene_uniform_bytes(VP, eye, li), spec)
        sky = functools.partial(self._draw_sky, stats, VP, eye, li)
        stats.draw_calls += self.relight.draw(
            target, gbuffer, box, spec, sky, stats.timed, viewport=viewport
        )
        self._enable_scene_state()

    def _draw_layer(self, layer, use, draw, size, sim_time_s) -> None:
        """The layer drawn whole ("drawn", this frame's light) or one part of its refresh
        ("refresh": the cells of the plan's part, or the LOD groups, or the sky, with the
        light of the frame the refresh began on); with the G-buffer (per pixel at every
        detail level: the layer's draws are one-off, the relight is per pixel anyway)."""
        stats, VP, eye, lod_d, mpp, bias, planes, inputs, _ = draw
        lf = layer.target(size, use)
        lit = layer.relight_target(lf) if layer.gbuffer else None
        if lit is not None and self.relight.cold(lit[0]):  # before a first strip (relight.py)
            self.relight.warm(*lit, stats.timed)
            self._enable_scene_state()
        li, part, n = inputs, None, layer.parts
        if use == "refresh":
            li, part = layer.refresh_inputs, layer.part
        g = layer.gbuffer
        # (the G-buffer's variants are built on the first call: before the target's warm)
        progs = self.variants.pick_gbuffer(self._specular(li)) if g else self._variant(li)
        lf.use()
        self.ctx.viewport = (0, 0, *size)
        self._warm(lf)
        ranges = self._static_ranges_for(VP, eye, lod_d, mpp, planes)
        plan = layer.plan(self._static_key, ranges, self.buffers, VP, size)
        stats.planned, stats.transition = layer.replanned, layer.in_transition
        if part is not None:
            ranges = plan[part]
        self._write_frame_uniforms(VP, eye, li, *progs[:2])
        if part is None:
            stats.timed(lf.clear, 0.0, 0.0, 0.0, 1.0, depth=1.0)
        else:
            layer.begin_part(stats.timed, g)  # the first part clears it, if need be
        self._draw_static(stats, ranges, progs[2])
        n_lod, n_sky = tail_parts(n)  # the parts after the cells' (layerplan.py)
        lod0, sky0 = n - n_lod - n_sky, n - n_sky
        if part is None or lod0 <= part < sky0:
            self._draw_instanced(
                stats, VP, eye, lod_d, mpp * bias, mpp, planes, sim_time_s, progs[3],
                movers=False, lod_part=None if part is None else (part - lod0, n_lod),
            )  # fmt: skip
        if part is None or part >= sky0:
            self._draw_sky(stats, VP, eye, li, None if part is None else (part - sky0, n_sky))
        if use == "refresh":
            layer.part_drawn()
            self._write_frame_uniforms(VP, eye, inputs, *self._variant(inputs)[:2])
        else:
            layer.drawn(g)
        self._enable_scene_state()
