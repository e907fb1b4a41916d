"""Sources end to end, in one process: virtual CAN, loop:// and socket:// serial, faults,
stalls, floods, replay of CAN logs, the registry."""

from __future__ import annotations

import socket
import struct
import threading
import time
import uuid
from datetime import date, datetime, timedelta, timezone

import can
import pytest
import serial

import bus_adapters
from bus_adapters import HostStatus, RateUpdate, TimeUpdate, WeatherUpdate, open_source
from bus_adapters.can_source import parse_bus_url
from bus_adapters.canaerospace import CanAerospaceProfile
from bus_adapters.emulator import HostEmulator, HostWeather, weather_cycle
from bus_adapters.nmea import encode_zda, sentence
from simplugin.clock import SimClock
from simplugin.errors import SourceError
from simplugin.state import Weather

UTC = timezone.utc
pytestmark = pytest.mark.timeout(60)


def channel() -> str:
    return f"test-{uuid.uuid4().hex[:8]}"


def wait_for(predicate, timeout=5.0, step=0.01):
    end = time.perf_counter() + timeout
    while time.perf_counter() < end:
        if predicate():
            return True
        time.sleep(step)
    return predicate()


def drain(source, clock=None, seconds=0.0, until=None):
    """Run a 100 Hz 'frame loop' for ``seconds`` (or until ``until()``): poll, apply."""
    got = []
    end = time.perf_counter() + seconds
    while True:
        wall = time.perf_counter()
        for u in source.poll():
            got.append(u)
            if clock is not None:
                clock.apply(u, wall)
        if until is not None and until(got):
            break
        if until is None and wall >= end:
            break
        if until is not None and wall >= end + 10:
            raise AssertionError(f"condition not met; got {len(got)} updates")
        time.sleep(0.01)
    return got


# ---- registry and URLs ---------------------------------------------------------------


def test_registry_knows_the_schemes_and_refuses_others():
    assert {"can", "slcan", "serial", "replay", "none"} <= set(bus_adapters.schemes())
    with pytest.raises(ValueError, match="unknown time source"):
        open_source("udp://1.2.3.4:5")


def test_register_source_extends_the_registry():
    class Fake(bus_adapters.TimeSource):
        def __init__(self, url, **options):
            super().__init__()
            self.url, self.options = url, options

        def close(self):
            self._state = "closed"

    bus_adapters.register_source("fake", Fake)
    try:
        src = open_source("fake://x", answer=42)
        assert isinstance(src, Fake) and src.options == {"answer": 42}
    finally:
        bus_adapters._REGISTRY.pop("fake")


def test_none_source_free_runs_and_can_set_a_rate():
    with open_source("none") as src:
        assert src.poll() == [] and src.state == "ok"
        src.send_status(HostStatus(1, 60.0, 5.0, 0, 1.0, 1))  # goes nowhere, no error
    assert src.state == "closed"
    with open_source("none?rate=720") as src:
        (u,) = src.poll()
        assert isinstance(u, RateUpdate) and u.rate == 720.0


def test_can_url_parsing():
    bus, ours = parse_bus_url("can://virtual/rig?bitrate=500000&node_id=3&id_utc=1300")
    assert bus == {"interface": "virtual", "channel": "rig", "bitrate": 500000}
    assert ours == {"node_id": 3, "ids": {"utc": 1300}}
    bus, _ = parse_bus_url("can://socketcan/can0")
    assert bus == {"interface": "socketcan", "channel": "can0"}
    bus, ours = parse_bus_url("slcan:///dev/ttyACM0@115200?bitrate=250000")
    assert bus == {
        "interface": "slcan",
        "channel": "/dev/ttyACM0@115200",
        "sleep_after_open": 0,
        "bitrate": 250000,
    }
    bus, _ = parse_bus_url("slcan://spy:///dev/ttyUSB0?file=log.txt")  # pyserial's own query
    assert bus["channel"] == "spy:///dev/ttyUSB0?file=log.txt"
    with pytest.raises(ValueError):
        parse_bus_url("can://")


