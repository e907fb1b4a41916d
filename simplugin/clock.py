"""The simulation clock: pure maths, no I/O, wall time injected.

The host owns the time of day. Between its messages the clock advances at the host's time
rate (0 = frozen). When a time message disagrees with the clock:

* by at most ``slew_limit_s`` simulated seconds (or, at a high time rate, by what the rate
  makes of ``slew_limit_real_s`` real seconds of transport jitter, whichever is larger: at
  x720 a 10 ms scheduling hiccup is 7 simulated seconds): the difference is *slewed* away,
  the clock running a little faster or slower (``slew_rate`` of the rate, never below
  zero), so the reading never goes backwards;
* by more (or the first message, or a host jump): the clock *jumps* to the host's time.

With no time message for more than ``holdover_s`` real seconds the state is ``"holdover"``:
the clock keeps running at the last rate, and the state says so; the next time message
locks it again. Before any time message it is ``"free"``, running from ``start_utc``.

A time message without a date (CANaerospace 1200/200) is placed on the day that puts it
nearest the clock, so midnight rolls the date forward; a date message (1206) that disagrees
moves the clock to that date, except the one-day race at midnight between 1200 and 1206.

Callers pass ``wall = time.perf_counter()``; tests pass a fake one. Updates stamped with
``received`` (the reader thread's ``perf_counter()``) are extrapolated from then to ``wall``
(only when the two are within ``holdover_s`` of each other: a stamp from another clock
is not trusted).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from datetime import date as Date
from datetime import datetime, timedelta, timezone

from bus_adapters.updates import MAX_DATE, MIN_DATE, DateUpdate, RateUpdate, TimeUpdate

from .timeofday import SECONDS_PER_DAY as DAY

EPOCH = datetime(1970, 1, 1, tzinfo=timezone.utc)
STATES = ("free", "locked", "holdover")


@dataclass(frozen=True)
class ClockReading:
    utc: datetime  # aware, UTC
    rate: float  # the host's time rate (simulated s per real s)
    state: str  # "free" | "locked" | "holdover"
    since_update_s: float | None  # real seconds since the last time message (None: never)
    last_error_s: float  # host minus clock at the last time message, simulated seconds
    slewing: bool  # a correction is still being slewed away
    jumps: int  # how many times the clock jumped

    @property
    def seconds_of_day(self) -> float:
        return (
            self.utc.hour * 3600.0
            + self.utc.minute * 60.0
            + self.utc.second
            + (self.utc.microsecond / 1e6)
        )

    @property
    def date(self) -> Date:
        return self.utc.date()


def _epoch_seconds(utc: datetime) -> float:
    if utc.tzinfo is None:
        raise ValueError("start_utc must be timezone-aware (UTC)")
    return (utc - EPOCH).total_seconds()


def _day_start(day: Date) -> float:
    return (day - Date(1970, 1, 1)).days * DAY


class SimClock:
    """See the module docstring. ``apply(update, wall)`` each drained update, ``now(wall)``
    once per frame."""

    def __init__(
        self,
        start_utc: datetime,
        rate: float = 1.0,
        slew_limit_s: float = 2.0,
        holdover_s: float = 3.0,
        slew_rate: float = 0.1,
        slew_limit_real_s: float = 0.1,
    ):
        if not (math.isfinite(rate) and rate >= 0.0):
            raise ValueError(f"rate must be finite and >= 0, not {rate!r}")
        if not slew_limit_s >= 0.0:
            raise ValueError("slew_limit_s must be >= 0")
        if not holdover_s > 0.0:
            raise ValueError("holdover_s must be > 0")
        if not 0.0 < slew_rate <= 1.0:
            raise ValueError("slew_rate must be in (0, 1]")
        if not slew_limit_real_s >= 0.0:
            raise ValueError("slew_limit_real_s must be >= 0")
        self.slew_limit_s = float(slew_limit_s)
        self.slew_limit_real_s = float(slew_limit_real_s)
        self.holdover_s = float(holdover_s)
        self.slew_rate = float(slew_rate)
        self._sim = _epoch_seconds(start_utc)  # simulated epoch seconds at _wall
        self._wall: float | None = None  # anchored by the first call
        self._rate = float(rate)
        self._slew = 0.0  # correction still to apply from _wall on (simulated seconds)
        self._last_time_wall: float | None = None
        self._last_error = 0.0
        self._jumps = 0
        self._floor = -math.inf  # the reading never goes below this until a jump

    # ---- the model -----------------------------------------------------------------

    def _slew_speed(self) -> float:
        """Correction speed in simulated s per real s, in the direction of ``_slew``."""
        speed = self.slew_rate * max(self._rate, 1.0)
        return speed if self._slew > 0.0 else min(speed, self._rate)

    def _at(self, wall: float) -> float:
        if self._wall is None:
            return self._sim
        dt = max(0.0, wall - self._wall)
        base = self._sim + self._rate * dt
        if self._slew == 0.0:
            return base
        speed = self._slew_speed()
        if speed <= 0.0:
            return base
        if dt * speed >= abs(self._slew):
            return base + self._slew
        return base + math.copysign(speed * dt, self._slew)

    def _rebase(self, wall: float) -> None:
        if self._wall is None:
            self._wall = wall
            return
        if wall <= self._wall:
            return
        dt = wall - self._wall
        new = self._at(wall)
        self._slew -= new - (self._sim + self._rate * dt)
        if abs(self._slew) < 1e-9:
            self._slew = 0.0
        self._sim, self._wall = new, wall

    def _jump(self, sim: float) -> None:
        self._sim, self._slew = sim, 0.0
        self._jumps += 1
        self._floor = -math.inf

    # ---- public --------------------------------------------------------------------

    def apply(self, update: object, wall: float) -> str:
        """Take one update into account; returns what it did: ``"jump"``, ``"slew"``,
        ``"rate"``, ``"date"`` or ``"ignored"`` (not a clock update, or nothing to do)."""
        self._rebase(wall)
        if isinstance(update, TimeUpdate):
            return self._apply_time(update, wall)
        if isinstance(update, RateUpdate):
            if update.rate == self._rate:
                return "ignored"
            self._rate = float(update.rate)
            return "rate"
        if isinstance(update, DateUpdate):
            return self._apply_date(update.date)
        return "ignored"

    def _apply_time(self, update: TimeUpdate, wall: float) -> str:
        cur = self._sim
        ext = 0.0  # the host's time moved on while the update waited in the queue
        if update.received is not None and abs(wall - update.received) <= self.holdover_s:
            ext = self._rate * (wall - update.received)
        if update.date is not None:
            host = _day_start(update.date) + update.seconds
        else:
            host = math.floor(cur / DAY) * DAY + update.seconds
            if host - cur > DAY / 2:
                host -= DAY
            elif cur - host > DAY / 2:
                host += DAY
        lo = host + ext
        hi = lo + update.resolution_s
        if cur < lo:
            err = lo - cur
        elif cur > hi:
            err = hi - cur
        else:
            err = 0.0
        self._last_error = err
        first = self._last_time_wall is None
        self._last_time_wall = wall
        if first or abs(err) > self.slew_limit:
            self._jump(lo)
            return "jump"
        self._slew = err
        return "slew"

    def _apply_date(self, day: Date) -> str:
        cur = self._sim
        start = math.floor(cur / DAY) * DAY
        target = _day_start(day)
        if target == start:
            return "ignored"
        tod = cur - start
        window = max(60.0, 5.0 * self._rate)
        if target == start + DAY and DAY - tod <= window:
            return "ignored"  # 1206 ahead of 1200 at midnight: the roll is coming
        if target == start - DAY and tod <= window:
            return "ignored"  # 1206 still on yesterday just after midnight
        self._jump(target + tod)
        return "date"

    def now(self, wall: float) -> ClockReading:
        """The reading at ``wall`` (the first call anchors the start)."""
        if self._wall is None:
            self._wall = wall
        sim = max(self._at(wall), self._floor)
        # the clock stops at the supported dates' ends (a rate can run past them)
        sim = min(max(sim, _day_start(MIN_DATE)), _day_start(MAX_DATE) + DAY - 1e-3)
        self._floor = sim
        if self._last_time_wall is None:
            state, since = "free", None
        else:
            since = max(0.0, wall - self._last_time_wall)
            state = "holdover" if since > self.holdover_s else "locked"
        remaining = self._slew - (
            self._at(wall) - self._sim - self._rate * max(0.0, wall - self._wall)
        )
        return ClockReading(
            utc=EPOCH + timedelta(seconds=sim),
            rate=self._rate,
            state=state,
            since_update_s=since,
            last_error_s=self._last_error,
            slewing=abs(remaining) > 1e-9,
            jumps=self._jumps,
        )

    @property
    def rate(self) -> float:
        return self._rate

    @property
    def slew_limit(self) -> float:
        """The largest disagreement slewed at the current rate, simulated seconds."""
        return max(self.slew_limit_s, self._rate * self.slew_limit_real_s)
