"""One frame in flight against two: the frame loop's figures, alternating processes.

    python bench/bench_in_flight.py [--size 640x360] [--rounds 4] [--frames 1000]
        [--policy report] [--no-pace] [--camera tower_cab] [--modes 1,2]
    python bench/bench_in_flight.py --in-process [--size 640x360,1280x720] [--rounds 8]
        [--frames 60] [--time 12:00] [--scale 0.25 --level 6] [--timer-queries]

Runs ``simplugin run --source none --offscreen`` with ``--frames-in-flight 1`` and ``2`` in
turn (the order swapped every round, so drift on this machine hits both alike), and prints
per run and per mode (median over the runs) the report's p50, p95, p99, fps and overrun share,
and where the adapt policy settled. ``--in-process`` times the renderer alone instead, both
ways interleaved in one process. docs/performance.md, "Session 7 (issue 11): frames in flight".
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

KEYS = ("p50_ms", "p95_ms", "p99_ms", "fps_mean", "overrun_ratio")


def one_run(mode: int, a: argparse.Namespace, out: Path) -> dict:
    cmd = [sys.executable, "-m", "simplugin", "run", "--source", "none", "--offscreen"]
    cmd += ["--size", a.size, "--frames", str(a.frames), "--budget-policy", a.policy]
    cmd += ["--camera", a.camera, "--frames-in-flight", str(mode), "--report", str(out)]
    if a.no_pace:
        cmd.append("--no-pace")
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return json.loads(out.read_text())


def line(mode: int, r: dict) -> str:
    scale = r["render_scale"]
    level = r["detail_level"]
    return (
        f"  {mode} in flight: p50 {r['p50_ms']:6.2f}  p95 {r['p95_ms']:6.2f}  "
        f"p99 {r['p99_ms']:6.2f} ms  {r['fps_mean']:6.1f} fps  overruns "
        f"{100 * r['overrun_ratio']:5.1f} %  scale mean {scale['mean']:.2f} "
        f"level max {level['max']}"
    )


def in_process(a: argparse.Namespace) -> None:
    """The renderer alone in one process: the same frames ended with ``ctx.finish()`` (one in
    flight) and with fences (two), in alternating batches; wall ms per frame."""
    import time

    from simplugin.budget import GpuTimer
    from simplugin.frame import FrameComposer, to_utc
    from simplugin.render.context import create_egl
    from simplugin.render.glsync import FrameFences, load_gl_sync
    from simplugin.render.offscreen import OffscreenTarget, ScaledRender
    from simplugin.render.renderer import Renderer
    from simplugin.scene import load_scene_named
    from simplugin.state import Weather
    from simplugin.sun import DEFAULT_DATE
    from simplugin.timeofday import parse_hhmm

    handle = create_egl()
    ctx = handle.ctx
    scene = load_scene_named(None)
    cam = scene.camera(a.camera)
    comp = FrameComposer(scene.airport, None, keyframes="sun", fade_s=0.0)
    utc = to_utc(DEFAULT_DATE, parse_hhmm(a.time), scene.airport.timezone)
    inputs = comp.inputs(utc, Weather("clear", visibility_m=30000.0), wall=0.0)
    r = Renderer(ctx, scene, comp.ambient, static_layer=False)
    sync, where = load_gl_sync(ctx)
    if sync is None:
        raise SystemExit(f"no fences here: {where}")
    fences = {1: FrameFences(ctx, 1), 2: FrameFences(ctx, 2, sync)}
    scaled = ScaledRender(ctx)  # the adapt policy's path when --scale < 1
    timer = GpuTimer(ctx, lag=3)  # what the loop would issue (it does not on llvmpipe)
    modes = ["1", "2"] + (["2q"] if a.timer_queries else [])
    for size in a.size.split(","):
        w, h = (int(v) for v in size.lower().split("x"))
        target = OffscreenTarget(ctx, (w, h))

        def batch(mode: str, n: int, target=target, w=w, h=h) -> float:
            ctx.finish()
            t0 = time.perf_counter()
            for i in range(n):
                if mode == "2q":
                    timer.begin()
                scaled.render(r, target.fbo, (0, 0, w, h), cam, inputs, i * 0.01, a.scale, a.level)
                if mode == "2q":
                    timer.end()
                fences[int(mode[0])].end_frame()
            fences[int(mode[0])].drain()
            ctx.finish()
            return (time.perf_counter() - t0) * 1000 / n

        batch("1", 10)
        ms: dict[str, list[float]] = {m: [] for m in modes}
        for rnd in range(a.rounds):
            for m in modes if rnd % 2 == 0 else modes[::-1]:
                ms[m].append(batch(m, a.frames))
        level = f" at scale {a.scale:g}, level {a.level}" if a.scale < 1 else ""
        print(f"{a.camera} {w}x{h}{level} {a.time}, {a.rounds} rounds x {a.frames} frames:")
        one = (min(ms["1"]), statistics.median(ms["1"]))
        for m, v in ms.items():
            lo, med = min(v), statistics.median(v)
            label = "2 in flight + timer queries" if m == "2q" else f"{m} in flight"
            print(
                f"  {label}: min {lo:.2f}, median {med:.2f} ms; "
                f"ratio to 1: {lo / one[0]:.3f} / {med / one[1]:.3f}"
            )
        target.release()
    timer.release()
    scaled.release()
    r.release()
    handle.release()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", default="640x360")
    ap.add_argument("--rounds", type=int, default=4)
    ap.add_argument("--frames", type=int, default=1000)
    ap.add_argument("--policy", default="report", choices=("report", "adapt", "strict"))
    ap.add_argument("--camera", default="tower_cab")
    ap.add_argument("--no-pace", action="store_true")
    ap.add_argument("--modes", default="1,2")
    ap.add_argument(
        "--in-process",
        action="store_true",
        help="the renderer alone, interleaved in one process (--size may list several; "
        "--frames per batch, default 60 then)",
    )
    ap.add_argument("--time", default="12:00", help="--in-process: local time")
    ap.add_argument("--scale", type=float, default=1.0, help="--in-process: render scale")
    ap.add_argument("--level", type=int, default=0, help="--in-process: adapt detail level")
    ap.add_argument(
        "--timer-queries",
        action="store_true",
        help="--in-process: also two in flight with a GL timer query around each frame",
    )
    a = ap.parse_args(argv)
    if a.in_process:
        if a.frames == 1000:
            a.frames = 60
        in_process(a)
        return 0
    modes = [int(m) for m in a.modes.split(",")]
    runs: dict[int, list[dict]] = {m: [] for m in modes}
    pace = "unpaced" if a.no_pace else "paced"
    print(f"{a.camera} {a.size}, policy {a.policy}, {pace}, {a.frames} frames a run")
    with tempfile.TemporaryDirectory() as tmp:
        for rnd in range(a.rounds):
            order = modes if rnd % 2 == 0 else modes[::-1]
            print(f"round {rnd + 1}")
            for m in order:
                r = one_run(m, a, Path(tmp) / f"r{m}.json")
                runs[m].append(r)
                print(line(m, r))
    print("median over the runs:")
    for m, rs in runs.items():
        med = {k: statistics.median(r[k] for r in rs) for k in KEYS}
        print(
            f"  {m} in flight: p50 {med['p50_ms']:.2f}  p95 {med['p95_ms']:.2f}  "
            f"p99 {med['p99_ms']:.2f} ms  {med['fps_mean']:.1f} fps  "
            f"overruns {100 * med['overrun_ratio']:.1f} %"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