def test_buses_are_built_with_ignore_config_and_slcan_without_the_2s_sleep():
    seen = []

    def factory(**kwargs):
        seen.append(kwargs)
        return can.Bus(interface="virtual", channel=kwargs["channel"], ignore_config=True)

    with open_source(f"can://virtual/{channel()}?bitrate=500000", bus_factory=factory):
        pass
    with open_source("slcan://loop://@115200", bus_factory=factory):
        pass
    assert seen[0]["ignore_config"] is True and seen[0]["bitrate"] == 500000
    assert seen[1]["ignore_config"] is True and seen[1]["sleep_after_open"] == 0
    assert seen[1]["interface"] == "slcan" and seen[1]["channel"] == "loop://@115200"


def test_open_failure_raises_source_error_or_keeps_trying():
    with pytest.raises(SourceError):
        open_source("serial:///dev/does-not-exist-simplugin")
    src = open_source("serial:///dev/does-not-exist-simplugin", must_open=False, backoff_max_s=0.05)
    try:
        assert src.state == "reconnecting"
        assert wait_for(lambda: sum(src.counters.port_errors.values()) >= 2)
        assert src.poll() == []
    finally:
        src.close()


# ---- virtual CAN, end to end ---------------------------------------------------------


def test_virtual_can_emulator_to_clock_end_to_end():
    ch = channel()
    start = datetime(2024, 12, 31, 23, 59, 50, tzinfo=UTC)
    with (
        open_source(f"can://virtual/{ch}", status_interval_s=0.1) as src,
        HostEmulator(f"can://virtual/{ch}", speed=10.0, start=start, weather_cycle=True) as host,
    ):
        host.start()
        clock = SimClock(datetime(2000, 1, 1, tzinfo=UTC))
        updates = []
        frame = 0
        t_end = time.perf_counter() + 2.5
        while time.perf_counter() < t_end:
            wall = time.perf_counter()
            for u in src.poll():
                updates.append(u)
                clock.apply(u, wall)
            src.send_status(HostStatus(frame, 100.0, 4.2, 0, 0.9, 1))
            frame += 1
            time.sleep(0.01)
        wall = time.perf_counter()
        reading = clock.now(wall)
        host_now = host.sim_time(wall)
        # the clock follows the host, across midnight and the new year
        assert reading.state == "locked"
        assert abs((reading.utc - host_now).total_seconds()) < 0.5
        assert reading.utc.year == 2025 and reading.rate == 10.0
        # the weather of the scripted day arrived
        weather = Weather()
        for u in updates:
            if isinstance(u, WeatherUpdate):
                weather = u.apply_to(weather)
        expected = weather_cycle(host_now.hour * 3600 + host_now.minute * 60).weather
        assert weather == expected
        c = src.counters
        assert c.rejects == {} and c.gaps == {} and c.repeats == {}
        assert c.accepted["TimeUpdate"] >= 20 and c.accepted["DateUpdate"] >= 2  # 10 Hz + 1 Hz
        # and the IG's status got back to the host
        assert wait_for(lambda: host.statuses >= 4)
        assert host.last_status["mode"] == 1 and host.last_status["p99_ms"] == 4.2
        assert host.last_status["render_scale"] == 0.9
        assert 0 < host.last_status["frame"] <= frame


def test_freeze_and_host_jump_over_virtual_can():
    ch = channel()
    start = datetime(2024, 6, 1, 8, 0, tzinfo=UTC)
    with (
        open_source(f"can://virtual/{ch}") as src,
        HostEmulator(f"can://virtual/{ch}", speed=1.0, start=start) as host,
    ):
        host.start()
        clock = SimClock(start)
        drain(src, clock, until=lambda got: clock.now(time.perf_counter()).state == "locked")
        host.set_speed(0.0)
        drain(
            src,
            clock,
            until=lambda got: any(isinstance(u, RateUpdate) and u.rate == 0 for u in got),
        )
        drain(src, clock, 0.3)
        a = clock.now(time.perf_counter()).utc
        drain(src, clock, 0.4)
        assert clock.now(time.perf_counter()).utc == a  # frozen
        jumps = clock.now(time.perf_counter()).jumps
        host.jump_to(datetime(2024, 6, 1, 17, 30, tzinfo=UTC))
        drain(src, clock, until=lambda got: clock.now(time.perf_counter()).jumps > jumps)
        r = clock.now(time.perf_counter())
        assert r.utc.hour == 17 and r.utc.minute == 30 and r.rate == 0.0


