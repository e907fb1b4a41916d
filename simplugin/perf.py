"""The rendering benchmark (``simplugin bench``): the full pipeline against the
rasterizer's floor for the same geometry.

Per case (camera x size x time x weather) it renders ``frames`` frames offscreen,
each followed by ``ctx.finish()`` so wall time covers the GPU's (or llvmpipe's)
work, and reports the median and p99 frame time, fps, draw calls, triangles
submitted against triangles in the scene, and the Python CPU time per frame
(the wall time of ``Renderer.render`` minus the time spent inside the driver's
draw calls, where llvmpipe shades vertices on the calling thread), both as wall time
("Python ms") and as this thread's CPU time ("Python CPU ms", ``time.thread_time``),
which does not count the moments the rasterizer's threads hold the core.

"2 in flight ms" is the wall time per frame of the same frames drawn back to back with two
in flight, as the offscreen loop draws them (simplugin.render.glsync): the throughput, where
the median is one frame's cost alone.

"still view ms" is the median of the same frames with the static layer on
(simplugin.render.staticlayer): the view and the light stay, the movers move, so the airport
and the sky are copied and only the traffic is drawn. The other columns draw every frame
whole.

The **floor** per camera and size is the same scene triangles (static batch plus
movers, as a single buffer) drawn in one call with a flat-colour shader and no
textures: the least this rasterizer can do for this geometry.
"""

from __future__ import annotations

import logging
import platform
import time
from datetime import date

import moderngl
import numpy as np

from .frame import FrameComposer
from .render.drawstats import DrawStats
from .render.glsync import FrameFences, load_gl_sync
from .render.offscreen import OffscreenTarget
from .render.renderer import Renderer
from .render.shaders import load_program
from .render.uniforms import f4
from .state import Weather
from .timeofday import parse_hhmm, to_utc

log = logging.getLogger(__name__)

PAPER_TIMES = ("05:00", "06:20", "12:00", "19:30", "22:30")
SIZES = ((640, 360), (1280, 720), (1920, 1080))
CAMERAS = ("tower_cab", "overview")
WEATHERS = ("clear", "fog")


def _stats(ms: list[float]) -> dict:
    a = np.asarray(ms)
    return {
        "median_ms": round(float(np.median(a)), 3),
        "p99_ms": round(float(np.percentile(a, 99)), 3),
        "fps": round(1000.0 / float(np.median(a)), 1),
    }


