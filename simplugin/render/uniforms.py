"""Uniform data as the shaders want it: float32 bytes, GL's column-major matrices, and
uniforms that a shader variant's compiler removed skipped instead of raising; and the scene
program's per-frame values (the frame constants, the ``Frame`` block)."""

from __future__ import annotations

import math

import moderngl
import numpy as np

from ..lighting import DAY_S, day_weight_at


def f4(m: np.ndarray) -> bytes:
    """A numpy row-major 4x4 as GL column-major float32 bytes."""
    return np.ascontiguousarray(np.asarray(m, np.float32).T).tobytes()


class Uniforms:
    """Writes a program's uniforms as float32 bytes; uniforms the GLSL compiler
    removed (unused in a variant of a shader) are skipped instead of raising."""

    def __init__(self, program: moderngl.Program):
        self._m: dict[str, moderngl.Uniform] = {}
        for name in program:
            member = program[name]
            if isinstance(member, moderngl.Uniform):
                self._m[name] = member

    def mat4(self, name: str, m: np.ndarray) -> None:
        if name in self._m:
            self._m[name].write(f4(m))

    def raw(self, name: str, data: bytes) -> None:
        if name in self._m:
            self._m[name].write(data)

    def vec(self, name: str, v) -> None:
        if name in self._m:
            self._m[name].write(np.asarray(v, np.float32).tobytes())

    def float(self, name: str, v: float) -> None:
        if name in self._m:
            self._m[name].value = float(v)


def frame_constants(rows: list | None, li) -> tuple[float, tuple[float, float, float]]:
    """The Eq. 6 weight and the ambient light ``Ipa`` of a frame: the same for every
    vertex and fragment, so computed here once per frame. ``Ipa`` is looked up in the
    ambient table as uploaded to the texture (float32), with the interpolation of
    ``shaders/include/timeofday.glsl`` and simplugin.lighting.ambient_at (linear in time
    between texel centres, wrapping at midnight; rows a and b cross-faded), times the
    weather exposure gain. Plain floats: a few microseconds, where the numpy oracle
    takes about a hundred (tests/test_frame_constants.py holds all three equal)."""
    if rows is None:
        raise ValueError("no ambient table: call set_ambient() first")
    t = float(li.t_local_s)
    top = len(rows) - 1
    ra, rb, mix = li.weather
    ra, rb = min(max(int(ra), 0), top), min(max(int(rb), 0), top)
    mix = float(mix) if mix > 0.0 else 0.0
    n = len(rows[0])
    x = t / DAY_S * n - 0.5
    i0 = math.floor(x)
    f = x - i0
    i0 %= n
    i1 = (i0 + 1) % n
    a0, a1, b0, b1 = rows[ra][i0], rows[ra][i1], rows[rb][i0], rows[rb][i1]
    g = float(li.ambient_gain)
    ipa = tuple(
        ((a0[c] * (1.0 - f) + a1[c] * f) * (1.0 - mix) + (b0[c] * (1.0 - f) + b1[c] * f) * mix) * g
        for c in range(3)
    )
    return day_weight_at(t, li.keyframes), ipa


def scene_uniform_bytes(rows, VP: np.ndarray, eye: np.ndarray, li) -> list[tuple[str, bytes]]:
    """The per-frame uniforms of scene.glsl as (name, float32 bytes), made once per frame
    and written to each program variant."""
    sd = np.asarray(li.sun_dir, np.float64)
    f32 = np.float32
    w, ipa = frame_constants(rows, li)
    vals = (
        ("u_eye", eye),
        ("u_w", w),
        ("u_ipa", ipa),
        ("u_sun_dir", sd / np.linalg.norm(sd)),
        ("u_ipd", li.ipd),
        ("u_ips", li.ips),
        ("u_fog_beta", li.fog_beta),
        ("u_fog_colour", li.fog_colour),
        ("u_fog_top", li.fog_top_m),
        ("u_moon_ambient", li.moon_ambient),
    )
    return [("m_viewproj", f4(VP))] + [(n, np.asarray(v, f32).tobytes()) for n, v in vals]


def frame_block(rows, VP: np.ndarray, eye: np.ndarray, li, fc=None) -> bytes:
    """The std140 bytes of scene.glsl's uniform block ``Frame`` for one frame (``fc``: its
    :func:`frame_constants`, if the caller has them)."""
    w, ipa = fc if fc is not None else frame_constants(rows, li)
    sd = np.asarray(li.sun_dir, np.float64)
    blk = np.zeros(16 + 28, np.float32)
    blk[:16] = np.asarray(VP, np.float64).T.ravel()
    blk[16:19], blk[19] = eye, li.fog_beta
    blk[20:23], blk[23] = sd / np.linalg.norm(sd), w
    blk[24:27], blk[27] = ipa, li.fog_top_m
    blk[28:31] = li.ipd
    blk[32:35] = li.ips
    blk[36:39] = li.fog_colour
    blk[40:43] = li.moon_ambient
    return blk.tobytes()
