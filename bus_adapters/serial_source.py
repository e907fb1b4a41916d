"""NMEA 0183 over a serial line: ``serial://SERIAL_URL_OR_DEVICE[?baud=N&...]``.

The target is anything ``serial.serial_for_url`` opens: a device (``serial:///dev/ttyUSB0``),
a pty slave, ``loop://``, ``socket://host:port``, ``rfc2217://...``. Options: ``baud``
(default 4800), ``max_length`` (82), ``require_checksum`` (true), ``read_timeout_s``
(0.05), ``write_timeout_s`` (0.1), ``year_ref`` / ``century`` (RMC's year pivot, see
:mod:`bus_adapters.nmea`), ``flush_on_open`` (true), ``port_factory`` (keyword only: a callable taking the
target and returning a pyserial-like port, for tests), and the base-class options.

**Stale input on open.** What the host wrote while nobody read (a port opened minutes after
the simulator started, a reopen) is not live: the input buffer is flushed on every open
(``reset_input_buffer``: the kernel's buffer of a tty or pty, pyserial's of ``loop://`` and
``socket://``). Everything that arrives after the open is live, however late the reader
gets to it. Only a port whose flush clears nothing (``in_waiting`` no smaller after it than
before) still holds what was written before the open: exactly those bytes (the count from
before the flush, and the rest of a sentence they end inside) are dropped and counted as
``stale_on_open`` (by sentence); what came after them is kept. ``flush_on_open=false``
keeps everything. (Nothing is judged by its content: a live host at 10x, or a reader
seconds late, looks like a backlog by its times.)
"""

from __future__ import annotations

import logging
import time
from typing import Any

import serial

from .base import COMMON_OPTIONS, ThreadedSource
from .nmea import NmeaDecoder, NmeaFramer, encode_status
from .updates import Decoded, HostStatus
from .urls import split_url

log = logging.getLogger(__name__)

SERIAL_OPTIONS = (
    frozenset(
        {
            "baud",
            "max_length",
            "require_checksum",
            "read_timeout_s",
            "write_timeout_s",
            "port_factory",
            "flush_on_open",
            "year_ref",
            "century",
            "position",
        }
    )
    | COMMON_OPTIONS
)
PORT_ERRORS = (serial.SerialException, OSError)


def parse_serial_url(url: str) -> tuple[str, dict[str, Any]]:
    target, options = split_url(url, "serial", SERIAL_OPTIONS)
    if not target:
        raise ValueError(f"no serial port in {url!r}")
    unknown = set(options) - SERIAL_OPTIONS
    if unknown:
        raise ValueError(f"unknown serial option(s) {sorted(unknown)} in {url!r}")
    return target, options


def _waiting(port: Any) -> int:
    try:
        return int(getattr(port, "in_waiting", 0) or 0)
    except (TypeError, ValueError, OSError, serial.SerialException):
        return 0


def stale_after_flush(port: Any) -> int:
    """Flush ``port``'s input; returns how many of its first bytes are still from before:
    0 when the flush cleared anything (or there was nothing), else what waited before it."""
    before = _waiting(port)
    reset = getattr(port, "reset_input_buffer", None)
    if reset is not None:
        reset()
    after = _waiting(port)
    return before if before and after >= before else 0


def open_serial(target: str, baud: int, read_timeout_s: float, write_timeout_s: float) -> Any:
    return serial.serial_for_url(
        target, baudrate=baud, timeout=read_timeout_s, write_timeout=write_timeout_s
    )


class NmeaSerialSource(ThreadedSource):
    """NMEA 0183 over pyserial; see the module docstring."""

    _port_errors = PORT_ERRORS
    SETTINGS_OPTIONS = ("year_ref", "position")  # from [clock] date and [scene] eyepoint

    def __init__(self, url: str, **options: Any):
        target, ours = parse_serial_url(url)
        ours.update(options)
        self.target = target
        self._baud = int(ours.pop("baud", 4800))
        self._read_timeout = float(ours.pop("read_timeout_s", 0.05))
        self._write_timeout = float(ours.pop("write_timeout_s", 0.1))
        self._require_checksum = bool(ours.pop("require_checksum", True))
        self._factory = ours.pop("port_factory", None)
        self._flush_on_open = bool(ours.pop("flush_on_open", True))
        self._stale = 0  # bytes still to drop: what the port held before the open
        self._skip_line = False  # the stale bytes ended inside a sentence: drop its rest
        self._stale_framer = NmeaFramer(82)  # counts the stale sentences
        self.framer = NmeaFramer(int(ours.pop("max_length", 82)))
        self.decoder = NmeaDecoder.from_options(ours, require_checksum=self._require_checksum)
        super().__init__(url, **ours)
        self._start()

    def _open(self) -> Any:
        self.framer.reset()
        if self._factory is not None:
            port = self._factory(self.target)
        else:
            port = open_serial(self.target, self._baud, self._read_timeout, self._write_timeout)
        self._stale, self._skip_line = 0, False
        if self._flush_on_open:
            self._stale = stale_after_flush(port)
            self._stale_framer = NmeaFramer(self.framer.max_length)
        return port

    def _read(self, port: Any) -> bool:
        data = port.read(port.in_waiting or 1)
        if data and (self._stale or self._skip_line):
            data = self._drop_stale(data)
        if data:
            self.feed(data, time.perf_counter())
        return True

    def _drop_stale(self, data: bytes) -> bytes:
        """Drop the leading stale bytes of ``data`` (counted by sentence); returns the rest."""
        cut = min(self._stale, len(data))
        old, data = data[:cut], data[cut:]
        self._stale -= cut
        if old:
            n = sum(1 for item in self._stale_framer.feed(old) if isinstance(item, bytes))
            if not self._stale:  # the last stale bytes: do they end inside a sentence?
                tail = old[max(old.rfind(b"\r"), old.rfind(b"\n")) + 1 :]
                self._skip_line = bool(tail)
                n += 1 if b"$" in tail or b"!" in tail else 0
                log.info("%s: dropped the input found on open", self.url)
            if n:
                self._count_reject("stale_on_open", n)
        if self._skip_line and not self._stale:
            ends = [i for i in (data.find(b"\r"), data.find(b"\n")) if i >= 0]
            if not ends:
                return b""
            self._skip_line = False
            data = data[min(ends) + 1 :]
        return data

    def feed(self, data: bytes, received: float) -> None:
        """Frame, decode and deliver a chunk of bytes (the replay source uses it too)."""
        for item in self.framer.feed(data):
            if isinstance(item, str):
                self._deliver(Decoded(reject=item), received)
            else:
                self._deliver(self.decoder.decode(item), received)

    def _write_status(self, port: Any, status: HostStatus) -> bool:
        try:
            port.write((encode_status(status) + "\r\n").encode("ascii"))
        except serial.SerialTimeoutException:  # nobody reads the other end: not a port failure
            with self._tally.lock:
                self._tally.status_errors += 1
            log.debug("%s: status write timed out", self.url)
            return False
        return True

    def _close(self, port: Any) -> None:
        port.close()
