"""SIGTERM and SIGHUP stop every long-running command as SIGINT does (issue 16, item 4):
a real subprocess, a real os.kill; the report and the frame log are written, exit 130."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from simplugin.errors import EXIT_INTERRUPTED


def _start(argv, tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env["PYTHONFAULTHANDLER"] = "1"  # SIGABRT prints every thread's stack (_wait)
    return subprocess.Popen(
        [sys.executable, "-u", "-m", "simplugin", *argv],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=tmp_path,
        env=env,
    )


def _wait(proc, timeout=60.0):
    """``proc.wait``; a child that has not ended after ``timeout`` is sent SIGABRT, on which
    faulthandler prints where each of its threads was, and the test fails with that."""
    try:
        return proc.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.send_signal(signal.SIGABRT)
        proc.wait(timeout=30)
        pytest.fail(f"still running {timeout:g} s after the signal:\n{proc.stderr.read()}")


def _wait_for_line(proc, text, timeout=60.0):
    """Read stdout until a line containing ``text`` (then the loop is about to start)."""
    import threading

    seen = threading.Event()
    lines: list[str] = []

    def reader():
        for line in proc.stdout:
            lines.append(line)
            if text in line:
                seen.set()

    threading.Thread(target=reader, daemon=True).start()
    if not seen.wait(timeout):
        proc.kill()
        raise AssertionError(f"no {text!r} line: {lines}")
    return lines


def _wait_for(proc, predicate, timeout=60.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return
        if proc.poll() is not None:
            raise AssertionError(f"ended early: {proc.returncode} {proc.stderr.read()}")
        time.sleep(0.05)
    proc.kill()
    raise AssertionError("never got going")


@pytest.mark.gl
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP, signal.SIGINT])
def test_run_writes_its_report_and_frame_log_on_a_stop_signal(tmp_path, sig):
    rep, log = tmp_path / "r.json", tmp_path / "f.csv"
    proc = _start(
        ["run", "--scene", "test", "--offscreen", "--size", "32x18", "--fps", "60"]
        + ["--report", str(rep), "--frame-log", str(log)],
        tmp_path,
    )
    _wait_for_line(proc, "offscreen")
    time.sleep(1.5)  # some frames
    os.kill(proc.pid, sig)
    _wait(proc)
    err = proc.stderr.read()
    assert proc.returncode == EXIT_INTERRUPTED, err
    assert "Traceback" not in err
    data = json.loads(rep.read_text())
    assert data["frames_rendered"] > 0
    assert data["stopped_by"] == (
        "KeyboardInterrupt: " if sig == signal.SIGINT else "Stopped: "
    ) + ("" if sig == signal.SIGINT else signal.Signals(sig).name)
    assert len(log.read_text().splitlines()) >= 2


@pytest.mark.gl
def test_demo_stops_on_sigterm_with_its_report(tmp_path):
    proc = _start(
        ["demo", "--offscreen", "--scene", "test", "--size", "32x18", "--out", "d"], tmp_path
    )
    _wait_for_line(proc, "offscreen")
    time.sleep(1.5)  # into the loop
    os.kill(proc.pid, signal.SIGTERM)
    _wait(proc)
    err = proc.stderr.read()
    assert proc.returncode == EXIT_INTERRUPTED, err
    assert json.loads((tmp_path / "d" / "report.json").read_text())["frames_rendered"] > 0


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP])
def test_monitor_stops_on_a_stop_signal(tmp_path, sig):
    proc = _start(["monitor", "--source", "none", "--interval", "0.2"], tmp_path)
    time.sleep(1.5)
    assert proc.poll() is None
    os.kill(proc.pid, sig)
    out, err = proc.communicate(timeout=30)
    assert proc.returncode in (0, EXIT_INTERRUPTED), err
    assert "Traceback" not in err


@pytest.mark.gl
def test_run_prints_a_status_line_while_running(tmp_path):
    proc = _start(
        ["run", "--scene", "test", "--offscreen", "--size", "32x18", "--status-every", "0.5"],
        tmp_path,
    )
    _wait_for_line(proc, "offscreen")
    time.sleep(2.5)
    os.kill(proc.pid, signal.SIGTERM)
    _wait(proc)
    err = proc.stderr.read()
    lines = [x for x in err.splitlines() if " run: " in x and " fps, render scale " in x]
    assert len(lines) >= 2, err


class _InDel:
    """Sends this process SIGTERM from its ``__del__`` and runs on there until the handler has
    run: Python prints and drops an exception raised in a ``__del__`` (a moderngl object's, in
    the loop), so the handler's KeyboardInterrupt never reaches the loop."""

    def __init__(self, state):
        self.state = state

    def __del__(self):
        os.kill(os.getpid(), signal.SIGTERM)
        deadline = time.monotonic() + 10.0
        while self.state["signal"] is None and time.monotonic() < deadline:
            time.sleep(0.001)


@pytest.mark.gl
def test_a_stop_signal_lost_in_a_del_still_ends_the_loop_at_the_next_frame(monkeypatch):
    from simplugin.frameloop import FrameLoop, LoopOptions
    from simplugin.settings import Settings
    from simplugin.signals import Stopped, stop_signals

    dropped: list = []
    monkeypatch.setattr(sys, "unraisablehook", lambda u: dropped.append(u.exc_type))
    with stop_signals() as state:

        class Renderer:  # draws nothing; at its fifth frame an _InDel is dropped
            triangles_in_scene = 0

            def __init__(self, ctx, scene, ambient):
                self.ctx, self.frames = ctx, 0

            def set_ambient(self, table):
                pass

            def render(self, fbo, camera, viewport, inputs, sim_time_s=0.0, **kw):
                fbo.use()
                self.ctx.clear(0.2, 0.5, 0.0)
                self.frames += 1
                if self.frames == 5:
                    _InDel(state)  # made and dropped: its __del__ runs here

            def release(self):
                pass

        settings = Settings().override(
            {"scene.path": "test", "display.mode": "offscreen", "display.size": (32, 18)}
        )
        loop = FrameLoop(settings, LoopOptions(frames=200), renderer_factory=Renderer)
        with pytest.raises(Stopped):
            loop.run()
    assert dropped == [Stopped]  # the handler did raise, and Python dropped it
    assert state["signal"] == signal.SIGTERM
    assert loop.report["frames_rendered"] == 5  # not 200: the next frame raised it again


def test_check_stop_raises_only_inside_a_block_that_received_a_signal():
    from simplugin.signals import Stopped, check_stop, stop_signals

    check_stop()  # outside any block (an embedding host): nothing
    with stop_signals() as outer:
        check_stop()  # nothing received yet
        with stop_signals() as inner:
            inner["signal"] = signal.SIGHUP  # as the handler records it
            with pytest.raises(Stopped, match="SIGHUP"):
                check_stop()
        check_stop()  # the outer block's state again: nothing received there
        outer["signal"] = signal.SIGTERM
        with pytest.raises(Stopped, match="SIGTERM"):
            check_stop()
    check_stop()  # and nothing once the blocks are left
