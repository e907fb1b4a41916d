"""NMEA 0183: framing a byte stream into sentences, and decoding sentences (pure, no I/O).

:class:`NmeaFramer` turns arbitrary chunks of bytes into candidate sentences: one starts at
``$`` or ``!`` and ends at CR or LF (any line ending; lines split across reads are joined),
bytes outside a sentence are counted as ``noise``, a sentence longer than ``max_length``
is dropped as ``too_long`` without buffering more than ``max_length`` bytes.

:func:`decode_sentence` verifies the checksum and decodes ZDA, RMC (status V is ignored
and counted as ``rmc_not_valid``), MDA, MWV, MWD, XDR and the proprietary ``$PSIMW`` (weather),
``$PSIMT`` (time rate) and ``$PSIMS`` (status back to the host). It never raises.

Weather sentences (MDA, XDR, MWD, MWV, ``$PSIMW``) are decoded **field by field**: a bad
field (out of range, not a number) is listed in ``Decoded.field_rejects`` as
``KEY.field:reason`` and the sentence's other fields still count; a sentence whose fields
are all bad is rejected. FlightGear's first seconds carry 1437 hPa and 34.8 °C: the
pressure is dropped, the temperature and humidity are kept.

RMC's two-digit year is placed in the century nearest ``year_ref`` (the last known date:
:class:`NmeaDecoder` remembers the last one it decoded, a source starts from the run's
configured date), or in ``century`` when that is given (``century=19``: 1900-1999); with
neither, 1980-2079.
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
    Decoded,
    HostStatus,
    PositionUpdate,
    RateUpdate,
    StatusReport,
    TimeUpdate,
    Update,
    ignored,
    rejected,
    weather_fields,
)
from .values import CONDITIONS

MAX_LENGTH = 82  # characters from '$' to the checksum, line ending excluded
KNOT = 1852.0 / 3600.0
KMH = 1.0 / 3.6
_DELIM = re.compile(rb"[$!\r\n]")


class NmeaFramer:
    """Bytes in, sentences out; bounded memory whatever arrives.

    :meth:`feed` returns a list whose items are ``bytes`` (a candidate sentence, without
    its line ending) or ``str`` (the reason a piece of input was dropped: ``noise``,
    ``too_long``, ``unterminated``).
    """

    def __init__(self, max_length: int = MAX_LENGTH):
        if max_length < 11:
            raise ValueError("max_length must be at least 11")
        self.max_length = max_length
        self._buf = bytearray()
        self._in_sentence = False
        self._discarding = False  # inside a too-long sentence: drop until a delimiter
        self._noise = False

    def feed(self, data: bytes) -> list[bytes | str]:
        out: list[bytes | str] = []
        pos, n = 0, len(data)
        while pos < n:
            m = _DELIM.search(data, pos)
            end = m.start() if m else n
            if end > pos:
                self._take(data, pos, end, out)
            if m is None:
                break
            ch = data[end]
            if ch in b"$!":
                if self._in_sentence and not self._discarding:
                    out.append("unterminated")
                if self._noise:
                    out.append("noise")
                    self._noise = False
                self._buf = bytearray(data[end : end + 1])
                self._in_sentence, self._discarding = True, False
            else:  # CR or LF
                if self._in_sentence and not self._discarding:
                    out.append(bytes(self._buf))
                if self._noise:
                    out.append("noise")
                    self._noise = False
                self._buf.clear()
                self._in_sentence = self._discarding = False
            pos = end + 1
        return out

    def _take(self, data: bytes, start: int, end: int, out: list[bytes | str]) -> None:
        if not self._in_sentence:
            self._noise = True
            return
        if self._discarding:
            return
        if len(self._buf) + end - start > self.max_length:
            out.append("too_long")
            self._buf.clear()
            self._discarding = True
            return
        self._buf += data[start:end]

    def reset(self) -> None:
        self._buf.clear()
        self._in_sentence = self._discarding = self._noise = False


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


def decode_sentence(
    line: bytes | str,
    *,
    require_checksum: bool = True,
    accept: str = "host",
    year_ref: int | None = None,
    century: int | None = None,
    position: bool = False,
) -> Decoded:
    """Decode one sentence (with or without its line ending); never raises.

    ``accept="host"``: the image generator's view (sentences from the host are decoded,
    ``$PSIMS`` is rejected as ``wrong_direction``); ``accept="ig"``: the host's view.
    ``year_ref`` / ``century``: RMC's year pivot (see the module docstring).
    ``position``: also decode where the host is (RMC and GGA latitude/longitude, GGA
    altitude, HDT true heading) into :class:`~bus_adapters.updates.PositionUpdate`;
    otherwise GGA and HDT are ignored and RMC gives the time only.
    """
    try:
        return _decode(line, require_checksum, accept, year_ref, century, position)
    except (ValueError, IndexError, OverflowError, UnicodeError):
        return rejected("malformed")


class NmeaDecoder:
    """:func:`decode_sentence` with the year pivot's memory: the last date decoded (or
    ``year_ref`` to start with) places the next RMC's two-digit year."""

    def __init__(
        self,
        *,
        require_checksum: bool = True,
        accept: str = "host",
        year_ref: int | None = None,
        century: int | None = None,
        position: bool = False,
    ):
        self.position = bool(position)
        if century is not None and not 0 <= int(century) <= 99:
            raise ValueError(f"century must be 0..99 (19 for 1900-1999), not {century!r}")
        if year_ref is not None and not 1 <= int(year_ref) <= 9999:
            raise ValueError(f"year_ref must be a year, not {year_ref!r}")
        self.require_checksum = require_checksum
        self.accept = accept
        self.year_ref = None if year_ref is None else int(year_ref)
        self.century = None if century is None else int(century)

    def decode(self, line: bytes | str) -> Decoded:
        decoded = decode_sentence(
            line,
            require_checksum=self.require_checksum,
            accept=self.accept,
            year_ref=self.year_ref,
            century=self.century,
            position=self.position,
        )
        for u in decoded.updates:
            day = getattr(u, "date", None)
            if day is not None:
                self.year_ref = day.year
        return decoded


