"""The background sky pass (shaders/sky.glsl; numpy oracle: simplugin.sky.sky_colour): the
frame's dome table as a float texture; a mesh of view directions (the dome) with the sky
evaluated per vertex, and over it fans around the sun and the moon evaluated per fragment;
both only on the pixels the scene left uncovered.

Per vertex, because the sky without the sun and the moon is smooth between the dome's
vertices (rings at the table's elevation nodes and half-way between them, 3.75 deg apart in
azimuth), and llvmpipe pays for every per-fragment operation: the pass alone costs 0.4x of
the per-fragment one at 1280x720 with the sun out of view, about the same with the sun's fan
filling the view, and a frame 0.86x (docs/performance.md, session 6). Within 2/255 of the
oracle over a 1,056-view sweep (the per-fragment pass: 1/255). ``SkyPass(dome=False)`` is
that per-fragment pass."""

from __future__ import annotations

import math
from dataclasses import dataclass

import moderngl
import numpy as np

from ..frame import LightingInputs
from ..sky.dome import DOME_N_ELEV, sky_fog_beta
from ..sky.oracle import moon_frame
from .instanced import INDIRECT_COMMAND
from .shaders import load_program
from .uniforms import Uniforms, f4

DOME_AZIMUTHS = 96
# the dome's rings, degrees: the table's elevation nodes above the horizon (v = sqrt(e / 90))
# and half-way (in v) between them; below it, dense at the horizon, one ring where the fade
# to the ground ends (up = -1/8)
_ABOVE = [90.0 * (k / 2 / (DOME_N_ELEV - 1)) ** 2 for k in range(2 * DOME_N_ELEV - 1)]
_BELOW = [-0.16, -0.64, -1.5, -2.6, -4.0, -5.6, -math.degrees(math.asin(0.125)), -10.0, -20.0,
          -45.0, -90.0]  # fmt: skip
DOME_RINGS_DEG = tuple(sorted(_BELOW + _ABOVE))
# the caps drawn per fragment: the sun's glow (pow(c, 400) under 5e-6 beyond 14.07 deg) and
# the moon's disc (0.28 deg), a little wider; fans of CAP_SIDES circumscribing the circle
SUN_CAP_DEG = 14.2
MOON_CAP_DEG = 0.3
CAP_SIDES = 32
# how far the sun or the moon may move from the centre of its fan before the fan is made
# again: a fan is wider than what it must cover by 0.13 deg (sun) and 0.02 deg (moon)
CAP_SLACK_DEG = {SUN_CAP_DEG: 0.05, MOON_CAP_DEG: 0.01}
DOME_SECTORS = 32  # azimuth sectors, each cut into elevation bands: the chunks culled
DOME_BANDS_DEG = (-90.0, -10.0, 0.0, 3.0, 10.0, 20.0, 35.0, 60.0, 90.0)


@dataclass(frozen=True)
class DomeMesh:
    """The dome's unit directions, its triangles in chunks (one azimuth sector by one
    elevation band each, contiguous in ``indices``), and each chunk's bounding cone."""

    vertices: np.ndarray  # (n, 3) float32
    indices: np.ndarray  # (m * 3,) uint32
    first: np.ndarray  # (k,) first index of each chunk
    count: np.ndarray  # (k,) index count of each chunk
    axis: np.ndarray  # (k, 3) unit
    sin_radius: np.ndarray  # (k,) sine of the cone's half-angle (1 for half-angles >= 90 deg)

    def visible_runs(self, viewproj: np.ndarray) -> list[tuple[int, int]]:
        """(first, count) runs of the chunks that a view of ``viewproj`` can see: a chunk's
        cone in view (:func:`cones_in_view`)."""
        inside = cones_in_view(viewproj, self.axis, self.sin_radius)
        return _runs(
            list(zip(self.first[inside].tolist(), self.count[inside].tolist(), strict=True))
        )


