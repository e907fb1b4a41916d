"""GPU resources built from a :class:`~simplugin.scene.model.Scene`: :class:`SceneBuffers`.

* The day and night textures: two sRGB texture arrays, one layer per material
  (:mod:`simplugin.render.textures`).
* Static geometry is pre-transformed to world space and merged into one vertex
  and index buffer; triangles are sorted into a grid of cells in the ground plane,
  each a contiguous index range with its bounding box, so a frame culls cells
  against the view frustum and draws the visible ranges (merged where adjacent).
* Static nodes with levels of detail (glTF ``MSFT_lod``) leave the batch: the nodes that
  share a mesh form a :class:`~simplugin.render.instanced.LodGroup`, drawn instanced,
  each instance at the coarsest level whose deviation projects to at most
  ``LOD_MAX_PIXELS``; the movers are drawn with their model matrix at the simulation
  time; both in one :class:`~simplugin.render.instanced.InstancedBatch`.
* The vertex format, back faces and clustered levels of detail:
  :mod:`simplugin.render.meshdata`.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import moderngl
import numpy as np

from ..scene.gltf.poses import MoverPoses
from ..scene.model import Scene
from .glstate import software_renderer
from .instanced import INDIRECT_COMMAND, InstancedBatch, LodGroup, MoverBatch
from .meshdata import (
    LOD_MAX_PIXELS,
    MAX_MATERIALS,
    VERTEX_ATTRS,
    VERTEX_FORMAT,
    cluster_levels,
    drawn_faces,
    interleave,
    lod_level,
    mirrors,
)
from .textures import MAX_LAYER_SIZE, QUALITY, srgb_texture_array

log = logging.getLogger(__name__)


# The static batch's cells, about this many metres on a side (fewer than MAX_CELLS_ACROSS
# along an axis). Each cell is culled, ordered front to back and picks its level of detail
# by the distance to its box as a whole, so a big cell around the eye draws its far
# triangles at full detail: the airport in 6 x 6 cells of about 670 m drew 24,998 triangles
# at the adapt floor, in 16 x 16 cells of 250 m 18,074 (docs/performance.md, session 9).
CELL_M = 250.0
MAX_CELLS_ACROSS = 32


def cells_across(span_m: float, cell_m: float = CELL_M) -> int:
    """How many cells of about ``cell_m`` metres cover ``span_m`` (1 to MAX_CELLS_ACROSS)."""
    if not cell_m > 0.0:
        raise ValueError(f"cell size must be > 0 m, got {cell_m}")
    return int(min(max(math.ceil(span_m / cell_m - 1e-9), 1), MAX_CELLS_ACROSS))


@dataclass
class Cell:
    """A cell's (first index, index count) per level of detail: the full triangles, then
    their clustered versions (meshdata.LOD_CLUSTERS_M), and its bounding box."""

    levels: list[tuple[int, int]]
    lo: np.ndarray  # (3,) AABB
    hi: np.ndarray


class SceneBuffers:
    """The uploaded scene: texture arrays, the static batch with its cells, the movers."""

    def __init__(
        self,
        ctx: moderngl.Context,
        scene: Scene,
        program: moderngl.Program,
        cell_m: float = CELL_M,
        quality: str = "auto",
        instanced_program: moderngl.Program | None = None,
    ):
        self.ctx = ctx
        if quality == "auto":
            quality = "fast" if software_renderer(ctx) else "high"
        if quality not in QUALITY:
            raise ValueError(f"unknown quality {quality!r}: auto, high or fast")
        self.quality = quality
        if not scene.materials:
            raise ValueError("scene has no materials")
        if len(scene.materials) > MAX_MATERIALS:
            raise ValueError(f"at most {MAX_MATERIALS} materials, scene has {len(scene.materials)}")
        sizes = [
            max(m.day.shape[0], m.day.shape[1], m.night.shape[0], m.night.shape[1])
            for m in scene.materials
        ]
        size = int(min(max(sizes), MAX_LAYER_SIZE, ctx.info["GL_MAX_TEXTURE_SIZE"]))
        self.layer_size = size
        self.day = srgb_texture_array(ctx, [m.day for m in scene.materials], size, quality)
        self.night = srgb_texture_array(ctx, [m.night for m in scene.materials], size, quality)
        self.materials = np.zeros((MAX_MATERIALS, 4), np.float32)
        for i, m in enumerate(scene.materials):
            self.materials[i] = (m.ka, m.kd, m.ks, m.shininess)
        groups = self._static_batch(scene, cell_m, program, instanced_program is not None)
        self.lod_groups = [LodGroup(scene, g) for g in groups]
        self.static_triangles += sum(g.triangles[0] * len(g.centres) for g in self.lod_groups)
        self._lod_arrays()
        mover_parts = self._mover_parts(scene)
        self.instanced = (
            InstancedBatch(ctx, instanced_program, self.lod_groups, mover_parts)
            if instanced_program is not None
            else None
        )
        # (movers, levels, 2): each mover's (first index, index count) per level of detail
        self.mover_levels = np.array(
            [mb.levels for mb in self.movers] or np.zeros((0, 1, 2)), np.int64
        )
        self.indirect = ctx.buffer(reserve=max(len(self.cells), 1) * 4 * INDIRECT_COMMAND)
        self._indirect_of: list | None = None  # the ranges whose commands it holds

    def _static_batch(self, scene: Scene, cell_m: float, program, instanced: bool) -> list[list]:
        """The static nodes in world space, in cells; returns the nodes that go instanced
        instead (with levels of detail), grouped by mesh, levels and mirroring."""
        verts, tris = [], []
        base = 0
        groups: dict[tuple, list] = {}
        for node in scene.nodes:
            if node.mover is not None:
                continue
            if node.lods and instanced:
                # mirrored instances are their own group: their triangles are reversed
                key = (node.mesh, node.lods, mirrors(node.matrix))
                groups.setdefault(key, []).append(node)
                continue
            M = np.asarray(node.matrix, np.float64)
            mesh = drawn_faces(scene, node.mesh, mirrors(M))
            p = mesh.positions @ M[:3, :3].T + M[:3, 3]
            nrm = mesh.normals @ M[:3, :3].T
            nrm /= np.maximum(np.linalg.norm(nrm, axis=1, keepdims=True), 1e-12)
            verts.append(interleave(p, nrm, mesh.texcoords, mesh.material, mesh.indices))
            tris.append(mesh.indices.astype(np.uint32) + base)
            base += len(p)
        self.cells: list[Cell] = []
        self.static_vao: moderngl.VertexArray | None = None
        self.static_vbo: moderngl.Buffer | None = None
        self.static_ibo: moderngl.Buffer | None = None
        self.static_triangles = 0
        self.static_indices = np.zeros(0, np.uint32)
        self.static_positions = np.zeros((0, 3), np.float32)
        if verts:
            v = np.concatenate(verts)
            t = np.concatenate(tris)
            self.static_triangles = len(t)
            self._build_cells(v, t, cell_m, program)
        return list(groups.values())

    def _lod_arrays(self) -> None:
        """Every LOD group's instances in one set of arrays, so a frame picks all levels at
        once."""
        n_levels = max((len(g.errors) for g in self.lod_groups), default=1)
        self.lod_slices: list[slice] = []
        centres, radius, errors = [np.zeros((0, 3))], [np.zeros(0)], [np.zeros((0, n_levels))]
        at = 0
        for g in self.lod_groups:
            n = len(g.centres)
            self.lod_slices.append(slice(at, at + n))
            at += n
            err = np.full((n, n_levels), np.inf)  # a group with fewer levels never picks more
            err[:, : len(g.errors)] = g.errors
            centres.append(g.centres)
            radius.append(np.full(n, g.radius))
            errors.append(err)
        self.lod_centres = np.concatenate(centres)
        self.lod_radius = np.concatenate(radius)
        self.lod_errors = np.concatenate(errors)

    def _mover_parts(self, scene: Scene) -> list:
        """Each mover's vertices with its full and clustered index lists."""
        self.movers: list[MoverBatch] = []
        self.mover_triangles = 0
        parts = []
        for node in scene.nodes:
            if node.mover is None:
                continue
            # (a mover's animation is rigid: only its offset matrix can mirror)
            mesh = drawn_faces(scene, node.mesh, mirrors(node.matrix))
            v = interleave(
                mesh.positions, mesh.normals, mesh.texcoords, mesh.material, mesh.indices
            )
            full = mesh.indices.astype(np.uint32)
            lods = cluster_levels(v, full)
            radius = float(np.linalg.norm(mesh.positions, axis=1).max()) if len(v) else 0.0
            mb = MoverBatch(node.mover, np.asarray(node.matrix, np.float64), radius)
            self.movers.append(mb)
            parts.append((mb, v, [full, *lods]))
            self.mover_triangles += len(mesh.indices)
        # every mover's transform_at(t) @ offset in one evaluation (scene/gltf/poses.py)
        self.poses = MoverPoses(
            [scene.movers[mb.name].transform_at for mb in self.movers],
            [mb.offset for mb in self.movers],
        )
        self.mover_radius = np.array([mb.radius for mb in self.movers])
        return parts

    def draw_static(self, ranges: list[tuple[int, int]], mdi: bool, timed, vao=None) -> int:
        """The static batch's (first, count) index ranges: one multi-draw-indirect call with
        ``mdi``, else one draw per range. Returns the number of GL draws. The commands of
        the list drawn last stay in the indirect buffer: a still view draws the same list."""
        vao = vao or self.static_vao
        if not ranges or vao is None:
            return 0
        if mdi:
            if self._indirect_of is not ranges:
                cmd = np.zeros((len(ranges), INDIRECT_COMMAND), np.uint32)
                r = np.asarray(ranges, np.int64)
                cmd[:, 0], cmd[:, 1], cmd[:, 2] = r[:, 1], 1, r[:, 0]
                self.indirect.write(cmd.tobytes())
                self._indirect_of = ranges
            timed(vao.render_indirect, self.indirect, moderngl.TRIANGLES, len(ranges))
            return 1
        for first, count in ranges:
            timed(vao.render, moderngl.TRIANGLES, vertices=count, first=first)
        return len(ranges)

    def release(self) -> None:
        """The buffers and textures (the vertex arrays belong to the renderer's program
        variants, simplugin.render.variants, which release them)."""
        for o in (self.static_vbo, self.static_ibo, self.indirect, self.day, self.night):
            if o is not None:
                o.release()
        if self.instanced is not None:
            self.instanced.release()

    def _build_cells(self, v: np.ndarray, t: np.ndarray, cell_m: float, program) -> None:
        cent = v[t, 0:3].mean(axis=1)  # (T, 3)
        lo, hi = cent.min(axis=0), cent.max(axis=0)
        span = np.maximum(hi - lo, 1e-6)
        nx, nz = cells_across(span[0], cell_m), cells_across(span[2], cell_m)
        self.grid = (nx, nz)
        gx = np.clip(((cent[:, 0] - lo[0]) / span[0] * nx).astype(int), 0, nx - 1)
        gz = np.clip(((cent[:, 2] - lo[2]) / span[2] * nz).astype(int), 0, nz - 1)
        # Serpentine order keeps neighbouring cells adjacent in the index buffer,
        # so runs of visible cells merge into one draw call.
        gx_s = np.where(gz % 2 == 0, gx, nx - 1 - gx)
        cell_id = gz * nx + gx_s
        order = np.argsort(cell_id, kind="stable")
        t = t[order]
        cell_id = cell_id[order]
        counts = np.bincount(cell_id, minlength=nx * nz)
        first = 0
        lods: list[np.ndarray] = []  # every cell's clustered levels, after the full triangles
        at = len(t) * 3
        for cid in range(nx * nz):
            c = int(counts[cid])
            if c == 0:
                continue
            tri = t[first : first + c]
            pts = v[tri.ravel(), 0:3]
            levels = [(first * 3, c * 3)]
            prev = None
            for lod in cluster_levels(v, tri):
                if lod is prev:  # the same as the level before: its range again
                    levels.append(levels[-1])
                else:
                    lods.append(lod)
                    levels.append((at, lod.size))
                    at += lod.size
                prev = lod
            self.cells.append(Cell(levels, pts.min(axis=0), pts.max(axis=0)))
            first += c
        self.cell_lo = np.array([c.lo for c in self.cells])
        self.cell_hi = np.array([c.hi for c in self.cells])
        self.cell_levels = np.array([c.levels for c in self.cells], np.int64)  # (cells, L, 2)
        vbo = self.ctx.buffer(v.tobytes())
        ibo = self.ctx.buffer(
            np.concatenate([t.astype(np.uint32).ravel()] + [x.ravel() for x in lods]).tobytes()
        )
        self.static_vbo, self.static_ibo = vbo, ibo
        # the CPU's copies, for the static layer's refresh plan (staticlayer.triangle_pixels)
        self.static_indices = np.frombuffer(ibo.read(), np.uint32)
        self.static_positions = np.ascontiguousarray(v[:, 0:3], np.float32)
        self.static_vao = self.static_vao_for(program)

    def static_vao_for(self, program: moderngl.Program) -> moderngl.VertexArray:
        """A vertex array of the static batch for ``program`` (a variant of the scene program)."""
        return self.ctx.vertex_array(
            program,
            [(self.static_vbo, VERTEX_FORMAT, *VERTEX_ATTRS)],
            self.static_ibo,
            index_element_size=4,
            # a variant's compiler may drop inputs it does not read (EQ6_NIGHT: the normal)
            skip_errors=True,
        )

    def lod_commands(self, VP, eye, lod_mpp: float, min_m: float, cull: bool, planes):
        """(commands, matrices, triangles) of the LOD groups for one view: per level in use
        one (first, count, instances) command and its instances' matrices. ``lod_mpp`` 0:
        full detail; ``min_m``: instances whose sphere is smaller than ``min_m`` metres per
        metre of distance are left out; ``planes()``: the frustum's, when culling."""
        b = self
        commands: list[tuple[int, int, int]] = []
        matrices: list[np.ndarray] = []
        tris = 0
        if b.lod_groups:
            levels = b.lod_levels(
                VP,
                eye,
                lod_mpp,
                cull=cull,
                planes=planes() if planes else None,
            )
            if min_m > 0:
                d = np.maximum(np.linalg.norm(b.lod_centres - eye, axis=1), 1e-6)
                levels[2.0 * b.lod_radius < min_m * d] = -1
            for g, part in zip(b.lod_groups, b.lod_slices, strict=True):
                level = levels[part]
                for lv, (first, count) in enumerate(g.ranges):
                    sel = level == lv
                    n = int(np.count_nonzero(sel))
                    if n:
                        commands.append((first, count, n))
                        matrices.append(g.matrices[sel])
                        tris += n * g.triangles[lv]
        return commands, matrices, tris

    def mover_commands(self, t: float, eye, lod_d: float | None):
        """(commands (k, 3): first index, index count, 1 instance; their matrices (k, 4, 4),
        column-major float32; triangles) of the movers at sim time ``t``, each at the level
        of detail of its nearest point (meshdata.lod_level; ``lod_d`` None: full detail)."""
        at = self.poses.at(t)  # each mover's transform_at(t) @ offset
        n = len(at)
        level = np.zeros(n, np.int64)
        if lod_d is not None:  # the cells' rule, from each mover's nearest point
            near = np.linalg.norm(at[:, :3, 3] - eye, axis=1) - self.mover_radius
            level = lod_level(near, lod_d)
        cmd = np.ones((n, 3), np.int64)
        cmd[:, :2] = self.mover_levels[np.arange(n), level]
        keep = cmd[:, 1] > 0
        columns = np.ascontiguousarray(at[keep].transpose(0, 2, 1), np.float32)
        return cmd[keep], columns, int(cmd[keep, 1].sum()) // 3

    def lod_levels(
        self,
        viewproj: np.ndarray,
        eye: np.ndarray,
        metres_per_px_at_1m: float,
        cull: bool = True,
        planes: np.ndarray | None = None,
    ) -> np.ndarray:
        """The level of detail of every LOD-group instance this frame (-1: culled).

        An instance gets the coarsest level whose deviation from the full mesh projects
        to at most LOD_MAX_PIXELS at the nearest point of its bounding sphere; with
        ``metres_per_px_at_1m`` 0 (no LOD, or an orthographic camera) the full mesh.
        """
        d = np.linalg.norm(self.lod_centres - eye, axis=1) - self.lod_radius
        allowed = LOD_MAX_PIXELS * np.maximum(d, 0.0) * max(metres_per_px_at_1m, 0.0)
        level = np.count_nonzero(self.lod_errors <= allowed[:, None], axis=1) - 1
        if cull:
            planes = frustum_planes(viewproj) if planes is None else planes
            dist = self.lod_centres @ planes[:, :3].T + planes[:, 3]
            level[~np.all(dist >= -self.lod_radius[:, None], axis=1)] = -1
        return level

    def visible_ranges(
        self,
        viewproj: np.ndarray,
        cull: bool = True,
        eye: np.ndarray | None = None,
        lod_eye: np.ndarray | None = None,
        lod_distance_m: float = np.inf,
        planes: np.ndarray | None = None,
        min_size: tuple[float, np.ndarray] | None = None,
    ) -> list[tuple[int, int]]:
        """(first, count) index ranges of the cells inside the frustum.

        With ``eye`` the cells come nearest first (front to back, so the depth test
        rejects hidden fragments before they are shaded) and only ranges that are
        adjacent in that order merge; without it they come in buffer order and every
        run of neighbouring visible cells merges into one draw call. With ``lod_eye``,
        cells whose box is further than ``lod_distance_m`` from it use a clustered index
        range: the coarsest level of meshdata.LOD_CLUSTERS_M that
        :func:`~simplugin.render.meshdata.lod_level` allows. ``planes`` are
        :func:`frustum_planes` of ``viewproj`` if the caller has them already. ``min_size`` = (k, eye) drops cells whose box diagonal is less than
        ``k`` times the distance from ``eye`` to the box (k = pixels x metres per pixel at 1 m:
        the cells that project to fewer pixels).
        """
        if not self.cells:
            return []
        if cull:
            vis = np.flatnonzero(frustum_test(viewproj, self.cell_lo, self.cell_hi, planes))
        else:
            vis = np.arange(len(self.cells))
        if min_size is not None and len(vis):
            k, at = min_size
            lo, hi = self.cell_lo[vis], self.cell_hi[vis]
            dist = np.linalg.norm(np.clip(at, lo, hi) - at, axis=1)
            vis = vis[np.linalg.norm(hi - lo, axis=1) >= k * dist]
        if eye is not None and len(vis) > 1:
            centre = (self.cell_lo[vis] + self.cell_hi[vis]) * 0.5
            vis = vis[np.argsort(np.sum((centre - eye) ** 2, axis=1), kind="stable")]
        level = np.zeros(len(vis), np.int64)
        if lod_eye is not None:
            lo, hi = self.cell_lo[vis], self.cell_hi[vis]
            nearest = np.clip(lod_eye, lo, hi)
            level = lod_level(np.linalg.norm(nearest - lod_eye, axis=1), lod_distance_m)
        picked = self.cell_levels[vis, level]  # (visible cells, 2): first, count
        picked = picked[picked[:, 1] > 0]
        if not len(picked):
            return []
        # merge each range into the one before where it starts at that one's end
        first, count = picked[:, 0], picked[:, 1]
        starts = np.flatnonzero(np.r_[True, first[1:] != first[:-1] + count[:-1]])
        return list(
            zip(first[starts].tolist(), np.add.reduceat(count, starts).tolist(), strict=True)
        )


