"""The static layer's relight: a still view's light drift without drawing a triangle.

Through dawn and dusk the light of a still view drifts past the static layer's tolerance
about once a second at the simulated rate of 1 (render/staticlayer.py). Drawing the layer
again, even in parts over many frames, costs its triangles and their pixels again: at
1280x720 a refresh part took 5.7 ms median against 3.9 ms for a copied frame, and its p95
8-14 ms (bench/bench_layer_use.py, 06:20), which made the adapt policy walk the scale
down. But what Eq. 5 and 6 and the haze need of each pixel that does not depend on the
light (the two textures' colours, the normal, the material, the vector to the eye) is
fixed while the view stands: the layer's draws write it beside the colour (a G-buffer:
``shaders/scene.glsl`` with ``GBUFFER``), and a drift is lit anew from it, per pixel, in
one full-screen pass (``shaders/relight.glsl``) plus the sky's, each strip of rows of the
layer in one frame (:func:`strip`), in place: the strips not yet relit keep a light that
is still within the tolerance. The layer is drawn with the G-buffer, per pixel, at every
detail level, also at the one that lights the moving frames per vertex (``VERTEX_LIT``):
a still view under a fast clock (the demo's) is relit every frame, and at the adapt
policy's lowest scale that costs a few milliseconds, where without the G-buffer every
frame was drawn whole.
"""

from __future__ import annotations

from collections.abc import Callable

import moderngl

from .shaders import load_program
from .uniforms import Uniforms

# the texture units of the G-buffer's four targets in the relight pass (0-1: the scene's
# texture arrays, 2: the ambient table, 3: the sky's table)
FIRST_UNIT = 4
SAMPLERS = ("g_day", "g_night", "g_normal", "g_to_eye")

# the pixels a relight part lights: on llvmpipe (2 cores) the pass costs about 30 ns a pixel
# the scene covers at 06:20 (a strip of 1280x45 of pavement: 1.8-2.5 ms with the sky's pass,
# bench/bench_relight.py), so about 1 ms a strip of this many pixels
PIXELS_PER_PART = 30_000


