"""Frame records and statistics: the per-frame tuple, the statistics of a set of frames, and the
log-spaced histogram behind whole-run percentiles (see :mod:`simplugin.budget`)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any, NamedTuple

import numpy as np

# columns of the per-frame log (and of the CSV frame log, after "frame")
LOG_COLUMNS = (
    "t_s",
    "frame_ms",
    "interval_ms",
    "cpu_ms",
    "sync_ms",
    "gpu_query_ms",
    "scale",
    "overrun",
    "warmup",
    "detail_level",  # the adapt policy's detail level (0 = full detail)
    "one_off",  # a cost that does not recur: the adapt policy did not judge by it
)

_HIST_MIN_MS = 0.01
_HIST_MAX_MS = 100_000.0
_HIST_RATIO = 1.002  # bin width: 0.2 % (value error of a bin centre <= 0.1 %)
_HIST_INV_LOG = 1.0 / math.log(_HIST_RATIO)
_HIST_BINS = int(math.log(_HIST_MAX_MS / _HIST_MIN_MS) * _HIST_INV_LOG) + 2


class FrameRecord(NamedTuple):
    """One frame as the monitor saw it (times in ms, ``t_s`` since the monitor started)."""

    index: int  # type: ignore[assignment]  # shadows tuple.index, kept for the log's API
    t_s: float
    frame_ms: float
    interval_ms: float
    cpu_ms: float
    sync_ms: float
    gpu_query_ms: float
    scale: float
    overrun: bool
    warmup: bool
    detail_level: int = 0
    one_off: bool = False


@dataclass(frozen=True)
class Stats:
    """Statistics over a set of frames (a rolling window, one second, or the whole run)."""

    frames: int
    fps: float
    p50_ms: float
    p95_ms: float
    p99_ms: float
    max_ms: float
    mean_ms: float
    one_percent_low_fps: float
    overruns: int
    overrun_ratio: float
    longest_streak: int

    @classmethod
    def empty(cls) -> Stats:
        nan = float("nan")
        return cls(0, 0.0, nan, nan, nan, nan, nan, 0.0, 0, 0.0, 0)


def nearest_rank(sorted_values: list[float], q: float) -> float:
    """The q-quantile (0..1) of an ascending list by the nearest-rank rule."""
    n = len(sorted_values)
    if n == 0:
        return float("nan")
    k = max(1, math.ceil(q * n))
    return sorted_values[k - 1]


class LogHistogram:
    """Log-spaced histogram of positive values in ms: percentiles for runs of any length."""

    __slots__ = ("counts", "lo", "hi")

    def __init__(self) -> None:
        self.counts = np.zeros(_HIST_BINS, dtype=np.int64)
        self.lo = math.inf  # exact extremes: a quantile never lies outside them
        self.hi = -math.inf

    def add(self, ms: float) -> None:
        if ms < self.lo:
            self.lo = ms
        if ms > self.hi:
            self.hi = ms
        if ms <= _HIST_MIN_MS:
            i = 0
        else:
            i = int(math.log(ms / _HIST_MIN_MS) * _HIST_INV_LOG) + 1
            if i >= _HIST_BINS:
                i = _HIST_BINS - 1
        self.counts[i] += 1

    def quantile(self, q: float) -> float:
        n = int(self.counts.sum())
        if n == 0:
            return float("nan")
        k = max(1, math.ceil(q * n))
        i = int(np.searchsorted(np.cumsum(self.counts), k))
        if i == 0:
            value = _HIST_MIN_MS
        else:  # geometric centre of bin i: [min*r^(i-1), min*r^i)
            value = _HIST_MIN_MS * _HIST_RATIO ** (i - 0.5)
        return min(max(value, self.lo), self.hi)


# ----------------------------------------------------------------------------- policies


def json_safe(value: Any) -> Any:
    """NaN/inf -> None so the report is strict JSON."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    if isinstance(value, np.generic):
        return json_safe(value.item())
    return value


def stats_dict(stats: Stats) -> dict[str, Any]:
    return json_safe(asdict(stats))


class SettledFrames:
    """The frames after a policy first held still: from the first ``quiet`` counted frames
    in a row in which it changed nothing, to the end of the run (later changes included).
    The adapt policy's descent from full quality at the start, whose frames are over budget
    by design, is left out; the whole run's figures keep them."""

    def __init__(self, quiet: int) -> None:
        self.quiet = max(1, int(quiet))
        self.from_frame: int | None = None  # the first settled frame's index
        self._pending: list[tuple[int, float, bool]] = []
        self.hist = LogHistogram()
        self.frames = 0
        self.overruns = 0

    def add(self, index: int, frame_ms: float, overrun: bool) -> None:
        """A counted frame, as measured (before the policy acts on it)."""
        if self.from_frame is not None:
            self._count(frame_ms, overrun)
            return
        self._pending.append((index, frame_ms, overrun))
        if len(self._pending) >= self.quiet:
            self.from_frame = self._pending[0][0]
            for _, ms, over in self._pending:
                self._count(ms, over)
            self._pending = []

    def changed(self) -> None:
        """The policy changed something after the last frame added: not settled yet (the
        frames that led to the change were drawn before it)."""
        if self.from_frame is None:
            self._pending.clear()

    def _count(self, frame_ms: float, overrun: bool) -> None:
        self.hist.add(frame_ms)
        self.frames += 1
        self.overruns += bool(overrun)

    def report(self) -> dict[str, Any] | None:
        """``from_frame``, ``frames``, p50/p95/p99 (ms) and the overrun ratio; None until
        settled."""
        if self.from_frame is None:
            return None
        return {
            "from_frame": self.from_frame,
            "frames": self.frames,
            "p50_ms": self.hist.quantile(0.50),
            "p95_ms": self.hist.quantile(0.95),
            "p99_ms": self.hist.quantile(0.99),
            "overrun_ratio": self.overruns / self.frames,
        }
