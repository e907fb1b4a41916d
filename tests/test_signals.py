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
    return subprocess.Popen(
        [sys.executable, "-u", "-m", "simplugin", *argv],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=tmp_path,
        env=env,
    )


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
    proc.wait(timeout=60)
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
    proc.wait(timeout=60)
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
    proc.wait(timeout=60)
    err = proc.stderr.read()
    lines = [x for x in err.splitlines() if " run: " in x and " fps, render scale " in x]
    assert len(lines) >= 2, err
