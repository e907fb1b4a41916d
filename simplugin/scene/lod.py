"""Levels of detail: how far a simplified mesh departs from the full one.

A scene node may carry coarser alternatives of its mesh (glTF ``MSFT_lod``). The
renderer uses a coarser level where its **deviation** from the full mesh, in metres,
projects to at most half a pixel (``simplugin.render.meshdata.LOD_MAX_PIXELS``). The
deviation is a symmetric Hausdorff distance between the two surfaces, estimated at
sample points (every vertex, edge midpoint and face centroid of each mesh) against
the other mesh's triangles.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree
from trimesh.triangles import closest_point


def _samples(pos: np.ndarray, tris: np.ndarray) -> np.ndarray:
    t = pos[tris]  # (T, 3, 3)
    mids = (t + np.roll(t, -1, axis=1)) * 0.5
    return np.concatenate([pos, mids.reshape(-1, 3), t.mean(axis=1)])


def _one_way(points: np.ndarray, pos: np.ndarray, tris: np.ndarray) -> float:
    """Largest distance from ``points`` to the surface (pos, tris), exact per point.

    The nearest vertex of the surface bounds each point's distance from above, so only
    triangles whose centroid lies within that bound plus the largest triangle radius
    can hold a closer point: those are the candidates, found with a k-d tree.
    """
    tri = pos[tris]  # (T, 3, 3)
    cent = tri.mean(axis=1)
    radius = float(np.linalg.norm(tri - cent[:, None], axis=2).max())
    bound, _ = cKDTree(pos[np.unique(tris)]).query(points)
    cand = cKDTree(cent).query_ball_point(points, bound + radius + 1e-9)
    rows = np.repeat(np.arange(len(points)), [len(c) for c in cand])
    cols = np.concatenate([np.asarray(c, np.int64) for c in cand])
    best = np.array(bound, np.float64)
    for lo in range(0, len(rows), 200_000):
        r, c = rows[lo : lo + 200_000], cols[lo : lo + 200_000]
        d = np.linalg.norm(closest_point(tri[c], points[r]) - points[r], axis=1)
        np.minimum.at(best, r, d)
    return float(best.max())


def surface_deviation(
    pos_a: np.ndarray, tris_a: np.ndarray, pos_b: np.ndarray, tris_b: np.ndarray
) -> float:
    """Symmetric Hausdorff distance (metres) between two triangle meshes, estimated at
    the vertices, edge midpoints and face centroids of both."""
    pos_a, pos_b = np.asarray(pos_a, np.float64), np.asarray(pos_b, np.float64)
    tris_a, tris_b = np.asarray(tris_a, np.int64), np.asarray(tris_b, np.int64)
    if len(tris_a) == 0 or len(tris_b) == 0:
        raise ValueError("surface_deviation needs two meshes with triangles")
    return max(
        _one_way(_samples(pos_a, tris_a), pos_b, tris_b),
        _one_way(_samples(pos_b, tris_b), pos_a, tris_a),
    )
