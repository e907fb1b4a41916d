"""``--record FILE`` and the stdin source, end to end: record what a real python-can virtual
bus, a pty pair or a pipe carries while ``simplugin monitor`` (or ``run``) decodes it, play
the file back with ``replay://``, and get the same decoded updates."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
import time
import tty
from datetime import date

import can
import pytest

from bus_adapters.canaerospace import CanAerospaceProfile
from bus_adapters.nmea import encode_zda, sentence
from simplugin.cli import main

pytestmark = pytest.mark.timeout(90)
PYTHON = sys.executable
ENV = dict(os.environ, PYTHONUNBUFFERED="1")
PROFILE = CanAerospaceProfile(node_id=1)


def updates(stdout: str) -> list[dict]:
    """The decoded updates of ``monitor --json`` output, without the clock's reaction
    (which depends on when they arrived)."""
    out = []
    for line in stdout.splitlines():
        obj = json.loads(line)
        if obj["type"] == "update":
            obj.pop("clock_action")
            out.append(obj)
    return out


def last_state(stdout: str) -> dict:
    return [json.loads(x) for x in stdout.splitlines() if '"type": "state"' in x][-1]


def replay(path, capsys) -> tuple[list[dict], dict]:
    assert main(["monitor", "--source", f"replay://{path}?speed=0", "--json"]) == 0
    out = capsys.readouterr().out
    return updates(out), last_state(out)


# ---- CAN: python-can virtual bus, every log format python-can writes ---------------------


def _send_when_heard(channel: str, frames: list[can.Message]) -> threading.Thread:
    from can.interfaces import virtual

    def work():
        with can.Bus(interface="virtual", channel=channel, ignore_config=True) as bus:
            end = time.perf_counter() + 20
            while len(virtual.channels.get(channel, ())) < 2 and time.perf_counter() < end:
                time.sleep(0.01)  # until the monitor's bus is on the channel
            for msg in frames:
                bus.send(msg)
                time.sleep(0.01)

    thread = threading.Thread(target=work, daemon=True)
    thread.start()
    return thread


def _can_frames() -> list[can.Message]:
    frames = []
    for i in range(12):
        fid, data = PROFILE.encode("time_of_day", i, value=43200.0 + i)
        frames.append(can.Message(arbitration_id=fid, data=data, is_extended_id=False))
        if i == 5:  # a frame the profile rejects: recorded all the same
            frames.append(can.Message(arbitration_id=fid, data=b"\x01", is_extended_id=False))
    return frames


@pytest.mark.parametrize("suffix", ["asc", "blf", "log"])
def test_can_record_replays_to_the_same_updates(tmp_path, capsys, suffix):
    channel = f"record-{suffix}-{os.getpid()}"
    rec = tmp_path / f"bus.{suffix}"
    frames = _can_frames()
    sender = _send_when_heard(channel, frames)
    code = main(
        ["monitor", "--source", f"can://virtual/{channel}", "--record", str(rec), "--json"]
        + ["--count", "12", "--duration", "30", "--interval", "60"]
    )
    sender.join(10)
    live_out = capsys.readouterr().out
    assert code == 0
    live = updates(live_out)
    assert [u["seconds"] for u in live] == [43200.0 + i for i in range(12)]
    assert last_state(live_out)["counters"]["rejects"] == {"wrong_length": 1}
    assert len(list(can.LogReader(str(rec)))) == len(frames)  # every frame, the bad one too
    again, state = replay(rec, capsys)
    assert again == live
    assert state["counters"]["rejects"] == {"wrong_length": 1}


def test_can_record_to_an_unknown_format_is_one_line(tmp_path, capsys):
    code = main(["monitor", "--source", "can://virtual/x", "--record", str(tmp_path / "a.xyz")])
    err = capsys.readouterr().err
    assert code == 3 and len(err.strip().splitlines()) == 1 and "a.xyz" in err


# ---- NMEA: a pty pair, and a pipe on standard input --------------------------------------


def _stop(monitor: subprocess.Popen, *fds: int) -> None:
    """Kill the monitor if it still runs, and close the pty's ends."""
    if monitor.poll() is None:
        monitor.kill()
        monitor.communicate()
    for fd in fds:
        os.close(fd)


