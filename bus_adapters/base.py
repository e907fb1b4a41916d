"""The one base class of every time source, its counters, and the reader-thread machinery.

A source's reader thread owns the port: it opens it, reads, decodes (pure decoders), counts
what it rejects, stamps what it accepts with ``received = time.perf_counter()`` and appends
it to a bounded deque. The render thread calls :meth:`TimeSource.poll` once per frame: it
pops what is there and never waits for the port or for a lock the reader holds while doing
I/O. :meth:`TimeSource.send_status` only stores the newest status; the reader thread writes
it between reads. A port that fails is closed and reopened with exponential backoff, the
state reads ``"reconnecting"`` meanwhile, and the reopen is counted.
"""

from __future__ import annotations

import logging
import threading
import time
from abc import ABC, abstractmethod
from collections import Counter, deque
from dataclasses import dataclass, field, replace
from typing import Any, ClassVar

from .errors import SourceError
from .updates import Decoded, HostStatus, Update
from .values import CLOCK_OPTIONS

log = logging.getLogger(__name__)

STATES = ("starting", "ok", "reconnecting", "ended", "closed")


# Keyword options every threaded source takes (TimeSource and ThreadedSource below);
# each source adds its own and checks a URL's query against the union.
COMMON_OPTIONS = (
    frozenset(
        {
            "max_queue",
            "status_interval_s",
            "status_every_frames",
            "backoff_initial_s",
            "backoff_max_s",
            "must_open",
        }
    )
    | CLOCK_OPTIONS
)


@dataclass(frozen=True)
class SourceCounters:
    """A snapshot of what a source has seen.

    ``rejects``: bad input by reason (``bad_checksum``, ``wrong_length``, ``out_of_range``,
    ``unknown_id``, ``noise``, ``too_long``, ``stale_on_open``...). ``field_rejects``: bad
    fields of frames and sentences whose other fields were kept, by ``KEY.field:reason``
    (``MDA.pressure_hpa:out_of_range``). ``ignored``: well-formed input this product
    does not use, by kind (``GSV``, ``relative_wind``...). ``accepted``: updates by type name.
    ``gaps`` / ``repeats``: CANaerospace message-code discontinuities per identifier.
    ``reopens``: successful reopens after a port failure; ``port_errors``: failures by
    exception type. ``dropped``: updates dropped because nobody polled (queue full).
    ``status_sent`` / ``status_errors``: the back channel to the host.
    """

    rejects: dict[str, int] = field(default_factory=dict)
    field_rejects: dict[str, int] = field(default_factory=dict)
    ignored: dict[str, int] = field(default_factory=dict)
    accepted: dict[str, int] = field(default_factory=dict)
    gaps: dict[int | str, int] = field(default_factory=dict)
    repeats: dict[int | str, int] = field(default_factory=dict)
    reopens: int = 0
    port_errors: dict[str, int] = field(default_factory=dict)
    dropped: int = 0
    status_sent: int = 0
    status_errors: int = 0

    @property
    def rejected(self) -> int:
        return sum(self.rejects.values())

    def as_dict(self) -> dict[str, Any]:
        return {
            "rejects": dict(self.rejects),
            "field_rejects": dict(self.field_rejects),
            "ignored": dict(self.ignored),
            "accepted": dict(self.accepted),
            "gaps": {str(k): v for k, v in self.gaps.items()},
            "repeats": {str(k): v for k, v in self.repeats.items()},
            "reopens": self.reopens,
            "port_errors": dict(self.port_errors),
            "dropped": self.dropped,
            "status_sent": self.status_sent,
            "status_errors": self.status_errors,
        }


