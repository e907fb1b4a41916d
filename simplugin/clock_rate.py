"""The host's time rate from its time messages alone (pure; no I/O, wall time injected).

:class:`RateEstimator` is the estimate :class:`simplugin.clock.SimClock` uses when the host
sends no rate (``rate_source = "auto"`` until a rate message comes, or ``"estimate"``); the
clock module's docstring tells how it works: the interval of rates that fits every pair of
the last ``window_s`` of time messages, the restart at a change, and the provisional freeze
(and resume) on the first repeated (first advanced) whole second.
"""

from __future__ import annotations

from collections.abc import Sequence

MAX_RATE = 100000.0


class RateEstimator:
    """The host's time rate from its time messages alone (pure; see the module docstring).

    ``add(wall, host_s, resolution_s)`` takes one message (``host_s``: simulated epoch
    seconds, the lower end of its resolution step; ``wall``: when it was received) and
    returns ``(rate, changed)``: the estimate (``None`` until two messages) and whether
    the messages showed a change (no single rate fits them all): ``True``, or ``"step"``
    when the host's time went back between the last two (no rate fits those two).
    """

    def __init__(
        self,
        window_s: float = 10.0,
        jitter_s: float = 0.1,
        max_samples: int = 32,
        refine: float = 0.1,
    ):
        if not window_s > 0.0:
            raise ValueError("rate_window_s must be > 0")
        if not jitter_s >= 0.0:
            raise ValueError("rate_jitter_s must be >= 0")
        self.window_s = float(window_s)
        self.jitter_s = float(jitter_s)
        self.max_samples = int(max_samples)
        self.refine = float(refine)  # a new fit within this share of the rate refines it
        self.samples: list[tuple[float, float, float]] = []  # (wall, host lo, resolution)
        self.rate: float | None = None
        self.changes = 0
        self.held: float | None = None  # a provisional rate (a freeze or a resume)
        # the host's fraction sits within the stamps' jitter of a whole second (a repeat or
        # a skipped second at a steady rate): a repeat proves nothing until the next restart
        self.edge = False
        self.false_holds = 0  # provisional freezes the next message withdrew

    @property
    def current(self) -> float | None:
        """The estimate: the provisional rate while one is held, else the fitted rate."""
        return self.held if self.held is not None else self.rate

    def reset(self, rate: float | None = None) -> None:
        """Forget all but the last message; ``rate`` becomes the estimate."""
        self.samples = self.samples[-1:]
        self.rate = rate
        self.held = None

    def _provisional(self) -> float | None:
        """A rate the last two messages suggest before they can prove it, or ``None``.

        With whole seconds once a second, a freeze shows first as the same second twice,
        and a resume as one second on: a host running at the fitted rate (a frozen one)
        sends the same only when its fraction sat within the stamps' jitter of a whole
        second. Read as a freeze (a resume) at once, within 2 s of the instant; the next
        message confirms it (no single rate fits: the restart) or withdraws it.
        """
        (wa, ha, ra), (wb, hb, rb) = self.samples[-2:]
        dw = wb - wa
        if ra != rb or self.rate is None or not 0.9 * rb <= dw:
            return None
        if (
            self.rate > 0.0
            and self.rate * self.jitter_s < rb
            and hb - ha > self.rate * dw + 0.5 * rb
        ):
            self.edge = True  # a skipped second that still fits the rate: jitter at the edge
            return None
        if (
            hb == ha
            and not self.edge
            and self.rate * dw >= 0.9 * rb
            and self.rate * self.jitter_s < rb
        ):
            return 0.0  # a repeat at 1x (10x and up: no rate fits, the estimator sees it)
        if self.rate == 0.0 and abs(hb - ha - rb) < 1e-9 and dw < 1.5 * rb:
            lo, hi = self._interval(self.samples[-2:])
            pick = self._pick(lo, hi)
            return pick if pick > 0.0 else None
        return None

    def _interval(self, samples: Sequence[tuple[float, float, float]]) -> tuple[float, float]:
        """The rates that fit every pair of ``samples`` (lo > hi: none)."""
        slack = self.jitter_s * max(self.rate if self.rate is not None else 1.0, 1.0)
        lo, hi = -MAX_RATE, MAX_RATE  # not clamped at 0, so the middle is not biased
        for i, (wa, ha, ra) in enumerate(samples):
            for wb, hb, rb in samples[i + 1 :]:
                dw = wb - wa
                if dw <= 1e-6:
                    continue
                dh = hb - ha
                lo = max(lo, (dh - ra - slack) / dw)
                hi = min(hi, (dh + rb + slack) / dw)
        return lo, hi

    @staticmethod
    def _pick(lo: float, hi: float) -> float:
        mid = 0.5 * (lo + hi)
        nearest = float(round(mid))
        if lo <= nearest <= hi:
            return max(0.0, nearest)
        return min(max(0.0, mid), MAX_RATE)

    def add(
        self, wall: float, host_s: float, resolution_s: float
    ) -> tuple[float | None, bool | str]:
        if self.samples and wall - self.samples[-1][0] < 0.9 * max(resolution_s, 1e-3):
            # messages closer together than their resolution add nothing but noise to a
            # pair (whole seconds four times a second): one per resolution step
            return self.current, False
        self.samples.append((wall, host_s, resolution_s))
        cutoff = wall - self.window_s
        while len(self.samples) > 2 and (
            self.samples[0][0] < cutoff or len(self.samples) > self.max_samples
        ):
            self.samples.pop(0)
        if len(self.samples) < 2:
            return self.rate, False
        lo, hi = self._interval(self.samples)
        if lo > hi or hi < 0.0:  # no rate fits: a change between the last two messages
            return self._restart()
        if self.held is not None:
            self.held = None
            if self.rate is not None and lo <= self.rate <= hi:
                # the message after a provisional rate still fits the old one: withdrawn
                self.false_holds += 1
                self.edge = True
                return self.rate, True
        provisional = self._provisional()
        if provisional is not None:
            self.held = provisional
            return provisional, True
        if self.rate is None or not lo <= self.rate <= hi:
            pick = self._pick(lo, hi)
            if self.rate is not None and abs(pick - self.rate) > self.refine * max(self.rate, 1.0):
                # far from the rate that fitted so far: the host changed it; the window's
                # older messages only blur the new rate, start again from the last two
                return self._restart()
            self.rate = pick
        return self.rate, False

    def _restart(self) -> tuple[float | None, bool | str]:
        self.changes += 1
        self.held = None
        self.edge = False  # the host changed: its fraction at the messages with it
        lo, hi = self._interval(self.samples[-2:])
        # the last pair straddles the change: its rate is provisional, and the next
        # message pairs with the last one only
        self.samples = self.samples[-1:]
        if lo > hi or hi < 0.0:  # the host's time went back: a step; keep the rate
            return self.rate, "step"
        self.rate = self._pick(lo, hi)
        return self.rate, True
