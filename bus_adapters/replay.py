"""Replay a recording: ``replay://FILE[?speed=X&loop=false&format=auto]``.

NMEA text (one sentence a line, ``#`` lines skipped, any line ending) or any python-can log
format (``.asc``, ``.blf``, ``.csv``, candump ``.log``, ``.trc``...; decoded with the CAN
profile). ``format=auto`` looks at the first line that is not a comment: ``$`` or ``!``
means NMEA. ``speed=1`` (default) replays at the recorded pace, ``speed=10`` ten times
faster, ``speed=0`` as fast as the consumer takes it (the replay waits while more than half
of ``max_queue`` is unpolled: a recording loses nothing). The pace comes from the CAN
timestamps or, for NMEA, from the times in the ZDA/RMC sentences; a recorded clock that
steps back (or forward by more than ``max_gap_s``, 10 s) is replayed without waiting, so the
consumer sees the jump as the host made it. ``interval_s=1`` paces NMEA by message count
instead (each time message one second after the one before, as FlightGear wrote them while
its clock was frozen or at 10x). At the end the state is ``"ended"`` (or the file
starts again with ``loop=true``).
"""

from __future__ import annotations

import logging
import math
import time
import zlib
from collections.abc import Iterator
from datetime import date as Date
from pathlib import Path
from typing import Any, BinaryIO

import can

from .base import ThreadedSource
from .canaerospace import PROFILE_OPTIONS as CAN_PROFILE_OPTIONS
from .canaerospace import CanAerospaceProfile, SequenceTracker
from .nmea import NmeaDecoder, NmeaFramer
from .updates import Decoded, HostStatus, TimeUpdate
from .urls import pop_ids, split_url

log = logging.getLogger(__name__)

PROFILE_OPTIONS = (*CAN_PROFILE_OPTIONS, "ids", "profile")
MAX_LINE_BYTES = 64 * 1024  # an NMEA sentence is 82 bytes; longer lines are dropped


def _bounded_lines(fh: BinaryIO, limit: int) -> Iterator[bytes | None]:
    """Lines of ``fh`` (with their ending), ``None`` for a line over ``limit`` bytes, which
    is skipped without ever holding more than ``limit`` bytes of it."""
    while True:
        line = fh.readline(limit)
        if not line:
            return
        if len(line) == limit and not line.endswith(b"\n"):
            while True:  # the rest of the long line, in pieces
                more = fh.readline(limit)
                if not more or more.endswith(b"\n"):
                    break
            yield None
            continue
        yield line


def sniff_format(path: Path) -> str:
    with open(path, "rb") as fh:
        for raw in _bounded_lines(fh, MAX_LINE_BYTES):
            if raw is None:
                continue
            line = raw.strip()
            if not line or line.startswith(b"#"):
                continue
            return "nmea" if line[:1] in (b"$", b"!") else "can"
    return "nmea"


