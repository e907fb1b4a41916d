"""Python's share of a frame: ``Renderer.render`` with and without the GL driver's work.

    python bench/bench_python.py [--frames 300] [--size 640x360]

Three figures per camera, each the median over ``--frames`` frames of the committed airport:

* **frame**: wall time of ``render()`` + ``ctx.finish()``, for scale;
* **outside draw calls**: this thread's CPU time in ``render()`` minus the time inside draw
  and clear calls (``DrawStats.python_thread_s``): our Python plus moderngl's and the
  driver's state calls (uniforms, bindings, buffer writes);
* **Python alone**: ``render()`` with every moderngl call the frame makes replaced by a
  no-op (draws, clears, uniform and buffer writes, texture bindings, scopes and context
  state), so what is left is our own code: culling, LOD choice, movers, matrices.

Run with ``LP_NUM_THREADS=0`` to keep llvmpipe's raster threads from competing with the
measured thread on a 2-core machine.
"""

from __future__ import annotations

import argparse
import contextlib
import time

import moderngl
import numpy as np


def _stub_gl() -> None:
    """Replace the moderngl calls a frame makes with no-ops (for the 'Python alone' pass)."""

    def nothing(*_a, **_k):
        return None

    for cls, names in (
        (moderngl.VertexArray, ("render", "render_indirect")),
        (moderngl.Uniform, ("write",)),
        (moderngl.Buffer, ("write", "bind_to_uniform_block")),
        (moderngl.Framebuffer, ("clear", "use")),
        (moderngl.Texture, ("use",)),
        (moderngl.TextureArray, ("use",)),
    ):
        for name in names:
            setattr(cls, name, nothing)
    moderngl.Uniform.value = property(lambda self: None, nothing)

    class _Scope(contextlib.nullcontext):
        release = nothing

    moderngl.Context.scope = lambda self, *a, **k: _Scope()
    moderngl.Context.enable_only = nothing
    for prop in ("viewport", "depth_func"):
        setattr(moderngl.Context, prop, property(lambda self: (0, 0, 1, 1), nothing))


def main() -> int:
    from simplugin.frame import FrameComposer, to_utc
    from simplugin.render.offscreen import OffscreenTarget
    from simplugin.render.renderer import Renderer
    from simplugin.scene import load_scene
    from simplugin.state import Weather
    from simplugin.sun import DEFAULT_DATE

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=300)
    ap.add_argument("--size", default="640x360")
    a = ap.parse_args()
    w, h = (int(v) for v in a.size.lower().split("x"))
    ctx = moderngl.create_standalone_context(backend="egl")
    scene = load_scene()
    r = Renderer(ctx, scene, None, static_layer=False)
    comp = FrameComposer(scene.airport, None, keyframes="sun", fade_s=0.0)
    utc = to_utc(DEFAULT_DATE, 12 * 3600.0, scene.airport.timezone)
    inputs = comp.inputs(utc, Weather("clear"), wall=0.0)
    target = OffscreenTarget(ctx, (w, h))
    cameras = ("tower_cab", "overview")
    rows: dict[str, dict[str, float]] = {c: {} for c in cameras}

    def run(cam, measure):
        out = []
        for i in range(a.frames + 10):
            t0 = time.perf_counter()
            stats = r.render(target.fbo, cam, (0, 0, w, h), inputs, sim_time_s=i * 0.1)
            ctx.finish()
            wall = time.perf_counter() - t0
            if i >= 10:
                out.append(measure(stats, wall) * 1e3)
        return float(np.median(out))

    for name in cameras:
        cam = scene.camera(name)
        rows[name]["frame"] = run(cam, lambda s, wall: wall)
        rows[name]["outside draw calls"] = run(cam, lambda s, wall: s.python_thread_s)
    _stub_gl()
    for name in cameras:
        rows[name]["Python alone"] = run(scene.camera(name), lambda s, wall: s.thread_s)
    print(f"{scene.triangle_count} triangles, {w}x{h}, median of {a.frames} frames (ms):")
    for name, row in rows.items():
        print(f"  {name:10s} " + ", ".join(f"{k} {v:.3f}" for k, v in row.items()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
