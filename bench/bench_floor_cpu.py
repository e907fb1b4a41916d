"""Where a moving view's frame at the adapt floor spends its time, part by part.

    python bench/bench_floor_cpu.py [--size 1280x720] [--scale 0.25] [--level 7]
        [--time 12:00] [--frames 160]

The tower cab turning a little each frame (so the static layer never applies, as for a
moving eyepoint), drawn at ``scale`` with detail level ``level`` into ``ScaledRender``'s
texture, then upscaled, with ``ctx.finish()`` after each step so that each is timed alone:
``Renderer.render`` (wall and this thread's CPU, and the part inside draw calls: vertex
shading and binning on llvmpipe), the scene's rasterisation after it, and the upscale with
its rasterisation. Medians after 20 frames. In the running loop these overlap on two cores
(frames in flight, the upscale a frame later); their sum is what the cores must do.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np


def main(argv=None) -> int:
    from simplugin.cliargs import size
    from simplugin.frame import FrameComposer, to_utc
    from simplugin.render.context import create_egl
    from simplugin.render.detail import detail_at
    from simplugin.render.offscreen import OffscreenTarget, ScaledRender
    from simplugin.render.renderer import Renderer
    from simplugin.scene import load_scene_named
    from simplugin.state import Weather
    from simplugin.sun import DEFAULT_DATE
    from simplugin.timeofday import parse_hhmm

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=size, default=(1280, 720))
    ap.add_argument("--scale", type=float, default=0.25)
    ap.add_argument("--level", type=int, default=7)
    ap.add_argument("--time", default="12:00")
    ap.add_argument("--frames", type=int, default=160)
    a = ap.parse_args(argv)
    ctx = create_egl().ctx
    scene = load_scene_named(None)
    cam = scene.camera("tower_cab")
    comp = FrameComposer(scene.airport, None, keyframes="sun", fade_s=0.0)
    utc = to_utc(DEFAULT_DATE, parse_hhmm(a.time), scene.airport.timezone)
    li = comp.inputs(utc, Weather("clear", visibility_m=30000.0), wall=0.0)
    r = Renderer(ctx, scene, comp.ambient, static_layer=False)
    r.set_detail(**detail_at(a.level)._asdict())
    w, h = a.size
    sw, sh = max(1, round(w * a.scale)), max(1, round(h * a.scale))
    out = OffscreenTarget(ctx, (w, h))
    scaled = ScaledRender(ctx)
    scaled._ensure((w, h), 1)
    fbo = scaled._targets[0][2]
    V0, P = cam.view_matrix(), cam.projection_matrix(w / h)
    rows = []
    for k in range(a.frames):
        c, s = np.cos(0.003 * k), np.sin(0.003 * k)
        turn = np.array([[c, 0, s, 0], [0, 1, 0, 0], [-s, 0, c, 0], [0, 0, 0, 1]])
        t0, c0 = time.perf_counter(), time.thread_time()
        stats = r.render(fbo, cam, (0, 0, sw, sh), li, sim_time_s=k * 0.01, view=turn @ V0,
                         projection=P)  # fmt: skip
        t1, c1 = time.perf_counter(), time.thread_time()
        ctx.finish()
        t2 = time.perf_counter()
        scaled._upscale(0, (sw, sh), out.fbo, (0, 0, w, h))
        ctx.finish()
        t3 = time.perf_counter()
        if k >= 20:
            rows.append(
                ((t1 - t0) * 1e3, (c1 - c0) * 1e3, stats.draw_s * 1e3, (t2 - t1) * 1e3,
                 (t3 - t2) * 1e3)
            )  # fmt: skip
    m = [statistics.median(x[i] for x in rows) for i in range(5)]
    print(f"{w}x{h} output, scale {a.scale} ({sw}x{sh}), level {a.level}, {a.time}: "
          f"{stats.triangles} triangles, medians of {len(rows)} frames")  # fmt: skip
    print(f"  Renderer.render        {m[0]:6.2f} ms wall, {m[1]:6.2f} ms CPU of this thread")
    print(f"    of which draw calls  {m[2]:6.2f} ms (vertex shading, binning)")
    print(f"    our Python           {m[0] - m[2]:6.2f} ms")
    print(f"  the scene's raster     {m[3]:6.2f} ms (ctx.finish after render)")
    print(f"  the upscale + raster   {m[4]:6.2f} ms")
    out.release()
    scaled.release()
    r.release()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
