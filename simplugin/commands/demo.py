"""``simplugin demo``: the airport through a simulated day, driven by an emulated host.

A host emulator on an in-process virtual CAN bus sends the clock (a day in about two minutes
by default) and a scripted weather day; the renderer receives it exactly as a rig would.
In a window: a HUD, keys and mouse. Without a display (or with ``--offscreen``) it renders
offscreen, says so, and writes the report and a few frames as PNG.
"""

from __future__ import annotations

import argparse
import itertools
import os
import time

from .. import cliargs
from ..clioutput import print_json
from .run import add_common, check_report_outputs, common_overrides, say_for, summary_line

_channels = itertools.count()


def demo_weather(condition: str):
    """What the demo's host says for a fixed --weather or the w key."""
    from ..state import typical_weather

    return typical_weather(condition)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "demo",
        help="the airport through a simulated day (host emulator, HUD, keys)",
        description="Run the renderer against an emulated simulator host on an in-process "
        "virtual CAN bus: a full day in about two minutes with weather changes. Keys: space "
        "pause, +/- rate, 1-5 the paper's times (05:00 06:20 12:00 19:30 22:30), w weather, "
        "c camera, r reset view, s screenshot, h HUD, q/Esc quit; drag to orbit, scroll to zoom.",
    )
    add_common(p)
    p.add_argument(
        "--speed",
        type=_speed,
        default=720.0,
        help="simulated seconds per real second (default 720: a day in 2 minutes)",
    )
    p.add_argument(
        "--start",
        type=cliargs.time_of_day,
        default=cliargs.time_of_day("04:00"),
        help="local start time HH:MM (default 04:00)",
    )
    p.add_argument("--date", type=cliargs.calendar_date, help="local date (default: DEFAULT_DATE)")
    p.add_argument(
        "--weather",
        default="cycle",
        choices=("cycle", "clear", "overcast", "rain", "snow", "fog"),
        help="the host's weather: a scripted day (cycle, default) or fixed",
    )
    p.add_argument(
        "--out",
        default="simplugin-demo",
        help="folder for screenshots and offscreen frames (default ./simplugin-demo)",
    )
    p.add_argument(
        "--screenshot-at",
        type=cliargs.ranged("frame", 0, float("inf"), integer=True),
        metavar="FRAME",
        help="save a screenshot of this frame (HUD included) as OUT/screenshot.png",
    )
    p.add_argument("--no-hud", action="store_true", help="no HUD")
    p.set_defaults(func=run)


_speed = cliargs.ranged("speed", 0.0, 100000.0)


class EmulatorControl:
    """The demo's keys, sent to the host emulator (the host owns the time and the weather)."""

    RATES = (1.0, 10.0, 60.0, 180.0, 360.0, 720.0, 1440.0, 3600.0)

    def __init__(self, emulator, loop):
        self.emu = emulator
        self.loop = loop
        self._before_pause = None

    def toggle_pause(self) -> None:
        if self.emu.speed > 0:
            self._before_pause = self.emu.speed
            self.emu.set_speed(0.0)
        else:
            self.emu.set_speed(self._before_pause or 720.0)

    def faster(self) -> None:
        s = self.emu.speed
        self.emu.set_speed(next((r for r in self.RATES if r > s), self.RATES[-1]))

    def slower(self) -> None:
        s = self.emu.speed
        self.emu.set_speed(next((r for r in reversed(self.RATES) if r < s), self.RATES[0]))

    def jump_local(self, hhmm: str) -> None:
        from ..timeofday import parse_hhmm, to_utc

        sim = self.emu.sim_time()
        local_day = self.loop.sim.local_time(sim).date()
        self.emu.jump_to(to_utc(local_day, parse_hhmm(hhmm), self.loop.airport.timezone))

    def cycle_weather(self) -> None:
        from bus_adapters.emulator import HostWeather

        from ..state import WEATHERS

        cur = self.emu.current_weather().weather.condition
        nxt = WEATHERS[(WEATHERS.index(cur) + 1) % len(WEATHERS)]
        self.emu.set_weather(HostWeather(weather=demo_weather(nxt)))


#: Where the demo's defaults differ from `simplugin run`'s (docs/budget.md).
DEMO_DEFAULTS = {"budget.policy": "adapt"}


def _demo_settings(args):
    """The settings of a demo run and whether it renders offscreen."""
    from ..render.context import has_display
    from ..settings import load_settings

    overrides = common_overrides(args)
    overrides.update(
        {
            "clock.time": float(args.start),  # seconds of day, a float to the clock
            "clock.date": args.date.isoformat() if args.date else None,
        }
    )
    # The demo holds its frame rate by default: the adapt policy (render scale, then the
    # detail ladder). `--budget-policy` or a rig file's [budget] policy choose otherwise.
    settings = load_settings(args.config, overrides, command_defaults=DEMO_DEFAULTS)
    offscreen = settings.display.mode == "offscreen" or (
        settings.display.mode == "auto" and not has_display()
    )
    return settings, offscreen


