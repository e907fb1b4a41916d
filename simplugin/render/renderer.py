"""The renderer: draws a scene, lit for one frame's :class:`~simplugin.frame.LightingInputs`,
into whatever framebuffer and viewport it is given.

It owns GPU resources only; it does no I/O and knows nothing of buses or clocks.
All GL happens on the thread that calls it.
"""

from __future__ import annotations

import logging
import time

import moderngl
import numpy as np

from ..frame import LightingInputs
from ..scene.model import Camera, Scene
from .context import gl_scope
from .drawstats import DrawStats
from .gpu import CELL_M, SceneBuffers, frustum_planes
from .layerpasses import LayerPasses
from .lights import LightPoints
from .meshdata import lod_distance_for, metres_per_pixel_at_1m
from .relight import Relight
from .shaders import load_program
from .skypass import SkyPass
from .staticlayer import StaticLayer
from .uniforms import Uniforms, frame_block, frame_constants, scene_uniform_bytes
from .variants import SceneVariants
from .view import FrameView

log = logging.getLogger(__name__)


FRAME_BLOCK_BYTES = 64 + 7 * 16  # shaders/scene.glsl's std140 block Frame


class _Lazy:
    """``f(*args)`` computed on the first call only."""

    def __init__(self, f, *args):
        self._f, self._args, self._v = f, args, None

    def __call__(self):
        if self._v is None:
            self._v = self._f(*self._args)
        return self._v


