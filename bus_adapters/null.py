"""``none``: no host. The clock free-runs from its configured start (``none?rate=X`` sends
one :class:`~bus_adapters.updates.RateUpdate` so it runs X times real time)."""

from __future__ import annotations

import time
from typing import Any

from .base import TimeSource
from .updates import HostStatus, RateUpdate


class NullSource(TimeSource):
    """A source that never receives anything; ``send_status`` goes nowhere."""

    def __init__(self, url: str = "none", *, rate: float | None = None, **options: Any):
        super().__init__(**options)
        self.url = url
        self._state = "ok"
        if rate is not None:
            self._queue.append(RateUpdate(float(rate), received=time.perf_counter()))

    def send_status(self, status: HostStatus) -> None:
        """Nothing to send to."""

    def close(self) -> None:
        self._state = "closed"
