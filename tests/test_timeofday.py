"""simplugin.timeofday: the one parser, formatter and local/UTC conversion for times of day."""

from __future__ import annotations

from datetime import date, time

import pytest
from hypothesis import given
from hypothesis import strategies as st

from simplugin import cliargs
from simplugin.settings import Settings
from simplugin.timeofday import (
    SECONDS_PER_DAY,
    clock_time,
    format_hhmm,
    format_hhmmss,
    local_seconds,
    parse_hhmm,
    to_utc,
)


@pytest.mark.parametrize(
    "text, secs",
    [("00:00", 0.0), ("7:05", 25500.0), ("23:59:59", 86399.0), ("12:00:30.5", 43230.5)],
)
def test_parse(text, secs):
    assert parse_hhmm(text) == secs
    assert cliargs.time_of_day(text) == secs


@pytest.mark.parametrize("text", ["24:00", "12:60", "12:00:60", "noon", "", "1200", "-1:00"])
def test_parse_rejects(text):
    with pytest.raises(ValueError, match="invalid time"):
        parse_hhmm(text)


@given(st.integers(0, 86399))
def test_format_round_trips(secs):
    assert parse_hhmm(format_hhmmss(secs)) == secs
    assert parse_hhmm(format_hhmm(secs)) == secs // 60 * 60
    assert clock_time(secs) == time(secs // 3600, secs // 60 % 60, secs % 60)


@given(st.floats(0.0, SECONDS_PER_DAY - 0.001))
def test_local_utc_round_trip_on_a_dst_day(secs):
    day = date(2024, 10, 27)  # Vienna: 02:00-03:00 happens twice
    t, d = local_seconds(to_utc(day, secs, "Europe/Vienna"), "Europe/Vienna")
    assert d == day and t == pytest.approx(secs, abs=1e-5)


def test_settings_keep_the_start_time_a_float():
    """demo --start gives the clock seconds, not text made from them (issue 14)."""
    s = Settings().override({"clock.time": 4 * 3600 + 0.25})
    assert s.clock.time == 14400.25 and s.start_seconds == 14400.25
    assert Settings().override({"clock.time": "04:00:00.25"}).start_seconds == 14400.25
    assert Settings() == Settings().override({"clock.time": "12:00"})
    for bad in (86400.0, -1.0, float("nan"), "25:00"):
        with pytest.raises(Exception, match="local time"):
            Settings().override({"clock.time": bad})
