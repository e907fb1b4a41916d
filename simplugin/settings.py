"""Typed settings for the rig process, the demo and an embedding host, with TOML loading.

One :class:`Settings` object holds everything a run needs, in sections that are also the
tables of the TOML file (``--config rig.toml``; ``docs/rig.example.toml`` is a commented
example with every key)::

    [source]    url, dbc, ids, node_id, host_node, status_rate_hz
    [airport]   icao, name, lat, lon, elevation_m, timezone     (default: the scene's own)
    [scene]     path, camera, keyframes, ambient
    [clock]     date, time, rate, weather                       (where a run with no host starts)
                rate_source, slew_limit_s, slew_limit_real_s, slew_rate, holdover_s,
                rate_window_s, rate_jitter_s, latency_s, step_s, weather_timeout_s
    [display]   mode, size, vsync, title
    [budget]    fps, policy, min_scale, strict_consecutive, warmup_frames, pace
    [report]    json, csv, plot
    [channel]   heading_deg, pitch_deg, hfov_deg, vfov_deg, frustum_deg     (multi-channel rigs)

Every field has a documented default (:func:`describe` lists them). Loading is strict: an
unknown table or key, or a value of the wrong type or out of range, raises
:class:`~simplugin.errors.ConfigError` naming the file, the table and the key (and a close
match for a misspelt key). Input files named in a settings file (``source.dbc``,
``scene.path``, ``scene.ambient``) are relative to the file's folder; outputs (``[report]``)
to the working directory. Command-line flags override the file through
:meth:`Settings.override`, which validates the same way.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import re
import sys
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from datetime import date
from pathlib import Path
from typing import Any

from bus_adapters.values import ROLES

from .errors import ConfigError
from .state import WEATHERS
from .timeofday import check_seconds, parse_hhmm

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

POLICIES = ("report", "adapt", "strict")
DISPLAY_MODES = ("auto", "window", "offscreen")
KEYFRAME_KEYS = ("t2", "t4", "t6", "t7")

# ----------------------------------------------------------------------------- checkers
# Each takes the raw value (from TOML or a flag) and returns the typed value, or raises
# ValueError with a short reason; the loader adds file, table and key.


def _bool(v: Any) -> bool:
    if isinstance(v, bool):
        return v
    raise ValueError("must be true or false")


def _int(lo: int | None = None, hi: int | None = None) -> Callable[[Any], int]:
    def check(v: Any) -> int:
        if isinstance(v, bool) or not isinstance(v, int):
            raise ValueError("must be an integer")
        if (lo is not None and v < lo) or (hi is not None and v > hi):
            raise ValueError(f"must be {_range_text(lo, hi)}")
        return int(v)

    return check


def _float(
    lo: float | None = None, hi: float | None = None, *, lo_open: bool = False
) -> Callable[[Any], float]:
    def check(v: Any) -> float:
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise ValueError("must be a number")
        x = float(v)
        if not math.isfinite(x):
            raise ValueError("must be a finite number")
        if lo is not None and (x < lo or (lo_open and x == lo)):
            raise ValueError(f"must be {'>' if lo_open else '>='} {lo:g}")
        if hi is not None and x > hi:
            raise ValueError(f"must be <= {hi:g}")
        return x

    return check


def _range_text(lo, hi) -> str:
    if lo is not None and hi is not None:
        return f"{lo} to {hi}"
    return f">= {lo}" if lo is not None else f"<= {hi}"


def _str(v: Any) -> str:
    if not isinstance(v, str):
        raise ValueError("must be a string")
    return v


def _opt_str(v: Any) -> str | None:
    if v is None:
        return None
    s = _str(v)
    return s or None


def _choice(*choices: str) -> Callable[[Any], str]:
    def check(v: Any) -> str:
        if not isinstance(v, str) or v not in choices:
            raise ValueError(f"must be one of {', '.join(choices)}")
        return v

    return check


def _opt(check: Callable[[Any], Any]) -> Callable[[Any], Any]:
    def wrapped(v: Any) -> Any:
        if v is None or v == "":
            return None
        return check(v)

    return wrapped


def _url(v: Any) -> str:
    s = _str(v).strip()
    if not s:
        raise ValueError('must not be empty (use "none" for no host)')
    return s


def _size(v: Any) -> tuple[int, int]:
    if isinstance(v, str):
        m = re.match(r"^\s*(\d+)\s*[xX]\s*(\d+)\s*$", v)
        if not m:
            raise ValueError('must be "WIDTHxHEIGHT", e.g. "1280x720"')
        w, h = int(m.group(1)), int(m.group(2))
    elif isinstance(v, (list, tuple)) and len(v) == 2 and all(type(x) is int for x in v):
        w, h = int(v[0]), int(v[1])
    else:
        raise ValueError('must be "WIDTHxHEIGHT" or [width, height]')
    if not (1 <= w <= 8192 and 1 <= h <= 8192):
        raise ValueError("each side must be 1 to 8192 pixels")
    return (w, h)


_TIME_MSG = 'must be a local time "HH:MM" or "HH:MM:SS" (00:00 to 23:59:59)'


def _floats(n: int, lo: float, hi: float) -> Callable[[Any], tuple]:
    def check(v: Any) -> tuple:
        if not isinstance(v, (list, tuple)) or len(v) != n:
            raise ValueError(f"must be a list of {n} numbers")
        return tuple(_float(lo, hi)(x) for x in v)

    return check


def _hhmm_text(v: Any) -> str:
    """A local "HH:MM[:SS]" kept as text (the keyframe tables)."""
    s = _str(v).strip()
    try:
        parse_hhmm(s)
    except ValueError:
        raise ValueError(_TIME_MSG) from None
    return s


def _clock_time(v: Any) -> float:
    """A local time of day as seconds: "HH:MM[:SS]" text, or a number of seconds (a flag)."""
    if isinstance(v, int | float) and not isinstance(v, bool):
        try:
            return check_seconds(v)
        except ValueError:
            raise ValueError(f"{_TIME_MSG}, or seconds 0 to 86400") from None
    return parse_hhmm(_hhmm_text(v))


MAX_SETTINGS_BYTES = 1024 * 1024


def _date(v: Any) -> date | None:
    if v is None or v == "":
        return None
    if isinstance(v, date):
        return _supported_date(v)
    if isinstance(v, str):
        try:
            return _supported_date(date.fromisoformat(v.strip()))
        except ValueError as exc:
            if "supported" in str(exc):
                raise
    raise ValueError('must be a date "YYYY-MM-DD" (or a TOML date)')


def _supported_date(d: date) -> date:
    from bus_adapters.updates import MAX_DATE, MIN_DATE

    if not MIN_DATE <= d <= MAX_DATE:
        raise ValueError(f"{d} is outside the supported dates {MIN_DATE} to {MAX_DATE}")
    return d


def _timezone(v: Any) -> str | None:
    if v is None or v == "":
        return None
    s = _str(v)
    from zoneinfo import ZoneInfo, ZoneInfoNotFoundError

    try:
        ZoneInfo(s)
    except (ZoneInfoNotFoundError, ValueError, OSError):  # "Europe" is a folder: OSError
        raise ValueError(f"unknown time zone {s!r} (an IANA name such as Europe/Vienna)") from None
    return s


def _keyframes(v: Any) -> str | dict[str, str]:
    if isinstance(v, str):
        if v not in ("sun", "paper"):
            raise ValueError('must be "sun", "paper" or a table of t2, t4, t6, t7 times')
        return v
    if isinstance(v, Mapping):
        keys = set(v)
        if keys != set(KEYFRAME_KEYS):
            missing = sorted(set(KEYFRAME_KEYS) - keys)
            extra = sorted(keys - set(KEYFRAME_KEYS))
            raise ValueError(
                "a keyframe table needs exactly t2, t4, t6, t7"
                + (f"; missing {', '.join(missing)}" if missing else "")
                + (f"; unknown {', '.join(extra)}" if extra else "")
            )
        out = {k: _hhmm_text(v[k]) for k in KEYFRAME_KEYS}
        secs = [parse_hhmm(out[k]) for k in KEYFRAME_KEYS]
        if not secs[0] <= secs[1] <= secs[2] <= secs[3]:
            raise ValueError("keyframes must be in order t2 <= t4 <= t6 <= t7")
        return out
    raise ValueError('must be "sun", "paper" or a table of t2, t4, t6, t7 times')


def _ids(v: Any) -> dict[str, int]:
    if not isinstance(v, Mapping):
        raise ValueError("must be a table of role = CAN identifier")
    out = {}
    for role, ident in v.items():
        if role not in ROLES:
            raise ValueError(f"unknown role {role!r}; roles: {', '.join(ROLES)}")
        if isinstance(ident, bool) or not isinstance(ident, int) or not 0 <= ident <= 0x1FFFFFFF:
            raise ValueError(f"identifier for {role!r} must be an integer 0 to 0x1FFFFFFF")
        out[str(role)] = int(ident)
    return out


def _path(v: Any) -> str | None:
    return _opt_str(v)


# ----------------------------------------------------------------------------- sections


def _f(default: Any, check: Callable[[Any], Any], doc: str, *, factory: bool = False) -> Any:
    """A settings field: its default, the checker for raw values, and its documentation."""
    meta = {"check": check, "doc": doc}
    if factory:
        return field(default_factory=default, metadata=meta)
    return field(default=default, metadata=meta)


@dataclass(frozen=True)
class SourceSettings:
    """Where the host's time and weather come from, and the status sent back."""

    url: str = _f(
        "none",
        _url,
        'time source URL: "none" (free-running clock), a CAN or serial URL, a replay file',
    )
    dbc: str | None = _f(
        None, _path, "CAN profile as a DBC file (default: the shipped CANaerospace one)"
    )
    ids: dict = _f(
        dict, _ids, "CAN identifier per role, overriding the DBC, e.g. {utc = 1300}", factory=True
    )
    node_id: int = _f(0, _int(0, 255), "CANaerospace node id this image generator sends as")
    host_node: int | None = _f(
        None, _opt(_int(0, 255)), "accept host frames only from this node id (default: any)"
    )
    status_rate_hz: float = _f(
        1.0,
        _float(0.0, 100.0),
        "status messages (frame counter, budget) to the host per second; 0 = none",
    )


