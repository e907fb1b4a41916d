"""What a frame of the static layer's refresh costs, part by part (simplugin.render.staticlayer).

    python bench/bench_layer_refresh.py [--size 640x360] [--time 06:20] [--rounds 10] [--relight]

The tower cab, two frames in flight, through ``ScaledRender`` at scale 1 as the loop draws
it. The light drifts steadily (a third of the tolerance per refresh's length), so that the
layer is drawn again in parts (a layer without the G-buffer; with ``--relight``, the
default layer, relit strip by strip: render/relight.py), over and over; prints the median and the largest frame time of the copied frames and of each part
(the last two parts are the parked aircraft and the sky).
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np


def main(argv=None) -> int:
    from simplugin.cliargs import size
    from simplugin.frame import FrameComposer, to_utc
    from simplugin.render.context import create_egl
    from simplugin.render.glsync import FrameFences, load_gl_sync
    from simplugin.render.offscreen import OffscreenTarget, ScaledRender
    from simplugin.render.relight import parts_for as relight_parts
    from simplugin.render.renderer import Renderer
    from simplugin.render.staticlayer import LIGHT_TOLERANCE, StaticLayer
    from simplugin.scene import load_scene_named
    from simplugin.state import Weather
    from simplugin.sun import DEFAULT_DATE
    from simplugin.timeofday import parse_hhmm

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--size", type=size, default=(640, 360))
    p.add_argument("--time", default="06:20")
    p.add_argument("--rounds", type=int, default=10)
    p.add_argument("--relight", action="store_true", help="the layer with its G-buffer")
    a = p.parse_args(argv)
    w, h = a.size
    ctx = create_egl().ctx
    scene = load_scene_named(None)
    cam = scene.camera("tower_cab")
    comp = FrameComposer(scene.airport, None, keyframes="sun", fade_s=0.0)
    utc = to_utc(DEFAULT_DATE, parse_hhmm(a.time), scene.airport.timezone)
    li = comp.inputs(utc, Weather("clear", visibility_m=30000.0), wall=0.0)
    r = Renderer(ctx, scene, comp.ambient)
    sync, _ = load_gl_sync(ctx)
    fences = FrameFences(ctx, 2, sync)
    scaled, target = ScaledRender(ctx), OffscreenTarget(ctx, (w, h))
    if not a.relight:
        r.static_layer.release()
        r.static_layer = StaticLayer(ctx, gbuffer=False)
    layer = r.static_layer
    parts = relight_parts((w, h)) if a.relight else layer.parts_for((w, h))
    cost: dict[str, list[float]] = {}
    # the light drifts steadily, slowly enough for the refresh to keep its parts (a third
    # of the tolerance per refresh: StaticLayer._due), so that refreshes and copied frames
    # follow each other as through a slow dawn
    rate = LIGHT_TOLERANCE / (3 * parts)
    for k in range((a.rounds + 2) * 3 * parts):
        lit = dataclasses.replace(li, ipd=li.ipd + k * rate)
        t0 = time.perf_counter()
        scaled.render(r, target.fbo, (0, 0, w, h), cam, lit, k * 0.01, 1.0, 0)
        fences.end_frame()
        ms = (time.perf_counter() - t0) * 1000
        use = r.stats.layer
        # the part just drawn: part_drawn() counted it (and stops at parts after the last)
        label = f"part {layer.part - 1:2d}" if use == "refresh" else use
        if k >= 6 * parts:  # warm-up and the first whole layer
            cost.setdefault(label, []).append(ms)
    print(f"{w}x{h} {a.time}: {parts} parts a refresh")
    for label in sorted(cost, key=lambda s: (not s.startswith("part"), s)):
        v = cost[label]
        print(f"  {label:8s} n={len(v):3d}  median {np.median(v):6.2f} ms  max {max(v):6.2f} ms")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
