"""Cross-process through pty pairs: ``simplugin host`` in one process, ``simplugin monitor``
in another, NMEA and SLCAN. The test links the two ptys (what ``socat`` would do) and checks
that the monitor decoded exactly what the host sent, and that the status came back."""

from __future__ import annotations

import json
import os
import select
import signal
import subprocess
import sys
import threading
import time
import tty
from datetime import datetime, timedelta, timezone

import pytest

pytestmark = [
    pytest.mark.timeout(60),
    pytest.mark.skipif(not hasattr(os, "openpty"), reason="needs ptys"),
]
PYTHON = sys.executable


class PtyLink:
    """Two pty pairs whose masters are joined by a relay thread: whatever a process writes
    to one slave comes out of the other."""

    def __init__(self):
        self.a_master, self.a_slave = os.openpty()
        self.b_master, self.b_slave = os.openpty()
        for fd in (self.a_slave, self.b_slave):
            tty.setraw(fd)  # no echo, no CR/LF translation before the product opens it
        self.a_path, self.b_path = os.ttyname(self.a_slave), os.ttyname(self.b_slave)
        self.bytes = {"a->b": 0, "b->a": 0}
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._relay, daemon=True)
        self._thread.start()

    def _relay(self):
        pairs = {self.a_master: (self.b_master, "a->b"), self.b_master: (self.a_master, "b->a")}
        while not self._stop.is_set():
            ready, _, _ = select.select(list(pairs), [], [], 0.05)
            for fd in ready:
                try:
                    data = os.read(fd, 4096)
                except OSError:
                    continue
                out, name = pairs[fd]
                self.bytes[name] += len(data)
                os.write(out, data)

    def close(self):
        self._stop.set()
        self._thread.join(2)
        for fd in (self.a_master, self.a_slave, self.b_master, self.b_slave):
            os.close(fd)


def run_pair(host_url: str, monitor_url: str, host_args: list[str], host_s: float = 3.0):
    """Start the monitor, then the host for ``host_s`` seconds; stop the monitor after."""
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    monitor = subprocess.Popen(
        [PYTHON, "-m", "simplugin", "monitor", "--source", monitor_url, "--json"]
        + ["--send-status", "--duration", "40", "--interval", "0.5"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    try:
        # wait until the monitor has its port open (its first state line)
        first = monitor.stdout.readline()
        assert first, monitor.stderr.read()
        host = subprocess.run(
            [PYTHON, "-m", "simplugin", "host", "--bus", host_url, "--json"]
            + ["--duration", str(host_s), *host_args],
            capture_output=True,
            text=True,
            env=env,
            timeout=30,
        )
        assert host.returncode == 0, host.stderr
        time.sleep(0.5)  # the last frames in flight
        monitor.send_signal(signal.SIGTERM)
        out, err = monitor.communicate(timeout=10)
    finally:
        if monitor.poll() is None:
            monitor.kill()
            monitor.communicate()
    assert monitor.returncode == 0, err
    host_lines = [json.loads(line) for line in host.stdout.splitlines()]
    monitor_lines = [json.loads(line) for line in [first, *out.splitlines()]]
    return host_lines, monitor_lines


def received_times(monitor_lines):
    return [
        (m["seconds"], m.get("date"))
        for m in monitor_lines
        if m["type"] == "update" and m["kind"] == "TimeUpdate"
    ]


def test_nmea_host_process_to_monitor_process_over_a_pty():
    link = PtyLink()
    try:
        host, monitor = run_pair(
            f"serial://{link.a_path}?baud=115200",
            f"serial://{link.b_path}?baud=115200",
            ["--speed", "20", "--start", "23:59:30", "--date", "2024-12-31", "--weather-cycle"],
        )
    finally:
        link.close()
    sent = [(h["seconds"], h["date"]) for h in host if h.get("sent") == "time"]
    got = received_times(monitor)
    assert len(sent) >= 20
    assert got == sent  # every ZDA, to the centisecond, in order, none lost
    assert ("2025-01-01") in {d for _, d in got}  # across midnight and the new year
    states = [m for m in monitor if m["type"] == "state"]
    assert states[-1]["clock"] in ("locked", "holdover") and states[-1]["rate"] == 20.0
    assert states[-1]["counters"]["rejects"] == {}
    # The monitor's last reading follows the host's last ZDA: at 20x the clock runs on
    # 20 s per wall second after it, so the bound is in host messages, not wall time (on a
    # loaded machine the run lasts longer and ends later in the new year; issue 17).
    last_s, last_d = sent[-1]
    last = datetime.fromisoformat(last_d).replace(tzinfo=timezone.utc) + timedelta(seconds=last_s)
    final = datetime.fromisoformat(states[-1]["utc"])
    assert final.date().isoformat() == "2025-01-01"
    assert -1.0 <= (final - last).total_seconds() <= 20.0 * 3.0  # within the 3 s holdover
    weather = [m for m in monitor if m["type"] == "update" and m["kind"] == "WeatherUpdate"]
    assert {w.get("condition") for w in weather} >= {"clear"}
    summary = host[-1]
    assert summary["summary"] and summary["statuses"] >= 1  # $PSIMS came back
    assert summary["last_status"]["mode"] == 1


def test_slcan_host_process_to_monitor_process_over_a_pty():
    link = PtyLink()
    try:
        host, monitor = run_pair(
            f"slcan://{link.a_path}@115200",
            f"slcan://{link.b_path}@115200",
            ["--speed", "5", "--start", "12:00", "--date", "2024-06-21"],
        )
    finally:
        link.close()
    sent = []
    for h in host:
        if h.get("sent") == "time":
            sent.append((h["seconds"], None))  # 200: float32 seconds of day
            if "utc" in h:
                sent.append((float(h["utc"]), None))  # 1200: whole seconds
    got = [(s, None) for s, _ in received_times(monitor)]
    assert len(sent) >= 30
    assert got == sent
    dates = [m["date"] for m in monitor if m["type"] == "update" and m["kind"] == "DateUpdate"]
    assert dates and set(dates) == {"2024-06-21"}
    states = [m for m in monitor if m["type"] == "state"]
    last = states[-1]
    assert last["counters"]["rejects"] == {} and last["counters"]["gaps"] == {}
    assert last["utc"].startswith("2024-06-21T12:00")
    summary = host[-1]
    assert summary["statuses"] >= 2  # 210 and 211 came back over the same wire
    assert summary["last_status"]["mode"] == 1 and summary["last_status"]["frame"] > 0
