"""``simplugin run``: the rig process. Renders the airport at the host's time and weather,
holds (or reports on) the frame budget, and sends its status back to the host."""

from __future__ import annotations

import argparse

from .. import cliargs
from ..clioutput import add_json_flag, print_json

POLICIES = ("report", "adapt", "strict")


def add_common(p: argparse.ArgumentParser) -> None:
    """Flags shared by ``run`` and ``demo`` (each overrides the settings file)."""
    p.add_argument("--config", metavar="TOML", help="settings file (see docs/rig.example.toml)")
    p.add_argument("--scene", help="glTF/.glb scene, or 'test' (default: the committed airport)")
    p.add_argument("--camera", help="camera name (default: the scene's first)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--window", action="store_true", help="render into a glfw window")
    g.add_argument(
        "--offscreen", action="store_true", help="render offscreen (EGL), no window needed"
    )
    p.add_argument("--size", type=cliargs.size, help="WIDTHxHEIGHT (default 1280x720)")
    p.add_argument("--fps", type=_fps, help="target frame rate (default 100: a 10 ms budget)")
    p.add_argument("--budget-policy", choices=POLICIES, help="report | adapt | strict")
    p.add_argument("--min-scale", type=_scale, help="adapt: lowest render scale (default 0.5)")
    p.add_argument(
        "--strict-frames",
        type=_positive_int,
        help="strict: consecutive overruns that stop the run (default 5)",
    )
    p.add_argument("--no-pace", action="store_true", help="free-running (no sleep to deadline)")
    p.add_argument("--vsync", action="store_true", help="wait for vertical sync (window)")
    p.add_argument(
        "--frames-in-flight",
        type=int,
        choices=(1, 2, 3),
        help="offscreen: 2 (default) overlaps each frame's rasterization with the next "
        "frame's draw calls, one frame more latency; 3 two frames more; 1 waits for every "
        "frame",
    )
    p.add_argument(
        "--no-static-layer",
        action="store_true",
        help="draw all of every frame (default: a still view copies the airport and the sky "
        "it drew once, and draws only the traffic)",
    )
    p.add_argument("--frames", type=_positive_int, help="stop after N frames")
    p.add_argument(
        "--report", type=cliargs.writable_output, metavar="JSON", help="budget report (JSON)"
    )
    p.add_argument(
        "--frame-log", type=cliargs.writable_output, metavar="CSV", help="per-frame log (CSV)"
    )
    p.add_argument(
        "--plot", type=cliargs.writable_output, metavar="PNG", help="frame-time plot (PNG)"
    )
    add_json_flag(p, "the budget report")


def add_record(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--record",
        type=cliargs.writable_output,
        metavar="FILE",
        help="also write the bus input to FILE, for replay://FILE: a python-can log for CAN "
        "(.asc, .blf, .log... by suffix), the raw NMEA lines for serial:// and stdin",
    )


def common_overrides(args) -> dict:
    mode = "window" if args.window else "offscreen" if args.offscreen else None
    return {
        "scene.path": args.scene,
        "scene.camera": args.camera,
        "display.mode": mode,
        "display.size": args.size,
        "display.vsync": True if args.vsync else None,
        "display.frames_in_flight": args.frames_in_flight,
        "display.static_layer": False if args.no_static_layer else None,
        "budget.fps": args.fps,
        "budget.policy": args.budget_policy,
        "budget.min_scale": args.min_scale,
        "budget.strict_consecutive": args.strict_frames,
        "budget.pace": False if args.no_pace else None,
        "report.json": args.report,
        "report.csv": args.frame_log,
        "report.plot": args.plot,
    }


