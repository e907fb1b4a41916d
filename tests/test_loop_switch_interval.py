"""The frame loop runs with a 1 ms thread switch interval (a bus reader thread holding the GIL
for CPython's default 5 ms would take half a frame budget from the render thread;
bench/bench_poll.py measures it) and with what existed before it frozen out of the garbage
collector, and gives the process both back afterwards."""

from __future__ import annotations

import gc
import sys

import pytest

from simplugin.cli import main
from simplugin.frameloop import LOOP_SWITCH_INTERVAL_S, FrameLoop


def _seen_in_frames(monkeypatch, probe) -> list:
    """``probe()`` in every frame of a short ``simplugin run`` of the test scene."""
    seen = []
    real = FrameLoop._frame

    def frame(self, sched):
        seen.append(probe())
        return real(self, sched)

    monkeypatch.setattr(FrameLoop, "_frame", frame)
    rc = main(["run", "--scene", "test", "--offscreen", "--size", "32x18", "--frames", "3"])
    assert rc == 0
    return seen


@pytest.mark.gl
def test_loop_sets_and_restores_the_switch_interval(monkeypatch):
    before = sys.getswitchinterval()
    assert before > LOOP_SWITCH_INTERVAL_S  # CPython's default (5 ms) unless changed
    seen = _seen_in_frames(monkeypatch, sys.getswitchinterval)
    assert seen and all(abs(s - LOOP_SWITCH_INTERVAL_S) < 1e-9 for s in seen)
    assert sys.getswitchinterval() == before


@pytest.mark.gl
def test_loop_freezes_what_exists_out_of_the_collector_and_thaws_it_after(monkeypatch):
    # A full collection used to walk the scene's and the renderer's objects in the middle
    # of a frame (21-23 ms at 640x360: budget/timing.py, loop_process); frozen, the
    # collector passes over them.
    assert gc.get_freeze_count() == 0
    seen = _seen_in_frames(monkeypatch, gc.get_freeze_count)
    assert len(seen) == 3 and min(seen) > 1000  # the loaded scene, renderer, settings, ...
    assert gc.get_freeze_count() == 0  # given back to the collector
    assert gc.isenabled()