class ReplaySource(ThreadedSource):
    """See the module docstring."""

    _port_errors = (OSError,)
    # a CAN log needs the profile; an NMEA one the year pivot and whether to decode positions
    SETTINGS_OPTIONS = ("node_id", "dbc", "host_node", "ids", "year_ref", "position")
    BATCH = 256  # items per reader-loop turn, so close() and the status stay responsive

    def __init__(self, url: str, **options: Any):
        target, query = split_url(url, "replay")
        ids = pop_ids(query)
        if ids:
            query["ids"] = ids
        query.update(options)
        self.path = Path(target)
        if not self.path.is_file():
            raise ValueError(f"no such recording: {self.path}")
        self.speed = float(query.pop("speed", 1.0))
        if not (math.isfinite(self.speed) and self.speed >= 0.0):
            raise ValueError(f"speed must be >= 0, not {self.speed}")
        self.loop = bool(query.pop("loop", False))
        self.max_gap_s = float(query.pop("max_gap_s", 10.0))
        # NMEA paced by message count, not by the host's clock: each time message this many
        # seconds after the one before (a host that froze or ran 10x still wrote once a
        # real second); 0 = by the recorded host time
        self.interval_s = float(query.pop("interval_s", 0.0))
        self._n_times = 0
        fmt = query.pop("format", "auto")
        if fmt not in ("auto", "nmea", "can"):
            raise ValueError(f"format must be auto, nmea or can, not {fmt!r}")
        self.format = sniff_format(self.path) if fmt == "auto" else fmt
        self.require_checksum = bool(query.pop("require_checksum", True))
        self._decoder_args = {
            k: query.pop(k) for k in ("year_ref", "century", "position") if k in query
        }
        max_length = int(query.pop("max_length", 82))
        profile_opts = {k: query.pop(k) for k in list(query) if k in PROFILE_OPTIONS}
        self.profile = None
        if self.format == "can":
            self.profile = profile_opts.pop("profile", None) or CanAerospaceProfile(**profile_opts)
        self._tracker = SequenceTracker()
        self._framer = NmeaFramer(max_length)
        self._items = None
        self._t_prev: float | None = None
        self._target = 0.0
        super().__init__(url, **query)
        self._start()

    # ---- the "port" is an iterator over (recorded time or None, Decoded) ---------------

    def _open(self) -> Any:
        self._items_this_pass = 0
        self._t_prev = None
        self._tracker.reset()
        self._framer.reset()
        if self.format == "nmea":
            return self._nmea_items()
        return self._can_items(can.LogReader(str(self.path)))  # unknown suffix: ValueError

    def _nmea_items(self) -> Iterator[tuple[float | None, Decoded]]:
        decoder = NmeaDecoder(require_checksum=self.require_checksum, **self._decoder_args)
        with open(self.path, "rb") as fh:
            for raw in _bounded_lines(fh, MAX_LINE_BYTES):
                if raw is None:  # a line over MAX_LINE_BYTES: dropped, memory stays bounded
                    yield None, Decoded(reject="too_long")
                    continue
                if raw.lstrip().startswith(b"#"):
                    continue
                for item in self._framer.feed(raw):
                    if isinstance(item, str):
                        yield None, Decoded(reject=item)
                        continue
                    decoded = decoder.decode(item)
                    yield _recorded_time(decoded), decoded
            for item in self._framer.feed(b"\n"):  # a last line without its line ending
                if isinstance(item, bytes):
                    decoded = decoder.decode(item)
                    yield _recorded_time(decoded), decoded

    def _can_items(self, reader: Any) -> Iterator[tuple[float | None, Decoded]]:
        try:
            for msg in reader:
                if msg.is_error_frame:
                    yield msg.timestamp, Decoded(reject="error_frame")
                elif msg.is_remote_frame:
                    yield msg.timestamp, Decoded(reject="remote_frame")
                else:
                    assert self.profile is not None  # a CAN log has its profile
                    yield (
                        msg.timestamp,
                        self.profile.decode(
                            msg.arbitration_id, msg.data, is_extended_id=msg.is_extended_id
                        ),
                    )
        finally:
            stop = getattr(reader, "stop", None)
            if stop is not None:
                stop()

    def _read(self, items: Any) -> bool:
        for _ in range(self.BATCH):
            while self.speed == 0.0 and len(self._queue) > self._max_queue // 2:
                if self._stop.wait(0.002):
                    return True
            try:
                recorded, decoded = next(items)
            except StopIteration:
                if not self.loop:
                    return False
                if self._items_this_pass == 0:  # an empty recording: nothing to loop over
                    log.warning("%s: the recording is empty; not looping", self.url)
                    return False
                self._safe_close()
                self._port = self._open()
                return True
            except (OSError, ValueError, EOFError, zlib.error, can.CanError) as exc:
                # a corrupt or truncated log ends the replay (reopening would replay the
                # start again); what came before it was delivered
                log.warning("%s: cannot read on: %s", self.url, exc)
                self._count_reject("corrupt_log")
                return False
            if recorded is not None and self.interval_s > 0.0 and self.format == "nmea":
                self._n_times += 1
                recorded = self._n_times * self.interval_s
            self._items_this_pass += 1
            if self.speed > 0.0 and recorded is not None and not self._pace(recorded):
                return True
            self._deliver(decoded, time.perf_counter(), self._tracker)
        return True

    def _pace(self, recorded: float) -> bool:
        """Wait until ``recorded`` is due; False if asked to stop meanwhile."""
        now = time.perf_counter()
        prev, self._t_prev = self._t_prev, recorded
        if prev is None or not 0.0 < recorded - prev <= self.max_gap_s:
            self._target = now
            return True
        self._target = max(self._target + (recorded - prev) / self.speed, now - 0.25)
        while True:
            remaining = self._target - time.perf_counter()
            if remaining <= 0.0:
                return True
            if self._stop.wait(min(remaining, 0.05)):
                return False

    def _write_status(self, port: Any, status: HostStatus) -> bool:
        return False  # a recording has no host to tell

    def _close(self, items: Any) -> None:
        items.close()


def _recorded_time(decoded: Decoded) -> float | None:
    for update in decoded.updates:
        if isinstance(update, TimeUpdate):
            day = update.date or Date(1970, 1, 1)
            return (day - Date(1970, 1, 1)).days * 86400.0 + update.seconds
    return None