def test_holdover_when_the_host_goes_quiet_and_recovery():
    ch = channel()
    start = datetime(2024, 6, 1, 8, 0, tzinfo=UTC)
    with open_source(f"can://virtual/{ch}") as src:
        clock = SimClock(start, holdover_s=0.3)
        host = HostEmulator(f"can://virtual/{ch}", start=start).start()
        drain(src, clock, 0.3)
        assert clock.now(time.perf_counter()).state == "locked"
        host.close()
        drain(src, clock, 0.5)
        r = clock.now(time.perf_counter())
        assert r.state == "holdover" and r.since_update_s > 0.3
        with HostEmulator(f"can://virtual/{ch}", start=host.sim_time()).start():
            drain(src, clock, 0.3)
            assert clock.now(time.perf_counter()).state == "locked"


def test_bad_frames_counted_by_reason_and_no_valid_frame_lost():
    ch = channel()
    profile = CanAerospaceProfile(node_id=1)
    sender = can.Bus(interface="virtual", channel=ch, ignore_config=True)
    valid = []
    with open_source(f"can://virtual/{ch}") as src:
        try:

            def send(frame_id, data, **kw):
                sender.send(
                    can.Message(arbitration_id=frame_id, data=data, is_extended_id=False, **kw)
                )

            for i in range(200):
                seconds = 1000.0 + i
                fid, data = profile.encode("time_of_day", i, value=seconds)
                send(fid, data)
                valid.append(seconds)
                bad = i % 8
                if bad == 0:
                    send(fid, data[:6])  # wrong length
                elif bad == 1:
                    send(1999, data)  # unknown identifier
                elif bad == 2:
                    send(fid, data[:4] + struct.pack(">f", float("nan")))
                elif bad == 3:
                    send(fid, data[:1] + bytes([15]) + data[2:])  # wrong data type
                elif bad == 4:
                    send(1200, bytes([1, 15, 0, 0, 25, 0, 0, 0]))  # hour 25
                elif bad == 5:
                    sender.send(
                        can.Message(arbitration_id=fid, is_remote_frame=True, is_extended_id=False)
                    )
                elif bad == 6:
                    sender.send(can.Message(is_error_frame=True))
                else:
                    send(fid, data[:4] + struct.pack(">f", 90000.0))  # out of range
            got = drain(src, until=lambda got: len(got) >= 200, seconds=5)
            assert [u.seconds for u in got] == valid
            assert all(isinstance(u, TimeUpdate) for u in got)
            c = src.counters
            assert c.rejects == {
                "wrong_length": 25,
                "unknown_id": 25,
                "not_finite": 25,
                "wrong_data_type": 25,
                "out_of_range": 50,
                "remote_frame": 25,
                "error_frame": 25,
            }
            # the message code: the valid frames are in sequence; the bad copies that got
            # past the header checks (right length and data type, bad value) reuse the
            # code of the frame before them, so they show as repeats
            assert c.gaps == {}
            assert c.repeats == {200: 50, 1200: 24}
            # now a gap and a repeat on 201
            for code in (0, 1, 5, 5):
                send(*profile.encode("time_rate", code, value=1.0))
            drain(src, until=lambda got: len(got) >= 4, seconds=5)
            c = src.counters
            assert c.gaps == {201: 1} and c.repeats == {200: 50, 1200: 24, 201: 1}
        finally:
            sender.shutdown()


