"""Where two scenes render differently: the pixels a level-of-detail change moves.

    python bench/bench_lod_pixels.py OLD.glb [NEW.glb] [--time 12:00] [--diff diff.png]

Renders both scenes (NEW defaults to the committed airport) with the same code, camera,
time and weather, at 640x360 and 1280x720 from the tower cab and the overview, and prints
the share of pixels that differ at all and by more than 16/255. ``--diff`` writes the
tower-cab 1280x720 difference as an image: red where the pixels differ, over the old
render dimmed. Used for docs/performance.md ("Pixels"), with OLD the airport before the
aircraft levels of detail: ``git show f4576ed~1:assets/airport.glb > old.glb``.
"""

from __future__ import annotations

import argparse

import moderngl
import numpy as np


def render(ctx, path: str, camera: str, size: tuple[int, int], local_s: float) -> np.ndarray:
    from simplugin.frame import FrameComposer, to_utc
    from simplugin.render.offscreen import OffscreenTarget
    from simplugin.render.renderer import Renderer
    from simplugin.scene.gltf import load_gltf
    from simplugin.state import Weather
    from simplugin.sun import DEFAULT_DATE

    scene = load_gltf(path)
    r = Renderer(ctx, scene, None, static_layer=False)
    comp = FrameComposer(scene.airport, None, keyframes="sun", fade_s=0.0)
    utc = to_utc(DEFAULT_DATE, local_s, scene.airport.timezone)
    inputs = comp.inputs(utc, Weather("clear"), wall=0.0)
    target = OffscreenTarget(ctx, size)
    r.render(target.fbo, scene.camera(camera), (0, 0, *size), inputs, sim_time_s=0.0)
    img = target.read().astype(int)
    target.release()
    r.release()
    return img


def main() -> int:
    from simplugin.paths import assets_dir

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old")
    ap.add_argument("new", nargs="?", default=str(assets_dir() / "airport.glb"))
    ap.add_argument("--time", default="12:00", help="local HH:MM")
    ap.add_argument("--diff", help="write the tower-cab 1280x720 difference image here")
    a = ap.parse_args()
    h, m = (int(x) for x in a.time.split(":"))
    ctx = moderngl.create_standalone_context(backend="egl")
    for camera in ("tower_cab", "overview"):
        for size in ((640, 360), (1280, 720)):
            old = render(ctx, a.old, camera, size, h * 3600 + m * 60)
            new = render(ctx, a.new, camera, size, h * 3600 + m * 60)
            d = np.abs(old - new).max(axis=2)
            print(
                f"{camera:10s} {size[0]}x{size[1]}: {np.count_nonzero(d) / d.size:.2%} of the "
                f"pixels differ, {np.count_nonzero(d > 16) / d.size:.3%} by more than 16/255, "
                f"max {d.max()}/255"
            )
            if a.diff and camera == "tower_cab" and size == (1280, 720):
                from PIL import Image

                img = np.zeros_like(old)
                img[..., 1] = img[..., 2] = old.mean(axis=2) // 3
                img[..., 0] = np.maximum(img[..., 1], np.minimum(d * 8, 255))
                Image.fromarray(img.astype(np.uint8)).save(a.diff)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
