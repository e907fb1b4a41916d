"""``simplugin bake-ambient``: bake the 24-hour ambient and sky textures for a place/date.

    simplugin bake-ambient --lat 48.1103 --lon 16.5697 --date 2024-05-01 -o out/loww.png

Writes ``out/loww.png`` (ambient, one row per weather), ``out/loww_sky.png`` (zenith and
horizon rows), ``out/loww.json`` (place, date, model, parameters) and
``out/loww_plot.png``. ``--write-sky-table`` also writes the elevation-indexed sky
table (``sky_lut.json``) that the runtime loads instead of re-running the sky model.
"""

from __future__ import annotations

import argparse
import logging
import time
from pathlib import Path
from typing import Any

from .. import cliargs
from ..clioutput import add_json_flag, emit

log = logging.getLogger(__name__)


# Shared argument types (simplugin.cliargs): one wording of the errors for every command.
_date = cliargs.calendar_date
_lat = cliargs.latitude
_lon = cliargs.longitude


def _mpt(s: str) -> float:
    v = float(s)
    if not v > 0 or (1440.0 / v) % 1 > 1e-9 or 1440.0 / v < 24:
        raise argparse.ArgumentTypeError(f"minutes per texel must divide 1440 (<= 60), got {s}")
    return v


def _tz(s: str) -> str:
    from zoneinfo import ZoneInfo

    try:
        ZoneInfo(s)
    except Exception:
        raise argparse.ArgumentTypeError(f"unknown time zone {s!r}") from None
    return s


def default_tz(lat: float, lon: float) -> str:
    """The IANA zone at the coordinates (``simplugin.timezones.timezone_at``, offline,
    daylight saving from ``zoneinfo``); ``--tz`` overrides it."""
    from ..timezones import timezone_at

    return timezone_at(lat, lon)


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "bake-ambient",
        help="bake the 24-hour ambient/sky textures for a place and date",
        description=__doc__.splitlines()[0],
    )
    p.add_argument("--lat", type=_lat, required=True, help="latitude, degrees north")
    p.add_argument("--lon", type=_lon, required=True, help="longitude, degrees east")
    p.add_argument("--date", type=_date, required=True, help="local calendar date YYYY-MM-DD")
    p.add_argument(
        "--tz",
        type=_tz,
        default=None,
        help="IANA time zone of the local clock (default: the zone at --lat/--lon, "
        "looked up offline)",
    )
    p.add_argument(
        "--elevation",
        type=cliargs.ranged("elevation", -1000.0, 10000.0, "m"),
        default=0.0,
        help="airport height, m (metadata)",
    )
    p.add_argument("--icao", default="", help="airport code for the metadata")
    p.add_argument("--minutes-per-texel", type=_mpt, default=1.0)
    p.add_argument("--no-plot", action="store_true", help="skip the plot PNG")
    p.add_argument("--write-sky-table", action="store_true", help="also write sky_lut.json")
    p.add_argument(
        "--figures", type=Path, default=None, help="also write the docs/lighting.md pictures here"
    )
    p.add_argument("-o", "--output", type=Path, required=True, help="ambient PNG path")
    add_json_flag(p, "the files written")
    p.set_defaults(func=run)


def run(args) -> int:
    from ..ambient import bake
    from ..scene.model import Airport
    from ..sky import SkyModel, default_lut

    tz = args.tz or default_tz(args.lat, args.lon)
    airport = Airport(
        name=args.icao or "baked place",
        icao=args.icao,
        lat=args.lat,
        lon=args.lon,
        elevation_m=args.elevation,
        timezone=tz,
    )
    from ..outputs import check_file

    check_file(args.output, "--output")  # the same rule as every command: the folder must exist
    if not args.no_plot or args.figures is not None:
        from ..extras import MissingExtra, need

        try:
            need("matplotlib", "bake-ambient's plot")
        except MissingExtra as exc:
            raise MissingExtra(f"{exc} (or --no-plot)") from None
    t0 = time.perf_counter()
    if args.write_sky_table:
        lut = SkyModel().compute()
        lut.seconds = time.perf_counter() - t0  # the whole model, tables included
        lut_path = args.output.parent / "sky_lut.json"
        lut.save(lut_path)
    else:
        lut = default_lut()
    table = bake(airport, args.date, args.minutes_per_texel, lut)
    paths = table.save(args.output, plot=not args.no_plot)
    secs = time.perf_counter() - t0
    out: dict[str, Any] = {k: str(v) for k, v in paths.items()}
    out["seconds"] = round(secs, 3)
    if args.figures is not None:
        from ..ambient import doc_figures

        out["figures"] = [str(x) for x in doc_figures(args.figures, airport, args.date)]
    if args.write_sky_table:
        out["sky_table"] = str(lut_path)
        out["sky_table_seconds"] = round(lut.seconds, 3)
    written = ", ".join(str(v) for k, v in paths.items())
    extra = [*out.get("figures", []), *([out["sky_table"]] if "sky_table" in out else [])]
    emit(
        args,
        out,
        f"wrote {written}" + (", " + ", ".join(extra) if extra else "") + f" ({secs:.1f} s)",
    )
    return 0