def frustum_planes(viewproj: np.ndarray) -> np.ndarray:
    """The six planes (a, b, c, d), inside where a*x + b*y + c*z + d >= 0 (Gribb-Hartmann)."""
    m = np.asarray(viewproj, np.float64)
    planes = np.array(
        [m[3] + m[0], m[3] - m[0], m[3] + m[1], m[3] - m[1], m[3] + m[2], m[3] - m[2]]
    )
    return planes / np.linalg.norm(planes[:, :3], axis=1, keepdims=True)


def frustum_test(
    viewproj: np.ndarray, lo: np.ndarray, hi: np.ndarray, planes: np.ndarray | None = None
) -> np.ndarray:
    """True for each AABB that is not entirely outside one of the frustum planes."""
    planes = frustum_planes(viewproj) if planes is None else planes
    n = planes[:, :3]
    # the box corner furthest along each plane normal (the "p-vertex"), n.p = n.c + |n|.h:
    # two products rather than a (6, boxes, 3) array (0.10 -> 0.02 ms for 256 cells)
    lo, hi = np.asarray(lo, np.float64), np.asarray(hi, np.float64)
    dist = (lo + hi) @ (0.5 * n.T) + (hi - lo) @ (0.5 * np.abs(n).T) + planes[:, 3]
    return np.all(dist >= 0, axis=1)