class _Tally:
    """Mutable counters, written by the reader thread, snapshot under a short lock."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.rejects: Counter[Any] = Counter()
        self.field_rejects: Counter[Any] = Counter()
        self.ignored: Counter[Any] = Counter()
        self.accepted: Counter[Any] = Counter()
        self.gaps: Counter[Any] = Counter()
        self.repeats: Counter[Any] = Counter()
        self.port_errors: Counter[Any] = Counter()
        self.reopens = 0
        self.dropped = 0
        self.status_sent = 0
        self.status_errors = 0

    def snapshot(self) -> SourceCounters:
        with self.lock:
            return SourceCounters(
                rejects=dict(self.rejects),
                field_rejects=dict(self.field_rejects),
                ignored=dict(self.ignored),
                accepted=dict(self.accepted),
                gaps=dict(self.gaps),
                repeats=dict(self.repeats),
                reopens=self.reopens,
                port_errors=dict(self.port_errors),
                dropped=self.dropped,
                status_sent=self.status_sent,
                status_errors=self.status_errors,
            )


class TimeSource(ABC):
    """What the render thread sees of a time source.

    ``poll()`` (non-blocking, once per frame) returns the updates that arrived since the
    last call, oldest first. ``send_status(status)`` (non-blocking) hands the newest status
    to the back channel, which sends it once per ``status_interval_s`` (default 1 s) or
    every ``status_every_frames`` frames. ``close()`` stops the reader and closes the port
    (also as a context manager). ``counters`` is a :class:`SourceCounters` snapshot;
    ``state`` one of ``"starting"``, ``"ok"``, ``"reconnecting"``, ``"ended"`` (a replay at
    its end), ``"closed"``.
    """

    url: str = ""
    #: The ``[source]`` settings this kind of source takes as options (beyond the common
    #: ``status_interval_s``): the app passes exactly these, so it names no URL scheme.
    #: One of ``node_id``, ``dbc``, ``host_node``, ``ids`` (the CANaerospace profile).
    SETTINGS_OPTIONS: ClassVar[tuple[str, ...]] = ()

    def __init__(
        self,
        *,
        max_queue: int = 65536,
        status_interval_s: float = 1.0,
        status_every_frames: int | None = None,
        **clock_options: Any,
    ):
        unknown = set(clock_options) - CLOCK_OPTIONS
        if unknown:
            raise TypeError(f"unknown source option(s) {sorted(unknown)}")
        self.clock_options: dict[str, Any] = dict(clock_options)
        if max_queue < 1:
            raise ValueError("max_queue must be >= 1")
        if status_every_frames is not None and status_every_frames < 1:
            raise ValueError("status_every_frames must be >= 1")
        self._queue: deque[Update] = deque()
        self._max_queue = max_queue
        self._tally = _Tally()
        self._state = "starting"
        self._status: HostStatus | None = None
        self._status_interval = float(status_interval_s)
        self._status_every = status_every_frames
        self._status_last_wall: float | None = None
        self._status_last_frame: int | None = None

    # ---- render-thread side ----------------------------------------------------------

    def poll(self) -> list[Update]:
        out: list[Update] = []
        pop = self._queue.popleft
        try:
            while True:
                out.append(pop())
        except IndexError:
            pass
        return out

    def send_status(self, status: HostStatus) -> None:
        """Offer the IG's status; sent when due (see the class docstring). Never blocks."""
        if self._status_every is not None:
            last = self._status_last_frame
            if last is not None and 0 <= status.frame - last < self._status_every:
                return
            self._status_last_frame = status.frame
        else:
            now = time.perf_counter()
            last_wall = self._status_last_wall
            if last_wall is not None and now - last_wall < self._status_interval:
                return
            self._status_last_wall = now
        self._status = status

    def _take_status(self) -> HostStatus | None:
        status, self._status = self._status, None
        return status

    @property
    def counters(self) -> SourceCounters:
        return self._tally.snapshot()

    @property
    def state(self) -> str:
        return self._state

    @abstractmethod
    def close(self) -> None: ...

    def __enter__(self) -> TimeSource:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.url!r} {self._state}>"

    # ---- reader-thread side ----------------------------------------------------------

    def _deliver(self, decoded: Decoded, received: float, tracker: Any = None) -> None:
        """Count one decoded frame/sentence and enqueue what it carries."""
        t = self._tally
        with t.lock:
            if decoded.reject is not None:
                t.rejects[decoded.reject] += 1
                log.debug("%s: rejected %s (%s)", self.url, decoded.key, decoded.reject)
            elif decoded.ignored is not None:
                t.ignored[decoded.ignored] += 1
            for name in decoded.field_rejects:
                t.field_rejects[name] += 1
            if tracker is not None and decoded.sequence is not None and decoded.key is not None:
                seen = tracker.observe(decoded.key, decoded.sequence)
                if seen == "gap":
                    t.gaps[decoded.key] += 1
                elif seen == "repeat":
                    t.repeats[decoded.key] += 1
            for update in decoded.updates:
                t.accepted[type(update).__name__] += 1
                if len(self._queue) >= self._max_queue:
                    t.dropped += 1
                    continue
                self._queue.append(replace(update, received=received))

    def _count_reject(self, reason: str, n: int = 1) -> None:
        with self._tally.lock:
            self._tally.rejects[reason] += n


