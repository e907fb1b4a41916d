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

**A host that sends no rate** (stock FlightGear: RMC once a second, whole seconds): with
``rate_source="auto"`` (the default) the rate is estimated from successive time messages
until the host sends one (``$PSIMT``, CAN 201); ``"estimate"`` always estimates, ``"host"``
never does. The estimate (:class:`RateEstimator`) keeps the time messages of the last
``rate_window_s`` real seconds and the interval of rates that fits every pair of them (each
host time lies in ``[seconds, seconds + resolution_s]``, each stamp is good to
``rate_jitter_s``): while the current rate fits, it is kept; when it no longer fits but the
messages still agree on some rate, the rate moves there (the integer nearest the middle of
the interval when there is one: 0, 1, 10...); when no single rate fits them all, the host
changed its rate (or its time) between the last two messages, and the estimate restarts from
those two. A 10x speed-up reads 5 (the interval that straddles the change) and then 10.

A freeze at 1x shows first as the same whole second twice, at worst 2 s after the freeze
instant; a running host sends that only when its fraction of a second sat within the stamps'
jitter of zero. So the first repeat is read as a freeze at once (a *provisional* rate 0; a
frozen host's first second on, likewise, as a resume), and the next message confirms it (no
single rate fits any more: the restart) or withdraws it (the host had moved on: the clock
stalled for under a second and slews it back; counted in ``false_holds``). After a withdrawn
freeze, or a skipped second that still fits the rate, the host's fraction is known to sit
at the edge and repeats are not taken provisionally until the host next changes. The clock does not jump on the message that shows a change (the rate from it is
provisional) unless the disagreement is a time step, more than ``step_s`` simulated
seconds; the next message, with a clean rate, jumps if it still has to. A speed-up is
followed with at most one jump; a step is one jump; a small step is slewed.

``latency_s`` is a fixed link latency (real seconds, e.g. a 4800-baud line's 0.2 s for an
RMC): a time message tells the host's time that long ago, so ``rate * latency_s`` is added.

