"""A simulator host, emulated: sends the clock and the weather as a host would, and reads the
image generator's status back.

Over CAN (``can://...``, ``slcan://...``) it sends the CANaerospace profile: 200 (time of
day, fractional) at ``time_hz``; 1200 (UTC), 1206 (date), 201 (rate), 202/203 (weather,
visibility), 324/326/333/334 (temperature, pressure, wind) once per second and at once on a
change. Over serial (``serial://...``) the same as NMEA: ``ZDA`` at ``time_hz``; ``$PSIMT``,
``$PSIMW`` and ``MDA`` once per second. With ``weather_cycle`` the weather follows a
scripted day (fog at dawn, clouds, rain in the afternoon, snow in the evening) so a fast
run (``speed=720``: a day in two minutes) shows every condition.

Use it on a thread (``with HostEmulator(url, speed=720).start(): ...``, ``stop()``) or
blocking (``run(duration)``, what ``simplugin host`` does).
"""

from __future__ import annotations

import logging
import math
import struct
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from datetime import datetime, timedelta, timezone
from typing import Any

import can

from .can_source import PORT_ERRORS as CAN_ERRORS
from .can_source import build_bus, parse_bus_url, split_profile_options
from .canaerospace import KELVIN, CanAerospaceProfile
from .codes import WEATHER_CODES
from .nmea import NmeaFramer, decode_sentence, encode_mda, encode_rate, encode_weather, encode_zda
from .serial_source import PORT_ERRORS as SERIAL_ERRORS
from .serial_source import open_serial, parse_serial_url
from .updates import StatusReport, TimeUpdate
from .values import Weather

log = logging.getLogger(__name__)
EPOCH = datetime(1970, 1, 1, tzinfo=timezone.utc)


@dataclass(frozen=True)
class HostWeather:
    """Everything the host says about the weather."""

    weather: Weather = Weather()
    temperature_c: float = 15.0
    pressure_hpa: float = 1013.25
    wind_speed_ms: float = 3.0
    wind_from_deg: float = 270.0


# (start hour, condition, intensity, visibility m, cloud cover)
WEATHER_DAY = (
    (0, "clear", 0.0, 30000.0, 0.1),
    (4, "fog", 0.7, 600.0, 0.4),
    (7, "clear", 0.0, 20000.0, 0.2),
    (10, "overcast", 0.0, 15000.0, 0.9),
    (13, "rain", 0.6, 4000.0, 1.0),
    (16, "overcast", 0.0, 12000.0, 0.8),
    (19, "snow", 0.5, 2000.0, 1.0),
    (22, "clear", 0.0, 30000.0, 0.1),
)


def weather_cycle(seconds_of_day: float) -> HostWeather:
    """The scripted weather of the ``weather_cycle`` day at a time of day."""
    hour = seconds_of_day / 3600.0
    row = max(r for r in WEATHER_DAY if r[0] <= hour)
    _, cond, intensity, vis, cover = row
    phase = 2.0 * math.pi * (hour - 9.0) / 24.0
    return HostWeather(
        weather=Weather(cond, intensity, vis, cover),
        temperature_c=round(10.0 + 6.0 * math.sin(phase) - (4.0 if cond == "snow" else 0.0), 1),
        pressure_hpa=round(1013.0 - 10.0 * cover, 1),
        wind_speed_ms=round(4.0 + 3.0 * cover, 1),
        wind_from_deg=round((200.0 + 5.0 * hour) % 360.0, 1),
    )


def _f32(value: float) -> float:
    out: float = struct.unpack(">f", struct.pack(">f", value))[0]
    return out


