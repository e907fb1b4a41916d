"""The frame-budget monitor: per-frame timing, rolling and whole-run statistics, policies, reports.

The product promises a hard budget: 100 fps, 10.0 ms per frame, every frame (configurable).
:class:`FrameMonitor` measures each frame, keeps statistics over a rolling one-second window
and over the whole run, applies a policy, and writes reports.

What is measured, per frame
---------------------------

``frame_ms``
    The budgeted quantity: wall time of the frame's own work, from :meth:`FrameMonitor.begin_frame`
    to :meth:`FrameMonitor.end_frame`, **including** the wait for the GPU (before ``end_frame``
    the loop waits offscreen for the previous frame's fence with two frames in flight, for
    this frame with one (``ctx.finish()``), or swaps the buffers in a window;
    simplugin.render.glsync, docs/budget.md). A paced loop sleeps *outside* this span, so
    with one frame in flight ``frame_ms`` is what the frame would cost unpaced (with two the
    rasterizer also works through the sleep), and a frame over budget is a frame that missed
    (or would miss) its deadline. When the host drives
    the monitor with :meth:`FrameMonitor.tick` only (no ``begin_frame``), ``frame_ms`` is the
    frame-to-frame interval.
``interval_ms``
    Frame-to-frame wall time (``end_frame`` to ``end_frame``): what fps and the 1 % low come from.
``cpu_ms``
    CPU time the render thread itself spent in the frame (``time.thread_time``). With a software
    rasteriser (llvmpipe) most of the drawing runs on the driver's own threads and is *not* in it.
``sync_ms``
    Wall time from :meth:`FrameMonitor.mark_sync` (just before ``ctx.finish()`` / the swap) to
    ``end_frame``: the GPU wait seen from the CPU.
``gpu_query_ms``
    GPU time from a GL timer query, read a few frames late (:class:`GpuTimer`); NaN when none.
    On Mesa llvmpipe timer queries are not meaningful (0-1.6 ms for 13-72 ms frames), so they are
    recorded for comparison but the budget always uses wall time; ``timing_source`` in the
    report says which clock the budget used and why.

Statistics
----------

Over the rolling window (:meth:`FrameMonitor.window_stats`, the frames that ended in the last
``window_s`` seconds) and over the whole run (:meth:`FrameMonitor.run_stats`): frames, fps,
p50/p95/p99/max of ``frame_ms``, the 1 % low (``1000 / p99`` of the frame interval, in fps),
overruns (frames with ``frame_ms > budget_ms``), overrun ratio and the longest streak of
consecutive overruns. Whole-run percentiles come from a log-spaced histogram with 0.1 %
relative resolution (nearest rank), so a run of days costs the same memory as a run of seconds;
count, mean, max, overruns and streaks are exact. The first ``warmup_frames`` frames (shader
compilation, first uploads) are logged but kept out of statistics and policies.

Policies
--------

``report``  count overruns and log them (one INFO line per second that had overruns; each
            overrun at DEBUG).
``adapt``   dynamic resolution: a render scale in ``[min_scale, 1.0]`` chosen from the last
            frames' p95 with hysteresis (lower when p95 > 0.90 budget, raise only when it stays
            under 0.65 budget; a level that had to be left is not retried for a while), keeping
            p95 under the budget. The loop renders at ``monitor.scale`` and upscales.
``strict``  raise :class:`~simplugin.errors.FrameBudgetExceeded` after N consecutive overruns.

The monitor's own cost is a few microseconds per frame (``bench/bench_budget.py`` prints it);
the rolling statistics are computed on request (once per second for the HUD and host status),
not per frame.
"""

from .monitor import FrameMonitor, make_monitor
from .plots import plot_frame_log
from .policies import POLICIES, AdaptPolicy, Policy, ReportPolicy, StrictPolicy, make_policy
from .stats import LOG_COLUMNS, FrameRecord, Stats, stats_dict
from .timing import (
    GpuTimer,
    Pacer,
    loop_process,
    make_gpu_timer,
    software_renderer,
    timing_source_text,
)

__all__ = [
    "LOG_COLUMNS",
    "POLICIES",
    "AdaptPolicy",
    "FrameMonitor",
    "FrameRecord",
    "GpuTimer",
    "Pacer",
    "Policy",
    "ReportPolicy",
    "Stats",
    "StrictPolicy",
    "loop_process",
    "make_gpu_timer",
    "make_monitor",
    "make_policy",
    "plot_frame_log",
    "software_renderer",
    "stats_dict",
    "timing_source_text",
]
