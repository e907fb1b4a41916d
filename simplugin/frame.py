"""Pure per-frame lighting inputs: (airport, UTC time, weather) -> :class:`LightingInputs`.

No GL here: the renderer turns a :class:`LightingInputs` into uniforms, and the
tests feed the same object to the numpy oracle (:mod:`simplugin.lighting`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from datetime import date, datetime, timezone
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .ambient import SKY_NIGHT_FLOOR, AmbientProvider, AmbientTable, moon_transmission
from .lighting import day_weight_at, sample_ambient
from .moon import frame_moon
from .scene.model import Airport
from .sky import default_dome, weather_dome
from .state import WEATHERS, Weather, texture_row, typical_weather
from .sun import keyframes_at, keyframes_on, sun_light, sun_state
from .timeofday import local_seconds, to_utc
from .weather import WeatherFader, fog_extinction

__all__ = ["FrameComposer", "LightingInputs", "local_seconds", "to_utc", "weather_exposure"]


@dataclass
class LightingInputs:
    """Everything the scene and sky programs need for one frame (colours linear)."""

    t_local_s: float  # local seconds of day (the ambient texture's and the keyframes' axis)
    keyframes: tuple[float, float, float, float]  # t2, t4, t6, t7, unwrapped
    sun_dir: np.ndarray  # (3,) unit vector towards the sun, world axes
    ipd: np.ndarray  # (3,) direct sun for the diffuse term
    ips: np.ndarray  # (3,) direct sun for the specular term
    weather: tuple[int, int, float] = (0, 0, 0.0)  # ambient row a, row b, cross-fade
    fog_beta: float = 0.0  # 1/m, Koschmieder 3.912 / visibility
    fog_colour: np.ndarray = field(default_factory=lambda: np.zeros(3))
    zenith: np.ndarray = field(default_factory=lambda: np.zeros(3))
    horizon: np.ndarray = field(default_factory=lambda: np.zeros(3))
    ground: np.ndarray = field(default_factory=lambda: np.zeros(3))
    sun_colour: np.ndarray = field(default_factory=lambda: np.zeros(3))
    utc: datetime | None = None
    sun_elevation_deg: float = 0.0
    ambient_gain: float = 1.0  # weather exposure: scales the ambient texture's Ipa in the shader
    # the ambient table these inputs sampled (an AmbientTable, or rows): the renderer uploads
    # it when it is not the one it holds (a new date's re-bake), so one call renders a frame
    ambient: Any = None
    # The sky per view direction: (NE, NG, 3) linear dome table (simplugin.sky.weather_dome);
    # None: the plain zenith/horizon gradient (simplugin.sky.gradient_dome).
    sky: np.ndarray | None = None
    fog_top_m: float = 1000.0  # top of the haze layer (simplugin.weather.FOG_LAYER_TOP_M)
    moon_dir: np.ndarray = field(default_factory=lambda: np.array([0.0, -1.0, 0.0]))
    moon_colour: np.ndarray = field(default_factory=lambda: np.zeros(3))  # disc, linear
    moon_phase: float = 0.0  # illuminated fraction
    moon_ambient: np.ndarray = field(default_factory=lambda: np.zeros(3))  # on albedo at night


def _mix_rows(table: np.ndarray, t: float, weather: tuple[int, int, float]) -> np.ndarray:
    a, b, k = weather
    if k <= 0.0 or a == b:  # no cross-fade under way: the one row (exactly the same value)
        return sample_ambient(table, t, a)
    return sample_ambient(table, t, a) * (1 - k) + sample_ambient(table, t, b) * k


# Weather exposure: a camera (or an eye) under an overcast sky opens up. Without it a
# physically dimmer overcast noon (about 1/7 of the clear light) reads as dusk on a
# monitor. The gain is sqrt(L_clear / L_weather) of the light on a horizontal surface at
# the same time, between 1 and MAX_EXPOSURE: the weather stays visibly dimmer, it is
# never brighter than clear, and at night (where all rows meet the same floor) it is 1,
# so the night texture's lights are untouched.
MAX_EXPOSURE = 2.5
_LUMA = np.array([0.2126, 0.7152, 0.0722])


def _faded_sun(
    elevation_deg: float, weather: Weather, row_a: int, row_b: int, k: float, visibility: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    def light(row: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        w = (
            weather
            if row == texture_row(weather.condition)
            else typical_weather(WEATHERS[row], visibility)
        )
        return sun_light(elevation_deg, w)

    ipd_a, ips_a = light(row_a)
    if k <= 0.0 or row_b == row_a:
        return ipd_a, ips_a
    ipd_b, ips_b = light(row_b)
    return ipd_a * (1 - k) + ipd_b * k, ips_a * (1 - k) + ips_b * k


def weather_exposure(
    rows: NDArray[Any],
    t: float,
    wsel: tuple[int, int, float],
    elevation_deg: float,
    ipd: ArrayLike,
    ambient_now: NDArray[np.float64] | None = None,
) -> float:
    """The exposure gain for the current weather mix (1.0 in clear weather and at night);
    ``ambient_now``: ``_mix_rows(rows, t, wsel)``, if the caller has it."""
    up = max(math.sin(math.radians(elevation_deg)), 0.0)
    clear_ipd, _ = sun_light(elevation_deg, Weather("clear"))
    now = _mix_rows(rows, t, wsel) if ambient_now is None else ambient_now
    clear = now if wsel[0] == 0 and (wsel[2] <= 0.0 or wsel[1] == 0) else sample_ambient(rows, t, 0)
    l_clear = float(_LUMA @ clear) + float(_LUMA @ clear_ipd) * up
    l_now = float(_LUMA @ now) + float(_LUMA @ np.asarray(ipd)) * up
    if l_now <= 0.0:
        return 1.0
    return float(np.clip(np.sqrt(l_clear / l_now), 1.0, MAX_EXPOSURE))


class FrameComposer:
    """Composes :class:`LightingInputs` for an airport from the sun, the keyframes
    and the ambient table, with the weather cross-fade. Cheap enough to call every
    frame (keyframes are cached per local date; the ambient provider never blocks).
    """

    def __init__(
        self,
        airport: Airport,
        ambient: AmbientTable | None = None,
        keyframes: str | dict[str, str] = "sun",
        fade_s: float = 10.0,
        exposure: bool = True,
    ):
        self.airport = airport
        self.exposure = exposure
        self.keyframe_mode = keyframes
        # An explicit table is used as it is, for every date; otherwise the provider
        # derives the table for the airport and each local date (in the background
        # after the first; see simplugin.ambient.AmbientProvider).
        self._fixed = ambient
        self._provider = None if ambient is not None else AmbientProvider(airport)
        self._current = ambient
        self._fader = WeatherFader(fade_s=fade_s)
        self._weather: Weather | None = None

    @property
    def ambient(self) -> AmbientTable | None:
        """The ambient table in use now (may change after a date change re-bake)."""
        if self._current is None:
            self.table_for(datetime.now(timezone.utc).date())
        return self._current

    def table_for(self, local_date: date) -> AmbientTable:
        if self._provider is not None:
            self._current = self._provider.table_for(local_date)
        assert self._current is not None  # a fixed table, or the provider's
        return self._current

    def keyframes(self, utc: datetime) -> tuple[float, float, float, float]:
        """t2, t4, t6, t7 in effect at ``utc`` (yesterday's while a dusk that ends after
        local midnight still runs; memoised per date in :mod:`simplugin.sun`)."""
        k = keyframes_at(utc, self.airport, self.keyframe_mode)
        return (k.t2, k.t4, k.t6, k.t7)

    def _keyframes_on(self, t: float, local_date: date) -> tuple[float, float, float, float]:
        k = keyframes_on(t, local_date, self.airport, self.keyframe_mode)
        return (k.t2, k.t4, k.t6, k.t7)

    def inputs(self, utc: datetime, weather: Weather, wall: float = 0.0) -> LightingInputs:
        if weather != self._weather:
            self._fader.set(weather, wall)
            self._weather = weather
        row_a, row_b, k, visibility = self._fader.state(wall)
        t, local_date = local_seconds(utc, self.airport.timezone)
        table = self.table_for(local_date)
        sun = sun_state(utc, self.airport)
        wsel = (row_a, row_b, float(k))
        # The direct sun fades with the ambient rows (no pop at a weather change).
        ipd, ips = _faded_sun(sun.elevation_deg, weather, row_a, row_b, float(k), visibility)
        ambient_now = _mix_rows(table.rows, t, wsel)
        gain = (
            weather_exposure(table.rows, t, wsel, sun.elevation_deg, ipd, ambient_now)
            if self.exposure
            else 1.0
        )
        zenith = _mix_rows(table.sky[0], t, wsel)
        horizon = _mix_rows(table.sky[1], t, wsel)
        sky = self._sky(table, t, sun.elevation_deg, wsel, gain)
        keys = self._keyframes_on(t, local_date)  # local time once per frame (issue 14)
        moon_dir, moon_colour, moon_phase, moon_amb = self._moon(utc, sun.direction, t, keys, wsel)
        return LightingInputs(
            t_local_s=t,
            keyframes=keys,
            sun_dir=np.asarray(sun.direction, dtype=np.float64),
            ipd=np.asarray(ipd, dtype=np.float64) * gain,
            ips=np.asarray(ips, dtype=np.float64) * gain,
            weather=wsel,
            ambient_gain=gain,
            fog_beta=float(fog_extinction(visibility)),
            fog_colour=(horizon * 0.5 + ambient_now * 0.5) * gain,
            zenith=zenith * gain,
            horizon=horizon * gain,
            ground=ambient_now * 0.25 * gain,
            sun_colour=np.asarray(ipd, dtype=np.float64)
            if sun.elevation_deg > -1.0
            else np.zeros(3),
            utc=utc,
            sun_elevation_deg=float(sun.elevation_deg),
            ambient=table,
            sky=sky,
            moon_dir=moon_dir,
            moon_colour=moon_colour * gain,
            moon_phase=moon_phase,
            moon_ambient=moon_amb * gain,
        )

    def _moon(
        self,
        utc: datetime,
        sun_dir: NDArray[Any],
        t: float,
        keys: tuple[float, float, float, float],
        wsel: tuple[int, int, float],
    ) -> Any:
        a, b, k = wsel
        open_sky = (texture_row("clear"), texture_row("fog"))  # clouds hide it, haze dims it
        clear = (1.0 - k) * (a in open_sky) + k * (b in open_sky)
        trans = moon_transmission()
        w = day_weight_at(t, keys)
        return frame_moon(
            utc, self.airport.lat, self.airport.lon, sun_dir, w, clear,
            trans[a] * (1.0 - k) + trans[b] * k,
        )  # fmt: skip

    _sky_key: tuple[Any, ...] | None = None
    _sky_val: NDArray[Any]

    def _sky(
        self,
        table: AmbientTable,
        t: float,
        sun_el: float,
        wsel: tuple[int, int, float],
        gain: float,
    ) -> NDArray[Any]:
        """The frame's sky table (simplugin.sky.weather_dome), remade only when its inputs
        change by more than they can show (0.01 deg of sun, 1e-4 of gain or mix)."""

        key = (
            id(table),
            round(sun_el, 2),
            int(t // 30),
            *wsel[:2],
            round(wsel[2], 4),
            round(gain, 4),
        )
        if getattr(self, "_sky_key", None) == key:
            return self._sky_val
        zen = sample_ambient(table.sky[0], t, slice(None))  # every weather's row at once
        dome = default_dome().at(sun_el)
        # the table's clear zenith over the dome's: the night floor and the moonlit sky
        floor = np.maximum(zen[0] - dome[-1, 0], SKY_NIGHT_FLOOR).astype(np.float32)
        clear = dome + floor
        self._sky_key, self._sky_val = key, weather_dome(clear, zen, wsel, gain)
        return self._sky_val
