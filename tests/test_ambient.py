"""Properties of the 24-hour ambient and sky textures (issue 3, "What must be shown")."""

from __future__ import annotations

import json
import threading
from concurrent.futures import ThreadPoolExecutor
from datetime import date, timedelta

import numpy as np
import pytest
from PIL import Image

from simplugin.ambient import (
    NIGHT_FLOOR,
    AmbientProvider,
    AmbientTable,
    bake,
    chroma,
    column_times,
    day_elevations,
)
from simplugin.ambient.rows import _to_u8
from simplugin.colour import linear_to_srgb
from simplugin.scene.model import Airport
from simplugin.sky import luminance
from simplugin.state import WEATHERS, Weather
from simplugin.sun import DEFAULT_DATE, keyframes_for, sun_light

CLEAR, OVERCAST, RAIN, SNOW, FOG = range(5)
NOON_CHROMA_MAX = 0.06  # (max - min) / max of the RGB of the clear ambient at 12:00


@pytest.fixture(scope="module")
def table() -> AmbientTable:
    return bake(Airport(), DEFAULT_DATE)


@pytest.fixture(scope="module")
def elev() -> np.ndarray:
    a = Airport()
    return day_elevations(a.lat, a.lon, a.timezone, DEFAULT_DATE, 1440)


def _col(h, m=0, n=1440):
    return int((h * 3600 + m * 60) / 86400 * n)


def test_shapes_and_order(table):
    assert table.rows.shape == (5, 1440, 3) and table.rows.dtype == np.float32
    assert table.sky.shape == (2, 5, 1440, 3) and table.sky.dtype == np.float32
    assert table.meta["weathers"] == list(WEATHERS)
    assert np.all(np.isfinite(table.rows)) and np.all(table.rows > 0)


def test_continuous_in_time(table):
    for w in range(5):
        lum = luminance(table.rows[w])
        span = lum.max() - lum.min()
        steps = np.abs(np.diff(np.append(lum, lum[0])))  # across midnight too
        assert steps.max() <= 0.01 * span, (WEATHERS[w], steps.max() / span)


def test_continuous_after_8bit_storage(tmp_path, table):
    table.save(tmp_path / "a.png", plot=False)
    back = AmbientTable.load(tmp_path / "a.png")
    for w in range(5):
        lum = luminance(back.rows[w])
        span = lum.max() - lum.min()
        lsb = luminance(np.full(3, 1.0)) * 2.3 / 255.0 * np.sqrt(lum.max())  # ~1 step, top
        assert np.abs(np.diff(lum)).max() <= 0.01 * span + lsb


def test_brighter_as_the_sun_rises(table, elev):
    # The sun's share of the rows (the moon's light, simplugin.moon, follows the moon, not
    # the sun: tests/test_moon.py); the moon only ever adds light.
    from simplugin.ambient import weather_light
    from simplugin.sky import default_lut

    sun_only = weather_light(default_lut(), elev)["ambient"]
    assert np.all(table.rows >= sun_only.astype(np.float32) - 1e-7)
    noon = int(np.argmax(elev))
    low = int(np.argmin(elev[:noon]))
    for w in range(5):
        lum = luminance(sun_only[w])
        assert np.all(np.diff(lum[low:noon]) >= -1e-7), WEATHERS[w]  # morning: up
        assert np.all(np.diff(lum[noon:]) <= 1e-7), WEATHERS[w]  # afternoon: down
    # and as a function of elevation: more light at a higher sun, any row
    order = np.argsort(elev)
    for w in range(5):
        lum = luminance(sun_only[w])[order]
        assert np.all(np.diff(lum) >= -1e-6)


def test_noon_near_white(table):
    assert chroma(table.rows[CLEAR, _col(12)]) < NOON_CHROMA_MAX
    for w in (OVERCAST, FOG):
        assert chroma(table.rows[w, _col(12)]) < 0.01  # neutral
    for w in (RAIN, SNOW):  # the slight cool tints stated in simplugin.ambient
        assert chroma(table.rows[w, _col(12)]) < 0.06


