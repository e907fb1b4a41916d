"""The simulation step, without GL: time source -> clock -> weather -> lighting inputs.

:class:`Simulation` is what both loops (the standalone :class:`~simplugin.frameloop.FrameLoop`
and the embedding :class:`~simplugin.plugin.SimPlugin`) call once per frame; ``step`` never
blocks. :class:`LocalControl` is the demo's keys acting on the local clock.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from datetime import datetime
from typing import Any, Protocol
from zoneinfo import ZoneInfo

from bus_adapters import open_source, source_class
from bus_adapters.updates import PositionUpdate, RateUpdate, TimeUpdate, WeatherUpdate

from .ambient import AmbientTable
from .clock import ClockReading, SimClock, in_order
from .eyepoint import EyepointTracker
from .frame import FrameComposer, LightingInputs
from .settings import Settings
from .state import WEATHERS, Weather, typical_weather
from .sun import DEFAULT_DATE
from .timeofday import parse_hhmm, to_utc
from .weather_track import WeatherReading, WeatherTracker

PAPER_TIMES = ("05:00", "06:20", "12:00", "19:30", "22:30")  # the paper's Fig. 4-8


def load_ambient(settings: Settings) -> AmbientTable | None:
    """The baked ambient table ``[scene] ambient`` names (None: baked at startup)."""
    if not settings.scene.ambient:
        return None
    return AmbientTable.load(settings.scene.ambient)


def start_utc(settings: Settings, airport: Any) -> datetime:
    """The clock's start: [clock] date and time, local to the airport."""
    day = settings.clock.date
    if day is None:
        day = DEFAULT_DATE
    return to_utc(day, settings.start_seconds, airport.timezone)


def open_time_source(settings: Settings, **extra: Any) -> Any:
    """Open ``settings.source.url``, passing the ``[source]`` settings the source's class
    declares (``SETTINGS_OPTIONS``: the CAN profile's for CAN buses and replays) and
    ``extra`` (``record=FILE``)."""
    from urllib.parse import parse_qsl

    from .errors import SourceError

    src = settings.source
    # what the URL's own query sets (node_id=7, status_interval_s=0.1) wins over [source]
    in_url = {k for k, _ in parse_qsl(src.url.partition("?")[2], keep_blank_values=True)}
    options: dict[str, Any] = {}
    if src.status_rate_hz > 0 and "status_interval_s" not in in_url:
        options["status_interval_s"] = 1.0 / src.status_rate_hz
    offered = {
        "node_id": src.node_id,
        "dbc": src.dbc or None,
        "host_node": src.host_node,
        "ids": dict(src.ids) if src.ids else None,
        # RMC's two-digit year: the century nearest the configured date (1975, not 2075)
        "year_ref": settings.clock.date.year if settings.clock.date is not None else None,
        # RMC/GGA/HDT: where the host's eyepoint is, when the camera follows it
        "position": True if settings.scene.eyepoint != "fixed" else None,
    }
    try:
        for name in getattr(source_class(src.url), "SETTINGS_OPTIONS", ()):
            if offered.get(name) is not None and name not in in_url:
                if name == "ids" and any(k.startswith("id_") for k in in_url):
                    continue
                options[name] = offered[name]
        return open_source(src.url, **options, **extra)
    except SourceError:
        raise
    except (ValueError, TypeError, LookupError, OSError, NotImplementedError) as exc:
        # a URL or option that makes no sense, or a port python-can/pyserial cannot open
        raise SourceError(f"time source {src.url!r}: {exc}") from exc


@dataclass
class Tick:
    """What the simulation gives one frame (pure values)."""

    reading: ClockReading
    weather: Weather
    inputs: LightingInputs
    updates: int  # updates drained this frame
    weather_info: WeatherReading | None = None  # source, age, timeout, extras