_fps = cliargs.ranged("fps", 1.0, 1000.0)
_scale = cliargs.ranged("scale", 0.05, 1.0)
_positive_int = cliargs.ranged("count", 1, float("inf"), integer=True)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "run",
        help="the rig process: render at the host's time and weather, hold the frame budget",
        description="Run the image generator for a rig: time and weather from --source, the "
        "frame budget monitored (and enforced with --budget-policy adapt|strict), status sent "
        "back to the host. Flags override the --config file.",
    )
    p.add_argument(
        "--source",
        metavar="URL",
        help="time source: none, can://virtual/ch, slcan://PORT, serial://PORT, replay://FILE, "
        "stdin (or -: NMEA lines on standard input)",
    )
    add_record(p)
    add_common(p)
    p.add_argument("--hud", action="store_true", help="draw the HUD (time, weather, budget)")
    g = p.add_argument_group("eyepoint and channel (multi-channel rigs)")
    g.add_argument("--eyepoint", choices=("fixed", "host", "host+offset"), help="[scene] eyepoint")
    g.add_argument("--channel-heading", type=float, metavar="DEG", help="[channel] heading_deg")
    g.add_argument("--channel-pitch", type=float, metavar="DEG", help="[channel] pitch_deg")
    g.add_argument("--hfov", type=float, metavar="DEG", help="[channel] hfov_deg")
    g.add_argument("--vfov", type=float, metavar="DEG", help="[channel] vfov_deg")
    g.add_argument(
        "--frustum",
        type=_frustum,
        metavar="L,R,B,T",
        help="[channel] frustum_deg: off-axis edge angles, e.g. --frustum=-30,30,-10,20",
    )
    g.add_argument(
        "--capture-at",
        type=_utc_time,
        metavar="HH:MM:SS",
        help="save the first frame whose simulated UTC time reaches this (with --capture)",
    )
    g.add_argument(
        "--capture",
        type=cliargs.writable_output,
        metavar="PNG",
        help="where --capture-at saves its frame",
    )
    g.add_argument(
        "--duration", type=float, metavar="S", help="stop after this many (real) seconds"
    )
    g.add_argument(
        "--sync-log",
        type=cliargs.writable_output,
        metavar="CSV",
        help="per-frame frame counter, wall time (Unix) and simulated UTC, to compare channels",
    )
    p.add_argument(
        "--status-every",
        type=cliargs.ranged("status interval", 0.0, 86400.0, "s"),
        default=10.0,
        metavar="S",
        help="a status line on stderr every S seconds while running (10; 0: none)",
    )
    p.set_defaults(func=run)


def _frustum(text: str) -> tuple[float, ...]:
    try:
        values = tuple(float(x) for x in text.split(","))
    except ValueError:
        values = ()
    if len(values) != 4:
        raise argparse.ArgumentTypeError("must be four angles LEFT,RIGHT,BOTTOM,TOP in degrees")
    return values


def _utc_time(text: str) -> float:
    from ..timeofday import parse_hhmm

    try:
        return parse_hhmm(text)
    except (ValueError, AttributeError):
        raise argparse.ArgumentTypeError("must be a UTC time HH:MM[:SS]") from None


def start_status_line(loop, every_s: float):
    """A daemon thread printing frames, fps and render scale to stderr every ``every_s``
    (it only reads plain numbers the frame loop updates; it never calls into the loop)."""
    import sys
    import threading
    import time

    stop = threading.Event()

    def work():
        last_frames, last_t = 0, time.perf_counter()
        while not stop.wait(every_s):
            mon = getattr(loop, "monitor", None)
            if mon is None:
                continue
            now, frames = time.perf_counter(), mon.frames
            fps = (frames - last_frames) / max(now - last_t, 1e-9)
            last_frames, last_t = frames, now
            stamp = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
            print(
                f"{stamp} run: {frames} frames, {fps:.1f} fps, render scale {mon.scale:.2f}",
                file=sys.stderr,
                flush=True,
            )

    threading.Thread(target=work, name="simplugin-status", daemon=True).start()
    return stop


def say_for(args):
    """Where the loop's messages go: stdout, or stderr under ``--json`` (stdout is JSON)."""
    import sys

    if getattr(args, "json", False):
        return lambda text: print(text, file=sys.stderr, flush=True)
    return print


