"""The settings' value checkers: each takes a raw value (from TOML or a flag) and returns
the typed value, or raises ValueError with a short reason (the loader adds file, table and
key)."""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Mapping
from datetime import date
from typing import Any

from bus_adapters.values import ROLES

from ..timeofday import check_seconds, parse_hhmm

POLICIES = ("report", "adapt", "strict")
DISPLAY_MODES = ("auto", "window", "offscreen")
KEYFRAME_KEYS = ("t2", "t4", "t6", "t7")

# ----------------------------------------------------------------------------- checkers
# Each takes the raw value (from TOML or a flag) and returns the typed value, or raises
# ValueError with a short reason; the loader adds file, table and key.


def _bool(v: Any) -> bool:
    if isinstance(v, bool):
        return v
    raise ValueError("must be true or false")


def _int(lo: int | None = None, hi: int | None = None) -> Callable[[Any], int]:
    def check(v: Any) -> int:
        if isinstance(v, bool) or not isinstance(v, int):
            raise ValueError("must be an integer")
        if (lo is not None and v < lo) or (hi is not None and v > hi):
            raise ValueError(f"must be {_range_text(lo, hi)}")
        return int(v)

    return check


def _float(
    lo: float | None = None, hi: float | None = None, *, lo_open: bool = False
) -> Callable[[Any], float]:
    def check(v: Any) -> float:
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise ValueError("must be a number")
        x = float(v)
        if not math.isfinite(x):
            raise ValueError("must be a finite number")
        if lo is not None and (x < lo or (lo_open and x == lo)):
            raise ValueError(f"must be {'>' if lo_open else '>='} {lo:g}")
        if hi is not None and x > hi:
            raise ValueError(f"must be <= {hi:g}")
        return x

    return check


def _range_text(lo: float | None, hi: float | None) -> str:
    if lo is not None and hi is not None:
        return f"{lo} to {hi}"
    return f">= {lo}" if lo is not None else f"<= {hi}"


def _str(v: Any) -> str:
    if not isinstance(v, str):
        raise ValueError("must be a string")
    return v


def _opt_str(v: Any) -> str | None:
    if v is None:
        return None
    s = _str(v)
    return s or None


def _choice(*choices: str) -> Callable[[Any], str]:
    def check(v: Any) -> str:
        if not isinstance(v, str) or v not in choices:
            raise ValueError(f"must be one of {', '.join(choices)}")
        return v

    return check


def _opt(check: Callable[[Any], Any]) -> Callable[[Any], Any]:
    def wrapped(v: Any) -> Any:
        if v is None or v == "":
            return None
        return check(v)

    return wrapped


def _url(v: Any) -> str:
    s = _str(v).strip()
    if not s:
        raise ValueError('must not be empty (use "none" for no host)')
    return s


def _size(v: Any) -> tuple[int, int]:
    if isinstance(v, str):
        m = re.match(r"^\s*(\d+)\s*[xX]\s*(\d+)\s*$", v)
        if not m:
            raise ValueError('must be "WIDTHxHEIGHT", e.g. "1280x720"')
        w, h = int(m.group(1)), int(m.group(2))
    elif isinstance(v, (list, tuple)) and len(v) == 2 and all(type(x) is int for x in v):
        w, h = int(v[0]), int(v[1])
    else:
        raise ValueError('must be "WIDTHxHEIGHT" or [width, height]')
    if not (1 <= w <= 8192 and 1 <= h <= 8192):
        raise ValueError("each side must be 1 to 8192 pixels")
    return (w, h)


_TIME_MSG = 'must be a local time "HH:MM" or "HH:MM:SS" (00:00 to 23:59:59)'


def _floats(n: int, lo: float, hi: float) -> Callable[[Any], tuple[float, ...]]:
    def check(v: Any) -> tuple[float, ...]:
        if not isinstance(v, (list, tuple)) or len(v) != n:
            raise ValueError(f"must be a list of {n} numbers")
        return tuple(_float(lo, hi)(x) for x in v)

    return check


def _hhmm_text(v: Any) -> str:
    """A local "HH:MM[:SS]" kept as text (the keyframe tables)."""
    s = _str(v).strip()
    try:
        parse_hhmm(s)
    except ValueError:
        raise ValueError(_TIME_MSG) from None
    return s


def _clock_time(v: Any) -> float:
    """A local time of day as seconds: "HH:MM[:SS]" text, or a number of seconds (a flag)."""
    if isinstance(v, int | float) and not isinstance(v, bool):
        try:
            return check_seconds(v)
        except ValueError:
            raise ValueError(f"{_TIME_MSG}, or seconds 0 to 86400") from None
    return parse_hhmm(_hhmm_text(v))


def _date(v: Any) -> date | None:
    if v is None or v == "":
        return None
    if isinstance(v, date):
        return _supported_date(v)
    if isinstance(v, str):
        try:
            return _supported_date(date.fromisoformat(v.strip()))
        except ValueError as exc:
            if "supported" in str(exc):
                raise
    raise ValueError('must be a date "YYYY-MM-DD" (or a TOML date)')


def _supported_date(d: date) -> date:
    from bus_adapters.updates import MAX_DATE, MIN_DATE

    if not MIN_DATE <= d <= MAX_DATE:
        raise ValueError(f"{d} is outside the supported dates {MIN_DATE} to {MAX_DATE}")
    return d


def _timezone(v: Any) -> str | None:
    if v is None or v == "":
        return None
    s = _str(v)
    from zoneinfo import ZoneInfo, ZoneInfoNotFoundError

    try:
        ZoneInfo(s)
    except (ZoneInfoNotFoundError, ValueError, OSError):  # "Europe" is a folder: OSError
        raise ValueError(f"unknown time zone {s!r} (an IANA name such as Europe/Vienna)") from None
    return s


def _keyframes(v: Any) -> str | dict[str, str]:
    if isinstance(v, str):
        if v not in ("sun", "paper"):
            raise ValueError('must be "sun", "paper" or a table of t2, t4, t6, t7 times')
        return v
    if isinstance(v, Mapping):
        keys = set(v)
        if keys != set(KEYFRAME_KEYS):
            missing = sorted(set(KEYFRAME_KEYS) - keys)
            extra = sorted(keys - set(KEYFRAME_KEYS))
            raise ValueError(
                "a keyframe table needs exactly t2, t4, t6, t7"
                + (f"; missing {', '.join(missing)}" if missing else "")
                + (f"; unknown {', '.join(extra)}" if extra else "")
            )
        out = {k: _hhmm_text(v[k]) for k in KEYFRAME_KEYS}
        secs = [parse_hhmm(out[k]) for k in KEYFRAME_KEYS]
        if not secs[0] <= secs[1] <= secs[2] <= secs[3]:
            raise ValueError("keyframes must be in order t2 <= t4 <= t6 <= t7")
        return out
    raise ValueError('must be "sun", "paper" or a table of t2, t4, t6, t7 times')


def _ids(v: Any) -> dict[str, int]:
    if not isinstance(v, Mapping):
        raise ValueError("must be a table of role = CAN identifier")
    out = {}
    for role, ident in v.items():
        if role not in ROLES:
            raise ValueError(f"unknown role {role!r}; roles: {', '.join(ROLES)}")
        if isinstance(ident, bool) or not isinstance(ident, int) or not 0 <= ident <= 0x1FFFFFFF:
            raise ValueError(f"identifier for {role!r} must be an integer 0 to 0x1FFFFFFF")
        out[str(role)] = int(ident)
    return out


def _path(v: Any) -> str | None:
    return _opt_str(v)
