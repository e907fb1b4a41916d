"""The local clock of a place: its IANA time zone from its coordinates, offline.

``timezone_at(lat, lon)`` looks the zone up in the time-zone boundary polygons shipped
with ``tzfpy`` (about 5 MB installed, no network, no other dependencies; chosen over
``timezonefinder``, whose data package is 32 MB plus ``h3``). Daylight saving and
historical offsets then come from the standard library's ``zoneinfo``. Where the lookup
finds nothing (open sea, the poles) the nautical zone of the longitude is used
(``Etc/GMT-10`` is UTC+10: POSIX signs). An explicit ``--tz`` / config value always wins;
this is only the default.
"""

from __future__ import annotations

import datetime as dt
import logging
import math
from functools import lru_cache
from zoneinfo import ZoneInfo, ZoneInfoNotFoundError

log = logging.getLogger(__name__)


def nautical_zone(lon: float) -> str:
    """The 15-degree longitude band (``Etc/GMT±N``, POSIX sign) of ``lon``."""
    offset = int(math.floor((float(lon) + 7.5) / 15.0))
    offset = max(-12, min(14, offset))
    return "UTC" if offset == 0 else f"Etc/GMT{-offset:+d}"


@lru_cache(maxsize=256)
def timezone_at(lat: float, lon: float) -> str:
    """The IANA zone name at a place (``Europe/Vienna`` at LOWW)."""
    lat, lon = float(lat), float(lon)
    if not (-90.0 <= lat <= 90.0) or not (-180.0 <= lon <= 180.0):
        raise ValueError(f"coordinates out of range: {lat}, {lon}")
    try:
        from tzfpy import get_tz
    except ImportError:  # pragma: no cover - tzfpy is a dependency
        log.warning("tzfpy is not installed; using the longitude band for %.3f, %.3f", lat, lon)
        return nautical_zone(lon)
    name = get_tz(lon, lat)
    if not name:
        return nautical_zone(lon)
    try:
        ZoneInfo(name)
    except ZoneInfoNotFoundError:
        log.warning("zone %s not in the zoneinfo database; using the longitude band", name)
        return nautical_zone(lon)
    return name


def utc_offset_hours(zone: str, when: dt.datetime) -> float:
    """The zone's offset from UTC (hours, daylight saving included) at ``when`` (naive = UTC)."""
    if when.tzinfo is None:
        when = when.replace(tzinfo=dt.timezone.utc)
    off = when.astimezone(ZoneInfo(zone)).utcoffset()
    return 0.0 if off is None else off.total_seconds() / 3600.0  # (an aware time has one)