def _captures(args, offscreen: bool, stop_after: float | None):
    """(frame indices, simulated seconds) at which the demo saves a frame."""
    captures: tuple[int, ...] = ()
    capture_times: tuple[float, ...] = ()
    if offscreen and args.frames is not None:
        n = args.frames
        captures = tuple(
            sorted({max(0, n // 4), max(0, n // 2), max(0, 3 * n // 4), max(0, n - 1)})
        )
    elif offscreen and stop_after is not None:
        # a simulated day against the clock: however fast this machine renders, frames at
        # a quarter, half and three quarters of the run and one just before its end
        capture_times = tuple(f * stop_after for f in (0.25, 0.5, 0.75, 0.99))
    if args.screenshot_at is not None:
        captures = tuple(sorted(set(captures) | {args.screenshot_at}))
    return captures, capture_times


def run(args) -> int:
    from bus_adapters import open_source
    from bus_adapters.emulator import HostEmulator, HostWeather

    from ..frameloop import FrameLoop, LoopOptions
    from ..outputs import check_folder, make_folder
    from ..scene import load_scene_named
    from ..simulation import start_utc

    settings, offscreen = _demo_settings(args)
    out = check_folder(args.out, "--out")  # a file there fails now, not after the run
    stop_after = None
    if offscreen and args.frames is None:
        stop_after = 86400.0 / args.speed if args.speed > 0 else 10.0  # one simulated day
    if offscreen and settings.report.json is None:
        from ..extras import available

        # the plot only where matplotlib (the 'plots' extra) is installed: a plain
        # `pip install .` runs the demo all the same
        plot = str(out / "budget.png") if available("matplotlib") else None
        settings = settings.override({"report.json": str(out / "report.json"), "report.plot": plot})
    captures, capture_times = _captures(args, offscreen, stop_after)
    check_report_outputs(settings, new_folder=out)
    scene = load_scene_named(settings.scene.path)
    airport = settings.airport_for(scene.airport)
    make_folder(out, "--out")
    url = f"can://virtual/simplugin-demo-{os.getpid()}-{next(_channels)}"
    fixed = None if args.weather == "cycle" else HostWeather(weather=demo_weather(args.weather))
    emulator = HostEmulator(
        url,
        speed=args.speed,
        start=start_utc(settings, airport),
        weather=fixed,
        weather_cycle=args.weather == "cycle",
        time_hz=10.0,
    )
    source = open_source(url, status_interval_s=1.0)
    options = LoopOptions(
        frames=args.frames,
        hud=not args.no_hud,
        capture_frames=captures,
        capture_times_s=capture_times,
        capture_pattern="frame_{frame:05d}.png",
        screenshot_dir=str(out),
        stop_after_s=stop_after,
        demo_keys=True,
        extra_report={"demo": {"host": url, "speed": args.speed, "weather": args.weather}},
    )
    loop = FrameLoop(
        settings,
        options,
        source=source,
        say=say_for(args),
        scene=scene,
        control_factory=lambda lp: EmulatorControl(emulator, lp),
    )
    emulator.start()
    t0 = time.perf_counter()
    try:
        rep = loop.run()
    finally:
        emulator.close()
        source.close()
    return _print_result(args, settings, rep, out, url, emulator, time.perf_counter() - t0)


def _print_result(args, settings, rep: dict, out, url: str, emulator, elapsed: float) -> int:
    """The screenshot renamed, and the run's summary (text or ``--json``)."""
    screenshot = None
    if args.screenshot_at is not None:
        shot = out / f"frame_{args.screenshot_at:05d}.png"
        if shot.exists():
            os.replace(shot, out / "screenshot.png")
            screenshot = out / "screenshot.png"
    if args.json:
        host = {"url": url, "statuses": emulator.statuses, "seconds": round(elapsed, 3)}
        print_json({**rep, "report_path": settings.report.json, "screenshot": screenshot,
                    "host": host})  # fmt: skip
        return 0
    if screenshot is not None:
        print(f"screenshot: {screenshot}")
    print(summary_line(rep))
    print(
        f"host: {emulator.statuses} status messages back from the image generator; "
        f"clock {rep['clock']['state']}, {rep['source']['updates_applied']} updates applied, "
        f"{elapsed:.1f} s"
    )
    if rep["captures"]:
        print("frames: " + ", ".join(rep["captures"]))
    if settings.report.json:
        print(f"report: {settings.report.json}")
    return 0