def test_dawn_red_dusk_yellow(table):
    # the paper's figure times, on DEFAULT_DATE at LOWW (in the blends, see test_sun)
    dawn = table.rows[CLEAR, _col(6, 20)]
    dusk = table.rows[CLEAR, _col(19, 30)]
    assert dawn[0] > dawn[2] and dawn[0] > 1.15 * dawn[1]  # reddish
    assert dusk[0] >= dusk[1] > dusk[2]  # yellowish
    # every minute of the two blends is warm (red above blue)
    k = keyframes_for(Airport(), DEFAULT_DATE)
    ts = column_times(1440)
    for lo, hi in ((k.t2, k.t4), (k.t6, k.t7)):
        sel = (ts >= lo) & (ts < hi)
        rgb = table.rows[CLEAR, sel]
        assert np.all(rgb[:, 0] > rgb[:, 2])


def _moon_up(d=DEFAULT_DATE) -> np.ndarray:
    from simplugin.ambient import column_unix_times
    from simplugin.moon import track_unix

    a = Airport()
    u = column_unix_times(a.timezone, d, 1440)
    return track_unix(u, a.lat, a.lon)["elevation_deg"] > -0.5


def test_night_is_the_stated_floor(table, elev):
    # the moonless night: on DEFAULT_DATE the last-quarter moon rises at about 02:40 and
    # adds its light (simplugin.moon; tests/test_moon.py)
    night = (elev < -18.0) & ~_moon_up()
    assert night.sum() > 100
    assert np.allclose(table.rows[:, night], NIGHT_FLOOR, rtol=1e-4, atol=0)
    assert luminance(NIGHT_FLOOR) == pytest.approx(0.002, rel=0.05)
    # 8-bit, as stored: exactly the floor's code
    assert np.all(_to_u8(table.rows[:, night]) == _to_u8(NIGHT_FLOOR))
    # and darker than any daylight by far
    assert luminance(table.rows[CLEAR, _col(12)]) > 50 * luminance(NIGHT_FLOOR)


def test_weather_rows_ordered(table):
    n = _col(12)
    amb = luminance(table.rows[:, n])
    e = 57.0  # noon elevation on DEFAULT_DATE at LOWW
    direct = {w: luminance(sun_light(e, Weather(c))[0]) * np.sin(np.radians(e))
              for w, c in enumerate(WEATHERS)}  # fmt: skip
    total = {w: amb[w] + direct[w] for w in range(5)}
    # stated order: ambient snow > overcast > rain; total light clear > overcast > rain;
    # snow brighter than overcast in total too
    assert amb[SNOW] > amb[OVERCAST] > amb[RAIN]
    assert total[CLEAR] > total[SNOW] > total[OVERCAST] > total[RAIN]
    assert total[CLEAR] > 3 * total[OVERCAST]
    # overcast neutral and dimmer, rain darker
    assert amb[RAIN] < 0.6 * amb[OVERCAST]


def test_fog_is_flat(table, elev):
    from simplugin.ambient import weather_light
    from simplugin.sky import default_lut

    # the fog's own light: grey at every hour (the sun's share; the moon's light takes the
    # night floor's colour, simplugin.ambient.add_moonlight)
    fog = weather_light(default_lut(), elev)["ambient"][FOG] - NIGHT_FLOOR
    day = luminance(fog) > 1e-6
    assert day.sum() > 600
    assert chroma(fog[day]).max() < 0.01
    assert np.allclose(table.sky[0, FOG], table.sky[1, FOG])  # zenith == horizon
    clear_zen, clear_hor = table.sky[0, CLEAR, _col(12)], table.sky[1, CLEAR, _col(12)]
    assert clear_zen[2] > clear_zen[0] and not np.allclose(clear_zen, clear_hor)
    # overcast sky: CIE overcast, zenith brighter than the horizon
    assert luminance(table.sky[0, OVERCAST, _col(12)]) > 2 * luminance(
        table.sky[1, OVERCAST, _col(12)]
    )


