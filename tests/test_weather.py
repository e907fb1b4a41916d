"""Weather cross-fade and Koschmieder fog."""

from __future__ import annotations

import math

import numpy as np
import pytest

from simplugin.state import WEATHERS, Weather
from simplugin.weather import WeatherFader, fog_colour, fog_extinction, fog_factor

# a distinct value per row, to follow what the screen shows through a fade
ROW_VALUE = np.array([1.0, 0.35, 0.12, 0.6, 0.8])


def shown(fader: WeatherFader, wall: float) -> float:
    a, b, mix, _ = fader.state(wall)
    return (1.0 - mix) * ROW_VALUE[a] + mix * ROW_VALUE[b]


def test_koschmieder():
    assert fog_extinction(1000.0) == pytest.approx(0.003912)
    assert fog_extinction(3.912) == pytest.approx(1.0)
    # the contrast threshold (2 %) is reached at the visibility
    assert fog_factor(250.0, 250.0) == pytest.approx(0.02, rel=1e-3)
    assert fog_factor(0.0, 100.0) == 1.0
    assert fog_extinction(0.0) == fog_extinction(0.5) == pytest.approx(3.912)  # the minimum
    for bad in (-5.0, float("nan")):
        with pytest.raises(ValueError):
            fog_extinction(bad)
    amb = np.array([0.2, 0.21, 0.22])
    assert np.allclose(fog_colour(amb), amb)


def test_fade_takes_the_configured_time():
    f = WeatherFader(fade_s=10.0)
    assert f.state(0.0) == (0, 0, 1.0, 30000.0)
    f.set(Weather("overcast", visibility_m=8000.0), wall=100.0)
    a, b, mix, vis = f.state(100.0)
    assert (a, b, mix) == (0, 1, 0.0) and vis == pytest.approx(30000.0)
    a, b, mix, vis = f.state(105.0)
    assert mix == pytest.approx(0.5)
    assert vis == pytest.approx(math.sqrt(30000.0 * 8000.0))  # geometric mid-point
    assert f.state(110.0) == (1, 1, 1.0, 8000.0)
    assert f.state(1e6) == (1, 1, 1.0, 8000.0)
    # a configurable time
    g = WeatherFader(fade_s=2.0)
    g.set(Weather("fog", visibility_m=300.0), 0.0)
    assert g.state(1.0)[2] == pytest.approx(0.5) and g.state(2.0)[:3] == (4, 4, 1.0)
    # zero: immediate
    h = WeatherFader(fade_s=0.0)
    h.set(Weather("rain"), 0.0)
    assert h.state(0.0)[:3] == (2, 2, 1.0)


def test_fade_is_smooth_at_both_ends():
    f = WeatherFader(fade_s=10.0)
    f.set(Weather("snow"), 0.0)
    mixes = np.array([f.state(t)[2] for t in np.arange(0.0, 10.001, 0.01)])
    assert np.all(np.diff(mixes) >= 0)
    assert mixes[1] - mixes[0] < 1e-4 and mixes[-1] - mixes[-2] < 1e-4  # eases in and out


def test_changes_mid_fade_never_pop():
    rng = np.random.default_rng(7)
    f = WeatherFader(fade_s=10.0)
    wall, prev = 0.0, shown(f, 0.0)
    max_step = 0.0
    for _ in range(400):
        if rng.random() < 0.08:
            cond = WEATHERS[int(rng.integers(0, len(WEATHERS)))]
            f.set(Weather(cond, visibility_m=float(rng.uniform(200, 30000))), wall)
        wall += 0.05
        now = shown(f, wall)
        max_step = max(max_step, abs(now - prev))
        prev = now
    # largest possible change per 50 ms step: smoothstep slope 1.5 / 10 s * largest row gap
    assert max_step <= 1.5 * 0.05 / 10.0 * (ROW_VALUE.max() - ROW_VALUE.min()) + 1e-9


def test_reversal_and_queue():
    f = WeatherFader(fade_s=10.0)
    f.set(Weather("overcast"), 0.0)
    before = shown(f, 3.0)
    f.set(Weather("clear"), 3.0)  # back: reverse from where it is
    assert shown(f, 3.0) == pytest.approx(before)
    assert f.state(6.0)[:3] == (0, 0, 1.0)  # the 3 s it had gone take 3 s to undo
    f.set(Weather("rain"), 10.0)
    f.set(Weather("snow"), 12.0)  # third row mid-fade: queued after the running fade
    a, b, _, _ = f.state(15.0)
    assert (a, b) == (0, 2)
    a, b, mix, _ = f.state(25.0)
    assert (a, b) == (2, 3) and mix == pytest.approx(0.5)
    assert f.state(30.0)[:3] == (3, 3, 1.0)


def test_bad_arguments():
    with pytest.raises(ValueError):
        WeatherFader(fade_s=-1.0)
    with pytest.raises(ValueError):
        WeatherFader().set(Weather("fog", visibility_m=-1.0), 0.0)
    # 0 m (a host's "below minimum") is the densest fog drawn, not an error (issue 16)
    f = WeatherFader(fade_s=0.0)
    f.set(Weather("fog", visibility_m=0.0), 0.0)
    assert f.state(1.0)[3] == 1.0
