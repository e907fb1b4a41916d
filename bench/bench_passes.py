"""Where a frame's time goes: each pass of ``Renderer.render`` timed alone, and the overdraw.

    python bench/bench_passes.py [--sizes 64x36,640x360,1280x720] [--camera tower_cab]
                                 [--time 12:00] [--frames 40] [--overdraw]

Per size: the median wall time of the whole frame (``render()`` + ``ctx.finish()``) and of
each pass inside it (the static batch, the instanced batch, the sky, the light points), each
pass between two ``ctx.finish()`` calls so that llvmpipe's deferred rasterization is counted
where it belongs. The finishes cost a little, so the passes add up to slightly more than the
frame. A tiny size (64x36) shows what does not shrink with the pixels: vertex shading,
clipping and binning, on the calling thread.

``--overdraw`` also renders the scene (no sky, no light points) with every fragment adding
1/255 to the pixel, depth test as drawn, and prints the share of covered pixels and the
fragments shaded per covered pixel (docs/performance.md, session 5).
"""

from __future__ import annotations

import argparse
import statistics
import time


def _inputs(scene, hhmm: str):
    from simplugin.frame import FrameComposer, to_utc
    from simplugin.state import Weather
    from simplugin.sun import DEFAULT_DATE
    from simplugin.timeofday import parse_hhmm

    comp = FrameComposer(scene.airport, None, keyframes="sun", fade_s=0.0)
    utc = to_utc(DEFAULT_DATE, parse_hhmm(hhmm), scene.airport.timezone)
    return comp, comp.inputs(utc, Weather("clear", visibility_m=30000.0), wall=0.0)


def _timed_passes(ctx, r, acc: dict[str, list[float]]) -> None:
    """Wrap each pass so that it runs between two ``ctx.finish()`` and records its time."""

    def wrap(obj, name: str, label: str) -> None:
        f = getattr(obj, name)

        def timed(*a, **k):
            ctx.finish()
            t0 = time.perf_counter()
            out = f(*a, **k)
            ctx.finish()
            acc.setdefault(label, []).append((time.perf_counter() - t0) * 1e3)
            return out

        setattr(obj, name, timed)

    wrap(r.buffers, "draw_static", "static batch")
    if r.buffers.instanced is not None:
        wrap(r.buffers.instanced, "draw", "instanced (LOD groups, movers)")
    wrap(r.sky, "draw", "sky")
    if r.lights is not None:
        wrap(r.lights, "draw", "light points")


def passes(ctx, scene, camera, li, ambient, size, frames: int) -> None:
    from simplugin.render.offscreen import OffscreenTarget
    from simplugin.render.renderer import Renderer

    w, h = size
    r = Renderer(ctx, scene, ambient, static_layer=False)
    target = OffscreenTarget(ctx, size)
    acc: dict[str, list[float]] = {}
    _timed_passes(ctx, r, acc)
    total = []
    warm = 5
    for i in range(warm + frames):
        t0 = time.perf_counter()
        r.render(target.fbo, camera, (0, 0, w, h), li, sim_time_s=i * 0.01)
        ctx.finish()
        if i >= warm:
            total.append((time.perf_counter() - t0) * 1e3)
    print(f"{w}x{h}: frame median {statistics.median(total):.2f} ms")
    for label, ms in acc.items():
        print(f"  {label:32s} {statistics.median(ms[warm:]):7.2f} ms")
    target.release()
    r.release()


def overdraw(ctx, scene, camera, li, ambient, size) -> None:
    import moderngl

    from simplugin.render import renderer as rmod
    from simplugin.render import shaders
    from simplugin.render.offscreen import OffscreenTarget

    real = shaders.preprocess
    encode = "f_colour = vec4(linear_to_srgb(colour), 1.0);"

    def count_fragments(name, stage, defines=()):
        src, files = real(name, stage, defines)
        if name == "scene.glsl":  # 1/255 per fragment; colour kept so nothing is optimised out
            src = src.replace(encode, "f_colour = vec4(1.0 / 255.0) + vec4(colour * 1e-30, 0.0);")
        return src, files

    shaders.preprocess = count_fragments
    try:
        r = rmod.Renderer(ctx, scene, ambient, static_layer=False)
    finally:
        shaders.preprocess = real
    r.lights = None
    r.sky.draw = lambda *a, **k: 0
    enable_only = ctx.enable_only

    def additive(flags):
        enable_only(flags | moderngl.BLEND)
        ctx.blend_func = moderngl.ONE, moderngl.ONE

    ctx.enable_only = additive
    target = OffscreenTarget(ctx, size)
    try:
        r.render(target.fbo, camera, (0, 0, *size), li)
        n = target.read().astype(int)[..., 0]
    finally:
        ctx.enable_only = enable_only
        target.release()
        r.release()
    covered = n > 0
    print(
        f"overdraw {size[0]}x{size[1]}: {covered.mean():.1%} of pixels covered by the scene, "
        f"{n[covered].mean():.2f} fragments shaded per covered pixel (max {n.max()})"
    )


def main(argv=None) -> int:
    from simplugin.render.context import create_egl
    from simplugin.scene import load_scene_named

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="64x36,640x360,1280x720")
    ap.add_argument("--camera", default="tower_cab")
    ap.add_argument("--time", default="12:00")
    ap.add_argument("--frames", type=int, default=40)
    ap.add_argument("--scene", default=None, help="a .glb, or 'test' (default: the airport)")
    ap.add_argument("--overdraw", action="store_true")
    a = ap.parse_args(argv)
    handle = create_egl()
    ctx = handle.ctx
    scene = load_scene_named(a.scene)
    camera = scene.camera(a.camera)
    comp, li = _inputs(scene, a.time)
    print(f"{ctx.info['GL_RENDERER']}; {a.camera} {a.time} clear")
    sizes = [tuple(int(v) for v in s.lower().split("x")) for s in a.sizes.split(",")]
    for size in sizes:
        passes(ctx, scene, camera, li, comp.ambient, size, a.frames)
    if a.overdraw:
        overdraw(ctx, scene, camera, li, comp.ambient, sizes[-1])
    handle.release()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
