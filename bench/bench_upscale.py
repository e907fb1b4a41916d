"""The adapt policy's upscale: the copy pass it uses (BGRA texture, a shader that only
samples, a colour-only target), the session-7 pass (RGBA8, the HUD overlay's shader, an
output with its depth buffer), and framebuffer blits, interleaved in one process.

    python bench/bench_upscale.py [--out 1280x720] [--scales 0.5,0.25] [--rounds 10] [--frames 10]
    xvfb-run -a -s "-screen 0 1920x1080x24" sh -c 'sleep 1; python bench/bench_upscale.py --window'

Each frame: the upscale of the lower-left ``scale`` part of an output-sized colour buffer onto
an output-sized framebuffer, then ``ctx.finish()``; min and median per method.
"""

from __future__ import annotations

import argparse
import statistics
import time

import moderngl
import numpy as np


def main(argv=None) -> int:
    from simplugin.hud import Overlay
    from simplugin.render.context import create_egl
    from simplugin.render.offscreen import OffscreenTarget, ScaledRender
    from simplugin.render.textures import blit_framebuffer, colour_texture

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="1280x720")
    ap.add_argument("--scales", default="0.5,0.25")
    ap.add_argument("--rounds", type=int, default=10)
    ap.add_argument("--frames", type=int, default=10)
    ap.add_argument(
        "--window",
        action="store_true",
        help="the copy pass into a glfw window (needs a display, e.g. xvfb-run) with and "
        "without a depth buffer, instead",
    )
    a = ap.parse_args(argv)
    w, h = (int(x) for x in a.out.lower().split("x"))
    if a.window:
        return window_main(a, w, h)
    handle = create_egl()
    ctx = handle.ctx
    tex = ctx.texture((w, h), 4, np.random.default_rng(1).integers(0, 255, w * h * 4, np.uint8))
    tex.filter = (moderngl.LINEAR, moderngl.LINEAR)
    src = ctx.framebuffer([tex])
    out_rb = ctx.renderbuffer((w, h), 4)
    out = ctx.framebuffer([out_rb])
    overlay = Overlay(ctx)
    out_depth = ctx.framebuffer([out_rb], ctx.depth_renderbuffer((w, h)))
    # what ScaledRender does now: BGRA in, BGRA out, the copy shader, no depth buffer bound
    copy = Overlay(ctx, copy=True)
    bgra = colour_texture(ctx, (w, h))
    bgra.write(np.random.default_rng(1).integers(0, 255, w * h * 4, np.uint8))
    bgra.filter = (moderngl.LINEAR, moderngl.LINEAR)
    target = OffscreenTarget(ctx, (w, h))
    copy_out = ScaledRender(ctx).upscale_target(target.fbo)
    for scale in (float(s) for s in a.scales.split(",")):
        sw, sh = round(w * scale), round(h * scale)
        uv = (0.5 / w, 0.5 / h, (sw - 0.5) / w, (sh - 0.5) / h)
        methods = {
            "blit linear": lambda r=(0, 0, sw, sh): blit_framebuffer(
                ctx, src, r, out, (0, 0, w, h)
            ),
            "blit nearest": lambda r=(0, 0, sw, sh): blit_framebuffer(
                ctx, src, r, out, (0, 0, w, h), linear=False
            ),
            "copy pass (the default: BGRA, colour-only target)": lambda uv=uv: copy.draw(
                copy_out, bgra, (0, 0, w, h), uv=uv, blend=False
            ),
            "HUD overlay pass, RGBA8, depth bound (session 7)": lambda uv=uv: overlay.draw(
                out_depth, tex, (0, 0, w, h), uv=uv, blend=False
            ),
            "HUD overlay pass, RGBA8, no depth": lambda uv=uv: overlay.draw(
                out, tex, (0, 0, w, h), uv=uv, blend=False
            ),
            "clear (lower bound: every output pixel written once)": lambda: out.clear(0, 0, 0, 1),
        }
        ms: dict[str, list[float]] = {k: [] for k in methods}
        for rnd in range(a.rounds):
            names = list(methods)
            names = names[rnd % len(names) :] + names[: rnd % len(names)]
            for name in names:
                methods[name]()
                ctx.finish()
                for _ in range(a.frames):
                    t0 = time.perf_counter()
                    methods[name]()
                    ctx.finish()
                    ms[name].append((time.perf_counter() - t0) * 1e3)
        print(f"upscale {sw}x{sh} -> {w}x{h} ({ctx.info['GL_RENDERER']}), {a.rounds} rounds:")
        print("| method | min ms | median ms |")
        print("| --- | --- | --- |")
        for name, v in ms.items():
            print(f"| {name} | {min(v):.3f} | {statistics.median(v):.3f} |")
    handle.release()
    return 0


def window_main(a, w: int, h: int) -> int:
    """The copy pass into a hidden glfw window's framebuffer, one window with a depth buffer
    (the report and strict policies' window) and one without (the adapt policy's)."""
    from simplugin.hud import Overlay
    from simplugin.render.context import create_window
    from simplugin.render.textures import colour_texture

    rows = []
    for depth in (True, False):
        handle = create_window((w, h), visible=False, depth=depth)
        ctx = handle.ctx
        copy = Overlay(ctx, copy=True)
        src = colour_texture(ctx, (w, h))
        src.write(np.random.default_rng(1).integers(0, 255, w * h * 4, np.uint8))
        src.filter = (moderngl.LINEAR, moderngl.LINEAR)
        for scale in (float(s) for s in a.scales.split(",")):
            sw, sh = round(w * scale), round(h * scale)
            uv = (0.5 / w, 0.5 / h, (sw - 0.5) / w, (sh - 0.5) / h)
            ms = []
            for _ in range(a.rounds * a.frames + 1):
                t0 = time.perf_counter()
                copy.draw(ctx.screen, src, (0, 0, w, h), uv=uv, blend=False)
                ctx.finish()
                ms.append((time.perf_counter() - t0) * 1e3)
            bits = ctx.screen.bits["depth"]
            rows.append((f"{sw}x{sh} -> {w}x{h}, window depth bits {bits}", ms[1:]))
        copy.release()
        handle.release()
    print(f"copy pass into a glfw window, {a.rounds * a.frames} frames each:")
    print("| case | min ms | median ms |")
    print("| --- | --- | --- |")
    for name, v in rows:
        print(f"| {name} | {min(v):.3f} | {statistics.median(v):.3f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
