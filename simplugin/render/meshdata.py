"""The scene's triangles as the renderer draws them: the interleaved vertex format, the
per-vertex curved-surface flag, back faces for double-sided materials, the clustered
levels of detail, and the level-of-detail distances."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..scene.model import Mesh, Scene

MAX_MATERIALS = 32  # size of u_material[] in shaders/scene.glsl

VERTEX_FORMAT = "3f 3f 2f 1f"
VERTEX_ATTRS = ("in_position", "in_normal", "in_texcoord_0", "in_layer")


# The last vertex attribute is the material layer, plus SMOOTH_FLAG where the vertex belongs
# to a triangle whose vertex normals differ (a curved surface). The scene shader lights flat
# triangles' diffuse term per vertex (exact there) and smooth ones per fragment.
SMOOTH_FLAG = MAX_MATERIALS


def smooth_vertices(normals: np.ndarray, indices: np.ndarray, tol: float = 1e-3) -> np.ndarray:
    """True for each vertex used by a triangle whose three vertex normals are not the same."""
    flags = np.zeros(len(normals), bool)
    t = np.asarray(indices, np.int64).reshape(-1, 3)
    if len(t) == 0:
        return flags
    n = np.asarray(normals, np.float64)[t]  # (T, 3, 3)
    d = np.maximum(np.abs(n[:, 0] - n[:, 1]).max(axis=1), np.abs(n[:, 1] - n[:, 2]).max(axis=1))
    flags[t[d > tol].ravel()] = True
    return flags


def drawn_faces(scene: Scene, mesh_index: int, mirrored: bool = False) -> Mesh:
    """The triangles the renderer draws for ``scene.meshes[mesh_index]``, which culls back faces
    (counter-clockwise is the front, as in glTF): a double-sided material's mesh
    (:attr:`Material.double_sided`) gets each triangle a second time, reversed, with flipped
    normals; ``mirrored`` (a node matrix with a negative determinant, which turns the winding
    around) reverses every triangle."""
    mesh = scene.meshes[mesh_index]
    idx = np.asarray(mesh.indices).reshape(-1, 3)
    if mirrored:
        idx = idx[:, ::-1]
    if not scene.materials[mesh.material].double_sided:
        return mesh if not mirrored else replace(mesh, indices=np.ascontiguousarray(idx))
    n = len(mesh.positions)
    return replace(
        mesh,
        positions=np.concatenate([mesh.positions, mesh.positions]),
        normals=np.concatenate([mesh.normals, -np.asarray(mesh.normals)]),
        texcoords=np.concatenate([mesh.texcoords, mesh.texcoords]),
        indices=np.concatenate([idx, idx[:, ::-1] + n]).astype(np.uint32),
    )


def mirrors(matrix) -> bool:
    """True where a node matrix turns the winding around (negative determinant)."""
    return bool(np.linalg.det(np.asarray(matrix, np.float64)[:3, :3]) < 0)


def interleave(positions, normals, texcoords, layer, indices=None) -> np.ndarray:
    n = len(positions)
    v = np.empty((n, 9), np.float32)
    v[:, 0:3] = positions
    v[:, 3:6] = normals
    v[:, 6:8] = texcoords
    v[:, 8] = layer
    if indices is not None:
        v[:, 8] += SMOOTH_FLAG * smooth_vertices(normals, indices)
    return v


def cluster_lod(v: np.ndarray, tris: np.ndarray, size: float) -> np.ndarray:
    """A coarser index list for the same vertices, by vertex clustering.

    Vertices that fall in the same ``size``-metre cube, with the same material layer
    and a similar normal (quantised to 45 degrees, so hard edges survive), collapse to
    the first of them; triangles that become degenerate or duplicate are dropped. The
    result indexes the original vertex buffer, so a level of detail costs only an
    index range. Used far from the eye, where ``size`` is below a pixel or two.
    """
    if len(tris) == 0:
        return tris
    # only the vertices these triangles use: a cell of the static batch uses a few
    # thousand of the batch's vertices (clustering the whole buffer per cell took 0.6 s
    # more to load the airport in 256 cells)
    used, local = np.unique(np.asarray(tris).ravel(), return_inverse=True)
    sub = v[used]
    q = np.floor(sub[:, 0:3] / size).astype(np.int64)
    q -= q.min(axis=0)
    nq = np.round(sub[:, 3:6] * 1.5).astype(np.int64) + 2  # 0..4
    layer = sub[:, 8].astype(np.int64)
    if q.max() < (1 << 16) and layer.max() < (1 << 6):
        # One int64 per vertex (3 x 16 bits of position, 3 x 3 of normal, 6 of layer):
        # much faster to np.unique than rows.
        key = (q[:, 0] << 47) | (q[:, 1] << 31) | (q[:, 2] << 15) | (nq[:, 0] << 12)
        key |= (nq[:, 1] << 9) | (nq[:, 2] << 6) | layer
        _, first, inverse = np.unique(key, return_index=True, return_inverse=True)
    else:
        key = np.concatenate([q, nq, layer[:, None]], axis=1)
        _, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
    rep = used[first[inverse.ravel()]]  # each used vertex's representative, a batch index
    t = rep[local.reshape(np.shape(tris))]
    keep = (t[:, 0] != t[:, 1]) & (t[:, 1] != t[:, 2]) & (t[:, 0] != t[:, 2])
    t = t[keep]
    if len(t):
        c = np.sort(t, axis=1).astype(np.int64)
        n = int(c.max()) + 1
        _, uniq = np.unique((c[:, 0] * n + c[:, 1]) * n + c[:, 2], return_index=True)
        t = t[np.sort(uniq)]
    return t.astype(np.uint32)


# Level of detail: a cell or a mover far enough from the eye is drawn from its clustered
# index list (LOD_CLUSTER_M cubes). "Far enough" is where a cube projects to at most
# LOD_MAX_PIXELS on screen (see lod_distance), so the switch is below what a viewer sees.
LOD_CLUSTER_M = 1.5
LOD_MAX_PIXELS = 0.5
# The clustered levels, finest first; each is used from where its cube projects to at most
# LOD_MAX_PIXELS (times 2**lod_bias on the adapt policy's ladder), so from LOD_CLUSTER_M's
# distance times its size over LOD_CLUSTER_M. At full quality the coarser ones start beyond
# about 4 km at 640x360 (8 km at 1280x720; the tower cab's 55 deg): they are for the adapt
# floor, where they take the tower cab from 18,074 triangles to 11,959 (docs/performance.md,
# session 9).
LOD_CLUSTERS_M = (LOD_CLUSTER_M, 6.0, 24.0)
# where each level starts, in units of the first level's distance
LOD_START_RATIOS = tuple(size / LOD_CLUSTER_M for size in LOD_CLUSTERS_M)


def cluster_levels(v: np.ndarray, tris: np.ndarray) -> list[np.ndarray]:
    """The clustered index lists of ``tris`` at each size of LOD_CLUSTERS_M, finest first;
    a level that removes nothing more than the one before is that one again."""
    levels: list[np.ndarray] = []
    for size in LOD_CLUSTERS_M:
        lod = cluster_lod(v, tris, size)
        levels.append(levels[-1] if levels and len(lod) >= len(levels[-1]) else lod)
    return levels


def lod_level(distance_m, lod_distance_m: float, radius_m=0.0):
    """The level (0 = full, k = LOD_CLUSTERS_M[k - 1]) for things ``distance_m`` away whose
    nearest point is ``radius_m`` nearer; ``lod_distance_m`` is where the first clustered
    level starts (:func:`lod_distance_for`, divided by 2**lod_bias)."""
    starts = lod_distance_m * np.asarray(LOD_START_RATIOS)
    d = np.asarray(distance_m, np.float64) - radius_m
    return np.count_nonzero(d[..., None] > starts, axis=-1)


def lod_distance(viewport_height_px: int, yfov_deg: float, size_m: float = LOD_CLUSTER_M) -> float:
    """Distance beyond which ``size_m`` projects to at most LOD_MAX_PIXELS."""
    metres_per_px_at_1m = 2.0 * np.tan(np.radians(yfov_deg) / 2.0) / max(viewport_height_px, 1)
    return size_m / (LOD_MAX_PIXELS * metres_per_px_at_1m)


def metres_per_pixel_at_1m(projection: np.ndarray, viewport_height_px: int) -> float:
    """Size of one pixel, in metres, one metre in front of a perspective camera; 0 for an
    orthographic projection (no level of detail then)."""
    P = np.asarray(projection, np.float64)
    if abs(P[3, 3]) > 1e-12 or P[1, 1] <= 0.0:
        return 0.0
    return 2.0 / (P[1, 1] * max(viewport_height_px, 1))  # 2 tan(fov / 2) / height


def lod_distance_for(projection: np.ndarray, viewport_height_px: int) -> float:
    """:func:`lod_distance` for any projection matrix: a perspective one gives its field of
    view through ``P[1, 1] = 1 / tan(fov / 2)``; an orthographic one gets no LOD (inf)."""
    mpp = metres_per_pixel_at_1m(projection, viewport_height_px)
    return float("inf") if mpp <= 0.0 else LOD_CLUSTER_M / (LOD_MAX_PIXELS * mpp)
