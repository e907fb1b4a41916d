"""Recording a bus as it arrives: ``open_source(url, record=FILE)``.

* CAN (``can://``, ``slcan://``): every frame the source receives is written by python-can's
  :class:`can.Logger`, the format chosen by the file's suffix (``.asc``, ``.blf``, candump
  ``.log``, ``.csv``, ``.trc``...), with python-can's receive timestamps.
* NMEA (``serial://``, ``stdin``): the raw bytes as read, one sentence a line, exactly as
  the host wrote them (noise and bad sentences included).

Either kind plays back with ``replay://FILE`` (the pace from the CAN timestamps or from the
ZDA/RMC times). What is recorded is the input before decoding: what the source rejects is
in the file too. The reader thread writes it (the render loop never waits on the file); the
file is flushed after every read and closed when the source closes. A replay or ``none``
has nothing to record (``ValueError``).
"""

from __future__ import annotations

import logging
import threading
from pathlib import Path
from typing import Any, BinaryIO

import can

log = logging.getLogger(__name__)

CAN_SCHEMES = ("can", "slcan")
RAW_SCHEMES = ("serial", "stdin")


class RawRecorder:
    """Bytes to a file, flushed after each chunk (thread-safe)."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self._fh: BinaryIO | None = open(self.path, "wb")  # noqa: SIM115 - closed by close()
        self._lock = threading.Lock()
        self.bytes = 0

    def write(self, data: bytes) -> None:
        with self._lock:
            if self._fh is None or not data:
                return
            self._fh.write(data)
            self._fh.flush()
            self.bytes += len(data)

    def close(self) -> None:
        with self._lock:
            fh, self._fh = self._fh, None
        if fh is not None:
            fh.close()


class CanRecorder:
    """Frames to a python-can log (format from the suffix; thread-safe)."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        try:
            self._logger: Any = can.Logger(str(self.path))
        except ValueError as exc:  # an unknown suffix
            raise ValueError(f"cannot record CAN to {self.path}: {exc}") from None
        self._lock = threading.Lock()
        self.frames = 0

    def write(self, msg: can.Message) -> None:
        with self._lock:
            if self._logger is None:
                return
            self._logger.on_message_received(msg)
            self.frames += 1

    def close(self) -> None:
        with self._lock:
            logger, self._logger = self._logger, None
        if logger is not None:
            logger.stop()


class RecordingBus:
    """A python-can bus whose received frames also go to a :class:`CanRecorder`."""

    def __init__(self, bus: Any, recorder: CanRecorder):
        self._bus = bus
        self._recorder = recorder

    def recv(self, timeout: float | None = None) -> can.Message | None:
        msg = self._bus.recv(timeout=timeout)
        if msg is not None:
            self._recorder.write(msg)
        return msg

    def __getattr__(self, name: str) -> Any:  # send, flush, shutdown...: the bus's own
        return getattr(self._bus, name)


class RecordingPort:
    """A pyserial-like port whose reads also go to a :class:`RawRecorder`."""

    def __init__(self, port: Any, recorder: RawRecorder):
        self._port = port
        self._recorder = recorder

    def read(self, size: int = 1) -> bytes:
        data: bytes = self._port.read(size)
        self._recorder.write(data)
        return data

    def __getattr__(self, name: str) -> Any:  # in_waiting, write, close...: the port's own
        return getattr(self._port, name)


def recording_options(
    scheme: str, url: str, path: str | Path, options: dict[str, Any]
) -> tuple[dict[str, Any], Any]:
    """(the options that make the source ``url`` record to ``path``, the recorder to close
    with the source). Raises ``ValueError`` for a source that has nothing to record."""
    options = dict(options)
    if scheme in CAN_SCHEMES:
        from .can_source import build_bus

        can_recorder = CanRecorder(path)
        inner = options.pop("bus_factory", None)

        def bus_factory(**kwargs: Any) -> RecordingBus:
            kwargs.pop("ignore_config", None)
            return RecordingBus(build_bus(kwargs, inner), can_recorder)

        options["bus_factory"] = bus_factory
        return options, can_recorder
    if scheme == "serial":
        from .serial_source import open_serial, parse_serial_url

        _, query = parse_serial_url(url)
        query.update(options)
        raw = RawRecorder(path)
        inner_port = options.pop("port_factory", None)
        baud = int(query.get("baud", 4800))
        read_timeout = float(query.get("read_timeout_s", 0.05))
        write_timeout = float(query.get("write_timeout_s", 0.1))

        def port_factory(target: str) -> RecordingPort:
            if inner_port is not None:
                port = inner_port(target)
            else:
                port = open_serial(target, baud, read_timeout, write_timeout)
            return RecordingPort(port, raw)

        options["port_factory"] = port_factory
        return options, raw
    if scheme == "stdin":
        raw = RawRecorder(path)
        options["recorder"] = raw
        return options, raw
    raise ValueError(
        f"a {scheme} source has no bus input to record (record a can://, "
        "slcan://, serial:// or stdin source)"
    )
