"""Where the demo's frame goes: the demo run with one stage of the frame left out at a time.

    python bench/bench_demo_stages.py [--rounds 2] [--frames 1200] [--stages all]
                                      [-- EXTRA DEMO ARGS]

Runs ``simplugin demo --offscreen --frames N --no-hud`` in a child process per stage and
round (the stages alternate, so that drift on this machine hits all alike), with one stage
replaced by nothing: ``lights`` (the light points), ``sky`` (the sky's pass), ``movers``
(the traffic), ``upscale`` (the scaled frame's copy to the output), ``relight`` (the
layer's relight pass), ``hud`` (the HUD on: the others run without it); ``none`` leaves
nothing out. Prints per stage the medians of p50 / p95 / p99 and the process's CPU per
frame (every thread, start-up included: compare the rows, not the figure alone). A stage
left out also changes what the adapt policy chooses, so the rows are a guide, not a sum.
"""

from __future__ import annotations

import argparse
import json
import resource
import statistics
import subprocess
import sys
import tempfile

STAGES = ("none", "lights", "sky", "movers", "upscale", "relight", "hud")

# the child: the stage named in argv[1] replaced by nothing, then the CLI
CHILD = """
import sys
what = sys.argv.pop(1)
if what == "lights":
    from simplugin.render import lights
    lights.LightPoints.draw = lambda self, *a, **k: 0
elif what == "sky":
    from simplugin.render import renderer
    renderer.Renderer._draw_sky = lambda self, *a, **k: None
elif what == "movers":
    from simplugin.render import renderer
    draw = renderer.Renderer._draw_instanced
    renderer.Renderer._draw_instanced = lambda self, *a, **k: draw(self, *a, **{**k, "movers": False})
elif what == "upscale":
    from simplugin.render import offscreen
    offscreen.ScaledRender._upscale = lambda self, *a, **k: None
elif what == "relight":
    from simplugin.render import relight
    relight.Relight._pass = lambda self, *a, **k: None
from simplugin.cli import main
sys.exit(main(sys.argv[1:]))
"""


def one(stage: str, frames: int, extra: list[str]) -> tuple[float, ...]:
    with tempfile.TemporaryDirectory() as tmp:
        rep = f"{tmp}/r.json"
        args = ["demo", "--offscreen", "--frames", str(frames), "--out", tmp, "--report", rep]
        if stage != "hud":
            args.append("--no-hud")
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        subprocess.run(
            [sys.executable, "-c", CHILD, stage, *args, *extra],
            check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        )  # fmt: skip
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        d = json.loads(open(rep).read())
    cpu = after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime
    return d["p50_ms"], d["p95_ms"], d["p99_ms"], 1000.0 * cpu / d["frames_total"]


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    extra = argv[argv.index("--") + 1 :] if "--" in argv else []
    argv = argv[: argv.index("--")] if "--" in argv else argv
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--frames", type=int, default=1200)
    ap.add_argument("--stages", default="all", help="comma-separated, of " + ",".join(STAGES))
    a = ap.parse_args(argv)
    stages = list(STAGES) if a.stages == "all" else a.stages.split(",")
    unknown = sorted(set(stages) - set(STAGES))
    if unknown:
        ap.error(f"unknown stage {unknown[0]!r}; one of {', '.join(STAGES)}")
    rows: dict[str, list[tuple[float, ...]]] = {s: [] for s in stages}
    for rnd in range(a.rounds):
        for stage in stages if rnd % 2 == 0 else stages[::-1]:
            rows[stage].append(one(stage, a.frames, extra))
    print(f"{'left out':10s} {'p50 ms':>8s} {'p95 ms':>8s} {'p99 ms':>8s} {'CPU/frame ms':>13s}")
    for stage, rs in rows.items():
        m = [statistics.median(c) for c in zip(*rs, strict=True)]
        label = "(with HUD)" if stage == "hud" else stage
        print(f"{label:10s} {m[0]:8.2f} {m[1]:8.2f} {m[2]:8.2f} {m[3]:13.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