class _CanLink:
    def __init__(self, url: str, options: dict[str, Any]):
        bus_kwargs, ours = parse_bus_url(url)
        profile_opts, ours = split_profile_options({**ours, **options})
        self.profile = profile_opts.pop("profile", None) or CanAerospaceProfile(
            **{"node_id": 1, **profile_opts}
        )
        self.bus = build_bus(bus_kwargs, ours.pop("bus_factory", None))
        self.codes: dict[str, int] = {}
        self.errors = CAN_ERRORS

    def _send(self, frames: list[tuple[int, bytes]]) -> None:
        for frame_id, data in frames:
            self.bus.send(
                can.Message(arbitration_id=frame_id, data=data, is_extended_id=False), 0.2
            )

    def send_time(self, sim: datetime, with_date: bool) -> dict[str, Any]:
        sod = sim.hour * 3600 + sim.minute * 60 + sim.second + sim.microsecond / 1e6
        frames = []
        sent: dict[str, Any] = {}
        p = self.profile
        if p.has("time_of_day"):
            frames.append(p.encode("time_of_day", _bump(self.codes, "time_of_day"), value=sod))
            sent["seconds"] = _f32(sod)
        if with_date:
            if p.has("utc"):
                frames.append(
                    p.encode(
                        "utc",
                        _bump(self.codes, "utc"),
                        hours=sim.hour,
                        minutes=sim.minute,
                        seconds=sim.second,
                    )
                )
                sent["utc"] = sim.hour * 3600 + sim.minute * 60 + sim.second
            if p.has("date"):
                frames.append(p.encode_date(sim.date(), self.codes))
                sent["date"] = sim.date().isoformat()
        self._send(frames)
        return sent

    def send_rate(self, rate: float) -> None:
        if self.profile.has("time_rate"):
            self._send(
                [self.profile.encode("time_rate", _bump(self.codes, "time_rate"), value=rate)]
            )

    def send_weather(self, hw: HostWeather) -> None:
        p, w, frames = self.profile, hw.weather, []
        if p.has("weather"):
            frames.append(
                p.encode(
                    "weather",
                    _bump(self.codes, "weather"),
                    condition=WEATHER_CODES[w.condition],
                    intensity=round(w.intensity * 100),
                    cloud_cover=round(w.cloud_cover * 100),
                )
            )
        direction = hw.wind_from_deg if hw.wind_from_deg <= 180.0 else hw.wind_from_deg - 360.0
        for role, value in (
            ("visibility", w.visibility_m),
            ("air_temperature", hw.temperature_c + KELVIN),
            ("static_pressure", hw.pressure_hpa),
            ("wind_speed", hw.wind_speed_ms),
            ("wind_direction", direction),
        ):
            if p.has(role):
                frames.append(p.encode(role, _bump(self.codes, role), value=value))
        self._send(frames)

    def receive(self, limit: int = 1000) -> list[StatusReport]:
        out: list[StatusReport] = []
        for _ in range(limit):  # bounded: a busy bus must not hold the host's clock back
            msg = self.bus.recv(timeout=0)
            if msg is None:
                return out
            if msg.is_error_frame or msg.is_remote_frame:
                continue
            decoded = self.profile.decode(
                msg.arbitration_id, bytes(msg.data), is_extended_id=msg.is_extended_id, accept="ig"
            )
            out.extend(u for u in decoded.updates if isinstance(u, StatusReport))
        return out

    def close(self) -> None:
        self.bus.shutdown()


class _NmeaLink:
    def __init__(self, url: str, options: dict[str, Any]):
        target, ours = parse_serial_url(url)
        ours.update(options)
        self.talker = ours.pop("talker", "GP")
        self.port = open_serial(
            target,
            int(ours.pop("baud", 4800)),
            read_timeout_s=0,
            write_timeout_s=float(ours.pop("write_timeout_s", 0.5)),
        )
        self.framer = NmeaFramer()
        self.errors = SERIAL_ERRORS

    def _write(self, *lines: str) -> None:
        self.port.write("".join(line + "\r\n" for line in lines).encode("ascii"))

    def send_time(self, sim: datetime, with_date: bool) -> dict[str, Any]:
        sod = sim.hour * 3600 + sim.minute * 60 + sim.second + sim.microsecond / 1e6
        line = encode_zda(sod, sim.date(), self.talker)
        self._write(line)
        decoded = decode_sentence(line).updates[0]  # what the wire says, to the centisecond
        assert isinstance(decoded, TimeUpdate) and decoded.date is not None  # a ZDA
        return {"seconds": decoded.seconds, "date": decoded.date.isoformat()}

    def send_rate(self, rate: float) -> None:
        self._write(encode_rate(rate))

    def send_weather(self, hw: HostWeather) -> None:
        w = hw.weather
        self._write(
            encode_weather(w.condition, w.intensity, w.visibility_m, w.cloud_cover),
            encode_mda(hw.temperature_c, hw.pressure_hpa, hw.wind_from_deg, hw.wind_speed_ms),
        )

    def receive(self) -> list[StatusReport]:
        out: list[StatusReport] = []
        waiting = self.port.in_waiting
        data = self.port.read(waiting) if waiting else b""
        for item in self.framer.feed(data):
            if isinstance(item, bytes):
                decoded = decode_sentence(item, accept="ig")
                out.extend(u for u in decoded.updates if isinstance(u, StatusReport))
        return out

    def close(self) -> None:
        self.port.close()


