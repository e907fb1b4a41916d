"""The frame loop runs with a 1 ms thread switch interval (a bus reader thread holding the GIL
for CPython's default 5 ms would take half a frame budget from the render thread;
bench/bench_poll.py measures it) and gives the process its own setting back afterwards."""

from __future__ import annotations

import sys

import pytest

from simplugin.cli import main
from simplugin.frameloop import LOOP_SWITCH_INTERVAL_S, FrameLoop


@pytest.mark.gl
def test_loop_sets_and_restores_the_switch_interval(monkeypatch):
    seen = []
    real = FrameLoop._frame

    def frame(self, sched):
        seen.append(sys.getswitchinterval())
        return real(self, sched)

    monkeypatch.setattr(FrameLoop, "_frame", frame)
    before = sys.getswitchinterval()
    assert before > LOOP_SWITCH_INTERVAL_S  # CPython's default (5 ms) unless changed
    rc = main(["run", "--scene", "test", "--offscreen", "--size", "32x18", "--frames", "3"])
    assert rc == 0
    assert seen and all(abs(s - LOOP_SWITCH_INTERVAL_S) < 1e-9 for s in seen)
    assert sys.getswitchinterval() == before
