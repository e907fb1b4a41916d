"""Mesh building blocks: flat quads, boxes, lofted tubes and slabs, with atlas UVs.

Texture regions are given in atlas pixels ``(x0, y0, x1, y1)`` with ``y`` down from the
top of the image (as the textures are painted); UVs are produced in the project
convention (``v = 0`` at the bottom of the image).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike

from .paint import SIZE

Region = tuple[float, float, float, float]
Vec3 = tuple[float, float, float]
#: A slab's section: (origin, chord direction, chord, thickness direction, thickness).
Section = tuple[ArrayLike, ArrayLike, float, ArrayLike, float]


def uv_of(region: Region, s: float, t: float) -> tuple[float, float]:
    """Point (s, t) in [0, 1]^2 of a region (s right, t up) -> texture coordinates."""
    x0, y0, x1, y1 = region
    x = x0 + (x1 - x0) * s
    y = y1 + (y0 - y1) * t
    return x / SIZE, 1.0 - y / SIZE


class MeshBuilder:
    def __init__(self) -> None:
        self._p: list[np.ndarray] = []
        self._n: list[np.ndarray] = []
        self._uv: list[np.ndarray] = []
        self._i: list[np.ndarray] = []
        self._count = 0

    @property
    def vertex_count(self) -> int:
        return self._count

    @property
    def triangle_count(self) -> int:
        return sum(len(i) for i in self._i)

    def add(self, pos: ArrayLike, nrm: ArrayLike, uv: ArrayLike, tris: ArrayLike) -> None:
        pos = np.asarray(pos, np.float64).reshape(-1, 3)
        self._p.append(pos)
        self._n.append(np.asarray(nrm, np.float64).reshape(-1, 3))
        self._uv.append(np.asarray(uv, np.float64).reshape(-1, 2))
        self._i.append(np.asarray(tris, np.int64).reshape(-1, 3) + self._count)
        self._count += len(pos)

    def quad(
        self,
        p0: ArrayLike,
        p1: ArrayLike,
        p2: ArrayLike,
        p3: ArrayLike,
        region: Region,
        s: tuple[float, float] = (0.0, 1.0),
        t: tuple[float, float] = (0.0, 1.0),
    ) -> None:
        """Flat quad p0..p3 counter-clockwise seen from its front (p0 bottom-left,
        p1 bottom-right, p2 top-right, p3 top-left); ``s``/``t`` pick part of the region."""
        p = np.array([p0, p1, p2, p3], np.float64)
        n = np.cross(p[1] - p[0], p[2] - p[0])
        if np.linalg.norm(n) < 1e-12:
            n = np.cross(p[2] - p[0], p[3] - p[0])
        n = n / np.linalg.norm(n)
        uv = [
            uv_of(region, s[0], t[0]),
            uv_of(region, s[1], t[0]),
            uv_of(region, s[1], t[1]),
            uv_of(region, s[0], t[1]),
        ]
        self.add(p, np.tile(n, (4, 1)), uv, [[0, 1, 2], [0, 2, 3]])

    def box(self, lo: Vec3, hi: Vec3, faces: Mapping[str, Region], bottom: bool = False) -> None:
        """Axis-aligned box; ``faces`` maps "+x" "-x" "+z" "-z" "+y" ("-y") to a region;
        a face missing from ``faces`` is not built."""
        x0, y0, z0 = lo
        x1, y1, z1 = hi
        corners = {
            "+x": [(x1, y0, z1), (x1, y0, z0), (x1, y1, z0), (x1, y1, z1)],
            "-x": [(x0, y0, z0), (x0, y0, z1), (x0, y1, z1), (x0, y1, z0)],
            "+z": [(x0, y0, z1), (x1, y0, z1), (x1, y1, z1), (x0, y1, z1)],
            "-z": [(x1, y0, z0), (x0, y0, z0), (x0, y1, z0), (x1, y1, z0)],
            "+y": [(x0, y1, z1), (x1, y1, z1), (x1, y1, z0), (x0, y1, z0)],
            "-y": [(x0, y0, z0), (x1, y0, z0), (x1, y0, z1), (x0, y0, z1)],
        }
        for key, region in faces.items():
            if key == "-y" and not bottom:
                continue
            p0, p1, p2, p3 = corners[key]
            self.quad(p0, p1, p2, p3, region)

    def tube(
        self,
        stations: Sequence[tuple[float, float, float, float]],
        segments: int,
        region: Region,
        cap_front: Region | None = None,
        cap_back: Region | None = None,
        theta0: float = 0.0,
    ) -> None:
        """Lofted tube along local -Z. ``stations``: list of (z, y_centre, half_width,
        half_height). u runs along the tube (first station -> s=0), v around it, starting at
        the bottom (theta0=0) and going up the +X side."""
        k = len(stations)
        th = theta0 + np.linspace(0.0, 2 * math.pi, segments + 1)
        sx, sy = np.sin(th), -np.cos(th)  # theta=0 at the bottom, pi/2 at +X
        zs = np.array([s[0] for s in stations], float)
        span = zs.max() - zs.min() or 1.0
        pos, nrm, uv = [], [], []
        for z, yc, hw, hh in stations:
            px = hw * sx
            py = yc + hh * sy
            pos.append(np.stack([px, py, np.full_like(px, z)], axis=1))
            nx, ny = sx * (hh if hh > 0 else 1), sy * (hw if hw > 0 else 1)
            ln = np.hypot(nx, ny)
            ln[ln == 0] = 1
            nrm.append(np.stack([nx / ln, ny / ln, np.zeros_like(nx)], axis=1))
            s = (zs.max() - z) / span
            uv.append([uv_of(region, s, j / segments) for j in range(segments + 1)])
        pos_a = np.concatenate(pos)
        nrm_a = np.concatenate(nrm)
        uv_a = np.concatenate([np.asarray(u) for u in uv])
        tris = []
        m = segments + 1
        for i in range(k - 1):
            for j in range(segments):
                a, b = i * m + j, i * m + j + 1
                c, d = (i + 1) * m + j, (i + 1) * m + j + 1
                # station i is at larger z (further back) if z decreases along the list
                tris += [[a, c, d], [a, d, b]] if zs[i] > zs[i + 1] else [[a, d, c], [a, b, d]]
        self.add(pos_a, nrm_a, uv_a, tris)
        for cap, st, outward in (
            (cap_front, stations[-1], math.copysign(1.0, zs[-1] - zs[0])),
            (cap_back, stations[0], math.copysign(1.0, zs[0] - zs[-1])),
        ):
            if cap is None:
                continue
            z, yc, hw, hh = st
            ring = np.stack([hw * sx[:-1], yc + hh * sy[:-1], np.full(segments, z)], axis=1)
            p = np.concatenate([np.array([[0.0, yc, z]]), ring])
            n = np.tile([0.0, 0.0, outward], (len(p), 1))
            cu = [uv_of(cap, 0.5, 0.5)] + [
                uv_of(cap, 0.5 + 0.5 * sx[j], 0.5 - 0.5 * sy[j]) for j in range(segments)
            ]
            t = []
            for j in range(segments):
                a, b = 1 + j, 1 + (j + 1) % segments
                t.append([0, a, b] if outward > 0 else [0, b, a])
            self.add(p, n, cu, t)

    def slab(
        self,
        root: Section,
        tip: Section,
        profile: Sequence[tuple[float, float]],
        region: Region,
    ) -> None:
        """A wing-like slab from ``root`` to ``tip`` sections. Each section is
        ``(origin(3,), chord_dir(3,), chord, thickness_dir(3,), thickness)``; ``profile`` is
        a closed list of (chord fraction, thickness fraction) points."""
        sections = []
        for o0, cdir0, chord, tdir0, thick in (root, tip):
            o, cdir, tdir = (np.asarray(v, float) for v in (o0, cdir0, tdir0))
            sections.append([o + cdir * chord * c + tdir * thick * t for c, t in profile])
        pts = np.asarray(sections)  # (2, P, 3)
        span = np.asarray(tip[0], float) - np.asarray(root[0], float)
        flip = float(np.dot(np.cross(span, np.asarray(root[1], float)), root[3])) > 0
        npf = len(profile)
        for j in range(npf):
            k = (j + 1) % npf
            p0, p1, p2, p3 = pts[0, j], pts[0, k], pts[1, k], pts[1, j]
            c0, c1 = profile[j][0], profile[k][0]
            if flip:
                self._quad_uv(p0, p3, p2, p1, region, [(c0, 0), (c0, 1), (c1, 1), (c1, 0)])
            else:
                self._quad_uv(p0, p1, p2, p3, region, [(c0, 0), (c1, 0), (c1, 1), (c0, 1)])
        # tip cap
        for sec in (0, 1):
            ring = pts[sec]
            c = ring.mean(axis=0)
            for j in range(npf):
                k = (j + 1) % npf
                tri = np.asarray(
                    [c, ring[j], ring[k]] if (sec == 1) != flip else [c, ring[k], ring[j]]
                )
                n = np.cross(tri[1] - tri[0], tri[2] - tri[0])
                ln = np.linalg.norm(n)
                if ln < 1e-12:
                    continue
                self.add(tri, np.tile(n / ln, (3, 1)), [uv_of(region, 0.5, 1.0)] * 3, [[0, 1, 2]])

    def _quad_uv(
        self,
        p0: np.ndarray,
        p1: np.ndarray,
        p2: np.ndarray,
        p3: np.ndarray,
        region: Region,
        st: Sequence[tuple[float, float]],
    ) -> None:
        p = np.array([p0, p1, p2, p3], float)
        n = np.cross(p[1] - p[0], p[2] - p[0])
        if np.linalg.norm(n) < 1e-12:
            n = np.cross(p[2] - p[0], p[3] - p[0])
        ln = np.linalg.norm(n)
        if ln < 1e-12:
            return
        self.add(
            p, np.tile(n / ln, (4, 1)), [uv_of(region, s, t) for s, t in st], [[0, 1, 2], [0, 2, 3]]
        )

    def extend(self, other: MeshBuilder, matrix: np.ndarray | None = None) -> None:
        p, n, uv, i = other.arrays()
        if matrix is not None:
            p = p @ matrix[:3, :3].T + matrix[:3, 3]
            n = n @ np.linalg.inv(matrix[:3, :3])
            n /= np.linalg.norm(n, axis=1, keepdims=True)
        self.add(p, n, uv, i)

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        if not self._p:
            return (
                np.zeros((0, 3)),
                np.zeros((0, 3)),
                np.zeros((0, 2)),
                np.zeros((0, 3), np.int64),
            )
        return (
            np.concatenate(self._p),
            np.concatenate(self._n),
            np.concatenate(self._uv),
            np.concatenate(self._i),
        )


def placement(x: float, z: float, heading_deg: float = 0.0, y: float = 0.0) -> np.ndarray:
    """4x4 placing a model (nose along local -Z) at world (x, y, z) with a compass heading
    (0 = north, 90 = east)."""
    a = -math.radians(heading_deg)
    c, s = math.cos(a), math.sin(a)
    m = np.eye(4)
    m[0, 0], m[0, 2], m[2, 0], m[2, 2] = c, s, -s, c
    m[:3, 3] = (x, y, z)
    return m
