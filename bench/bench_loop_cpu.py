"""Where the render thread's time goes in the running loop, phase by phase.

    python bench/bench_loop_cpu.py [-- SIMPLUGIN RUN ARGS]
    (default: run --source none --offscreen --size 1280x720 --frames 1500
     --budget-policy adapt --no-static-layer)

Runs ``simplugin`` in this process with a timer around each phase of a frame (the pacer's
wait, the simulation step and its frame composer, ``ScaledRender.render`` with
``Renderer.render`` and the upscale inside it, the present, the monitor) and prints, per
phase, the median and mean of its wall time and of this thread's CPU time over the frames
after the first 200. On a 2-core llvmpipe machine the render thread's CPU competes with the
two raster threads, so its CPU time is what a change to the loop's own work shows in; the
wall time of a phase that waits (the pacer, the upscale's sampling) is the wait.
"""

from __future__ import annotations

import atexit
import sys
import time
from collections import defaultdict

import numpy as np

DEFAULT = (
    "run --source none --offscreen --size 1280x720 --frames 1500 "
    "--budget-policy adapt --no-static-layer"
).split()


def _timers() -> dict[str, list[tuple[float, float]]]:
    from simplugin import frameloop, simulation
    from simplugin.budget import monitor, timing
    from simplugin.frame import FrameComposer
    from simplugin.hud import Hud
    from simplugin.render import offscreen, renderer
    from simplugin.window import OffscreenWindow

    seen: dict[str, list[tuple[float, float]]] = defaultdict(list)

    def wrap(cls, name: str, label: str) -> None:
        f = getattr(cls, name)

        def timed(*a, **k):
            t, c = time.perf_counter(), time.thread_time()
            try:
                return f(*a, **k)
            finally:
                seen[label].append((time.perf_counter() - t, time.thread_time() - c))

        setattr(cls, name, timed)

    wrap(frameloop.FrameLoop, "_frame", "frame (from the pacer's wait on)")
    wrap(timing.Pacer, "wait", "  pacer wait")
    wrap(simulation.Simulation, "step", "  simulation step")
    wrap(FrameComposer, "inputs", "    frame composer")
    wrap(offscreen.ScaledRender, "render", "  ScaledRender.render")
    wrap(renderer.Renderer, "render", "    Renderer.render")
    wrap(offscreen.ScaledRender, "_upscale", "    upscale")
    wrap(OffscreenWindow, "present", "  present")
    wrap(monitor.FrameMonitor, "end_frame", "  monitor end_frame")
    wrap(Hud, "upload", "  HUD upload")
    wrap(Hud, "draw", "  HUD draw")
    wrap(frameloop.FrameLoop, "hud_lines", "  HUD lines (4 a second)")
    return seen


def _report(seen: dict[str, list[tuple[float, float]]]) -> None:
    print("phase (ms)                          wall p50   mean | CPU p50   mean", file=sys.stderr)
    for label, rows in seen.items():
        a = np.array(rows[200:] if len(rows) > 400 else rows) * 1000.0
        print(
            f"{label:34s} {np.median(a[:, 0]):8.3f} {a[:, 0].mean():6.3f} |"
            f" {np.median(a[:, 1]):7.3f} {a[:, 1].mean():6.3f}",
            file=sys.stderr,
        )


def main(argv: list[str] | None = None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    if args[:1] == ["--"]:
        args = args[1:]
    seen = _timers()
    atexit.register(_report, seen)
    from simplugin.cli import main as cli

    return cli(args or DEFAULT)


if __name__ == "__main__":
    sys.exit(main())
