"""Time of day, in one place: seconds of day, "HH:MM[:SS]" text, local clock <-> UTC.

Times of day are floats (seconds since local midnight) from the command line and the
settings file to the clock; text is parsed once at the edge (:func:`parse_hhmm`) and made
again only for people (:func:`format_hhmm`, :func:`format_hhmmss`). The airport's zone turns
local clock time into UTC (:func:`to_utc`) and back (:func:`local_seconds`).
"""

from __future__ import annotations

import math
import re
from datetime import date, datetime, time, timezone
from zoneinfo import ZoneInfo

from bus_adapters.values import SECONDS_PER_DAY

__all__ = [
    "SECONDS_PER_DAY",
    "check_seconds",
    "clock_time",
    "format_hhmm",
    "format_hhmmss",
    "local_seconds",
    "parse_hhmm",
    "sim_seconds",
    "to_utc",
]

_HHMM = re.compile(r"^(\d{1,2}):(\d{2})(?::(\d{2}(?:\.\d+)?))?$")
_MOVER_EPOCH = datetime(2000, 1, 1)


def parse_hhmm(text: str) -> float:
    """``"HH:MM"``, ``"HH:MM:SS"`` or ``"HH:MM:SS.f"`` -> seconds since midnight, 00:00 to
    23:59:59.999...; a ValueError that starts "invalid time" names the text otherwise."""
    m = _HHMM.match(str(text).strip())
    if not m:
        raise ValueError(f"invalid time {text!r}: use HH:MM or HH:MM:SS")
    h, mi, s = int(m.group(1)), int(m.group(2)), float(m.group(3) or 0.0)
    if h > 23 or mi > 59 or s >= 60.0:
        raise ValueError(f"invalid time {text!r}: hours 0-23, minutes and seconds 0-59")
    return h * 3600 + mi * 60 + s


def check_seconds(value: float) -> float:
    """A number of seconds of day as a float, 0 <= value < 86400, else a ValueError."""
    v = float(value)
    if not (math.isfinite(v) and 0.0 <= v < SECONDS_PER_DAY):
        raise ValueError(f"time of day out of range: {value} s (0 to 86400)")
    return v


def format_hhmm(seconds: float) -> str:
    """Seconds of day -> ``"HH:MM"`` (truncated to the minute; 86400 and over wrap)."""
    h, rem = divmod(int(seconds) % int(SECONDS_PER_DAY), 3600)
    return f"{h:02d}:{rem // 60:02d}"


def format_hhmmss(seconds: float) -> str:
    """Seconds of day -> ``"HH:MM:SS"`` (truncated to the second; 86400 and over wrap)."""
    h, rem = divmod(int(seconds) % int(SECONDS_PER_DAY), 3600)
    return f"{h:02d}:{rem // 60:02d}:{rem % 60:02d}"


def clock_time(seconds: float) -> time:
    """Seconds of day -> a naive :class:`datetime.time` (microseconds kept)."""
    v = check_seconds(seconds)
    h, rem = divmod(v, 3600)
    m, s = divmod(rem, 60)
    us = min(round((s - int(s)) * 1e6), 999999)
    return time(int(h), int(m), int(s), us)


def local_seconds(utc: datetime, tz: str) -> tuple[float, date]:
    """Seconds since local midnight and the local calendar date of an aware UTC time."""
    if utc.tzinfo is None:
        raise ValueError("utc must be timezone-aware")
    local = utc.astimezone(ZoneInfo(tz))
    secs = local.hour * 3600 + local.minute * 60 + local.second + local.microsecond / 1e6
    return float(secs), local.date()


def to_utc(local_date: date, t_local_s: float, tz: str) -> datetime:
    """Local clock time (date, seconds of day) at ``tz`` -> aware UTC datetime."""
    if not 0 <= t_local_s < SECONDS_PER_DAY:
        raise ValueError(f"time of day out of range: {t_local_s} s")
    local = datetime.combine(local_date, clock_time(t_local_s), tzinfo=ZoneInfo(tz))
    return local.astimezone(timezone.utc)


def sim_seconds(utc: datetime) -> float:
    """Simulation time for the movers: seconds since 2000-01-01 UTC (their paths loop)."""
    return (utc - _MOVER_EPOCH.replace(tzinfo=utc.tzinfo)).total_seconds()
