"""SLCAN garbage on a real pty pair: a 50 KB line (or bytes that are not ASCII) is one
counted rejection, the port is not reopened, and the valid frames after it are kept."""

from __future__ import annotations

import os
import random
import threading
import time
import tty

import pytest

from bus_adapters import TimeUpdate, open_source
from bus_adapters.canaerospace import CanAerospaceProfile
from bus_adapters.slcan_bus import MAX_LINE, BoundedSlcanBus, SlcanLineError

pytestmark = [
    pytest.mark.timeout(60),
    pytest.mark.skipif(not hasattr(os, "openpty"), reason="needs ptys"),
]
PROFILE = CanAerospaceProfile(node_id=1)


def time_lines(first: int, n: int) -> bytes:
    out = b""
    for i in range(n):
        fid, data = PROFILE.encode("time_of_day", first + i, value=float(first + i))
        out += f"t{fid:03X}8{data.hex().upper()}\r".encode()
    return out


@pytest.fixture
def pty_pair():
    master, slave = os.openpty()
    tty.setraw(slave)
    yield master, os.ttyname(slave)
    os.close(master)
    os.close(slave)


def write_all(fd: int, data: bytes) -> None:
    """Write in pieces, as an adapter would; a pty's buffer holds a few KB."""
    view = memoryview(data)
    while view:
        n = os.write(fd, view[:1024])
        view = view[n:]


def collect(src, n: int, seconds: float = 10.0) -> list:
    got: list = []
    end = time.perf_counter() + seconds
    while len(got) < n and time.perf_counter() < end:
        got += [u for u in src.poll() if isinstance(u, TimeUpdate)]
        time.sleep(0.01)
    return got


@pytest.mark.parametrize(
    "garbage, reason",
    [
        (b"t" + b"A" * 50_000 + b"\r", "too_long"),  # one 50 KB line of hex-looking text
        (b"x" * 50_000 + b"\r", "too_long"),
        (b"t12" + bytes([0xFF, 0xFE]) * 10 + b"\r", "not_ascii"),
    ],
    ids=["50KB-hex", "50KB-text", "not-ascii"],
)
def test_garbage_line_is_one_reject_no_reopen_and_no_lost_frame(pty_pair, garbage, reason):
    master, path = pty_pair
    with open_source(f"slcan://{path}", flush_on_open=False) as src:
        write_all(master, time_lines(10, 2))
        got = collect(src, 2)
        write_all(master, garbage + time_lines(20, 3))  # the frames right behind it
        got += collect(src, 3)
        counters = src.counters
    assert [u.seconds for u in got] == [10.0, 11.0, 20.0, 21.0, 22.0]
    assert counters.rejects == {reason: 1}
    assert counters.reopens == 0 and counters.port_errors == {}


def test_random_bytes_never_reopen_the_port(pty_pair):
    master, path = pty_pair
    rnd = random.Random(16)
    noise = bytes(rnd.randrange(256) for _ in range(50_000))
    with open_source(f"slcan://{path}", flush_on_open=False) as src:
        write_all(master, noise + b"\r" + time_lines(30, 3))
        got = collect(src, 3)
        counters = src.counters
    assert [u.seconds for u in got][-3:] == [30.0, 31.0, 32.0]
    assert counters.reopens == 0 and counters.port_errors == {}
    assert counters.rejected > 0  # the noise is counted, by reason


def test_line_buffer_stays_bounded(pty_pair):
    master, path = pty_pair
    bus = BoundedSlcanBus(path, sleep_after_open=0)
    try:
        # no terminator yet; written by a thread while the bus reads (a pty holds a few KB)
        writer = threading.Thread(target=write_all, args=(master, b"A" * 20_000))
        writer.start()
        end = time.perf_counter() + 30
        while (writer.is_alive() or bus.serialPortOrig.in_waiting) and time.perf_counter() < end:
            assert bus.recv(timeout=0.05) is None
            assert len(bus._partial) <= MAX_LINE  # never more than one line's worth
        writer.join()
        write_all(master, b"\r" + time_lines(40, 1))
        with pytest.raises(SlcanLineError) as err:
            bus.recv(timeout=1.0)
        assert err.value.reason == "too_long"
        msg = bus.recv(timeout=1.0)
        assert msg is not None and msg.arbitration_id == PROFILE.encode("time_of_day", 0)[0]
    finally:
        bus.shutdown()
