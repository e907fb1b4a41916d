"""Replay of every real NMEA capture in ../shared/external/nmea (gpsd test logs).

Read from there, never copied into the repository; skipped when the folder is absent.
"""

from __future__ import annotations

import time
from dataclasses import replace
from datetime import datetime, timedelta, timezone
from pathlib import Path

import pynmea2
import pytest

from bus_adapters import TimeUpdate, WeatherUpdate, open_source
from bus_adapters.nmea import MAX_LENGTH, decode_sentence
from simplugin.clock import SimClock

CAPTURES = Path(__file__).resolve().parents[2] / "shared/external/nmea"
NAMES = [
    "bundg_zeus_9.log",
    "hemi.log",
    "humminbird-M37.log",
    "mt3339.log",
    "skytraq-dgps.log",
    "ublox-zed-f9p-nmea.log",
]
pytestmark = [pytest.mark.external, pytest.mark.timeout(60)]


def capture(name: str) -> Path:
    path = CAPTURES / name
    if not path.is_file():
        pytest.skip(f"NMEA capture {path} absent (../shared/external/nmea is not checked out)")
    return path


def sentences(path: Path) -> list[str]:
    out = []
    for raw in path.read_bytes().splitlines():
        line = raw.decode("ascii", "replace").strip()
        if line and not line.startswith("#"):
            out.append(line)
    return out


def replay_all(path: Path):
    with open_source(f"replay://{path}?speed=0") as src:
        got = []
        end = time.perf_counter() + 30
        while time.perf_counter() < end:
            got += src.poll()
            if src.state == "ended" and not src._queue:
                break
            time.sleep(0.005)
        got += src.poll()
        return got, src.counters


def expected_times(lines: list[str]) -> list[tuple[float, object]]:
    """ZDA and valid RMC times as pynmea2 reads them (an independent parser)."""
    out = []
    for line in lines:
        if len(line) > MAX_LENGTH or line[3:6] not in ("ZDA", "RMC"):
            continue
        try:
            msg = pynmea2.parse(line, check=True)
        except pynmea2.ParseError:
            continue
        if msg.sentence_type == "RMC":
            if msg.status != "A":
                continue
            day = msg.datestamp
        else:
            day = datetime(msg.year, msg.month, msg.day).date()
        t = msg.timestamp
        out.append((t.hour * 3600 + t.minute * 60 + t.second + t.microsecond / 1e6, day))
    return out


@pytest.mark.parametrize("name", NAMES)
def test_every_time_sentence_replays_as_written(name):
    path = capture(name)
    lines = sentences(path)
    got, counters = replay_all(path)
    times = [(u.seconds, u.date) for u in got if isinstance(u, TimeUpdate)]
    want = expected_times(lines)
    assert len(want) >= 8
    assert len(times) == len(want)
    for (s, d), (ws, wd) in zip(times, want, strict=True):
        assert s == pytest.approx(ws, abs=1e-6) and d == wd
    # every line is accounted for: taken, ignored or rejected by reason
    taken = sum(1 for line in lines if decode_sentence(line).updates)
    ignored = sum(counters.ignored.values())
    rejected = sum(counters.rejects.values())
    assert taken + ignored + rejected == len(lines)
    assert set(counters.rejects) <= {"too_long", "bad_checksum"}


@pytest.mark.parametrize("name", NAMES)
def test_checksum_verdicts_agree_with_pynmea2(name):
    lines = sentences(capture(name))
    for line in lines:
        try:
            pynmea2.parse(line, check=True)
            pynmea_bad = False
        except pynmea2.ChecksumError:
            pynmea_bad = True
        except pynmea2.ParseError:
            continue
        assert (decode_sentence(line).reject == "bad_checksum") == pynmea_bad, line


def _corrupt(line: str) -> str:
    """The same sentence with one payload digit changed and the old checksum kept."""
    star = line.rindex("*")
    for i in range(star - 1, 0, -1):
        if line[i].isdigit():
            return line[:i] + str((int(line[i]) + 1) % 10) + line[i + 1 :]
    raise AssertionError(f"no digit to corrupt in {line!r}")


