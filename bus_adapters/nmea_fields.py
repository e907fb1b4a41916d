"""NMEA 0183 sentence grammar: the checksum, field parsing and one decoder per sentence
(pure, no I/O; :mod:`bus_adapters.nmea` frames, checks and dispatches to them).

Each decoder takes a sentence's fields after the address and returns an update (or a tuple of
them), a reason string (rejected), :class:`Ignore` (well-formed, nothing to use) or, for the
weather sentences, :class:`Fields` (the update of the valid fields, and the bad fields as
``KEY.field:reason``).
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from datetime import date as Date
from typing import Any, TypeAlias

from .codes import WEATHER_BY_CODE
from .updates import (
    MAX_RATE,
    PositionUpdate,
    RateUpdate,
    StatusReport,
    TimeUpdate,
    Update,
    weather_fields,
)
from .values import CONDITIONS

KNOT = 1852.0 / 3600.0
KMH = 1.0 / 3.6


def checksum(body: str) -> str:
    """XOR of the characters between ``$`` and ``*``, as two upper-case hex digits."""
    value = 0
    for ch in body.encode("ascii"):
        value ^= ch
    return f"{value:02X}"


def sentence(body: str) -> str:
    """``$`` + body + ``*hh`` (no line ending)."""
    return f"${body}*{checksum(body)}"


def pivot_year(yy: int, year_ref: int | None = None, century: int | None = None) -> int:
    """The four-digit year of a two-digit one: in ``century`` if given, else the one
    nearest ``year_ref``, else 1980-2079."""
    if century is not None:
        return century * 100 + yy
    if year_ref is None:
        return 2000 + yy if yy < 80 else 1900 + yy
    base = year_ref - year_ref % 100
    return min((base - 100 + yy, base + yy, base + 100 + yy), key=lambda y: abs(y - year_ref))


# ---- field helpers ----------------------------------------------------------------


class Ignore(str):
    """A decoder's verdict: well-formed, but nothing to use (sender says invalid, no data)."""


class Fields(tuple[Any, ...]):
    """A weather decoder's verdict: (the update of the valid fields or None, field rejects)."""


class _Bad(Exception):
    def __init__(self, reason: str):
        self.reason = reason


_NUMBER = re.compile(r"[+-]?(?:\d+(?:\.\d*)?|\.\d+)\Z")


def _float(field: str) -> float | None:
    if field == "":
        return None
    if not _NUMBER.match(field):
        raise _Bad("malformed")
    value = float(field)
    if not math.isfinite(value):
        raise _Bad("not_finite")
    return value


def _hhmmss(field: str) -> tuple[float, float]:
    """(seconds of day, resolution) from ``hhmmss[.ss]``."""
    if len(field) < 6 or not field[:6].isdigit():
        raise _Bad("malformed")
    h, m = int(field[0:2]), int(field[2:4])
    frac = field[6:]
    if frac and (frac[0] != "." or not (frac[1:].isdigit() or frac[1:] == "")):
        raise _Bad("malformed")
    s = float(field[4:6] + (frac if len(frac) > 1 else ""))
    if h > 23 or m > 59 or s >= 60.0:
        raise _Bad("out_of_range")
    digits = len(frac) - 1 if len(frac) > 1 else 0
    return h * 3600.0 + m * 60.0 + s, 10.0**-digits


_Result: TypeAlias = "Update | tuple[Update, ...] | str | Fields"  # update(s), or why not
_Decoder = Callable[..., _Result]


def _num(field: str) -> float | str | None:
    """A number, ``None`` (empty) or the reason it is not one (field-level rejection)."""
    try:
        return _float(field)
    except _Bad as bad:
        return bad.reason


def _times(value: float | str | None, k: float) -> float | str | None:
    return value * k if isinstance(value, float) else value


def _guard(fn: _Decoder) -> _Decoder:
    def wrapped(fields: list[str], **kw: Any) -> _Result:
        try:
            return fn(fields, **kw)
        except _Bad as bad:
            return bad.reason
        except (ValueError, IndexError):
            return "malformed"

    wrapped.__name__ = fn.__name__
    return wrapped


def _pad(fields: list[str], n: int) -> list[str]:
    return fields + [""] * (n - len(fields)) if len(fields) < n else fields


# ---- sentence decoders: fields (after the address) -> Update(s) or a reason ------------


