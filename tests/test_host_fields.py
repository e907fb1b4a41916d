"""Field-level rejection (NMEA weather sentences, CANaerospace weather frames), RMC's year
pivot, and stale input dropped on open (a pty pair with old sentences written before)."""

from __future__ import annotations

import os
import struct
import time
import tty
from datetime import date

import pytest

from bus_adapters import open_source
from bus_adapters.canaerospace import CanAerospaceProfile
from bus_adapters.nmea import NmeaDecoder, decode_sentence, pivot_year, sentence
from bus_adapters.updates import TimeUpdate, WeatherUpdate

# ---- NMEA, field by field ---------------------------------------------------------------


def test_flightgear_junk_pressure_drops_only_that_field():
    # FlightGear's first seconds: 42.435 inHg = 1437 hPa, 34.8 C, 13.7 % (capture, line 14)
    d = decode_sentence("$WIMDA,42.435,I,1.4370,B,34.8,C,,,13.7,,,,0.0,T,,M,0.0,N,0.0,M*25")
    assert d.reject is None
    (u,) = d.updates
    assert u.pressure_hpa is None and u.temperature_c == 34.8 and u.humidity_pct == 13.7
    assert u.wind_from_deg == 0.0 and u.wind_speed_ms == 0.0
    assert d.field_rejects == ("MDA.pressure_hpa:out_of_range",)


def test_xdr_without_checksum_keeps_valid_quadruplets():
    d = decode_sentence(
        "$WIXDR,C,34.8,C,AIRTEMP,P,1.43703,B,BARO,H,13.7,P,RH", require_checksum=False
    )
    (u,) = d.updates
    assert (u.temperature_c, u.humidity_pct, u.pressure_hpa) == (34.8, 13.7, None)
    assert d.field_rejects == ("XDR.pressure_hpa:out_of_range",)


@pytest.mark.parametrize(
    "body,kept,bad",
    [
        (
            "PSIMW,hail,0.5,100,0.5",
            {"intensity": 0.5, "visibility_m": 100.0, "cloud_cover": 0.5},
            ("PSIMW.condition:out_of_range",),
        ),
        (
            "PSIMW,rain,1.5,100,0.5",
            {"condition": "rain", "visibility_m": 100.0, "cloud_cover": 0.5},
            ("PSIMW.intensity:out_of_range",),
        ),
        (
            "PSIMW,fog,0.2,12x,",
            {"condition": "fog", "intensity": 0.2},
            ("PSIMW.visibility_m:malformed",),
        ),
        (
            "WIMWD,400.0,T,,M,10.0,N,5.1,M",
            {"wind_speed_ms": 5.1},
            ("MWD.wind_from_deg:out_of_range",),
        ),
    ],
)
def test_one_bad_field_keeps_the_others(body, kept, bad):
    d = decode_sentence(sentence(body))
    assert d.reject is None and d.field_rejects == bad
    (u,) = d.updates
    assert u.carried() == kept


def test_all_fields_bad_rejects_the_sentence_and_counts_each_field():
    d = decode_sentence(sentence("WIMDA,42.435,I,1.4370,B,99.0,C,,,140.0,,,,,,,,,,,"))
    assert d.reject == "out_of_range" and d.updates == ()
    assert set(d.field_rejects) == {
        "MDA.pressure_hpa:out_of_range",
        "MDA.temperature_c:out_of_range",
        "MDA.humidity_pct:out_of_range",
    }


# ---- CANaerospace, field by field -------------------------------------------------------


def frame(dtype, payload: bytes) -> bytes:
    return bytes([1, dtype, 0, 0]) + payload


def test_can_weather_frame_keeps_valid_fields():
    p = CanAerospaceProfile()
    d = p.decode(202, frame(16, bytes([1, 101, 40, 0])))  # intensity 101 %
    (u,) = d.updates
    assert (u.condition, u.intensity, u.cloud_cover) == ("overcast", None, 0.4)
    assert d.field_rejects == ("202.intensity:out_of_range",)
    d = p.decode(202, frame(16, bytes([5, 30, 0, 0])))  # no condition 5
    assert d.updates[0].carried() == {"intensity": 0.3, "cloud_cover": 0.0}
    assert d.field_rejects == ("202.condition:out_of_range",)