class Renderer(LayerPasses):
    """``Renderer(ctx, scene, ambient)``, then ``render(fbo, camera, viewport, inputs, sim_time_s)``."""

    def __init__(
        self,
        ctx: moderngl.Context,
        scene: Scene,
        ambient=None,
        *,
        cull: bool = True,
        cell_m: float = CELL_M,
        quality: str = "auto",
        front_to_back: bool = True,
        lod: bool = True,
        mdi: bool | None = None,
        ubo: bool = True,
        specular: bool = True,
        cull_faces: bool = True,
        sky_dome: bool = True,  # False: the sky per fragment everywhere (render/skypass.py)
        static_layer: bool = True,  # a still view copies its static part (render/staticlayer.py)
    ):
        self.ctx = ctx
        self.scene = scene
        self.cull = cull
        self.front_to_back = front_to_back
        self.lod = lod
        # back faces are not drawn (glTF's rule; double-sided materials get their back faces
        # as triangles of their own, simplugin.render.meshdata.drawn_faces): about a tenth of the
        # frame on llvmpipe (docs/performance.md)
        self.cull_faces = bool(cull_faces)
        # multi-draw indirect: GL 4.3 (llvmpipe and every GPU driver); one call per batch
        self.mdi = ctx.version_code >= 430 if mdi is None else bool(mdi)
        if self.mdi and ctx.version_code < 430:
            raise ValueError(f"multi-draw indirect needs GL 4.3, the context is {ctx.version_code}")
        self.ubo = bool(ubo)
        defines = ("UBO",) if self.ubo else ()
        self.specular = bool(specular)
        self.program = load_program(ctx, "scene.glsl", defines)
        # the same program with a per-instance model matrix: levels of detail and movers
        self.instanced_program = (
            load_program(ctx, "scene.glsl", ("INSTANCED", *defines))
            if any(n.lods or n.mover is not None for n in scene.nodes)
            else None
        )
        # culling and LOD choices of the last view, reused while the camera stands still
        self._view = FrameView()  # the last frame's matrices, eyepoint and view key
        self._static_key: tuple | None = None
        self._lod_key: tuple | None = None
        self._static_ranges: list = []
        self._lod_draws: tuple = ([], [], 0)
        self._tris_of: tuple = (None, 0)  # (a list of static ranges, its triangles)
        self.sky = SkyPass(ctx, dome=sky_dome, mdi=self.mdi)
        self.lights = LightPoints(ctx, scene.lights) if scene.lights else None
        self.static_layer = StaticLayer(ctx) if static_layer else None
        self.buffers = SceneBuffers(
            ctx,
            scene,
            self.program,
            cell_m=cell_m,
            quality=quality,
            instanced_program=self.instanced_program,
        )
        self._init_program(self.program, self.instanced_program)
        # the per-frame variants of both (Eq. 6 regime, specular on or off)
        self.variants = SceneVariants(
            ctx, self.buffers, self.program, self.instanced_program, defines, self._init_program
        )
        # the static layer's relight of a drifting light (render/relight.py)
        self.relight = Relight(ctx, self._init_program)
        self._build_layer_programs()
        self._frame_ubo = ctx.buffer(reserve=FRAME_BLOCK_BYTES) if self.ubo else None
        self._ambient_tex: moderngl.Texture | None = None
        self._ambient_src: object = None  # the table the texture was made from
        self._ambient_list: list | None = None
        self.stats = DrawStats()
        if ambient is not None:
            self.set_ambient(ambient)

    def _init_program(self, program, instanced_program) -> None:
        """The uniforms that do not change from frame to frame."""
        for prog in filter(None, (program, instanced_program)):
            for name, value in (("u_day", 0), ("u_night", 1), ("u_ambient", 2)):
                if name in prog:
                    prog[name] = value
            if "u_material" in prog:
                prog["u_material"].write(self.buffers.materials.tobytes())
            if "Frame" in prog:
                prog["Frame"].binding = 0
            if "u_albedo_mean" in prog:  # the moonlight's albedo (simplugin.moon)
                from ..moon import mean_albedo

                prog["u_albedo_mean"].write(mean_albedo(self.scene.materials).tobytes())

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
        self._ambient_list = data.astype(
            np.float64
        ).tolist()  # the texture's values, for frame_constants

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
        fit_layer: bool = False,
    ) -> DrawStats:
        """Draw the sky and the scene into ``fbo`` inside ``viewport`` (x, y, w, h).

        ``view``/``projection`` override the camera's matrices (a host's own camera).
        ``fit_layer``: while the static layer is refreshed for a new viewport size (a new
        render scale in a still view), the frame may be drawn at the old layer's size from
        the same corner (``stats.size`` says; ScaledRender upscales that) instead of
        stretching the old layer. The framebuffer binding, viewport and the enable flags
        are restored on return.
        """
        if inputs is None:
            raise ValueError("render() needs the frame's LightingInputs")
        if inputs.ambient is not None:
            self.set_ambient(inputs.ambient)  # uploads only when the table changed
        if self._ambient_tex is None:
            raise ValueError("no ambient table: in the inputs, or call set_ambient() first")
        t_start, c_start = time.perf_counter(), time.thread_time()
        ctx = self.ctx
        viewport = (0, 0, *fbo.size) if viewport is None else viewport
        x, y, w, h = viewport
        fv = self._view.update(camera, w, h, view, projection)  # kept while it stands still
        P, VP, eye = fv.P, fv.VP, fv.eye
        stats = DrawStats()

        with gl_scope(ctx, fbo, moderngl.NOTHING):
            prev_viewport = ctx.viewport
            ctx.viewport = viewport
            timed = stats.timed
            self._enable_scene_state()
            self.buffers.day.use(0)
            self.buffers.night.use(1)
            self._warm(fbo)
            fc = self.frame_constants(inputs)  # once a frame: the variant, the block, the layer
            prog, iprog, svao, ivao = self._variant(inputs, fc)
            self._write_frame_uniforms(VP, eye, inputs, prog, iprog, fc)
            bias = 2.0**self.lod_bias
            lod_d = lod_distance_for(P, h) / bias
            mpp = metres_per_pixel_at_1m(P, h)
            planes = _Lazy(frustum_planes, VP) if self.cull else None
            draw = (stats, VP, eye, lod_d, mpp, bias, planes, inputs, svao)
            use, layer = self._layer_use(fbo, viewport, prog, lod_d, mpp, inputs, fc)
            if use == "direct":
                timed(fbo.clear, 0.0, 0.0, 0.0, 1.0, depth=1.0, viewport=viewport)
                ranges = self._static_ranges_for(VP, eye, lod_d, mpp, planes)
                self._draw_static(stats, ranges, svao)
                self._draw_instanced(
                    stats, VP, eye, lod_d, mpp * bias, mpp, planes, sim_time_s, ivao
                )
                self._draw_sky(stats, VP, eye, inputs)
            else:  # the layer copied (drawn first, or a part of it), then the movers
                vp = self._layer_then_movers(
                    layer, use, fbo, viewport, draw, sim_time_s, ivao, fit_layer
                )
                w, h = vp[2:]
            stats.layer, stats.size = (use if layer is not None else ""), (w, h)
            if self.lights is not None:  # light points over everything, depth-tested
                stats.draw_calls += timed(self.lights.draw, fbo, VP, eye, inputs, h, sim_time_s)
            ctx.viewport = prev_viewport
        stats.cpu_s = time.perf_counter() - t_start
        stats.thread_s = time.thread_time() - c_start
        self.stats = stats
        return stats

    def set_static_layer(self, enabled: bool) -> None:
        """Turn the static layer (render/staticlayer.py) on or off."""
        if enabled and self.static_layer is None:
            self.static_layer = StaticLayer(self.ctx)
            self._build_layer_programs()
        elif not enabled and self.static_layer is not None:
            self.static_layer.release()
            self.static_layer = None

    def _build_layer_programs(self) -> None:
        """The static layer's own programs (the G-buffer variants, the relight), built now
        when the layer is on; a renderer without it never builds them. Built on the layer's
        first draw instead, their compiling lengthened that frame of a running rig by a few
        hundred milliseconds (in tests/test_multichannel.py, across the host's start, which
        also showed the clock's fault that Simulation._apply mends)."""
        if self.static_layer is not None and self.static_layer.gbuffer:
            self.variants.pick_gbuffer(True)
            self.relight.program(True)
            self.relight.program(False)

    def _warm(self, fbo: moderngl.Framebuffer) -> None:
        """Every program variant drawn once into a framebuffer new to this renderer."""
        if self.variants.cold(fbo):
            self.variants.warm(fbo, self.lights)
            self._enable_scene_state()

    def _draw_sky(self, stats: DrawStats, VP, eye, inputs: LightingInputs, part=None) -> None:
        """The sky last, at the far plane, where nothing was drawn (depth still 1.0): its
        fragments are only the uncovered pixels (the dome, then the sun's and the moon's
        caps over it: render/skypass.py)."""
        ctx = self.ctx
        ctx.enable_only(moderngl.DEPTH_TEST)
        ctx.depth_func = "<="
        stats.draw_calls += stats.timed(self.sky.draw, VP, inputs, eye, self._view.key, part)
        ctx.depth_func = "<"

    # the adapt policy's levels (simplugin.budget): see set_detail
    lod_bias: float = 0.0
    min_pixels: float = 0.0

    vertex_lit: bool = False

    def set_detail(
        self,
        *,
        lod_bias: float = 0.0,
        min_pixels: float = 0.0,
        specular: bool = True,
        vertex_lit: bool = False,
    ) -> None:
        """Shed detail for the frame budget (the adapt policy's ladder, simplugin.budget).

        ``lod_bias``: levels of detail switch ``2**lod_bias`` times nearer (cells, movers and
        the instanced levels allow ``2**lod_bias`` times the projected deviation);
        ``min_pixels``: cells and LOD-group instances (parked aircraft) whose bounding box
        or sphere projects to fewer pixels than this are not drawn; movers (traffic: what a
        tower crew looks for) always are; ``specular``: False draws with the program
        variant without the specular term (``NO_SPECULAR``); ``vertex_lit``: True draws
        with the variant that lights and hazes per vertex (``VERTEX_LIT``, the specular term
        off too; simplugin.render.variants)."""
        if lod_bias < 0 or min_pixels < 0:
            raise ValueError(f"lod_bias and min_pixels must be >= 0, got {lod_bias}, {min_pixels}")
        self.lod_bias, self.min_pixels, self.specular = (
            float(lod_bias),
            float(min_pixels),
            bool(specular),
        )
        self.vertex_lit = bool(vertex_lit)

    def _variant(self, li: LightingInputs, fc=None):
        """(program, instanced program, static vao, instanced vao) for this frame
        (simplugin.render.variants); ``fc``: its frame_constants, if known."""
        w = (fc or self.frame_constants(li))[0]
        return self.variants.pick(w, self._specular(li), self.vertex_lit)

    def _specular(self, li: LightingInputs) -> bool:
        """Whether a frame of ``li`` is drawn with the specular term: the sun is up and the
        adapt policy keeps it."""
        return self.specular and any(float(c) > 0.0 for c in li.ips)

    def _enable_scene_state(self) -> None:
        ctx = self.ctx
        if self.cull_faces:
            ctx.enable_only(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
            ctx.cull_face, ctx.front_face = "back", "ccw"
        else:
            ctx.enable_only(moderngl.DEPTH_TEST)
        ctx.depth_func = "<"

    def _static_ranges_for(self, VP, eye, lod_d: float, mpp: float, planes) -> list:
        """The static batch's visible cells for this view, front to back, far ones at their
        clustered LOD: (first, count) index ranges, kept while the view stands still."""
        b = self.buffers
        key = (self._view.key, lod_d, mpp, self.min_pixels, self.cull, self.lod, self.front_to_back)
        if key != self._static_key:  # a still camera (a tower cab) reuses the last frame's
            self._static_ranges = b.visible_ranges(
                VP,
                cull=self.cull,
                eye=eye if self.front_to_back else None,
                lod_eye=eye if self.lod else None,
                lod_distance_m=lod_d,
                planes=planes() if planes else None,
                min_size=(self.min_pixels * mpp, eye) if self.min_pixels > 0 and mpp > 0 else None,
            )
            self._static_key = key
        return self._static_ranges

    def _draw_static(self, stats: DrawStats, ranges: list, vao) -> None:
        """The static batch's ``ranges`` (``_static_ranges_for``)."""
        b = self.buffers
        if b.static_vao is None:
            return
        stats.cells_visible += len(ranges)
        stats.draw_calls += b.draw_static(ranges, self.mdi, stats.timed, vao)
        if self._tris_of[0] is not ranges:  # a still view draws the same list
            self._tris_of = (ranges, sum(c for _, c in ranges) // 3)
        stats.triangles += self._tris_of[1]

    def _draw_instanced(
        self, stats: DrawStats, VP, eye, lod_d: float, lod_mpp: float, mpp, planes, t, vao,
        *, lods: bool = True, movers: bool = True, lod_part: tuple[int, int] | None = None,
    ):  # fmt: skip
        """Levels of detail from the file (one command per level in use, the instances at the
        coarsest level within half a pixel) and the movers (one command each, at their
        animation's transform, a clustered level beyond ``lod_d``: meshdata.lod_level): one
        multi-draw call. ``lods``, ``movers``: False leaves that part out (the static layer);
        ``lod_part`` (i, k): only every k-th LOD command from the i-th (a layer refresh)."""
        b = self.buffers
        if b.instanced is None:
            return
        commands: list = []
        matrices: list = []
        if lods:
            min_m = self.min_pixels * mpp  # metres per metre of distance
            key = (self._view.key, lod_mpp, min_m, self.cull, self.lod)
            if key != self._lod_key:  # a still camera reuses the last frame's choice
                self._lod_draws = self.buffers.lod_commands(
                    VP, eye, lod_mpp if self.lod else 0.0, min_m, self.cull, planes
                )
                self._lod_key = key
            commands, matrices, tris = self._lod_draws
            if lod_part is not None:
                i, k = lod_part
                commands, matrices = commands[i::k], matrices[i::k]
                tris = sum(c[1] // 3 * c[2] for c in commands)
            stats.triangles += tris
        cmd = np.asarray(commands, np.int64).reshape(-1, 3)
        if movers and b.movers:
            mc, mm, tris = b.mover_commands(t, eye, lod_d if self.lod else None)
            cmd, matrices = np.concatenate([cmd, mc]), [*matrices, mm]
            stats.triangles += tris
        if len(cmd):
            mats = np.concatenate(matrices)
            stats.draw_calls += b.instanced.draw(cmd, mats, self.mdi, stats.timed, vao)

    def frame_constants(self, li: LightingInputs) -> tuple[float, tuple[float, float, float]]:
        """The Eq. 6 weight and ``Ipa`` of a frame (simplugin.render.uniforms.frame_constants)."""
        return frame_constants(self._ambient_list, li)

    def _scene_uniform_bytes(self, VP, eye, li: LightingInputs) -> list[tuple[str, bytes]]:
        # a method, so that simplugin.perf_ab can feed an older shader its uniforms too
        return scene_uniform_bytes(self._ambient_list, VP, eye, li)

    def _write_frame_uniforms(self, VP, eye, inputs: LightingInputs, prog, iprog, fc=None) -> None:
        """The frame's uniforms: one uniform buffer write, or (``ubo=False``) the plain
        uniforms of each program variant in use; ``fc``: the frame_constants, if known."""
        if self._frame_ubo is not None:
            fc = fc or self.frame_constants(inputs)
            self._frame_ubo.write(frame_block(self._ambient_list, VP, eye, inputs, fc))
            self._frame_ubo.bind_to_uniform_block(0)
            return
        values = self._scene_uniform_bytes(VP, eye, inputs)
        for program in filter(None, (prog, iprog)):
            u = Uniforms(program)
            for name, data in values:
                u.raw(name, data)

    def release(self) -> None:
        for obj in (self._ambient_tex, self._frame_ubo):
            if obj is not None:
                obj.release()
        self.sky.release()
        self.relight.release()
        self.variants.release()  # the programs and vertex arrays, the base ones included
        self.set_static_layer(False)
        self.buffers.release()
        if self.lights is not None:
            self.lights.release()
