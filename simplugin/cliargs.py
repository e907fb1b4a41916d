"""Argument types shared by the sub-commands (argparse ``type=`` callables).

Each raises ``argparse.ArgumentTypeError`` with a one-line message, which the
parser turns into ``exit 2``.
"""

from __future__ import annotations

import argparse
import re
from datetime import date

from .outputs import OutputError, check_file
from .state import WEATHERS
from .timeofday import parse_hhmm


def time_of_day(text: str) -> float:
    """``HH:MM[:SS[.f]]`` -> seconds since midnight (00:00 to 23:59:59.999...)."""
    try:
        return parse_hhmm(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def calendar_date(text: str) -> date:
    from bus_adapters.updates import MAX_DATE, MIN_DATE

    try:
        d = date.fromisoformat(text.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid date {text!r}: use YYYY-MM-DD") from None
    if not MIN_DATE <= d <= MAX_DATE:
        raise argparse.ArgumentTypeError(
            f"date {text!r} is outside the supported dates {MIN_DATE} to {MAX_DATE} "
            "(the sun model and the clock)"
        )
    return d


def size(text: str) -> tuple[int, int]:
    m = re.match(r"^(\d+)[xX](\d+)$", text.strip())
    if not m:
        raise argparse.ArgumentTypeError(f"invalid size {text!r}: use WIDTHxHEIGHT, e.g. 1280x720")
    w, h = int(m.group(1)), int(m.group(2))
    if not (1 <= w <= 8192 and 1 <= h <= 8192):
        raise argparse.ArgumentTypeError(f"invalid size {text!r}: each side 1 to 8192 pixels")
    return w, h


def weather(text: str) -> str:
    t = text.strip().lower()
    if t not in WEATHERS:
        raise argparse.ArgumentTypeError(f"unknown weather {text!r}: one of {', '.join(WEATHERS)}")
    return t


def ranged(what: str, lo: float, hi: float, unit: str = "", integer: bool = False):
    """An argparse type for a number in ``[lo, hi]``; the message names ``what``."""
    suffix = f" {unit}" if unit else ""

    def parse(text: str):
        try:
            v = int(text) if integer else float(text)
        except ValueError:
            kind = "a whole number" if integer else "a number"
            of = f" of {unit}" if unit else ""
            raise argparse.ArgumentTypeError(f"invalid {what} {text!r}: {kind}{of}") from None
        if not (lo <= v <= hi) or v != v:
            span = f"at least {lo:g}" if hi == float("inf") else f"{lo:g} to {hi:g}"
            raise argparse.ArgumentTypeError(f"invalid {what} {text!r}: {span}{suffix}")
        return v

    parse.__name__ = what.replace(" ", "_")
    return parse


visibility = ranged("visibility", 1.0, 1e6, "metres")
latitude = ranged("latitude", -90.0, 90.0, "degrees")
longitude = ranged("longitude", -180.0, 180.0, "degrees")


def writable_output(path: str) -> str:
    """An output file path whose folder exists and is writable (nothing is created); a
    device, FIFO or folder is refused (symlinks: when writing, see simplugin.outputs)."""
    try:
        check_file(path, force=True)
    except OutputError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return path
