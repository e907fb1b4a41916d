"""The keyframes t2..t7 of paper Eq. 6 in seconds of the airport's local day: from the
sun, the paper's fixed times, or explicit times (see :mod:`simplugin.sun`)."""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, replace
from datetime import date, datetime, time, timedelta, timezone
from functools import lru_cache
from typing import Any
from zoneinfo import ZoneInfo

import numpy as np
from astral import sun as _astral

from ..scene.model import Airport
from ..timeofday import SECONDS_PER_DAY as DAY_S
from ..timeofday import local_seconds, parse_hhmm
from .position import _check_aware, _observer, geometric_elevation, refraction_deg

log = logging.getLogger(__name__)

SUNRISE_ELEVATION_DEG = -0.833  # centre of the sun at sunrise/sunset (geometric)
T4_T6_ELEVATION_DEG = 10.0  # t4 (rising) and t6 (setting)
PAPER_KEYFRAMES = {"t2": "05:30", "t4": "07:30", "t6": "18:30", "t7": "20:30"}


@dataclass(frozen=True)
class Keyframes:
    """t2 <= t4 <= t6 <= t7 <= t2 + 86400, in seconds of the local clock day."""

    t2: float
    t4: float
    t6: float
    t7: float
    mode: str  # "sun" | "paper" | "explicit"
    local_date: date
    timezone: str
    t2_utc: datetime | None = None
    t4_utc: datetime | None = None
    t6_utc: datetime | None = None
    t7_utc: datetime | None = None
    sunrise_utc: datetime | None = None  # None where it does not happen that day
    sunset_utc: datetime | None = None
    noon_utc: datetime | None = None  # highest sun of the local day
    noon_elevation_deg: float = float("nan")  # apparent
    polar: str = ""  # "", "day" or "night" (sun mode only)

    def as_tuple(self) -> tuple[float, float, float, float]:
        return (self.t2, self.t4, self.t6, self.t7)

    def night_weight(self, t: float) -> float:
        """Weight of nightTex at local second ``t`` (Eq. 6); 1 - this is dayDiff's."""
        tt = float(t) % DAY_S
        if tt < self.t2:
            tt += DAY_S
        elif self.t2 < 0 and tt >= self.t2 + DAY_S:  # shifted (keyframes_at): wrap back
            tt -= DAY_S
        if tt >= self.t7:
            return 1.0
        if tt < self.t4:
            return (self.t4 - tt) / (self.t4 - self.t2)
        if tt < self.t6:
            return 0.0
        return (tt - self.t6) / (self.t7 - self.t6)


def _local_midnight_utc(local_date: date, tz: ZoneInfo) -> datetime:
    return datetime.combine(local_date, time(0, 0), tzinfo=tz).astimezone(timezone.utc)


def _local_seconds(utc: datetime, local_date: date, tz: ZoneInfo) -> float:
    """Wall-clock seconds since local midnight of ``local_date`` (may be < 0 or > 86400)."""
    local = utc.astimezone(tz).replace(tzinfo=None)
    return (local - datetime.combine(local_date, time(0, 0))).total_seconds()


def _parse_hhmm(s: str) -> float:
    try:
        return parse_hhmm(s)
    except ValueError:
        raise ValueError(f"keyframe time must be 'HH:MM' or 'HH:MM:SS', got {s!r}") from None


def _utc_of_local(local_date: date, secs: float, tz: ZoneInfo) -> datetime:
    local = datetime.combine(local_date, time(0, 0)) + timedelta(seconds=secs)
    return local.replace(tzinfo=tz).astimezone(timezone.utc)