def test_can_single_field_frame_rejected_by_field():
    p = CanAerospaceProfile()
    d = p.decode(326, frame(2, struct.pack(">f", 1437.0)))  # static pressure, hPa
    assert d.reject == "out_of_range" and d.field_rejects == ("326.pressure_hpa:out_of_range",)


def test_field_rejects_are_counted_by_field_and_valid_fields_delivered(tmp_path):
    log = tmp_path / "fg.nmea"
    log.write_text(
        "$GPRMC,042002,A,4806.5440,N,01634.5347,E,0.0,0.0,010524,6.0,E,A*11\n"
        "$WIMDA,42.435,I,1.4370,B,34.8,C,,,13.7,,,,0.0,T,,M,0.0,N,0.0,M*25\n"
        "$WIMDA,42.435,I,1.4370,B,34.8,C,,,13.7,,,,0.0,T,,M,0.0,N,0.0,M*25\n"
    )
    with open_source(f"replay://{log}?speed=0") as src:
        deadline = time.perf_counter() + 5
        got = []
        while src.state != "ended" and time.perf_counter() < deadline:
            got += src.poll()
            time.sleep(0.01)
        got += src.poll()
        c = src.counters
    weather = [u for u in got if isinstance(u, WeatherUpdate)]
    assert len(weather) == 2 and all(u.temperature_c == 34.8 for u in weather)
    assert c.field_rejects == {"MDA.pressure_hpa:out_of_range": 2}
    assert c.rejects == {}


# ---- the year pivot ---------------------------------------------------------------------


def rmc(ddmmyy: str) -> str:
    return sentence(f"GPRMC,120000,A,4806.5440,N,01634.5347,E,0.0,0.0,{ddmmyy},6.0,E,A")


def test_year_pivot_nearest_the_last_known_date_or_a_configured_century():
    assert pivot_year(75) == 2075  # nothing known: 1980-2079
    assert pivot_year(75, year_ref=1974) == 1975
    assert pivot_year(99, year_ref=2001) == 1999 and pivot_year(1, year_ref=1999) == 2001
    assert pivot_year(75, century=19) == 1975 and pivot_year(24, century=21) == 2124
    dec = NmeaDecoder(year_ref=1975)
    assert dec.decode(rmc("010575")).updates[0].date == date(1975, 5, 1)
    # and it remembers: the next RMC is placed near the last date decoded
    dec = NmeaDecoder()
    zda = sentence("GPZDA,120000.00,31,12,1975,00,00")
    assert dec.decode(zda).updates[0].date == date(1975, 12, 31)
    assert dec.decode(rmc("010176")).updates[0].date == date(1976, 1, 1)
    assert NmeaDecoder(century=19).decode(rmc("010524")).updates[0].date == date(1924, 5, 1)


def test_serial_source_takes_the_pivot_from_its_url():
    master, slave = os.openpty()
    try:
        with open_source(f"serial://{os.ttyname(slave)}?year_ref=1975") as src:
            time.sleep(0.2)
            os.write(master, (rmc("010575") + "\r\n").encode())
            deadline = time.perf_counter() + 3
            got = []
            while not got and time.perf_counter() < deadline:
                got += src.poll()
                time.sleep(0.02)
        assert got[0].date == date(1975, 5, 1)
    finally:
        os.close(master)
        os.close(slave)


# ---- stale input on open ----------------------------------------------------------------


