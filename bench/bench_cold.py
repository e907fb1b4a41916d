"""What the renderer's own Python costs right after a frame, against the same call again
at once and alone: the rasterizer's work leaves the caches cold.

    python bench/bench_cold.py [--size 640x360] [--frames 200]

Renders the committed airport (tower_cab, noon, full quality, static layer off) and after
each frame times a few of the calls a frame makes: first (the caches as the frame left
them), then the same call again at once. "alone" times the call in a loop with no frame
between. Medians in microseconds. The gap is why the renderer's Python in a frame (the
bench's "Python ms" column) is 3-5x what the same code takes alone.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np


def main(argv=None) -> int:
    from simplugin.frame import FrameComposer, to_utc
    from simplugin.render.context import create_egl
    from simplugin.render.offscreen import OffscreenTarget
    from simplugin.render.renderer import Renderer
    from simplugin.scene import load_scene_named
    from simplugin.state import Weather
    from simplugin.sun import DEFAULT_DATE
    from simplugin.timeofday import parse_hhmm

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", default="640x360")
    ap.add_argument("--frames", type=int, default=200)
    a = ap.parse_args(argv)
    w, h = (int(x) for x in a.size.lower().split("x"))
    ctx = create_egl().ctx
    scene = load_scene_named(None)
    cam = scene.camera("tower_cab")
    comp = FrameComposer(scene.airport, None, keyframes="sun", fade_s=0.0)
    utc = to_utc(DEFAULT_DATE, parse_hhmm("12:00"), scene.airport.timezone)
    inputs = comp.inputs(utc, Weather("clear", visibility_m=30000.0), wall=0.0)
    r = Renderer(ctx, scene, comp.ambient, static_layer=False)
    target = OffscreenTarget(ctx, (w, h))
    V = cam.view_matrix()
    calls = {
        "np.linalg.inv (4x4)": lambda k: np.linalg.inv(V),
        "Camera.view_matrix": lambda k: cam.view_matrix(),
        "frame_constants": lambda k: r.frame_constants(inputs),
        "mover_commands": lambda k: r.buffers.mover_commands(float(k), cam.eye, 100.0),
    }
    first: dict[str, list[float]] = {n: [] for n in calls}
    again: dict[str, list[float]] = {n: [] for n in calls}
    names = list(calls)
    for k in range(a.frames + 10):
        r.render(target.fbo, cam, (0, 0, w, h), inputs, sim_time_s=float(k))
        ctx.finish()
        name = names[k % len(names)]  # one call after each frame: the others stay cold
        for out in (first, again):
            t0 = time.perf_counter()
            calls[name](k)
            if k >= 10:
                out[name].append((time.perf_counter() - t0) * 1e6)
    print(f"{w}x{h}, tower_cab, noon, full quality; median us over {a.frames // 4} frames each")
    print(f"{'call':24s} {'after a frame':>14s} {'again at once':>14s} {'alone':>8s}")
    for name, call in calls.items():
        alone = []
        for k in range(200):
            t0 = time.perf_counter()
            call(k)
            alone.append((time.perf_counter() - t0) * 1e6)
        print(
            f"{name:24s} {statistics.median(first[name]):14.1f} "
            f"{statistics.median(again[name]):14.1f} {statistics.median(alone):8.1f}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
