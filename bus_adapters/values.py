"""The bottom of the import graph: plain values the bus delivers and the renderer consumes.

Nothing here imports from ``simplugin`` or from the rest of ``bus_adapters``; both packages
import these (docs/architecture.md, tests/test_architecture.py). The weather *names* live
here; their codes on the wire are :mod:`bus_adapters.codes` (the bus's own table) and their
rows in the ambient texture are :data:`simplugin.state.WEATHERS` (the renderer's): neither
order depends on the other.
"""

from __future__ import annotations

from dataclasses import dataclass

SECONDS_PER_DAY = 86400.0
MIN_VISIBILITY_M = 1.0  # the densest fog drawn; 0 m (a host's "below minimum") becomes this

# the weather conditions a host can name (a set in spirit: no code or row order here)
CONDITIONS = ("clear", "overcast", "rain", "snow", "fog")

# the messages a host and the IG exchange, by role (the CANaerospace profile maps each to an
# identifier and a DBC message; the settings' [source] ids are keyed by these names)
HOST_TO_IG = (
    "utc",
    "date",
    "time_of_day",
    "time_rate",
    "weather",
    "visibility",
    "air_temperature",
    "static_pressure",
    "wind_speed",
    "wind_direction",
    "body_pitch",
    "body_roll",
    "heading",
    "latitude",
    "longitude",
    "altitude",
)
IG_TO_HOST = ("frame_counter", "frame_budget")
ROLES = HOST_TO_IG + IG_TO_HOST


@dataclass(frozen=True)
class Weather:
    condition: str = "clear"  # one of CONDITIONS
    intensity: float = 0.0  # 0..1 (precipitation / fog density)
    visibility_m: float = 30000.0
    cloud_cover: float = 0.0  # 0..1

    def __post_init__(self) -> None:
        if self.condition not in CONDITIONS:
            raise ValueError(f"unknown weather {self.condition!r}; one of {', '.join(CONDITIONS)}")


# Typical visibility for each condition when the host (or the command line) names only
# the condition: clear and overcast are well beyond the scene, rain and snow reduce it to
# a few kilometres, fog is below 1 km by definition (WMO: fog is visibility < 1000 m).
TYPICAL_VISIBILITY_M = {
    "clear": 30000.0,
    "overcast": 20000.0,
    "rain": 5000.0,
    "snow": 2000.0,
    "fog": 400.0,
}


def typical_weather(condition: str, visibility_m: float | None = None) -> Weather:
    """A :class:`Weather` for a condition, with its typical visibility unless given."""
    vis = (
        TYPICAL_VISIBILITY_M.get(condition, 30000.0)
        if visibility_m is None
        else float(visibility_m)
    )
    intensity = {"clear": 0.0, "overcast": 0.0}.get(condition, 0.6)
    cover = {"clear": 0.0}.get(condition, 1.0)
    return Weather(condition, intensity=intensity, visibility_m=vis, cloud_cover=cover)


# Clock options a source URL may carry (``serial:///dev/ttyUSB0?latency_s=0.2``): the source
# keeps them in ``clock_options`` and the run's clock takes them over [clock] (see
# simplugin.clock.SimClock for their meaning).
CLOCK_OPTIONS = frozenset(
    {
        "slew_limit_s",
        "slew_limit_real_s",
        "holdover_s",
        "slew_rate",
        "rate_source",
        "rate_window_s",
        "rate_jitter_s",
        "latency_s",
        "step_s",
        "weather_timeout_s",
    }
)
