"""Weather on screen, pure maths: the row cross-fade and distance fog.

* :class:`WeatherFader` cross-fades between two ambient rows when the host reports a
  new condition (default 10 s, smoothstep in time so it starts and ends gently); the
  visibility is faded along with it (geometrically, so 30 km -> 200 m looks even).
  A change during a fade starts from what is on screen now (no pop).
* :func:`fog_extinction` is Koschmieder's law: the contrast of a black object falls
  to 2 % (ln 50 = 3.912) at the meteorological visibility ``V``, so the extinction
  coefficient is ``beta = 3.912 / V`` per metre and the fog factor at distance d is
  ``exp(-beta * d)``. The fog colour is the current ambient (:func:`fog_colour`).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from bus_adapters.values import MIN_VISIBILITY_M

from .state import Weather, texture_row

KOSCHMIEDER = 3.912  # -ln(0.02)
__all__ = [
    "KOSCHMIEDER",
    "FOG_LAYER_TOP_M",
    "MIN_VISIBILITY_M",
    "SKY_RAY_M",
    "WeatherFader",
    "fog_colour",
    "fog_extinction",
    "fog_factor",
    "fog_path_m",
    "fog_transmittance",
]
#: Top of the hazy boundary layer (m above the ground, world y). Below it the extinction
#: is Koschmieder's ``3.912 / visibility``; above it the air is clear. Looking up, a view
#: ray crosses only the layer (the zenith keeps ``exp(-beta * 1000 m)`` of the sky: 88 %
#: at 30 km visibility); along the ground it crosses the full distance, so a horizontal
#: path of one visibility keeps 2 % (the definition of the visibility).
FOG_LAYER_TOP_M = 1000.0
SKY_RAY_M = 1.0e7  # length of a view ray to the sky (unbounded for the fog law)


def fog_extinction(visibility_m: float) -> float:
    """Extinction coefficient (1/m) for a meteorological visibility (Koschmieder).

    Visibilities below :data:`MIN_VISIBILITY_M` (0 m included) give the extinction at the
    minimum; a negative or NaN visibility is a ``ValueError``.
    """
    v = float(visibility_m)
    if not v >= 0 or math.isnan(v):
        raise ValueError(f"visibility must be >= 0 m, got {visibility_m}")
    return KOSCHMIEDER / max(v, MIN_VISIBILITY_M)


def fog_factor(distance_m: ArrayLike, visibility_m: float) -> NDArray[np.float64]:
    """Fraction of the object's light that survives ``distance_m`` of fog (1 = no fog)."""
    return np.exp(-fog_extinction(visibility_m) * np.asarray(distance_m, dtype=np.float64))


