"""The in-memory scene: what loaders produce and the renderer consumes.

Conventions (the whole project uses them):

* World axes follow glTF: metres, right-handed, **+Y up**. The airport is laid out
  with **+X east** and **-Z north** (so +Z is south). ``enu_to_world`` converts.
* Images are ``numpy`` arrays ``(H, W, 4) uint8``, sRGB-encoded, **row 0 at the top**
  (as a PNG is stored). Texture coordinates are in the OpenGL/trimesh convention:
  ``v = 0`` at the *bottom* of the image (a glTF loader flips glTF's ``v``).
* Every material has a day texture (glTF ``baseColorTexture``: the albedo) and a
  night texture (glTF ``emissiveTexture``: the object at night with its local lights
  baked in).
* A mover's placement is a pure function of the simulation time in seconds
  (paths loop), so a render at a given time is always the same.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np


def enu_to_world(e: float, n: float, u: float) -> np.ndarray:
    """East/North/Up metres (or a direction) to world coordinates (+X east, +Y up, -Z north)."""
    return np.array([e, u, -n], dtype=np.float64)


@dataclass
class Material:
    name: str
    day: np.ndarray  # (H, W, 4) uint8 sRGB, row 0 = top
    night: np.ndarray  # (H, W, 4) uint8 sRGB, row 0 = top
    ka: float = 1.0  # ambient reflection coefficient (Eq. 5)
    kd: float = 1.0  # diffuse reflection coefficient
    ks: float = 0.1  # specular reflection coefficient
    shininess: float = 32.0  # Blinn-Phong exponent n
    # drawn from both sides (glTF doubleSided; AC3D SURF 0x20): the renderer culls back
    # faces, so it draws these triangles a second time, reversed, with flipped normals
    double_sided: bool = False


@dataclass
class Mesh:
    name: str
    positions: np.ndarray  # (N, 3) float32, in the node's local frame
    normals: np.ndarray  # (N, 3) float32, unit length
    texcoords: np.ndarray  # (N, 2) float32, v = 0 at image bottom
    indices: np.ndarray  # (M, 3) uint32 triangles
    material: int  # index into Scene.materials

    @property
    def triangle_count(self) -> int:
        return int(len(self.indices))


@dataclass
class Node:
    """A placed mesh. Static nodes have ``mover is None`` and sit at ``matrix``.

    A moving node sits at ``movers[mover].transform_at(t) @ matrix``: ``matrix`` is
    then the node's offset in the mover's own frame (often the identity).

    A static node may have ``lods``: the same object with fewer triangles, drawn at
    the node's ``matrix`` where the renderer's pixel-error rule allows.
    """

    name: str
    mesh: int  # index into Scene.meshes
    matrix: np.ndarray = field(default_factory=lambda: np.eye(4))  # local -> world (static)
    mover: str | None = None  # name of the Mover that carries this node, if it moves
    # Coarser levels of detail of a static node (glTF MSFT_lod), finest first:
    # (mesh index, deviation from ``mesh`` in metres, see simplugin.scene.lod).
    lods: tuple[tuple[int, float], ...] = ()


@dataclass
class Mover:
    """A moving object (vehicle, aircraft). ``transform_at(t)`` -> (4, 4) local -> world."""

    name: str
    kind: str  # "aircraft" | "vehicle" | ...
    transform_at: Callable[[float], np.ndarray]
    period_s: float  # the path loops with this period


@dataclass
class Camera:
    name: str
    eye: np.ndarray  # (3,) world position
    target: np.ndarray  # (3,) world point looked at
    up: np.ndarray = field(default_factory=lambda: np.array([0.0, 1.0, 0.0]))
    yfov_deg: float = 45.0
    znear: float = 0.5
    zfar: float = 20000.0

    def view_matrix(self) -> np.ndarray:
        """World -> camera (OpenGL: camera looks down -Z)."""
        # plain floats: this runs every frame, where numpy's per-call cost on 3-vectors
        # would dominate
        ex, ey, ez = map(float, self.eye)
        tx, ty, tz = map(float, self.target)
        ux, uy, uz = map(float, self.up)
        fx, fy, fz = tx - ex, ty - ey, tz - ez
        n = math.sqrt(fx * fx + fy * fy + fz * fz)
        fx, fy, fz = fx / n, fy / n, fz / n
        sx, sy, sz = fy * uz - fz * uy, fz * ux - fx * uz, fx * uy - fy * ux  # f x up
        n = math.sqrt(sx * sx + sy * sy + sz * sz)
        sx, sy, sz = sx / n, sy / n, sz / n
        vx, vy, vz = sy * fz - sz * fy, sz * fx - sx * fz, sx * fy - sy * fx  # s x f
        return np.array(
            [
                [sx, sy, sz, -(sx * ex + sy * ey + sz * ez)],
                [vx, vy, vz, -(vx * ex + vy * ey + vz * ez)],
                [-fx, -fy, -fz, fx * ex + fy * ey + fz * ez],
                [0.0, 0.0, 0.0, 1.0],
            ]
        )

    def projection_matrix(self, aspect: float) -> np.ndarray:
        f = 1.0 / np.tan(np.radians(self.yfov_deg) / 2.0)
        n, fa = self.znear, self.zfar
        m = np.zeros((4, 4))
        m[0, 0], m[1, 1] = f / aspect, f
        m[2, 2], m[2, 3] = (fa + n) / (n - fa), 2 * fa * n / (n - fa)
        m[3, 2] = -1.0
        return m


@dataclass
class Airport:
    """Where the scene is on Earth (for the sun) and its clock (for local times)."""

    name: str = "simplugin airport"
    icao: str = "LOWW"
    lat: float = 48.1103
    lon: float = 16.5697
    elevation_m: float = 183.0
    timezone: str = "Europe/Vienna"


@dataclass
class Scene:
    materials: list[Material]
    meshes: list[Mesh]
    nodes: list[Node]
    cameras: list[Camera]
    movers: dict[str, Mover] = field(default_factory=dict)
    airport: Airport = field(default_factory=Airport)
    source: str = "<memory>"  # file it came from
    lights: list[Any] = field(default_factory=list)  # simplugin.scene.lights.LightGroup

    @property
    def triangle_count(self) -> int:
        return sum(self.meshes[n.mesh].triangle_count for n in self.nodes)

    def camera(self, name: str | None) -> Camera:
        if name is None:
            return self.cameras[0]
        for c in self.cameras:
            if c.name == name:
                return c
        raise ValueError(
            f"no camera {name!r} in {self.source}; have: {', '.join(c.name for c in self.cameras)}"
        )