def _decode(
    line: bytes | str,
    require_checksum: bool,
    accept: str,
    year_ref: int | None = None,
    century: int | None = None,
    position: bool = False,
) -> Decoded:
    if isinstance(line, bytes | bytearray):
        try:
            text = bytes(line).decode("ascii")
        except UnicodeDecodeError:
            return rejected("non_ascii")
    else:
        text = line
        if not text.isascii():
            return rejected("non_ascii")
    text = text.strip("\r\n")
    if len(text) < 6 or text[0] not in "$!":
        return rejected("malformed")
    star = text.rfind("*")
    if star == -1:
        if require_checksum:
            return rejected("no_checksum")
        body = text[1:]
    else:
        body, given = text[1:star], text[star + 1 :]
        if len(given) != 2 or given.upper() != checksum(body):
            return rejected("bad_checksum")
    if not all(" " <= c <= "~" for c in body) or "$" in body or "!" in body:
        return rejected("malformed")
    parts = body.split(",")
    address = parts[0]
    if not address.isalnum() or not 2 <= len(address) <= 6:
        return rejected("malformed")
    if address[0] == "P":
        kind = address  # proprietary: P + maker code (+ type), e.g. PSIMW
    else:
        kind = address[2:]
        if len(address) != 5:
            return rejected("malformed", address)
    decoder = _DECODERS.get(kind)
    if decoder is None and position:
        decoder = _POSITION_DECODERS.get(kind)
    if decoder is None:
        return ignored(kind, kind)
    if kind not in (HOST_TO_IG if accept == "host" else IG_TO_HOST) + tuple(_POSITION_DECODERS):
        return rejected("wrong_direction", kind)
    if kind == "RMC":
        result = decoder(parts[1:], year_ref=year_ref, century=century)
    else:
        result = decoder(parts[1:])
    if isinstance(result, _Fields):
        update, bad = result
        if update is not None:
            return Decoded(updates=(update,), key=kind, field_rejects=bad)
        if bad:
            return Decoded(reject=bad[0].rpartition(":")[2], key=kind, field_rejects=bad)
        return ignored("no_data", kind)
    if isinstance(result, _Ignore):
        return ignored(str(result), kind)
    if isinstance(result, str):
        return rejected(result, kind)
    if isinstance(result, tuple) and not result:
        return ignored("no_data", kind)
    updates = result if isinstance(result, tuple) else (result,)
    if position and kind == "RMC":
        where = _latlon(parts[3:7])
        if isinstance(where, PositionUpdate):
            updates = (*updates, where)
    return Decoded(updates=updates, key=kind)