Callers pass ``wall = time.perf_counter()``; tests pass a fake one. Updates stamped with
``received`` (the reader thread's ``perf_counter()``) are extrapolated from then to ``wall``
(only when the two are within ``holdover_s`` of each other: a stamp from another clock
is not trusted).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from datetime import date as Date
from datetime import datetime, timedelta, timezone
from typing import Any

from bus_adapters.updates import MAX_DATE, MIN_DATE, DateUpdate, RateUpdate, TimeUpdate
from bus_adapters.values import CLOCK_OPTIONS

from .clock_rate import RateEstimator
from .timeofday import SECONDS_PER_DAY as DAY

EPOCH = datetime(1970, 1, 1, tzinfo=timezone.utc)
STATES = ("free", "locked", "holdover")
RATE_SOURCES = ("auto", "host", "estimate")
# The clock's own options: the source URL's clock options (bus_adapters.values) less the
# weather's timeout, which the WeatherTracker takes.
CLOCK_KEYS = CLOCK_OPTIONS - {"weather_timeout_s"}


@dataclass(frozen=True)
class ClockReading:
    utc: datetime  # aware, UTC
    rate: float  # the host's time rate (simulated s per real s)
    state: str  # "free" | "locked" | "holdover"
    since_update_s: float | None  # real seconds since the last time message (None: never)
    last_error_s: float  # host minus clock at the last time message, simulated seconds
    slewing: bool  # a correction is still being slewed away
    jumps: int  # how many times the clock jumped
    rate_source: str = "configured"  # "configured" | "host" | "estimated"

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


def rates_first(updates: list[Any]) -> list[Any]:
    """``updates`` (one poll's batch) with the rate messages first, order otherwise kept.

    A time message is extrapolated at the clock's rate over the time it waited in the
    queue; when the rate that came with it (the same burst: ZDA then ``$PSIMT``) is applied
    after it, a batch that waited (the first poll after a slow start) is extrapolated at the
    old rate: a frozen host's time read 0.5 s late becomes 0.5 s ahead, for good.
    """
    if not any(isinstance(u, RateUpdate) for u in updates):
        return updates
    return [u for u in updates if isinstance(u, RateUpdate)] + [
        u for u in updates if not isinstance(u, RateUpdate)
    ]


def in_order(updates: list[Any], wall: float, holdover_s: float) -> list[tuple[float, Any]]:
    """One poll's ``updates``, each with the instant to apply it at: its ``received`` stamp
    where it has one from this clock (not after ``wall``, within ``holdover_s`` of it),
    else ``wall``; in the order of those instants, rates first among the updates of one
    instant (:func:`rates_first`, the sort is stable). A batch that waited (a long frame)
    is then applied as it came: applied all at ``wall``, a batch that straddled a host's
    start took the frozen host's time messages on at the new rate, and the clock slewed
    0.1-0.3 s away over 1-3 s (tests/test_clock_host.py; a rig's channels 1.4-2.9 frames
    apart)."""
    timed = []
    for u in rates_first(updates):
        received = getattr(u, "received", None)
        if received is None or not 0.0 <= wall - received <= holdover_s:
            received = wall
        timed.append((float(received), u))
    return sorted(timed, key=lambda pair: pair[0])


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
        *,
        rate_source: str = "auto",
        rate_window_s: float = 10.0,
        rate_jitter_s: float = 0.1,
        latency_s: float = 0.0,
        step_s: float = 60.0,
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
        if rate_source not in RATE_SOURCES:
            raise ValueError(f"rate_source must be one of {RATE_SOURCES}, not {rate_source!r}")
        if not (math.isfinite(latency_s) and 0.0 <= latency_s <= 10.0):
            raise ValueError("latency_s must be in [0, 10]")
        if not step_s > 0.0:
            raise ValueError("step_s must be > 0")
        self.rate_source = rate_source
        self.latency_s = float(latency_s)
        self.step_s = float(step_s)
        self.estimator = RateEstimator(float(rate_window_s), float(rate_jitter_s))
        self.estimator.rate = float(rate)  # until the messages say otherwise
        self._host_rate_seen = False
        self._rate_from = "configured"
        self._deferred = False  # the last message showed a change and did not jump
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
            if self.rate_source == "estimate":
                return "ignored"
            self._host_rate_seen = True
            self._rate_from = "host"
            if update.rate == self._rate:
                return "ignored"
            self._rate = float(update.rate)
            return "rate"
        if isinstance(update, DateUpdate):
            return self._apply_date(update.date)
        return "ignored"

    def _estimating(self) -> bool:
        return self.rate_source == "estimate" or (
            self.rate_source == "auto" and not self._host_rate_seen
        )

    def _apply_time(self, update: TimeUpdate, wall: float) -> str:
        cur = self._sim
        stamp = wall
        if update.received is not None and abs(wall - update.received) <= self.holdover_s:
            stamp = update.received
        host0 = self._host_seconds(update, cur)
        changed: bool | str = False
        rate_before = self._rate
        if self._estimating():
            rate, changed = self.estimator.add(stamp - self.latency_s, host0, update.resolution_s)
            if rate is not None:
                self._rate, self._rate_from = rate, "estimated"
        # the host's time moved on while the update waited in the queue, and on the line
        ext = self._rate * (wall - stamp + self.latency_s)
        lo = host0 + ext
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
        if changed and (changed == "step" or abs(err) > self.step_s) and not first:
            # a time step, not a rate change: jump now, keep the rate from before it
            self._rate = rate_before
            self.estimator.reset(rate_before)
            self._deferred = False
            self._jump(host0 + self._rate * (wall - stamp + self.latency_s))
            return "jump"
        if changed and not self._deferred and not first:
            # the rate from the message that shows a change is provisional: do not jump
            # on it; the next message (with a clean rate) does if it still has to
            self._deferred = True
            self._slew = err
            return "slew"
        self._deferred = False
        if first or abs(err) > self.slew_limit:
            self._jump(lo)
            return "jump"
        self._slew = err
        return "slew"

    @staticmethod
    def _host_seconds(update: TimeUpdate, cur: float) -> float:
        if update.date is not None:
            return _day_start(update.date) + update.seconds
        host: float = math.floor(cur / DAY) * DAY + update.seconds
        if host - cur > DAY / 2:
            host -= DAY
        elif cur - host > DAY / 2:
            host += DAY
        return host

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
            rate_source=self._rate_from,
        )

    @property
    def rate(self) -> float:
        return self._rate

    @classmethod
    def from_settings(
        cls, start_utc: datetime, clock: Any, overrides: Mapping[str, Any] | None = None
    ) -> SimClock:
        """A clock from a :class:`simplugin.settings.ClockSettings` (``clock``), with a
        source URL's clock options (``overrides``, e.g. ``latency_s``) taking precedence."""
        kw = {name: getattr(clock, name) for name in CLOCK_KEYS if hasattr(clock, name)}
        kw.update({k: v for k, v in (overrides or {}).items() if k in CLOCK_KEYS})
        return cls(start_utc, rate=float(clock.rate), **kw)

    @property
    def slew_limit(self) -> float:
        """The largest disagreement slewed at the current rate, simulated seconds."""
        return max(self.slew_limit_s, self._rate * self.slew_limit_real_s)
