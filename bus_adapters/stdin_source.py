"""NMEA 0183 from standard input: ``stdin[?opts]`` (or ``-``, without options).

For a pipe: ``gpspipe -r | simplugin monitor --source -``, ``cat capture.nmea | simplugin
run --source stdin``. The reader thread waits on the file descriptor with ``select`` (so
closing the source never hangs on a read) and frames and decodes it as the serial source
does: options ``max_length`` (82), ``require_checksum`` (true), ``year_ref`` / ``century``,
``position``, and the base-class options. While ``max_queue`` updates wait unpolled the
reader waits (a file piped in as fast as it reads loses nothing; the writer waits). At the
end of the input the state is ``"ended"``. Nothing is sent back (standard input has no
back channel); ``fd`` (keyword only) reads another descriptor.
"""

from __future__ import annotations

import os
import select
import sys
import time
from collections.abc import Sequence
from typing import Any

from .base import COMMON_OPTIONS, ThreadedSource
from .nmea import NmeaDecoder, NmeaFramer
from .updates import Decoded, HostStatus

STDIN_OPTIONS = (
    frozenset({"max_length", "require_checksum", "year_ref", "century", "position"})
    | COMMON_OPTIONS
)
READ_CHUNK = 65536


def parse_stdin_url(url: str) -> dict[str, Any]:
    from .urls import split_url

    if url in ("-", "stdin"):
        return {}
    if not url.startswith("stdin?"):
        raise ValueError(f"not a stdin source: {url!r}")
    _, options = split_url("stdin://" + url[len("stdin") :], "stdin")
    unknown = set(options) - STDIN_OPTIONS
    if unknown:
        raise ValueError(f"unknown stdin option(s) {sorted(unknown)} in {url!r}")
    return options


class StdinSource(ThreadedSource):
    """See the module docstring."""

    _port_errors = (OSError,)
    SETTINGS_OPTIONS = ("year_ref", "position")

    def __init__(self, url: str = "stdin", **options: Any):
        ours = parse_stdin_url(url)
        ours.update(options)
        fd = ours.pop("fd", None)
        self._fd = sys.stdin.fileno() if fd is None else int(fd)
        self._recorder = ours.pop("recorder", None)
        self.framer = NmeaFramer(int(ours.pop("max_length", 82)))
        self.decoder = NmeaDecoder.from_options(
            ours, require_checksum=bool(ours.pop("require_checksum", True))
        )
        super().__init__(url, **ours)
        self._start()

    def _open(self) -> Any:
        os.fstat(self._fd)  # a closed descriptor: OSError, the source cannot open
        return self._fd

    def _read(self, fd: Any) -> bool:
        ready, _, _ = select.select([fd], [], [], 0.05)
        if not ready:
            return True
        data = os.read(fd, READ_CHUNK)
        if not data:  # the end of the input, and a last line without its ending
            items = [i for i in self.framer.feed(b"\n") if isinstance(i, bytes)]
            self._deliver_all(items)
            return False
        if self._recorder is not None:
            self._recorder.write(data)
        return self._deliver_all(self.framer.feed(data))

    def _deliver_all(self, items: Sequence[bytes | str]) -> bool:
        """Deliver ``items``, waiting while the queue is full (a pipe waits for its reader:
        nothing is dropped); True, also when asked to stop meanwhile."""
        for item in items:
            while len(self._queue) >= self._max_queue:
                if self._stop.wait(0.002):
                    return True
            received = time.perf_counter()
            if isinstance(item, str):
                self._deliver(Decoded(reject=item), received)
            else:
                self._deliver(self.decoder.decode(item), received)
        return True

    def _write_status(self, port: Any, status: HostStatus) -> bool:
        return False  # standard input has no back channel

    def _close(self, fd: Any) -> None:
        pass  # standard input is not ours to close