@dataclass(frozen=True)
class AirportSettings:
    """Where the airport is (for the sun) and its clock; unset fields come from the scene."""

    icao: str | None = _f(None, _opt_str, "ICAO code (default: the scene's)")
    name: str | None = _f(None, _opt_str, "airport name (default: the scene's)")
    lat: float | None = _f(
        None, _opt(_float(-90.0, 90.0)), "latitude, degrees north (default: the scene's)"
    )
    lon: float | None = _f(
        None, _opt(_float(-180.0, 180.0)), "longitude, degrees east (default: the scene's)"
    )
    elevation_m: float | None = _f(
        None, _opt(_float(-500.0, 9000.0)), "elevation, metres (default: the scene's)"
    )
    timezone: str | None = _f(
        None, _timezone, "IANA time zone of local times (default: the scene's)"
    )


@dataclass(frozen=True)
class SceneSettings:
    path: str | None = _f(
        None,
        _path,
        'glTF/.glb scene; "test" = the built-in test scene (default: the committed airport)',
    )
    camera: str | None = _f(None, _opt_str, "camera name (default: the scene's first)")
    keyframes: Any = _f(
        "sun",
        _keyframes,
        'Eq. 6 keyframes: "sun" (from the sun for the place and date), "paper" (the paper\'s '
        "clock times) or a table {t2, t4, t6, t7} of local HH:MM times",
    )
    ambient: str | None = _f(None, _path, "ambient texture PNG (default: the committed bake)")
    eyepoint: str = _f(
        "fixed",
        _choice("fixed", "host", "host+offset"),
        "fixed (the camera above), host (the host's position and attitude: NMEA RMC/GGA/HDT, "
        "CANaerospace 311/312/321/1036-1038), host+offset (plus eyepoint_offset_m)",
    )
    eyepoint_offset_m: tuple = _f(
        (0.0, 0.0, 0.0),
        _floats(3, -10000.0, 10000.0),
        "host+offset: [forward, right, up] metres in the aircraft's body axes",
    )


