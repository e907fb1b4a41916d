"""What the static layer's relight costs (simplugin.render.relight), against drawing it.

    python bench/bench_relight.py [--size 1280x720] [--time 06:20] [--rounds 5]

The tower cab's layer drawn once, then, alternating in rounds (each call timed alone, the
GPU finished before and after, 3 calls a sample): the whole relight (the sky's pass and
the relight pass), the relight pass alone, each strip of a refresh, and the layer drawn
whole (forward with the G-buffer, and forward without it, as a layer without the G-buffer
is drawn). Prints the minimum and the median of the rounds, and the relight's cost per
pixel the scene covers (the strips' sum over the pixels of the depth buffer short of the
far plane).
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
    from simplugin.render.drawstats import DrawStats
    from simplugin.render.offscreen import OffscreenTarget
    from simplugin.render.relight import parts_for, strip
    from simplugin.render.renderer import Renderer
    from simplugin.render.staticlayer import StaticLayer
    from simplugin.scene import load_scene_named
    from simplugin.state import Weather
    from simplugin.sun import DEFAULT_DATE
    from simplugin.timeofday import parse_hhmm

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--size", type=size, default=(1280, 720))
    p.add_argument("--time", default="06:20")
    p.add_argument("--rounds", type=int, default=5)
    a = p.parse_args(argv)
    w, h = a.size
    ctx = create_egl().ctx
    scene = load_scene_named(None)
    cam = scene.camera("tower_cab")
    comp = FrameComposer(scene.airport, None, keyframes="sun", fade_s=0.0)
    utc = to_utc(DEFAULT_DATE, parse_hhmm(a.time), scene.airport.timezone)
    li = comp.inputs(utc, Weather("clear", visibility_m=30000.0), wall=0.0)
    r = Renderer(ctx, scene, comp.ambient)
    plain = Renderer(ctx, scene, comp.ambient)
    plain.static_layer.release()
    plain.static_layer = StaticLayer(ctx, gbuffer=False)
    t = OffscreenTarget(ctx, (w, h))
    for rr in (r, plain):
        for _ in range(3):
            rr.render(t.fbo, cam, (0, 0, w, h), li)
    layer = r.static_layer
    target, gbuffer = layer.relight_target()
    VP, eye = r._view.VP, r._view.eye
    spec = r._specular(li)
    r.relight.write(r._scene_uniform_bytes(VP, eye, li), spec)
    st = DrawStats()
    sky = lambda: r._draw_sky(st, VP, eye, li)  # noqa: E731
    parts = parts_for((w, h))

    def relight(box, with_sky=True):
        r.relight.draw(target, gbuffer, box, spec, sky if with_sky else (lambda: None), st.timed)

    def drawn(rr):
        rr.static_layer.invalidate()
        rr.render(t.fbo, cam, (0, 0, w, h), li)  # decides "direct" (no frame before)
        rr.render(t.fbo, cam, (0, 0, w, h), li)  # "drawn"

    cases = {
        "relight whole (sky + pass)": lambda: relight((0, 0, w, h)),
        "relight pass alone": lambda: relight((0, 0, w, h), False),
        **{
            f"strip {k:2d}/{parts}": (lambda k=k: relight(strip(k, parts, (w, h))))
            for k in range(parts)
        },
        "drawn whole, G-buffer (2 frames)": lambda: drawn(r),
        "drawn whole, no G-buffer (2 frames)": lambda: drawn(plain),
    }
    ms: dict[str, list[float]] = {k: [] for k in cases}
    for _ in range(a.rounds):
        for name, call in cases.items():
            ctx.finish()
            t0 = time.perf_counter()
            for _ in range(3):
                call()
            ctx.finish()
            ms[name].append((time.perf_counter() - t0) / 3 * 1e3)
    depth = np.frombuffer(layer.fbo.read(components=1, attachment=-1, dtype="f4"), np.float32)
    covered = int((depth < 1.0).sum())
    print(f"{w}x{h} {a.time}: {parts} strips; the scene covers {covered} pixels "
          f"({covered / (w * h):.0%})")  # fmt: skip
    for name, v in ms.items():
        print(f"  {name:38s} min {min(v):7.2f}  median {statistics.median(v):7.2f} ms")
    strips = sum(statistics.median(ms[k]) for k in ms if k.startswith("strip"))
    print(f"  the strips together {strips:.2f} ms; the pass "
          f"{statistics.median(ms['relight pass alone']) / max(covered, 1) * 1e6:.1f} ns a covered pixel")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