def dome_mesh() -> DomeMesh:
    """The dome: DOME_AZIMUTHS columns by the rings of DOME_RINGS_DEG, in chunks."""
    rings = np.asarray(DOME_RINGS_DEG)
    el = np.radians(rings)[:, None]
    az = np.linspace(0.0, 2.0 * math.pi, DOME_AZIMUTHS + 1)[None, :]
    v = np.stack(
        [np.cos(el) * np.sin(az), np.sin(el) * np.ones_like(az), -np.cos(el) * np.cos(az)], -1
    ).reshape(-1, 3)
    na = DOME_AZIMUTHS + 1
    per_sector = DOME_AZIMUTHS // DOME_SECTORS
    chunks, first, count, axes, sines = [], [], [], [], []
    at = 0
    for sec in range(DOME_SECTORS):
        cols = np.arange(sec * per_sector, (sec + 1) * per_sector)
        for lo, hi in zip(DOME_BANDS_DEG[:-1], DOME_BANDS_DEG[1:], strict=True):
            rows = np.flatnonzero((rings[:-1] >= lo) & (rings[:-1] < hi))  # by the lower ring
            r, a = np.meshgrid(rows, cols, indexing="ij")
            i0 = (r * na + a).ravel()
            i1, i2, i3 = i0 + 1, i0 + na, i0 + na + 1
            tri = np.concatenate([np.stack([i0, i2, i1], -1), np.stack([i1, i2, i3], -1)]).ravel()
            used = v[np.unique(tri)]
            centre = used.mean(axis=0)
            norm = np.linalg.norm(centre)
            centre = centre / norm if norm > 1e-9 else np.array([0.0, 1.0, 0.0])
            cos_r = float(np.min(used @ centre))
            chunks.append(tri)
            first.append(at)
            count.append(len(tri))
            axes.append(centre)
            sines.append(1.0 if cos_r <= 0.0 else math.sqrt(max(1.0 - cos_r * cos_r, 0.0)))
            at += len(tri)
    return DomeMesh(
        v.astype(np.float32),
        np.concatenate(chunks).astype(np.uint32),
        np.asarray(first),
        np.asarray(count),
        np.asarray(axes),
        np.asarray(sines),
    )


def _unit(v) -> tuple[float, float, float]:
    x, y, z = (float(c) for c in v)
    n = math.sqrt(x * x + y * y + z * z)
    return (x / n, y / n, z / n)


def _side_planes(viewproj: np.ndarray) -> list[tuple[float, float, float]]:
    """The unit normals of the frustum's four side planes (:func:`cones_in_view`'s), floats."""
    m = np.asarray(viewproj, np.float64).tolist()
    out = []
    for row, sign in ((0, 1.0), (0, -1.0), (1, 1.0), (1, -1.0)):
        a, b, c = (m[3][k] + sign * m[row][k] for k in range(3))
        n = math.sqrt(a * a + b * b + c * c)
        out.append((a / n, b / n, c / n))
    return out


def _cone_in(sides: list, axis: tuple[float, float, float], sin_radius: float) -> bool:
    """:func:`cones_in_view` of one cone, given :func:`_side_planes`."""
    return all(n[0] * axis[0] + n[1] * axis[1] + n[2] * axis[2] >= -sin_radius for n in sides)


def _runs(ranges: list[tuple[int, int]]) -> list[tuple[int, int]]:
    """(first, count) ranges with the adjacent ones merged."""
    out: list[tuple[int, int]] = []
    for f, c in ranges:
        if out and out[-1][0] + out[-1][1] == f:
            out[-1] = (out[-1][0], out[-1][1] + c)
        else:
            out.append((f, c))
    return out


def cap_fan(centre, radius_deg: float, sides: int = CAP_SIDES) -> np.ndarray:
    """(sides * 3, 3) directions: triangles of a fan around ``centre`` whose great-circle
    edges stay outside the circle of ``radius_deg`` (the polygon circumscribes it)."""
    c = np.asarray(centre, np.float64)
    c = c / np.linalg.norm(c)
    e1 = np.cross(c, (0.0, 1.0, 0.0) if abs(c[1]) < 0.9 else (1.0, 0.0, 0.0))
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(c, e1)
    t = math.tan(math.radians(radius_deg)) / math.cos(math.pi / sides)
    phi = np.linspace(0.0, 2.0 * math.pi, sides + 1)
    ring = c + t * (np.cos(phi)[:, None] * e1 + np.sin(phi)[:, None] * e2)
    tri = np.empty((sides, 3, 3))
    tri[:, 0], tri[:, 1], tri[:, 2] = c, ring[:-1], ring[1:]
    return tri.reshape(-1, 3)