class ThreadedSource(TimeSource):
    """A source whose port is owned by one reader thread, reopened with backoff on failure.

    Subclasses implement ``_open()`` (returns the port; raises on failure), ``_read(port)``
    (one bounded read: decode and ``_deliver``; returns False at the end of a recording),
    ``_write_status(port, status)`` and ``_close(port)``. ``_port_errors`` is the tuple of
    exceptions that mean "the port failed" (anything else is a bug: logged, counted as
    ``internal``, and handled the same way so the thread survives).
    """

    _port_errors: tuple[type[BaseException], ...] = (OSError,)

    def __init__(
        self,
        url: str,
        *,
        backoff_initial_s: float = 0.05,
        backoff_max_s: float = 2.0,
        must_open: bool = True,
        **options: Any,
    ):
        super().__init__(**options)
        self.url = url
        self._backoff_initial = float(backoff_initial_s)
        self._backoff_max = float(backoff_max_s)
        self._stop = threading.Event()
        self._port: Any = None
        self._thread: threading.Thread | None = None
        if must_open:
            try:
                self._port = self._open()
            except self._port_errors as exc:
                raise SourceError(f"cannot open {url}: {exc}") from exc
            self._state = "ok"
        else:
            self._state = "reconnecting"

    def _start(self) -> None:
        self._thread = threading.Thread(
            target=self._run, name=f"simplugin-source {self.url}", daemon=True
        )
        self._thread.start()

    @abstractmethod
    def _open(self) -> Any: ...

    @abstractmethod
    def _read(self, port: Any) -> bool: ...

    @abstractmethod
    def _write_status(self, port: Any, status: HostStatus) -> bool | None:
        """Send ``status``; return False when it was not sent (and counted why)."""

    @abstractmethod
    def _close(self, port: Any) -> None: ...

    def _run(self) -> None:
        backoff = self._backoff_initial
        failed = False  # a port that failed after it was open: its next open is a reopen
        while not self._stop.is_set():
            if self._port is None:
                try:
                    self._port = self._open()
                except Exception as exc:  # any open failure: retry with backoff
                    with self._tally.lock:
                        self._tally.port_errors[type(exc).__name__] += 1
                    log.debug("%s: reopen failed (%s); next try in %.2f s", self.url, exc, backoff)
                    self._stop.wait(backoff)
                    backoff = min(backoff * 2.0, self._backoff_max)
                    continue
                if failed:
                    with self._tally.lock:
                        self._tally.reopens += 1
                    log.warning("%s: reopened", self.url)
                self._state, failed, backoff = "ok", False, self._backoff_initial
            try:
                status = self._take_status()
                if status is not None:
                    self._send(status)
                if not self._read(self._port):
                    self._state = "ended"
                    break
            except Exception as exc:
                if not isinstance(exc, self._port_errors):
                    log.exception("%s: unexpected error in the reader", self.url)
                    name = "internal"
                else:
                    log.warning("%s: port failed: %s; reopening", self.url, exc)
                    name = type(exc).__name__
                with self._tally.lock:
                    self._tally.port_errors[name] += 1
                self._state, failed = "reconnecting", True
                self._safe_close()
                self._stop.wait(backoff)
                backoff = min(backoff * 2.0, self._backoff_max)
        self._safe_close()

    def _send(self, status: HostStatus) -> None:
        try:
            sent = self._write_status(self._port, status)
        except self._port_errors:
            with self._tally.lock:
                self._tally.status_errors += 1
            raise
        if sent is not False:
            with self._tally.lock:
                self._tally.status_sent += 1

    def _safe_close(self) -> None:
        port, self._port = self._port, None
        if port is None:
            return
        try:
            self._close(port)
        except Exception as exc:  # closing a failed port may fail again; nothing to do
            log.debug("%s: close failed: %s", self.url, exc)

    def close(self, timeout: float = 2.0) -> None:
        """Stop the reader thread and close the port (idempotent)."""
        self._stop.set()
        thread = self._thread
        if thread is not None and thread is not threading.current_thread():
            thread.join(timeout)
            if thread.is_alive():
                log.warning("%s: reader thread did not stop within %.1f s", self.url, timeout)
        self._safe_close()  # a stalled read on it, if any, fails and the daemon thread ends
        self._state = "closed"
