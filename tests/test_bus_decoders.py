"""Pure decoders against byte fixtures: CANaerospace (via the shipped DBC) and NMEA 0183."""

from __future__ import annotations

import math
import struct
from datetime import date
from pathlib import Path

import pynmea2
import pytest

from bus_adapters.canaerospace import (
    CHAR4,
    FLOAT,
    CanAerospaceProfile,
    SequenceTracker,
    default_dbc_path,
)
from bus_adapters.nmea import (
    NmeaFramer,
    checksum,
    decode_sentence,
    encode_mda,
    encode_status,
    encode_weather,
    encode_zda,
    sentence,
)
from bus_adapters.updates import (
    DateUpdate,
    HostStatus,
    RateUpdate,
    StatusReport,
    TimeUpdate,
    WeatherUpdate,
)
from simplugin.errors import ConfigError
from simplugin.state import Weather


@pytest.fixture(scope="module")
def profile():
    return CanAerospaceProfile()


def frame(node, dtype, code, payload: bytes, service=0) -> bytes:
    return bytes([node, dtype, service, code]) + payload


def f32(value: float) -> bytes:
    return struct.pack(">f", value)


# ---- CANaerospace --------------------------------------------------------------------


def test_shipped_dbc_is_the_default_profile(profile):
    assert default_dbc_path().is_file()
    assert profile.roles == {
        "utc": 1200,
        "date": 1206,
        "air_temperature": 324,
        "static_pressure": 326,
        "wind_speed": 333,
        "wind_direction": 334,
        "time_of_day": 200,
        "time_rate": 201,
        "weather": 202,
        "visibility": 203,
        "body_pitch": 311,
        "body_roll": 312,
        "heading": 321,
        "latitude": 1036,
        "longitude": 1037,
        "altitude": 1038,
        "frame_counter": 210,
        "frame_budget": 211,
    }


def test_utc_1200_example_from_the_standard(profile):
    d = profile.decode(1200, frame(1, CHAR4, 7, bytes([13, 43, 22, 0])))
    assert d.reject is None and d.sequence == 7 and d.key == 1200
    assert d.updates == (TimeUpdate(13 * 3600 + 43 * 60 + 22, resolution_s=1.0),)


def test_date_1206_example_from_the_standard(profile):
    d = profile.decode(1206, frame(1, CHAR4, 0, bytes([12, 6, 19, 87])))
    assert d.updates == (DateUpdate(date(1987, 6, 12)),)


@pytest.mark.parametrize(
    "frame_id,value,expected",
    [
        (200, 43200.25, TimeUpdate(43200.25)),
        (201, 0.0, RateUpdate(0.0)),
        (201, 720.0, RateUpdate(720.0)),
        (203, 1500.0, {"visibility_m": 1500.0}),
        (324, 288.15, {"temperature_c": 15.0}),
        (326, 1013.25, {"pressure_hpa": 1013.25}),
        (333, 7.5, {"wind_speed_ms": 7.5}),
        (334, -90.0, {"wind_from_deg": 270.0}),
        (334, 180.0, {"wind_from_deg": 180.0}),
    ],
)
def test_float_messages(profile, frame_id, value, expected):
    d = profile.decode(frame_id, frame(1, FLOAT, 3, f32(value)))
    assert d.reject is None
    (update,) = d.updates
    if isinstance(expected, dict):
        assert isinstance(update, WeatherUpdate)
        assert update.carried() == pytest.approx(expected, abs=1e-4)
    else:
        assert update == expected


def test_weather_202(profile):
    (u,) = profile.decode(202, frame(1, 16, 0, bytes([2, 60, 100, 0]))).updates
    assert u == WeatherUpdate(condition="rain", intensity=0.6, cloud_cover=1.0)
    assert u.apply_to(Weather()) == Weather("rain", 0.6, 30000.0, 1.0)


