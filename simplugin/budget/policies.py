"""What the monitor does with each counted frame: report, adapt (dynamic resolution), strict."""

from __future__ import annotations

import logging
import math
from typing import TYPE_CHECKING, Any

from ..errors import FrameBudgetExceeded
from .stats import FrameRecord, nearest_rank

if TYPE_CHECKING:
    from .monitor import FrameMonitor

log = logging.getLogger(__name__)

POLICIES = ("report", "adapt", "strict")


class Policy:
    """What the monitor does with each counted frame. Subclasses override :meth:`observe`."""

    name = "report"

    def observe(self, mon: FrameMonitor, rec: FrameRecord) -> None:
        if rec.overrun:
            log.debug(
                "frame %d over budget: %.2f ms > %.2f ms", rec.index, rec.frame_ms, mon.budget_ms
            )

    def describe(self) -> dict[str, Any]:
        return {"name": self.name}


class ReportPolicy(Policy):
    """Count overruns and log them (the monitor logs once per second that had overruns)."""

    name = "report"


class StrictPolicy(Policy):
    """Raise :class:`FrameBudgetExceeded` after ``consecutive`` overruns in a row."""

    name = "strict"

    def __init__(self, consecutive: int = 5):
        if consecutive < 1:
            raise ValueError(f"strict policy needs consecutive >= 1, got {consecutive}")
        self.consecutive = int(consecutive)

    def observe(self, mon: FrameMonitor, rec: FrameRecord) -> None:
        super().observe(mon, rec)
        if mon.current_streak >= self.consecutive:
            raise FrameBudgetExceeded(
                f"frame budget {mon.budget_ms:.1f} ms ({mon.target_fps:g} fps) exceeded on "
                f"{mon.current_streak} consecutive frames (strict policy allows "
                f"{self.consecutive - 1}); last frame {rec.frame_ms:.1f} ms at scale "
                f"{rec.scale:.2f}, frame {rec.index}"
            )

    def describe(self) -> dict[str, Any]:
        return {"name": self.name, "consecutive": self.consecutive}