@dataclass(frozen=True)
class ClockSettings:
    """Where the simulation clock starts when no host sets it (it free-runs from here)."""

    date: Any = _f(None, _date, "local start date YYYY-MM-DD (default: simplugin.sun.DEFAULT_DATE)")
    time: float = _f(43200.0, _clock_time, "local start time HH:MM[:SS] (kept as seconds of day)")
    rate: float = _f(
        1.0, _float(0.0, 100000.0), "simulated seconds per real second until a host sets it"
    )
    weather: str = _f(
        "clear", _choice(*WEATHERS), f"weather until a host sets it: {', '.join(WEATHERS)}"
    )
    rate_source: str = _f(
        "auto",
        _choice("auto", "host", "estimate"),
        "auto (the host's rate once it sends one, else estimated from its time messages), "
        "host (never estimate), estimate (ignore the host's rate messages)",
    )
    slew_limit_s: float = _f(
        2.0, _float(0.0, 3600.0), "largest disagreement with the host slewed (simulated s)"
    )
    slew_limit_real_s: float = _f(
        0.1, _float(0.0, 10.0), "... or what the rate makes of this much transport jitter (real s)"
    )
    slew_rate: float = _f(
        0.1, _float(0.0, 1.0, lo_open=True), "slewing speed, as a share of the time rate"
    )
    holdover_s: float = _f(
        3.0, _float(0.0, 3600.0, lo_open=True), "real seconds without a time message: holdover"
    )
    rate_window_s: float = _f(
        10.0,
        _float(0.0, 3600.0, lo_open=True),
        "real seconds of time messages the rate is estimated from",
    )
    rate_jitter_s: float = _f(
        0.1, _float(0.0, 10.0), "real-time uncertainty of a message's arrival (rate estimate)"
    )
    latency_s: float = _f(0.0, _float(0.0, 10.0), "fixed link latency to compensate (real seconds)")
    step_s: float = _f(
        60.0, _float(0.0, 1e6, lo_open=True), "a disagreement larger than this is a time step"
    )
    weather_timeout_s: float = _f(
        0.0,
        _float(0.0, 86400.0),
        "real seconds without a weather message after which the weather returns to "
        "[clock] weather (flagged as timed out); 0 = keep the last weather",
    )


