"""The renderer: draws a scene, lit for one frame's :class:`~simplugin.frame.LightingInputs`,
into whatever framebuffer and viewport it is given.

It owns GPU resources only; it does no I/O and knows nothing of buses or clocks.
All GL happens on the thread that calls it.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass

import moderngl
import numpy as np

from ..frame import LightingInputs
from ..lighting import ambient_at, day_weight
from ..scene.model import Camera, Scene
from .context import gl_scope
from .gpu import SceneBuffers, frustum_planes, lod_distance_for, metres_per_pixel_at_1m
from .shaders import load_program

log = logging.getLogger(__name__)


@dataclass
class DrawStats:
    draw_calls: int = 0
    triangles: int = 0  # submitted this frame
    cells_visible: int = 0
    cpu_s: float = 0.0  # wall time of the whole render() call on this thread
    draw_s: float = 0.0  # of which inside the driver's draw calls (llvmpipe shades vertices there)
    thread_s: float = 0.0  # CPU time of this thread in render() (time.thread_time)
    draw_thread_s: float = 0.0  # of which inside the driver's draw calls

    @property
    def python_s(self) -> float:
        """Our own per-frame work, wall time: render() minus the time inside draw calls."""
        return max(self.cpu_s - self.draw_s, 0.0)

    @property
    def python_thread_s(self) -> float:
        """Our own per-frame work, CPU time of this thread: unlike :attr:`python_s` it does not
        grow when the rasterizer's threads take the core away (2-core llvmpipe)."""
        return max(self.thread_s - self.draw_thread_s, 0.0)

    def timed(self, call, *args, **kwargs) -> None:
        """Run one driver call (draw or clear), adding its wall and thread time to draw_s."""
        t0, c0 = time.perf_counter(), time.thread_time()
        call(*args, **kwargs)
        self.draw_s += time.perf_counter() - t0
        self.draw_thread_s += time.thread_time() - c0


def _f4(m: np.ndarray) -> bytes:
    """A numpy row-major 4x4 as GL column-major float32 bytes."""
    return np.ascontiguousarray(np.asarray(m, np.float32).T).tobytes()


_IDENTITY = np.eye(4, dtype=np.float32).tobytes()


class _Uniforms:
    """Writes a program's uniforms as float32 bytes; uniforms the GLSL compiler
    removed (unused in a variant of a shader) are skipped instead of raising."""

    def __init__(self, program: moderngl.Program):
        self._m = {
            name: program[name] for name in program if isinstance(program[name], moderngl.Uniform)
        }

    def mat4(self, name: str, m: np.ndarray) -> None:
        if name in self._m:
            self._m[name].write(_f4(m))

    def raw(self, name: str, data: bytes) -> None:
        if name in self._m:
            self._m[name].write(data)

    def vec(self, name: str, v) -> None:
        if name in self._m:
            self._m[name].write(np.asarray(v, np.float32).tobytes())

    def float(self, name: str, v: float) -> None:
        if name in self._m:
            self._m[name].value = float(v)