@pytest.mark.parametrize(
    "frame_id,data,reason",
    [
        (1200, frame(1, CHAR4, 0, bytes([25, 0, 0, 0])), "out_of_range"),  # hour 25
        (1200, frame(1, CHAR4, 0, bytes([12, 60, 0, 0])), "out_of_range"),
        (1200, frame(1, CHAR4, 0, bytes([12, 0, 61, 0])), "out_of_range"),
        (1206, frame(1, CHAR4, 0, bytes([1, 13, 20, 24])), "out_of_range"),  # month 13
        (1206, frame(1, CHAR4, 0, bytes([30, 2, 20, 24])), "out_of_range"),  # 30 Feb
        (1206, frame(1, CHAR4, 0, bytes([0, 2, 20, 24])), "out_of_range"),
        (200, frame(1, FLOAT, 0, f32(math.nan)), "not_finite"),
        (200, frame(1, FLOAT, 0, f32(math.inf)), "not_finite"),
        (200, frame(1, FLOAT, 0, f32(86400.0)), "out_of_range"),
        (200, frame(1, FLOAT, 0, f32(-1.0)), "out_of_range"),
        (201, frame(1, FLOAT, 0, f32(-0.5)), "out_of_range"),
        (201, frame(1, FLOAT, 0, f32(-math.inf)), "not_finite"),
        (334, frame(1, FLOAT, 0, f32(181.0)), "out_of_range"),
        (324, frame(1, FLOAT, 0, f32(10.0)), "out_of_range"),  # 10 K
        (1200, frame(1, FLOAT, 0, bytes([13, 43, 22, 0])), "wrong_data_type"),
        (200, frame(1, CHAR4, 0, f32(1.0)), "wrong_data_type"),
        (200, frame(1, FLOAT, 0, f32(1.0))[:7], "wrong_length"),
        (200, frame(1, FLOAT, 0, f32(1.0)) + b"\0", "wrong_length"),
        (200, frame(1, FLOAT, 0, f32(1.0), service=1), "service_code"),
        (1300, frame(1, FLOAT, 0, f32(1.0)), "unknown_id"),
        (210, frame(1, 4, 0, bytes(4)), "wrong_direction"),  # another IG's status
    ],
)
def test_can_rejects_by_reason(profile, frame_id, data, reason):
    d = profile.decode(frame_id, data)
    assert d.reject == reason and d.updates == ()


def test_nodata_type_is_ignored_not_rejected(profile):
    d = profile.decode(200, frame(1, 0, 0, bytes(4)))
    assert d.ignored == "no_data" and d.reject is None


def test_extended_identifier_is_not_the_standard_one(profile):
    assert profile.decode(200, frame(1, FLOAT, 0, f32(1.0)), is_extended_id=True).reject == (
        "wrong_id_format"
    )


def test_host_node_filter():
    p = CanAerospaceProfile(host_node=5)
    assert p.decode(200, frame(7, FLOAT, 0, f32(1.0))).reject == "wrong_node"
    assert p.decode(200, frame(5, FLOAT, 0, f32(1.0))).updates
    assert p.decode(200, frame(0, FLOAT, 0, f32(1.0))).updates  # broadcast


def test_identifiers_are_configurable():
    p = CanAerospaceProfile(ids={"utc": 1300, "time_of_day": 250})
    assert p.decode(1300, frame(1, CHAR4, 0, bytes([1, 2, 3, 0]))).updates == (
        TimeUpdate(3723.0, resolution_s=1.0),
    )
    assert p.decode(1200, frame(1, CHAR4, 0, bytes([1, 2, 3, 0]))).reject == "unknown_id"
    assert p.id_of("time_of_day") == 250
    with pytest.raises(ConfigError):
        CanAerospaceProfile(ids={"utc": 200})  # clashes with time_of_day


def test_a_rig_can_load_its_own_dbc_and_mapping(tmp_path: Path):
    text = default_dbc_path().read_text()
    text = text.replace("BO_ 1200 UTC:", "BO_ 1400 RigClock:").replace("BO_ 1200 ", "BO_ 1400 ")
    text = text.replace('BA_ "CANasRole" BO_ 1400 "utc";', "")
    dbc = tmp_path / "rig.dbc"
    dbc.write_text(text)
    p = CanAerospaceProfile(dbc, roles={"utc": "RigClock"})
    assert p.id_of("utc") == 1400
    (u,) = p.decode(1400, frame(1, CHAR4, 0, bytes([6, 30, 0, 0]))).updates
    assert u.seconds == 6 * 3600 + 30 * 60
    with pytest.raises(ConfigError):
        CanAerospaceProfile(dbc, roles={"utc": "NoSuchMessage"})
    with pytest.raises(ConfigError):
        CanAerospaceProfile(tmp_path / "missing.dbc")


def test_encode_round_trips_through_decode(profile):
    codes: dict[str, int] = {}
    frames = profile.encode_time(3723.5, codes)
    decoded = [profile.decode(fid, data) for fid, data in frames]
    assert [d.updates[0] for d in decoded] == [
        TimeUpdate(3723.5),
        TimeUpdate(3723.0, resolution_s=1.0),
    ]
    fid, data = profile.encode_date(date(2031, 12, 24), codes)
    assert profile.decode(fid, data).updates == (DateUpdate(date(2031, 12, 24)),)
    status = HostStatus(
        frame=2**32 + 5, fps=60.0, p99_ms=31.0, overruns_last_s=300, render_scale=0.75, mode=1
    )
    reports = [
        profile.decode(fid, d, accept="ig").updates[0]
        for fid, d in profile.encode_status(status, codes)
    ]
    assert reports[0] == StatusReport(frame=5)  # wraps at 32 bits
    assert reports[1] == StatusReport(
        mode=1, overruns_last_s=255, p99_ms=25.5, render_scale=0.75, detail_level=0
    )  # saturated


