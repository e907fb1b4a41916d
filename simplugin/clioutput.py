"""What the commands print: one ``--json`` behaviour, text without Python reprs, and
progress bars.

* ``--json`` (:func:`add_json_flag`) on every command: stdout carries JSON only, one object a
  line (JSON Lines: a one-shot command prints one line, a stream such as ``monitor`` or
  ``host`` one line per event), times as ISO 8601 strings beside any seconds, no NaN or
  infinity (``null`` instead). Logs, progress bars and messages go to stderr, in both modes.
* Text mode (no ``--json``): lines for people. Counters read ``bad_checksum 3, too_long 1``
  (:func:`counts_text`), values ``key=value`` (:func:`fields_text`), never a dict or list
  repr.
* Progress bars (:func:`progress` over items, :class:`Progress` by hand, :class:`Stages` by
  named stage) are tqdm bars on stderr, shown only when stderr is a terminal and not with
  ``-q`` or ``--log-level error`` (:func:`set_quiet`, called by the command line). Any
  command may use them (``import-airport`` too).
"""

from __future__ import annotations

import json
import math
import os
import sys
from collections.abc import Iterable, Iterator, Mapping
from datetime import date, datetime, time, timedelta
from pathlib import PurePath
from typing import Any, TypeVar

T = TypeVar("T")
_quiet = False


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


def set_quiet(quiet: bool) -> None:
    """No progress bars (``-q`` on the command line)."""
    global _quiet
    _quiet = bool(quiet)


def progress_enabled(stream: Any = None) -> bool:
    stream = sys.stderr if stream is None else stream
    isatty = getattr(stream, "isatty", None)
    return not _quiet and callable(isatty) and bool(isatty())


def _screen() -> dict[str, int]:
    """tqdm's ``ncols``/``nrows`` for a terminal that reports no size (a pty nobody sized:
    tqdm would draw nothing); empty when it has one (tqdm measures it)."""
    try:
        size = os.get_terminal_size(sys.stderr.fileno())
    except (OSError, ValueError, AttributeError):
        return {"ncols": 80, "nrows": 24}
    return {} if size.columns > 0 and size.lines > 0 else {"ncols": 80, "nrows": 24}


def progress(
    items: Iterable[T], total: int | None = None, desc: str = "", unit: str = "it"
) -> Iterator[T]:
    """``items``, with a progress bar on stderr when it is a terminal (not with ``-q``)."""
    if not progress_enabled():
        yield from items
        return
    from tqdm import tqdm

    with tqdm(
        items, total=total, desc=desc, unit=unit, file=sys.stderr, leave=False, **_screen()
    ) as bar:
        yield from bar


class Progress:
    """A bar advanced by hand (``update(n)``, ``close()``) for work that is not a loop over
    items, such as a callback from a builder; a no-op when bars are off."""

    def __init__(
        self, total: float | None, desc: str = "", unit: str = "it", mininterval: float = 0.1
    ):
        self._bar: Any = None
        if progress_enabled():
            from tqdm import tqdm

            self._bar = tqdm(
                total=total,
                desc=desc,
                unit=unit,
                file=sys.stderr,
                leave=False,
                mininterval=mininterval,
                **_screen(),
            )

    def update(self, n: float = 1, desc: str | None = None) -> None:
        if self._bar is not None:
            if desc is not None:
                self._bar.set_description_str(desc, refresh=False)
            self._bar.update(n)
            if n == 0:
                self._bar.refresh()

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class Stages:
    """A bar over named stages: ``stage(name)`` when each starts (the bar counts the ones
    done and shows the current name); for builders that report by callback."""

    def __init__(self, total: int, desc: str):
        self._bar = Progress(total, desc, unit="step", mininterval=0.0)  # each stage shown
        self._desc = desc
        self._started = False

    def stage(self, name: str) -> None:
        self._bar.update(1 if self._started else 0, desc=f"{self._desc}: {name}")
        self._started = True

    def close(self) -> None:
        self._bar.close()

    def __enter__(self) -> Stages:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
