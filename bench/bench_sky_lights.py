"""What the per-direction sky, the haze layer and the light points cost per frame.

    git -C . archive <old-commit> shaders | tar -x -C /tmp/old
    python bench/bench_sky_lights.py --old-shaders /tmp/old/shaders [--frames 60]

Renderers of the committed airport share one EGL context and are timed frame by frame
in turn, the order rotating (A, B0, A', B; B0, A', B, A; ...), so a load change on the machine hits all three
alike (the shared 2-core machine moves single runs of ``simplugin bench`` by +-20 ms):

* A:  the old shaders (sky: one horizon-zenith gradient with far-plane fog; scene: fog by
      distance) and no light points; A' the same again (its difference to A is the noise);
* B0: this checkout's shaders (dome table lookup, haze along the view ray) without lights;
* B:  B0 plus the light points (one draw call; drawn at night and in low visibility):
      the same renderer as B0 with its points switched on, so B - B0 is the points alone.

Each frame is rendered and read back (glFinish), wall time (``--cpu``: the process's CPU
time over all threads, the rasterizer's work, which other load on the machine disturbs
far less). Prints the median of each and
the median of the per-frame differences B0 - A (sky + haze) and B - B0 (light points).
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import time
from pathlib import Path

import numpy as np


def _old_draw_sky(renderer, old_u):
    def draw(VP, li, eye, view_key=None):
        old_u.mat4("m_inv_viewproj", np.linalg.inv(VP))
        old_u.vec("u_zenith", li.zenith)
        old_u.vec("u_horizon", li.horizon)
        old_u.vec("u_ground", li.ground)
        old_u.vec("u_sun_dir", li.sun_dir)
        old_u.vec("u_sun_colour", li.sun_colour)
        old_u.vec("u_fog_colour", li.fog_colour)
        old_u.float("u_fog_beta", li.fog_beta)
        old_u.float("u_far", 20000.0)
        renderer.sky.vao.render(__import__("moderngl").TRIANGLES, vertices=3)

    return draw


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--old-shaders", required=True, help="shaders/ folder of the old version")
    ap.add_argument("--frames", type=int, default=60)
    ap.add_argument("--size", default="640x360")
    ap.add_argument("--camera", default="tower_cab")
    ap.add_argument("--times", default="12:00,22:30")
    ap.add_argument("--weathers", default="clear,fog")
    ap.add_argument("--fog-top", type=float, default=None, help=argparse.SUPPRESS)
    ap.add_argument(
        "--cpu",
        action="store_true",
        help="process CPU time (all threads: llvmpipe's rasterizer work) instead of wall time; "
        "steadier on a machine shared with other work",
    )
    a = ap.parse_args()

    import simplugin.render.shaders as sh
    from simplugin.frame import FrameComposer, to_utc
    from simplugin.paths import asset_path
    from simplugin.render.context import create_egl
    from simplugin.render.offscreen import OffscreenTarget
    from simplugin.render.renderer import Renderer
    from simplugin.render.uniforms import Uniforms
    from simplugin.scene.gltf import load_gltf
    from simplugin.state import typical_weather
    from simplugin.sun import DEFAULT_DATE

    w, h = (int(v) for v in a.size.split("x"))
    handle = create_egl()
    ctx = handle.ctx
    scene = load_gltf(asset_path("airport.glb"))
    cam = scene.camera(a.camera)
    comp = FrameComposer(scene.airport, fade_s=0.0)
    new_dir = sh.shaders_dir
    sh.shaders_dir = lambda: Path(a.old_shaders)
    try:
        ra = Renderer(ctx, dataclasses.replace(scene, lights=[]), static_layer=False)
        ra.sky.draw = _old_draw_sky(ra, Uniforms(ra.sky.program))
        ra2 = Renderer(ctx, dataclasses.replace(scene, lights=[]), static_layer=False)  # noise
        ra2.sky.draw = _old_draw_sky(ra2, Uniforms(ra2.sky.program))
    finally:
        sh.shaders_dir = new_dir
    rb = Renderer(
        ctx, scene, static_layer=False
    )  # B0 and B: the same renderer, its light points toggled
    points = rb.lights
    target = OffscreenTarget(ctx, (w, h))
    clock = "process CPU ms" if a.cpu else "wall ms"
    print(f"{ctx.info['GL_RENDERER']}, {a.camera} {a.size}, {a.frames} frames per variant, {clock}")
    print("| time | weather | A old ms | B0 sky+haze ms | B +lights ms | A'-A ms (noise) "
          "| B0-A ms | B-B0 ms |")  # fmt: skip
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for hhmm in a.times.split(","):
        hh, mm = (int(x) for x in hhmm.split(":"))
        utc = to_utc(DEFAULT_DATE, hh * 3600.0 + mm * 60.0, scene.airport.timezone)
        for weather in a.weathers.split(","):
            li = comp.inputs(utc, typical_weather(weather))
            if a.fog_top is not None:
                li.fog_top_m = a.fog_top
            for r in (ra, ra2, rb):
                r.set_ambient(comp.ambient)
                r.render(target.fbo, cam, (0, 0, w, h), li)  # warm up
            target.read()
            times = {"A": [], "A'": [], "B0": [], "B": []}
            variants = [("A", ra), ("B0", rb), ("A'", ra2), ("B", rb)]
            for i in range(a.frames):
                k = i % 4  # rotate the order, so no variant always follows the same one
                for name, r in variants[k:] + variants[:k]:
                    if r is rb:
                        rb.lights = points if name == "B" else None
                    t0, c0 = time.perf_counter(), time.process_time()
                    r.render(target.fbo, cam, (0, 0, w, h), li)
                    target.read()
                    clock = time.process_time() - c0 if a.cpu else time.perf_counter() - t0
                    times[name].append(clock * 1e3)
            d0 = [b - x for b, x in zip(times["A'"], times["A"], strict=True)]
            d1 = [b - x for b, x in zip(times["B0"], times["A"], strict=True)]
            d2 = [b - x for b, x in zip(times["B"], times["B0"], strict=True)]
            m = {k: statistics.median(v) for k, v in times.items()}
            print(f"| {hhmm} | {weather} | {m['A']:.2f} | {m['B0']:.2f} | {m['B']:.2f} | "
                  f"{statistics.median(d0):+.2f} | {statistics.median(d1):+.2f} | "
                  f"{statistics.median(d2):+.2f} |")  # fmt: skip
    target.release()
    handle.release()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
