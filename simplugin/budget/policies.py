"""What the monitor does with each counted frame: report, adapt (dynamic resolution), strict."""

from __future__ import annotations

import logging
import math
import statistics
from typing import TYPE_CHECKING, Any

from ..errors import FrameBudgetExceeded
from .stats import FrameRecord, SettledFrames, nearest_rank

if TYPE_CHECKING:
    from .monitor import FrameMonitor

from ..render.detail import DETAIL_LEVELS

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


# a step down whose level's median frame is more than this times the p95 of the level it left is
# undone (AdaptPolicy._undo_step): well beyond the noise of a 4-20 frame window, so that a
# step that only helps little (a detail level: about 10 %) is never taken for one that hurts
WORSE = 1.2
# a window whose median is over FAR x budget at min_scale sheds every detail level at once
# (AdaptPolicy._shed): all of them together take a fifth to a half off a frame, one per window
# would be seven windows over budget (a moving view at 1280x720: 30 frames of 15-25 ms)
FAR = 1.5
_DETAIL_STEP = 0.001  # ladder positions of the detail levels below min_scale
_LAST = 1.0  # the last-resort scales s sit at s - 1.0, below every detail position
_TOP = len(DETAIL_LEVELS) - 1  # the last detail level


def pos_level(policy: AdaptPolicy, pos: float) -> int:
    """The detail level of a ladder position (0 on the render-scale part)."""
    if pos < 0.0:  # a last-resort scale: the detail is at its last level
        return _TOP
    if pos >= policy.min_scale - 1e-9:
        return 0
    return int(round((policy.min_scale - pos) / _DETAIL_STEP))