# ---- field helpers ----------------------------------------------------------------


class _Ignore(str):
    """A decoder's verdict: well-formed, but nothing to use (sender says invalid, no data)."""


class _Fields(tuple[Any, ...]):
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


_Result: TypeAlias = "Update | tuple[Update, ...] | str | _Fields"  # update(s), or why not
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
        return _Ignore("rmc_not_valid")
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
    return _Fields(weather_fields(key, **values))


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
        return _Ignore("not_valid")
    if f[4] != "A" or f[1] not in ("R", "T"):
        return "malformed"
    if f[1] == "R":
        return _Ignore("relative_wind")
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


def _latlon(f: list[str]) -> PositionUpdate | str | None:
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
        return _Ignore("no_fix")
    where = _latlon(f[1:5])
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


_POSITION_DECODERS = {"GGA": _gga, "HDT": _hdt}

_DECODERS = {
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


# ---- encoding (the host emulator, the status back channel) ----------------------------


def encode_zda(seconds: float, day: Date, talker: str = "GP") -> str:
    cs = int(round(seconds * 100.0))
    if cs >= 8640000:
        cs = 8639999
    h, rem = divmod(cs, 360000)
    m, rem = divmod(rem, 6000)
    s, c = divmod(rem, 100)
    return sentence(
        f"{talker}ZDA,{h:02d}{m:02d}{s:02d}.{c:02d},{day.day:02d},{day.month:02d},{day.year:04d},00,00"
    )


def encode_rate(rate: float) -> str:
    return sentence(f"PSIMT,{rate:.6g}")


def encode_weather(
    condition: str, intensity: float, visibility_m: float, cloud_cover: float
) -> str:
    return sentence(f"PSIMW,{condition},{intensity:.3f},{visibility_m:.0f},{cloud_cover:.3f}")


def encode_mda(
    temperature_c: float, pressure_hpa: float, wind_from_deg: float, wind_ms: float
) -> str:
    bar = pressure_hpa / 1000.0
    inhg = pressure_hpa / 33.8639
    kn = wind_ms / KNOT
    return sentence(
        f"WIMDA,{inhg:.3f},I,{bar:.4f},B,{temperature_c:.1f},C,,,,,,,"
        f"{wind_from_deg:.1f},T,,M,{kn:.1f},N,{wind_ms:.1f},M"
    )


def encode_status(status: HostStatus) -> str:
    body = (
        f"PSIMS,{status.frame % 2**32},{status.fps:.1f},{status.p99_ms:.2f},"
        f"{max(0, status.overruns_last_s)},{status.mode}"
    )
    if status.weather is not None:
        vis = "" if status.visibility_m is None else f"{status.visibility_m:.0f}"
        age = "" if status.weather_age_s is None else f"{min(status.weather_age_s, 1e6):.1f}"
        body += f",{status.weather},{vis},{status.weather_source or ''},{age}"
    return sentence(body)