def test_save_load_round_trip(tmp_path, table):
    (tmp_path / "x").mkdir()  # outputs go into an existing folder (simplugin.outputs)
    paths = table.save(tmp_path / "x" / "amb.png")
    for key in ("ambient", "sky", "json", "plot"):
        assert paths[key].is_file()
    with Image.open(paths["ambient"]) as im:
        assert im.size == (1440, 5) and im.mode == "RGB"
    with Image.open(paths["sky"]) as im:
        assert im.size == (1440, 10)
    with Image.open(paths["plot"]) as im:
        assert im.size[0] > 500 and im.size[1] > 400
    meta = json.loads(paths["json"].read_text())
    assert meta["place"]["lat"] == pytest.approx(48.1103) and meta["date"] == "2024-05-01"
    assert meta["tz"] == "Europe/Vienna" and "model" in meta and "parameters" in meta
    back = AmbientTable.load(paths["ambient"])
    assert back.rows.shape == table.rows.shape and back.sky.shape == table.sky.shape
    assert np.all(np.abs(_to_u8(back.rows).astype(int) - _to_u8(table.rows)) == 0)
    # 8-bit sRGB quantisation: within half a code of the float value
    enc = lambda x: linear_to_srgb(np.asarray(x, np.float64))  # noqa: E731
    assert np.abs(enc(back.rows) - enc(table.rows)).max() <= 0.5 / 255 + 1e-6
    assert np.abs(enc(back.sky) - enc(np.clip(table.sky, 0, 1))).max() <= 0.5 / 255 + 1e-6


def test_committed_default_is_this_bake(table):
    d = AmbientTable.default()
    assert d.meta["date"] == DEFAULT_DATE.isoformat() and d.meta["tz"] == Airport().timezone
    assert np.abs(_to_u8(d.rows).astype(int) - _to_u8(table.rows)).max() <= 1
    assert np.abs(_to_u8(d.sky).astype(int) - _to_u8(table.sky)).max() <= 1


def test_sample_wraps_and_filters(table):
    a = table.sample(0.0, CLEAR)
    b = table.sample(86400.0 - 1e-6, CLEAR)
    assert np.allclose(a, b, atol=1e-6)
    mid = table.sample(column_times(1440)[100], CLEAR)
    assert np.allclose(mid, table.rows[CLEAR, 100])
    half = table.sample((column_times(1440)[100] + column_times(1440)[101]) / 2, CLEAR)
    assert np.allclose(half, (table.rows[CLEAR, 100] + table.rows[CLEAR, 101]) / 2)


def test_other_resolutions_and_bad_arguments():
    t = bake(Airport(), DEFAULT_DATE, minutes_per_texel=5)
    assert t.rows.shape == (5, 288, 3)
    with pytest.raises(ValueError):
        bake(Airport(), DEFAULT_DATE, minutes_per_texel=7)
    with pytest.raises(ValueError):
        AmbientTable(rows=np.zeros((4, 10, 3)), sky=np.zeros((2, 4, 10, 3)))


@pytest.mark.parametrize(
    "lat,lon,tz,day",
    [
        (78.2464, 15.4656, "Arctic/Longyearbyen", date(2024, 6, 21)),
        (78.2464, 15.4656, "Arctic/Longyearbyen", date(2024, 12, 21)),
        (-77.85, 166.67, "Antarctica/McMurdo", date(2024, 6, 21)),
        (-33.9399, 151.1753, "Australia/Sydney", date(2024, 12, 21)),
    ],
)
def test_polar_and_southern_bakes(lat, lon, tz, day):
    t = bake(Airport(lat=lat, lon=lon, timezone=tz), day, minutes_per_texel=10)
    lum = luminance(t.rows[CLEAR])
    assert np.all(np.isfinite(t.rows)) and np.all(np.isfinite(t.sky))
    if lat > 70 and day.month == 6:  # polar day: never night
        assert lum.min() > 20 * luminance(NIGHT_FLOOR)
    if (lat > 70 and day.month == 12) or (lat < -70 and day.month == 6):  # polar night
        # the sun's share stays under 3x the floor; on top, at most the moon's own gain
        # (2024-06-21/22 is a full moon: up to night_factor of its light at McMurdo)
        from simplugin.moon import night_factor

        moon_gain = float(night_factor(t.meta["moon"]["max_lux_clear"]))
        assert lum.max() < 3 * luminance(NIGHT_FLOOR) * moon_gain


