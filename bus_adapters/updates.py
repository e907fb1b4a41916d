"""What a time source delivers: plain frozen values, decoded from a frame or a sentence.

Every update carries ``received``: the ``time.perf_counter()`` at which the reader thread
got the bytes (``None`` straight out of a pure decoder). :class:`simplugin.clock.SimClock`
uses it to extrapolate the host's time to the moment the render thread applies it, so the
queueing delay (up to a frame) does not show as clock error at a high time rate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from datetime import date as Date
from typing import Any

from .values import CONDITIONS, MIN_VISIBILITY_M, SECONDS_PER_DAY, Weather

# What the renderer can use (checked once, when a decoder builds its Decoded; see
# :func:`sanitize`). Dates: the sun model (NOAA, via astral) is documented for 1901-2099
# and the clock must stay inside datetime's range at any time rate; a date outside is
# rejected as ``out_of_range``. Visibility: a host reporting 0 m (dense fog below what it
# can measure) is clamped to MIN_VISIBILITY_M, the densest fog the renderer draws.
MIN_DATE = Date(1901, 1, 1)
MAX_DATE = Date(2099, 12, 31)


@dataclass(frozen=True, slots=True)
class TimeUpdate:
    """The host's UTC time of day, optionally with its date.

    ``seconds`` is seconds since 00:00 UTC (``0 <= seconds < 86400``); ``resolution_s`` the
    step of the encoding (1.0 for whole seconds such as CANaerospace 1200 or ``hhmmss``):
    the host's true time lies in ``[seconds, seconds + resolution_s)``.
    """

    seconds: float
    date: Date | None = None
    resolution_s: float = 0.0
    received: float | None = None

    def __post_init__(self) -> None:
        if not (math.isfinite(self.seconds) and 0.0 <= self.seconds < SECONDS_PER_DAY):
            raise ValueError(f"seconds of day out of range: {self.seconds!r}")
        if not (math.isfinite(self.resolution_s) and 0.0 <= self.resolution_s <= 60.0):
            raise ValueError(f"bad resolution_s {self.resolution_s!r}")

    @property
    def hms(self) -> tuple[int, int, float]:
        h, rem = divmod(self.seconds, 3600.0)
        m, s = divmod(rem, 60.0)
        return int(h), int(m), s


@dataclass(frozen=True, slots=True)
class DateUpdate:
    """The host's UTC date (CANaerospace 1206), without a time of day."""

    date: Date
    received: float | None = None


@dataclass(frozen=True, slots=True)
class RateUpdate:
    """Simulated seconds per real second; 0 = frozen (CIGI: ephemeris disabled)."""

    rate: float
    received: float | None = None

    def __post_init__(self) -> None:
        if not (math.isfinite(self.rate) and 0.0 <= self.rate <= MAX_RATE):
            raise ValueError(f"time rate out of range: {self.rate!r}")


MAX_RATE = 100000.0


@dataclass(frozen=True, slots=True)
class WeatherUpdate:
    """Weather fields; ``None`` = this message does not carry that field.

    ``condition``, ``intensity`` (0..1), ``visibility_m`` and ``cloud_cover`` (0..1) map onto
    :class:`simplugin.state.Weather` (see :meth:`apply_to`); the rest are extra:
    ``temperature_c`` (air, °C), ``pressure_hpa`` (static), ``humidity_pct``,
    ``wind_speed_ms`` and ``wind_from_deg`` (0..360, the direction the wind comes FROM, true).
    """

    condition: str | None = None
    intensity: float | None = None
    visibility_m: float | None = None
    cloud_cover: float | None = None
    temperature_c: float | None = None
    pressure_hpa: float | None = None
    humidity_pct: float | None = None
    wind_speed_ms: float | None = None
    wind_from_deg: float | None = None
    received: float | None = None

    def __post_init__(self) -> None:
        if self.condition is not None and self.condition not in CONDITIONS:
            raise ValueError(f"unknown weather {self.condition!r}")
        for name, lo, hi in _WEATHER_RANGES:
            value = getattr(self, name)
            if value is not None and not (math.isfinite(value) and lo <= value <= hi):
                raise ValueError(f"{name} out of range: {value!r}")

    def apply_to(self, weather: Weather) -> Weather:
        """``weather`` with the fields this update carries replaced."""
        changes = {
            name: getattr(self, name)
            for name in ("condition", "intensity", "visibility_m", "cloud_cover")
            if getattr(self, name) is not None
        }
        return replace(weather, **changes) if changes else weather

    def carried(self) -> dict[str, object]:
        """The fields this update carries (not ``None``), without ``received``."""
        return {
            f.name: getattr(self, f.name)
            for f in fields(self)
            if f.name != "received" and getattr(self, f.name) is not None
        }


_WEATHER_RANGES = (
    ("intensity", 0.0, 1.0),
    ("visibility_m", 0.0, 1.0e6),
    ("cloud_cover", 0.0, 1.0),
    ("temperature_c", -120.0, 80.0),
    ("pressure_hpa", 100.0, 1200.0),
    ("humidity_pct", 0.0, 100.0),
    ("wind_speed_ms", 0.0, 150.0),
    ("wind_from_deg", 0.0, 360.0),
)