def test_flood_does_not_delay_frames_and_loses_nothing():
    ch = channel()
    profile = CanAerospaceProfile(node_id=1)
    n = 20_000
    frames = [profile.encode("time_of_day", i, value=float(i % 86400)) for i in range(n)]
    with open_source(f"can://virtual/{ch}") as src:
        sender = can.Bus(interface="virtual", channel=ch, ignore_config=True)

        def flood():
            for fid, data in frames:
                sender.send(can.Message(arbitration_id=fid, data=data, is_extended_id=False))

        thread = threading.Thread(target=flood)
        got, worst = 0, 0.0
        t_start = time.perf_counter()
        thread.start()
        end = time.perf_counter() + 20
        while got < n and time.perf_counter() < end:
            t0 = time.perf_counter()
            got += len(src.poll())
            worst = max(worst, time.perf_counter() - t0)
            time.sleep(1 / 240)
        thread.join()
        sender.shutdown()
        assert got == n and src.counters.dropped == 0 and src.counters.gaps == {}
        # poll() only pops decoded updates (microseconds); the margin is for the OS
        # preempting a loaded 2-core machine, far below a wait on the bus (issue 17).
        # The figure itself is printed, not asserted: see bench/ for machine numbers.
        assert worst < 0.25, f"worst poll() {worst * 1e3:.2f} ms"
        print(
            f"flood: {n} frames in {time.perf_counter() - t_start:.2f} s,"
            f" worst poll() {worst * 1e3:.3f} ms"
        )


# ---- serial ---------------------------------------------------------------------------


def test_serial_over_loop_and_the_status_back_channel():
    port = serial.serial_for_url("loop://", timeout=0.05)
    zda = encode_zda(45296.5, date(2024, 2, 29))
    with open_source(
        "serial://loop://", port_factory=lambda target: port, status_interval_s=0
    ) as src:
        port.write((zda + "\r\n" + sentence("PSIMT,60") + "\n").encode())
        got = drain(src, until=lambda got: len(got) >= 2, seconds=5)
        assert got[0].seconds == 45296.5 and got[0].date == date(2024, 2, 29)
        assert got[1].rate == 60.0
        # the status written back loops into our own input: decoded as not for us
        src.send_status(HostStatus(7, 60.0, 3.0, 0, 1.0, 1))
        assert wait_for(lambda: src.counters.rejects.get("wrong_direction") == 1)
        assert src.counters.status_sent == 1


class _Probe(bus_adapters.TimeSource):
    """The base class alone: what send_status hands to the reader thread."""

    def close(self):
        self._state = "closed"


def test_status_is_offered_once_per_interval_or_every_n_frames():
    probe = _Probe(status_every_frames=10)
    taken = []
    for frame in range(100):
        probe.send_status(HostStatus(frame, 60.0, 5.0, 0, 1.0, 1))
        status = probe._take_status()
        if status is not None:
            taken.append(status.frame)
    assert taken == list(range(0, 100, 10))
    probe = _Probe()  # default: once per second
    for frame in range(100):
        probe.send_status(HostStatus(frame, 60.0, 5.0, 0, 1.0, 1))
    assert probe._take_status().frame == 0 and probe._take_status() is None
    probe = _Probe(status_interval_s=0.05)
    probe.send_status(HostStatus(1, 60.0, 5.0, 0, 1.0, 1))
    time.sleep(0.06)
    probe.send_status(HostStatus(2, 60.0, 5.0, 0, 1.0, 1))  # newest wins if not yet taken
    assert probe._take_status().frame == 2


class _Server:
    """A TCP server standing in for a serial adapter that can be unplugged. While unplugged
    the port stays bound (not listening: connections are refused), so no other process on
    the machine can take it meanwhile."""

    def __init__(self):
        self.sock = self._bind(0)
        self.port = self.sock.getsockname()[1]
        self.sock.listen(1)

    @staticmethod
    def _bind(port):
        sock = socket.socket()
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        sock.bind(("127.0.0.1", port))
        return sock

    def accept(self):
        self.sock.settimeout(5)
        conn, _ = self.sock.accept()
        return conn

    def unplug(self, conn=None):
        if conn is not None:
            conn.close()
        self.sock.close()
        self.sock = self._bind(self.port)

    def plug(self):
        self.sock.listen(1)

    def close(self):
        self.sock.close()


