"""The local clock from the coordinates: IANA zone (tzfpy, offline) + daylight saving
(zoneinfo); the longitude band only where no zone polygon covers the point."""

from __future__ import annotations

import datetime as dt

import pytest

from simplugin.timezones import nautical_zone, timezone_at, utc_offset_hours


@pytest.mark.parametrize(
    "lat, lon, zone, when, hours",
    [
        (48.1103, 16.5697, "Europe/Vienna", dt.datetime(2024, 7, 1, 12), 2.0),  # LOWW, CEST
        (48.1103, 16.5697, "Europe/Vienna", dt.datetime(2024, 12, 1, 12), 1.0),  # LOWW, CET
        (-33.9461, 151.1772, "Australia/Sydney", dt.datetime(2024, 12, 21, 0), 11.0),  # YSSY
        (-33.9461, 151.1772, "Australia/Sydney", dt.datetime(2024, 6, 21, 0), 10.0),
        (40.6413, -73.7781, "America/New_York", dt.datetime(2024, 7, 4, 12), -4.0),  # KJFK
        (69.6833, 18.9189, "Europe/Oslo", dt.datetime(2024, 12, 21, 12), 1.0),  # ENTC
        # the date line: Samoa (UTC+13) and American Samoa (UTC-11), 100 km apart
        (-13.8296, -171.9975, "Pacific/Apia", dt.datetime(2024, 1, 15, 0), 13.0),  # NSFA
        (-14.3310, -170.7105, "Pacific/Pago_Pago", dt.datetime(2024, 1, 15, 0), -11.0),  # NSTU
        # Kiritimati (UTC+14) east of the 180th meridian
        (1.9862, -157.3500, "Pacific/Kiritimati", dt.datetime(2024, 1, 15, 0), 14.0),
    ],
)
def test_zone_and_offset(lat, lon, zone, when, hours):
    assert timezone_at(lat, lon) == zone
    assert utc_offset_hours(zone, when) == hours


def test_open_sea_and_band():
    assert timezone_at(0.0, -160.0) == "Etc/GMT+11"  # no land: the nautical band
    assert nautical_zone(151.2) == "Etc/GMT-10"
    assert nautical_zone(-73.8) == "Etc/GMT+5"
    assert nautical_zone(0.0) == "UTC"
    with pytest.raises(ValueError):
        timezone_at(91.0, 0.0)


def test_default_zone_used_by_the_commands():
    from simplugin.commands.bake_ambient import default_tz

    assert default_tz(-33.9461, 151.1772) == "Australia/Sydney"
    assert default_tz(40.6413, -73.7781) == "America/New_York"


def test_scene_and_config_without_zone_get_the_place_zone():
    from simplugin.scene.gltf.build import _airport
    from simplugin.scene.model import Airport
    from simplugin.settings import Settings

    assert _airport({"lat": -33.9461, "lon": 151.1772}).timezone == "Australia/Sydney"
    assert _airport({"lat": -33.9, "lon": 151.2, "timezone": "UTC"}).timezone == "UTC"
    s = Settings.from_mapping({"airport": {"lat": 40.6413, "lon": -73.7781}})
    assert s.airport_for(Airport()).timezone == "America/New_York"
    s = Settings.from_mapping(
        {"airport": {"lat": 40.6413, "lon": -73.7781, "timezone": "Europe/Vienna"}}
    )
    assert s.airport_for(Airport()).timezone == "Europe/Vienna"  # an explicit zone wins