class Renderer:
    """``Renderer(ctx, scene, ambient)``, then ``render(fbo, camera, viewport, inputs, sim_time_s)``."""

    def __init__(
        self,
        ctx: moderngl.Context,
        scene: Scene,
        ambient=None,
        *,
        cull: bool = True,
        grid: int = 6,
        quality: str = "auto",
        front_to_back: bool = True,
        lod: bool = True,
    ):
        self.ctx = ctx
        self.scene = scene
        self.cull = cull
        self.front_to_back = front_to_back
        self.lod = lod
        self.program = load_program(ctx, "scene.glsl")
        # the same program with a per-instance model matrix, for the levels of detail
        self.instanced_program = (
            load_program(ctx, "scene.glsl", ("INSTANCED",))
            if any(n.lods and n.mover is None for n in scene.nodes)
            else None
        )
        self.sky_program = load_program(ctx, "sky.glsl")
        self.sky_vao = ctx.vertex_array(self.sky_program, [])
        self.buffers = SceneBuffers(
            ctx,
            scene,
            self.program,
            grid=grid,
            quality=quality,
            instanced_program=self.instanced_program,
        )
        self._u = _Uniforms(self.program)
        self._ui = _Uniforms(self.instanced_program) if self.instanced_program else None
        self._sky_u = _Uniforms(self.sky_program)
        for prog in filter(None, (self.program, self.instanced_program)):
            for name, value in (("u_day", 0), ("u_night", 1), ("u_ambient", 2)):
                if name in prog:
                    prog[name] = value
            if "u_material" in prog:
                prog["u_material"].write(self.buffers.materials.tobytes())
        self._ambient_tex: moderngl.Texture | None = None
        self._ambient_src = None
        self._ambient_rows: np.ndarray | None = None
        self.stats = DrawStats()
        if ambient is not None:
            self.set_ambient(ambient)

    @property
    def triangles_in_scene(self) -> int:
        return self.buffers.static_triangles + self.buffers.mover_triangles

    @property
    def ambient_texture(self) -> moderngl.Texture | None:
        """The ambient table as uploaded (float RGB, rows = weathers, columns = time of day):
        the single source of ``Ipa``; :meth:`frame_constants` reads the same values."""
        return self._ambient_tex

    def set_ambient(self, table) -> None:
        """Upload an ambient table (``rows``: (n_weather, N, 3) linear) as a float texture."""
        rows = table.rows if hasattr(table, "rows") else np.asarray(table)
        if rows is self._ambient_src:
            return
        data = np.ascontiguousarray(rows, dtype=np.float32)
        n_weather, n = data.shape[0], data.shape[1]
        if self._ambient_tex is not None and self._ambient_tex.size == (n, n_weather):
            self._ambient_tex.write(data.tobytes())
        else:
            if self._ambient_tex is not None:
                self._ambient_tex.release()
            self._ambient_tex = self.ctx.texture((n, n_weather), 3, data.tobytes(), dtype="f4")
            self._ambient_tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
        self._ambient_src = rows
        self._ambient_rows = data.astype(np.float64)  # what the texture holds, for frame_constants

    def render(
        self,
        fbo: moderngl.Framebuffer,
        camera: Camera,
        viewport: tuple[int, int, int, int] | None = None,
        inputs: LightingInputs | None = None,
        sim_time_s: float = 0.0,
        *,
        view: np.ndarray | None = None,
        projection: np.ndarray | None = None,
    ) -> DrawStats:
        """Draw the sky and the scene into ``fbo`` inside ``viewport`` (x, y, w, h).

        ``view``/``projection`` override the camera's matrices (a host's own camera).
        The framebuffer binding, viewport and the enable flags are restored on return.
        """
        if inputs is None:
            raise ValueError("render() needs the frame's LightingInputs")
        if inputs.ambient is not None:
            self.set_ambient(inputs.ambient)  # uploads only when the table changed
        if self._ambient_tex is None:
            raise ValueError("no ambient table: in the inputs, or call set_ambient() first")
        t_start, c_start = time.perf_counter(), time.thread_time()
        ctx = self.ctx
        if viewport is None:
            viewport = (0, 0, *fbo.size)
        x, y, w, h = viewport
        V = camera.view_matrix() if view is None else np.asarray(view, np.float64)
        P = (
            camera.projection_matrix(w / max(h, 1))
            if projection is None
            else np.asarray(projection, np.float64)
        )
        VP = P @ V
        eye = np.asarray(camera.eye, np.float64) if view is None else np.linalg.inv(V)[:3, 3]
        stats = DrawStats()

        with gl_scope(ctx, fbo, moderngl.NOTHING):
            prev_viewport = ctx.viewport
            ctx.viewport = viewport
            timed = stats.timed
            timed(fbo.clear, 0.0, 0.0, 0.0, 1.0, depth=1.0, viewport=viewport)
            ctx.enable_only(moderngl.DEPTH_TEST)
            ctx.depth_func = "<"
            frame_uniforms = self._scene_uniform_bytes(VP, eye, inputs)
            self._set_scene_uniforms(self._u, frame_uniforms)
            self.buffers.day.use(0)
            self.buffers.night.use(1)
            self._u.raw("m_model", _IDENTITY)
            lod_d = lod_distance_for(P, h)
            planes = frustum_planes(VP) if self.cull else None
            self._draw_static(stats, VP, eye, lod_d, planes)
            if self.buffers.lod_groups:
                self._set_scene_uniforms(self._ui, frame_uniforms)
                mpp = metres_per_pixel_at_1m(P, h) if self.lod else 0.0
                self._draw_lod_groups(stats, VP, eye, mpp, planes)
            self._draw_movers(stats, eye, lod_d, sim_time_s)
            # The sky last, at the far plane, where nothing was drawn (depth still 1.0):
            # its fragments are only the uncovered pixels.
            ctx.depth_func = "<="
            timed(self._draw_sky, VP, inputs, camera.zfar)
            ctx.depth_func = "<"
            stats.draw_calls += 1
            ctx.viewport = prev_viewport
        stats.cpu_s = time.perf_counter() - t_start
        stats.thread_s = time.thread_time() - c_start
        self.stats = stats
        return stats

    def _draw_static(self, stats: DrawStats, VP, eye, lod_d: float, planes) -> None:
        """The static batch: visible cells front to back, far ones at their clustered LOD."""
        b = self.buffers
        if b.static_vao is None:
            return
        ranges = b.visible_ranges(
            VP,
            cull=self.cull,
            eye=eye if self.front_to_back else None,
            lod_eye=eye if self.lod else None,
            lod_distance_m=lod_d,
            planes=planes,
        )
        stats.cells_visible = len(ranges)
        for first, count in ranges:
            stats.timed(b.static_vao.render, moderngl.TRIANGLES, vertices=count, first=first)
            stats.draw_calls += 1
            stats.triangles += count // 3

    def _draw_lod_groups(self, stats: DrawStats, VP, eye, mpp: float, planes) -> None:
        """Nodes with levels of detail from the file: one instanced call per level in use."""
        b = self.buffers
        levels = b.lod_levels(VP, eye, mpp, cull=self.cull, planes=planes)
        for g, part in zip(b.lod_groups, b.lod_slices, strict=True):
            level = levels[part]
            for lv, vao in enumerate(g.vaos):
                sel = level == lv
                n = int(np.count_nonzero(sel))
                if n == 0:
                    continue
                g.instance_buffers[lv].write(g.matrices[sel].tobytes())
                first, count = g.ranges[lv]
                stats.timed(
                    vao.render, moderngl.TRIANGLES, vertices=count, first=first, instances=n
                )
                stats.draw_calls += 1
                stats.triangles += n * g.triangles[lv]

    def _draw_movers(self, stats: DrawStats, eye, lod_d: float, sim_time_s: float) -> None:
        """Each mover at its animation's transform, clustered LOD beyond ``lod_d``."""
        u = self._u
        ex, ey, ez = (float(c) for c in eye)
        for mb in self.buffers.movers:
            M = self.scene.movers[mb.name].transform_at(sim_time_s) @ mb.offset
            dx, dy, dz = M[0, 3] - ex, M[1, 3] - ey, M[2, 3] - ez
            far = self.lod and dx * dx + dy * dy + dz * dz > (lod_d + mb.radius) ** 2
            first, count = (mb.count, mb.lod_count) if far else (0, mb.count)
            u.mat4("m_model", M)
            stats.timed(mb.vao.render, moderngl.TRIANGLES, vertices=count, first=first)
            stats.draw_calls += 1
            stats.triangles += count // 3

    def _draw_sky(self, VP: np.ndarray, li: LightingInputs, zfar: float) -> None:
        u = self._sky_u
        u.mat4("m_inv_viewproj", np.linalg.inv(VP))
        u.vec("u_zenith", li.zenith)
        u.vec("u_horizon", li.horizon)
        u.vec("u_ground", li.ground)
        u.vec("u_sun_dir", li.sun_dir)
        u.vec("u_sun_colour", li.sun_colour)
        u.vec("u_fog_colour", li.fog_colour)
        u.float("u_fog_beta", li.fog_beta)
        u.float("u_far", zfar)
        self.sky_vao.render(moderngl.TRIANGLES, vertices=3)

    def frame_constants(self, li: LightingInputs) -> tuple[float, np.ndarray]:
        """The Eq. 6 weight and the ambient light ``Ipa`` of a frame: the same for every
        vertex and fragment, so computed here once per frame. ``Ipa`` is looked up in the
        ambient table as uploaded to the texture (float32), with the interpolation of
        ``shaders/include/timeofday.glsl`` (simplugin.lighting.ambient_at), times the weather
        exposure gain."""
        if self._ambient_rows is None:
            raise ValueError("no ambient table: call set_ambient() first")
        rows = self._ambient_rows
        top = rows.shape[0] - 1
        ra, rb, mix = li.weather
        ra, rb = min(max(int(ra), 0), top), min(max(int(rb), 0), top)
        mix = float(mix) if mix > 0.0 else 0.0
        ipa = ambient_at(rows, float(li.t_local_s), ra, rb, mix, float(li.ambient_gain))
        w = float(day_weight(float(li.t_local_s), *li.keyframes))
        return w, ipa

    def _scene_uniform_bytes(
        self, VP: np.ndarray, eye: np.ndarray, li: LightingInputs
    ) -> list[tuple[str, bytes]]:
        """The per-frame uniforms of scene.glsl as (name, float32 bytes), made once per frame
        and written to each program variant."""
        sd = np.asarray(li.sun_dir, np.float64)
        f4 = np.float32
        w, ipa = self.frame_constants(li)
        vals = (
            ("u_eye", eye),
            ("u_w", w),
            ("u_ipa", ipa),
            ("u_sun_dir", sd / np.linalg.norm(sd)),
            ("u_ipd", li.ipd),
            ("u_ips", li.ips),
            ("u_fog_beta", li.fog_beta),
            ("u_fog_colour", li.fog_colour),
        )
        return [("m_viewproj", _f4(VP))] + [(n, np.asarray(v, f4).tobytes()) for n, v in vals]

    @staticmethod
    def _set_scene_uniforms(u: _Uniforms, values: list[tuple[str, bytes]]) -> None:
        for name, data in values:
            u.raw(name, data)

    def release(self) -> None:
        for obj in (self._ambient_tex, self.buffers.day, self.buffers.night):
            if obj is not None:
                obj.release()
        for g in self.buffers.lod_groups:
            g.release()
