"""``simplugin monitor``: watch a time source as the renderer would (the tool for wiring a rig)."""

from __future__ import annotations

import signal
import time
from dataclasses import fields
from datetime import date, datetime, timezone

from .. import cliargs
from ..clioutput import add_json_flag, counts_text, emit, fields_text
from ..errors import NoValidInput, SourceError
from .run import add_record


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "monitor",
        help="print what a time source decodes, the clock state and the reject counters",
        description="Open a time source, poll it like the render loop does, feed the clock, and "
        "print each decoded update, then every --interval the clock (time, rate, "
        "locked/holdover) and the counters (rejects by reason, gaps, repeats, reopens). Exits 7 "
        "when input came and every message of it was rejected.",
    )
    p.add_argument(
        "--source",
        required=True,
        help="can://virtual/demo, slcan:///dev/ttyACM0, serial:///dev/ttyUSB0?baud=4800, "
        "replay://file.log?speed=0, stdin (or -: NMEA lines on standard input), none",
    )
    add_record(p)
    add_json_flag(p, "each update and state")
    p.add_argument(
        "--duration",
        type=cliargs.ranged("duration", 0.0, 1e9, "s"),
        help="stop after this many seconds",
    )
    p.add_argument(
        "--count",
        type=cliargs.ranged("count", 1, float("inf"), integer=True),
        help="stop after this many updates",
    )
    p.add_argument(
        "--interval",
        type=cliargs.ranged("interval", 0.01, 3600.0, "s"),
        default=1.0,
        help="seconds between state lines (1)",
    )
    p.add_argument(
        "--fps",
        type=cliargs.ranged("fps", 1.0, 1000.0),
        default=60.0,
        help="polls per second, as frames (60)",
    )
    p.add_argument("--quiet", action="store_true", help="state lines only, no per-update lines")
    p.add_argument(
        "--send-status",
        action="store_true",
        help="send a status back, as an IG would (210/211, $PSIMS)",
    )
    p.add_argument(
        "--wait", action="store_true", help="keep retrying while the port cannot be opened"
    )
    p.set_defaults(func=run)


def _jsonable(value):
    if isinstance(value, datetime | date):
        return value.isoformat()
    return value


def iso_time_of_day(seconds: float) -> str:
    """``HH:MM:SS.ffffff`` for seconds since midnight (the ISO time beside the seconds)."""
    h, rem = divmod(float(seconds), 3600.0)
    m, s = divmod(rem, 60.0)
    return f"{int(h):02d}:{int(m):02d}:{s:09.6f}"


def update_fields(update) -> dict:
    out = {
        f.name: _jsonable(getattr(update, f.name))
        for f in fields(update)
        if f.name != "received" and getattr(update, f.name) is not None
    }
    if "seconds" in out:  # every time in JSON carries its ISO form beside the seconds
        out["time"] = iso_time_of_day(out["seconds"])
        if "date" in out:
            out["utc"] = f"{out['date']}T{out['time']}Z"
    return out


def open_monitored(args):
    """The source ``--source`` names (``--wait``, ``--record``); a URL or option that makes
    no sense is a :class:`SourceError` (exit 3)."""
    from bus_adapters import open_source

    url = args.source
    scheme = url.partition("://")[0] if "://" in url else url.partition("?")[0]
    options: dict[str, object] = (
        {"must_open": False} if args.wait and scheme not in ("none", "replay") else {}
    )
    if args.record:
        options["record"] = args.record
    try:
        return open_source(args.source, **options)
    except (ValueError, TypeError) as exc:
        raise SourceError(f"time source {url!r}: {exc}") from None


