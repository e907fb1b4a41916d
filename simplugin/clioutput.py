"""What the commands print: one ``--json`` behaviour and text without Python reprs.

* ``--json`` (:func:`add_json_flag`) on every command: stdout carries JSON only, one object a
  line (JSON Lines: a one-shot command prints one line, a stream such as ``monitor`` or
  ``host`` one line per event), times as ISO 8601 strings beside any seconds, no NaN or
  infinity (``null`` instead). Logs, progress bars and messages go to stderr, in both modes.
* Text mode (no ``--json``): lines for people. Counters read ``bad_checksum 3, too_long 1``
  (:func:`counts_text`), values ``key=value`` (:func:`fields_text`), never a dict or list
  repr.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from datetime import date, datetime, time, timedelta
from pathlib import PurePath
from typing import Any


def add_json_flag(p: Any, what: str = "the result") -> None:
    """The one ``--json`` flag every command has."""
    p.add_argument(
        "--json",
        action="store_true",
        help=f"print {what} as JSON on stdout, one object a line (logs stay on stderr)",
    )


def jsonable(value: Any) -> Any:
    """``value`` with dates, times, paths, numpy scalars, tuples and sets made JSON values;
    NaN and infinity become ``None``."""
    if isinstance(value, Mapping):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple | set | frozenset):
        return [jsonable(v) for v in value]
    if isinstance(value, bool) or value is None or isinstance(value, str | int):
        return value
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, datetime | date | time):
        return value.isoformat()
    if isinstance(value, timedelta):
        return value.total_seconds()
    if isinstance(value, PurePath):
        return str(value)
    item = getattr(value, "item", None)  # numpy scalars and 0-d arrays
    if callable(item):
        return jsonable(item())
    tolist = getattr(value, "tolist", None)
    if callable(tolist):
        return jsonable(tolist())
    return str(value)


def print_json(obj: Any) -> None:
    """One JSON object on one line of stdout, flushed."""
    print(json.dumps(jsonable(obj), allow_nan=False), flush=True)


def emit(args: Any, obj: Any, text: str) -> None:
    """``obj`` as a JSON line with ``--json``, else ``text``."""
    if getattr(args, "json", False):
        print_json(obj)
    else:
        print(text, flush=True)


def value_text(value: Any) -> str:
    """One value for a person: floats rounded, ISO times, lists comma-joined."""
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.6g}" if math.isfinite(value) else "-"
    if isinstance(value, datetime | date | time):
        return value.isoformat()
    if isinstance(value, Mapping):
        return fields_text(value)
    if isinstance(value, list | tuple | set | frozenset):
        return ", ".join(value_text(v) for v in value)
    return str(value)


def fields_text(fields: Mapping[str, Any]) -> str:
    """``key=value key=value`` (values by :func:`value_text`)."""
    return " ".join(f"{k}={value_text(v)}" for k, v in fields.items())


def counts_text(counts: Mapping[Any, int], empty: str = "none") -> str:
    """``bad_checksum 3, too_long 1`` (``empty`` when there are none)."""
    items = [(str(k), v) for k, v in counts.items() if v]
    return ", ".join(f"{k} {v}" for k, v in sorted(items)) if items else empty
