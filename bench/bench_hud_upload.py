"""What a HUD image upload costs inside a frame: the HUD's texture written again after the
scene (as before session 7), or a new texture made before the scene (``Hud.upload``).

    python bench/bench_hud_upload.py [--size 1280x720] [--scale 0.25] [--frames 30] [--rounds 4]

Each frame renders the scene through ``ScaledRender`` (the adapt policy's path, as in the
demo), uploads a HUD-sized image (980x192 RGBA) and draws the HUD; the upload's wall time
is printed, median and max over the frames, both ways, with one and two frames in flight,
alternating.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np


def main(argv=None) -> int:
    from simplugin.frame import FrameComposer, to_utc
    from simplugin.hud import Hud
    from simplugin.render.context import create_egl
    from simplugin.render.glsync import FrameFences, load_gl_sync
    from simplugin.render.offscreen import OffscreenTarget, ScaledRender
    from simplugin.render.renderer import Renderer
    from simplugin.scene import load_scene_named
    from simplugin.state import Weather
    from simplugin.sun import DEFAULT_DATE

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", default="1280x720")
    ap.add_argument("--scale", type=float, default=0.25)
    ap.add_argument("--frames", type=int, default=30)
    ap.add_argument("--rounds", type=int, default=4)
    a = ap.parse_args(argv)
    w, h = (int(v) for v in a.size.lower().split("x"))
    handle = create_egl()
    ctx = handle.ctx
    scene = load_scene_named(None)
    cam = scene.camera("tower_cab")
    comp = FrameComposer(scene.airport, None, keyframes="sun", fade_s=0.0)
    utc = to_utc(DEFAULT_DATE, 12 * 3600.0, scene.airport.timezone)
    inputs = comp.inputs(utc, Weather("clear"), wall=0.0)
    r = Renderer(ctx, scene, comp.ambient, static_layer=False)
    out = OffscreenTarget(ctx, (w, h))
    scaled = ScaledRender(ctx)
    hud = Hud(ctx, threaded=False)
    img = np.full((192, 980, 4), 128, np.uint8)
    fences = {1: FrameFences(ctx, 1), 2: FrameFences(ctx, 2, load_gl_sync(ctx)[0])}

    def old_upload() -> None:  # before session 7: the HUD's one texture written again
        img2, hud._ready = hud._ready, None
        data = np.ascontiguousarray(img2[::-1]).tobytes()
        if hud._tex is None:
            hud._tex = ctx.texture((980, 192), 4, data)
        else:
            hud._tex.write(data)

    def frame(new: bool, mode: int) -> float:
        hud._ready = img  # a finished image from the HUD's worker
        if new:  # the loop now: Hud.upload, a new texture, at the start of the frame
            t0 = time.perf_counter()
            hud.upload()
            took = time.perf_counter() - t0
        scaled.render(r, out.fbo, (0, 0, w, h), cam, inputs, 1.0, scale=a.scale, detail_level=6)
        if not new:
            t0 = time.perf_counter()
            old_upload()
            took = time.perf_counter() - t0
        hud.draw(out.fbo, (0, 0, w, h))
        fences[mode].end_frame()
        return took * 1e3

    cases = [(b, m) for m in (1, 2) for b in (False, True)]
    ms: dict[tuple[bool, int], list[float]] = {c: [] for c in cases}
    for rnd in range(a.rounds):
        for c in cases if rnd % 2 == 0 else cases[::-1]:
            frame(*c)
            ms[c] += [frame(*c) for _ in range(a.frames)]
            fences[c[1]].drain()
    print(f"{w}x{h} at scale {a.scale:g}, a 980x192 HUD image uploaded every frame:")
    for (new, mode), v in ms.items():
        where = "a new texture, before the scene" if new else "written again, after the scene"
        print(
            f"  {where}, {mode} in flight: median {statistics.median(v):.2f} ms, "
            f"max {max(v):.2f} ms"
        )
    hud.close()
    scaled.release()
    r.release()
    handle.release()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
