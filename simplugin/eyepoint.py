"""Where the picture is taken from: the host's eyepoint and this process's channel.

**Eyepoint.** :class:`EyepointTracker` takes the host's
:class:`~bus_adapters.updates.PositionUpdate` fields (NMEA RMC/GGA latitude, longitude and
altitude, HDT heading; CANaerospace 311 pitch, 312 roll, 321 heading, 1036/1037/1038
latitude, longitude, height) and turns them into a camera in the scene's local frame: the
geodetic position is converted to east/north/up metres about the scene's reference point
(the airport's latitude, longitude and elevation, which sit at the world origin; the exact
WGS84 conversion of :mod:`simplugin.geodesy`, the one the importer uses), then to world axes (+X east, +Y up, -Z north). ``mode``:

* ``"fixed"``: the scene's (or configured) camera; host positions are ignored;
* ``"host"``: the camera at the host's eyepoint, looking along its heading and pitch,
  rolled with it;
* ``"host+offset"``: the same, moved by ``offset_m`` = (forward, right, up) metres in the
  aircraft's body axes (a pilot's eye ahead of and above the reference point).

Fields the host has not sent yet come from the base camera (a host sending RMC only, no
altitude, keeps the base camera's height).

**Channel.** :class:`Channel` is one projector's share of a multi-channel view: a heading and
pitch offset from the eyepoint's line of sight, and the field of view, either symmetric
(``hfov_deg``, ``vfov_deg``; one of them from the aspect ratio if only one is given) or
off-axis (``frustum_deg`` = left, right, bottom, top edge angles, as a projector set-up
gives them). Every channel of a rig renders the same eyepoint at the same host time; only
its view and projection differ.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from .geodesy import LocalFrame

MODES = ("fixed", "host", "host+offset")


def _enu(heading_deg: float, pitch_deg: float, roll_deg: float = 0.0):
    """(forward, right, up) unit vectors in east/north/up for a heading (true, clockwise
    from north), pitch (nose up +) and roll (right wing down +)."""
    h, p, r = map(math.radians, (heading_deg, pitch_deg, roll_deg))
    fwd = np.array([math.sin(h) * math.cos(p), math.cos(h) * math.cos(p), math.sin(p)])
    right0 = np.array([math.cos(h), -math.sin(h), 0.0])
    up0 = np.cross(right0, fwd)
    up = up0 * math.cos(r) + right0 * math.sin(r)
    right = np.cross(fwd, up)
    return fwd, right, up


def _world(v) -> np.ndarray:
    """East/north/up -> world (+X east, +Y up, -Z north)."""
    return np.array([v[0], v[2], -v[1]], dtype=np.float64)


def _enu_of(v) -> np.ndarray:
    return np.array([v[0], -v[2], v[1]], dtype=np.float64)


def look_angles(camera) -> tuple[float, float]:
    """(heading, pitch) in degrees of a camera's line of sight (eye -> target)."""
    d = _enu_of(np.asarray(camera.target, float) - np.asarray(camera.eye, float))
    heading = math.degrees(math.atan2(d[0], d[1])) % 360.0
    pitch = math.degrees(math.atan2(d[2], math.hypot(d[0], d[1])))
    return heading, pitch


def roll_angle(camera, heading_deg: float, pitch_deg: float) -> float:
    """The camera's roll (right side down positive) about its line of sight, degrees."""
    _fwd, right, up = _enu(heading_deg, pitch_deg, 0.0)
    u = _enu_of(np.asarray(camera.up, dtype=np.float64))
    return math.degrees(math.atan2(float(np.dot(u, right)), float(np.dot(u, up))))


def aim(camera, heading_deg: float, pitch_deg: float, roll_deg: float = 0.0, eye=None):
    """``camera`` at ``eye`` (world; default its own) looking along heading/pitch/roll."""
    fwd, _right, up = _enu(heading_deg, pitch_deg, roll_deg)
    eye = np.asarray(camera.eye if eye is None else eye, dtype=np.float64)
    return replace(camera, eye=eye, target=eye + 100.0 * _world(fwd), up=_world(up))