def _zda_lines(first: int, n: int) -> bytes:
    return b"".join(
        (encode_zda(float(first + i), date(2024, 5, 5)) + "\r\n").encode() for i in range(n)
    )


def test_serial_port_that_vanishes_is_reopened_with_backoff():
    server = _Server()
    src = open_source(f"serial://socket://127.0.0.1:{server.port}", backoff_max_s=0.1)
    try:
        conn = server.accept()
        conn.sendall(_zda_lines(100, 5))
        got = drain(src, until=lambda got: len(got) >= 5, seconds=5)
        server.unplug(conn)  # adapter pulled out
        assert wait_for(lambda: src.state == "reconnecting")
        assert wait_for(lambda: sum(src.counters.port_errors.values()) >= 2)  # and retried
        assert src.poll() == []  # no crash, nothing invented
        server.plug()
        conn = server.accept()
        assert wait_for(lambda: src.state == "ok")
        conn.sendall(_zda_lines(200, 5))
        got += drain(src, until=lambda got: len(got) >= 5, seconds=5)
        assert [u.seconds for u in got] == [100.0 + i for i in range(5)] + [
            200.0 + i for i in range(5)
        ]
        assert src.counters.reopens == 1
        conn.close()
    finally:
        src.close()
        server.close()


def test_slcan_adapter_that_vanishes_is_reopened():
    server = _Server()
    profile = CanAerospaceProfile(node_id=1)

    def slcan_lines(first, n):
        out = b""
        for i in range(n):
            fid, data = profile.encode("time_of_day", first + i, value=float(first + i))
            out += f"t{fid:03X}8{data.hex().upper()}\r".encode()
        return out

    src = open_source(f"slcan://socket://127.0.0.1:{server.port}?bitrate=500000", backoff_max_s=0.1)
    try:
        conn = server.accept()
        conn.settimeout(2)
        opened = b""
        while not opened.endswith(b"O\r"):
            opened += conn.recv(100)
        assert b"S6\r" in opened  # python-can's slcan sets 500 kbit/s and opens the channel
        conn.sendall(slcan_lines(10, 3) + b"tZZZ8\r")  # and a malformed line
        got = drain(src, until=lambda got: len(got) >= 3, seconds=5)
        assert wait_for(lambda: src.counters.rejects.get("malformed_frame") == 1)
        server.unplug(conn)
        assert wait_for(lambda: src.state == "reconnecting")
        server.plug()
        conn = server.accept()
        assert wait_for(lambda: src.state == "ok")
        conn.sendall(slcan_lines(20, 3))
        got += drain(src, until=lambda got: len(got) >= 3, seconds=5)
        assert [u.seconds for u in got] == [10.0, 11.0, 12.0, 20.0, 21.0, 22.0]
        assert src.counters.reopens == 1
        conn.close()
    finally:
        src.close()
        server.close()


class _StallingPort:
    """A pyserial-like port (a driver or adapter that stops answering): the first chunk
    reads at once; the first write (the status) hangs ``write_stall_s``; the read after it
    hangs ``read_stall_s``, then the second chunk arrives."""

    def __init__(self, chunks, read_stall_s, write_stall_s):
        self.chunks = list(chunks)
        self.read_stall_s, self.write_stall_s = read_stall_s, write_stall_s
        self.writes = 0
        self.in_waiting = 0
        self.stalled = threading.Event()

    def read(self, n):
        if len(self.chunks) == 2:
            return self.chunks.pop(0)
        if self.writes and not self.stalled.is_set():
            self.stalled.set()
            time.sleep(self.read_stall_s)
            return self.chunks.pop(0)
        time.sleep(0.01)
        return b""

    def write(self, data):
        self.writes += 1
        if self.writes == 1:
            time.sleep(self.write_stall_s)
        return len(data)

    def close(self):
        pass