def _bump(codes: dict[str, int], role: str) -> int:
    code = codes.get(role, -1) + 1 & 0xFF
    codes[role] = code
    return code


def open_link(url: str, **options: Any) -> _CanLink | _NmeaLink:
    if url.startswith(("can://", "slcan://")):
        return _CanLink(url, options)
    if url.startswith("serial://"):
        return _NmeaLink(url, options)
    raise ValueError(f"the host emulator speaks can://, slcan:// or serial://, not {url!r}")


class HostEmulator:
    """See the module docstring.

    ``start``: the simulated UTC at start (aware; default now). ``speed``: the time rate
    (0 = frozen). ``weather``: a fixed :class:`HostWeather` (ignored with ``weather_cycle``).
    ``time_hz``: time messages per real second. ``on_send(kind, fields)``: called on the
    emulator's thread after each time/rate/weather transmission (the CLI prints them).
    Other keyword options go to the link (CAN profile options, python-can or serial ones).
    """

    def __init__(
        self,
        bus: str,
        *,
        speed: float = 1.0,
        start: datetime | None = None,
        weather: HostWeather | None = None,
        weather_cycle: bool = False,
        time_hz: float = 10.0,
        on_send: Callable[[str, dict[str, Any]], None] | None = None,
        **options: Any,
    ):
        if not (math.isfinite(speed) and speed >= 0.0):
            raise ValueError(f"speed must be >= 0, not {speed}")
        if not time_hz > 0.0:
            raise ValueError("time_hz must be > 0")
        if start is not None and start.tzinfo is None:
            raise ValueError("start must be timezone-aware")
        self.url = bus
        self.time_hz = float(time_hz)
        self.weather_cycle = weather_cycle
        self.on_send = on_send
        self._fixed_weather = weather or HostWeather()
        self._lock = threading.Lock()
        self._speed = float(speed)
        self._sim0 = start or datetime.now(timezone.utc)
        self._wall0: float | None = None
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._dirty = True  # rate/weather to send at once
        self._options = options
        self.link = open_link(bus, **options)
        self.reopens = 0
        self.statuses = 0
        self.last_status: dict[str, object] = {}
        self.sent = 0
        self.errors = 0

    # ---- the host's clock ------------------------------------------------------------

    def sim_time(self, wall: float | None = None) -> datetime:
        wall = time.perf_counter() if wall is None else wall
        with self._lock:
            if self._wall0 is None:
                return self._sim0
            return self._sim0 + timedelta(seconds=self._speed * (wall - self._wall0))

    def _rebase(self, wall: float) -> None:
        if self._wall0 is not None:
            self._sim0 += timedelta(seconds=self._speed * (wall - self._wall0))
        self._wall0 = wall

    @property
    def speed(self) -> float:
        return self._speed

    def set_speed(self, speed: float) -> None:
        if not (math.isfinite(speed) and speed >= 0.0):
            raise ValueError(f"speed must be >= 0, not {speed}")
        with self._lock:
            self._rebase(time.perf_counter())
            self._speed = float(speed)
            self._dirty = True

    def jump_to(self, utc: datetime) -> None:
        """A host jump (a scenario reset, a time-of-day change by the instructor)."""
        if utc.tzinfo is None:
            raise ValueError("utc must be timezone-aware")
        with self._lock:
            self._rebase(time.perf_counter())
            self._sim0 = utc
            self._dirty = True

    def set_weather(self, weather: HostWeather) -> None:
        with self._lock:
            self._fixed_weather = weather
            self.weather_cycle = False
            self._dirty = True

    def current_weather(self, sim: datetime | None = None) -> HostWeather:
        if not self.weather_cycle:
            return self._fixed_weather
        sim = sim or self.sim_time()
        return weather_cycle(sim.hour * 3600 + sim.minute * 60 + sim.second)

    # ---- running ---------------------------------------------------------------------

    def start(self) -> HostEmulator:
        if self._thread is not None:
            raise RuntimeError("already started")
        self._thread = threading.Thread(target=self.run, name="simplugin-host", daemon=True)
        self._thread.start()
        return self

    def request_stop(self) -> None:
        """Ask ``run()`` to return (safe from a signal handler; does not wait)."""
        self._stop.set()

    def stop(self, timeout: float = 2.0) -> None:
        self._stop.set()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(timeout)
        self._thread = None

    def close(self) -> None:
        self.stop()
        try:
            self.link.close()
        except Exception as exc:  # closing a failed port
            log.debug("host emulator: close failed: %s", exc)

    def __enter__(self) -> HostEmulator:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def run(self, duration: float | None = None) -> None:
        """Send until ``stop()`` (or for ``duration`` real seconds)."""
        with self._lock:
            if self._wall0 is None:
                self._wall0 = time.perf_counter()
        t_end = None if duration is None else time.perf_counter() + duration
        period = 1.0 / self.time_hz
        next_tick = time.perf_counter()
        next_slow = next_tick
        last_weather = None
        while not self._stop.is_set():
            now = time.perf_counter()
            if t_end is not None and now >= t_end:
                break
            try:
                sim = self.sim_time(now)
                slow = now >= next_slow
                with self._lock:
                    dirty, self._dirty = self._dirty, False
                hw = self.current_weather(sim)
                if slow or dirty or hw != last_weather:
                    self.link.send_rate(self._speed)
                    self.link.send_weather(hw)
                    self._emit("rate", {"rate": self._speed})
                    self._emit("weather", _weather_fields(hw))
                    last_weather = hw
                sent = self.link.send_time(sim, with_date=slow or dirty)
                self._emit("time", sent)
                if slow:
                    next_slow = max(next_slow + 1.0, now)
                for report in self.link.receive():
                    self.statuses += 1
                    self.last_status.update(
                        {k: v for k, v in _status_fields(report).items() if v is not None}
                    )
            except self.link.errors as exc:
                self.errors += 1
                log.warning("host emulator: %s: %s; reopening", self.url, exc)
                if not self._reopen():
                    break
                last_weather = None
                next_tick = time.perf_counter()
                continue
            next_tick += period
            delay = next_tick - time.perf_counter()
            if delay < -period:  # fell behind (a slow port): do not try to catch up
                next_tick = time.perf_counter()
            self._stop.wait(max(0.0, delay))

    def _reopen(self) -> bool:
        """Close the failed link and open it again with backoff; False if stopped first."""
        try:
            self.link.close()
        except Exception as exc:  # closing a failed port may fail again
            log.debug("host emulator: close failed: %s", exc)
        backoff = 0.05
        while not self._stop.wait(backoff):
            try:
                self.link = open_link(self.url, **self._options)
            except Exception as exc:  # any open failure: try again
                log.debug("host emulator: reopen failed: %s", exc)
                backoff = min(backoff * 2.0, 2.0)
                continue
            self.reopens += 1
            with self._lock:
                self._dirty = True  # send rate, weather and date at once
            log.warning("host emulator: %s reopened", self.url)
            return True
        return False

    def _emit(self, kind: str, fields: dict[str, Any]) -> None:
        self.sent += 1
        if self.on_send is not None:
            self.on_send(kind, fields)


def _weather_fields(hw: HostWeather) -> dict[str, Any]:
    w = hw.weather
    return {
        "condition": w.condition,
        "intensity": w.intensity,
        "visibility_m": w.visibility_m,
        "cloud_cover": w.cloud_cover,
        "temperature_c": hw.temperature_c,
        "pressure_hpa": hw.pressure_hpa,
        "wind_speed_ms": hw.wind_speed_ms,
        "wind_from_deg": hw.wind_from_deg,
    }


def _status_fields(report: StatusReport) -> dict[str, Any]:
    return {
        "frame": report.frame,
        "fps": report.fps,
        "p99_ms": report.p99_ms,
        "overruns_last_s": report.overruns_last_s,
        "render_scale": report.render_scale,
        "mode": report.mode,
        "detail_level": report.detail_level,
    }
