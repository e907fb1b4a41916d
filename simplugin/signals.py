"""SIGTERM and SIGHUP stop a command the way Ctrl-C (SIGINT) does.

systemd, docker and CI stop a process with SIGTERM; a closed terminal sends SIGHUP. Inside
:func:`stop_signals` both raise :class:`KeyboardInterrupt` in the main thread, so every
long-running command (``run``, ``demo``, ``monitor``, ``host``, ``timelapse``) ends through
the code that already handles Ctrl-C: the frame loop writes its report and frame log, the
sources are closed, and the process exits 130. Only the first signal interrupts; a second
one while the command is finishing is logged and ignored, so it cannot cut the report off
half-way (a third SIGINT still works as usual: SIGINT is left alone).

Python prints and drops an exception raised while the main thread runs a ``__del__`` (every
moderngl object has one), a weakref callback or a generator's clean-up; a stop signal that
lands there would be spent with the loop still running. So the frame loop also calls
:func:`check_stop` once a frame, which raises the stop that was lost.
"""

from __future__ import annotations

import contextlib
import logging
import signal
import threading
from collections.abc import Iterator

log = logging.getLogger(__name__)

STOP_SIGNALS = tuple(
    s for s in (getattr(signal, "SIGTERM", None), getattr(signal, "SIGHUP", None)) if s
)


class Stopped(KeyboardInterrupt):
    """KeyboardInterrupt raised for SIGTERM/SIGHUP (``signum`` says which)."""

    def __init__(self, signum: int):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


_received: dict = {"signal": None}  # the state of the innermost stop_signals block


def check_stop() -> None:
    """Raise :class:`Stopped` if a stop signal came inside :func:`stop_signals`. Called once
    a pass by a loop that a stop ends (its first raise, from the handler, ends the loop, so
    this raises only one that was lost); a no-op outside the block, as in an embedding host."""
    if _received["signal"] is not None:
        raise Stopped(_received["signal"])


@contextlib.contextmanager
def stop_signals() -> Iterator[dict]:
    """Install the handlers for the block (main thread only; elsewhere a no-op). Yields a
    dict whose ``"signal"`` is the number of the first stop signal received (or None)."""
    global _received
    state: dict = {"signal": None}
    if threading.current_thread() is not threading.main_thread():
        yield state
        return

    def handler(signum, _frame):
        if state["signal"] is not None:
            log.warning("%s again: already stopping", signal.Signals(signum).name)
            return
        state["signal"] = signum
        log.warning("%s: stopping as for Ctrl-C", signal.Signals(signum).name)
        raise Stopped(signum)

    previous, outer = {}, _received
    for s in STOP_SIGNALS:
        previous[s] = signal.signal(s, handler)
    _received = state
    try:
        yield state
    finally:
        for s, h in previous.items():
            signal.signal(s, h)
        _received = outer
