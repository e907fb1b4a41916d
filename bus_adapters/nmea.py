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

import re
from typing import Any

from .nmea_encode import encode_mda, encode_rate, encode_status, encode_weather, encode_zda
from .nmea_fields import (
    DECODERS,
    HOST_TO_IG,
    IG_TO_HOST,
    KMH,
    KNOT,
    POSITION_DECODERS,
    Fields,
    Ignore,
    checksum,
    latlon,
    pivot_year,
    sentence,
)
from .updates import Decoded, PositionUpdate, ignored, rejected

__all__ = [
    "KMH",
    "KNOT",
    "MAX_LENGTH",
    "NmeaDecoder",
    "NmeaFramer",
    "checksum",
    "decode_sentence",
    "encode_mda",
    "encode_rate",
    "encode_status",
    "encode_weather",
    "encode_zda",
    "pivot_year",
    "sentence",
]

MAX_LENGTH = 82  # characters from '$' to the checksum, line ending excluded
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

    @classmethod
    def from_options(cls, options: dict[str, Any], *, require_checksum: bool) -> NmeaDecoder:
        """The decoder a source's URL options ask for: ``year_ref``, ``century`` and
        ``position`` are taken out of ``options`` (the serial and stdin sources)."""
        return cls(
            require_checksum=require_checksum,
            year_ref=options.pop("year_ref", None),
            century=options.pop("century", None),
            position=bool(options.pop("position", False)),
        )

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
    parsed = _parse(line, require_checksum)
    if isinstance(parsed, Decoded):
        return parsed
    kind, parts = parsed
    decoder = DECODERS.get(kind)
    if decoder is None and position:
        decoder = POSITION_DECODERS.get(kind)
    if decoder is None:
        return ignored(kind, kind)
    if kind not in (HOST_TO_IG if accept == "host" else IG_TO_HOST) + tuple(POSITION_DECODERS):
        return rejected("wrong_direction", kind)
    if kind == "RMC":
        result = decoder(parts[1:], year_ref=year_ref, century=century)
    else:
        result = decoder(parts[1:])
    decoded = _verdict(result, kind)
    if position and kind == "RMC" and decoded.updates:
        where = latlon(parts[3:7])
        if isinstance(where, PositionUpdate):
            return Decoded(updates=(*decoded.updates, where), key=kind)
    return decoded


def _text(line: bytes | str) -> str | None:
    """The line as ASCII text without its line ending (None: not ASCII)."""
    if isinstance(line, bytes | bytearray):
        try:
            return bytes(line).decode("ascii").strip("\r\n")
        except UnicodeDecodeError:
            return None
    return line.strip("\r\n") if line.isascii() else None


def _parse(line: bytes | str, require_checksum: bool) -> Decoded | tuple[str, list[str]]:
    """(sentence kind, fields with the address first), or the rejection."""
    text = _text(line)
    if text is None:
        return rejected("non_ascii")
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
        return address, parts  # proprietary: P + maker code (+ type), e.g. PSIMW
    if len(address) != 5:
        return rejected("malformed", address)
    return address[2:], parts


def _verdict(result: object, kind: str) -> Decoded:
    """A sentence decoder's result as a :class:`Decoded`."""
    if isinstance(result, Fields):
        update, bad = result
        if update is not None:
            return Decoded(updates=(update,), key=kind, field_rejects=bad)
        if bad:
            return Decoded(reject=bad[0].rpartition(":")[2], key=kind, field_rejects=bad)
        return ignored("no_data", kind)
    if isinstance(result, Ignore):
        return ignored(str(result), kind)
    if isinstance(result, str):
        return rejected(result, kind)
    if isinstance(result, tuple) and not result:
        return ignored("no_data", kind)
    return Decoded(updates=result if isinstance(result, tuple) else (result,), key=kind)
