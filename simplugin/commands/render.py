"""``simplugin render``: one frame, offscreen, deterministic, to a PNG."""

from __future__ import annotations

import argparse
import sys

from .. import cliargs
from ..clioutput import add_json_flag, emit


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "render",
        help="render one frame offscreen to a PNG",
        description="Render one frame offscreen (EGL), deterministically. Times are the airport's local clock time.",
    )
    p.add_argument("--time", required=True, type=cliargs.time_of_day, help="local time HH:MM[:SS]")
    p.add_argument(
        "--date",
        type=cliargs.calendar_date,
        help="local date YYYY-MM-DD (default: simplugin.sun.DEFAULT_DATE)",
    )
    p.add_argument(
        "--weather", type=cliargs.weather, default="clear", help="clear|overcast|rain|snow|fog"
    )
    p.add_argument(
        "--visibility",
        type=cliargs.visibility,
        help="visibility in metres (default: typical for the weather)",
    )
    p.add_argument(
        "--size", type=cliargs.size, default=(1280, 720), help="WIDTHxHEIGHT (default 1280x720)"
    )
    p.add_argument("--camera", help="camera name (default: the scene's first)")
    p.add_argument(
        "--scene",
        help="glTF/.glb scene, or 'test' for the built-in test scene (default: the airport)",
    )
    p.add_argument(
        "--keyframes",
        default="sun",
        choices=("sun", "paper"),
        help="Eq. 6 keyframes from the sun or the paper's clock times",
    )
    p.add_argument(
        "--ambient", help="ambient texture PNG from bake-ambient (default: the committed bake)"
    )
    p.add_argument(
        "--msaa", type=int, default=4, choices=(0, 2, 4, 8), help="multisampling (default 4)"
    )
    p.add_argument("-o", "--output", required=True, type=cliargs.writable_output, help="output PNG")
    p.add_argument("--force", action="store_true", help="replace a symbolic link at --output")
    add_json_flag(p, "what was rendered")
    p.set_defaults(func=run)


def run(args) -> int:
    from ..ambient import AmbientTable
    from ..outputs import check_file, save_image
    from ..render.offscreen import default_date, render_image
    from ..scene import load_scene_named
    from ..state import typical_weather
    from ..timeofday import format_hhmmss, to_utc

    check_file(args.output, "--output", force=args.force)  # before the scene and the render
    scene = load_scene_named(args.scene)
    try:
        scene.camera(args.camera)
    except ValueError as exc:
        print(f"simplugin render: error: {exc}", file=sys.stderr)
        return 2
    ambient = AmbientTable.load(args.ambient) if args.ambient else None
    day = args.date or default_date()
    utc = to_utc(day, args.time, scene.airport.timezone)
    img = render_image(
        scene,
        utc,
        typical_weather(args.weather, args.visibility),
        args.size,
        args.camera,
        keyframes=args.keyframes,
        ambient=ambient,
        samples=args.msaa,
    )
    save_image(args.output, img, "PNG", force=args.force)
    emit(
        args,
        {
            "output": str(args.output),
            "size": list(args.size),
            "icao": scene.airport.icao,
            "date": day,
            "local_time": format_hhmmss(args.time),
            "local_seconds": args.time,
            "utc": utc,
            "weather": args.weather,
            "visibility_m": args.visibility,
            "camera": args.camera,
        },
        f"{args.output}: {args.size[0]}x{args.size[1]}, {scene.airport.icao} {day} "
        f"{format_hhmmss(args.time)} local ({utc:%H:%M:%S} UTC), {args.weather}",
    )
    return 0
