"""CANaerospace v1.7 profile: pure decoding and encoding of 8-byte frames, driven by a DBC.

A frame is ``node id, data type, service code, message code, data[4]`` (big-endian). The
profile (which identifier means what) comes from a DBC file read with cantools; the one
shipped here (``canaerospace.dbc``) holds the standard identifiers 1200, 1206, 324, 326,
333, 334 and the proposed user-defined 200-203 (host to IG) and 210-211 (IG to host).
Each DBC message names its *role* in the ``CANasRole`` attribute and the data-type byte a
frame must carry in ``CANasDataType``; a rig with its own DBC can use those attributes or
pass ``roles={"utc": "MyUtcMessage", ...}`` and ``data_types={...}``; ``ids={"utc": 1300}``
moves a role to another identifier without editing a DBC.

Nothing here touches a bus. :meth:`CanAerospaceProfile.decode` never raises: bad frames
come back as ``Decoded(reject=reason)``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from datetime import date as Date
from importlib import resources
from pathlib import Path
from typing import Any

import cantools
from cantools.database.errors import UnsupportedDatabaseFormatError

from .codes import WEATHER_BY_CODE
from .errors import ConfigError
from .updates import (
    MAX_RATE,
    DateUpdate,
    Decoded,
    HostStatus,
    PositionUpdate,
    RateUpdate,
    StatusReport,
    TimeUpdate,
    Update,
    WeatherUpdate,
    ignored,
    rejected,
    weather_fields,
)
from .values import HOST_TO_IG, IG_TO_HOST, ROLES

# data-type codes (CANaerospace v1.7 table)
NODATA, ERROR, FLOAT, LONG, ULONG, BLONG, SHORT, USHORT = 0, 1, 2, 3, 4, 5, 6, 7
CHAR4, UCHAR4 = 15, 16

HEADER_SIGNALS = ("node_id", "data_type", "service_code", "message_code")
# payload signals each role's message must have (beyond the header)
PAYLOAD_SIGNALS = {
    "utc": ("hours", "minutes", "seconds"),
    "date": ("day", "month", "century", "year"),
    "weather": ("condition", "intensity", "cloud_cover"),
    "frame_budget": ("mode", "overruns", "p99", "render_scale"),
}
DEFAULT_DATA_TYPES = {
    "utc": CHAR4,
    "date": CHAR4,
    "weather": UCHAR4,
    "frame_counter": ULONG,
    "frame_budget": UCHAR4,
}

DEFAULT_DBC = "canaerospace.dbc"
KELVIN = 273.15


def default_dbc_path() -> Path:
    return Path(str(resources.files("bus_adapters").joinpath(DEFAULT_DBC)))


# Keyword options that configure a CanAerospaceProfile from a URL or settings.
PROFILE_OPTIONS = ("dbc", "roles", "data_types", "node_id", "host_node", "geoid_m")


def _check_geoid(geoid_m: float) -> float:
    value = float(geoid_m)
    if not (math.isfinite(value) and -150.0 <= value <= 150.0):
        raise ValueError(f"geoid_m must be in [-150, 150] m, not {geoid_m!r}")
    return value


@dataclass(frozen=True)
class _Entry:
    role: str
    message: Any  # cantools Message
    data_type: int


class CanAerospaceProfile:
    """Which identifier carries what, and how to decode and encode it.

    ``dbc``: path of a DBC file (default: the one shipped). ``roles``: role -> DBC message
    name, overriding the ``CANasRole`` attributes. ``ids``: role -> identifier, overriding
    the DBC's. ``data_types``: role -> expected data-type byte. ``host_node``: accept
    host-to-IG frames only from this node id (``None``: any). ``node_id``: the node id this
    side puts in byte 0 of what it sends. ``geoid_m``: the geoid's height above the WGS84
    ellipsoid at the site (N, e.g. from EGM2008): CANaerospace 1038 is the aircraft's height
    above the *ellipsoid*, the scene's reference point is above mean sea level, so the
    eyepoint takes 1038 minus ``geoid_m`` (default 0: a host that sends MSL on 1038).
    """

    def __init__(
        self,
        dbc: str | Path | None = None,
        *,
        roles: Mapping[str, str] | None = None,
        ids: Mapping[str, int] | None = None,
        data_types: Mapping[str, int] | None = None,
        host_node: int | None = None,
        node_id: int = 0,
        geoid_m: float = 0.0,
    ):
        self.geoid_m = _check_geoid(geoid_m)
        path = Path(dbc) if dbc is not None else default_dbc_path()
        try:
            db: Any = cantools.database.load_file(str(path), database_format="dbc")
        except (OSError, ValueError, UnsupportedDatabaseFormatError) as exc:
            raise ConfigError(f"cannot read DBC {path}: {exc}") from exc
        self.dbc_path = path
        if not 0 <= node_id <= 255:
            raise ValueError(f"node_id must be 0..255, not {node_id}")
        if host_node is not None and not 0 <= host_node <= 255:
            raise ValueError(f"host_node must be 0..255, not {host_node}")
        self.node_id = node_id
        self.host_node = host_node
        by_role: dict[str, Any] = {}
        for message in db.messages:
            role = _attribute(message, "CANasRole")
            if role:
                by_role[str(role)] = message
        for role, name in (roles or {}).items():
            _check_role(role)
            try:
                by_role[role] = db.get_message_by_name(name)
            except KeyError as exc:
                raise ConfigError(f"DBC {path} has no message {name!r} (role {role})") from exc
        self._by_role: dict[str, _Entry] = {}
        self._by_id: dict[int, _Entry] = {}
        for role, message in by_role.items():
            _check_role(role)
            missing = [
                s
                for s in HEADER_SIGNALS + PAYLOAD_SIGNALS.get(role, ("value",))
                if s not in {sig.name for sig in message.signals}
            ]
            if missing:
                raise ConfigError(
                    f"DBC {path}: message {message.name} (role {role}) lacks signals {missing}"
                )
            dtype = (data_types or {}).get(role)
            if dtype is None:
                dtype = _attribute(message, "CANasDataType") or DEFAULT_DATA_TYPES.get(role, FLOAT)
            frame_id = (ids or {}).get(role, message.frame_id)
            if not 0 <= frame_id <= (0x1FFFFFFF if message.is_extended_frame else 0x7FF):
                raise ValueError(f"identifier {frame_id} out of range for role {role}")
            entry = _Entry(role, message, int(dtype))
            self._by_role[role] = entry
            if frame_id in self._by_id:
                raise ConfigError(
                    f"identifier {frame_id} used by roles {self._by_id[frame_id].role} and {role}"
                )
            self._by_id[frame_id] = entry
        self._id_of = {e.role: fid for fid, e in self._by_id.items()}
        for role in ("utc", "time_of_day"):
            if role in self._by_role:
                break
        else:
            raise ConfigError(f"DBC {path} has no time message (role utc or time_of_day)")

    # ---- introspection -------------------------------------------------------------

    def id_of(self, role: str) -> int:
        return self._id_of[role]

    @property
    def roles(self) -> dict[str, int]:
        """role -> identifier, as configured."""
        return dict(self._id_of)

    def message_name(self, role: str) -> str:
        return str(self._by_role[role].message.name)

    # ---- decoding ------------------------------------------------------------------

    def decode(
        self,
        arbitration_id: int,
        data: bytes,
        *,
        is_extended_id: bool = False,
        accept: str = "host",
    ) -> Decoded:
        """Decode one frame; never raises.

        ``accept="host"``: the image generator's view (host-to-IG roles are decoded,
        IG-to-host ones are rejected as ``wrong_direction``); ``accept="ig"``: the host's view.
        """
        try:
            return self._decode(arbitration_id, bytes(data), is_extended_id, accept)
        except Exception:  # a DBC a rig supplied can make cantools fail in ways we cannot list
            return rejected("decode_error", arbitration_id)

    def _decode(self, frame_id: int, data: bytes, extended: bool, accept: str) -> Decoded:
        entry = self._by_id.get(frame_id)
        if entry is None:
            return rejected("unknown_id", frame_id)
        if extended != bool(entry.message.is_extended_frame):
            return rejected("wrong_id_format", frame_id)
        wanted = HOST_TO_IG if accept == "host" else IG_TO_HOST
        if entry.role not in wanted:
            return rejected("wrong_direction", frame_id)
        if len(data) != 8:
            return rejected("wrong_length", frame_id)
        dtype = data[1]
        if dtype != entry.data_type:
            if dtype == NODATA:
                return ignored("no_data", frame_id)
            return rejected("wrong_data_type", frame_id)
        if data[2] != 0:
            return rejected("service_code", frame_id)
        if self.host_node is not None and accept == "host" and data[0] not in (0, self.host_node):
            return rejected("wrong_node", frame_id)
        sig = entry.message.decode(data, decode_choices=False, scaling=True)
        result = _ROLE_DECODERS[entry.role](sig)
        if isinstance(result, tuple):  # weather: (update of the valid fields, bad fields)
            update, bad = result
            bad = tuple(f"{frame_id}.{b}" for b in bad)
            if update is None:
                reason = bad[0].rpartition(":")[2] if bad else "no_data"
                return Decoded(reject=reason, key=frame_id, sequence=data[3], field_rejects=bad)
            return Decoded(updates=(update,), key=frame_id, sequence=data[3], field_rejects=bad)
        if isinstance(result, str):
            return Decoded(reject=result, key=frame_id, sequence=data[3])
        if entry.role == "altitude" and self.geoid_m and isinstance(result, PositionUpdate):
            assert result.alt_m is not None
            result = replace(result, alt_m=result.alt_m - self.geoid_m)  # ellipsoid -> MSL
        return Decoded(updates=(result,), key=frame_id, sequence=data[3])

    # ---- encoding ------------------------------------------------------------------

    def encode(self, role: str, message_code: int, **payload: Any) -> tuple[int, bytes]:
        """(identifier, 8 data bytes) for ``role`` with ``payload`` signals; raises ValueError."""
        entry = self._by_role.get(role)
        if entry is None:
            raise ValueError(f"profile has no role {role!r}")
        values = {
            "node_id": self.node_id,
            "data_type": entry.data_type,
            "service_code": 0,
            "message_code": message_code & 0xFF,
        }
        for sig in entry.message.signals:
            if sig.name not in values:
                values[sig.name] = payload.pop(sig.name, 0)
        if payload:
            raise ValueError(f"unknown signals for {role}: {sorted(payload)}")
        data = entry.message.encode(values, scaling=True, strict=False)
        return self._id_of[role], bytes(data)

    def encode_time(self, seconds: float, counters: dict[str, int]) -> list[tuple[int, bytes]]:
        """Frames for a time of day: 200 (fractional) and 1200 (whole seconds)."""
        out = []
        if "time_of_day" in self._by_role:
            out.append(self.encode("time_of_day", _next(counters, "time_of_day"), value=seconds))
        if "utc" in self._by_role:
            whole = int(seconds)
            h, rem = divmod(whole, 3600)
            m, s = divmod(rem, 60)
            out.append(self.encode("utc", _next(counters, "utc"), hours=h, minutes=m, seconds=s))
        return out

    def encode_date(self, day: Date, counters: dict[str, int]) -> tuple[int, bytes]:
        century, year = divmod(day.year, 100)
        return self.encode(
            "date",
            _next(counters, "date"),
            day=day.day,
            month=day.month,
            century=century,
            year=year,
        )

    def encode_status(
        self, status: HostStatus, counters: dict[str, int]
    ) -> list[tuple[int, bytes]]:
        out = []
        if "frame_counter" in self._by_role:
            out.append(
                self.encode(
                    "frame_counter", _next(counters, "frame_counter"), value=status.frame % 2**32
                )
            )
        if "frame_budget" in self._by_role:
            extra = {}
            if any(s.name == "detail_level" for s in self._by_role["frame_budget"].message.signals):
                extra["detail_level"] = min(max(int(status.detail_level), 0), 15)
            out.append(
                self.encode(
                    "frame_budget",
                    _next(counters, "frame_budget"),
                    mode=_sat(status.mode),
                    overruns=_sat(status.overruns_last_s),
                    p99=_sat(status.p99_ms * 10.0),
                    render_scale=_sat(status.render_scale * 100.0),
                    **extra,
                )
            )
        return out

    def has(self, role: str) -> bool:
        return role in self._by_role


def _next(counters: dict[str, int], role: str) -> int:
    code = counters.get(role, -1) + 1 & 0xFF
    counters[role] = code
    return code


def _sat(value: float) -> int:
    if not math.isfinite(value):
        return 255 if value > 0 else 0
    return max(0, min(255, int(round(value))))


def _attribute(message: Any, name: str) -> Any:
    attrs = getattr(getattr(message, "dbc", None), "attributes", None) or {}
    attr = attrs.get(name)
    return None if attr is None else attr.value


def _check_role(role: str) -> None:
    if role not in ROLES:
        raise ConfigError(f"unknown CANaerospace role {role!r}; one of {', '.join(ROLES)}")


# ---- role decoders: signal dict -> Update, or a reject reason ------------------------


def _finite(sig: Mapping[str, Any]) -> float | None:
    value = float(sig["value"])
    return value if math.isfinite(value) else None


def _utc(sig: Mapping[str, Any]) -> Update | str:
    h, m, s = int(sig["hours"]), int(sig["minutes"]), int(sig["seconds"])
    if h > 23 or m > 59 or s > 59:
        return "out_of_range"
    return TimeUpdate(h * 3600.0 + m * 60.0 + s, resolution_s=1.0)


def _date(sig: Mapping[str, Any]) -> Update | str:
    try:
        day = Date(int(sig["century"]) * 100 + int(sig["year"]), int(sig["month"]), int(sig["day"]))
    except ValueError:
        return "out_of_range"
    return DateUpdate(day)


def _time_of_day(sig: Mapping[str, Any]) -> Update | str:
    value = _finite(sig)
    if value is None:
        return "not_finite"
    if not 0.0 <= value < 86400.0:
        return "out_of_range"
    return TimeUpdate(value)


def _time_rate(sig: Mapping[str, Any]) -> Update | str:
    value = _finite(sig)
    if value is None:
        return "not_finite"
    if not 0.0 <= value <= MAX_RATE:
        return "out_of_range"
    return RateUpdate(value)


def _weather(sig: Mapping[str, Any]) -> tuple[Update | None, tuple[str, ...]]:
    """Field by field: a bad intensity does not throw away the condition and the cloud."""
    cond, inten, cover = int(sig["condition"]), int(sig["intensity"]), int(sig["cloud_cover"])
    update, bad = weather_fields(
        "",
        condition=WEATHER_BY_CODE.get(cond, str(cond)),
        intensity=inten / 100.0,
        cloud_cover=cover / 100.0,
    )
    return update, tuple(b.lstrip(".") for b in bad)


def _ranged(
    field: str, lo: float, hi: float, convert: Callable[[float], float] = lambda v: v
) -> Callable[[Mapping[str, Any]], tuple[Update | None, tuple[str, ...]]]:
    def decode(sig: Mapping[str, Any]) -> tuple[Update | None, tuple[str, ...]]:
        value = _finite(sig)
        if value is None:
            return None, (f"{field}:not_finite",)
        if not lo <= value <= hi:
            return None, (f"{field}:out_of_range",)
        return WeatherUpdate(**{field: convert(value)}), ()  # type: ignore[arg-type]  # a float field

    return decode


def _frame_counter(sig: Mapping[str, Any]) -> Update | str:
    return StatusReport(frame=int(sig["value"]))


def _frame_budget(sig: Mapping[str, Any]) -> Update | str:
    return StatusReport(
        mode=int(sig["mode"]),
        overruns_last_s=int(sig["overruns"]),
        p99_ms=int(sig["p99"]) / 10.0,
        render_scale=int(sig["render_scale"]) / 100.0,
        detail_level=int(sig["detail_level"]) if "detail_level" in sig else None,
    )


def _position(field: str, lo: float, hi: float) -> Callable[[Mapping[str, Any]], Update | str]:
    def decode(sig: Mapping[str, Any]) -> Update | str:
        value = _finite(sig)
        if value is None:
            return "not_finite"
        if not lo <= value <= hi:
            return "out_of_range"
        return PositionUpdate(**{field: value})

    return decode


_ROLE_DECODERS = {
    "body_pitch": _position("pitch_deg", -90.0, 90.0),
    "body_roll": _position("roll_deg", -180.0, 180.0),
    "heading": _position("heading_deg", -360.0, 360.0),
    "latitude": _position("lat", -90.0, 90.0),
    "longitude": _position("lon", -180.0, 180.0),
    "altitude": _position("alt_m", -1000.0, 100000.0),
    "utc": _utc,
    "date": _date,
    "time_of_day": _time_of_day,
    "time_rate": _time_rate,
    "weather": _weather,
    "visibility": _ranged("visibility_m", 0.0, 1.0e6),
    "air_temperature": _ranged(
        "temperature_c", KELVIN - 120.0, KELVIN + 80.0, lambda k: k - KELVIN
    ),
    "static_pressure": _ranged("pressure_hpa", 100.0, 1200.0),
    "wind_speed": _ranged("wind_speed_ms", 0.0, 150.0),
    "wind_direction": _ranged("wind_from_deg", -180.0, 180.0, lambda d: d % 360.0),
}
_ROLE_DECODERS["frame_counter"] = _frame_counter
_ROLE_DECODERS["frame_budget"] = _frame_budget


class SequenceTracker:
    """Counts gaps and repeats of the CANaerospace message code, per identifier (pure)."""

    def __init__(self) -> None:
        self._last: dict[int | str, int] = {}

    def observe(self, key: int | str, code: int) -> str | None:
        """``"gap"``, ``"repeat"`` or ``None`` (in sequence, or first seen)."""
        last = self._last.get(key)
        self._last[key] = code
        if last is None or code == (last + 1) & 0xFF:
            return None
        return "repeat" if code == last else "gap"

    def reset(self) -> None:
        self._last.clear()
