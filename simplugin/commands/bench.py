"""``simplugin bench``: the rendering benchmark against the rasterizer's floor."""

from __future__ import annotations

import argparse
import json
import sys

from .. import cliargs
from ..clioutput import add_json_flag, print_json


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "bench",
        help="benchmark the full pipeline against the flat-shaded floor",
        description="Render the airport offscreen for each camera x size x time x weather and "
        "compare with the same triangles drawn flat in one call (the floor).",
    )
    p.add_argument("--scene", help="scene (default: the committed airport; 'test' = built-in)")
    p.add_argument("--cameras", default="tower_cab,overview", help="comma-separated camera names")
    p.add_argument("--sizes", default="640x360,1280x720,1920x1080", help="comma-separated WxH")
    p.add_argument(
        "--times", default="05:00,06:20,12:00,19:30,22:30", help="comma-separated local HH:MM"
    )
    p.add_argument("--weathers", default="clear,fog", help="comma-separated weathers")
    p.add_argument("--frames", type=int, default=20, help="measured frames per case (default 20)")
    p.add_argument(
        "--no-cull", action="store_true", help="disable frustum culling (for comparison)"
    )
    p.add_argument("--no-lod", action="store_true", help="disable the level of detail")
    p.add_argument("--no-front-to-back", action="store_true", help="draw cells in buffer order")
    p.add_argument(
        "--quality", default="auto", choices=("auto", "high", "fast"), help="texture filtering"
    )
    p.add_argument(
        "--baseline",
        action="store_true",
        help="every optimisation off: no culling, no LOD, buffer order, high quality filtering",
    )
    p.add_argument(
        "--ab",
        nargs=argparse.REMAINDER,
        metavar="VARIANT",
        help="instead: interleaved A/B of renderer variants in one process (min, median, CPU "
        "per frame; presets base, floor, nospec, no_fog, fast_encode, ...; see "
        "simplugin/perf_ab.py); the options after --ab are the A/B's own (--size, --rounds, "
        "--diff PNG, ...)",
    )
    add_json_flag(p, "the full result")
    p.add_argument("-o", "--output", type=cliargs.writable_output, help="also write the JSON here")
    p.set_defaults(func=run)


def run(args) -> int:
    if args.ab is not None:
        from ..perf_ab import main as ab_main

        return ab_main(args.ab or ["--help"])
    from ..perf import run_bench, table
    from ..render.context import create_egl
    from ..scene import load_scene_named

    try:
        sizes = [cliargs.size(s) for s in args.sizes.split(",")]
        weathers = [cliargs.weather(w) for w in args.weathers.split(",")]
        for t in args.times.split(","):
            cliargs.time_of_day(t)
    except argparse.ArgumentTypeError as exc:
        print(f"simplugin bench: error: {exc}", file=sys.stderr)
        return 2
    if args.frames < 1:
        print("simplugin bench: error: --frames must be at least 1", file=sys.stderr)
        return 2
    scene = load_scene_named(args.scene)
    cams = args.cameras.split(",")
    for c in cams:
        try:
            scene.camera(c)
        except ValueError as exc:
            print(f"simplugin bench: error: {exc}", file=sys.stderr)
            return 2
    handle = create_egl()

    def progress(c):
        print(
            f"  {c['camera']:>16} {c['size']:>9} {c['time']} {c['weather']:<8} "
            f"{c['median_ms']:7.2f} ms (floor {c['floor_median_ms']:.2f}, x{c['full_over_floor']:.2f}) "
            f"{c['draw_calls']} draws, {c['triangles_submitted']} tris, py {c['python_cpu_ms']:.3f} ms",
            file=sys.stderr,
        )

    result = run_bench(
        scene,
        handle.ctx,
        cameras=cams,
        sizes=sizes,
        times=args.times.split(","),
        weathers=weathers,
        frames=args.frames,
        cull=not (args.no_cull or args.baseline),
        lod=not (args.no_lod or args.baseline),
        front_to_back=not (args.no_front_to_back or args.baseline),
        quality="high" if args.baseline else args.quality,
        progress=progress,
    )
    if args.output:  # temp file beside it, renamed over it; devices and FIFOs refused
        from ..outputs import write_text

        write_text(args.output, json.dumps(result, indent=2) + "\n", what="--output")
    if args.json:
        print_json(result)
    else:
        print(f"machine: {result['machine']['renderer']}, {result['machine']['cpus']} CPUs")
        print(f"scene: {result['scene']}, {result['triangles_in_scene']} triangles")
        print(table(result))
    handle.release()
    return 0
