"""``simplugin sun``: sunrise, sunset, keyframes t2..t7 and noon elevation for a place/date.

    simplugin sun --lat 48.1103 --lon 16.5697 --date 2024-06-21 --json

Times are ISO 8601 UTC, or null where the event does not happen that day (polar day
or night). The date is the local calendar date at the place (``--tz``; default the
IANA zone at the coordinates, ``simplugin.timezones``).
"""

from __future__ import annotations

import argparse
import sys

from ..clioutput import add_json_flag, print_json, value_text
from .bake_ambient import _date, _lat, _lon, _tz, default_tz


def _mode(s: str):
    if s in ("sun", "paper"):
        return s
    try:
        parts = dict(kv.split("=", 1) for kv in s.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"keyframes must be sun, paper or t2=HH:MM,t4=HH:MM,t6=HH:MM,t7=HH:MM; got {s!r}"
        ) from None
    return parts


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "sun",
        help="sunrise, sunset, keyframes and noon elevation",
        description=__doc__.splitlines()[0],
    )
    p.add_argument("--lat", type=_lat, required=True, help="latitude, degrees north")
    p.add_argument("--lon", type=_lon, required=True, help="longitude, degrees east")
    p.add_argument("--date", type=_date, required=True, help="local calendar date YYYY-MM-DD")
    p.add_argument("--tz", type=_tz, default=None, help="IANA time zone of the local clock")
    p.add_argument("--keyframes", type=_mode, default="sun", help="sun | paper | t2=..,t4=..")
    add_json_flag(p, "the sun times")
    p.set_defaults(func=run)


def _iso(dt):
    return None if dt is None else dt.strftime("%Y-%m-%dT%H:%M:%SZ")


def run(args) -> int:
    from ..scene.model import Airport
    from ..sun import keyframes_for

    tz = args.tz or default_tz(args.lat, args.lon)
    airport = Airport(lat=args.lat, lon=args.lon, timezone=tz)
    try:
        k = keyframes_for(airport, args.date, args.keyframes)
    except ValueError as exc:  # bad explicit keyframes: a bad argument, one line
        print(f"simplugin sun: error: {exc}", file=sys.stderr)
        return 2
    out = {
        "lat": args.lat,
        "lon": args.lon,
        "date": args.date.isoformat(),
        "tz": tz,
        "keyframes": k.mode,
        "sunrise": _iso(k.sunrise_utc),
        "sunset": _iso(k.sunset_utc),
        "t2": _iso(k.t2_utc),
        "t4": _iso(k.t4_utc),
        "t6": _iso(k.t6_utc),
        "t7": _iso(k.t7_utc),
        "t_local_s": [round(x, 1) for x in k.as_tuple()],
        "noon": _iso(k.noon_utc),
        "noon_elevation_deg": round(k.noon_elevation_deg, 3),
        "polar": k.polar or None,
    }
    if args.json:
        print_json(out)
    else:
        for key, v in out.items():
            print(f"{key:20s} {value_text(v)}")
    return 0