@_guard
def _zda(f: list[str]) -> _Result:
    f = _pad(f, 6)
    if f[0] == "":
        return ()
    seconds, res = _hhmmss(f[0])
    day = None
    if f[1] or f[2] or f[3]:
        if not (f[1].isdigit() and f[2].isdigit() and f[3].isdigit() and len(f[3]) == 4):
            return "malformed"
        try:
            day = Date(int(f[3]), int(f[2]), int(f[1]))
        except ValueError:
            return "out_of_range"
    for zone, lo, hi in ((f[4], -13, 13), (f[5], 0, 59)):
        if zone and not lo <= int(zone) <= hi:
            return "out_of_range"
    return TimeUpdate(seconds, day, res)


@_guard
def _rmc(f: list[str], year_ref: int | None = None, century: int | None = None) -> _Result:
    if len(f) < 9:
        return "malformed"
    status = f[1]
    if status == "V":
        return Ignore("rmc_not_valid")
    if status != "A":
        return "malformed"
    if f[0] == "":
        return ()
    seconds, res = _hhmmss(f[0])
    day = None
    if f[8]:
        d = f[8]
        if len(d) != 6 or not d.isdigit():
            return "malformed"
        yy = int(d[4:6])
        try:
            day = Date(pivot_year(yy, year_ref, century), int(d[2:4]), int(d[0:2]))
        except ValueError:
            return "out_of_range"
    return TimeUpdate(seconds, day, res)


def _weather(key: str, **values: Any) -> _Result:
    return Fields(weather_fields(key, **values))


@_guard
def _mda(f: list[str]) -> _Result:
    f = _pad(f, 20)
    pressure = None
    bar = _num(f[2]) if f[3] == "B" else None
    inhg = _num(f[0]) if f[1] == "I" else None
    if bar is not None:
        pressure = _times(bar, 1000.0)
    elif inhg is not None:
        pressure = _times(inhg, 33.8639)
    temp = _num(f[4]) if f[5] == "C" else None
    humidity = _num(f[8])
    wind_dir = _num(f[12]) if f[13] == "T" else None
    speed = _num(f[18]) if f[19] == "M" else None
    if speed is None and f[17] == "N" and f[16]:
        speed = _times(_num(f[16]), KNOT)
    if wind_dir == 360.0:
        wind_dir = 0.0
    return _weather(
        "MDA",
        pressure_hpa=pressure,
        temperature_c=temp,
        humidity_pct=humidity,
        wind_from_deg=wind_dir,
        wind_speed_ms=speed,
    )


def _speed(value: str, unit: str) -> float | str | None:
    v = _num(value)
    if v is None or isinstance(v, str):
        return v
    scale = {"M": 1.0, "K": KMH, "N": KNOT}.get(unit)
    if scale is None:
        return "malformed"
    return v * scale


@_guard
def _mwv(f: list[str]) -> _Result:
    # angle, reference R/T, speed, unit, status. The angle is relative to the vessel's
    # bow even for T ("true" = theoretical), so only the true wind speed is used.
    f = _pad(f, 5)
    if f[4] == "V":
        return Ignore("not_valid")
    if f[4] != "A" or f[1] not in ("R", "T"):
        return "malformed"
    if f[1] == "R":
        return Ignore("relative_wind")
    return _weather("MWV", wind_speed_ms=_speed(f[2], f[3]))


@_guard
def _mwd(f: list[str]) -> _Result:
    # direction true, T, direction magnetic, M, speed kn, N, speed m/s, M
    f = _pad(f, 8)
    direction = _num(f[0]) if f[1] == "T" else None
    if direction == 360.0:
        direction = 0.0
    speed = _num(f[6]) if f[7] == "M" else None
    if speed is None and f[5] == "N":
        speed = _speed(f[4], "N")
    return _weather("MWD", wind_from_deg=direction, wind_speed_ms=speed)


@_guard
def _xdr(f: list[str]) -> _Result:
    if len(f) % 4:
        return "malformed"
    values: dict[str, Any] = {}
    for i in range(0, len(f), 4):
        kind, raw, unit, name = f[i : i + 4]
        value = _num(raw)
        if value is None:
            continue
        name = name.upper()
        if kind == "C" and unit == "C" and ("AIR" in name or name in ("TEMP", "ENV_OUTAIR_T")):
            values["temperature_c"] = value
        elif kind == "P" and ("BARO" in name or name == "ENV_ATMOS_P"):
            scale = {"B": 1000.0, "P": 0.01}.get(unit)
            values["pressure_hpa"] = "malformed" if scale is None else _times(value, scale)
        elif kind == "H" and unit == "P":
            values["humidity_pct"] = value
    return _weather("XDR", **values)