@dataclass(frozen=True)
class ChannelSettings:
    """This process's channel of a multi-channel rig (one projector of a tower's view)."""

    heading_deg: float = _f(0.0, _float(-360.0, 360.0), "view heading offset, clockwise")
    pitch_deg: float = _f(0.0, _float(-90.0, 90.0), "view pitch offset, up positive")
    hfov_deg: float | None = _f(
        None,
        _opt(_float(0.0, 179.0, lo_open=True)),
        "horizontal field of view (default: from vfov)",
    )
    vfov_deg: float | None = _f(
        None,
        _opt(_float(0.0, 179.0, lo_open=True)),
        "vertical field of view (default: the camera's)",
    )
    frustum_deg: tuple | None = _f(
        None,
        _opt(_floats(4, -89.9, 89.9)),
        "off-axis frustum [left, right, bottom, top] edge angles (overrides the fovs)",
    )


@dataclass(frozen=True)
class DisplaySettings:
    mode: str = _f(
        "auto", _choice(*DISPLAY_MODES), "auto (window if there is a display), window, offscreen"
    )
    size: tuple = _f((1280, 720), _size, 'output size "WIDTHxHEIGHT"')
    vsync: bool = _f(False, _bool, "wait for vertical sync (off: the pacer holds the rate)")
    title: str = _f("simplugin", _str, "window title")


@dataclass(frozen=True)
class BudgetSettings:
    fps: float = _f(100.0, _float(1.0, 1000.0), "target frame rate; the budget is 1000/fps ms")
    policy: str = _f(
        "report", _choice(*POLICIES), "report (count, log), adapt (render scale), strict (raise)"
    )
    min_scale: float = _f(0.5, _float(0.05, 1.0), "adapt: lowest render scale")
    strict_consecutive: int = _f(
        5, _int(1, 100000), "strict: consecutive overruns that stop the run"
    )
    warmup_frames: int = _f(3, _int(0, 10000), "first frames kept out of the statistics")
    pace: bool = _f(True, _bool, "sleep to each frame's deadline (false: free-running)")


