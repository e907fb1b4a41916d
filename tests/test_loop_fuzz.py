"""No bus value ends the render loop (issue 16, item 1).

Property-based: hypothesis draws CANaerospace frames (every host-to-IG role, payloads in
range, at the edges and out of range: NaN, infinities, 0 m fog, dates 0001 and 9999) and
NMEA sentences (ZDA, RMC, $PSIMW, MDA, MWD, XDR), sends them over a real python-can virtual
bus / a real NMEA replay source, and runs the real frame loop (``FrameLoop.run``, offscreen,
the built-in scene) on what arrived. The loop must finish its frames every time; each value
is either used (clamped where documented) or counted as a reject.
"""

from __future__ import annotations

import os
import struct
import time
from datetime import date

import can
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from bus_adapters import open_source
from bus_adapters.canaerospace import CanAerospaceProfile
from bus_adapters.nmea import sentence
from bus_adapters.updates import MAX_DATE, MIN_DATE, DateUpdate, Decoded, TimeUpdate
from bus_adapters.updates import WeatherUpdate as WU
from simplugin.frameloop import FrameLoop, LoopOptions
from simplugin.settings import Settings

pytestmark = pytest.mark.gl

TRIED = {"values": 0, "examples": 0}
PROFILE = CanAerospaceProfile()
FLOAT_ROLES = {  # role -> (lo, hi) the DBC documents
    "time_of_day": (0.0, 86399.0),
    "time_rate": (0.0, 100000.0),
    "visibility": (0.0, 1.0e6),
    "air_temperature": (150.0, 350.0),
    "static_pressure": (100.0, 1200.0),
    "wind_speed": (0.0, 150.0),
    "wind_direction": (-180.0, 180.0),
}
BYTE_ROLES = ("utc", "date", "weather")


def _float_value(lo, hi):
    return st.one_of(
        st.floats(lo, hi, width=32),
        st.sampled_from([lo, hi, 0.0, -0.0, float("nan"), float("inf"), -float("inf")]),
        st.floats(width=32),  # anything a float can hold, out of range included
    )


@st.composite
def can_frame(draw):
    role = draw(st.sampled_from(sorted(FLOAT_ROLES) + list(BYTE_ROLES)))
    entry = PROFILE._by_role[role]
    if role in FLOAT_ROLES:
        payload = struct.pack(">f", draw(_float_value(*FLOAT_ROLES[role])))
    else:
        payload = bytes(draw(st.lists(st.integers(0, 255), min_size=4, max_size=4)))
    code = draw(st.integers(0, 255))
    return PROFILE.id_of(role), bytes([0, entry.data_type, 0, code]) + payload


def _date_frame(d, m, c, y):
    entry = PROFILE._by_role["date"]
    return PROFILE.id_of("date"), bytes([0, entry.data_type, 0, 0, d, m, c, y])


def _float_frame(role, value):
    entry = PROFILE._by_role[role]
    return PROFILE.id_of(role), bytes([0, entry.data_type, 0, 0]) + struct.pack(">f", value)


def _utc_frame(h, m, s):
    entry = PROFILE._by_role["utc"]
    return PROFILE.id_of("utc"), bytes([0, entry.data_type, 0, 0, h, m, s, 0])


@pytest.fixture(scope="module")
def rig(gl_handle):
    from simplugin.scene.testscene import build_test_scene

    channel = f"fuzz-{os.getpid()}"
    src = open_source(f"can://virtual/{channel}")
    bus = can.Bus(interface="virtual", channel=channel)
    s = Settings().override(
        {
            "scene.path": "test",
            "display.mode": "offscreen",
            "display.size": (32, 18),
            "budget.pace": False,
            "budget.warmup_frames": 0,
        }
    )
    yield src, bus, s, build_test_scene(), gl_handle
    bus.shutdown()
    src.close()
    print(f"\nloop fuzz: {TRIED['values']} values in {TRIED['examples']} examples")


def _seen(src) -> int:
    c = src.counters
    return sum(c.rejects.values()) + sum(c.ignored.values()) + sum(c.accepted.values())


def _run_loop(s, scene, handle, source) -> dict:
    loop = FrameLoop(
        s, LoopOptions(frames=3), source=source, scene=scene, handle=handle, say=lambda m: None
    )
    rep = loop.run()
    assert rep["frames_rendered"] == 3
    return rep