@_guard
def _psimw(f: list[str]) -> _Result:
    # condition (name or 0-4), intensity 0..1, visibility m, cloud cover 0..1
    f = _pad(f, 4)
    if len(f) != 4:
        return "malformed"
    cond = f[0].lower()
    if cond.isdigit():
        code = int(cond)
        cond = WEATHER_BY_CODE.get(code, cond)  # an unknown code is rejected by field below
    return _weather(
        "PSIMW",
        condition=cond or None,
        intensity=_num(f[1]),
        visibility_m=_num(f[2]),
        cloud_cover=_num(f[3]),
    )


@_guard
def _psimt(f: list[str]) -> _Result:
    if len(f) != 1:
        return "malformed"
    rate = _float(f[0])
    if rate is None:
        return ()
    if not 0.0 <= rate <= MAX_RATE:
        return "out_of_range"
    return RateUpdate(rate)


@_guard
def _psims(f: list[str]) -> _Result:
    # frame, fps, p99 ms, overruns, mode[, weather, visibility m, weather source, age s]
    if len(f) not in (5, 9):
        return "malformed"
    frame = int(f[0]) if f[0] else None
    overruns = int(f[3]) if f[3] else None
    mode = int(f[4]) if f[4] else None
    f = _pad(f, 9)
    if f[5] and f[5] not in CONDITIONS:
        return "out_of_range"
    return StatusReport(
        frame=frame,
        fps=_float(f[1]),
        p99_ms=_float(f[2]),
        overruns_last_s=overruns,
        mode=mode,
        weather=f[5] or None,
        visibility_m=_float(f[6]),
        weather_source=f[7] or None,
        weather_age_s=_float(f[8]),
    )


def latlon(f: list[str]) -> PositionUpdate | str | None:
    """``ddmm.mmmm,N,dddmm.mmmm,E`` -> a PositionUpdate (None: empty; str: why not)."""
    try:
        f = _pad(f, 4)
        if not f[0] or not f[2]:
            return None
        if f[1] not in ("N", "S") or f[3] not in ("E", "W"):
            return "malformed"
        lat_raw, lon_raw = _float(f[0]), _float(f[2])
        assert lat_raw is not None and lon_raw is not None  # the fields are not empty
        lat = int(lat_raw // 100) + (lat_raw % 100) / 60.0
        lon = int(lon_raw // 100) + (lon_raw % 100) / 60.0
        if lat_raw % 100 >= 60 or lon_raw % 100 >= 60 or lat > 90 or lon > 180:
            return "out_of_range"
        return PositionUpdate(lat=-lat if f[1] == "S" else lat, lon=-lon if f[3] == "W" else lon)
    except (_Bad, ValueError, TypeError):
        return "malformed"


@_guard
def _gga(f: list[str]) -> _Result:
    # time, lat, N/S, lon, E/W, quality (0 = no fix), satellites, hdop, altitude, M, ...
    f = _pad(f, 14)
    if f[5] in ("", "0"):
        return Ignore("no_fix")
    where = latlon(f[1:5])
    if isinstance(where, str):
        return where
    alt = _float(f[8]) if f[9] in ("M", "") else None
    if alt is not None and not -1000.0 <= alt <= 100000.0:
        return "out_of_range"
    if where is None and alt is None:
        return ()
    return PositionUpdate(
        lat=where.lat if where else None, lon=where.lon if where else None, alt_m=alt
    )


@_guard
def _hdt(f: list[str]) -> _Result:
    f = _pad(f, 2)
    heading = _float(f[0])
    if heading is None:
        return ()
    if f[1] not in ("T", "") or not 0.0 <= heading <= 360.0:
        return "out_of_range"
    return PositionUpdate(heading_deg=heading % 360.0)


POSITION_DECODERS = {"GGA": _gga, "HDT": _hdt}

DECODERS = {
    "ZDA": _zda,
    "RMC": _rmc,
    "MDA": _mda,
    "MWV": _mwv,
    "MWD": _mwd,
    "XDR": _xdr,
    "PSIMW": _psimw,
    "PSIMT": _psimt,
    "PSIMS": _psims,
}
HOST_TO_IG = ("ZDA", "RMC", "MDA", "MWV", "MWD", "XDR", "PSIMW", "PSIMT")
IG_TO_HOST = ("PSIMS",)
