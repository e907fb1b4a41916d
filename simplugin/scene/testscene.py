"""The small built-in test scene: a few textured boxes with lit windows on a ground
plane with an apron lamp pool. Textures are procedural and deterministic, every
material has a day and a night texture (256 px), as the real airport does."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .model import Airport, Camera, Material, Mover, Node, Scene
from .primitives import box, plane

TEX = 256


def _facade(
    rng: np.random.Generator, base: ArrayLike, lit_fraction: float
) -> tuple[np.ndarray, np.ndarray]:
    day = np.empty((TEX, TEX, 4), np.uint8)
    day[..., :3] = base
    day[..., 3] = 255
    night = np.zeros_like(day)
    night[..., :3] = (np.asarray(base) * 0.04).astype(np.uint8)
    night[..., 3] = 255
    # 8 x 8 windows per texture repeat
    cell = TEX // 8
    for r in range(8):
        for c in range(8):
            y0, x0 = r * cell + 6, c * cell + 6
            y1, x1 = y0 + cell - 14, x0 + cell - 12
            day[y0:y1, x0:x1, :3] = (40, 58, 78)
            if rng.random() < lit_fraction:
                night[y0:y1, x0:x1, :3] = (255, 214, 140)
            else:
                night[y0:y1, x0:x1, :3] = (6, 8, 12)
    return day, night


def _ground() -> tuple[np.ndarray, np.ndarray]:
    yy, xx = np.mgrid[0:TEX, 0:TEX] / TEX
    day = np.empty((TEX, TEX, 4), np.uint8)
    day[..., :3] = 96
    day[..., 3] = 255
    stripe = (np.abs(xx - 0.5) < 0.006) & ((yy * 16) % 1 < 0.6)
    day[stripe, :3] = (235, 200, 40)
    night = np.zeros_like(day)
    night[..., 3] = 255
    # One lamp pool: inverse-square fall-off with the cosine term, lamp 0.08 of the side above.
    d2 = (xx - 0.3) ** 2 + (yy - 0.35) ** 2 + 0.08**2
    e = (0.08 / np.sqrt(d2)) / d2 * 0.08**2  # cos / r^2, 1.0 right under the lamp
    night[..., 0] = np.clip(e * 230, 0, 255).astype(np.uint8)
    night[..., 1] = np.clip(e * 190, 0, 255).astype(np.uint8)
    night[..., 2] = np.clip(e * 120, 0, 255).astype(np.uint8)
    night[stripe, :3] = np.maximum(night[stripe, :3], (70, 60, 10))
    return day, night


def _vehicle() -> tuple[np.ndarray, np.ndarray]:
    day = np.full((TEX, TEX, 4), 255, np.uint8)
    day[..., :3] = (230, 190, 30)
    night = np.zeros_like(day)
    night[..., 3] = 255
    night[:, : TEX // 6, :3] = (255, 255, 230)  # headlights band
    return day, night


def build_test_scene(seed: int = 7) -> Scene:
    rng = np.random.default_rng(seed)
    d1, n1 = _facade(rng, (200, 196, 186), 0.45)
    d2, n2 = _facade(rng, (150, 160, 175), 0.3)
    gd, gn = _ground()
    vd, vn = _vehicle()
    materials = [
        Material("ground", gd, gn, ka=1.0, kd=1.0, ks=0.05, shininess=16),
        Material("facade_a", d1, n1, ka=1.0, kd=1.0, ks=0.2, shininess=48),
        Material("facade_b", d2, n2, ka=1.0, kd=1.0, ks=0.2, shininess=48),
        Material("vehicle", vd, vn, ka=1.0, kd=1.0, ks=0.5, shininess=64),
    ]
    meshes = [
        plane(400, 400, 0, "ground"),
        box((60, 24, 30), 1, "terminal", uv_scale=(1 / 30, 1 / 12)),
        box((20, 40, 20), 2, "tower", uv_scale=(1 / 10, 1 / 10)),
        box((30, 12, 40), 2, "hangar", uv_scale=(1 / 15, 1 / 6)),
        box((6, 3, 3), 3, "vehicle"),
    ]

    def at(x: float, z: float) -> np.ndarray:
        m = np.eye(4)
        m[0, 3], m[2, 3] = x, z
        return m

    nodes = [
        Node("ground", 0),
        Node("terminal", 1, at(-20, -40)),
        Node("tower", 2, at(50, -60)),
        Node("hangar", 3, at(-70, 20)),
        Node("vehicle", 4, mover="vehicle"),
    ]

    def vehicle_path(t: float, period: float = 40.0) -> np.ndarray:
        a = 2 * np.pi * ((t % period) / period)
        m = np.eye(4)
        c, s = np.cos(a), np.sin(a)
        m[:3, :3] = [[c, 0, s], [0, 1, 0], [-s, 0, c]]
        m[0, 3], m[2, 3] = 35 * np.sin(a), 35 * np.cos(a)
        return m

    movers = {"vehicle": Mover("vehicle", "vehicle", vehicle_path, 40.0)}
    cameras = [
        Camera(
            "tower_cab", np.array([60.0, 45.0, 90.0]), np.array([-10.0, 5.0, -30.0]), yfov_deg=50
        ),
        Camera("overview", np.array([0.0, 220.0, 220.0]), np.array([0.0, 0.0, -10.0]), yfov_deg=45),
    ]
    return Scene(
        materials, meshes, nodes, cameras, movers, Airport(), source="<built-in test scene>"
    )
