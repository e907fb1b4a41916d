"""Non-blocking ambient tables for changing dates (:class:`AmbientProvider`)."""

from __future__ import annotations

import logging
import threading
from concurrent.futures import Future, ThreadPoolExecutor
from datetime import date

from ..scene.model import Airport
from ..sky import SkyLUT, default_lut
from .table import AmbientTable, bake

log = logging.getLogger(__name__)


class AmbientProvider:
    """Non-blocking ambient tables for an airport and changing dates.

    ``table_for(local_date)`` returns at once: the table for that date if it is ready,
    otherwise it starts deriving it on a worker thread (about 2 ms, see
    docs/lighting.md) and returns the nearest ready table meanwhile (a day apart the
    curves differ by a minute or two). Only the very first call, with nothing ready,
    derives synchronously; pass ``initial_date`` to do that in the constructor.
    """

    def __init__(
        self,
        airport: Airport,
        initial_date: date | None = None,
        minutes_per_texel: float = 1.0,
        lut: SkyLUT | None = None,
    ):
        self.airport = airport
        self.minutes_per_texel = minutes_per_texel
        self._lut = lut or default_lut()
        self._ready: dict[date, AmbientTable] = {}
        self._pending: dict[date, Future[AmbientTable]] = {}
        # A plain lock: nothing runs under it that could take it again (no done-callbacks,
        # see _harvest; tests/test_ambient.py forces the worker to finish first).
        self._lock = threading.Lock()
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="ambient-bake")
        if initial_date is not None:
            self._ready[initial_date] = self._bake(initial_date)

    def _bake(self, d: date) -> AmbientTable:
        return bake(self.airport, d, self.minutes_per_texel, self._lut)

    def _harvest(self) -> None:
        """Move finished bakes from pending to ready. Call with the lock held.

        There is deliberately no ``Future.add_done_callback``: a callback runs in the
        calling thread when the future is already done, and it would then try to take
        the lock that ``table_for`` holds (a self-deadlock at the date change, issue 17).
        Finished work is picked up here, by the thread that asks for a table.
        """
        for d, fut in list(self._pending.items()):
            if not fut.done():
                continue
            del self._pending[d]
            exc = fut.exception()
            if exc is None:
                self._ready[d] = fut.result()
                for old in sorted(self._ready, key=lambda x: abs((x - d).days))[8:]:
                    del self._ready[old]
            else:
                log.error("ambient bake for %s failed: %s", d, exc)

    def is_ready(self, local_date: date) -> bool:
        with self._lock:
            self._harvest()
            return local_date in self._ready

    def table_for(self, local_date: date) -> AmbientTable:
        with self._lock:
            self._harvest()
            if local_date in self._ready:
                return self._ready[local_date]
            have = sorted(self._ready, key=lambda x: abs((x - local_date).days))
            if have:
                if local_date not in self._pending:
                    self._pending[local_date] = self._pool.submit(self._bake, local_date)
                return self._ready[have[0]]
        table = self._bake(local_date)  # nothing at all yet: the first call only
        with self._lock:
            self._ready[local_date] = table
        return table

    def wait(self, local_date: date, timeout: float | None = None) -> AmbientTable:
        """Block until the table for ``local_date`` is ready (tests, tools; not a frame)."""
        self.table_for(local_date)
        with self._lock:
            fut = self._pending.get(local_date)
        if fut is not None:
            fut.result(timeout)
        with self._lock:
            self._harvest()
            return self._ready[local_date]

    def close(self) -> None:
        self._pool.shutdown(wait=True)

    def __enter__(self) -> AmbientProvider:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