class EyepointTracker:
    """See the module docstring. ``apply(update)`` per PositionUpdate; ``camera(base)``
    once per frame."""

    def __init__(
        self,
        reference,
        mode: str = "fixed",
        offset_m: tuple[float, float, float] = (0.0, 0.0, 0.0),
    ):
        if mode not in MODES:
            raise ValueError(f"eyepoint must be one of {', '.join(MODES)}, not {mode!r}")
        self.mode = mode
        self.offset_m = tuple(float(x) for x in offset_m)
        self.lat0 = float(reference.lat)
        self.lon0 = float(reference.lon)
        self.h0 = float(reference.elevation_m)
        self._frame = LocalFrame(self.lat0, self.lon0, self.h0)
        self.state: dict[str, float] = {}
        self.updates = 0

    def apply(self, update) -> None:
        for name in ("lat", "lon", "alt_m", "heading_deg", "pitch_deg", "roll_deg"):
            value = getattr(update, name, None)
            if value is not None:
                self.state[name] = float(value)
        self.updates += 1

    def local(self) -> np.ndarray | None:
        """The host's position in east/north/up metres about the reference (None: none yet);
        the up component is None-free only with an altitude (else NaN)."""
        s = self.state
        if "lat" not in s or "lon" not in s:
            return None
        alt = s.get("alt_m", self.h0)
        e, n, u = (float(v) for v in self._frame.enu(s["lat"], s["lon"], alt))
        return np.array([e, n, u if "alt_m" in s else math.nan], dtype=np.float64)

    def camera(self, base):
        """The camera this frame: ``base`` when fixed or before the host said anything."""
        if self.mode == "fixed" or not self.state:
            return base
        base_heading, base_pitch = look_angles(base)
        s = self.state
        heading = s.get("heading_deg", base_heading)
        pitch = s.get("pitch_deg", base_pitch)
        roll = s.get("roll_deg", 0.0)
        eye = np.asarray(base.eye, dtype=np.float64)
        enu = self.local()
        if enu is not None:
            base_enu = _enu_of(eye)
            if math.isnan(enu[2]):
                enu[2] = base_enu[2]
            eye = _world(enu)
        if self.mode == "host+offset":
            fwd, right, up = _enu(heading, pitch, roll)
            f, r, u = self.offset_m
            eye = eye + _world(f * fwd + r * right + u * up)
        return aim(base, heading, pitch, roll, eye=eye)

    def text(self) -> str:
        """One HUD line's worth: the mode, and where the host put the eye (degrees,
        metres, and east/north/up metres about the scene's reference point)."""
        if self.mode == "fixed":
            return "fixed"
        head = self.mode
        if self.mode == "host+offset":
            head += " [" + ", ".join(f"{x:g}" for x in self.offset_m) + "] m"
        s = self.state
        if not s:
            return f"{head} (nothing from the host yet: the fixed camera)"
        parts = [head]
        if "lat" in s and "lon" in s:
            lat, lon = s["lat"], s["lon"]
            parts.append(
                f"{abs(lat):.5f}{'N' if lat >= 0 else 'S'} {abs(lon):.5f}{'E' if lon >= 0 else 'W'}"
            )
        if "alt_m" in s:
            parts.append(f"{s['alt_m']:.0f} m")
        for key, label in (("heading_deg", "hdg"), ("pitch_deg", "pitch"), ("roll_deg", "roll")):
            if key in s:
                parts.append(
                    f"{label} {s[key]:.1f}" if key == "heading_deg" else f"{label} {s[key]:+.1f}"
                )
        enu = self.local()
        if enu is not None:
            up = "-" if math.isnan(enu[2]) else f"{enu[2]:+.0f}"
            parts.append(f"(E {enu[0]:+.0f} N {enu[1]:+.0f} U {up} m)")
        return "  ".join(parts)

    def as_dict(self) -> dict:
        enu = self.local()
        return {
            "mode": self.mode,
            "updates": self.updates,
            **self.state,
            "enu_m": None if enu is None else [round(float(x), 3) for x in enu],
        }


