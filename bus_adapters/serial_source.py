"""NMEA 0183 over a serial line: ``serial://SERIAL_URL_OR_DEVICE[?baud=N&...]``.

The target is anything ``serial.serial_for_url`` opens: a device (``serial:///dev/ttyUSB0``),
a pty slave, ``loop://``, ``socket://host:port``, ``rfc2217://...``. Options: ``baud``
(default 4800), ``max_length`` (82), ``require_checksum`` (true), ``read_timeout_s``
(0.05), ``write_timeout_s`` (0.1), ``port_factory`` (keyword only: a callable taking the
target and returning a pyserial-like port, for tests), and the base-class options.
"""

from __future__ import annotations

import logging
import time
from typing import Any

import serial

from .base import COMMON_OPTIONS, ThreadedSource
from .nmea import NmeaFramer, decode_sentence, encode_status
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

    def __init__(self, url: str, **options: Any):
        target, ours = parse_serial_url(url)
        ours.update(options)
        self.target = target
        self._baud = int(ours.pop("baud", 4800))
        self._read_timeout = float(ours.pop("read_timeout_s", 0.05))
        self._write_timeout = float(ours.pop("write_timeout_s", 0.1))
        self._require_checksum = bool(ours.pop("require_checksum", True))
        self._factory = ours.pop("port_factory", None)
        self.framer = NmeaFramer(int(ours.pop("max_length", 82)))
        super().__init__(url, **ours)
        self._start()

    def _open(self) -> Any:
        self.framer.reset()
        if self._factory is not None:
            return self._factory(self.target)
        return open_serial(self.target, self._baud, self._read_timeout, self._write_timeout)

    def _read(self, port: Any) -> bool:
        data = port.read(port.in_waiting or 1)
        if data:
            self.feed(data, time.perf_counter())
        return True

    def feed(self, data: bytes, received: float) -> None:
        """Frame, decode and deliver a chunk of bytes (the replay source uses it too)."""
        for item in self.framer.feed(data):
            if isinstance(item, str):
                self._deliver(Decoded(reject=item), received)
            else:
                decoded = decode_sentence(item, require_checksum=self._require_checksum)
                self._deliver(decoded, received)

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
