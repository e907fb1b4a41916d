"""Airport light points: every light of ``Scene.lights`` as one GL point, in one draw call.

What a controller sees of a runway light at night is a sharp point of steady size whose
brightness falls with distance and haze until it is gone, never a smear on the pavement.
The law (Allard, as in ICAO's runway visual range): the illuminance at the eye is

    E = I * T(d) / d**2,     T = exp(-beta * (sight line inside the haze layer))

with ``beta = 3.912 / visibility`` and the haze layer of :func:`simplugin.weather.
fog_path_m` (the scene's fog law); the light is seen when ``E`` exceeds the eye's
threshold ``Et``. Et is 8e-7 lx at night and 1e-3 lx by day (ICAO Doc 9328), blended
geometrically by the paper's Eq. 6 day weight ``w``, so the lights fade out through dawn
and in through dusk. Brightness on screen is ``log10(E / Et) / DECADES`` (clamped to 0..1).

When the lights are on: at night and through dawn and dusk (``w < 1``), and all day when
the visibility is below :data:`LOW_VISIBILITY_M`; by day they run at a higher brightness
step (``stage = 1 + 4 w``: the nominal intensities are the night step). In clear weather
at noon they are off. A light of 2000 cd (runway edge) is then visible to 20+ km in clear
night air, to about 1.7 km at 1 km visibility, 0.2 km in 200 m daytime fog.
"""

from __future__ import annotations

import logging
import math
from typing import Any

import moderngl
import numpy as np

from ..scene.lights import LightGroup, beam_exponent
from ..weather import KOSCHMIEDER
from .shaders import load_program

log = logging.getLogger(__name__)

THRESHOLD_NIGHT_LUX = 8.0e-7
THRESHOLD_DAY_LUX = 1.0e-3
DECADES = 4.0  # log10 range from the threshold to full brightness
LOW_VISIBILITY_M = 5000.0  # lights on by day below this visibility
DAY_STAGE = 5.0  # brightness step by day relative to the night step


def light_state(li) -> tuple[bool, float, float]:
    """(on, threshold lux, stage) for a frame's :class:`~simplugin.frame.LightingInputs`."""
    from ..lighting import day_weight_at

    w = day_weight_at(li.t_local_s, li.keyframes)
    vis = KOSCHMIEDER / li.fog_beta if li.fog_beta > 0 else math.inf
    on = w < 1.0 or vis < LOW_VISIBILITY_M
    et = math.exp(math.log(THRESHOLD_NIGHT_LUX) * (1 - w) + math.log(THRESHOLD_DAY_LUX) * w)
    return on, et, 1.0 + (DAY_STAGE - 1.0) * w


def point_brightness(
    positions, intensity_cd, eye, fog_beta: float, fog_top_m: float, threshold_lux: float,
    stage: float = 1.0,
) -> np.ndarray:  # fmt: skip
    """The shader's brightness 0..1 of steady lights (numpy, for tests and tools)."""
    from ..weather import fog_transmittance

    p = np.asarray(positions, np.float64)
    d2 = np.maximum(np.sum((p - np.asarray(eye)) ** 2, axis=-1), 1.0)
    e = np.asarray(intensity_cd) * stage * fog_transmittance(eye, p, fog_beta, fog_top_m) / d2
    return np.clip(np.log10(np.maximum(e, 1e-30) / threshold_lux) / DECADES, 0.0, 1.0)


def visual_range_m(intensity_cd: float, visibility_m: float, threshold_lux: float) -> float:
    """Distance along the ground at which a light falls to the threshold (Allard's law)."""
    beta = KOSCHMIEDER / visibility_m
    lo, hi = 1.0, 1e6
    for _ in range(100):  # E(d) falls monotonically: bisect
        mid = math.sqrt(lo * hi)
        e = intensity_cd * math.exp(-beta * mid) / (mid * mid)
        lo, hi = (mid, hi) if e > threshold_lux else (lo, mid)
    return lo


class LightPoints:
    """GPU side: one vertex buffer of every light, one program, one draw call a frame."""

    def __init__(self, ctx: moderngl.Context, groups: list[LightGroup]):
        self.ctx = ctx
        self.program = load_program(ctx, "lightpoints.glsl")
        rows = []
        for g in groups:
            n = len(g.positions)
            if n == 0:
                continue
            rpm = phase = beam_n = 0.0
            if g.flash:
                rpm = float(g.flash["rpm"])
                phase = math.radians(float(g.flash["phase_deg"]))
                beam_n = beam_exponent(float(g.flash["beam_deg"]))
            row = np.empty((n, 11), np.float32)
            row[:, 0:3] = g.positions
            row[:, 3:6] = g.colour
            row[:, 6:10] = (g.intensity_cd, g.size_px, rpm, phase)
            row[:, 10] = beam_n
            rows.append(row)
        data = np.concatenate(rows) if rows else np.zeros((0, 11), np.float32)
        self.count = len(data)
        self.vbo = ctx.buffer(data.tobytes() or b"\0" * 44)
        self.vao = ctx.vertex_array(
            self.program,
            [(self.vbo, "3f 3f 4f 1f", "in_position", "in_colour", "in_params", "in_beam_n")],
        )
        self._u = {
            n: self.program[n]
            for n in self.program
            if isinstance(self.program[n], moderngl.Uniform)
        }
        log.info("light points: %d lights in %d groups", self.count, len(groups))

    def _set(self, name: str, value) -> None:
        if name in self._u:
            u: Any = self._u[name]  # a Uniform (moderngl types the lookup as a union)
            if isinstance(value, np.ndarray):
                u.write(np.ascontiguousarray(value, np.float32).T.tobytes() if value.ndim == 2
                        else value.astype(np.float32).tobytes())  # fmt: skip
            else:
                u.value = float(value)

    def draw(self, fbo, VP: np.ndarray, eye, li, viewport_h: int, sim_time_s: float) -> bool:
        """Draw the lights that are on (additive, depth-tested); False when they are off."""
        on, et, stage = light_state(li)
        if not on or self.count == 0:
            return False
        self._set("m_viewproj", np.asarray(VP, np.float64))
        self._set("u_eye", np.asarray(eye, np.float64))
        self._set("u_fog_beta", li.fog_beta)
        self._set("u_fog_top", li.fog_top_m)
        self._set("u_threshold_lux", et)
        self._set("u_stage", stage)
        self._set("u_decades", DECADES)
        self._set("u_px_scale", viewport_h / 720.0)
        self._set("u_time_s", sim_time_s % 86400.0)
        self._draw(fbo, self.count)
        return True

    def _draw(self, fbo, count: int) -> None:
        ctx = self.ctx
        ctx.enable(moderngl.BLEND | moderngl.PROGRAM_POINT_SIZE)
        ctx.blend_func = moderngl.ONE, moderngl.ONE
        fbo.depth_mask = False
        self.vao.render(moderngl.POINTS, vertices=count)
        fbo.depth_mask = True
        ctx.disable(moderngl.BLEND | moderngl.PROGRAM_POINT_SIZE)

    def warm(self, fbo) -> None:
        """One point in the state of :meth:`draw` (the caller sets a scissor), so that
        llvmpipe compiles the program before the first frame with the lights on."""
        if self.count:
            self._draw(fbo, 1)

    def release(self) -> None:
        self.vao.release()
        self.vbo.release()
        self.program.release()