class AdaptPolicy(Policy):
    """Dynamic resolution: pick ``mon.scale`` in ``[min_scale, max_scale]`` to keep p95 in budget.

    Every ``window`` counted frames rendered at the current scale (or sooner, after at least
    ``min_window`` frames, once their median is over ``high * B`` or they add up to
    ``decide_ms``: slow frames do not make the policy wait a whole window), the p95 of those
    frames is compared with the budget ``B``:

    * ``p95 > high * B``: lower the scale at once, to ``scale * sqrt(target * B / p95)`` (cost is
      taken as proportional to pixels, i.e. to ``scale**2``), at least one ``quantum`` lower;
      if the level was just entered by a step up, back to the level before it.
      The level left is not retried (nor anything above it) for ``cooldown_frames`` frames,
      doubling each time the same level fails again, up to 32x.
    * but when the level just entered by a step down is judged over ``high * B`` with a
      median frame more than :data:`WORSE` times the p95 that made the policy leave the
      level before (a median: the first frame at a new scale makes its render target, a
      one-off cost; against a p95: the window left may still hold frames from before a
      load came), the step made the frames slower (a still view below scale 1 pays the upscale
      and saves little): back to that level, and no step down from it for
      ``cooldown_frames`` frames, doubling each time (up to 32x), the budget overrun.
    * ``p95 < low * B`` for ``hold`` windows in a row: raise by one ``quantum``, never into a
      level that is cooling down.
    * otherwise hold. The gap between ``low`` and ``high`` is the hysteresis: one step up
      raises the pixel count by ``((s + q) / s)**2`` (11 % at 0.95, 21 % at 0.5, 36 % at 0.3),
      less than the ``high / low`` ratio of 1.38, so pixel-bound work that was under ``low``
      does not land over ``high``; when other costs make it do so anyway, the cooldown stops
      the policy from bouncing.

    Scales are multiples of ``quantum`` so the render target takes few distinct sizes.

    What the frames cost (``FrameMonitor.mark_view``) changes two things. A window whose
    frames mostly showed a still view's static layer (``"still"``) is judged by its median
    in place of its p95, both ways: its slow frames are the layer's refresh parts and
    noise, which no step makes cheaper, and each step draws the layer anew at the new
    scale. A window of frames lit into from the layer's G-buffer (``"lit"``: a fast clock
    in a still view) passes the detail levels by, down and up: they change the layer's
    triangles, which those frames do not draw.

    Below ``min_scale`` the ladder goes on with the detail levels of
    :data:`simplugin.render.detail.DETAIL_LEVELS` (LOD bias, then cells and objects dropped by
    projected size, then the specular term off), one level per step, with the same
    thresholds, hold and cooldowns: ``mon.detail_level`` says which (0 = full detail), and the
    frame loop hands it to the renderer (``Renderer.set_detail``). Dynamic resolution alone
    cannot hold the budget when the geometry is most of the frame. A window whose median is
    over :data:`FAR` x ``B`` at ``min_scale`` skips the detail levels left, to the last one
    at the last-resort scale that median asks for: no detail level takes that much off.

    Below the last detail level, the last resort: the render scale goes on down from
    ``min_scale`` to ``floor_scale`` (the same steps; ``floor_scale = min_scale`` turns it
    off). On a software rasterizer the full-detail frame at ``min_scale`` can cost several
    budgets, and a blurrier picture at the frame rate beats a sharp one at half of it; on
    the way back up the scale returns to ``min_scale`` before any detail does.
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
        window: int = 20,
        hold: int = 3,
        quantum: float = 0.05,
        cooldown_frames: int = 200,
        min_window: int = 4,
        decide_ms: float = 250.0,
        floor_scale: float | None = None,
    ):
        floor_scale = min(0.25, min_scale) if floor_scale is None else floor_scale
        if not (0.0 < floor_scale <= min_scale):
            raise ValueError(
                f"adapt policy needs 0 < floor_scale <= min_scale, got {floor_scale}, {min_scale}"
            )
        if not (0.0 < min_scale <= max_scale <= 1.0):
            raise ValueError(
                f"adapt policy needs 0 < min_scale <= max_scale <= 1, got {min_scale}, {max_scale}"
            )
        if not (0.0 < low < target < high):
            raise ValueError(
                f"adapt policy needs 0 < low < target < high, got {low}, {target}, {high}"
            )
        self.min_scale, self.max_scale = float(min_scale), float(max_scale)
        self.floor_scale = float(floor_scale)
        self.high, self.low, self.target = high, low, target
        self.window, self.hold, self.quantum = int(window), int(hold), float(quantum)
        self.cooldown_frames = int(cooldown_frames)
        self.min_window = max(1, min(int(min_window), self.window))
        self.decide_ms = float(decide_ms)
        self.changes = 0
        self._samples: list[float] = []
        self._views: list[str] = []  # each sample's FrameMonitor.mark_view
        self._under = 0
        # levels that failed: level -> (blocked until frame index, cooldown in frames)
        self._failed: dict[float, tuple[int, int]] = {}
        self._came_from: float | None = None  # the level before the last step up
        # the last step down: the level it left and that level's p95, until the level it
        # entered is judged; and how long stepping down from a level is held off after a
        # step down from it did not help: level -> (until frame index, hold in frames)
        self._left: tuple[float, float] | None = None
        self._no_help: dict[float, tuple[int, int]] = {}
        # the frames from the first window without a change on (the report's "settled")
        self.settled = SettledFrames(self.window)

    def _quantize_down(self, s: float) -> float:
        q = math.floor(s / self.quantum + 1e-9) * self.quantum
        return round(min(self.max_scale, max(self.min_scale, q)), 6)

    def _quantize_up(self, s: float) -> float:
        q = math.ceil(s / self.quantum - 1e-9) * self.quantum
        return round(min(self.max_scale, max(self.min_scale, q)), 6)

    def _last_resort(self, s: float) -> float:
        """The position of last-resort scale ``s`` (quantised down, kept in
        ``[floor_scale, min_scale - quantum]``)."""
        q = math.floor(s / self.quantum + 1e-9) * self.quantum
        q = min(self.min_scale - self.quantum, max(self.floor_scale, q))
        return round(q - _LAST, 6)

    def _shed(
        self,
        pos: float,
        p95: float | None = None,
        budget: float = 0.0,
        median: float = 0.0,
        lit: bool = False,
    ) -> float:
        """The position one step down from ``pos`` (at or under ``min_scale``): the next
        detail level, or at the last one a lower last-resort scale, one quantum down or, for a
        ``p95`` over ``budget``, as far as the frame's cost asks. A ``median`` over
        :data:`FAR` x ``budget`` skips the detail levels left: the last one, at the scale the
        median asks for (the detail taken as saving nothing, so it errs low, and the climb
        back is in budget); so does ``lit``, a window of frames lit from the static layer's
        G-buffer (no detail level changes their cost)."""
        level = pos_level(self, pos)
        skip = level < _TOP  # far over: the detail levels left are skipped
        if skip and not (p95 is not None and (median > FAR * budget or lit)):
            return self._key(level + 1)
        if skip and self._bottom >= self._key(_TOP):  # no last resort
            return self._key(_TOP)
        s = pos + _LAST if pos < 0.0 else self.min_scale
        wanted = s - self.quantum
        if p95 is not None:  # skipping, from the median: a frame that makes a target is not it
            cost = median if skip and not lit else p95
            wanted = min(wanted, s * math.sqrt(self.target * budget / cost))
        return max(self._last_resort(wanted), self._bottom)

    def _raise(self, pos: float, lit: bool = False) -> float:
        """The position one step up from ``pos``; ``lit`` (frames lit from the static
        layer's G-buffer): past the detail levels, which do not change their cost."""
        if pos < 0.0:  # last resort: the scale first, back to min_scale
            s = round(pos + _LAST + self.quantum, 6)
            top = self._key(0 if lit else _TOP)
            return top if s >= self.min_scale - 1e-9 else round(s - _LAST, 6)
        level = pos_level(self, pos)
        if lit and level > 0:
            return self._key(0)
        return self._key(level - 1) if level > 0 else self._quantize_up(pos + self.quantum)

    def observe(self, mon: FrameMonitor, rec: FrameRecord) -> None:
        super().observe(mon, rec)
        self.settled.add(rec.index, rec.frame_ms, rec.overrun)
        if mon.last_one_off:  # a cost that does not recur (FrameMonitor.one_off)
            return
        self._samples.append(rec.frame_ms)
        self._views.append(mon.last_view)
        n = len(self._samples)
        if n < self.min_window:
            return
        budget = mon.budget_ms
        window = sorted(self._samples[-self.window :])
        p95 = nearest_rank(window, 0.95)
        # before a whole window: frames over budget, most of them (not one slow frame: a
        # still view's layer refresh, a collection), decide after ``min_window`` frames; the
        # others wait for the window, or for ``decide_ms`` of frames
        if n < self.window and sum(self._samples) < self.decide_ms:
            if nearest_rank(window, 0.5) <= self.high * budget:
                return
        pos = self._position(mon)
        new = pos
        left, self._left = self._left, None
        median = nearest_rank(window, 0.5)
        cost, lit = self._cost(window, p95, median)
        if left is not None and cost > self.high * budget and median > WORSE * left[1]:
            # the step down just taken made the frames slower (a still view's frames are the
            # static layer's copy and the traffic: below scale 1 the upscale costs more
            # than the pixels save; at 1920x1080 p95 9.3 -> 14 ms): back, and hold there,
            # over the budget, rather than walk on down the ladder
            new = self._undo_step(left[0], rec.index)
        elif cost > self.high * budget and pos > self._bottom and self._holding(pos, rec.index):
            pass  # a step down from here did not help of late: hold
        elif cost > self.high * budget and pos > self._bottom:
            new = self._step_down(pos, cost, budget, window, lit, rec.index)
        elif cost < self.low * budget and pos < self.max_scale:
            self._under += 1
            if self._under >= self.hold:
                new = self._raise(pos, lit)
                # a level that failed recently (or anything above it) is not retried yet
                live = [lv for lv, (until, _) in self._failed.items() if rec.index < until]
                if live and new >= min(live) - 1e-6:
                    new = max(pos, self._below(min(live)))
                self._under = 0
        else:
            self._under = 0
        self._came_from = pos if new > pos else None
        scale, level = self._split(new, lit)
        if new != pos or level != mon.detail_level:  # (a last resort's level: _split)
            log.debug(
                "adapt: p95 (still view: median) %.2f ms, render scale %.2f -> %.2f, detail level %d -> %d",
                cost, mon.scale, scale, mon.detail_level, level,
            )  # fmt: skip
            mon.scale, mon.detail_level = scale, level
            self.changes += 1
            self.settled.changed()
            self._samples.clear()
            self._views.clear()
        else:
            # keep only one window of history at this level
            del self._samples[: -self.window]
            del self._views[: -self.window]

    def _cost(self, window: list[float], p95: float, median: float) -> tuple[float, bool]:
        """What a window of frames is judged by, and whether they were lit from the static
        layer (FrameMonitor.mark_view). A still view's window (most frames copied the layer)
        by its median, the layer's copy and the traffic: its slow frames are refresh parts
        and the machine's noise, which a step does not make cheaper (a relight strip is the
        same number of pixels at any scale) while the step draws the layer anew at the new
        scale: at 1280x720 dawn, two 12 ms frames of a window made a step to 0.90 whose
        refresh made 50 frames over 10 ms, four of 34-50 ms. Others by the p95. Frames lit
        from the layer's G-buffer are the pixels' cost: the detail levels (the layer's
        triangles) take nothing off it, and each level drew the layer anew (the demo's
        descent: 25-41 ms at each of levels 1-7, at scale 0.5)."""
        views = self._views[-len(window) :]
        lit = 2 * views.count("lit") > len(window)
        return (median if 2 * views.count("still") > len(window) else p95), lit

    def _step_down(
        self, pos: float, cost: float, budget: float, window: list[float], lit: bool, index: int
    ) -> float:
        """The position a window over ``high`` x ``budget`` at ``pos`` steps down to (or back
        to the level before a step up just taken); ``pos`` fails for a cooldown."""
        if self._came_from is not None:  # the step up just taken was one too many
            new = self._came_from
        elif pos <= self.min_scale + 1e-9:  # the scale is at min_scale: shed detail
            # the median of an even window between its two middle frames: a moving
            # view's frames alternate fast and slow (7, 11, 31, 71 ms)
            new = self._shed(pos, cost, budget, statistics.median(window), lit)
        else:
            wanted = pos * math.sqrt(self.target * budget / cost)
            new = self._quantize_down(min(wanted, pos - self.quantum))
        key = round(pos, 6)
        prev = self._failed.get(key)
        # the same level failed again: back off twice as long (up to 32x)
        cooldown = min(prev[1] * 2, 32 * self.cooldown_frames) if prev else self.cooldown_frames
        self._failed[key] = (index + cooldown, cooldown)
        self._under = 0
        if self._came_from is None:
            self._left = (pos, cost)
        return new

    def _undo_step(self, back: float, index: int) -> float:
        """Return to ``back`` after a step down from it that did not help, and hold off
        stepping down from it for ``cooldown_frames`` frames, twice as long each time it
        happens again (up to 32x); its own failure is forgotten."""
        key = round(back, 6)
        prev = self._no_help.get(key)
        hold = min(prev[1] * 2, 32 * self.cooldown_frames) if prev else self.cooldown_frames
        self._no_help[key] = (index + hold, hold)
        self._failed.pop(key, None)
        self._under = 0
        return back

    def _holding(self, pos: float, index: int) -> bool:
        until = self._no_help.get(round(pos, 6))
        return until is not None and index < until[0]

    # Positions on the ladder as one number, higher = more quality: the render scale while
    # the detail is full, then min_scale - level / 1000 for the detail levels below it
    # (simplugin.render.detail.DETAIL_LEVELS), so "above", "below" and the cooldowns
    # work the same on both parts of the ladder.
    @property
    def _bottom(self) -> float:
        if self.floor_scale < self.min_scale - self.quantum + 1e-9:
            return self._last_resort(self.floor_scale)
        return self._key(_TOP)

    def _key(self, level: int) -> float:
        level = max(0, min(level, len(DETAIL_LEVELS) - 1))
        return round(self.min_scale - level * _DETAIL_STEP, 6)

    def _split(self, pos: float, lit: bool = False) -> tuple[float, int]:
        """The render scale and detail level of a ladder position. A last-resort scale's
        level is the last, but full detail for frames lit from the static layer's G-buffer
        (``lit``): no level changes what those cost, and the last drops the specular term
        and the objects under 16 pixels of the scaled frame (at the demo's scale 0.25,
        under 64 pixels of the output)."""
        if pos < 0.0:
            return round(pos + _LAST, 6), 0 if lit else _TOP
        if pos < self.min_scale - 1e-9:
            return self.min_scale, pos_level(self, pos)
        return pos, 0

    def _position(self, mon) -> float:
        if mon.scale < self.min_scale - 1e-9:  # a last-resort scale
            return round(mon.scale - _LAST, 6)
        if mon.detail_level > 0:
            return self._key(mon.detail_level)
        return round(mon.scale, 6)

    def _below(self, pos: float) -> float:
        """The next position down from ``pos``."""
        if pos <= self.min_scale + 1e-9:
            return self._shed(pos)
        return self._quantize_down(pos - self.quantum)

    def describe(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "min_scale": self.min_scale,
            "floor_scale": self.floor_scale,
            "max_scale": self.max_scale,
            "high": self.high,
            "low": self.low,
            "target": self.target,
            "window": self.window,
            "hold": self.hold,
            "quantum": self.quantum,
            "changes": self.changes,
            "detail_levels": [d.as_dict() for d in DETAIL_LEVELS],
        }


def make_policy(
    name: str,
    *,
    min_scale: float = 0.5,
    strict_consecutive: int = 5,
    floor_scale: float | None = None,
) -> Policy:
    """A policy by name (``report``, ``adapt``, ``strict``); ``floor_scale`` above ``min_scale``
    is taken as ``min_scale`` (no last resort)."""
    if name == "report":
        return ReportPolicy()
    if name == "adapt":
        floor = None if floor_scale is None else min(floor_scale, min_scale)
        return AdaptPolicy(min_scale=min_scale, floor_scale=floor)
    if name == "strict":
        return StrictPolicy(strict_consecutive)
    raise ValueError(f"unknown budget policy {name!r}; one of {', '.join(POLICIES)}")