def test_sentences_written_before_open_are_not_replayed_as_live():
    """15 s of old RMC sit in the pty before the source opens: none is delivered; what
    the host writes after is."""
    master, slave = os.openpty()
    backlog = b"".join(
        (
            sentence(f"GPRMC,1200{s:02d},A,4806.5440,N,01634.5347,E,0.0,0.0,010524,,,A") + "\r\n"
        ).encode()
        for s in range(15)
    )
    tty.setraw(slave)
    os.write(master, backlog)
    try:
        with open_source(f"serial://{os.ttyname(slave)}") as src:
            time.sleep(0.3)
            live = sentence("GPRMC,121000,A,4806.5440,N,01634.5347,E,0.0,0.0,010524,,,A")
            os.write(master, (live + "\r\n").encode())
            deadline = time.perf_counter() + 3
            got = []
            while not got and time.perf_counter() < deadline:
                got += src.poll()
                time.sleep(0.02)
            time.sleep(0.1)
            got += src.poll()
        times = [u.seconds for u in got if isinstance(u, TimeUpdate)]
        assert times == [12 * 3600 + 10 * 60.0]
    finally:
        os.close(master)
        os.close(slave)


class _BacklogPort:
    """A port whose flush does nothing (a USB adapter's own buffer): the backlog arrives in
    the first read and must be recognised there. ``chunks``: (seconds after open, bytes)."""

    def __init__(self, chunks):
        self.t0 = time.perf_counter()
        self.chunks = list(chunks)
        self.flushed = 0

    def _ready(self):
        return self.chunks and time.perf_counter() - self.t0 >= self.chunks[0][0]

    @property
    def in_waiting(self):
        return len(self.chunks[0][1]) if self._ready() else 0

    def reset_input_buffer(self):
        self.flushed += 1

    def read(self, n):
        if not self._ready():
            time.sleep(0.01)
            return b""
        return self.chunks.pop(0)[1]

    def write(self, data):
        return len(data)

    def close(self):
        pass


def test_a_backlog_in_the_first_read_is_dropped_and_counted():
    old = b"".join(
        (
            sentence(f"GPRMC,1200{s:02d},A,4806.5440,N,01634.5347,E,0.0,0.0,010524,,,A") + "\r\n"
        ).encode()
        for s in range(12)
    )
    live = (
        sentence("GPRMC,121000,A,4806.5440,N,01634.5347,E,0.0,0.0,010524,,,A") + "\r\n"
    ).encode()
    port = _BacklogPort([(0.0, old), (0.3, live)])
    with open_source("serial://usb", port_factory=lambda t: port) as src:
        deadline = time.perf_counter() + 3
        got = []
        while not got and time.perf_counter() < deadline:
            got += src.poll()
            time.sleep(0.02)
        c = src.counters
    assert port.flushed == 1
    assert [u.seconds for u in got] == [12 * 3600 + 10 * 60.0]
    assert c.rejects == {"stale_on_open": 12}


def test_a_live_burst_after_the_open_is_kept_with_a_flush_that_does_nothing():
    # nothing waited at the open: what arrives after it (50 ms later) is live
    burst = (
        sentence("GPZDA,121000.00,01,05,2024,00,00")
        + "\r\n"
        + sentence("GPRMC,121000,A,4806.5440,N,01634.5347,E,0.0,0.0,010524,,,A")
        + "\r\n"
    ).encode()
    port = _BacklogPort([(0.05, burst)])
    with open_source("serial://usb", port_factory=lambda t: port) as src:
        deadline = time.perf_counter() + 3
        got = []
        while len(got) < 2 and time.perf_counter() < deadline:
            got += src.poll()
            time.sleep(0.02)
    assert len(got) == 2 and "stale_on_open" not in src.counters.rejects


def test_a_backlog_that_ends_inside_a_sentence_drops_only_that_sentence():
    # the port held 3 old sentences and half a fourth at the open (its flush does nothing);
    # the rest of the fourth, then two live sentences, arrive after: both live ones are kept
    old = b"".join(_rmc(f"1200{s:02d}") for s in range(4))
    live = _rmc("121000") + _rmc("121001")
    port = _BacklogPort([(0.0, old[:-20]), (0.1, old[-20:] + live)])
    with open_source("serial://usb", port_factory=lambda t: port) as src:
        got = _poll_until(src, 2)
        c = src.counters
    assert [u.seconds for u in got] == [43800.0, 43801.0]
    assert c.rejects == {"stale_on_open": 4}  # no noise from the old sentence's tail