def _call_with_deadline(fn, seconds: float = 10.0):
    """Run ``fn`` on a daemon thread; fail (not hang) if it has not returned in time."""
    out: dict = {}

    def target():
        out["value"] = fn()

    th = threading.Thread(target=target, daemon=True)
    th.start()
    th.join(seconds)
    assert not th.is_alive(), f"{fn} did not return within {seconds} s (deadlock?)"
    return out["value"]


class _FinishesFirst(ThreadPoolExecutor):
    """An executor whose ``submit`` returns only after the work is done: the worker
    always wins the race against whatever the caller does next with the future."""

    def submit(self, fn, /, *args, **kwargs):
        fut = super().submit(fn, *args, **kwargs)
        fut.result()
        return fut


def test_provider_does_not_deadlock_when_the_bake_finishes_first():
    # Issue 17: table_for registered a done-callback under its own lock; a bake that
    # finished before the registration ran the callback at once in the calling thread,
    # which then waited for the lock it held. The render loop froze at the date change.
    with AmbientProvider(Airport(), initial_date=DEFAULT_DATE) as prov:
        prov._pool.shutdown(wait=True)
        prov._pool = _FinishesFirst(max_workers=1)
        nxt = DEFAULT_DATE + timedelta(days=1)
        got = _call_with_deadline(lambda: prov.table_for(nxt))
        assert got.meta["date"] in (DEFAULT_DATE.isoformat(), nxt.isoformat())
        again = _call_with_deadline(lambda: prov.table_for(nxt))
        assert again.meta["date"] == nxt.isoformat()


def test_provider_never_blocks_after_the_first_table():
    ap = Airport()
    release = threading.Event()
    with AmbientProvider(ap, initial_date=DEFAULT_DATE) as prov:
        first = prov.table_for(DEFAULT_DATE)
        assert first.meta["date"] == DEFAULT_DATE.isoformat()
        real_bake = prov._bake

        def gated_bake(d):  # the worker cannot finish until the test says so
            assert release.wait(30.0)
            return real_bake(d)

        prov._bake = gated_bake
        nxt = DEFAULT_DATE + timedelta(days=1)
        # Not ready and the worker is held: table_for must still return, with the
        # nearest ready table. No wall-clock threshold: a blocking call would time out.
        got = _call_with_deadline(lambda: prov.table_for(nxt))
        assert got is first
        assert not prov.is_ready(nxt)
        release.set()
        ready = prov.wait(nxt, timeout=30.0)
        assert ready.meta["date"] == nxt.isoformat()
        assert prov.table_for(nxt) is ready
        # a day apart the tables are close but not equal (the sun moves)
        diff = np.abs(luminance(ready.rows[CLEAR]) - luminance(first.rows[CLEAR]))
        assert 0 < diff.max() < 0.02


def test_provider_logs_a_failed_bake_and_keeps_serving(caplog):
    with AmbientProvider(Airport(), initial_date=DEFAULT_DATE) as prov:
        first = prov.table_for(DEFAULT_DATE)

        def broken(d):
            raise RuntimeError("no sky today")

        prov._bake = broken
        nxt = DEFAULT_DATE + timedelta(days=3)
        assert prov.table_for(nxt) is first
        prov._pending[nxt].exception(timeout=30.0)
        with caplog.at_level("ERROR", logger="simplugin.ambient"):
            assert prov.table_for(nxt + timedelta(days=1)) is first
        assert "no sky today" in caplog.text
        assert not prov.is_ready(nxt)
