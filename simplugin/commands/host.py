"""``simplugin host``: emulate a simulator host on a bus (clock, weather; reads the IG status)."""

from __future__ import annotations

import argparse
import signal
import sys
import threading
from datetime import date, datetime, time, timezone

from simplugin import cliargs
from simplugin.clioutput import add_json_flag, emit, fields_text, print_json
from simplugin.errors import SourceError
from simplugin.timeofday import clock_time


def _hhmm(text: str) -> time:
    return clock_time(cliargs.time_of_day(text))


def _date(text: str) -> date:
    try:
        return date.fromisoformat(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected YYYY-MM-DD, not {text!r}") from None


_speed = cliargs.ranged("speed", 0.0, 100000.0)


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "host",
        help="emulate a simulator host: send the clock and weather on a bus",
        description="Send the time of day, date, time rate and weather as a simulator host "
        "would (CANaerospace on can:// and slcan://, NMEA on serial://), and read the "
        "image generator's status back. Runs until Ctrl-C (or --duration).",
    )
    p.add_argument(
        "--bus",
        required=True,
        help="can://virtual/demo, slcan:///dev/ttyACM0, serial:///dev/ttyUSB0?baud=4800 ...",
    )
    p.add_argument(
        "--speed",
        type=_speed,
        default=1.0,
        help="time rate, simulated s per real s (0 = frozen; 720 = a day in 2 minutes)",
    )
    p.add_argument("--start", type=_hhmm, help="start time of day HH:MM[:SS] (default: now)")
    p.add_argument("--date", type=_date, help="start date YYYY-MM-DD (default: today)")
    p.add_argument("--tz", default="UTC", help="IANA zone --start/--date are in (default UTC)")
    p.add_argument("--weather-cycle", action="store_true", help="script a day of weather changes")
    p.add_argument(
        "--weather", default="clear", help="fixed weather condition (without --weather-cycle)"
    )
    p.add_argument("--rate-hz", type=float, default=10.0, help="time messages per second (10)")
    p.add_argument(
        "--duration",
        type=cliargs.ranged("duration", 0.0, 1e9, "s"),
        help="stop after this many real seconds",
    )
    p.add_argument("--node-id", type=int, default=1, help="CANaerospace node id of the host (1)")
    add_json_flag(p, "every transmission and the summary")
    p.set_defaults(func=run)


def run(args) -> int:
    from zoneinfo import ZoneInfo, ZoneInfoNotFoundError

    from bus_adapters.emulator import HostEmulator, HostWeather
    from simplugin.state import WEATHERS, Weather

    try:
        zone = ZoneInfo(args.tz)
    except (ZoneInfoNotFoundError, ValueError, OSError):
        print(f"simplugin host: error: unknown time zone {args.tz!r}", file=sys.stderr)
        return 2
    if args.weather not in WEATHERS:
        print(f"simplugin host: error: --weather one of {', '.join(WEATHERS)}", file=sys.stderr)
        return 2
    now = datetime.now(zone)
    start_local = datetime.combine(args.date or now.date(), args.start or now.time(), zone)
    start = start_local.astimezone(timezone.utc)

    lock = threading.Lock()

    def on_send(kind: str, fields: dict) -> None:
        with lock:
            extra = {}
            if isinstance(fields.get("utc"), int | float):  # seconds of day: ISO beside them
                from .monitor import iso_time_of_day

                extra["utc_time"] = iso_time_of_day(fields["utc"])
            print_json({"sent": kind, **fields, **extra})

    options = {"node_id": args.node_id} if not args.bus.startswith("serial://") else {}
    try:
        emulator = HostEmulator(
            args.bus,
            speed=args.speed,
            start=start,
            weather=HostWeather(weather=Weather(args.weather)),
            weather_cycle=args.weather_cycle,
            time_hz=args.rate_hz,
            on_send=on_send if args.json else None,
            **options,
        )
    except (ValueError, TypeError) as exc:  # a bus URL or option that makes no sense: exit 3
        raise SourceError(f"bus {args.bus!r}: {exc}") from None
    except Exception as exc:  # python-can / pyserial open failures, whatever their type
        raise SourceError(f"cannot open {args.bus}: {exc}") from exc

    def _terminate(signum, frame):
        emulator.request_stop()

    previous = signal.signal(signal.SIGTERM, _terminate)
    if not args.json:
        print(
            f"host: sending on {args.bus} from {start.isoformat()} at x{args.speed:g}", flush=True
        )
    try:
        emulator.run(args.duration)
    except KeyboardInterrupt:
        pass
    finally:
        signal.signal(signal.SIGTERM, previous)
        emulator.close()
    summary = {
        "summary": True,
        "sent": emulator.sent,
        "errors": emulator.errors,
        "reopens": emulator.reopens,
        "statuses": emulator.statuses,
        "last_status": emulator.last_status,
        "end_utc": emulator.sim_time().isoformat(),
    }
    last = emulator.last_status
    emit(
        args,
        summary,
        f"host: sent {emulator.sent}, {emulator.errors} errors, {emulator.reopens} reopens, "
        f"{emulator.statuses} status frames from the IG"
        + (f"; last: {fields_text(last)}" if isinstance(last, dict) else ""),
    )
    return 0