@pytest.mark.parametrize("name", ["mt3339.log", "skytraq-dgps.log"])
def test_corrupted_checksums_in_a_real_capture_are_rejected_and_the_rest_kept(name, tmp_path):
    # No line of the real captures has a bad checksum, so the replay test above cannot
    # see a missing check (issue 17). Corrupt every 7th time sentence of a real capture.
    lines = sentences(capture(name))
    times = [i for i, line in enumerate(lines) if line[3:6] in ("ZDA", "RMC") and "*" in line]
    bad = set(times[::7])
    assert len(bad) >= 5
    out = [(_corrupt(line) if i in bad else line) for i, line in enumerate(lines)]
    path = tmp_path / name
    path.write_text("\n".join(out) + "\n", encoding="ascii")
    got, counters = replay_all(path)
    clean = [line for i, line in enumerate(lines) if i not in bad]
    want = expected_times(clean)
    got_times = [(u.seconds, u.date) for u in got if isinstance(u, TimeUpdate)]
    assert counters.rejects["bad_checksum"] == len(bad)
    assert len(got_times) == len(want)  # every valid sentence around them is kept
    for (s, d), (ws, wd) in zip(got_times, want, strict=True):
        assert s == pytest.approx(ws, abs=1e-6) and d == wd


def test_zone_fields_do_not_shift_utc():
    # $INZDA,194104,16,09,2006,-05,00: the time is UTC; the zone is information only
    got, _ = replay_all(capture("humminbird-M37.log"))
    zda = [u for u in got if isinstance(u, TimeUpdate)][2]
    assert zda.seconds == 19 * 3600 + 41 * 60 + 4


def test_humminbird_clock_going_backwards_is_a_host_jump():
    got, _ = replay_all(capture("humminbird-M37.log"))
    # the fake wall below stands for the arrival times: drop the replay's real stamps
    times = [replace(u, received=None) for u in got if isinstance(u, TimeUpdate)]
    clock = SimClock(datetime(2000, 1, 1, tzinfo=timezone.utc))
    wall, prev = 0.0, None
    actions, readings = [], []
    for u in times:
        # the messages arrive at the pace they were recorded; a step back in the recorded
        # clock still comes one (real) second later
        if prev is not None:
            delta = u.seconds - prev
            wall += delta if 0 < delta < 5 else 1.0
        prev = u.seconds
        actions.append(clock.apply(u, wall))
        readings.append(clock.now(wall))
    jumps = [i for i, a in enumerate(actions) if a == "jump"]
    assert jumps[0] == 0  # the first message locks the clock
    (back,) = jumps[1:]  # and exactly one more jump: 19:41:24 -> 19:41:11
    assert (times[back - 1].seconds, times[back].seconds) == (70884.0, 70871.0)
    assert readings[back].utc == datetime(2006, 9, 16, 19, 41, 11, tzinfo=timezone.utc)
    assert readings[back].last_error_s < -10
    # apart from that jump the reading never goes backwards and stays within a second
    for i in range(1, len(readings)):
        if i != back:
            assert readings[i].utc >= readings[i - 1].utc
        host = datetime(2006, 9, 16, tzinfo=timezone.utc) + timedelta(seconds=times[i].seconds)
        assert abs((readings[i].utc - host).total_seconds()) <= 2.0


def test_bundg_zeus_weather_sentences_decode():
    path = capture("bundg_zeus_9.log")
    lines = sentences(path)
    got, counters = replay_all(path)
    weather = [u for u in got if isinstance(u, WeatherUpdate)]
    mwd = [pynmea2.parse(line) for line in lines if line[3:6] == "MWD"]
    mwv_true = [pynmea2.parse(line) for line in lines if line[3:6] == "MWV" and ",T," in line]
    assert len(mwd) >= 100 and len(mwv_true) >= 100
    assert len(weather) == len(mwd) + len(mwv_true)
    from_mwd = [u for u in weather if u.wind_from_deg is not None]
    assert [(u.wind_from_deg, u.wind_speed_ms) for u in from_mwd] == [
        (float(m.direction_true), float(m.wind_speed_meters)) for m in mwd
    ]
    from_mwv = [u.wind_speed_ms for u in weather if u.wind_from_deg is None]
    assert from_mwv == pytest.approx([float(m.wind_speed) * 1852 / 3600 for m in mwv_true])
    # relative wind and the plotter's empty XDR temperature/barometer are counted, not used
    assert counters.ignored["relative_wind"] == sum(
        1 for s in lines if s[3:6] == "MWV" and ",R," in s
    )
    assert counters.ignored["no_data"] == sum(1 for line in lines if line[3:6] == "XDR")
