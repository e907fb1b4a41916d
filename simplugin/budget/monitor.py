"""The frame-budget monitor: :class:`FrameMonitor` (see :mod:`simplugin.budget`)."""

from __future__ import annotations

import csv
import json
import logging
import math
import time
from collections import deque
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..outputs import atomic_write, temp_path, write_text
from .plots import plot_frame_log
from .policies import AdaptPolicy, Policy, make_policy
from .stats import (
    LOG_COLUMNS,
    FrameRecord,
    LogHistogram,
    Stats,
    json_safe,
    nearest_rank,
)

if TYPE_CHECKING:
    from ..settings import BudgetSettings

log = logging.getLogger(__name__)


class FrameMonitor:
    """Per-frame timing, rolling and whole-run statistics, a policy, and reports.

    Live use, once per frame (all on the render thread)::

        mon.begin_frame()
        ... draw ...
        mon.mark_sync()            # optional: just before ctx.finish() / swap
        ctx.finish()
        rec = mon.end_frame()      # may raise FrameBudgetExceeded (strict)

    A host that only knows its frame boundaries calls :meth:`tick` once per frame. Tests and
    tools feed synthetic frames with :meth:`record`.
    """

    def __init__(
        self,
        target_fps: float = 100.0,
        policy: Policy | str = "report",
        *,
        warmup_frames: int = 3,
        window_s: float = 1.0,
        keep_log: bool = True,
        max_log_frames: int = 360_000,
        timing_source: str = "wall time (perf_counter) begin_frame -> end_frame",
        clock: Callable[[], float] = time.perf_counter,
        cpu_clock: Callable[[], float] = time.thread_time,
    ):
        if not (target_fps > 0 and math.isfinite(target_fps)):
            raise ValueError(f"target_fps must be a positive number, got {target_fps!r}")
        if warmup_frames < 0:
            raise ValueError(f"warmup_frames must be >= 0, got {warmup_frames}")
        if window_s <= 0:
            raise ValueError(f"window_s must be > 0, got {window_s}")
        self.target_fps = float(target_fps)
        self.budget_ms = 1000.0 / self.target_fps
        self.policy = make_policy(policy) if isinstance(policy, str) else policy
        self.warmup_frames = int(warmup_frames)
        self.window_s = float(window_s)
        self.timing_source = timing_source
        self.scale = 1.0
        self.detail_level = 0  # adapt: the detail level below the lowest scale (0 = full)
        # frames still to come whose cost does not recur (mark_one_off); one_off_frames
        # counts them, last_one_off says whether the last frame was one
        self._one_off_left = 0
        self.last_one_off = False
        self.one_off_frames = 0
        self._view = self.last_view = ""  # mark_view, of the frame about to end / the last
        self._detail_frames: dict[int, int] = {}
        if isinstance(self.policy, AdaptPolicy):
            self.scale = self.policy.max_scale
        self._clock = clock
        self._cpu_clock = cpu_clock
        self._t0 = clock()
        self._t_begin: float | None = None
        self._cpu_begin = 0.0
        self._t_sync: float | None = None
        self._t_last_end: float | None = None
        self.frames = 0  # all frames, warm-up included
        # whole run (counted frames only)
        self.counted = 0
        self.overruns = 0
        self.longest_streak = 0
        self.current_streak = 0
        self._sum_ms = 0.0
        self._max_ms = 0.0
        self._sum_interval_ms = 0.0
        self._n_interval = 0
        self._hist_frame = LogHistogram()
        self._hist_interval = LogHistogram()
        self._scale_min = math.inf
        self._scale_max = -math.inf
        self._scale_sum = 0.0
        self._gpu_query_n = 0
        self._gpu_query_sum = 0.0
        self._gpu_query_max = 0.0
        # rolling window: (t_s, frame_ms, interval_ms, overrun, scale) of counted frames
        self._ring: deque[tuple[float, float, float, bool, float]] = deque(maxlen=4096)
        # per-second series
        self.per_second: list[dict[str, Any]] = []
        self._sec_start: float | None = None
        self._sec_first = 0  # self.counted when the current second began
        # per-frame log
        self.keep_log = keep_log
        self.max_log_frames = int(max_log_frames)
        self._log_chunks: list[np.ndarray] = []
        self._log_n = 0
        self._log_full_warned = False

    # ---- feeding

    def begin_frame(self) -> None:
        """The frame's own work starts now (after any pacing sleep)."""
        self._t_begin = self._clock()
        self._cpu_begin = self._cpu_clock()
        self._t_sync = None

    def mark_sync(self) -> None:
        """The frame's commands are issued; what follows (finish / swap) is the GPU wait."""
        self._t_sync = self._clock()

    def mark_one_off(self, frames: int = 1) -> None:
        """The frame about to end and the ``frames - 1`` after it carry a cost that does not
        recur: the static layer drawn whole for a new view or render scale
        (simplugin.render.staticlayer), and the frames in flight that wait for its
        rasterisation. They are counted like any frame, overruns included; the adapt
        policy does not judge a level by them (else every step would fail on the first
        layer of its own)."""
        self._one_off_left = max(self._one_off_left, int(frames))

    def mark_view(self, kind: str) -> None:
        """What the frame about to end cost (``DrawStats.view_kind``): ``"still"``, a still
        view's static layer, copied (little of it in proportion to the pixels: the adapt
        policy judges a window of such frames by its median); ``"lit"``, that layer lit
        into the frame (the pixels' cost: the policy's detail levels do not apply)."""
        self._view = kind

    def end_frame(self, gpu_query_ms: float = float("nan")) -> FrameRecord:
        """The frame is complete (after ``ctx.finish()`` or the swap). Applies the policy."""
        t = self._clock()
        cpu = self._cpu_clock()
        interval = (t - self._t_last_end) * 1000.0 if self._t_last_end is not None else math.nan
        if self._t_begin is not None:
            frame_ms = (t - self._t_begin) * 1000.0
            cpu_ms = (cpu - self._cpu_begin) * 1000.0
        else:
            frame_ms = interval
            cpu_ms = math.nan
        sync_ms = (t - self._t_sync) * 1000.0 if self._t_sync is not None else math.nan
        self._t_begin = None
        self._t_sync = None
        self._t_last_end = t
        if math.isnan(frame_ms):  # tick-only driving: the first tick only starts the clock
            nan = math.nan
            return FrameRecord(-1, t - self._t0, nan, nan, nan, nan, nan, self.scale, False, True)
        return self._add(t - self._t0, frame_ms, interval, cpu_ms, sync_ms, gpu_query_ms)

    def tick(self) -> FrameRecord:
        """For a host that drives the monitor with its own frames: one call per frame."""
        return self.end_frame()

    def record(
        self,
        frame_ms: float,
        *,
        interval_ms: float | None = None,
        cpu_ms: float = math.nan,
        sync_ms: float = math.nan,
        gpu_query_ms: float = math.nan,
        t_s: float | None = None,
    ) -> FrameRecord:
        """Add a synthetic frame. Without ``t_s`` the frame ends ``interval_ms`` (default:
        ``max(frame_ms, budget)``, a paced loop) after the previous one."""
        if not (frame_ms >= 0 and math.isfinite(frame_ms)):
            raise ValueError(f"frame_ms must be a finite number >= 0, got {frame_ms!r}")
        if interval_ms is None:
            interval_ms = max(frame_ms, self.budget_ms)
        if t_s is None:
            prev = self._t_last_end - self._t0 if self._t_last_end is not None else 0.0
            t_s = prev + interval_ms / 1000.0
        self._t_last_end = self._t0 + t_s
        return self._add(t_s, frame_ms, interval_ms, cpu_ms, sync_ms, gpu_query_ms)

    def _add(
        self,
        t_s: float,
        frame_ms: float,
        interval_ms: float,
        cpu_ms: float,
        sync_ms: float,
        gpu_query_ms: float,
    ) -> FrameRecord:
        index = self.frames
        self.frames += 1
        warm = index < self.warmup_frames
        over = (frame_ms > self.budget_ms) and not warm
        scale = self.scale
        self.last_one_off = self._one_off_left > 0
        self._one_off_left = max(self._one_off_left - 1, 0)
        self.last_view, self._view = self._view, ""
        rec = FrameRecord(
            index,
            t_s,
            frame_ms,
            interval_ms,
            cpu_ms,
            sync_ms,
            gpu_query_ms,
            scale,
            over,
            warm,
            self.detail_level,
            self.last_one_off,
        )
        if self.keep_log:
            self._log(rec)
        if warm:
            return rec
        # whole run
        self.counted += 1
        self._sum_ms += frame_ms
        if frame_ms > self._max_ms:
            self._max_ms = frame_ms
        self._hist_frame.add(frame_ms)
        first_counted = self.counted == 1
        if not first_counted and interval_ms == interval_ms:  # not NaN
            self._sum_interval_ms += interval_ms
            self._n_interval += 1
            self._hist_interval.add(interval_ms)
        if over:
            self.overruns += 1
            self.current_streak += 1
            if self.current_streak > self.longest_streak:
                self.longest_streak = self.current_streak
        else:
            self.current_streak = 0
        if scale < self._scale_min:
            self._scale_min = scale
        if scale > self._scale_max:
            self._scale_max = scale
        self._scale_sum += scale
        self._detail_frames[self.detail_level] = self._detail_frames.get(self.detail_level, 0) + 1
        if gpu_query_ms == gpu_query_ms:
            self._gpu_query_n += 1
            self._gpu_query_sum += gpu_query_ms
            if gpu_query_ms > self._gpu_query_max:
                self._gpu_query_max = gpu_query_ms
        self._ring.append(
            (t_s, frame_ms, interval_ms if not first_counted else math.nan, over, scale)
        )
        # per-second series
        if self._sec_start is None:
            self._sec_start = t_s
            self._sec_first = self.counted - 1
        elif t_s - self._sec_start >= 1.0 - 1e-9:
            self._close_second(t_s)
        self.one_off_frames += self.last_one_off
        self.policy.observe(self, rec)
        return rec

    def _close_second(self, t_s: float) -> None:
        # frames that ended in [sec_start, t_s): all counted frames but the current one
        n = min(self.counted - 1 - self._sec_first, len(self._ring) - 1)
        rows = list(self._ring)[-n - 1 : -1]
        ms = sorted(r[1] for r in rows)
        overruns = sum(1 for r in rows if r[3])
        start = self._sec_start if self._sec_start is not None else t_s
        elapsed = t_s - start
        entry = {
            "t_s": round(start, 6),
            "frames": n,
            "fps": n / elapsed if elapsed > 0 else 0.0,
            "p50_ms": nearest_rank(ms, 0.50),
            "p99_ms": nearest_rank(ms, 0.99),
            "max_ms": ms[-1],
            "overruns": overruns,
            "scale_mean": sum(r[4] for r in rows) / n,
        }
        self.per_second.append(entry)
        if overruns:
            log.info(
                "budget %.1f ms: %d of %d frames over in the last second (p99 %.1f ms, max %.1f ms, scale %.2f)",
                self.budget_ms,
                overruns,
                n,
                entry["p99_ms"],
                entry["max_ms"],
                self.scale,
            )
        self._sec_start = t_s
        self._sec_first = self.counted - 1

    def _log(self, rec: FrameRecord) -> None:
        if self._log_n >= self.max_log_frames:
            if not self._log_full_warned:
                log.warning(
                    "frame log full at %d frames: later frames are counted in the statistics but not logged",
                    self.max_log_frames,
                )
                self._log_full_warned = True
            return
        chunk_size = 16384
        i = self._log_n % chunk_size
        if i == 0:
            self._log_chunks.append(np.empty((chunk_size, len(LOG_COLUMNS)), dtype=np.float64))
        self._log_chunks[-1][i] = rec[1:]
        self._log_n += 1

    # ---- reading

    def frame_log(self) -> np.ndarray:
        """The per-frame log, ``(frames, len(LOG_COLUMNS))`` float64 (columns: LOG_COLUMNS)."""
        if not self._log_chunks:
            return np.empty((0, len(LOG_COLUMNS)))
        full = np.concatenate(self._log_chunks)
        return full[: self._log_n]

    def window_stats(self, now_s: float | None = None) -> Stats:
        """Statistics over the frames that ended in the last ``window_s`` seconds.

        ``now_s`` is in the monitor's time (seconds since it started); default: the end of the
        last frame.
        """
        if not self._ring:
            return Stats.empty()
        if now_s is None:
            now_s = self._ring[-1][0]
        cutoff = now_s - self.window_s
        rows = []
        for r in reversed(self._ring):
            if r[0] <= cutoff:
                break
            rows.append(r)
        if not rows:
            return Stats.empty()
        rows.reverse()
        ms = sorted(r[1] for r in rows)
        intervals = sorted(r[2] for r in rows if r[2] == r[2])
        overruns = 0
        streak = longest = 0
        for r in rows:
            if r[3]:
                overruns += 1
                streak += 1
                longest = max(longest, streak)
            else:
                streak = 0
        n = len(rows)
        fps = len(intervals) / (sum(intervals) / 1000.0) if intervals else 0.0
        p99_interval = nearest_rank(intervals, 0.99)
        return Stats(
            frames=n,
            fps=fps,
            p50_ms=nearest_rank(ms, 0.50),
            p95_ms=nearest_rank(ms, 0.95),
            p99_ms=nearest_rank(ms, 0.99),
            max_ms=ms[-1],
            mean_ms=sum(ms) / n,
            one_percent_low_fps=1000.0 / p99_interval if intervals else 0.0,
            overruns=overruns,
            overrun_ratio=overruns / n,
            longest_streak=longest,
        )

    def overruns_last_s(self) -> int:
        """Overruns among the frames of the rolling window (for the host status message)."""
        return self.window_stats().overruns

    def run_stats(self) -> Stats:
        """Statistics over the whole run (counted frames: warm-up excluded)."""
        n = self.counted
        if n == 0:
            return Stats.empty()
        p99_interval = self._hist_interval.quantile(0.99)
        return Stats(
            frames=n,
            fps=self._n_interval / (self._sum_interval_ms / 1000.0) if self._n_interval else 0.0,
            p50_ms=self._hist_frame.quantile(0.50),
            p95_ms=self._hist_frame.quantile(0.95),
            p99_ms=self._hist_frame.quantile(0.99),
            max_ms=self._max_ms,
            mean_ms=self._sum_ms / n,
            one_percent_low_fps=1000.0 / p99_interval if self._n_interval else 0.0,
            overruns=self.overruns,
            overrun_ratio=self.overruns / n,
            longest_streak=self.longest_streak,
        )

    def report(self, **extra: Any) -> dict[str, Any]:
        """The whole-run report (what ``--report`` writes). ``extra`` keys are added as given."""
        s = self.run_stats()
        counted = self.counted
        rep: dict[str, Any] = {
            "target_fps": self.target_fps,
            "budget_ms": self.budget_ms,
            "policy": self.policy.describe(),
            "frames": counted,
            "frames_total": self.frames,
            "warmup_frames": min(self.frames, self.warmup_frames),
            "duration_s": self._n_interval and self._sum_interval_ms / 1000.0,
            "overruns": s.overruns,
            "overrun_ratio": s.overrun_ratio,
            "longest_streak": s.longest_streak,
            "p50_ms": s.p50_ms,
            "p95_ms": s.p95_ms,
            "p99_ms": s.p99_ms,
            "max_ms": s.max_ms,
            "mean_ms": s.mean_ms,
            "fps_mean": s.fps,
            "one_percent_low_fps": s.one_percent_low_fps,
            "interval_p99_ms": self._hist_interval.quantile(0.99),
            "budget_held_p95": bool(counted and s.p95_ms <= self.budget_ms),
            "budget_held_every_frame": bool(counted and s.overruns == 0),
            "timing_source": self.timing_source,
            "render_scale": {
                "min": self._scale_min if counted else self.scale,
                "mean": self._scale_sum / counted if counted else self.scale,
                "max": self._scale_max if counted else self.scale,
                "final": self.scale,
            },
            # frames the adapt policy did not judge a level by (FrameMonitor.one_off)
            "one_off_frames": self.one_off_frames,
            "detail_level": {
                "final": self.detail_level,
                "max": max(self._detail_frames, default=self.detail_level),
                # counted frames at each level (0 = full detail; see simplugin.render.detail)
                "frames": {str(k): v for k, v in sorted(self._detail_frames.items())},
            },
            "gpu_query_ms": {
                "frames": self._gpu_query_n,
                "mean": self._gpu_query_sum / self._gpu_query_n if self._gpu_query_n else None,
                "max": self._gpu_query_max if self._gpu_query_n else None,
            },
            "per_second": list(self.per_second),
            # adapt: the frames from the policy's first window without a change on
            "settled": self.policy.settled.report()
            if isinstance(self.policy, AdaptPolicy)
            else None,
        }
        rep.update(extra)
        out: dict[str, Any] = json_safe(rep)
        return out

    # ---- writing

    def write_report(self, path: str | Path, **extra: Any) -> dict[str, Any]:
        rep = self.report(**extra)
        write_text(path, json.dumps(rep, indent=2) + "\n", what="[report] json")
        log.info("budget report written to %s", path)
        return rep

    def write_frame_log(self, path: str | Path) -> int:
        """Write the per-frame log as CSV; returns the number of rows."""
        data = self.frame_log()
        with atomic_write(path, "w", what="[report] csv") as fh:
            w = csv.writer(fh)
            w.writerow(("frame", *LOG_COLUMNS))
            for i, row in enumerate(data):
                times = (f"{v:.4f}" if v == v else "" for v in row[1:6])
                flags = (int(v) for v in row[7:11])
                w.writerow((i, f"{row[0]:.6f}", *times, f"{row[6]:.3f}", *flags))
        return len(data)

    def write_plot(self, path: str | Path, title: str = "frame budget") -> None:
        with temp_path(path, what="[report] plot") as tmp:
            plot_frame_log(
                self.frame_log(), self.budget_ms, tmp, title=title, stats=self.run_stats()
            )


def make_monitor(budget: BudgetSettings, timing_source: str) -> FrameMonitor:
    """The monitor the ``[budget]`` settings describe (policy, fps, warm-up)."""
    policy = make_policy(
        budget.policy,
        min_scale=budget.min_scale,
        strict_consecutive=budget.strict_consecutive,
        floor_scale=budget.floor_scale,
    )
    return FrameMonitor(
        budget.fps, policy, warmup_frames=budget.warmup_frames, timing_source=timing_source
    )