def parts_for(size: tuple[int, int]) -> int:
    """The parts (strips) of a relight of a layer of ``size``: one per PIXELS_PER_PART,
    at least 3 (the static layer's least), at most one per 8 rows."""
    w, h = int(size[0]), int(size[1])
    return max(3, min(max(1, h // 8), -(-w * h // PIXELS_PER_PART)))


def strip(part: int, parts: int, size: tuple[int, int]) -> tuple[int, int, int, int]:
    """The scissor box (x, y, w, h) of rows that relight part ``part`` of ``parts`` lights."""
    w, h = int(size[0]), int(size[1])
    y0, y1 = h * part // parts, h * (part + 1) // parts
    return (0, y0, w, y1 - y0)


class Relight:
    """The relight program (with and without the specular term) and its draw."""

    def __init__(self, ctx: moderngl.Context, init_program: Callable):
        """``init_program(program, None)`` sets the uniforms that do not change (the
        materials). The per-frame values are plain uniforms (:meth:`write`), so that the
        program does not depend on the renderer's uniform block. The programs are built by
        :meth:`program` (the renderer calls it when it has the static layer)."""
        self.ctx = ctx
        self._init_program = init_program
        self.programs: dict[bool, moderngl.Program] = {}
        self.vaos: dict[bool, moderngl.VertexArray] = {}
        self._uniforms: dict[bool, Uniforms] = {}
        self._warm: set[int] = set()

    def program(self, specular: bool) -> moderngl.Program:
        """The relight program with or without the specular term, built on the first call
        (a renderer whose static layer is off never makes it)."""
        if specular not in self.programs:
            ctx = self.ctx
            prog = load_program(ctx, "relight.glsl", () if specular else ("NO_SPECULAR",))
            self._init_program(prog, None)
            for i, name in enumerate(SAMPLERS):
                if name in prog:
                    prog[name] = FIRST_UNIT + i
            self.programs[specular] = prog
            self.vaos[specular] = ctx.vertex_array(prog, [])
            self._uniforms[specular] = Uniforms(prog)
        return self.programs[specular]

    def write(self, values: list[tuple[str, bytes]], specular: bool) -> None:
        """The frame's uniforms (simplugin.render.uniforms.scene_uniform_bytes)."""
        self.program(specular)
        u = self._uniforms[specular]
        for name, data in values:
            u.raw(name, data)

    def draw(
        self,
        target: moderngl.Framebuffer,
        gbuffer: list[moderngl.Texture],
        box: tuple[int, int, int, int],
        specular: bool,
        sky: Callable[[], None],
        timed: Callable,
        viewport: tuple[int, int, int, int] | None = None,
    ) -> int:
        """Light the pixels of ``box`` of ``target`` (the layer's colour and depth, depth
        writes off) anew: ``sky()`` draws the sky (where the depth is the far plane's), then
        the relight pass the rest, from ``gbuffer``; ``timed`` runs the draw call
        (``DrawStats.timed``). ``viewport``: where in ``target`` the G-buffer's pixels go
        (default: all of it; ``box`` is in ``target``'s pixels), for a frame lit straight
        into the output. Leaves the scissor off, the depth test "<" and ``target`` bound
        with depth writes as they were; returns the draw calls made (the relight's)."""
        ctx = self.ctx
        viewport = (0, 0, *target.size) if viewport is None else viewport
        mask, target.depth_mask = target.depth_mask, False  # the warm's pass too
        self.warm(target, gbuffer, timed, viewport[:2])
        target.use()
        ctx.viewport = viewport
        try:
            ctx.scissor = box
            sky()
            self._pass(gbuffer, specular, timed, viewport[:2])
        finally:
            ctx.scissor = None
            ctx.depth_func = "<"
            target.depth_mask = mask
            target.use()
        return 1

    def cold(self, target: moderngl.Framebuffer) -> bool:
        """Whether :meth:`warm` has not drawn into ``target`` yet."""
        return target.glo not in self._warm

    def warm(
        self, target: moderngl.Framebuffer, gbuffer: list, timed: Callable, corner=(0, 0)
    ) -> None:
        """Both programs drawn once into the pixel ``corner`` of ``target`` (lit again
        after), if not yet: llvmpipe
        compiles a program's machine code on its first draw (the first strip of a refresh
        took 19.5 ms, the next 8.5-9.3 ms, and the adapt policy stepped down). Called when
        the layer is drawn, a one-off frame."""
        if target.glo in self._warm:
            return
        ctx = self.ctx
        mask, target.depth_mask = target.depth_mask, False
        target.use()
        ctx.viewport = (0, 0, *target.size)
        try:
            ctx.scissor = (int(corner[0]), int(corner[1]), 1, 1)
            for specular in (True, False):
                self._pass(gbuffer, specular, timed, (0, 0))
        finally:
            ctx.scissor = None
            ctx.depth_func = "<"
            target.depth_mask = mask
        self._warm.add(target.glo)

    def _pass(self, gbuffer: list, specular: bool, timed: Callable, origin) -> None:
        ctx = self.ctx
        prog = self.program(specular)
        if "u_origin" in prog:
            prog["u_origin"] = tuple(int(v) for v in origin)
        for i, tex in enumerate(gbuffer):
            tex.use(FIRST_UNIT + i)
        ctx.enable_only(moderngl.DEPTH_TEST)
        ctx.depth_func = ">"  # the far-plane triangle passes where the scene was drawn
        timed(self.vaos[specular].render, moderngl.TRIANGLES, vertices=3)

    def release(self) -> None:
        for vao in self.vaos.values():
            vao.release()
        for prog in self.programs.values():
            prog.release()
        self.vaos, self.programs = {}, {}