def test_frame_budget_carries_the_adapt_detail_level_in_the_mode_bytes_high_nibble():
    """211: byte 4 = mode | detail_level << 4, so a host that reads the low nibble as the IG
    mode sees what it saw before the ladder existed (level 0: the same byte)."""
    profile = CanAerospaceProfile()
    codes: dict[str, int] = {}
    for level, byte4 in ((0, 0x01), (5, 0x51), (6, 0x61), (99, 0xF1)):
        status = HostStatus(
            frame=1, fps=50.0, p99_ms=9.0, overruns_last_s=0, render_scale=0.5, detail_level=level
        )
        fid, data = profile.encode_status(status, codes)[1]
        assert fid == 211 and data[4] == byte4
        rep = profile.decode(fid, data, accept="ig").updates[0]
        assert rep.mode == 1 and rep.detail_level == min(level, 15) and rep.render_scale == 0.5


def test_sequence_tracker_counts_gaps_and_repeats():
    t = SequenceTracker()
    seen = [t.observe(200, c) for c in (254, 255, 0, 1, 1, 3, 4)]
    assert seen == [None, None, None, None, "repeat", "gap", None]
    assert t.observe(201, 9) is None  # per identifier


# ---- NMEA ----------------------------------------------------------------------------


def test_checksum_matches_the_standard_example():
    # the example of the NMEA 0183 standard / gpsd documentation
    line = "$GPGLL,5300.97914,N,00259.98174,E,125926,A*28"
    assert checksum(line[1 : line.index("*")]) == "28"


def test_zda_with_negative_zone_and_fraction():
    d = decode_sentence("$INZDA,194104,16,09,2006,-05,00*73")
    assert d.updates == (TimeUpdate(19 * 3600 + 41 * 60 + 4, date(2006, 9, 16), 1.0),)
    d = decode_sentence(sentence("GPZDA,235959.25,31,12,2023,00,00"))
    (u,) = d.updates
    assert u.seconds == pytest.approx(86399.25) and u.date == date(2023, 12, 31)
    assert u.resolution_s == pytest.approx(0.01)


def test_rmc_nmea41_extra_field_and_century():
    d = decode_sentence("$GNRMC,003956.00,A,4552.65403,S,17030.00668,E,0.025,,120419,,,A,V*07")
    (u,) = d.updates
    assert (u.seconds, u.date) == (39 * 60 + 56, date(2019, 4, 12))
    assert u.resolution_s == pytest.approx(0.01)
    (u,) = decode_sentence(sentence("GPRMC,120000,A,,,,,,,010199,,")).updates
    assert u.date == date(1999, 1, 1)


@pytest.mark.parametrize(
    "body,why",
    [
        ("GPRMC,120000,V,,,,,,,010124,,", "rmc_not_valid"),  # receiver says: not valid
        ("GPZDA,,,,,,", "no_data"),  # no fix yet
        ("WIMWV,57.5,R,13.0,N,A", "relative_wind"),  # relative to the bow: not weather
        ("WIMWV,57.5,T,13.0,N,V", "not_valid"),
    ],
)
def test_well_formed_but_unusable_sentences_are_ignored_and_counted(body, why):
    d = decode_sentence(sentence(body))
    assert d.ignored == why and d.reject is None and d.updates == ()


@pytest.mark.parametrize(
    "body,reason",
    [
        ("GPZDA,250000,01,01,2024,00,00", "out_of_range"),  # hour 25
        ("GPZDA,120000,01,13,2024,00,00", "out_of_range"),  # month 13
        ("GPZDA,126000,01,01,2024,00,00", "out_of_range"),
        ("GPZDA,12000x,01,01,2024,00,00", "malformed"),
        ("PSIMT,nan", "malformed"),
        ("PSIMT,-1", "out_of_range"),
        ("PSIMT," + "9" * 400, "not_finite"),
        ("PSIMW,hail,,,", "out_of_range"),  # the only field bad: the sentence is rejected
        ("PSIMW,,1.5,,", "out_of_range"),  # intensity is 0..1
        ("PSIMS,1,60.0,5.0,0,1", "wrong_direction"),  # our own status echoed
    ],
)
def test_nmea_rejects_by_reason(body, reason):
    d = decode_sentence(sentence(body))
    assert d.reject == reason and d.updates == ()


