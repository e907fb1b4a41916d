"""The scene program's per-frame variants (shaders/scene.glsl's switches).

llvmpipe executes both sides of a branch even when its condition is the same for the whole
frame, so the renderer does not branch on the Eq. 6 weight in the shader: it picks, per
frame, a program compiled without the side that does not count.

==================  =====================================================================
``EQ6_DAY``         w = 1: no night fetch (a noon frame at 1280x720: 0.84-0.87x)
``EQ6_NIGHT``       w = 0: no day lighting, no specular (22:30: 0.82-0.85x)
neither             the dawn and dusk blend, both sides (as before)
``NO_SPECULAR``     the sun is down, or the adapt policy's last two levels
``VERTEX_LIT``      the adapt policy's last level (with ``NO_SPECULAR``): light and haze
                    per vertex, a fetch, the blend and the encode per fragment
``GBUFFER``         the static layer's draws (with or without ``NO_SPECULAR``): the blend,
                    and the G-buffer its relight reads (render/relight.py)
==================  =====================================================================

Each but ``VERTEX_LIT`` gives the pixels of the full blend program at its own w
(tests/test_shader_variants.py; docs/performance.md, session 6); ``VERTEX_LIT`` is the one
variant that trades accuracy for time (docs/rendering.md). All but ``GBUFFER`` are built
with the renderer, and each is drawn once into a new target before that target's first
frame, so that llvmpipe's machine code for it exists before the first dawn (a first draw
costs about 15 ms at 640x360). ``GBUFFER``'s two are built with a renderer that has the
static layer (``Renderer._build_layer_programs``), else on first use: a renderer without
the layer never uses them.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import moderngl

from .shaders import load_program

REGIMES: tuple[tuple[str, ...], ...] = (("EQ6_DAY",), ("EQ6_NIGHT",), ())


# the switches after the regime: specular on, off, off and lit per vertex
SHADING: tuple[tuple[str, ...], ...] = ((), ("NO_SPECULAR",), ("NO_SPECULAR", "VERTEX_LIT"))


def regime_defines(w: float, specular: bool, vertex_lit: bool = False) -> tuple[str, ...]:
    """The switches of a frame with Eq. 6 weight ``w``; ``specular``: the sun is up and the
    adapt policy keeps the term; ``vertex_lit``: the adapt policy's last level."""
    key: tuple[str, ...] = ("EQ6_DAY",) if w >= 1.0 else ("EQ6_NIGHT",) if w <= 0.0 else ()
    if vertex_lit:
        return key + SHADING[2]
    if not specular or w <= 0.0:
        key += SHADING[1]
    return key


class SceneVariants:
    """Every variant of the static and the instanced scene program, with their vertex arrays.

    ``programs[defines]`` is ``(program, instanced program, static vao, instanced vao)``;
    the base program (no regime switch, specular on) is the one the buffers were built with.
    """

    def __init__(
        self,
        ctx: moderngl.Context,
        buffers: Any,
        program: moderngl.Program,
        instanced_program: moderngl.Program | None,
        base_defines: tuple[str, ...],
        init_program: Callable[[Any, Any], None],
    ):
        self.ctx = ctx
        self.buffers = buffers
        self.base_defines = base_defines
        self._instanced = instanced_program is not None
        self._init_program = init_program
        self._warm: set[int] = set()  # framebuffers every variant has drawn into
        inst = buffers.instanced
        base = (program, instanced_program, buffers.static_vao, inst.vao if inst else None)
        self.programs: dict[tuple[str, ...], tuple] = {}
        for regime in REGIMES:
            for shading in SHADING:
                key = regime + shading + base_defines
                self.programs[key] = base if key == base_defines else self._build(key)

    def _build(self, defines: tuple[str, ...]) -> tuple:
        b = self.buffers
        p = load_program(self.ctx, "scene.glsl", defines)
        ip = (
            load_program(self.ctx, "scene.glsl", ("INSTANCED", *defines))
            if self._instanced
            else None
        )
        self._init_program(p, ip)
        svao = b.static_vao_for(p) if b.static_vbo is not None else None
        return p, ip, svao, b.instanced.vao_for(ip) if b.instanced and ip is not None else None

    def pick(self, w: float, specular: bool, vertex_lit: bool = False) -> tuple:
        return self.programs[regime_defines(w, specular, vertex_lit) + self.base_defines]

    def pick_gbuffer(self, specular: bool) -> tuple:
        """The variant that draws the static layer with its G-buffer (render/relight.py):
        the full Eq. 6 blend, which gives the pixels of the frame's own variant. Both (with
        and without the specular term) are built on the first call (the renderer makes it
        when it is made with the static layer), before the layer's first :meth:`warm`
        (Renderer._draw_layer): the targets warmed before it are not the layer's, which
        these draw into."""
        keys = [("GBUFFER",) + shading + self.base_defines for shading in SHADING[:2]]
        if keys[0] not in self.programs:
            self.programs.update((key, self._build(key)) for key in keys)
        return self.programs[keys[0 if specular else 1]]

    def cold(self, fbo: moderngl.Framebuffer) -> bool:
        return fbo.glo not in self._warm

    def warm(self, fbo: moderngl.Framebuffer, lights: Any = None) -> None:
        """One triangle of each variant (and one light point) inside a one-pixel scissor,
        in the caller's scene state, with the textures bound; the frame's clear follows."""
        ctx = self.ctx
        scissor = ctx.scissor
        ctx.scissor = (0, 0, 1, 1)
        try:
            for _p, _ip, svao, ivao in self.programs.values():
                for vao in (svao, ivao):
                    if vao is not None:
                        vao.render(moderngl.TRIANGLES, vertices=3)
            if lights is not None:
                lights.warm(fbo)
        finally:
            ctx.scissor = scissor
        self._warm.add(fbo.glo)

    def release(self) -> None:
        """Every variant's programs and vertex arrays (the base ones too: the renderer's
        program and its buffers' vertex arrays)."""
        for p, ip, svao, ivao in self.programs.values():
            for obj in (svao, ivao, p, ip):
                if obj is not None:
                    obj.release()
        self.programs = {}
