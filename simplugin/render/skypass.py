"""The background sky pass (shaders/sky.glsl; numpy oracle: simplugin.sky.sky_colour): the
frame's dome table as a float texture, and one full-screen triangle over the pixels the
scene left uncovered."""

from __future__ import annotations

import moderngl
import numpy as np

from ..frame import LightingInputs
from .shaders import load_program
from .uniforms import Uniforms, f4


class SkyPass:
    """``SkyPass(ctx)``, then ``draw(VP, inputs, eye, view_key)`` once per frame."""

    def __init__(self, ctx: moderngl.Context):
        self.ctx = ctx
        self.program = load_program(ctx, "sky.glsl")
        self.vao = ctx.vertex_array(self.program, [])
        self._u = Uniforms(self.program)
        self._tex: moderngl.Texture | None = None
        self._src: object = None  # what the texture was made from (identity or values)
        self._key: bytes | None = None  # the view the inverse matrix below is for
        self._inv = b""

    def texture(self, li: LightingInputs) -> moderngl.Texture:
        """The frame's sky table as a linear-filtered float texture (uploaded on change)."""
        src = li.sky
        if src is None:
            key = (tuple(np.asarray(li.zenith, float)), tuple(np.asarray(li.horizon, float)))
            if self._tex is not None and self._src == key:
                return self._tex
            from ..sky import gradient_dome

            data, self._src = gradient_dome(li.zenith, li.horizon), key
        else:
            if self._tex is not None and self._src is src:
                return self._tex
            data, self._src = np.ascontiguousarray(src, np.float32), src
        ne, ng = data.shape[:2]
        if self._tex is None or self._tex.size != (ng, ne):
            if self._tex is not None:
                self._tex.release()
            # RGBA, not RGB: llvmpipe filters 16-byte texels faster (sky pass 7 % cheaper,
            # docs/performance.md)
            self._tex = self.ctx.texture((ng, ne), 4, dtype="f4")
            self._tex.repeat_x = self._tex.repeat_y = False
        rgba = np.ones((ne, ng, 4), np.float32)
        rgba[..., :3] = data[..., :3]
        self._tex.write(rgba.tobytes())
        return self._tex

    def draw(self, VP: np.ndarray, li: LightingInputs, eye: np.ndarray, view_key: bytes) -> None:
        """One full-screen triangle (the caller sets the depth test so that it covers only
        the pixels still at the far plane)."""
        from ..sky import moon_frame, sky_fog_beta

        u = self._u
        tex = self.texture(li)
        tex.use(3)
        u.raw("u_sky", np.int32(3).tobytes())
        n = np.array(tex.size, np.float64)
        u.vec("u_sky_scale", (n - 1.0) / n)
        u.vec("u_sky_offset", 0.5 / n)
        if self._key != view_key:
            self._inv = f4(np.linalg.inv(VP))
            self._key = view_key
        u.raw("m_inv_viewproj", self._inv)
        u.vec("u_ground", li.ground)
        u.vec("u_sun_dir", li.sun_dir)
        u.vec("u_sun_colour", li.sun_colour)
        towards, across = moon_frame(li.moon_dir, li.sun_dir)
        u.vec("u_moon_dir", li.moon_dir)
        u.vec("u_moon_colour", li.moon_colour)
        u.vec("u_moon_towards", towards)
        u.vec("u_moon_across", across)
        u.float("u_moon_phase", li.moon_phase)
        u.vec("u_eye", eye)
        u.vec("u_fog_colour", li.fog_colour)
        u.float("u_fog_beta", sky_fog_beta(li.fog_beta))
        u.float("u_fog_top", li.fog_top_m)
        self.vao.render(moderngl.TRIANGLES, vertices=3)

    def release(self) -> None:
        for obj in (self._tex, self.vao, self.program):
            if obj is not None:
                obj.release()