@dataclass(frozen=True)
class ReportSettings:
    json: str | None = _f(None, _path, "write the budget report (JSON) here at the end")
    csv: str | None = _f(None, _path, "write the per-frame log (CSV) here at the end")
    plot: str | None = _f(None, _path, "write the frame-time plot (PNG) here at the end")


SECTIONS: dict[str, type] = {
    "source": SourceSettings,
    "airport": AirportSettings,
    "scene": SceneSettings,
    "clock": ClockSettings,
    "display": DisplaySettings,
    "budget": BudgetSettings,
    "report": ReportSettings,
    "channel": ChannelSettings,
}


@dataclass(frozen=True)
class Settings:
    source: SourceSettings = field(default_factory=SourceSettings)
    airport: AirportSettings = field(default_factory=AirportSettings)
    scene: SceneSettings = field(default_factory=SceneSettings)
    clock: ClockSettings = field(default_factory=ClockSettings)
    display: DisplaySettings = field(default_factory=DisplaySettings)
    budget: BudgetSettings = field(default_factory=BudgetSettings)
    report: ReportSettings = field(default_factory=ReportSettings)
    channel: ChannelSettings = field(default_factory=ChannelSettings)
    origin: str = field(default="<defaults>", compare=False)

    # ---- building

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any], origin: str = "<mapping>") -> Settings:
        """Settings from nested tables (as TOML gives them); strict about keys and values."""
        if not isinstance(data, Mapping):
            raise ConfigError(f"{origin}: settings must be a table")
        sections = {}
        for name, table in data.items():
            if name not in SECTIONS:
                raise ConfigError(f"{origin}: unknown table [{name}]{_hint(name, SECTIONS)}")
            if not isinstance(table, Mapping):
                raise ConfigError(f"{origin}: [{name}] must be a table, not {type(table).__name__}")
            sections[name] = _build_section(name, table, origin)
        return cls(**sections, origin=origin)

    @classmethod
    def load(cls, path: str | Path) -> Settings:
        """Settings from a TOML file."""
        path = Path(path)
        data = _read_toml(path)
        s = cls.from_mapping(data, origin=str(path))
        return s._resolve_inputs(path.parent)

    def _resolve_inputs(self, folder: Path) -> Settings:
        """Input files named relative to a settings file are relative to its folder."""

        def rel(p: str | None) -> str | None:
            if p is None or p == "test" or Path(p).is_absolute():
                return p
            return str(folder / p)

        return dataclasses.replace(
            self,
            source=dataclasses.replace(self.source, dbc=rel(self.source.dbc)),
            scene=dataclasses.replace(
                self.scene, path=rel(self.scene.path), ambient=rel(self.scene.ambient)
            ),
        )

    def override(self, values: Mapping[str, Any], origin: str = "command line") -> Settings:
        """A copy with ``{"section.key": value}`` replaced; ``None`` values are skipped (a flag
        that was not given). Values are checked like the file's."""
        changes: dict[str, dict[str, Any]] = {}
        for dotted, value in values.items():
            if value is None:
                continue
            section, _, key = dotted.partition(".")
            if section not in SECTIONS or not key:
                raise ConfigError(f"{origin}: unknown setting {dotted!r}")
            changes.setdefault(section, {})[key] = value
        if not changes:
            return self
        new = {}
        for section, kv in changes.items():
            current = getattr(self, section)
            merged = {f.name: getattr(current, f.name) for f in dataclasses.fields(current)}
            for key, value in kv.items():
                if key not in merged:
                    raise ConfigError(
                        f"{origin}: unknown setting {section}.{key}{_hint(key, merged)}"
                    )
                merged[key] = _check(section, key, value, origin)
            new[section] = type(current)(**merged)
        return dataclasses.replace(self, **new)

    # ---- reading

    def to_dict(self) -> dict[str, dict[str, Any]]:
        out = {}
        for name in SECTIONS:
            sec = getattr(self, name)
            out[name] = {f.name: getattr(sec, f.name) for f in dataclasses.fields(sec)}
        return out

    def airport_for(self, scene_airport: Any) -> Any:
        """The scene's :class:`~simplugin.scene.model.Airport` with the [airport] overrides."""
        changes = {
            f.name: getattr(self.airport, f.name)
            for f in dataclasses.fields(self.airport)
            if getattr(self.airport, f.name) is not None
        }
        if ("lat" in changes or "lon" in changes) and "timezone" not in changes:
            from .timezones import timezone_at  # the moved place's own clock

            changes["timezone"] = timezone_at(
                changes.get("lat", scene_airport.lat), changes.get("lon", scene_airport.lon)
            )
        return dataclasses.replace(scene_airport, **changes) if changes else scene_airport

    @property
    def start_seconds(self) -> float:
        """The clock's local start time in seconds of day."""
        return float(self.clock.time)


