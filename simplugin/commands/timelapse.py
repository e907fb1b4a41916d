"""``simplugin timelapse``: the airport through a day, rendered offscreen to a GIF or MP4."""

from __future__ import annotations

import argparse
import re
import sys
from datetime import timedelta
from pathlib import Path
from typing import TYPE_CHECKING

from .. import cliargs
from ..clioutput import add_json_flag, emit
from ..timeofday import SECONDS_PER_DAY, format_hhmm

if TYPE_CHECKING:
    pass

_STEP = re.compile(r"^\s*(\d+(?:\.\d+)?)\s*(s|sec|m|min|h)?\s*$")


def step_seconds(text: str) -> float:
    """``5min``, ``30s``, ``1h``, ``90`` (seconds) -> seconds."""
    m = _STEP.match(text.lower())
    if not m:
        raise argparse.ArgumentTypeError(f"invalid step {text!r}: e.g. 5min, 30s, 1h")
    value = (
        float(m.group(1)) * {None: 1, "s": 1, "sec": 1, "m": 60, "min": 60, "h": 3600}[m.group(2)]
    )
    if not 1.0 <= value <= SECONDS_PER_DAY:
        raise argparse.ArgumentTypeError(f"invalid step {text!r}: 1 s to 24 h")
    return value


def clock_time(text: str) -> float:
    """Local ``HH:MM[:SS]`` or ``24:00`` (the end of the day) -> seconds since midnight."""
    if text.strip() in ("24:00", "24:00:00"):
        return SECONDS_PER_DAY
    return cliargs.time_of_day(text)


def output_path(text: str) -> str:
    path = cliargs.writable_output(text)
    if Path(path).suffix.lower() not in (".gif", ".mp4"):
        raise argparse.ArgumentTypeError(f"output {text!r}: must end in .gif or .mp4")
    return path


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "timelapse",
        help="render a day (or part of one) offscreen into a GIF or MP4",
        description="Render frames from --from to --to (local clock time at the airport, "
        "--to exclusive) every --step, offscreen, into an animated GIF or an MP4.",
    )
    p.add_argument("--from", dest="start", type=clock_time, default=0.0, help="HH:MM (00:00)")
    p.add_argument(
        "--to", dest="end", type=clock_time, default=SECONDS_PER_DAY, help="HH:MM (24:00)"
    )
    p.add_argument("--step", type=step_seconds, default=300.0, help="5min, 30s, 1h (5min)")
    p.add_argument("--date", type=cliargs.calendar_date, help="local date (default DEFAULT_DATE)")
    p.add_argument(
        "--weather",
        default="clear",
        choices=("clear", "overcast", "rain", "snow", "fog", "cycle"),
        help="fixed weather, or 'cycle' for the host emulator's scripted day",
    )
    p.add_argument("--size", type=cliargs.size, default=(480, 270), help="WxH (480x270)")
    p.add_argument("--camera", help="camera name (default: the scene's first)")
    p.add_argument("--scene", help="scene (default: the committed airport; 'test' = built-in)")
    p.add_argument("--keyframes", choices=("sun", "paper"), default="sun")
    p.add_argument("--msaa", type=int, default=4, choices=(0, 2, 4, 8), help="multisampling (4)")
    p.add_argument("--fps", type=float, default=12.0, help="playback frames per second (12)")
    p.add_argument("--no-label", action="store_true", help="no time/weather label on frames")
    p.add_argument("-o", "--output", required=True, type=output_path, help="day.gif or day.mp4")
    p.add_argument("--force", action="store_true", help="replace a symbolic link at --output")
    add_json_flag(p, "what was written")
    p.set_defaults(func=run)