class _Track:
    """Geometric elevation around one local day: a coarse grid plus refined crossings."""

    STEP_S = 300.0

    def __init__(self, lat: float, lon: float, start_utc: datetime, hours: float = 50.0):
        self.obs = _observer(lat, lon)
        self.start = start_utc
        n = int(hours * 3600 / self.STEP_S) + 1
        self.s = np.arange(n) * self.STEP_S
        self.e = np.array([self.elev(x) for x in self.s])

    def elev(self, s: float) -> float:
        t = self.start + timedelta(seconds=float(s))
        return float(_astral.elevation(self.obs, t, with_refraction=False))

    def crossings(self, level: float, rising: bool, lo: float, hi: float) -> list[float]:
        """Seconds (from start) where the elevation crosses ``level`` in [lo, hi)."""
        d = self.e - level
        if rising:
            idx = np.nonzero((d[:-1] < 0) & (d[1:] >= 0))[0]
        else:
            idx = np.nonzero((d[:-1] >= 0) & (d[1:] < 0))[0]
        out = []
        for i in idx:
            a, b = float(self.s[i]), float(self.s[i + 1])
            fa = self.elev(a) - level
            while b - a > 0.05:  # bisection to 0.05 s (about 13 steps)
                m = 0.5 * (a + b)
                fm = self.elev(m) - level
                if (fm < 0) == (fa < 0):
                    a, fa = m, fm
                else:
                    b = m
            r = 0.5 * (a + b)
            if lo <= r < hi:
                out.append(r)
        return out

    def maximum(self, lo: float, hi: float) -> float:
        """Time of the highest sun in [lo, hi] (grid, then golden-section to 0.5 s)."""
        m = (self.s >= lo) & (self.s <= hi)
        i = int(np.argmax(np.where(m, self.e, -1e9)))
        a = max(lo, float(self.s[max(i - 1, 0)]))
        b = min(hi, float(self.s[min(i + 1, len(self.s) - 1)]))
        g = (math.sqrt(5.0) - 1.0) / 2.0
        c, d = b - g * (b - a), a + g * (b - a)
        fc, fd = self.elev(c), self.elev(d)
        while b - a > 0.5:
            if fc > fd:
                b, d, fd = d, c, fc
                c = b - g * (b - a)
                fc = self.elev(c)
            else:
                a, c, fc = c, d, fd
                d = a + g * (b - a)
                fd = self.elev(d)
        return 0.5 * (a + b)


def _sun_keyframes(airport: Airport, local_date: date, tz: ZoneInfo) -> dict[str, Any]:
    start = _local_midnight_utc(local_date, tz)
    end = _local_midnight_utc(local_date + timedelta(days=1), tz)
    day_len = (end - start).total_seconds()  # 82800/86400/90000 on DST days
    tr = _Track(airport.lat, airport.lon, start)
    lvl, hi_lvl = SUNRISE_ELEVATION_DEG, T4_T6_ELEVATION_DEG

    def utc(s: float | None) -> datetime | None:
        return None if s is None else start + timedelta(seconds=s)

    rises = tr.crossings(lvl, True, 0.0, day_len)
    sets_today = tr.crossings(lvl, False, 0.0, day_len)
    noon = tr.maximum(0.0, day_len)
    out: dict[str, Any] = {
        "sunrise_utc": utc(rises[0]) if rises else None,
        "sunset_utc": utc(sets_today[-1]) if sets_today else None,
        "noon_utc": utc(noon),
        "polar": "",
    }
    if rises:
        s2 = rises[0]
        later_sets = tr.crossings(lvl, False, s2, s2 + DAY_S)
        s7 = later_sets[0] if later_sets else None
        end7 = s7 if s7 is not None else s2 + DAY_S
        ups = tr.crossings(hi_lvl, True, s2, end7)
        if ups:
            s4 = ups[0]
            downs = tr.crossings(hi_lvl, False, s4, end7)
            s6 = downs[0] if downs and s7 is not None else end7
        elif s7 is None:  # rises into a polar day: day from sunrise on, as in polar day
            s4, s6 = s2, end7
        else:  # never reaches +10 deg: peak and back
            s4 = s6 = tr.maximum(s2, end7)
        out.update(t2=s2, t4=s4, t6=s6, t7=end7, t7_none=s7 is None)
        out["sunset_utc"] = utc(s7)  # the first set after sunrise (None: up for 24 h)
    elif sets_today:  # up at midnight, sets, does not rise again this day
        s7 = sets_today[0]
        downs = tr.crossings(hi_lvl, False, 0.0, s7)
        s6 = downs[0] if downs else 0.0
        out.update(t2=0.0, t4=0.0, t6=s6, t7=s7, t2_none=True)
    elif tr.e[0] > lvl:
        out.update(t2=0.0, t4=0.0, t6=DAY_S, t7=DAY_S, polar="day")
    else:
        out.update(t2=0.0, t4=0.0, t6=0.0, t7=0.0, polar="night")
    out["start"] = start
    return out