def _recording_monitor(source: str, rec, count: int) -> subprocess.Popen:
    """``simplugin monitor --json --record REC`` on ``source`` in its own process, until
    ``count`` updates (or 30 s)."""
    return subprocess.Popen(
        [PYTHON, "-m", "simplugin", "monitor", "--json", "--interval", "60"]
        + ["--count", str(count), "--source", source, "--record", str(rec), "--duration", "30"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=ENV,
    )


def nmea_input(n: int = 10) -> bytes:
    lines = [encode_zda(36000.0 + i, date(2024, 6, 21)) for i in range(n)]
    lines.insert(3, "$GPZDA,bad*00")  # a bad checksum: rejected live and in the replay
    lines.insert(6, sentence("PSIMW,fog,1,800,1"))
    return ("\r\n".join(lines) + "\r\n").encode()


def test_serial_record_over_a_pty_replays_to_the_same_updates(tmp_path, capsys):
    master, slave = os.openpty()
    tty.setraw(slave)
    rec = tmp_path / "bus.nmea"
    data = nmea_input()
    monitor = _recording_monitor(f"serial://{os.ttyname(slave)}?baud=115200", rec, count=11)
    try:
        first = monitor.stdout.readline()  # its first state line: the port is open
        assert first, monitor.stderr.read()
        for line in data.splitlines(keepends=True):
            os.write(master, line)
            time.sleep(0.01)
        out, err = monitor.communicate(timeout=30)
    finally:
        _stop(monitor, master, slave)
    assert monitor.returncode == 0, err
    live = updates(first + out)
    assert len(live) == 11 and {u["kind"] for u in live} == {"TimeUpdate", "WeatherUpdate"}
    assert rec.read_bytes() == data  # the raw lines, as the host wrote them
    again, state = replay(rec, capsys)
    assert again == live
    assert state["counters"]["rejects"] == {"bad_checksum": 1}


@pytest.mark.parametrize("url", ["-", "stdin", "stdin?require_checksum=true"])
def test_stdin_source_with_record(tmp_path, capsys, url):
    rec = tmp_path / "stdin.nmea"
    data = nmea_input()
    proc = subprocess.run(
        [PYTHON, "-m", "simplugin", "monitor", "--json", "--interval", "60"]
        + ["--source", url, "--record", str(rec)],
        input=data,
        capture_output=True,
        env=ENV,
        timeout=30,
    )
    assert proc.returncode == 0, proc.stderr
    out = proc.stdout.decode()
    live = updates(out)
    assert [u["seconds"] for u in live if u["kind"] == "TimeUpdate"] == [
        36000.0 + i for i in range(10)
    ]
    state = last_state(out)
    assert state["source"] == "ended"  # the end of the pipe ends the monitor
    assert state["counters"]["rejects"] == {"bad_checksum": 1}
    assert rec.read_bytes() == data
    again, _ = replay(rec, capsys)
    assert again == live


def test_stdin_source_loses_nothing_from_a_big_pipe():
    n = 5000
    data = b"".join(
        (encode_zda(float(i % 86400), date(2024, 6, 21)) + "\r\n").encode() for i in range(n)
    )
    proc = subprocess.run(
        [PYTHON, "-m", "simplugin", "monitor", "--json", "--quiet", "--interval", "60"]
        + ["--source", "stdin?max_queue=64"],
        input=data,
        capture_output=True,
        env=ENV,
        timeout=60,
    )
    assert proc.returncode == 0, proc.stderr
    state = last_state(proc.stdout.decode())
    assert state["counters"]["accepted"] == {"TimeUpdate": n}
    assert state["counters"]["dropped"] == 0


def test_run_records_its_stdin_source(tmp_path):
    rec = tmp_path / "run.nmea"
    data = nmea_input()
    proc = subprocess.run(
        [PYTHON, "-m", "simplugin", "run", "--scene", "test", "--offscreen", "--size", "64x36"]
        + ["--frames", "20", "--source", "-", "--record", str(rec), "--status-every", "0"],
        input=data,
        capture_output=True,
        env=ENV,
        timeout=60,
    )
    assert proc.returncode == 0, proc.stderr
    assert rec.read_bytes() == data


@pytest.mark.parametrize(
    "source, code", [("none", 3), ("replay://{rec}", 3)], ids=["none", "replay"]
)
def test_record_of_a_source_without_bus_input_is_one_line(tmp_path, capsys, source, code):
    rec = tmp_path / "in.nmea"
    rec.write_bytes(nmea_input())
    argv = ["monitor", "--source", source.format(rec=rec), "--record", str(tmp_path / "o.nmea")]
    assert main(argv) == code
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "record" in err


def test_record_onto_a_folder_is_refused_before_opening(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["monitor", "--source", "none", "--record", str(tmp_path)])
    assert exc.value.code == 2
    assert "folder" in capsys.readouterr().err


def test_slcan_record_over_a_pty_replays_to_the_same_updates(tmp_path, capsys):
    master, slave = os.openpty()
    tty.setraw(slave)
    rec = tmp_path / "slcan.asc"
    lines = []
    for i in range(6):
        fid, data = PROFILE.encode("time_of_day", i, value=7200.0 + i)
        lines.append(f"t{fid:03X}8{data.hex().upper()}\r".encode())
    lines.insert(2, b"t" + b"A" * 5000 + b"\r")  # garbage: a counted reject, not in the log
    monitor = _recording_monitor(f"slcan://{os.ttyname(slave)}", rec, count=6)
    try:
        first = monitor.stdout.readline()
        assert first, monitor.stderr.read()
        for line in lines:  # live: one frame at a time (no backlog to drop on open)
            view = memoryview(line)
            while view:
                view = view[os.write(master, view[:512]) :]
            time.sleep(0.02)
        out, err = monitor.communicate(timeout=30)
    finally:
        _stop(monitor, master, slave)
    assert monitor.returncode == 0, err
    live = updates(first + out)
    assert [u["seconds"] for u in live] == [7200.0 + i for i in range(6)]
    assert last_state(out)["counters"]["rejects"] == {"too_long": 1}
    assert len(list(can.LogReader(str(rec)))) == 6
    again, _ = replay(rec, capsys)
    assert again == live