def label(img, text: str):
    """Burn a one-line label into the bottom-left corner of an (H, W, 3) uint8 image."""
    import numpy as np
    from PIL import Image, ImageDraw

    from ..hud import _font

    h = img.shape[0]
    font = _font(max(10, h // 22))
    im = Image.fromarray(img)
    draw = ImageDraw.Draw(im, "RGBA")
    x0, y0, x1, y1 = draw.textbbox((0, 0), text, font=font)
    pad = max(3, h // 90)
    box = (0, h - (y1 + 2 * pad), x1 + 2 * pad, h)
    draw.rectangle(box, fill=(0, 0, 0, 150))
    draw.text((pad, h - y1 - pad), text, font=font, fill=(255, 255, 255, 255))
    return np.asarray(im)


def _bad_args(args) -> str | None:
    """The first problem with the arguments, or None."""
    if not args.end > args.start:
        return "--to must be after --from"
    if not 0.5 <= args.fps <= 60:
        return "--fps must be 0.5 to 60"
    if args.output.lower().endswith(".mp4"):
        try:
            import imageio_ffmpeg  # noqa: F401
        except ImportError:
            return (
                "MP4 needs the imageio-ffmpeg package "
                "(pip install imageio imageio-ffmpeg); or write a .gif"
            )
    return None


def _weather_at(name: str):
    """sod -> Weather: the emulator's day cycle, or one fixed weather."""
    from ..state import typical_weather

    if name == "cycle":
        from bus_adapters.emulator import weather_cycle

        return lambda sod: weather_cycle(sod).weather
    fixed = typical_weather(name)
    return lambda sod: fixed


def _render_frames(args, scene, camera, day):
    """Yield the frames one at a time (never the whole film in memory)."""
    from ..clioutput import progress
    from ..frame import FrameComposer
    from ..render.context import create_egl
    from ..render.offscreen import OffscreenTarget
    from ..render.renderer import Renderer
    from ..signals import check_stop
    from ..timeofday import sim_seconds, to_utc

    tz = scene.airport.timezone
    times = []
    t = args.start
    while t < args.end - 1e-9:
        times.append(t)
        t += args.step
    weather_at = _weather_at(args.weather)
    handle = create_egl()
    try:
        ctx = handle.ctx
        composer = FrameComposer(scene.airport, None, keyframes=args.keyframes, fade_s=0.0)
        target = OffscreenTarget(ctx, args.size, samples=args.msaa)
        renderer = None
        for i, sod in enumerate(progress(times, len(times), "timelapse", "frame")):
            check_stop()  # a stop signal whose KeyboardInterrupt was lost (simplugin.signals)
            # 24:00 and beyond belong to the next day
            d = day + timedelta(days=int(sod // SECONDS_PER_DAY))
            utc = to_utc(d, sod % SECONDS_PER_DAY, tz)
            w = weather_at(sod % SECONDS_PER_DAY)
            inputs = composer.inputs(utc, w, wall=float(i))
            if renderer is None:
                renderer = Renderer(ctx, scene)
            renderer.render(target.fbo, camera, (0, 0, *args.size), inputs, sim_seconds(utc))
            img = target.read()
            if not args.no_label:
                img = label(
                    img,
                    f"{scene.airport.icao} {d} {format_hhmm(round(sod))} local  {w.condition}",
                )
            yield img
        err = ctx.error
        if err != "GL_NO_ERROR":
            raise RuntimeError(f"OpenGL error during the timelapse: {err}")
        target.release()
        if renderer is not None:
            renderer.release()
    finally:
        handle.release()


def _write(args, frames, path) -> int:
    """Stream ``frames`` (an iterator: one frame in memory at a time for MP4; GIF keeps its
    frames quantised, 1 byte a pixel, as Pillow's GIF writer needs them) to ``path``."""
    n = 0
    if args.output.lower().endswith(".mp4"):
        import imageio_ffmpeg
        import numpy as np

        writer = None
        try:
            for f in frames:
                # H.264 needs even sides: drop an odd last row/column rather than rescale
                h2, w2 = f.shape[0] // 2 * 2, f.shape[1] // 2 * 2
                if writer is None:
                    writer = imageio_ffmpeg.write_frames(
                        str(path), (w2, h2), fps=args.fps, codec="libx264", macro_block_size=2
                    )
                    writer.send(None)
                writer.send(np.ascontiguousarray(f[:h2, :w2, :3]))
                n += 1
        finally:
            if writer is not None:
                writer.close()
        return n
    from PIL import Image

    ims = []
    for f in frames:
        ims.append(Image.fromarray(f).quantize(colors=255, method=Image.Quantize.MEDIANCUT))
        n += 1
    ims[0].save(
        path,
        format="GIF",
        save_all=True,
        append_images=ims[1:],
        duration=round(1000.0 / args.fps),
        loop=0,
        optimize=True,
        disposal=1,
    )
    return n


def run(args) -> int:
    problem = _bad_args(args)
    if problem is not None:
        print(f"simplugin timelapse: error: {problem}", file=sys.stderr)
        return 2
    from ..outputs import check_file, temp_path
    from ..render.offscreen import default_date
    from ..scene import load_scene_named
    from ..settings import Settings

    check_file(args.output, "--output", force=args.force)  # before any frame is rendered

    settings = Settings().override({"scene.path": args.scene, "scene.camera": args.camera})
    scene = load_scene_named(settings.scene.path)
    try:
        camera = scene.camera(args.camera)
    except ValueError as exc:
        print(f"simplugin timelapse: error: {exc}", file=sys.stderr)
        return 2
    day = args.date or default_date()
    with temp_path(args.output, force=args.force, what="--output") as tmp:
        n = _write(args, _render_frames(args, scene, camera, day), tmp)
    size = Path(args.output).stat().st_size
    emit(
        args,
        {
            "output": str(args.output),
            "frames": n,
            "size": list(args.size),
            "icao": scene.airport.icao,
            "date": day,
            "step_s": args.step,
            "bytes": size,
        },
        f"{args.output}: {n} frames {args.size[0]}x{args.size[1]}, "
        f"{scene.airport.icao} {day}, every {args.step:g} s, {size / 1024:.0f} KiB",
    )
    return 0
