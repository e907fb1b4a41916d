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
    [display]   mode, size, vsync, title, frames_in_flight, static_layer
    [budget]    fps, policy, min_scale, floor_scale, strict_consecutive, warmup_frames, pace
    [report]    json, csv, plot
    [channel]   heading_deg, pitch_deg, hfov_deg, vfov_deg, frustum_deg     (multi-channel rigs)

Every field has a documented default (:func:`describe` lists them). Loading is strict: an
unknown table or key, or a value of the wrong type or out of range, raises
:class:`~simplugin.errors.ConfigError` naming the file, the table and the key (and a close
match for a misspelt key). Input files named in a settings file (``source.dbc``,
``scene.path``, ``scene.ambient``) are relative to the file's folder; outputs (``[report]``)
to the working directory. Command-line flags override the file through
:meth:`Settings.override`, which validates the same way.

The package: ``checks`` (the value checkers), ``sections`` (one frozen dataclass per table);
here :class:`Settings`, the TOML loading and :func:`describe`.
"""

from __future__ import annotations

import dataclasses
import difflib
import sys
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..errors import ConfigError
from .sections import (
    SECTIONS,
    AirportSettings,
    BudgetSettings,
    ChannelSettings,
    ClockSettings,
    DisplaySettings,
    ReportSettings,
    SceneSettings,
    SourceSettings,
)

__all__ = [
    "MAX_SETTINGS_BYTES",
    "SECTIONS",
    "AirportSettings",
    "BudgetSettings",
    "ChannelSettings",
    "ClockSettings",
    "DisplaySettings",
    "ReportSettings",
    "SceneSettings",
    "Settings",
    "SourceSettings",
    "describe",
    "load_settings",
]

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

MAX_SETTINGS_BYTES = 1024 * 1024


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
            from ..timezones import timezone_at  # the moved place's own clock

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


def _hint(word: str, candidates: Iterable[str]) -> str:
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
        data: dict[str, Any] = tomllib.loads(raw.decode("utf-8"))
        return data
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
