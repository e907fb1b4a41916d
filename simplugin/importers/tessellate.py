"""Triangulation of the ground's polygons (east/north metres), with shapely's
constrained Delaunay triangulation (GEOS), in tiles of ``TILE`` metres."""

from __future__ import annotations

import math

import numpy as np
import shapely
from shapely.geometry import box

TILE = 400.0  # m: the ground is triangulated in tiles of this size


def _empty() -> tuple[np.ndarray, np.ndarray]:
    return np.zeros((0, 2)), np.zeros((0, 3), np.int64)


def _triangle_arrays(tris) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and triangles of shapely triangle polygons, counter-clockwise seen from
    above (east/north); degenerate ones dropped."""
    if len(tris) == 0:
        return _empty()
    c = shapely.get_coordinates(tris).reshape(-1, 4, 2)[:, :3]
    a, b, d = c[:, 0], c[:, 1], c[:, 2]
    cross = (b[:, 0] - a[:, 0]) * (d[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (d[:, 0] - a[:, 0])
    keep = np.abs(cross) > 1e-9
    c = c[keep]
    flip = cross[keep] < 0
    c[flip] = c[flip][:, [0, 2, 1]]
    return c.reshape(-1, 2), np.arange(len(c) * 3, dtype=np.int64).reshape(-1, 3)


def _tiles(geom) -> list:
    """``geom`` cut into TILE-metre tiles (no triangle spans more than one tile: the
    renderer culls static geometry by cells, and a kilometre-long sliver would be culled
    with its cell); ``[geom]`` when it fits one."""
    e0, n0, e1, n1 = geom.bounds
    if max(e1 - e0, n1 - n0) <= TILE:
        return [geom]
    xs = np.arange(math.floor(e0 / TILE) * TILE, e1 + TILE, TILE)
    ys = np.arange(math.floor(n0 / TILE) * TILE, n1 + TILE, TILE)
    cells = [box(x, y, x + TILE, y + TILE) for x in xs[:-1] for y in ys[:-1]]
    return [g for g in shapely.intersection(geom, cells) if not g.is_empty]


def triangulate(geom) -> tuple[np.ndarray, np.ndarray]:
    """(V, 2) vertices and (T, 3) triangles (counter-clockwise seen from above, in
    east/north) of a (Multi)Polygon: shapely's constrained Delaunay triangulation (GEOS),
    robust for polygons with many holes touching each other, where ear clipping is not."""
    if geom is None or geom.is_empty:
        return _empty()
    return triangulate_many([geom])


def triangulate_many(geoms) -> tuple[np.ndarray, np.ndarray]:
    """:func:`triangulate` of many polygons at once (one GEOS call for them all: the
    painted lines are thousands of small polygons), their triangles in their order."""
    parts = [t for g in geoms if g is not None and not g.is_empty for t in _tiles(g)]
    if not parts:
        return _empty()
    cdt = shapely.constrained_delaunay_triangles(np.array(parts, dtype=object))
    return _triangle_arrays(shapely.get_parts(shapely.get_parts(cdt)))
