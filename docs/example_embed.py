"""Embedding simplugin in a host that owns the window and the GL context.

The "host" here is a minimal glfw program: it makes the window and its OpenGL 3.3 context,
keeps its own simulated clock, and each frame lets simplugin draw the airport into a
viewport of its framebuffer, then draws its own instrument strip below it. simplugin
attaches to the host's current context, uses the host's time, weather, camera and viewport,
and leaves the GL state as it found it. The budget monitor is driven by the host's frames.

    python docs/example_embed.py                    # a window (needs a display)
    python docs/example_embed.py --frames 120 --scene test --screenshot embed.png

See docs/embedding.md.
"""

from __future__ import annotations

import argparse
import sys
import time
from datetime import datetime, timedelta, timezone

import glfw
import moderngl
import numpy as np

from simplugin.plugin import SimPlugin
from simplugin.settings import Settings
from simplugin.state import Weather


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=0, help="stop after N frames (0: until closed)")
    ap.add_argument("--size", default="960x600", help="window size WIDTHxHEIGHT")
    ap.add_argument("--scene", help="scene for simplugin ('test' = built-in test scene)")
    ap.add_argument("--screenshot", help="save the last frame as PNG")
    args = ap.parse_args(argv)
    width, height = (int(v) for v in args.size.lower().split("x"))

    # ---- the host's window and context (simplugin creates neither)
    if not glfw.init():
        print("example_embed: glfw could not initialise (no display?)", file=sys.stderr)
        return 2
    glfw.window_hint(glfw.CONTEXT_VERSION_MAJOR, 3)
    glfw.window_hint(glfw.CONTEXT_VERSION_MINOR, 3)
    glfw.window_hint(glfw.OPENGL_PROFILE, glfw.OPENGL_CORE_PROFILE)
    glfw.window_hint(glfw.OPENGL_FORWARD_COMPAT, True)
    window = glfw.create_window(width, height, "host with simplugin inside", None, None)
    if not window:
        glfw.terminate()
        print("example_embed: no OpenGL 3.3 window", file=sys.stderr)
        return 2
    glfw.make_context_current(window)
    glfw.swap_interval(0)
    host = moderngl.create_context(require=330)  # the host's own use of its context

    # ---- simplugin, attached to the current context; the host drives the monitor
    settings = Settings().override({"scene.path": args.scene, "budget.policy": "report"})
    plugin = SimPlugin(settings, monitor_mode="host")

    # the host's clock: 05:30 local at LOWW, 600x real time
    sim_utc = datetime(2024, 5, 1, 3, 30, tzinfo=timezone.utc)
    weathers = [
        Weather("clear"),
        Weather("overcast", 0.0, 15000.0, 0.9),
        Weather("fog", 0.7, 400.0),
    ]
    t_prev = time.perf_counter()
    frame = 0
    try:
        while not glfw.window_should_close(window):
            now = time.perf_counter()
            sim_utc += timedelta(seconds=600.0 * (now - t_prev))
            t_prev = now
            fb_w, fb_h = glfw.get_framebuffer_size(window)
            strip = max(40, fb_h // 8)

            # the host's own frame: clear, then its instrument strip at the bottom
            host.screen.use()
            host.viewport = (0, 0, fb_w, fb_h)
            host.clear(0.12, 0.12, 0.14)

            # simplugin: the host's time and weather, its viewport, into its framebuffer
            plugin.update(utc=sim_utc, weather=weathers[(frame // 200) % len(weathers)])
            plugin.render(framebuffer=0, viewport=(0, strip, fb_w, fb_h - strip))

            # the host's state is as it left it: its own drawing goes on undisturbed
            stats = plugin.monitor.window_stats()
            level = min(1.0, stats.p99_ms / plugin.monitor.budget_ms) if stats.frames else 0.0
            host.scissor = (8, 8, int((fb_w - 16) * level) + 1, strip - 16)
            host.clear(0.9 * level, 0.9 * (1.0 - level), 0.2)  # a budget bar
            host.scissor = None

            if args.screenshot and args.frames and frame == args.frames - 1:
                raw = host.screen.read(components=3, alignment=1)
                img = np.frombuffer(raw, np.uint8).reshape(fb_h, fb_w, 3)[::-1]
                from PIL import Image

                Image.fromarray(img).save(args.screenshot)
            glfw.swap_buffers(window)
            plugin.frame_done()  # the monitor counts the host's whole frame
            glfw.poll_events()
            frame += 1
            if frame % 100 == 0:
                print(f"frame {frame}: {stats.fps:.1f} fps, p99 {stats.p99_ms:.1f} ms")
            if args.frames and frame >= args.frames:
                break
    finally:
        rep = plugin.monitor.report()
        plugin.close()
        glfw.destroy_window(window)
        glfw.terminate()
    print(
        f"{frame} host frames: p50 {rep['p50_ms']:.1f} ms, p99 {rep['p99_ms']:.1f} ms, "
        f"{rep['fps_mean']:.1f} fps, overruns {rep['overruns']}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