def fog_path_m(
    eye: ArrayLike, points: ArrayLike, top_m: float = FOG_LAYER_TOP_M
) -> NDArray[np.float64]:
    """Length (m) of the segment from ``eye`` to ``points`` (world, y up) inside the haze
    layer ``y < top_m``. Mirrors ``fog_path`` in ``shaders/include/fog.glsl``."""
    e = np.asarray(eye, dtype=np.float64)
    d = np.asarray(points, dtype=np.float64) - e
    dist = np.linalg.norm(d, axis=-1)
    dy = d[..., 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        lim = np.clip((top_m - e[1]) / dy, 0.0, 1.0)
    inside = np.where(dy > 0.0, lim, np.where(dy < 0.0, 1.0 - lim, float(e[1] < top_m)))
    out: NDArray[np.float64] = inside * dist
    return out


def fog_transmittance(
    eye: ArrayLike, points: ArrayLike, beta: float, top_m: float = FOG_LAYER_TOP_M
) -> NDArray[np.float64]:
    """Fraction of the light from ``points`` that reaches ``eye`` through the haze layer."""
    return np.exp(-float(beta) * fog_path_m(eye, points, top_m))


def fog_colour(ambient_rgb: ArrayLike) -> NDArray[np.float64]:
    """In-scattered fog light: the ambient light the fog is lit by (linear RGB).

    A fog of single-scattering albedo ~1 lit from all sides by irradiance E shows E,
    so the fog colour is the current ambient Ipa itself.
    """
    out: NDArray[np.float64] = np.array(ambient_rgb, dtype=np.float64)  # a copy
    return out


def _smooth(x: float) -> float:
    x = min(max(x, 0.0), 1.0)
    return x * x * (3.0 - 2.0 * x)


class WeatherFader:
    """Cross-fades ambient rows and visibility over ``fade_s`` seconds of wall time.

    What is on screen never jumps: a change back to the row being faded from reverses
    the fade from where it is; a change to a third row while a fade runs waits until
    the running fade has finished, then fades on (only two rows are ever mixed). The
    visibility always fades from its current value to the newest one.
    """

    def __init__(self, fade_s: float = 10.0, initial: Weather | None = None):
        if not fade_s >= 0 or math.isinf(fade_s):
            raise ValueError(f"fade time must be a finite number >= 0 s, got {fade_s}")
        self.fade_s = float(fade_s)
        w = initial or Weather()
        fog_extinction(w.visibility_m)
        self.weather = w
        self._a = self._b = texture_row(w.condition)
        self._lin0 = 1.0  # linear progress a -> b at time _t0
        self._t0 = -math.inf
        self._pending: int | None = None
        self._vis_from = self._vis_to = max(float(w.visibility_m), MIN_VISIBILITY_M)
        self._vis_t0 = -math.inf

    def _progress(self, wall: float) -> float:
        if self.fade_s == 0.0:
            return 1.0
        return min(max(self._lin0 + (float(wall) - self._t0) / self.fade_s, 0.0), 1.0)

    def _advance(self, wall: float) -> None:
        """Start a queued fade once the running one has ended (at the instant it ended)."""
        if self._pending is not None and self._progress(wall) >= 1.0:
            end = self._t0 + (1.0 - self._lin0) * self.fade_s
            self._a, self._b, self._lin0 = self._b, self._pending, 0.0
            self._t0 = end if math.isfinite(end) else float(wall)
            self._pending = None

    def _visibility(self, wall: float) -> float:
        x = 1.0 if self.fade_s == 0.0 else (float(wall) - self._vis_t0) / self.fade_s
        m = _smooth(x)
        if m >= 1.0 or m <= 0.0:
            return self._vis_to if m >= 1.0 else self._vis_from
        return math.exp((1.0 - m) * math.log(self._vis_from) + m * math.log(self._vis_to))

    def set(self, weather: Weather, wall: float) -> None:
        """A new weather from the host at wall time ``wall`` (seconds, monotonic)."""
        fog_extinction(weather.visibility_m)  # validates
        self._advance(wall)
        vis = max(float(weather.visibility_m), MIN_VISIBILITY_M)
        if vis != self._vis_to:
            self._vis_from, self._vis_to = self._visibility(wall), vis
            self._vis_t0 = float(wall)
        self.weather = weather
        row, lin = texture_row(weather.condition), self._progress(wall)
        if row == self._b:
            self._pending = None
        elif lin >= 1.0:  # settled on b: fade b -> row
            self._a, self._b, self._lin0, self._t0 = self._b, row, 0.0, float(wall)
            self._pending = None
        elif row == self._a:  # back where we came from: reverse from the current mix
            self._a, self._b, self._lin0, self._t0 = self._b, self._a, 1.0 - lin, float(wall)
            self._pending = None
        else:  # a third row mid-fade: queue it
            self._pending = row

    def state(self, wall: float) -> tuple[int, int, float, float]:
        """(row_a, row_b, mix, visibility_m): show ``(1 - mix) * row_a + mix * row_b``."""
        self._advance(wall)
        mix = _smooth(self._progress(wall))
        vis = self._visibility(wall)
        if mix >= 1.0:
            return self._b, self._b, 1.0, vis
        return self._a, self._b, mix, vis