def _rmc(hhmmss: str) -> bytes:
    return (
        sentence(f"GPRMC,{hhmmss},A,4806.5440,N,01634.5347,E,0.0,0.0,010524,,,A") + "\r\n"
    ).encode()


def _poll_until(src, n, timeout=5.0):
    deadline = time.perf_counter() + timeout
    got = []
    while len(got) < n and time.perf_counter() < deadline:
        got += [u for u in src.poll() if isinstance(u, TimeUpdate)]
        time.sleep(0.02)
    time.sleep(0.1)
    return got + [u for u in src.poll() if isinstance(u, TimeUpdate)]


class _LatePort:
    """A real pyserial port on a pty whose reader is late: its first read waits ``late_s``
    (a reader thread descheduled on a loaded machine). ``opened`` is set after the open."""

    def __init__(self, target, late_s, opened):
        import serial

        self.port = serial.serial_for_url(target, baudrate=4800, timeout=0.05)
        self.late_s = late_s
        self.opened = opened
        self.first = True

    @property
    def in_waiting(self):
        return self.port.in_waiting

    def reset_input_buffer(self):
        self.port.reset_input_buffer()
        self.opened.set()

    def read(self, n):
        if self.first:
            self.first = False
            time.sleep(self.late_s)
            n = max(n, self.port.in_waiting)
        return self.port.read(n)

    def write(self, data):
        return self.port.write(data)

    def close(self):
        self.port.close()