class AdaptPolicy(Policy):
    """Dynamic resolution: pick ``mon.scale`` in ``[min_scale, max_scale]`` to keep p95 in budget.

    Every ``window`` counted frames rendered at the current scale (or sooner, after at least
    ``min_window`` frames, once they add up to ``decide_ms``: slow frames do not make the
    policy wait a whole window), the p95 of those frames is compared with the budget ``B``:

    * ``p95 > high * B``: lower the scale at once, to ``scale * sqrt(target * B / p95)`` (cost is
      taken as proportional to pixels, i.e. to ``scale**2``), at least one ``quantum`` lower;
      if the level was just entered by a step up, back to the level before it.
      The level left is not retried (nor anything above it) for ``cooldown_frames`` frames,
      doubling each time the same level fails again, up to 32x.
    * ``p95 < low * B`` for ``hold`` windows in a row: raise by one ``quantum``, never into a
      level that is cooling down.
    * otherwise hold. The gap between ``low`` and ``high`` is the hysteresis: one step up
      raises the pixel count by ``((s + q) / s)**2`` (11 % at 0.95, 21 % at 0.5, 36 % at 0.3),
      less than the ``high / low`` ratio of 1.38, so pixel-bound work that was under ``low``
      does not land over ``high``; when other costs make it do so anyway, the cooldown stops
      the policy from bouncing.

    Scales are multiples of ``quantum`` so the render target takes few distinct sizes.
    """

    name = "adapt"

    def __init__(
        self,
        min_scale: float = 0.5,
        max_scale: float = 1.0,
        *,
        high: float = 0.90,
        low: float = 0.65,
        target: float = 0.80,
        window: int = 12,
        hold: int = 3,
        quantum: float = 0.05,
        cooldown_frames: int = 200,
        min_window: int = 4,
        decide_ms: float = 250.0,
    ):
        if not (0.0 < min_scale <= max_scale <= 1.0):
            raise ValueError(
                f"adapt policy needs 0 < min_scale <= max_scale <= 1, got {min_scale}, {max_scale}"
            )
        if not (0.0 < low < target < high):
            raise ValueError(
                f"adapt policy needs 0 < low < target < high, got {low}, {target}, {high}"
            )
        self.min_scale, self.max_scale = float(min_scale), float(max_scale)
        self.high, self.low, self.target = high, low, target
        self.window, self.hold, self.quantum = int(window), int(hold), float(quantum)
        self.cooldown_frames = int(cooldown_frames)
        self.min_window = max(1, min(int(min_window), self.window))
        self.decide_ms = float(decide_ms)
        self.changes = 0
        self._samples: list[float] = []
        self._under = 0
        # levels that failed: level -> (blocked until frame index, cooldown in frames)
        self._failed: dict[float, tuple[int, int]] = {}
        self._came_from: float | None = None  # the level before the last step up

    def _quantize_down(self, s: float) -> float:
        q = math.floor(s / self.quantum + 1e-9) * self.quantum
        return round(min(self.max_scale, max(self.min_scale, q)), 6)

    def _quantize_up(self, s: float) -> float:
        q = math.ceil(s / self.quantum - 1e-9) * self.quantum
        return round(min(self.max_scale, max(self.min_scale, q)), 6)

    def observe(self, mon: FrameMonitor, rec: FrameRecord) -> None:
        super().observe(mon, rec)
        self._samples.append(rec.frame_ms)
        n = len(self._samples)
        if n < self.window:
            # frames far over budget: decide after ``min_window`` frames or ``decide_ms`` of
            # them rather than waiting a whole window of slow frames
            if n < self.min_window or sum(self._samples) < self.decide_ms:
                return
        p95 = nearest_rank(sorted(self._samples[-self.window :]), 0.95)
        budget = mon.budget_ms
        scale = mon.scale
        new = scale
        if p95 > self.high * budget and scale > self.min_scale:
            if self._came_from is not None:  # the step up just taken was one too many
                new = self._came_from
            else:
                wanted = scale * math.sqrt(self.target * budget / p95)
                new = self._quantize_down(min(wanted, scale - self.quantum))
            key = round(scale, 6)
            prev = self._failed.get(key)
            # the same level failed again: back off twice as long (up to 32x)
            cooldown = min(prev[1] * 2, 32 * self.cooldown_frames) if prev else self.cooldown_frames
            self._failed[key] = (rec.index + cooldown, cooldown)
            self._under = 0
        elif p95 < self.low * budget and scale < self.max_scale:
            self._under += 1
            if self._under >= self.hold:
                new = self._quantize_up(scale + self.quantum)
                # a level that failed recently (or anything above it) is not retried yet
                live = [lv for lv, (until, _) in self._failed.items() if rec.index < until]
                if live and new >= min(live) - 1e-6:
                    new = max(scale, self._quantize_down(min(live) - self.quantum))
                self._under = 0
        else:
            self._under = 0
        self._came_from = scale if new > scale else None
        if new != scale:
            log.debug("adapt: p95 %.2f ms, render scale %.2f -> %.2f", p95, scale, new)
            mon.scale = new
            self.changes += 1
            self._samples.clear()
        else:
            # keep only one window of history at this scale
            del self._samples[: -self.window]

    def describe(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "min_scale": self.min_scale,
            "max_scale": self.max_scale,
            "high": self.high,
            "low": self.low,
            "target": self.target,
            "window": self.window,
            "hold": self.hold,
            "quantum": self.quantum,
            "changes": self.changes,
        }


def make_policy(name: str, *, min_scale: float = 0.5, strict_consecutive: int = 5) -> Policy:
    """A policy by name (``report``, ``adapt``, ``strict``)."""
    if name == "report":
        return ReportPolicy()
    if name == "adapt":
        return AdaptPolicy(min_scale=min_scale)
    if name == "strict":
        return StrictPolicy(strict_consecutive)
    raise ValueError(f"unknown budget policy {name!r}; one of {', '.join(POLICIES)}")
