"""The static layer relit from its G-buffer against the frame drawn afresh (render/relight.py).

    python docs/relight_figure.py [--size 1280x720]

For each of the paper's five times: the tower cab's layer drawn at another time (noon, or
06:20 for noon), the light then jumps to that time and the layer is relit whole; the frame
drawn without the layer at that time beside it. Prints the largest difference and the
share of pixels that differ, and writes docs/img/relight_strip.png (relit, drawn, the
difference x32, at 06:20) and docs/img/relight_times.png (the five relit frames).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from PIL import Image

HERE = Path(__file__).resolve().parent
TIMES = ("05:00", "06:20", "12:00", "19:30", "22:30")


def main() -> int:
    sys.path.insert(0, str(HERE))
    from make_figures import strip

    from simplugin.cliargs import size
    from simplugin.frame import FrameComposer, to_utc
    from simplugin.render.context import create_egl
    from simplugin.render.offscreen import OffscreenTarget
    from simplugin.render.renderer import Renderer
    from simplugin.scene import load_scene_named
    from simplugin.state import Weather
    from simplugin.sun import DEFAULT_DATE
    from simplugin.timeofday import parse_hhmm

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=size, default=(1280, 720))
    a = ap.parse_args()
    w, h = a.size
    ctx = create_egl().ctx
    scene = load_scene_named(None)
    cam = scene.camera("tower_cab")
    comp = FrameComposer(scene.airport, None, keyframes="sun", fade_s=0.0)

    def light(hhmm: str, weather: str):
        utc = to_utc(DEFAULT_DATE, parse_hhmm(hhmm), scene.airport.timezone)
        return comp.inputs(utc, Weather(weather, visibility_m=6000.0), wall=0.0)

    def image(target) -> np.ndarray:
        px = np.frombuffer(target.fbo.read(components=3), np.uint8).reshape(h, w, 3)
        return px[::-1].copy()

    relit_ims = []
    for hhmm in TIMES:
        weather = "fog" if hhmm == "19:30" else "clear"
        r = Renderer(ctx, scene, comp.ambient)
        fresh = Renderer(ctx, scene, comp.ambient, static_layer=False)
        ta, tb = OffscreenTarget(ctx, (w, h)), OffscreenTarget(ctx, (w, h))
        before, li = light("06:20" if hhmm == "12:00" else "12:00", weather), light(hhmm, weather)
        for _ in range(2):
            r.render(ta.fbo, cam, (0, 0, w, h), before, sim_time_s=3.0)
        r.render(ta.fbo, cam, (0, 0, w, h), li, sim_time_s=3.0)
        assert r.stats.layer == "relit", r.stats.layer
        fresh.render(tb.fbo, cam, (0, 0, w, h), li, sim_time_s=3.0)
        x, y = image(ta), image(tb)
        diff = np.abs(x.astype(np.int16) - y).max(axis=2)
        print(
            f"{hhmm} {weather}: largest difference {diff.max()}/255, "
            f"{(diff > 0).mean():.2%} of the pixels differ"
        )
        relit_ims.append(Image.fromarray(x))
        if hhmm == "06:20":
            amp = Image.fromarray(np.clip(diff * 32, 0, 255).astype(np.uint8)).convert("RGB")
            strip(
                [Image.fromarray(x), Image.fromarray(y), amp],
                ["06:20 relit from the G-buffer", "06:20 drawn afresh", "difference x32"],
                HERE / "img" / "relight_strip.png",
            )
        for o in (r, fresh, ta, tb):
            o.release()
    small = [im.resize((w // 2, h // 2), Image.LANCZOS) for im in relit_ims]
    strip(small, [f"{t} relit" for t in TIMES], HERE / "img" / "relight_times.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