def keyframes_for(
    airport: Airport, local_date: date, mode: str | dict[str, str] = "sun"
) -> Keyframes:
    """Keyframes t2, t4, t6, t7 for ``airport`` on the local calendar date ``local_date``.

    ``mode`` is ``"sun"``, ``"paper"`` or a dict of local ``"HH:MM"`` times with keys
    t2, t4, t6, t7 (see the module docstring for the definitions). Never raises for
    polar day or night; raises ``ValueError`` for a bad mode or bad times.
    """
    tz = ZoneInfo(airport.timezone)
    start = _local_midnight_utc(local_date, tz)
    if mode == "sun":
        k = _sun_keyframes(airport, local_date, tz)

        def loc(key: str) -> float:
            return _local_seconds(start + timedelta(seconds=k[key]), local_date, tz)

        ts = [loc(key) for key in ("t2", "t4", "t6", "t7")]
        if k["polar"] == "day":
            ts = [0.0, 0.0, DAY_S, DAY_S]
        elif k["polar"] == "night":
            ts = [0.0] * 4
        ts = [min(max(x, ts[0]), ts[0] + DAY_S) for x in ts]
        for i in range(1, 4):
            ts[i] = max(ts[i], ts[i - 1])
        utcs = [
            None
            if (k["polar"] or (key == "t2" and k.get("t2_none")))
            else start + timedelta(seconds=k[key])
            for key in ("t2", "t4", "t6", "t7")
        ]
        if k.get("t7_none"):
            utcs[3] = None
        mode_name = "sun"
        sunrise, sunset, noon_utc = k["sunrise_utc"], k["sunset_utc"], k["noon_utc"]
        polar = k["polar"]
    else:
        if mode == "paper":
            times, mode_name = PAPER_KEYFRAMES, "paper"
        elif isinstance(mode, dict):
            times, mode_name = mode, "explicit"
        else:
            raise ValueError(f"keyframes mode must be 'sun', 'paper' or a dict, got {mode!r}")
        missing = {"t2", "t4", "t6", "t7"} - set(times)
        if missing:
            raise ValueError(f"explicit keyframes need t2, t4, t6, t7; missing {sorted(missing)}")
        raw = [_parse_hhmm(times[key]) for key in ("t2", "t4", "t6", "t7")]
        ts = [raw[0]] + [raw[0] + (x - raw[0]) % DAY_S for x in raw[1:]]
        if not ts[0] <= ts[1] <= ts[2] <= ts[3]:
            raise ValueError(f"keyframes must be in the order t2, t4, t6, t7: {dict(times)}")
        utcs = [_utc_of_local(local_date, x, tz) for x in ts]
        k = _sun_keyframes(airport, local_date, tz)
        sunrise, sunset, noon_utc, polar = k["sunrise_utc"], k["sunset_utc"], k["noon_utc"], ""
    noon_geo = geometric_elevation(noon_utc, airport.lat, airport.lon)
    return Keyframes(
        t2=float(ts[0]),
        t4=float(ts[1]),
        t6=float(ts[2]),
        t7=float(ts[3]),
        mode=mode_name,
        local_date=local_date,
        timezone=airport.timezone,
        t2_utc=utcs[0],
        t4_utc=utcs[1],
        t6_utc=utcs[2],
        t7_utc=utcs[3],
        sunrise_utc=sunrise,
        sunset_utc=sunset,
        noon_utc=noon_utc,
        noon_elevation_deg=noon_geo + refraction_deg(noon_geo),
        polar=polar,
    )


def keyframes_at(utc: datetime, airport: Airport, mode: str | dict[str, str] = "sun") -> Keyframes:
    """The keyframes in effect at ``utc``: today's, or yesterday's while its dusk lasts.

    Where the sun sets after local midnight (Iceland, northern Norway in summer) the
    previous local day's dusk blend is still running in the first minutes of the new
    day; then this returns that day's keyframes shifted by -86400 s (so ``t2 < 0``), and
    the night weight stays continuous across midnight. Memoised per date.
    """
    utc = _check_aware(utc)
    t, local_date = local_seconds(utc, airport.timezone)
    return keyframes_on(t, local_date, airport, mode)


def keyframes_on(
    t_local_s: float, local_date: date, airport: Airport, mode: str | dict[str, str] = "sun"
) -> Keyframes:
    """:func:`keyframes_at` for a local clock time already known (seconds of day and date):
    the frame composer computes them once per frame and passes them here."""
    t = t_local_s
    today = keyframes_cached(airport, local_date, mode)
    if t < today.t2:
        prev = keyframes_cached(airport, local_date - timedelta(days=1), mode)
        if prev.t7 > t + DAY_S and prev.t7 > prev.t6:
            return replace(
                prev, t2=prev.t2 - DAY_S, t4=prev.t4 - DAY_S, t6=prev.t6 - DAY_S,
                t7=prev.t7 - DAY_S
            )  # fmt: skip
    return today


@lru_cache(maxsize=64)
def _cached(
    lat: float, lon: float, tz: str, local_date: date, mode_key: str | tuple[tuple[str, str], ...]
) -> Keyframes:
    mode = dict(mode_key) if isinstance(mode_key, tuple) else mode_key
    return keyframes_for(Airport(lat=lat, lon=lon, timezone=tz), local_date, mode)


def keyframes_cached(
    airport: Airport, local_date: date, mode: str | dict[str, str] = "sun"
) -> Keyframes:
    """:func:`keyframes_for` memoised per (place, date, mode): cheap to call every frame."""
    key = tuple(sorted(mode.items())) if isinstance(mode, dict) else mode
    return _cached(airport.lat, airport.lon, airport.timezone, local_date, key)