@dataclass(frozen=True)
class Channel:
    """One channel of a multi-channel rig; see the module docstring."""

    heading_deg: float = 0.0
    pitch_deg: float = 0.0
    hfov_deg: float | None = None
    vfov_deg: float | None = None
    frustum_deg: tuple[float, float, float, float] | None = None  # left, right, bottom, top

    def __post_init__(self):
        for name in ("hfov_deg", "vfov_deg"):
            v = getattr(self, name)
            if v is not None and not 0.0 < v < 180.0:
                raise ValueError(f"{name} must be in (0, 180), not {v!r}")
        if self.frustum_deg is not None:
            left, right, bottom, top = self.frustum_deg
            if not (-90.0 < left < right < 90.0 and -90.0 < bottom < top < 90.0):
                raise ValueError(
                    "frustum_deg must be [left, right, bottom, top] with -90 < left < right"
                    " < 90 and -90 < bottom < top < 90"
                )

    @property
    def is_default(self) -> bool:
        return self == Channel()

    def edges(self, aspect: float, yfov_deg: float) -> tuple[float, float, float, float]:
        """(left, right, bottom, top) edge angles in degrees."""
        if self.frustum_deg is not None:
            left, right, bottom, top = (float(x) for x in self.frustum_deg)
            return left, right, bottom, top
        h, v = self.hfov_deg, self.vfov_deg
        if h is None and v is None:
            v = yfov_deg
        if h is None:
            assert v is not None
            h = 2.0 * math.degrees(math.atan(math.tan(math.radians(v) / 2.0) * aspect))
        elif v is None:
            v = 2.0 * math.degrees(math.atan(math.tan(math.radians(h) / 2.0) / aspect))
        return -h / 2.0, h / 2.0, -v / 2.0, v / 2.0

    def text(self, aspect: float, yfov_deg: float) -> str:
        """One HUD line's worth: the offsets and the field of view (edges when off-axis)."""
        left, right, bottom, top = self.edges(aspect, yfov_deg)
        fov = f"fov {right - left:.1f}x{top - bottom:.1f}"
        if self.frustum_deg is not None or left != -right or bottom != -top:
            fov += f" (edges {left:g}, {right:g}, {bottom:g}, {top:g})"
        if self.is_default:
            return f"default  {fov}"
        return f"hdg {self.heading_deg:+.1f} pitch {self.pitch_deg:+.1f}  {fov}"

    def projection(self, aspect: float, camera) -> np.ndarray:
        """OpenGL projection (glFrustum) for this channel's edges."""
        left, right, bottom, top = (
            math.tan(math.radians(a)) for a in self.edges(aspect, camera.yfov_deg)
        )
        n, f = float(camera.znear), float(camera.zfar)
        m = np.zeros((4, 4))
        m[0, 0] = 2.0 / (right - left)
        m[0, 2] = (right + left) / (right - left)
        m[1, 1] = 2.0 / (top - bottom)
        m[1, 2] = (top + bottom) / (top - bottom)
        m[2, 2] = (f + n) / (n - f)
        m[2, 3] = 2.0 * f * n / (n - f)
        m[3, 2] = -1.0
        return m

    def camera(self, eyepoint_camera):
        """The eyepoint's camera turned by this channel's heading offset (clockwise, about
        the vertical, or about the aircraft's level up axis when it rolls) and pitch offset
        (up positive), its roll kept: the channels of a tower's ring share one horizon."""
        if self.heading_deg == 0.0 and self.pitch_deg == 0.0:
            return eyepoint_camera
        heading, pitch = look_angles(eyepoint_camera)
        roll = roll_angle(eyepoint_camera, heading, pitch)
        return aim(eyepoint_camera, heading + self.heading_deg, pitch + self.pitch_deg, roll)

    def matrices(self, eyepoint_camera, aspect: float) -> dict:
        """``view`` and ``projection`` for the renderer (empty: the camera's own)."""
        if self.is_default:
            return {}
        cam = self.camera(eyepoint_camera)
        return {"view": cam.view_matrix(), "projection": self.projection(aspect, cam)}