def _build_section(name: str, table: Mapping[str, Any], origin: str) -> Any:
    cls = SECTIONS[name]
    known = {f.name for f in dataclasses.fields(cls)}
    kwargs = {}
    for key, value in table.items():
        if key not in known:
            raise ConfigError(f"{origin}: unknown key [{name}] {key}{_hint(key, known)}")
        kwargs[key] = _check(name, key, value, origin)
    return cls(**kwargs)


def _check(section: str, key: str, value: Any, origin: str) -> Any:
    f = next(f for f in dataclasses.fields(SECTIONS[section]) if f.name == key)
    try:
        return f.metadata["check"](value)
    except ValueError as exc:
        raise ConfigError(f"{origin}: [{section}] {key} = {value!r}: {exc}") from None


def _hint(word: str, candidates) -> str:
    close = difflib.get_close_matches(word, list(candidates), n=1)
    return f" (did you mean {close[0]!r}?)" if close else f" (known: {', '.join(candidates)})"


def describe() -> list[tuple[str, Any, str]]:
    """``(section.key, default, doc)`` for every setting (the documented defaults)."""
    rows = []
    for name, cls in SECTIONS.items():
        for f in dataclasses.fields(cls):
            if f.default is not dataclasses.MISSING:
                default = f.default
            else:
                default = f.default_factory()  # type: ignore[operator]  # field(default_factory=)
            rows.append((f"{name}.{f.name}", default, f.metadata["doc"]))
    return rows


def _read_toml(path: Path) -> dict[str, Any]:
    """A settings file's TOML: a regular file of at most MAX_SETTINGS_BYTES, UTF-8."""
    try:
        if path.exists() and not path.is_file():  # a device or FIFO could be endless
            raise ConfigError(f"settings file {path} is not a regular file")
        with path.open("rb") as fh:
            raw = fh.read(MAX_SETTINGS_BYTES + 1)
    except OSError as exc:
        raise ConfigError(f"cannot read settings file {path}: {exc.strerror or exc}") from exc
    if len(raw) > MAX_SETTINGS_BYTES:
        raise ConfigError(f"settings file {path} is over {MAX_SETTINGS_BYTES} bytes")
    try:
        return tomllib.loads(raw.decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{path}: not UTF-8 text: {exc}") from exc
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: not valid TOML: {exc}") from exc
    except RecursionError:
        raise ConfigError(f"{path}: not valid TOML: nested too deeply") from None


def load_settings(
    path: str | Path | None,
    overrides: Mapping[str, Any] | None = None,
    command_defaults: Mapping[str, Any] | None = None,
) -> Settings:
    """Defaults, then a command's own defaults, then the TOML file (if any), then the
    overrides (flags). ``command_defaults`` ("section.key": value) apply only where the
    file does not set the key: e.g. the demo's adapt policy, which a rig file can change."""
    s = Settings.load(path) if path else Settings()
    if command_defaults:
        data = _read_toml(Path(path)) if path else {}
        unset = {
            k: v
            for k, v in command_defaults.items()
            if k.split(".", 1)[1] not in data.get(k.split(".", 1)[0], {})
        }
        s = s.override(unset)
    return s.override(overrides or {}) if overrides else s
