"""Small mesh builders (boxes, planes, spheres) producing :class:`~simplugin.scene.model.Mesh`,
through trimesh where it has the primitive (the sphere: trimesh is in the ``build`` extra,
so boxes and planes, all the built-in test scene uses, do without it)."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .model import Mesh


def from_trimesh(tm: Any, material: int, name: str, uv: np.ndarray | None = None) -> Mesh:
    """A :class:`Mesh` from a trimesh mesh (its vertex normals; ``uv`` or the visual's UVs)."""
    if uv is None:
        uv = getattr(tm.visual, "uv", None)
    if uv is None:
        uv = np.zeros((len(tm.vertices), 2))
    return Mesh(
        name=name,
        positions=np.asarray(tm.vertices, np.float32),
        normals=np.asarray(tm.vertex_normals, np.float32),
        texcoords=np.asarray(uv, np.float32),
        indices=np.asarray(tm.faces, np.uint32),
        material=material,
    )


def plane(
    sx: float,
    sz: float,
    material: int,
    name: str = "plane",
    uv_repeat: tuple[float, float] = (1.0, 1.0),
    y: float = 0.0,
) -> Mesh:
    """A horizontal rectangle centred on the origin, normal +Y."""
    hx, hz = sx / 2, sz / 2
    pos = np.array([[-hx, y, hz], [hx, y, hz], [hx, y, -hz], [-hx, y, -hz]], np.float32)
    uv = np.array(
        [[0, 0], [uv_repeat[0], 0], [uv_repeat[0], uv_repeat[1]], [0, uv_repeat[1]]], np.float32
    )
    nrm = np.tile(np.array([0, 1, 0], np.float32), (4, 1))
    idx = np.array([[0, 1, 2], [0, 2, 3]], np.uint32)
    return Mesh(name, pos, nrm, uv, idx, material)


def quad(
    center: ArrayLike, right: ArrayLike, up: ArrayLike, material: int, name: str = "quad"
) -> Mesh:
    """A rectangle spanned by half-extent vectors ``right`` and ``up`` (normal = right x up)."""
    c, r, u = (np.asarray(a, np.float64) for a in (center, right, up))
    pos = np.array([c - r - u, c + r - u, c + r + u, c - r + u], np.float32)
    n = np.cross(r, u)
    n /= np.linalg.norm(n)
    nrm = np.tile(n.astype(np.float32), (4, 1))
    uv = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], np.float32)
    return Mesh(name, pos, nrm, uv, np.array([[0, 1, 2], [0, 2, 3]], np.uint32), material)


def box(
    size: tuple[float, float, float],
    material: int,
    name: str = "box",
    uv_scale: tuple[float, float] = (1.0, 1.0),
) -> Mesh:
    """An axis-aligned box with its base on y = 0, per-face normals and per-face UVs
    (walls: u along the wall, v up; the roof gets the texture's bottom-left corner)."""
    sx, sy, sz = size
    hx, hz = sx / 2, sz / 2
    faces = [  # (corner, edge-u, edge-v, normal, u length, v length)
        ((-hx, 0, hz), (sx, 0, 0), (0, sy, 0), (0, 0, 1), sx, sy),
        ((hx, 0, -hz), (-sx, 0, 0), (0, sy, 0), (0, 0, -1), sx, sy),
        ((hx, 0, hz), (0, 0, -sz), (0, sy, 0), (1, 0, 0), sz, sy),
        ((-hx, 0, -hz), (0, 0, sz), (0, sy, 0), (-1, 0, 0), sz, sy),
        ((-hx, sy, hz), (sx, 0, 0), (0, 0, -sz), (0, 1, 0), 0.0, 0.0),
    ]
    pos, nrm, uv, idx = [], [], [], []
    for i, (corner, edge_u, edge_v, n, lu, lv) in enumerate(faces):
        c, eu, ev = (np.asarray(a, float) for a in (corner, edge_u, edge_v))
        pos += [c, c + eu, c + eu + ev, c + ev]
        nrm += [n] * 4
        if lu == 0.0:
            uv += [(0.0, 0.0), (0.02, 0.0), (0.02, 0.02), (0.0, 0.02)]
        else:
            uu, vv = lu * uv_scale[0], lv * uv_scale[1]
            uv += [(0.0, 0.0), (uu, 0.0), (uu, vv), (0.0, vv)]
        b = 4 * i
        idx += [(b, b + 1, b + 2), (b, b + 2, b + 3)]
    return Mesh(
        name,
        np.asarray(pos, np.float32),
        np.asarray(nrm, np.float32),
        np.asarray(uv, np.float32),
        np.asarray(idx, np.uint32),
        material,
    )


def uv_sphere(
    radius: float, material: int, segments: int = 128, rings: int = 64, name: str = "sphere"
) -> Mesh:
    """A UV sphere with analytic normals (fine enough that interpolated normals are exact to 1e-4)."""
    from ..extras import need

    trimesh = need("trimesh", "a UV sphere")
    tm = trimesh.creation.uv_sphere(radius=radius, count=[rings, segments])
    v = np.asarray(tm.vertices, np.float64)
    n = v / np.linalg.norm(v, axis=1, keepdims=True)
    uv = np.stack(
        [
            0.5 + np.arctan2(n[:, 0], n[:, 2]) / (2 * np.pi),
            0.5 + np.arcsin(np.clip(n[:, 1], -1, 1)) / np.pi,
        ],
        1,
    )
    return Mesh(
        name,
        v.astype(np.float32),
        n.astype(np.float32),
        uv.astype(np.float32),
        np.asarray(tm.faces, np.uint32),
        material,
    )
