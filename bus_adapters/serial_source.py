"""NMEA 0183 over a serial line: ``serial://SERIAL_URL_OR_DEVICE[?baud=N&...]``.

The target is anything ``serial.serial_for_url`` opens: a device (``serial:///dev/ttyUSB0``),
a pty slave, ``loop://``, ``socket://host:port``, ``rfc2217://...``. Options: ``baud``
(default 4800), ``max_length`` (82), ``require_checksum`` (true), ``read_timeout_s``
(0.05), ``write_timeout_s`` (0.1), ``year_ref`` / ``century`` (RMC's year pivot, see
:mod:`bus_adapters.nmea`), ``flush_on_open`` (true), ``port_factory`` (keyword only: a callable taking the
target and returning a pyserial-like port, for tests), and the base-class options.

**Stale input on open.** What the host wrote while nobody read (a port opened minutes after
the simulator started, a USB adapter's buffer, a reopen) is not live: the input buffer is
flushed on every open (``reset_input_buffer``), and if the first read still brings a
backlog (time messages more than a second apart, or more bytes than the line carries in a
second) it is
dropped and counted as ``stale_on_open`` (by sentence). ``flush_on_open=false`` keeps it.
"""

from __future__ import annotations

import logging
import time
from typing import Any

import serial

from .base import COMMON_OPTIONS, ThreadedSource
from .nmea import NmeaDecoder, NmeaFramer, decode_sentence, encode_status
from .updates import Decoded, HostStatus, TimeUpdate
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
        self._fresh = False  # the next read is the first after an open
        self._opened_at = 0.0
        self.framer = NmeaFramer(int(ours.pop("max_length", 82)))
        self.decoder = NmeaDecoder(
            require_checksum=self._require_checksum,
            year_ref=ours.pop("year_ref", None),
            century=ours.pop("century", None),
            position=bool(ours.pop("position", False)),
        )
        super().__init__(url, **ours)
        self._start()

    def _open(self) -> Any:
        self.framer.reset()
        if self._factory is not None:
            port = self._factory(self.target)
        else:
            port = open_serial(self.target, self._baud, self._read_timeout, self._write_timeout)
        if self._flush_on_open:
            reset = getattr(port, "reset_input_buffer", None)
            if reset is not None:
                reset()
            self._fresh = True
        self._opened_at = time.perf_counter()
        return port

    def _read(self, port: Any) -> bool:
        data = port.read(port.in_waiting or 1)
        if self._fresh and data:
            self._fresh = False
            # what is there at once, on top of the first byte
            more = port.in_waiting
            if more:
                data += port.read(more)
            if self._is_backlog(data):
                return True
        if data:
            self.feed(data, time.perf_counter())
        return True

    def _is_backlog(self, data: bytes) -> bool:
        """Count and drop ``data`` if it was written before the port was opened."""
        elapsed = time.perf_counter() - self._opened_at
        framer = NmeaFramer(self.framer.max_length)
        items = [i for i in framer.feed(data) if isinstance(i, bytes)]
        seconds = []
        for item in items:
            decoded = decode_sentence(item, require_checksum=self._require_checksum)
            seconds += [u.seconds for u in decoded.updates if isinstance(u, TimeUpdate)]
        times = len(seconds)
        # live: one burst (the same second in ZDA and RMC), no more than the line carries
        span = max(seconds) - min(seconds) if seconds else 0.0
        line_bytes = self._baud / 10.0 * (elapsed + 1.0)
        if span < 1.5 and len(data) <= line_bytes:
            return False
        self._count_reject("stale_on_open", max(1, len(items)))
        self.framer.reset()
        log.info(
            "%s: dropped %d stale sentences (%d bytes, %d time messages) found on open",
            self.url,
            len(items),
            len(data),
            times,
        )
        return True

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
