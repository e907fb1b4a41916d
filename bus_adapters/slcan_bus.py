"""python-can's SLCAN bus with a bounded line buffer.

python-can's ``slcanBus`` collects bytes until a ``\\r`` (or ``\\a``) with no limit, and a
line that is not ASCII makes its ``_read`` raise ``CanOperationError``, which a source takes
for a failed port (closed and reopened, the frames behind it lost). :class:`BoundedSlcanBus`
reads what waits in chunks, splits it into lines, and refuses a line longer than
:data:`MAX_LINE` bytes (dropped as it arrives: memory stays bounded whatever the line's
length) or one that is not ASCII, each by raising :class:`SlcanLineError` (a ``ValueError``
with a ``reason``) from ``recv`` once its end has arrived, after the lines before it. The
lines after it are kept and returned by the next ``recv`` calls, in order. Serial-port
failures still raise ``CanOperationError``.
"""

from __future__ import annotations

import re
from collections import deque
from typing import Any

import serial
from can.exceptions import CanOperationError
from can.interfaces.slcan import slcanBus

# The longest SLCAN line: an extended CAN FD frame, D + 8 id + 1 DLC + 128 hex data + 4
# timestamp + terminator is 142 bytes; replies to commands are shorter.
MAX_LINE = 256
READ_CHUNK = 4096
_TERMINATOR = re.compile(rb"[\r\a]")


class SlcanLineError(ValueError):
    """One SLCAN line refused; ``reason`` is the reject counter's name."""

    def __init__(self, reason: str, message: str):
        super().__init__(message)
        self.reason = reason


class BoundedSlcanBus(slcanBus):
    """See the module docstring. Same arguments as python-can's ``slcanBus``."""

    def __init__(self, *args: Any, **kwargs: Any):
        self._lines: deque[str | SlcanLineError] = deque()
        self._partial = bytearray()
        self._discarding = False  # inside a line over MAX_LINE: drop until its terminator
        super().__init__(*args, **kwargs)

    def _split(self, chunk: bytes) -> None:
        """Append the complete lines of ``chunk`` (after what was pending) to ``_lines``."""
        pos = 0
        for m in _TERMINATOR.finditer(chunk):
            end = m.end()
            piece = chunk[pos:end]
            pos = end
            if self._discarding:
                self._discarding = False
                self._lines.append(
                    SlcanLineError("too_long", f"SLCAN line over {MAX_LINE} bytes dropped")
                )
                continue
            line = bytes(self._partial) + piece
            self._partial.clear()
            if len(line) > MAX_LINE:
                self._lines.append(
                    SlcanLineError("too_long", f"SLCAN line over {MAX_LINE} bytes dropped")
                )
                continue
            try:
                self._lines.append(line.decode("ascii"))
            except UnicodeDecodeError:
                self._lines.append(SlcanLineError("not_ascii", "SLCAN line not ASCII dropped"))
        rest = chunk[pos:]
        if not rest:
            return
        if self._discarding:
            return
        if len(self._partial) + len(rest) > MAX_LINE:
            self._partial.clear()
            self._discarding = True
        else:
            self._partial.extend(rest)

    def _next_line(self) -> str | None:
        if not self._lines:
            return None
        item = self._lines.popleft()
        if isinstance(item, SlcanLineError):
            raise item
        return item

    def _read(self, timeout: float | None) -> str | None:
        line = self._next_line()
        if line is not None:
            return line
        deadline = serial.Timeout(timeout)
        port = self.serialPortOrig
        while True:
            try:
                waiting = port.in_waiting
                chunk = port.read(min(max(1, waiting), READ_CHUNK))
            except Exception as exc:  # what python-can's own _read turns into a port failure
                raise CanOperationError("Could not read from serial device") from exc
            if chunk:
                self._split(chunk)
                line = self._next_line()
                if line is not None:
                    return line
            if deadline.expired():
                return None

    def flush(self) -> None:
        self._lines.clear()
        self._partial.clear()
        self._discarding = False
        super().flush()


def open_slcan(**kwargs: Any) -> BoundedSlcanBus:
    """A :class:`BoundedSlcanBus` from ``can.Bus``-style keywords (``interface`` and
    ``ignore_config`` are dropped: no python-can configuration file is read)."""
    kwargs = {k: v for k, v in kwargs.items() if k not in ("interface", "ignore_config")}
    channel = kwargs.pop("channel", None)
    return BoundedSlcanBus(channel, **kwargs)