def test_a_reader_late_by_2_5_s_keeps_every_live_sentence_on_a_pty():
    """15 s of old RMC sit in the pty before the open (flushed); after the open the host
    writes 10 sentences, 4 a second (2.5 s of host time, 12:10:00-12:10:02), while the
    reader sleeps: the first read finds them all waiting, and every one is delivered."""
    import threading

    master, slave = os.openpty()
    tty.setraw(slave)
    os.write(master, b"".join(_rmc(f"1200{s:02d}") for s in range(15)))
    opened = threading.Event()
    try:
        with open_source(
            f"serial://{os.ttyname(slave)}",
            port_factory=lambda t: _LatePort(t, 2.6, opened),
        ) as src:
            assert opened.wait(3)
            for k in range(10):
                os.write(master, _rmc(f"12100{k // 4}"))
                time.sleep(0.25)
            got = _poll_until(src, 10)
            c = src.counters
    finally:
        os.close(master)
        os.close(slave)
    assert [u.seconds for u in got] == [43800.0 + k // 4 for k in range(10)]
    assert "stale_on_open" not in c.rejects


def test_slcan_frames_written_before_open_are_flushed():
    # (pyserial's own open already flushes a local tty; the source flushes again)
    master, slave = os.openpty()

    def utc_line(code, h, m, s):
        return f"t4B08010F00{code:02X}{h:02X}{m:02X}{s:02X}00\r".encode()

    tty.setraw(slave)  # as the adapter's port will be: no CR -> LF on the old bytes
    os.write(master, b"".join(utc_line(i, 12, 0, i) for i in range(15)))
    try:
        with open_source(f"slcan://{os.ttyname(slave)}") as src:
            time.sleep(0.3)
            os.write(master, utc_line(20, 12, 10, 0))
            deadline = time.perf_counter() + 3
            got = []
            while not got and time.perf_counter() < deadline:
                got += src.poll()
                time.sleep(0.02)
            time.sleep(0.1)
            got += src.poll()
        assert [u.seconds for u in got if isinstance(u, TimeUpdate)] == [12 * 3600 + 600.0]
    finally:
        os.close(master)
        os.close(slave)


class _BacklogBus:
    """An slcan bus whose adapter buffer survives the flush: old frames wait at once."""

    def __init__(self, old, live, **kw):
        self.pending = list(old)
        self.live = list(live)
        self.t0 = time.perf_counter()
        self.flushed = 0

    def flush(self):
        self.flushed += 1

    def recv(self, timeout=None):
        if self.pending:
            return self.pending.pop(0)
        if self.live and time.perf_counter() - self.t0 > 0.3:
            return self.live.pop(0)
        time.sleep(min(timeout or 0, 0.01))
        return None

    def send(self, msg, timeout=None):
        pass

    def shutdown(self):
        pass


def test_slcan_backlog_in_the_first_read_is_dropped_and_counted():
    import can

    def utc(code, h, m, s):
        data = bytes([1, 15, 0, code, h, m, s, 0])
        return can.Message(arbitration_id=1200, data=data, is_extended_id=False)

    buses = []

    def factory(**kw):
        buses.append(_BacklogBus([utc(i, 12, 0, i) for i in range(12)], [utc(20, 12, 10, 0)]))
        return buses[-1]

    with open_source("slcan://usb", bus_factory=factory) as src:
        deadline = time.perf_counter() + 3
        got = []
        while not got and time.perf_counter() < deadline:
            got += src.poll()
            time.sleep(0.02)
        c = src.counters
    assert buses[0].flushed == 1
    assert [u.seconds for u in got] == [12 * 3600 + 600.0]
    assert c.rejects == {"stale_on_open": 12}


def test_slcan_live_ticks_read_late_are_all_kept():
    # A live host's ticks arrive after the open (200 and 1200 carry the same second); the
    # reader finds three of them, 2 s of host time, waiting together: live, all kept. (A
    # judgement by host-time span dropped such a first read as a backlog.)
    import can

    def utc(code, h, m, s):
        data = bytes([1, 15, 0, code, h, m, s, 0])
        return can.Message(arbitration_id=1200, data=data, is_extended_id=False)

    def factory(**kw):
        return _BacklogBus([], [utc(0, 12, 0, 0), utc(1, 12, 0, 1), utc(2, 12, 0, 2)])

    with open_source("slcan://usb", bus_factory=factory) as src:
        deadline = time.perf_counter() + 3
        got = []
        while len(got) < 3 and time.perf_counter() < deadline:
            got += src.poll()
            time.sleep(0.02)
        c = src.counters
    assert [u.seconds for u in got] == [43200.0, 43201.0, 43202.0]
    assert "stale_on_open" not in c.rejects


class _LateBus:
    """python-can's real slcan bus on a pty whose reader is late: the first ``recv``
    waits ``late_s``. ``opened`` is set by the flush (after the open)."""

    def __init__(self, late_s, opened, **kw):
        import can

        self.bus = can.Bus(**kw)
        self.late_s = late_s
        self.opened = opened
        self.first = True

    def __getattr__(self, name):
        return getattr(self.bus, name)

    def flush(self):
        self.bus.flush()
        self.opened.set()

    def recv(self, timeout=None):
        if self.first:
            self.first = False
            time.sleep(self.late_s)
        return self.bus.recv(timeout=timeout)


def test_slcan_reader_late_by_2_5_s_keeps_every_live_frame_on_a_pty():
    """Old 1200 frames sit in the pty before the open (flushed); after it the host writes
    10 time frames, 4 a second (2.5 s of host time), while the reader sleeps: all kept."""
    import threading

    master, slave = os.openpty()
    tty.setraw(slave)

    def utc_line(code, h, m, s):
        return f"t4B08010F00{code:02X}{h:02X}{m:02X}{s:02X}00\r".encode()

    os.write(master, b"".join(utc_line(i, 12, 0, i) for i in range(15)))
    opened = threading.Event()
    try:
        with open_source(
            f"slcan://{os.ttyname(slave)}",
            bus_factory=lambda **kw: _LateBus(2.6, opened, **kw),
        ) as src:
            assert opened.wait(3)
            for k in range(10):
                os.write(master, utc_line(20 + k, 12, 10, k // 4))
                time.sleep(0.25)
            got = _poll_until(src, 10)
            c = src.counters
    finally:
        os.close(master)
        os.close(slave)
    assert [u.seconds for u in got] == [43800.0 + k // 4 for k in range(10)]
    assert "stale_on_open" not in c.rejects
