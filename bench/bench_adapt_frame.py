"""One frame at an adapt level next to the full-quality frame, and what the level costs.

    python bench/bench_adapt_frame.py [--size 1280x720] [--scale 0.5] [--level 6]
        [--camera tower_cab] [--time 12:00] [--out docs/img/adapt] [--rounds 6] [--frames 5]

Renders the same frame through ``ScaledRender`` (the frame loop's path: render at ``scale``
with ``Renderer.set_detail`` of the detail level, then the upscale) and at full quality,
times the level's render alone (no upscale) as well, writes ``OUT_full.png``, ``OUT_level.png`` and ``OUT_diff.png`` (pixels more than 16/255
apart in red), prints the share of pixels that differ, and times both interleaved (min and
median of ``render`` + upscale + ``ctx.finish()``).
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np


def main(argv=None) -> int:
    from PIL import Image

    from simplugin.frame import FrameComposer, to_utc
    from simplugin.render.context import create_egl
    from simplugin.render.detail import detail_at
    from simplugin.render.offscreen import OffscreenTarget, ScaledRender
    from simplugin.render.renderer import Renderer
    from simplugin.scene import load_scene
    from simplugin.state import Weather
    from simplugin.sun import DEFAULT_DATE

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", default="1280x720")
    ap.add_argument("--scale", type=float, default=0.5)
    ap.add_argument("--level", type=int, default=6)
    ap.add_argument("--camera", default="tower_cab")
    ap.add_argument("--time", default="12:00")
    ap.add_argument("--out", default=None, help="prefix of the PNGs (none: no images)")
    ap.add_argument("--rounds", type=int, default=6)
    ap.add_argument("--frames", type=int, default=5)
    ap.add_argument("--upscale", default="shader", choices=ScaledRender.UPSCALES)
    a = ap.parse_args(argv)
    w, h = (int(x) for x in a.size.lower().split("x"))
    handle = create_egl()
    ctx = handle.ctx
    scene = load_scene()
    cam = scene.camera(a.camera)
    comp = FrameComposer(scene.airport, None, keyframes="sun", fade_s=0.0)
    hh, mm = (int(x) for x in a.time.split(":"))
    utc = to_utc(DEFAULT_DATE, hh * 3600.0 + mm * 60.0, scene.airport.timezone)
    inputs = comp.inputs(utc, Weather("clear"), wall=0.0)
    r = Renderer(ctx, scene, comp.ambient, static_layer=False)
    out = OffscreenTarget(ctx, (w, h))
    scaled = ScaledRender(ctx, upscale=a.upscale)
    cases = {"full": (1.0, 0), "level": (a.scale, a.level), "render": (a.scale, a.level)}
    sw, sh = max(1, round(w * a.scale)), max(1, round(h * a.scale))
    small = OffscreenTarget(ctx, (sw, sh))
    P = cam.projection_matrix(w / h)

    def frame(scale, level, render_only=False):
        if render_only:  # the level's render alone, without the upscale
            r.set_detail(**detail_at(level)._asdict())
            r.render(small.fbo, cam, (0, 0, sw, sh), inputs, 1.0, projection=P)
            return
        scaled.render(r, out.fbo, (0, 0, w, h), cam, inputs, 1.0, scale=scale, detail_level=level)

    images, triangles = {}, {}
    for name in ("full", "level"):
        frame(*cases[name])
        images[name] = out.read().astype(int)
        triangles[name] = r.stats.triangles
    ms: dict[str, list[float]] = {k: [] for k in cases}
    for rnd in range(a.rounds):
        names = list(cases)[rnd % 3 :] + list(cases)[: rnd % 3]
        for name in names:
            frame(*cases[name], name == "render")
            ctx.finish()
            for _ in range(a.frames):
                t0 = time.perf_counter()
                frame(*cases[name], name == "render")
                ctx.finish()
                ms[name].append((time.perf_counter() - t0) * 1e3)
    d = np.abs(images["level"] - images["full"]).max(axis=2)
    label = detail_at(a.level).label()
    print(
        f"{a.camera} {w}x{h} {a.time}: level = scale {a.scale:g}, detail {a.level} ({label}), "
        f"upscale {a.upscale}"
    )
    print(f"pixels that differ from full quality: {np.mean(d > 2):.1%} by > 2/255, "
          f"{np.mean(d > 16):.1%} by > 16/255")  # fmt: skip
    print(f"triangles submitted: full quality {triangles['full']:,}, "
          f"the level {triangles['level']:,}")  # fmt: skip
    what = {
        "full": "full quality",
        "level": "the level (render + upscale)",
        "render": "its render alone",
    }
    for name, v in ms.items():
        print(f"  {what[name]:28s} min {min(v):.2f} ms, median {statistics.median(v):.2f} ms")
    if a.out:
        Image.fromarray(images["full"].astype(np.uint8)).save(f"{a.out}_full.png")
        Image.fromarray(images["level"].astype(np.uint8)).save(f"{a.out}_level.png")
        grey = (images["full"].mean(axis=2) * 0.5).astype(np.uint8)
        diff = np.stack([grey] * 3, axis=2)
        diff[d > 16] = (255, 0, 0)
        Image.fromarray(diff).save(f"{a.out}_diff.png")
        print(f"wrote {a.out}_full.png, {a.out}_level.png, {a.out}_diff.png")
    handle.release()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