def test_a_port_stalling_2s_never_delays_a_frame():
    before, after = _zda_lines(0, 3), _zda_lines(10, 3)
    port = _StallingPort([before, after], read_stall_s=2.0, write_stall_s=0.5)
    with open_source(
        "serial://stall", port_factory=lambda t: port, status_interval_s=0, flush_on_open=False
    ) as src:
        clock = SimClock(datetime(2024, 5, 5, tzinfo=UTC))
        starts, poll_times, work_times, got = [], [], [], []
        t_start = time.perf_counter()
        frame = 0
        # a 60 Hz frame loop, until the data after the stall has arrived
        while len(got) < 6 and time.perf_counter() - t_start < 10.0:
            t0 = time.perf_counter()
            starts.append(t0)
            updates = src.poll()
            t1 = time.perf_counter()
            for u in updates:
                clock.apply(u, t1)
            got += updates
            clock.now(t1)
            src.send_status(HostStatus(frame, 60.0, 5.0, 0, 1.0, 1))
            t2 = time.perf_counter()
            poll_times.append(t1 - t0)
            work_times.append(t2 - t0)
            frame += 1
            time.sleep(max(0.0, 1 / 60 - (time.perf_counter() - t0)))
        elapsed = time.perf_counter() - t_start
        assert port.stalled.is_set() and port.writes >= 1
        assert [u.seconds for u in got] == [0.0, 1.0, 2.0, 10.0, 11.0, 12.0]
        assert elapsed >= 2.5  # both stalls happened while frames were being drawn
        # no frame waited. Waiting for the port would take 0.5 s or 2 s; anything above
        # a few microseconds here is the OS preempting a loaded test machine.
        gaps = [b - a for a, b in zip(starts, starts[1:], strict=False)]
        assert max(poll_times) < 0.25, f"max poll() {max(poll_times) * 1e3:.3f} ms"
        assert max(work_times) < 0.25, f"max poll()+send_status() {max(work_times) * 1e3:.3f} ms"
        assert max(gaps) < 0.4, f"a frame came {max(gaps) * 1e3:.1f} ms after the one before"
        # (issue 17: a p95 under 2 ms and 40 frames a second were machine-load figures,
        # not properties; the stalls of 0.5 s and 2 s are what the bounds above exclude)
        p95 = sorted(work_times)[int(0.95 * len(work_times))]
        print(
            f"stall: {frame} frames in {elapsed:.2f} s, poll()+send_status() max"
            f" {max(work_times) * 1e6:.1f} us p95 {p95 * 1e6:.1f} us,"
            f" max frame interval {max(gaps) * 1e3:.1f} ms"
        )


# ---- replay of CAN logs -------------------------------------------------------------


@pytest.mark.parametrize("suffix", [".asc", ".log", ".csv"])
def test_replay_of_a_python_can_log(tmp_path, suffix):
    profile = CanAerospaceProfile(node_id=1)
    path = tmp_path / f"host{suffix}"
    t0 = 1_700_000_000.0
    logger = can.Logger(str(path))
    codes: dict[str, int] = {}
    for i in range(20):
        for fid, data in profile.encode_time(3600.0 + i * 0.5, codes):
            logger(
                can.Message(
                    timestamp=t0 + i * 0.05, arbitration_id=fid, data=data, is_extended_id=False
                )
            )
    logger.stop()
    start = time.perf_counter()
    with open_source(f"replay://{path}?speed=1") as src:
        got = drain(src, until=lambda got: src.state == "ended" and len(got) >= 40, seconds=10)
    elapsed = time.perf_counter() - start
    assert [u.seconds for u in got[::2]] == [3600.0 + i * 0.5 for i in range(20)]
    assert src.counters.gaps == {} and src.counters.rejects == {}
    # ~0.95 s recorded, replayed at its pace: never faster (load cannot make it so);
    # the upper bound only excludes half speed or worse, with room for a loaded machine
    assert 0.8 < elapsed < 4.0


