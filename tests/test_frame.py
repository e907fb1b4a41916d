"""FrameComposer: pure per-frame lighting inputs (no GL)."""

from __future__ import annotations

from datetime import date, timedelta

import numpy as np
import pytest

from simplugin.frame import FrameComposer, local_seconds, to_utc
from simplugin.lighting import ambient_at, day_weight
from simplugin.scene.model import Airport
from simplugin.state import Weather
from simplugin.sun import DEFAULT_DATE

LOWW = Airport()
BIKF = Airport(
    name="Keflavik",
    icao="BIKF",
    lat=63.985,
    lon=-22.6056,
    elevation_m=52,
    timezone="Atlantic/Reykjavik",
)


def _w(composer, utc):
    li = composer.inputs(utc, Weather(), wall=0.0)
    return float(day_weight(li.t_local_s, *li.keyframes))


def test_paper_times_at_the_default_airport_and_date():
    c = FrameComposer(LOWW)
    w = {
        t: _w(c, to_utc(DEFAULT_DATE, h * 3600, LOWW.timezone))
        for t, h in [
            ("05:00", 5),
            ("06:20", 6 + 1 / 3),
            ("12:00", 12),
            ("19:30", 19.5),
            ("22:30", 22.5),
        ]
    }
    assert w["05:00"] == 0.0 and w["22:30"] == 0.0
    assert w["12:00"] == 1.0
    assert 0.0 < w["06:20"] < 1.0 and 0.0 < w["19:30"] < 1.0


@pytest.mark.parametrize(
    "airport, day",
    [(LOWW, date(2024, 6, 21)), (BIKF, date(2024, 6, 21)), (BIKF, date(2024, 12, 21))],
)
def test_blend_weight_continuous_across_local_midnight(airport, day):
    c = FrameComposer(airport)
    midnight = to_utc(day + timedelta(days=1), 0.0, airport.timezone)
    before = _w(c, midnight - timedelta(seconds=0.1))
    after = _w(c, midnight)
    assert abs(before - after) < 1e-3


def test_minute_steps_never_jump_over_a_day_at_keflavik_in_summer():
    """Sunset after midnight: the dusk ramp crosses 24:00 without a step."""
    c = FrameComposer(BIKF)
    start = to_utc(date(2024, 6, 20), 12 * 3600.0, BIKF.timezone)
    ws = np.array([_w(c, start + timedelta(minutes=m)) for m in range(0, 36 * 60, 1)])
    steps = np.abs(np.diff(ws))
    assert steps.max() < 0.05  # the ramps are at least 20 minutes long: no jumps


def test_local_seconds_and_to_utc_round_trip():
    utc = to_utc(date(2024, 3, 31), 3 * 3600 + 30 * 60, "Europe/Vienna")  # after the DST switch
    t, d = local_seconds(utc, "Europe/Vienna")
    assert d == date(2024, 3, 31) and t == pytest.approx(3.5 * 3600)
    with pytest.raises(ValueError):
        to_utc(date(2024, 1, 1), 86400.0, "UTC")


def test_weather_exposure_lifts_dim_weather_by_day_only():
    from simplugin.frame import MAX_EXPOSURE
    from simplugin.state import typical_weather

    c = FrameComposer(LOWW, fade_s=0.0)
    noon = to_utc(DEFAULT_DATE, 12 * 3600.0, LOWW.timezone)
    night = to_utc(DEFAULT_DATE, 1 * 3600.0, LOWW.timezone)
    gain = {
        w: c.inputs(noon, typical_weather(w)).ambient_gain for w in ("clear", "overcast", "rain")
    }
    assert gain["clear"] == 1.0
    assert 1.0 < gain["overcast"] <= gain["rain"] <= MAX_EXPOSURE
    for w in ("clear", "overcast", "rain", "snow", "fog"):
        assert c.inputs(night, typical_weather(w)).ambient_gain == pytest.approx(1.0, abs=1e-6)
    # The weather stays dimmer than clear after the exposure: total light ordered.
    li_c = c.inputs(noon, typical_weather("clear"))
    li_r = c.inputs(noon, typical_weather("rain"))

    # (issue 17: this was `a or b` with b asserted above, so it could not fail)
    def total_light(li):  # ambient (with the exposure gain) + direct sun on a level surface
        ipa = ambient_at(c.ambient.rows, li.t_local_s, *li.weather, gain=li.ambient_gain)
        up = max(np.sin(np.radians(li.sun_elevation_deg)), 0.0)
        return float(np.sum(ipa) + np.sum(li.ipd) * up)

    assert li_r.ambient_gain > 1.0
    assert li_r.ipd.sum() < li_c.ipd.sum()
    assert total_light(li_r) < total_light(li_c)


def test_direct_sun_fades_with_the_weather_rows():
    from simplugin.state import typical_weather

    c = FrameComposer(LOWW, fade_s=10.0)
    noon = to_utc(DEFAULT_DATE, 12 * 3600.0, LOWW.timezone)
    a = c.inputs(noon, typical_weather("clear"), wall=0.0).ipd
    mid = c.inputs(noon, typical_weather("rain"), wall=100.0)
    half = c.inputs(noon, typical_weather("rain"), wall=105.0)
    end = c.inputs(noon, typical_weather("rain"), wall=111.0)
    assert mid.weather[2] == pytest.approx(0.0, abs=1e-9)
    assert 0.0 < half.weather[2] < 1.0
    s = [
        x.sum()
        for x in (
            a,
            mid.ipd / mid.ambient_gain,
            half.ipd / half.ambient_gain,
            end.ipd / end.ambient_gain,
        )
    ]
    assert s[0] >= s[2] >= s[3]  # the sun dims gradually, not at once
    assert s[2] > s[3]