@dataclass(frozen=True, slots=True)
class PositionUpdate:
    """Where the host's aircraft (the eyepoint) is; ``None`` = not carried by this message.

    ``lat``/``lon`` degrees (WGS84), ``alt_m`` metres above mean sea level, ``heading_deg``
    true (0 north, 90 east), ``pitch_deg`` nose up positive, ``roll_deg`` right wing down
    positive.
    """

    lat: float | None = None
    lon: float | None = None
    alt_m: float | None = None
    heading_deg: float | None = None
    pitch_deg: float | None = None
    roll_deg: float | None = None
    received: float | None = None

    def __post_init__(self) -> None:
        for name, lo, hi in _POSITION_RANGES:
            value = getattr(self, name)
            if value is not None and not (math.isfinite(value) and lo <= value <= hi):
                raise ValueError(f"{name} out of range: {value!r}")


_POSITION_RANGES = (
    ("lat", -90.0, 90.0),
    ("lon", -180.0, 180.0),
    ("alt_m", -1000.0, 100000.0),
    ("heading_deg", -360.0, 360.0),
    ("pitch_deg", -90.0, 90.0),
    ("roll_deg", -180.0, 180.0),
)


@dataclass(frozen=True, slots=True)
class HostStatus:
    """The image generator's status back to the host (CAN 210/211, NMEA ``$PSIMS``).

    ``mode`` as CIGI's IG mode: 0 standby, 1 operate, 2 debug.
    """

    frame: int
    fps: float
    p99_ms: float
    overruns_last_s: int
    render_scale: float
    mode: int = 1
    # the weather the IG shows (``$PSIMS`` carries them after the five fields above)
    weather: str | None = None
    visibility_m: float | None = None
    weather_source: str | None = None  # configured, host, timed_out, local
    weather_age_s: float | None = None
    detail_level: int = 0  # the adapt policy's detail level (0 = full; simplugin.render.detail)


@dataclass(frozen=True, slots=True)
class StatusReport:
    """What a host (the emulator, the monitor) decodes from an image generator's status.

    Fields the transport does not carry are ``None`` (CAN has no fps, ``$PSIMS`` no render
    scale; 210 and 211 arrive as separate frames).
    """

    frame: int | None = None
    fps: float | None = None
    p99_ms: float | None = None
    overruns_last_s: int | None = None
    render_scale: float | None = None
    mode: int | None = None
    weather: str | None = None
    visibility_m: float | None = None
    weather_source: str | None = None
    weather_age_s: float | None = None
    received: float | None = None
    detail_level: int | None = None


Update = TimeUpdate | DateUpdate | RateUpdate | WeatherUpdate | PositionUpdate | StatusReport


@dataclass(frozen=True, slots=True)
class Decoded:
    """The result of decoding one frame or sentence (a decoder never raises).

    Exactly one of: ``updates`` non-empty (accepted), ``reject`` (bad input, by reason) or
    ``ignored`` (well-formed but nothing this product uses, e.g. ``GSV``). ``key`` names
    the frame (CAN identifier or sentence type), ``sequence`` is the CANaerospace message
    code when there is one.
    """

    updates: tuple[Update, ...] = ()
    reject: str | None = None
    ignored: str | None = None
    key: int | str | None = None
    sequence: int | None = None
    # fields of this frame/sentence that were bad while the others were kept (or all were
    # bad and ``reject`` says so): ``"MDA.pressure_hpa:out_of_range"``
    field_rejects: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        # the decoder boundary: every decoder returns a Decoded, so every value a source,
        # the monitor or a replay sees has been through sanitize() exactly here
        if not self.updates:
            return
        out = []
        for update in self.updates:
            checked = sanitize(update)
            if isinstance(checked, str):
                object.__setattr__(self, "updates", ())
                object.__setattr__(self, "reject", checked)
                return
            out.append(checked)
        object.__setattr__(self, "updates", tuple(out))


def date_supported(day: Date | None) -> bool:
    """True if the clock and the sun model handle ``day`` (see :data:`MIN_DATE`)."""
    return day is None or MIN_DATE <= day <= MAX_DATE


def sanitize(update: Update) -> Update | str:
    """``update`` as the renderer can use it, or the reject reason (``"out_of_range"``).

    Dates outside ``MIN_DATE..MAX_DATE`` are rejected; a visibility below
    ``MIN_VISIBILITY_M`` is clamped to it. The dataclasses' own checks (seconds of day,
    rate, weather ranges, finite values) already ran when the update was built.
    """
    if isinstance(update, TimeUpdate | DateUpdate):
        return update if date_supported(update.date) else "out_of_range"
    if isinstance(update, WeatherUpdate):
        v = update.visibility_m
        if v is not None and v < MIN_VISIBILITY_M:
            return replace(update, visibility_m=MIN_VISIBILITY_M)
    return update


def rejected(reason: str, key: int | str | None = None) -> Decoded:
    return Decoded(reject=reason, key=key)


def weather_fields(key: str, **values: Any) -> tuple[WeatherUpdate | None, tuple[str, ...]]:
    """A :class:`WeatherUpdate` of the valid ``values`` (``None`` = not carried), and the
    rejects of the others by field (``"KEY.field:out_of_range"``): one bad field does not
    throw away the good ones."""
    ranges = {name: (lo, hi) for name, lo, hi in _WEATHER_RANGES}
    good: dict[str, Any] = {}
    bad: list[str] = []
    for name, value in values.items():
        if value is None:
            continue
        if name == "condition":
            ok = value in CONDITIONS
        elif isinstance(value, str):  # a reason from the parser: malformed, not_finite
            bad.append(f"{key}.{name}:{value}")
            continue
        else:
            lo, hi = ranges[name]
            ok = math.isfinite(value) and lo <= value <= hi
        if ok:
            good[name] = value
        else:
            bad.append(f"{key}.{name}:out_of_range")
    return (WeatherUpdate(**good) if good else None), tuple(bad)


def ignored(what: str, key: int | str | None = None) -> Decoded:
    return Decoded(ignored=what, key=key)
