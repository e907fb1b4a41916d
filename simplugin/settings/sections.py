"""The settings' sections (the TOML file's tables), each field with its default, checker and
documentation."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from ..state import WEATHERS
from .checks import (
    DISPLAY_MODES,
    POLICIES,
    _bool,
    _choice,
    _clock_time,
    _date,
    _float,
    _floats,
    _ids,
    _int,
    _keyframes,
    _opt,
    _opt_str,
    _path,
    _size,
    _str,
    _timezone,
    _url,
)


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
    ids: dict[str, int] = _f(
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
    eyepoint_offset_m: tuple[float, float, float] = _f(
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
    frustum_deg: tuple[float, float, float, float] | None = _f(
        None,
        _opt(_floats(4, -89.9, 89.9)),
        "off-axis frustum [left, right, bottom, top] edge angles (overrides the fovs)",
    )


@dataclass(frozen=True)
class DisplaySettings:
    mode: str = _f(
        "auto", _choice(*DISPLAY_MODES), "auto (window if there is a display), window, offscreen"
    )
    size: tuple[int, int] = _f((1280, 720), _size, 'output size "WIDTHxHEIGHT"')
    vsync: bool = _f(False, _bool, "wait for vertical sync (off: the pacer holds the rate)")
    title: str = _f("simplugin", _str, "window title")
    frames_in_flight: int = _f(
        2,
        _int(1, 3),
        "offscreen: 2 lets the rasterizer finish each frame while the next is drawn (one "
        "frame more latency; simplugin.render.glsync), 3 two frames more, 1 waits for every "
        "frame",
    )
    static_layer: bool = _f(
        True,
        _bool,
        "a still view draws the airport and the sky once and copies them into the frames "
        "after, drawing only the traffic (simplugin.render.staticlayer); false draws all of "
        "every frame",
    )


@dataclass(frozen=True)
class BudgetSettings:
    fps: float = _f(100.0, _float(1.0, 1000.0), "target frame rate; the budget is 1000/fps ms")
    policy: str = _f(
        "report", _choice(*POLICIES), "report (count, log), adapt (render scale), strict (raise)"
    )
    min_scale: float = _f(0.5, _float(0.05, 1.0), "adapt: lowest render scale")
    floor_scale: float = _f(
        0.25,
        _float(0.05, 1.0),
        "adapt: last resort, after the detail levels: the render scale goes on down to this "
        "(at or above min_scale: never below min_scale)",
    )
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