def summary_line(rep: dict) -> str:
    sc = rep["render_scale"]
    p95 = rep["p95_ms"]
    return (
        f"{rep['frames']} frames (+{rep['warmup_frames']} warm-up) at "
        f"{rep['size'][0]}x{rep['size'][1]} {rep['mode']}: budget {rep['budget_ms']:.1f} ms "
        f"({rep['target_fps']:g} fps) {'held' if rep['budget_held_p95'] else 'NOT held'} at p95: "
        f"p50 {_ms(rep['p50_ms'])}, p95 {_ms(p95)}, p99 {_ms(rep['p99_ms'])}, max "
        f"{_ms(rep['max_ms'])}; overruns {rep['overruns']} ({100 * rep['overrun_ratio']:.1f} %), "
        f"longest streak {rep['longest_streak']}; {rep['fps_mean']:.1f} fps; render scale "
        f"min {sc['min']:.2f} mean {sc['mean']:.2f} ({rep['policy']['name']})"
        + _detail_text(rep.get("detail_level"))
        + _settled_text(rep.get("settled"))
        + _layer_text(rep.get("static_layer"))
    )


def _settled_text(st: dict | None) -> str:
    """The adapt policy's frames once it first held still (its descent left out)."""
    if not st:
        return ""
    return (
        f"; settled from frame {st['from_frame']}: p50 {_ms(st['p50_ms'])}, p95 "
        f"{_ms(st['p95_ms'])}, p99 {_ms(st['p99_ms'])}, overruns {100 * st['overrun_ratio']:.1f} %"
    )


def _layer_text(counts: dict | None) -> str:
    """The static layer's frames (simplugin.render.staticlayer), when it is on."""
    if not counts:
        return ""
    return (
        f"; static layer copied {counts['copied']}, copied with a refresh part "
        f"{counts.get('refresh', 0)}, drawn {counts['drawn']}, relit {counts.get('relit', 0)}, "
        f"without {counts['direct']} frames"
    )


def _detail_text(dl: dict | None) -> str:
    """The adapt ladder's detail levels in the summary, when any frame left full detail."""
    if not dl or dl.get("max", 0) == 0:
        return ""
    frames = ", ".join(f"{k}: {v}" for k, v in dl["frames"].items())
    return f"; detail level max {dl['max']}, final {dl['final']} (frames per level {frames})"


def _ms(v) -> str:
    return "-" if v is None else f"{v:.2f} ms"


def check_report_outputs(settings, new_folder=None) -> None:
    """Every [report] path (flags or settings file) checked before the run starts; paths
    directly in ``new_folder`` (a folder the command will create) only need to be free."""
    from pathlib import Path

    from ..outputs import check_file

    r = settings.report
    if r.plot:
        from ..extras import need

        need("matplotlib", "the frame-time plot ([report] plot, --plot)")
    for key, path in (("json", r.json), ("csv", r.csv), ("plot", r.plot)):
        if not path:
            continue
        if new_folder is not None and not new_folder.exists():
            if Path(path).absolute().parent == new_folder.absolute():
                continue
        check_file(path, f"[report] {key}")


def run(args) -> int:
    from ..frameloop import FrameLoop, LoopOptions
    from ..settings import load_settings

    overrides = common_overrides(args)
    overrides["source.url"] = args.source
    overrides.update(
        {
            "scene.eyepoint": args.eyepoint,
            "channel.heading_deg": args.channel_heading,
            "channel.pitch_deg": args.channel_pitch,
            "channel.hfov_deg": args.hfov,
            "channel.vfov_deg": args.vfov,
            "channel.frustum_deg": list(args.frustum) if args.frustum else None,
        }
    )
    settings = load_settings(args.config, overrides)
    check_report_outputs(settings)
    options = LoopOptions(
        frames=args.frames,
        hud=args.hud,
        capture_at_s=args.capture_at,
        capture_at_path=args.capture,
        sync_log=args.sync_log,
        stop_after_s=args.duration,
    )
    source = None
    if args.record:  # opened here to record it; otherwise the loop opens its own
        from ..simulation import open_time_source

        source = open_time_source(settings, record=args.record)
    try:
        loop = FrameLoop(settings, options, source=source, say=say_for(args))
        status = start_status_line(loop, args.status_every) if args.status_every > 0 else None
        try:
            rep = loop.run()
        finally:
            if status is not None:
                status.set()
    finally:
        if source is not None:
            source.close()
    if args.json:
        print_json({**rep, "report_path": settings.report.json})
        return 0
    print(summary_line(rep))
    if settings.report.json:
        print(f"report: {settings.report.json}")
    return 0