class _Monitor:
    """``simplugin monitor``'s loop: poll the source at ``--fps``, apply every update to a
    clock and a weather tracker, print the updates and a state line every ``--interval``."""

    def __init__(self, args, source) -> None:
        from simplugin.clock import SimClock
        from simplugin.settings import ClockSettings
        from simplugin.state import typical_weather
        from simplugin.weather_track import WeatherTracker

        self.args, self.source = args, source
        clock_opts = getattr(source, "clock_options", None) or {}
        self.clock = SimClock.from_settings(datetime.now(timezone.utc), ClockSettings(), clock_opts)
        self.weather = WeatherTracker(
            typical_weather(ClockSettings().weather), clock_opts.get("weather_timeout_s", 0.0)
        )
        self.stop = False
        self.seen = self.frames = 0
        self.worst_poll = 0.0
        self.period = 1.0 / max(args.fps, 1.0)

    def state_line(self, wall: float) -> None:
        r = self.clock.now(wall)
        wx = self.weather.now(wall)
        c = self.source.counters
        emit(
            self.args,
            {
                "type": "state",
                "utc": r.utc.isoformat(),
                "rate": r.rate,
                "clock": r.state,
                "since_update_s": r.since_update_s,
                "last_error_s": r.last_error_s,
                "jumps": r.jumps,
                "rate_source": r.rate_source,
                "weather": wx.as_dict(),
                "source": self.source.state,
                "counters": c.as_dict(),
                "max_poll_ms": self.worst_poll * 1e3,
            },
            f"{r.utc:%Y-%m-%d %H:%M:%S.%f}"[:-3]
            + f" x{r.rate:g} {r.state:8s} source {self.source.state}"
            + f" ({r.rate_source}) jumps {r.jumps}"
            + f" | {wx.text()}"
            + f" | rejects {counts_text(c.rejects)}; field rejects {counts_text(c.field_rejects)}"
            + f"; ignored {sum(c.ignored.values())}"
            + f"; gaps {counts_text(c.gaps)}; repeats {counts_text(c.repeats)}"
            + f"; reopens {c.reopens}",
        )

    def apply(self, updates, wall: float) -> None:
        from bus_adapters.updates import WeatherUpdate
        from simplugin.clock import in_order

        for at, update in in_order(updates, wall, self.clock.holdover_s):
            if isinstance(update, WeatherUpdate):
                self.weather.apply(update, wall)
            action = self.clock.apply(update, at)
            self.seen += 1
            if not self.args.quiet:
                kind = type(update).__name__
                data = update_fields(update)
                emit(
                    self.args,
                    {"type": "update", "kind": kind, "clock_action": action, **data},
                    f"{kind:14s} {fields_text(data)} -> {action}",
                )

    def loop(self) -> None:
        from bus_adapters import HostStatus

        args, source = self.args, self.source
        start = next_state = time.perf_counter()
        while not self.stop:
            wall = time.perf_counter()
            updates = source.poll()
            self.worst_poll = max(self.worst_poll, time.perf_counter() - wall)
            self.apply(updates, wall)
            self.frames += 1
            if args.send_status:
                fps = self.frames / max(wall - start, 1e-9)
                source.send_status(HostStatus(self.frames, fps, self.period * 1e3, 0, 1.0, 1))
            if wall >= next_state:
                self.state_line(wall)
                next_state += args.interval
            if args.count is not None and self.seen >= args.count:
                break
            if args.duration is not None and wall - start >= args.duration:
                break
            if source.state == "ended" and not updates:
                break
            time.sleep(max(0.0, self.period - (time.perf_counter() - wall)))
        self.state_line(time.perf_counter())


def run(args) -> int:
    source = open_monitored(args)
    mon = _Monitor(args, source)

    def _terminate(signum, frame):
        mon.stop = True

    previous = signal.signal(signal.SIGTERM, _terminate)
    try:
        with source:
            mon.loop()
    except KeyboardInterrupt:
        pass
    finally:
        signal.signal(signal.SIGTERM, previous)
    check_some_valid(source.counters)
    return 0


def check_some_valid(counters) -> None:
    """Raise :class:`NoValidInput` (exit 7) if input came and every message was rejected."""
    if counters.rejected > 0 and not any(counters.accepted.values()):
        raise NoValidInput(
            f"every message was rejected ({counts_text(counters.rejects)}); "
            "check the baud rate, the protocol and the profile"
        )