def cones_in_view(viewproj: np.ndarray, axes: np.ndarray, sin_radius: np.ndarray) -> np.ndarray:
    """Per cone of directions (unit ``axes`` (k, 3), ``sin_radius`` (k,) the sine of each
    half-angle, 1 from 90 deg up): whether it can show in the view, i.e. is not entirely
    behind one of the frustum's four side planes. Those pass through the eye, so a direction
    d is inside a plane where n . d >= 0, and a cone entirely behind it where
    n . axis < -sin(half-angle)."""
    from .gpu import frustum_planes

    n = frustum_planes(viewproj)[:4, :3]
    return np.all(np.asarray(axes) @ n.T >= -np.asarray(sin_radius)[:, None], axis=1)


def screen_directions(viewproj: np.ndarray) -> np.ndarray:
    """(3, 3) float32: the view directions at the corners of a full-screen triangle (near
    plane to far plane through each; at infinity they project back onto the corners)."""
    inv = np.linalg.inv(np.asarray(viewproj, np.float64))
    p = np.array([[-1.0, -1.0], [3.0, -1.0], [-1.0, 3.0]])
    near = np.c_[p, -np.ones(3), np.ones(3)] @ inv.T
    far = np.c_[p, np.ones(3), np.ones(3)] @ inv.T
    return (far[:, :3] / far[:, 3:] - near[:, :3] / near[:, 3:]).astype(np.float32)


