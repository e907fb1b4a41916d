"""The weather the rig is showing, where it came from and how old it is (pure, no I/O).

:class:`WeatherTracker` applies the host's :class:`~bus_adapters.updates.WeatherUpdate`
fields over the configured default ([clock] weather) and remembers when the last one came.
With ``timeout_s > 0``, once no weather message has come for that many real seconds the
weather returns to the configured default and the reading says so (``source="timed_out"``),
so a rig whose host died does not show the last fog for ever. The extra fields a host sends
(air temperature, pressure, humidity, wind) are kept for the HUD, the report and the monitor;
they time out with the rest.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from .state import Weather

EXTRA_FIELDS = ("temperature_c", "pressure_hpa", "humidity_pct", "wind_speed_ms", "wind_from_deg")
SOURCES = ("configured", "host", "timed_out", "local")


@dataclass(frozen=True)
class WeatherReading:
    weather: Weather
    source: str  # "configured" (no host weather yet), "host", "timed_out", "local" (keys)
    age_s: float | None  # real seconds since the last weather message (None: never)
    extra: dict = field(default_factory=dict)  # temperature_c, pressure_hpa, ... as received
    updates: int = 0  # weather messages applied

    @property
    def timed_out(self) -> bool:
        return self.source == "timed_out"

    def as_dict(self) -> dict:
        w = self.weather
        return {
            "condition": w.condition,
            "intensity": w.intensity,
            "visibility_m": w.visibility_m,
            "cloud_cover": w.cloud_cover,
            "source": self.source,
            "age_s": None if self.age_s is None else round(self.age_s, 3),
            "timed_out": self.timed_out,
            "updates": self.updates,
            **self.extra,
        }

    def text(self) -> str:
        """One line for the HUD and the monitor."""
        w = self.weather
        parts = [
            f"weather {w.condition}",
            f"intensity {w.intensity:.0%}",
            f"visibility {w.visibility_m:,.0f} m",
            f"cloud {w.cloud_cover:.0%}",
        ]
        if "temperature_c" in self.extra:
            parts.append(f"{self.extra['temperature_c']:.1f} C")
        if "pressure_hpa" in self.extra:
            parts.append(f"{self.extra['pressure_hpa']:.1f} hPa")
        age = "" if self.age_s is None else f" {self.age_s:.1f} s ago"
        parts.append(f"[{self.source}{age}]")
        return "  ".join(parts)


class WeatherTracker:
    """See the module docstring. ``apply(update, wall)`` per weather update, ``now(wall)``
    once per frame."""

    def __init__(self, default: Weather, timeout_s: float = 0.0):
        if not (math.isfinite(timeout_s) and timeout_s >= 0.0):
            raise ValueError(f"weather timeout must be >= 0, not {timeout_s!r}")
        self.default = default
        self.timeout_s = float(timeout_s)
        self.weather = default
        self.source = "configured"
        self.extra: dict = {}
        self.last_wall: float | None = None
        self.updates = 0
        self.timeouts = 0

    def apply(self, update, wall: float, source: str = "host") -> Weather:
        if self.source == "timed_out":
            self.weather = self.default
        self.weather = update.apply_to(self.weather)
        for name in EXTRA_FIELDS:
            value = getattr(update, name, None)
            if value is not None:
                self.extra[name] = value
        self.source = source
        self.last_wall = wall
        self.updates += 1
        return self.weather

    def set(self, weather: Weather, wall: float, source: str = "local") -> None:
        """The weather set directly (an embedding host, the demo keys)."""
        self.weather, self.source, self.last_wall = weather, source, wall

    def now(self, wall: float) -> WeatherReading:
        age = None if self.last_wall is None else max(0.0, wall - self.last_wall)
        if (
            self.timeout_s > 0.0
            and age is not None
            and age > self.timeout_s
            and self.source == "host"
        ):
            self.weather, self.source, self.extra = self.default, "timed_out", {}
            self.timeouts += 1
        return WeatherReading(self.weather, self.source, age, dict(self.extra), self.updates)