@settings(
    max_examples=120,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(frames=st.lists(can_frame(), min_size=1, max_size=8))
@example(frames=[_float_frame("visibility", 0.0)])  # dense fog reported as 0 m
@example(frames=[_date_frame(31, 12, 99, 99), _utc_frame(23, 59, 59)])  # 31.12.9999
@example(frames=[_date_frame(1, 1, 0, 1), _utc_frame(0, 0, 0)])  # 01.01.0001
@example(frames=[_float_frame("time_rate", 100000.0), _date_frame(31, 12, 20, 99)])
def test_no_can_value_ends_the_loop(rig, frames):
    src, bus, s, scene, handle = rig
    before = _seen(src)
    for can_id, data in frames:
        bus.send(can.Message(arbitration_id=can_id, data=data, is_extended_id=False))
    deadline = time.perf_counter() + 5.0
    while _seen(src) < before + len(frames) and time.perf_counter() < deadline:
        time.sleep(0.001)
    assert _seen(src) == before + len(frames), "every frame is counted (used or rejected)"
    TRIED["values"] += len(frames)
    TRIED["examples"] += 1
    rep = _run_loop(s, scene, handle, src)
    utc = rep["clock"]["utc"]
    assert str(MIN_DATE) <= utc[:10] <= str(MAX_DATE)


# ---- NMEA through a real replay source ------------------------------------------------

_num = st.one_of(
    st.floats(allow_nan=False, allow_infinity=False).map(lambda v: f"{v:.6g}"),
    st.integers(-(10**6), 10**6).map(str),
    st.sampled_from(["0", "0.0", "-0", "1e308", "nan", "", "999999999"]),
)


@st.composite
def nmea_sentence(draw):
    kind = draw(st.sampled_from(["ZDA", "RMC", "PSIMW", "MDA", "MWD", "XDR"]))
    hhmmss = draw(st.sampled_from(["235959.99", "000000", "120000.5", "246060"]))
    dd, mm = draw(st.integers(0, 32)), draw(st.integers(0, 13))
    yyyy = draw(st.sampled_from([1, 1900, 1901, 2024, 2099, 2100, 9999]))
    if kind == "ZDA":
        body = f"GPZDA,{hhmmss},{dd:02d},{mm:02d},{yyyy:04d},00,00"
    elif kind == "RMC":
        body = f"GPRMC,{hhmmss},A,4807.038,N,01131.000,E,0.0,0.0,{dd:02d}{mm:02d}{yyyy % 100:02d},,"
    elif kind == "PSIMW":
        cond = draw(st.sampled_from(["clear", "fog", "rain", "0", "4", "9", "snow", ""]))
        body = f"PSIMW,{cond},{draw(_num)},{draw(_num)},{draw(_num)}"
    elif kind == "MDA":
        body = (
            f"WIMDA,{draw(_num)},I,{draw(_num)},B,{draw(_num)},C,,C,{draw(_num)},,,,"
            f"{draw(_num)},T,,M,,N,{draw(_num)},M"
        )
    elif kind == "MWD":
        body = f"WIMWD,{draw(_num)},T,,M,,N,{draw(_num)},M"
    else:
        body = f"WIXDR,C,{draw(_num)},C,AIR,P,{draw(_num)},B,BARO,H,{draw(_num)},P,RH"
    return sentence(body)


@settings(
    max_examples=80,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(lines=st.lists(nmea_sentence(), min_size=1, max_size=8))
@example(lines=[sentence("PSIMW,fog,1,0,1")])
@example(lines=[sentence("GPZDA,235959,31,12,9999,00,00")])
@example(lines=[sentence("GPZDA,000000,01,01,0001,00,00")])
def test_no_nmea_value_ends_the_loop(rig, tmp_path_factory, lines):
    _src, _bus, s, scene, handle = rig
    path = tmp_path_factory.mktemp("nmea") / "fuzz.nmea"
    path.write_text("\n".join(lines) + "\n")
    src = open_source(f"replay://{path}?speed=0")
    try:
        deadline = time.perf_counter() + 5.0
        while src.state != "ended" and time.perf_counter() < deadline:
            time.sleep(0.001)
        assert src.state == "ended"
        assert _seen(src) == len(lines), "every sentence is counted (used or rejected)"
        TRIED["values"] += len(lines)
        TRIED["examples"] += 1
        _run_loop(s, scene, handle, src)
    finally:
        src.close()


# ---- the boundary itself ---------------------------------------------------------------


def test_decoder_boundary_clamps_fog_and_rejects_unsupported_dates():
    fog = Decoded(updates=(WU(visibility_m=0.0, condition="fog"),))
    assert fog.updates[0].visibility_m == 1.0 and fog.updates[0].condition == "fog"
    for day in (date(1, 1, 1), date(9999, 12, 31), date(1900, 12, 31), date(2100, 1, 1)):
        assert Decoded(updates=(DateUpdate(day),)).reject == "out_of_range"
        assert Decoded(updates=(TimeUpdate(0.0, day),)).reject == "out_of_range"
    for day in (MIN_DATE, MAX_DATE):
        assert Decoded(updates=(TimeUpdate(0.0, day),)).updates[0].date == day


def test_monitor_survives_year_9999(tmp_path):
    """``simplugin monitor`` on a host date of 31.12.9999 23:59:59: the date is rejected,
    the monitor's clock keeps running past the second that used to overflow it."""
    import subprocess
    import sys

    rec = tmp_path / "y9999.nmea"
    rec.write_text(sentence("GPZDA,235959,31,12,9999,00,00") + "\n")
    out = subprocess.run(
        [sys.executable, "-m", "simplugin", "monitor", "--source", f"replay://{rec}?speed=0"]
        + ["--duration", "2.5", "--json", "--quiet"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    # the only message was rejected: exit 7 (NoValidInput), one line, no traceback
    assert out.returncode == 7, out.stderr
    assert "Traceback" not in out.stderr and len(out.stderr.strip().splitlines()) == 1
    assert '"out_of_range": 1' in out.stdout