class SkyPass:
    """``SkyPass(ctx)``, then ``draw(VP, inputs, eye, view_key)`` once per frame.

    ``dome=False`` evaluates every pixel per fragment instead (one full-screen triangle of
    the cap program): the reference the dome is held to, and the A/B's other side
    (``simplugin bench --ab base R:sky_dome=false``)."""

    def __init__(self, ctx: moderngl.Context, dome: bool = True, mdi: bool = False):
        self.ctx = ctx
        self.per_vertex = bool(dome)
        self.mdi = bool(mdi)  # the dome's chunks in one multi-draw-indirect call (GL 4.3)
        self.program = load_program(ctx, "sky.glsl", ("DOME",))
        self.cap_program = load_program(ctx, "sky.glsl")
        self.dome = dome_mesh()
        self._dome_vbo = ctx.buffer(self.dome.vertices.tobytes())
        self._dome_ibo = ctx.buffer(self.dome.indices.tobytes())
        self._indirect = ctx.buffer(reserve=len(self.dome.first) * 4 * INDIRECT_COMMAND)
        self._runs_key: bytes | None = None
        self._runs: list[tuple[int, int]] = []
        self._screen: np.ndarray | None = None
        self.vao = ctx.vertex_array(
            self.program, [(self._dome_vbo, "3f", "in_dir")], self._dome_ibo, index_element_size=4
        )
        self._cap_vbo = ctx.buffer(reserve=2 * CAP_SIDES * 3 * 12)
        self.cap_vao = ctx.vertex_array(self.cap_program, [(self._cap_vbo, "3f", "in_dir")])
        self._caps_key: object = None  # what the cap buffer holds: "fans", "screen" or None
        self._fans: list = []  # (unit centre, radius) of each fan in it
        self._fans_view: bytes | None = None  # the view its visible fans were found for
        self._cap_draws: list[tuple[int, int]] = []  # (first vertex, count) to draw
        self._u = Uniforms(self.program)
        self._cu = Uniforms(self.cap_program)
        self._tex: moderngl.Texture | None = None
        self._src: object = None  # what the texture was made from (identity or values)
        self._tex_uniforms: tuple = (None, ())  # (table size, its uniforms' bytes)
        self._fog_beta: tuple = (None, b"")  # (the weather's fog beta, the sky's, as bytes)

    def texture(self, li: LightingInputs) -> moderngl.Texture:
        """The frame's sky table as a linear-filtered float texture (uploaded on change)."""
        src = li.sky
        if src is None:
            key = (tuple(np.asarray(li.zenith, float)), tuple(np.asarray(li.horizon, float)))
            if self._tex is not None and self._src == key:
                return self._tex
            from ..sky import gradient_dome

            data, self._src = gradient_dome(li.zenith, li.horizon), key
        else:
            if self._tex is not None and self._src is src:
                return self._tex
            data, self._src = np.ascontiguousarray(src, np.float32), src
        ne, ng = data.shape[:2]
        if self._tex is None or self._tex.size != (ng, ne):
            if self._tex is not None:
                self._tex.release()
            # RGBA, not RGB: llvmpipe filters 16-byte texels faster (sky pass 7 % cheaper,
            # docs/performance.md)
            self._tex = self.ctx.texture((ng, ne), 4, dtype="f4")
            self._tex.repeat_x = self._tex.repeat_y = False
        rgba = np.ones((ne, ng, 4), np.float32)
        rgba[..., :3] = data[..., :3]
        self._tex.write(rgba.tobytes())
        return self._tex

    def draw(
        self,
        VP: np.ndarray,
        li: LightingInputs,
        eye: np.ndarray,
        view_key: bytes,
        part: tuple[int, int] | None = None,
    ) -> int:
        """The dome, then the caps of the sun and the moon where they are up (the caller sets
        the depth test so that both cover only the pixels still at the far plane). Returns
        the draw calls made. ``part`` (i, k): every k-th chunk of the dome in view from the
        i-th, and the caps with the last (a static layer's refresh, render/staticlayer.py)."""
        tex = self.texture(li)
        tex.use(3)
        if self._runs_key != view_key:  # a still camera keeps its chunks
            self._runs = self.dome.visible_runs(VP) if self.per_vertex else []
            self._screen = None if self.per_vertex else screen_directions(VP)
            self._runs_key = view_key
            if self._caps_key == "screen":  # its corners follow the view; the fans do not
                self._caps_key = None
            if self.mdi and self._runs:
                cmd = np.zeros((len(self._runs), INDIRECT_COMMAND), np.uint32)
                r = np.asarray(self._runs, np.int64)
                cmd[:, 0], cmd[:, 1], cmd[:, 2] = r[:, 1], 1, r[:, 0]
                self._indirect.write(cmd.tobytes())
        caps = (
            self._cap_vertices(li, VP, view_key)
            if self._screen is None
            else self._screen_vertices(self._screen)
        )
        if self._fog_beta[0] != li.fog_beta:
            self._fog_beta = (li.fog_beta, np.float32(sky_fog_beta(li.fog_beta)).tobytes())
        data = [
            ("m_viewproj", f4(VP)),
            *self._texture_uniforms(tex.size),
            *((k, np.asarray(v, np.float32).tobytes()) for k, v in (
                ("u_ground", li.ground), ("u_sun_dir", li.sun_dir), ("u_eye", eye),
                ("u_fog_colour", li.fog_colour), ("u_fog_top", li.fog_top_m),
            )),
            ("u_fog_beta", self._fog_beta[1]),
        ]  # fmt: skip
        # the uniforms of each program that draws this frame
        for u in (self._u, self._cu) if caps else (self._u,):
            for k, b in data:
                u.raw(k, b)
        calls = self._draw_dome(part)
        if not caps or (part is not None and part[0] != part[1] - 1):
            return calls
        u = self._cu
        u.vec("u_sun_colour", li.sun_colour)
        towards, across = moon_frame(li.moon_dir, li.sun_dir)
        u.vec("u_moon_dir", li.moon_dir)
        u.vec("u_moon_colour", li.moon_colour)
        u.vec("u_moon_towards", towards)
        u.vec("u_moon_across", across)
        u.float("u_moon_phase", li.moon_phase)
        for first, count in self._cap_draws:
            self.cap_vao.render(moderngl.TRIANGLES, vertices=count, first=first)
        return calls + len(self._cap_draws)

    def _texture_uniforms(self, size: tuple[int, int]) -> tuple:
        """The uniforms that place texel centres for a table of ``size``, as bytes."""
        if self._tex_uniforms[0] != size:
            n = np.array(size, np.float64)
            self._tex_uniforms = (size, (
                ("u_sky", np.int32(3).tobytes()),
                ("u_sky_scale", ((n - 1.0) / n).astype(np.float32).tobytes()),
                ("u_sky_offset", (0.5 / n).astype(np.float32).tobytes()),
            ))  # fmt: skip
        return self._tex_uniforms[1]

    def _draw_dome(self, part: tuple[int, int] | None = None) -> int:
        if not self._runs:
            return 0
        if part is not None:  # a few chunks: a call each
            runs = self._runs[part[0] :: part[1]]
            for first, count in runs:
                self.vao.render(moderngl.TRIANGLES, vertices=count, first=first)
            return len(runs)
        if self.mdi:
            self.vao.render_indirect(self._indirect, moderngl.TRIANGLES, len(self._runs))
            return 1
        for first, count in self._runs:
            self.vao.render(moderngl.TRIANGLES, vertices=count, first=first)
        return len(self._runs)

    def _screen_vertices(self, corners: np.ndarray) -> int:
        """``dome=False``: the full-screen triangle in the cap buffer."""
        if self._caps_key != "screen":
            self._cap_vbo.write(corners.tobytes())
            self._caps_key = "screen"
            self._fans = []  # the buffer no longer holds them
        self._cap_draws = [(0, 3)]
        return 3

    def _cap_vertices(self, li: LightingInputs, VP: np.ndarray, view_key: bytes) -> int:
        """The fans of the sun (if it shines) and the moon (if it shows) in the cap buffer,
        made again when one came up or set, or moved more than CAP_SLACK_DEG from its
        fan's centre; the ones the view can see go into ``_cap_draws`` (worked out again
        when the view changes). Returns their vertex count."""
        # plain floats: this runs every frame, where a dozen numpy calls on 3-vectors took
        # 0.25 ms of a moving view's frame (docs/performance.md, session 14)
        caps: list[tuple[tuple[float, float, float], float]] = []
        if any(float(c) > 0.0 for c in li.sun_colour):
            caps.append((_unit(li.sun_dir), SUN_CAP_DEG))
        if any(float(c) > 0.0 for c in li.moon_colour):
            caps.append((_unit(li.moon_dir), MOON_CAP_DEG))
        if not self._fans_hold(caps):
            self._fans = caps
            if caps:
                fans = np.concatenate([cap_fan(c, r) for c, r in caps])
                self._cap_vbo.write(fans.astype(np.float32).tobytes())
            self._caps_key, self._fans_view = "fans", None
        if self._fans_view != view_key:
            n = CAP_SIDES * 3
            sides = _side_planes(VP)
            self._cap_draws = _runs([
                (i * n, n) for i, (c, r) in enumerate(self._fans)
                if _cone_in(sides, c, math.sin(math.radians(r)))
            ])  # fmt: skip
            self._fans_view = view_key
        return sum(count for _, count in self._cap_draws)

    def _fans_hold(self, caps: list) -> bool:
        """Whether the fans in the buffer still cover ``caps`` ((unit direction, radius))."""
        if self._caps_key != "fans" or len(caps) != len(self._fans):
            return False
        for (u, r), (c, built) in zip(caps, self._fans, strict=True):
            dot = u[0] * c[0] + u[1] * c[1] + u[2] * c[2]
            if r != built or dot < math.cos(math.radians(CAP_SLACK_DEG[r])):
                return False
        return True

    def release(self) -> None:
        for obj in (self._tex, self.vao, self.cap_vao, self._dome_vbo, self._dome_ibo, self._indirect,
                    self._cap_vbo, self.program, self.cap_program):  # fmt: skip
            if obj is not None:
                obj.release()
