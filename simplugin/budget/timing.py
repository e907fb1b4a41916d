"""Timing helpers for the loop: GL timer queries read a few frames late, and the pacer."""

from __future__ import annotations

import gc
import logging
import math
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

from ..render.glstate import software_renderer

log = logging.getLogger(__name__)


class GpuTimer:
    """GL timer queries in a small ring, read ``lag`` frames late so the read does not stall.

    ``begin()`` / ``end()`` bracket the frame's GL work; ``end()`` returns the GPU time in ms of
    the frame ``lag`` frames ago (NaN until the ring has filled). ``meaningful`` is False on
    software rasterisers, where the values are recorded but not trusted.
    """

    def __init__(self, ctx: Any, lag: int = 3):
        if lag < 1:
            raise ValueError(f"GpuTimer lag must be >= 1, got {lag}")
        self.lag = int(lag)
        self.meaningful = not software_renderer(ctx)
        self._queries = [ctx.query(time=True) for _ in range(self.lag + 1)]
        self._frame = 0
        self._open: Any = None

    def begin(self) -> None:
        q = self._queries[self._frame % len(self._queries)]
        q.__enter__()
        self._open = q

    def end(self) -> float:
        if self._open is None:
            return float("nan")
        self._open.__exit__(None, None, None)
        self._open = None
        self._frame += 1
        if self._frame <= self.lag:
            return float("nan")
        old = self._queries[(self._frame - 1 - self.lag) % len(self._queries)]
        ns = old.elapsed
        if ns < 0 or ns >= 0xFFFFFFFF:  # the driver's "no result" (seen on llvmpipe)
            return float("nan")
        return ns / 1e6

    def release(self) -> None:
        for q in self._queries:
            try:
                q.release()
            except Exception:  # noqa: BLE001 - releasing during teardown
                log.debug("timer query release failed", exc_info=True)
        self._queries = []


# ----------------------------------------------------------------------------- monitor


def make_gpu_timer(ctx: Any, overlapped: bool = False) -> GpuTimer | None:
    """The loop's timer queries, or None: where the driver has none, and on a software
    rasteriser whose frames overlap (two in flight), where they measure nothing and cost the
    overlap (a timer query ends llvmpipe's frame early: 10.93 -> 11.89 ms a frame at 640x360,
    one in flight 11.98: ``python bench/bench_in_flight.py --in-process --timer-queries``)."""
    if overlapped and software_renderer(ctx):
        return None
    try:
        return GpuTimer(ctx, lag=3)
    except Exception:  # noqa: BLE001 - no timer queries: wall time only
        log.info("GL timer queries unavailable", exc_info=True)
        return None


def timing_source_text(ctx: Any, sync: str, gpu: GpuTimer | None, overlapped: bool = False) -> str:
    """The report's ``timing_source``: which clock the budget uses, and why."""
    renderer = str(ctx.info.get("GL_RENDERER", "?"))
    text = f"wall time (perf_counter) begin_frame -> {sync}"
    if gpu is None and overlapped and software_renderer(ctx):
        return text + (
            f"; no GL timer queries: on {renderer} (a software rasteriser) they measure "
            "nothing and would keep the frames from overlapping"
        )
    if gpu is None:
        return text + f"; no GL timer queries ({renderer})"
    if gpu.meaningful:
        return text + f"; GL timer queries ({gpu.lag} frames late) recorded as gpu_query_ms"
    return (
        text + f"; GL timer queries recorded as gpu_query_ms but not meaningful on {renderer} "
        "(a software rasteriser), so the budget uses wall time only"
    )


class Pacer:
    """Emit frames at a fixed rate: sleep to the next deadline, then spin the last ``spin_s``.

    Deadlines are ``start + k * period``; a loop that falls more than one period behind starts
    over from now instead of bursting to catch up (``late`` counts those resets).

    The spin is short (200 µs; ``time.sleep`` wakes 0.12 ms late at the median here): with
    frames in flight, llvmpipe is still rasterizing the frame before while the loop waits,
    and a 1 ms spin took a core from it on a 2-core machine (0.93 ms of CPU a frame; the
    moving view's overruns 5.6 -> 2.5 %, docs/performance.md, session 14).
    """

    def __init__(
        self,
        fps: float,
        *,
        spin_s: float = 0.0002,
        clock: Callable[[], float] = time.perf_counter,
        sleep: Callable[[float], None] = time.sleep,
    ):
        if not (fps > 0 and math.isfinite(fps)):
            raise ValueError(f"pacer fps must be a positive number, got {fps!r}")
        self.period = 1.0 / fps
        self.spin_s = float(spin_s)
        self._clock = clock
        self._sleep = sleep
        self._deadline: float | None = None
        self.late = 0

    def wait(self) -> float:
        """Block until the next frame's deadline; returns the time it returned at."""
        now = self._clock()
        if self._deadline is None:
            self._deadline = now + self.period
            return now
        target = self._deadline
        remaining = target - now
        if remaining > self.spin_s:
            self._sleep(remaining - self.spin_s)
        now = self._clock()
        while now < target:
            now = self._clock()
        if now - target > self.period:
            self.late += 1
            self._deadline = now + self.period
        else:
            self._deadline = target + self.period
        return now


@contextmanager
def loop_process(switch_interval_s: float) -> Iterator[None]:
    """What the standalone loop sets for its own process while it runs, and gives back after
    (an embedding host's process keeps its own):

    * the thread switch interval, at most ``switch_interval_s``;
    * the objects that exist when the loop starts (the scene, the renderer, the settings:
      about 46,000) moved out of the garbage collector's reach (``gc.freeze``) after one
      collection. CPython makes a full collection by itself every tenth generation-1 one
      (every few thousand frames here), and it walked all of them inside a frame: 21-23 ms
      against 0.2-0.35 ms frozen, at 640x360 (``python bench/bench_gc.py``); one such
      stalled a 1,000-frame run to a worst frame of 50.7 ms. Young objects are collected as
      before (generation 0, under 0.1 ms).
    """
    switch = sys.getswitchinterval()
    sys.setswitchinterval(min(switch, switch_interval_s))
    gc.collect()
    gc.freeze()
    try:
        yield
    finally:
        gc.unfreeze()
        sys.setswitchinterval(switch)