def test_nmea_bad_checksum_and_missing_checksum():
    good = sentence("GPZDA,120000,01,01,2024,00,00")
    bad = good[:-2] + ("00" if good[-2:] != "00" else "01")
    assert decode_sentence(bad).reject == "bad_checksum"
    assert decode_sentence(good[: good.index("*")]).reject == "no_checksum"
    assert decode_sentence(good[: good.index("*")], require_checksum=False).updates
    assert decode_sentence(good.lower().replace("$gpzda", "$GPZDA")).updates  # hex case


def test_unused_sentences_are_ignored_not_rejected():
    d = decode_sentence("$GPGSA,A,3,20,16,09,03,07,10,23,19,27,30,,,1.64,0.98,1.31*05")
    assert d.ignored == "GSA" and d.reject is None


def test_weather_sentences():
    (u,) = decode_sentence("$WIMWD,328.2,T,326.8,M,11.2,N,5.8,M*61").updates
    assert u.carried() == {"wind_from_deg": 328.2, "wind_speed_ms": 5.8}
    (u,) = decode_sentence("$WIMWV,96.6,T,11.2,N,A*2E").updates
    assert u.carried() == {"wind_speed_ms": pytest.approx(11.2 * 1852 / 3600)}
    (u,) = decode_sentence(
        sentence("IIXDR,C,21.5,C,AIRTEMP,P,1.013,B,BARO,H,55,P,HUMIDITY")
    ).updates
    assert u.carried() == {
        "temperature_c": 21.5,
        "pressure_hpa": pytest.approx(1013.0),
        "humidity_pct": 55.0,
    }
    d = decode_sentence(
        "$IIXDR,C,,C,AIRTEMP,A,-1.0,D,HEEL,A,2.9,D,TRIM,P,,B,BARO,A,-3.9,D,RUDDER*29"
    )
    assert d.ignored == "no_data"  # the plotter had no temperature or barometer
    (u,) = decode_sentence(encode_mda(12.5, 1009.0, 250.0, 6.0)).updates
    assert u.carried() == {
        "temperature_c": 12.5,
        "pressure_hpa": pytest.approx(1009.0),
        "wind_from_deg": 250.0,
        "wind_speed_ms": 6.0,
    }
    (u,) = decode_sentence(encode_weather("fog", 0.7, 600, 0.4)).updates
    assert u.apply_to(Weather()) == Weather("fog", 0.7, 600.0, 0.4)
    (u,) = decode_sentence(sentence("PSIMW,2,0.5,,")).updates  # numeric condition, partial
    assert u.carried() == {"condition": "rain", "intensity": 0.5}
    assert decode_sentence(sentence("PSIMT,720")).updates == (RateUpdate(720.0),)


def test_status_sentence_round_trip_from_the_host_side():
    line = encode_status(
        HostStatus(frame=42, fps=59.9, p99_ms=12.5, overruns_last_s=3, render_scale=0.8, mode=1)
    )
    assert line.startswith("$PSIMS,42,59.9,12.50,3,1*")
    (r,) = decode_sentence(line, accept="ig").updates
    assert r == StatusReport(frame=42, fps=59.9, p99_ms=12.5, overruns_last_s=3, mode=1)


def test_zda_encoding_matches_pynmea2():
    line = encode_zda(45296.78, date(2024, 2, 29))
    msg = pynmea2.parse(line, check=True)
    assert msg.timestamp.replace(tzinfo=None).isoformat() == "12:34:56.780000"
    assert (msg.day, msg.month, msg.year) == (29, 2, 2024)


# ---- framing -------------------------------------------------------------------------


def test_framer_any_line_ending_and_split_reads():
    zda = sentence("GPZDA,120000,01,01,2024,00,00").encode()
    stream = zda + b"\r\n" + zda + b"\n" + zda + b"\r" + zda + b"\n\r" + zda + b"\r\n"
    framer = NmeaFramer()
    out = []
    for i in range(0, len(stream), 7):  # 7-byte reads split every sentence
        out += framer.feed(stream[i : i + 7])
    assert out == [zda] * 5


def test_framer_drops_too_long_lines_with_bounded_buffer():
    framer = NmeaFramer(max_length=82)
    zda = sentence("GPZDA,120000,01,01,2024,00,00").encode()
    out = framer.feed(b"$GPXXX," + b"A" * 10_000)
    assert out == ["too_long"]
    assert len(framer._buf) <= 82
    out = framer.feed(b"B" * 100_000 + b"\r\n" + zda + b"\r\n")
    assert out == [zda]


def test_framer_counts_noise_and_recovers_at_the_next_dollar():
    zda = sentence("GPZDA,120000,01,01,2024,00,00").encode()
    out = NmeaFramer().feed(b"\x00\xffgarbage" + zda + b"\r\n$GPZD" + zda + b"\r\n")
    assert out == ["noise", zda, "unterminated", zda]