class Simulation:
    """Time source -> clock -> weather -> lighting inputs. No GL; ``step`` never blocks.

    ``inject(update)`` applies an update as if the host had sent it (the demo's keys when
    there is no host to ask).
    """

    def __init__(
        self,
        settings: Settings,
        airport: Any,
        source: Any = None,
        composer: FrameComposer | None = None,
        wall: float | None = None,
    ):
        self.settings = settings
        self.airport = airport
        self.source = source
        clock_opts = getattr(source, "clock_options", None) or {}
        self.clock = SimClock.from_settings(
            start_utc(settings, airport), settings.clock, clock_opts
        )
        self.weather = typical_weather(settings.clock.weather)
        self.weather_track = WeatherTracker(
            self.weather, clock_opts.get("weather_timeout_s", settings.clock.weather_timeout_s)
        )
        self.eyepoint = EyepointTracker(
            airport, settings.scene.eyepoint, settings.scene.eyepoint_offset_m
        )
        self.composer = composer or FrameComposer(
            airport, load_ambient(settings), keyframes=settings.scene.keyframes
        )
        self.updates_total = 0
        self._injected: list[Any] = []
        wall = time.perf_counter() if wall is None else wall
        reading = self.clock.now(wall)  # anchor the start
        # the first inputs: keyframes and the ambient table for the start date are derived
        # here, at setup, not in the first frame
        self.composer.inputs(reading.utc, self.weather, wall)

    def inject(self, update: Any) -> None:
        self._injected.append(update)

    def _apply(self, updates: list[Any], wall: float) -> None:
        # the clock's updates each at its reader thread's stamp, in that order (in_order)
        for at, u in in_order(updates, wall, self.clock.holdover_s):
            if isinstance(u, WeatherUpdate):
                self.weather = self.weather_track.apply(u, wall)
            elif isinstance(u, PositionUpdate):
                self.eyepoint.apply(u)
            else:
                self.clock.apply(u, at)

    def step(self, wall: float) -> Tick:
        updates = self.source.poll() if self.source is not None else []
        if self._injected:
            updates = updates + self._injected
            self._injected = []
        if updates:
            self._apply(updates, wall)
            self.updates_total += len(updates)
        if self.weather is not self.weather_track.weather:  # set directly (embedding host)
            self.weather_track.set(self.weather, wall)
        info = self.weather_track.now(wall)
        self.weather = info.weather  # the default again after a weather timeout
        reading = self.clock.now(wall)
        inputs = self.composer.inputs(reading.utc, self.weather, wall)
        return Tick(reading, self.weather, inputs, len(updates), info)

    def local_time(self, utc: datetime) -> datetime:
        return utc.astimezone(ZoneInfo(self.airport.timezone))


class _HasSimulation(Protocol):
    sim: Simulation


class LocalControl:
    """The demo's keys acting on the local clock (as if a host had sent the updates)."""

    RATES = (0.0, 1.0, 10.0, 60.0, 180.0, 360.0, 720.0, 1440.0, 3600.0)

    def __init__(self, loop: _HasSimulation):
        self.loop = loop
        self._rate_before_pause: float | None = None

    @property
    def sim(self) -> Simulation:
        return self.loop.sim

    def _rate(self) -> float:
        return float(self.sim.clock.rate)

    def set_rate(self, rate: float) -> None:
        self.sim.inject(RateUpdate(rate, received=time.perf_counter()))

    def toggle_pause(self) -> None:
        if self._rate() > 0:
            self._rate_before_pause = self._rate()
            self.set_rate(0.0)
        else:
            self.set_rate(self._rate_before_pause or 1.0)

    def faster(self) -> None:
        r = self._rate()
        self.set_rate(next((x for x in self.RATES if x > r), self.RATES[-1]))

    def slower(self) -> None:
        r = self._rate()
        self.set_rate(next((x for x in reversed(self.RATES) if 0 < x < r), self.RATES[1]))

    def jump_local(self, hhmm: str) -> None:
        reading = self.sim.clock.now(time.perf_counter())
        local_day = self.sim.local_time(reading.utc).date()
        utc = to_utc(local_day, parse_hhmm(hhmm), self.sim.airport.timezone)
        secs = utc.hour * 3600 + utc.minute * 60 + utc.second
        self.sim.inject(TimeUpdate(float(secs), date=utc.date(), received=time.perf_counter()))

    def cycle_weather(self) -> None:
        cur = self.sim.weather.condition
        nxt = WEATHERS[(WEATHERS.index(cur) + 1) % len(WEATHERS)]
        w = typical_weather(nxt)
        self.sim.inject(
            WeatherUpdate(
                condition=w.condition,
                intensity=w.intensity,
                visibility_m=w.visibility_m,
                cloud_cover=w.cloud_cover,
            )
        )