def test_replay_as_fast_as_possible_loses_nothing(tmp_path):
    path = tmp_path / "many.nmea"
    path.write_bytes(b"# header\n" + _zda_lines(0, 5000))
    with open_source(f"replay://{path}?speed=0", max_queue=64) as src:
        got = drain(src, until=lambda got: src.state == "ended" and not src._queue, seconds=20)
    assert [u.seconds for u in got] == [float(i) for i in range(5000)]
    assert src.counters.dropped == 0


def test_emulator_weather_is_what_it_says(tmp_path):
    ch = channel()
    fixed = HostWeather(Weather("fog", 0.8, 450.0, 0.6), -3.5, 998.0, 12.0, 300.0)
    with (
        open_source(f"can://virtual/{ch}") as src,
        HostEmulator(f"can://virtual/{ch}", weather=fixed) as host,
    ):
        host.start()
        got = drain(src, seconds=0.5)
    merged: dict = {}
    for u in got:
        if isinstance(u, WeatherUpdate):
            merged.update(u.carried())
    assert merged["condition"] == "fog"
    for key, value in {
        "intensity": 0.8,
        "cloud_cover": 0.6,
        "visibility_m": 450.0,
        "temperature_c": -3.5,
        "pressure_hpa": 998.0,
        "wind_speed_ms": 12.0,
        "wind_from_deg": 300.0,
    }.items():
        assert merged[key] == pytest.approx(value, abs=1e-3), key


def test_emulator_speed_and_start_validation():
    with pytest.raises(ValueError):
        HostEmulator(f"can://virtual/{channel()}", speed=-1)
    with pytest.raises(ValueError):
        HostEmulator(f"can://virtual/{channel()}", start=datetime(2024, 1, 1))
    with pytest.raises(ValueError):
        HostEmulator("udp://x")
    host = HostEmulator(
        f"can://virtual/{channel()}", start=datetime(2024, 1, 1, tzinfo=UTC), speed=3600
    )
    try:
        host.start()
        time.sleep(0.2)
        assert host.sim_time() - datetime(2024, 1, 1, tzinfo=UTC) > timedelta(minutes=5)
    finally:
        host.close()


def test_nmea_replay_keeps_the_recorded_pace_and_does_not_wait_on_a_step_back(tmp_path):
    path = tmp_path / "paced.nmea"
    # 0, 1, 2, 3 s, then the recorded clock steps back 100 s, then 1 s more
    seconds = [1000.0, 1001.0, 1002.0, 1003.0, 903.0, 904.0]
    path.write_bytes(b"".join((encode_zda(s, date(2024, 5, 5)) + "\r\n").encode() for s in seconds))
    start = time.perf_counter()
    with open_source(f"replay://{path}?speed=10") as src:
        got = drain(src, until=lambda got: len(got) >= 6, seconds=10)
        assert wait_for(lambda: src.state == "ended")
    elapsed = time.perf_counter() - start
    assert [u.seconds for u in got] == seconds
    # (3 + 1) recorded seconds at x10 = 0.4 s; waiting for the 100 s step back would
    # take 10 s more, so 5 s separates the two with room for a loaded machine
    assert 0.35 < elapsed < 5.0


def test_replay_loop_starts_again(tmp_path):
    path = tmp_path / "loop.nmea"
    path.write_bytes(_zda_lines(0, 3))
    with open_source(f"replay://{path}?speed=0&loop=true") as src:
        got = drain(src, until=lambda got: len(got) >= 9, seconds=5)
        assert src.state == "ok"
    assert [u.seconds for u in got[:9]] == [0.0, 1.0, 2.0] * 3
    assert src.state == "closed"


def test_replay_refuses_a_missing_file_and_bad_options(tmp_path):
    with pytest.raises(ValueError):
        open_source(f"replay://{tmp_path / 'nope.log'}")
    path = tmp_path / "x.nmea"
    path.write_bytes(_zda_lines(0, 1))
    with pytest.raises(ValueError):
        open_source(f"replay://{path}?speed=-1")
    with pytest.raises(ValueError):
        open_source(f"replay://{path}?format=blf")