class Floor:
    """All scene triangles in one buffer, one draw call, flat shader."""

    def __init__(self, ctx: moderngl.Context, scene, sim_time_s: float = 0.0):
        pos, idx, base = [], [], 0
        for node in scene.nodes:
            mesh = scene.meshes[node.mesh]
            M = np.asarray(node.matrix, np.float64)
            if node.mover is not None:
                M = scene.movers[node.mover].transform_at(sim_time_s) @ M
            pos.append(mesh.positions @ M[:3, :3].T + M[:3, 3])
            idx.append(mesh.indices.astype(np.uint32) + base)
            base += len(mesh.positions)
        self.triangles = int(sum(len(i) for i in idx))
        self.program = load_program(ctx, "flat.glsl")
        vbo = ctx.buffer(np.concatenate(pos).astype(np.float32).tobytes())
        ibo = ctx.buffer(np.concatenate(idx).tobytes())
        self.vao = ctx.vertex_array(
            self.program, [(vbo, "3f", "in_position")], ibo, index_element_size=4
        )
        self.ctx = ctx

    def render(self, fbo, camera, size):
        VP = camera.projection_matrix(size[0] / size[1]) @ camera.view_matrix()
        fbo.use()
        self.ctx.viewport = (0, 0, *size)
        fbo.clear(0, 0, 0, 1, depth=1.0)
        # back faces culled, as the renderer does (the floor is the same work, shaded flat)
        self.ctx.enable_only(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
        self.ctx.cull_face, self.ctx.front_face = "back", "ccw"
        self.program["m_viewproj"].write(f4(VP))
        self.vao.render(moderngl.TRIANGLES)


def run_bench(
    scene,
    ctx: moderngl.Context,
    *,
    cameras=CAMERAS,
    sizes=SIZES,
    times=PAPER_TIMES,
    weathers=WEATHERS,
    frames: int = 20,
    warmup: int = 3,
    local_date: date | None = None,
    cull: bool = True,
    lod: bool = True,
    front_to_back: bool = True,
    quality: str = "auto",
    progress=None,
) -> dict:
    from .sun import DEFAULT_DATE

    local_date = local_date or DEFAULT_DATE
    # the full pipeline: every frame drawn whole (the static layer off); "still view ms"
    # turns it on (_case)
    renderer = Renderer(
        ctx, scene, None, cull=cull, lod=lod, front_to_back=front_to_back, quality=quality,
        static_layer=False,
    )  # fmt: skip
    composer = FrameComposer(scene.airport, None, keyframes="sun", fade_s=0.0)
    floor = Floor(ctx, scene)
    sync, _ = load_gl_sync(ctx)
    fences = FrameFences(ctx, 2, sync) if sync is not None else None
    cases, floors = [], {}
    for cam_name in cameras:
        camera = scene.camera(cam_name)
        for size in sizes:
            target = OffscreenTarget(ctx, size)
            fl = _stats(
                _timed_frames(
                    ctx,
                    lambda i, t=target, c=camera, sz=size: floor.render(t.fbo, c, sz),
                    warmup,
                    frames,
                )
            )
            floors[f"{cam_name}@{size[0]}x{size[1]}"] = fl
            for tstr in times:
                utc = to_utc(local_date, parse_hhmm(tstr), scene.airport.timezone)
                for wname in weathers:
                    weather = Weather(wname, visibility_m=800.0 if wname == "fog" else 30000.0)
                    inputs = composer.inputs(utc, weather, wall=0.0)
                    case = _case(ctx, renderer, target, camera, inputs, warmup, frames, fences)
                    case = {"camera": cam_name, "size": f"{size[0]}x{size[1]}", "time": tstr,
                            "weather": wname, **case, "floor_median_ms": fl["median_ms"],
                            "full_over_floor": round(case["median_ms"] / fl["median_ms"], 3)}  # fmt: skip
                    cases.append(case)
                    if progress:
                        progress(case)
            target.release()
    return {
        "machine": _machine(ctx),
        "scene": scene.source,
        "triangles_in_scene": renderer.triangles_in_scene,
        "floor_triangles": floor.triangles,
        "frames_per_case": frames,
        "cull": cull,
        "lod": lod,
        "front_to_back": front_to_back,
        "quality": renderer.buffers.quality,
        "floors": floors,
        "cases": cases,
    }


def _timed_frames(ctx, draw, warmup: int, frames: int, after=None) -> list[float]:
    """Wall ms of ``draw()`` + ``ctx.finish()`` for ``frames`` frames after ``warmup``;
    ``after(result)`` is called with each measured frame's return value."""
    ms = []
    for i in range(warmup + frames):
        t0 = time.perf_counter()
        out = draw(i)
        ctx.finish()
        if i >= warmup:
            ms.append((time.perf_counter() - t0) * 1000)
            if after is not None:
                after(out)
    return ms


def _in_flight_ms(ctx, fences: FrameFences | None, draw, frames: int) -> float | None:
    """Wall ms per frame of ``frames`` frames back to back with two in flight (the loop's
    offscreen default, simplugin.render.glsync): each ends with ``glFlush`` and waits for
    the one before, so one frame's rasterization overlaps the next one's draw calls. None
    where the fences are unavailable."""
    if fences is None:
        return None
    ctx.finish()
    t0 = time.perf_counter()
    for i in range(frames):
        draw(i)
        fences.end_frame()
    fences.drain()
    return round((time.perf_counter() - t0) * 1000 / frames, 3)


def _case(ctx, renderer, target, camera, inputs, warmup: int, frames: int, fences=None) -> dict:
    """One case of the full pipeline: frame statistics, calls, triangles, Python time."""
    size = target.size
    stats_seen: list[DrawStats] = []

    def draw(i):
        return renderer.render(target.fbo, camera, (0, 0, *size), inputs, sim_time_s=float(i))

    ms = _timed_frames(ctx, draw, warmup, frames, stats_seen.append)
    last = stats_seen[-1]
    # the same frames with the static layer (render/staticlayer.py): a still view at a
    # steady light copies the airport and the sky and draws the movers (which move: sim time
    # i seconds); the first two frames (drawn without it, then with it) are the warm-up
    renderer.set_static_layer(True)
    still = _timed_frames(ctx, draw, max(warmup, 2), frames)
    copied = renderer.stats.layer == "copied"
    renderer.set_static_layer(False)
    return {
        **_stats(ms),
        "still_view_ms": round(float(np.median(still)), 3) if copied else None,
        "in_flight_2_ms": _in_flight_ms(ctx, fences, draw, frames),
        "draw_calls": last.draw_calls,
        "triangles_submitted": last.triangles,
        "triangles_in_scene": renderer.triangles_in_scene,
        "python_cpu_ms": round(float(np.median([s.python_s * 1000 for s in stats_seen])), 3),
        "python_thread_ms": round(
            float(np.median([s.python_thread_s * 1000 for s in stats_seen])), 3
        ),
    }


def _machine(ctx) -> dict:
    import os

    return {
        "renderer": ctx.info.get("GL_RENDERER"),
        "gl_version": ctx.info.get("GL_VERSION"),
        "cpus": os.cpu_count(),
        "python": platform.python_version(),
        "platform": platform.platform(),
    }


def table(result: dict) -> str:
    """A Markdown table of the cases, aggregated over times and weathers."""
    rows: dict[tuple[str, str], list[dict]] = {}
    for c in result["cases"]:
        rows.setdefault((c["camera"], c["size"]), []).append(c)
    out = [
        "| camera | size | median ms | p99 ms | fps | floor ms | full/floor | 2 in flight ms | still view ms | draw calls | triangles submitted / scene | Python ms | Python CPU ms |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for (cam, size), cs in rows.items():
        med = np.median([c["median_ms"] for c in cs])
        p99 = max(c["p99_ms"] for c in cs)
        fl = cs[0]["floor_median_ms"]
        dc = max(c["draw_calls"] for c in cs)
        ts = max(c["triangles_submitted"] for c in cs)
        py = np.median([c["python_cpu_ms"] for c in cs])
        pt = np.median([c["python_thread_ms"] for c in cs])
        fl2 = [c["in_flight_2_ms"] for c in cs if c.get("in_flight_2_ms") is not None]
        two = f"{np.median(fl2):.2f}" if fl2 else "-"
        st = [c["still_view_ms"] for c in cs if c.get("still_view_ms") is not None]
        still = f"{np.median(st):.2f}" if st else "-"
        out.append(
            f"| {cam} | {size} | {med:.2f} | {p99:.2f} | {1000 / med:.0f} | {fl:.2f} | {med / fl:.2f} | {two} | {still} | {dc} | "
            f"{ts} / {cs[0]['triangles_in_scene']} | {py:.3f} | {pt:.3f} |"
        )
    return "\n".join(out)
