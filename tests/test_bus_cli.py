"""``simplugin host`` and ``simplugin monitor`` in-process: arguments, output, exit codes."""

from __future__ import annotations

import json
import uuid
from pathlib import Path

import pytest

from simplugin.cli import main

CAPTURES = Path(__file__).resolve().parents[2] / "shared/external/nmea"


def json_lines(text: str) -> list[dict]:
    return [json.loads(line) for line in text.splitlines() if line.strip()]


def test_host_runs_for_a_duration_and_reports(capsys):
    bus = f"can://virtual/cli-{uuid.uuid4().hex[:8]}"
    rc = main(
        [
            "host",
            "--bus",
            bus,
            "--speed",
            "60",
            "--start",
            "06:00",
            "--date",
            "2024-03-01",
            "--duration",
            "0.5",
            "--json",
            "--weather-cycle",
        ]
    )
    assert rc == 0
    lines = json_lines(capsys.readouterr().out)
    times = [line for line in lines if line.get("sent") == "time"]
    assert 3 <= len(times) <= 8  # 10 Hz for 0.5 s
    assert times[0]["date"] == "2024-03-01" and times[0]["utc"] == 6 * 3600
    weather = [line for line in lines if line.get("sent") == "weather"]
    assert weather[0]["condition"] == "fog"  # the scripted day at 06:00
    assert lines[-1]["summary"] is True and lines[-1]["errors"] == 0


def test_host_start_is_in_the_given_zone(capsys):
    bus = f"can://virtual/cli-{uuid.uuid4().hex[:8]}"
    rc = main(
        [
            "host",
            "--bus",
            bus,
            "--start",
            "08:00",
            "--date",
            "2024-07-01",
            "--tz",
            "Europe/Berlin",
            "--duration",
            "0.15",
            "--json",
        ]
    )
    assert rc == 0
    times = [line for line in json_lines(capsys.readouterr().out) if line.get("sent") == "time"]
    assert times[0]["utc"] == 6 * 3600  # 08:00 CEST is 06:00 UTC


@pytest.mark.parametrize(
    "args",
    [
        ["--start", "25:00"],
        ["--date", "2024-13-01"],
        ["--speed", "-2"],
        ["--tz", "Mars/Olympus"],
        ["--weather", "hail"],
    ],
)
def test_host_bad_arguments_exit_2(args, capsys):
    with pytest.raises(SystemExit) as exc:
        rc = main(["host", "--bus", "can://virtual/x", "--duration", "0.1", *args])
        raise SystemExit(rc)
    assert exc.value.code == 2
    assert "error" in capsys.readouterr().err


def test_host_on_a_port_that_does_not_exist_fails_cleanly(capsys):
    rc = main(["host", "--bus", "serial:///dev/does-not-exist-simplugin", "--duration", "0.1"])
    assert rc == 3  # the time-source exit code (simplugin.errors)
    assert "cannot open" in capsys.readouterr().err


@pytest.mark.external
def test_monitor_replays_a_capture(capsys):
    path = CAPTURES / "humminbird-M37.log"
    if not path.is_file():
        pytest.skip(f"NMEA capture {path} absent")
    rc = main(["monitor", "--source", f"replay://{path}?speed=0", "--json"])
    assert rc == 0
    lines = json_lines(capsys.readouterr().out)
    updates = [line for line in lines if line["type"] == "update"]
    assert len(updates) == 25 and updates[0]["kind"] == "TimeUpdate"
    assert updates[0]["clock_action"] == "jump" and updates[0]["date"] == "2006-09-16"
    last = lines[-1]
    assert last["type"] == "state" and last["source"] == "ended"
    assert last["utc"].startswith("2006-09-16T19:41")
    assert last["counters"]["ignored"]["DPT"] == 33


def test_monitor_text_output_on_none(capsys):
    rc = main(["monitor", "--source", "none?rate=60", "--duration", "0.2"])
    assert rc == 0
    out = capsys.readouterr().out
    assert "RateUpdate" in out and " x60 free " in out


def test_monitor_unknown_source_or_dead_port_is_an_error(capsys):
    assert main(["monitor", "--source", "udp://nowhere", "--duration", "0.1"]) == 3
    assert "unknown time source" in capsys.readouterr().err
    assert main(["monitor", "--source", "serial:///dev/does-not-exist-simplugin"]) == 3
    assert "cannot open" in capsys.readouterr().err