def test_a_corrupt_can_log_ends_the_replay_counted_after_what_came_before(tmp_path):
    profile = CanAerospaceProfile(node_id=1)
    fid, data = profile.encode("time_of_day", 0, value=43200.5)
    path = tmp_path / "bad.log"  # candump format, the second line damaged
    path.write_text(
        f"(1700000000.000000) vcan0 {fid:03X}#{data.hex().upper()}\n"
        "(17000000xx.0) vcan0 0C8#01\n"
        f"(1700000000.100000) vcan0 {fid:03X}#{data.hex().upper()}\n"
    )
    with open_source(f"replay://{path}?speed=0") as src:
        assert wait_for(lambda: src.state == "ended")
        got = src.poll()
    assert [u.seconds for u in got] == [43200.5]
    assert src.counters.rejects == {"corrupt_log": 1} and src.counters.reopens == 0
    (tmp_path / "x.xyz").write_text("1\n")
    with pytest.raises(ValueError, match="unknown log format"):
        open_source(f"replay://{tmp_path / 'x.xyz'}")


def test_host_emulator_reopens_a_port_that_vanished():
    server = _Server()
    host = HostEmulator(f"serial://socket://127.0.0.1:{server.port}", speed=1.0)
    try:
        conn = server.accept()
        host.start()
        conn.settimeout(2)
        data = b""
        while b"ZDA" not in data:
            data += conn.recv(4096)
        server.unplug(conn)
        assert wait_for(lambda: host.errors >= 1)
        server.plug()
        conn = server.accept()
        conn.settimeout(2)
        data = b""
        while b"ZDA" not in data:
            data += conn.recv(4096)
        assert data.startswith(b"$PSIMT")  # rate and weather first, at once, after the reopen
        assert host.reopens == 1
        conn.close()
    finally:
        host.close()
        server.close()


def test_a_port_that_appears_late_is_opened_not_counted_as_a_reopen():
    server = _Server()
    server.unplug()  # nothing there yet
    src = open_source(
        f"serial://socket://127.0.0.1:{server.port}", must_open=False, backoff_max_s=0.05
    )
    try:
        assert wait_for(lambda: src.counters.port_errors.get("SerialException", 0) >= 2)
        assert src.state == "reconnecting"
        server.plug()
        conn = server.accept()
        # pyserial's socket:// flushes its input at the end of open(): send after that
        assert wait_for(lambda: src.state == "ok")
        conn.sendall(_zda_lines(5, 2))
        got = drain(src, until=lambda got: len(got) >= 2, seconds=5)
        assert [u.seconds for u in got] == [5.0, 6.0]
        assert src.state == "ok" and src.counters.reopens == 0
        conn.close()
    finally:
        src.close()
        server.close()


def test_serial_source_recovers_every_sentence_from_a_noisy_line():
    rng = __import__("random").Random(7)
    port = serial.serial_for_url("loop://", timeout=0.05)
    sent = [float(i * 7 % 86400) for i in range(500)]
    stream = b""
    for seconds in sent:
        stream += (
            rng.randbytes(rng.randint(0, 400))
            + (encode_zda(seconds, date(2024, 1, 2)) + "\r\n").encode()
        )
    # the first 1000 bytes arrive at once, like a backlog: kept here (flush_on_open=False)
    with open_source("serial://loop://", port_factory=lambda t: port, flush_on_open=False) as src:
        got = []

        def write():
            for i in range(0, len(stream), 1000):  # loop:// holds 4096 bytes; the reader drains
                port.write(stream[i : i + 1000])

        writer = threading.Thread(target=write)
        writer.start()
        got = drain(src, until=lambda got: len(got) >= 500, seconds=10)
        writer.join()
        time.sleep(0.1)
        got += src.poll()
    assert [u.seconds for u in got] == sent
    assert sum(src.counters.rejects.values()) >= 250  # the noise, counted by reason
    assert set(src.counters.rejects) <= {
        "noise",
        "too_long",
        "unterminated",
        "bad_checksum",
        "malformed",
        "no_checksum",
        "non_ascii",
    }
