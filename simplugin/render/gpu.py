"""GPU resources built from a :class:`~simplugin.scene.model.Scene`.

* Day and night textures go into two ``sampler2DArray`` (one layer per material,
  every layer the same size, resized where needed) with an sRGB internal format,
  so the sampler decodes to linear. moderngl cannot ask for an sRGB texture
  *array*, so the storage is re-specified with ``glTexImage3D`` through ctypes on
  the current context (libOpenGL/libGL, dispatched by glvnd to EGL, glfw or the host).
* Static geometry is pre-transformed to world space and merged into one vertex
  and index buffer; triangles are sorted into a grid of cells in the ground plane,
  each a contiguous index range with its bounding box, so a frame culls cells
  against the view frustum and draws the visible ranges (merged where adjacent).
* Static nodes with levels of detail (glTF ``MSFT_lod``) leave the batch: the nodes that
  share a mesh form a :class:`LodGroup`, one vertex buffer with every level, drawn
  instanced, one call per level in use, each instance at the coarsest level whose
  deviation projects to at most ``LOD_MAX_PIXELS``.
* Each mover gets its own small buffers in its local frame, drawn with its model
  matrix at the simulation time.
"""

from __future__ import annotations

import ctypes
import logging
from dataclasses import dataclass, replace

import moderngl
import numpy as np
from PIL import Image

from ..errors import ContextError
from ..scene.model import Mesh, Scene
from .glstate import software_renderer, system_gl

log = logging.getLogger(__name__)

GL_TEXTURE_2D_ARRAY = 0x8C1A
GL_SRGB8_ALPHA8 = 0x8C43
GL_RGBA = 0x1908
GL_UNSIGNED_BYTE = 0x1401
MAX_LAYER_SIZE = 2048
MAX_MATERIALS = 32  # size of u_material[] in shaders/scene.glsl

VERTEX_FORMAT = "3f 3f 2f 1f"
VERTEX_ATTRS = ("in_position", "in_normal", "in_texcoord_0", "in_layer")


def _libgl() -> ctypes.CDLL:
    _gl = system_gl()
    if _gl is None:
        raise ContextError("no system GL library (libOpenGL/libGL) for glTexImage3D")
    if _gl.glTexImage3D.argtypes is None:
        _gl.glTexImage3D.argtypes = (
            [ctypes.c_uint, ctypes.c_int, ctypes.c_int]
            + [ctypes.c_int] * 4
            + [
                ctypes.c_uint,
                ctypes.c_uint,
                ctypes.c_void_p,
            ]
        )
        _gl.glBindTexture.argtypes = [ctypes.c_uint, ctypes.c_uint]
        _gl.glBindFramebuffer.argtypes = [ctypes.c_uint, ctypes.c_uint]
        _gl.glBlitFramebuffer.argtypes = [ctypes.c_int] * 8 + [ctypes.c_uint, ctypes.c_uint]
    return _gl


GL_READ_FRAMEBUFFER = 0x8CA8
GL_DRAW_FRAMEBUFFER = 0x8CA9
GL_COLOR_BUFFER_BIT = 0x4000
GL_NEAREST = 0x2600
GL_LINEAR = 0x2601


def blit_framebuffer(
    ctx: moderngl.Context,
    src: moderngl.Framebuffer,
    src_rect: tuple[int, int, int, int],
    dst: moderngl.Framebuffer,
    dst_rect: tuple[int, int, int, int],
    *,
    linear: bool = True,
) -> None:
    """``glBlitFramebuffer`` of the colour buffer from ``src_rect`` of ``src`` to ``dst_rect``
    of ``dst`` (x, y, w, h), stretched with linear (or nearest) filtering: the adapt policy's
    upscale. moderngl's ``copy_framebuffer`` blits only same-size, nearest. The draw binding
    is left on ``dst``."""
    gl = _libgl()
    sx, sy, sw, sh = src_rect
    dx, dy, dw, dh = dst_rect
    dst.use()
    gl.glBindFramebuffer(GL_READ_FRAMEBUFFER, src.glo)
    gl.glBindFramebuffer(GL_DRAW_FRAMEBUFFER, dst.glo)
    gl.glBlitFramebuffer(
        sx, sy, sx + sw, sy + sh, dx, dy, dx + dw, dy + dh,
        GL_COLOR_BUFFER_BIT, GL_LINEAR if linear else GL_NEAREST,
    )  # fmt: skip
    gl.glBindFramebuffer(GL_READ_FRAMEBUFFER, dst.glo)


def _fit(img: np.ndarray, size: int) -> np.ndarray:
    img = np.asarray(img)
    if img.ndim == 2:
        img = np.repeat(img[..., None], 3, axis=2)
    if img.shape[2] == 3:
        img = np.concatenate([img, np.full(img.shape[:2] + (1,), 255, np.uint8)], axis=2)
    if img.shape[0] != size or img.shape[1] != size:
        img = np.asarray(Image.fromarray(img, "RGBA").resize((size, size), Image.LANCZOS))
    return np.ascontiguousarray(img, dtype=np.uint8)


# Texture filtering by quality. On llvmpipe 8x anisotropic filtering costs about 3x the
# frame time of plain trilinear (measured: 125 ms vs 38 ms at 640x360, tower view, on a
# loaded machine), and nearest-mip bilinear another ~20 %, so "auto" picks "fast" on a
# software rasterizer and "high" on a GPU.
QUALITY = {
    "high": ((moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR), 8.0),
    "fast": ((moderngl.LINEAR_MIPMAP_NEAREST, moderngl.LINEAR), 1.0),
}


def srgb_texture_array(
    ctx: moderngl.Context, images: list[np.ndarray], size: int, quality: str = "high"
) -> moderngl.TextureArray:
    """One sRGB8_ALPHA8 texture array (mipmapped) from top-row-first images."""
    # GL's row 0 is v = 0, the image bottom (texcoords use v = 0 at the bottom).
    data = np.stack([_fit(im, size)[::-1] for im in images])
    data = np.ascontiguousarray(data)
    tex = ctx.texture_array((size, size, len(images)), 4, data.tobytes())
    gl = _libgl()
    tex.use(0)
    gl.glBindTexture(GL_TEXTURE_2D_ARRAY, tex.glo)
    gl.glTexImage3D(
        GL_TEXTURE_2D_ARRAY,
        0,
        GL_SRGB8_ALPHA8,
        size,
        size,
        len(images),
        0,
        GL_RGBA,
        GL_UNSIGNED_BYTE,
        data.ctypes.data_as(ctypes.c_void_p),
    )
    tex.build_mipmaps()
    tex.filter, tex.anisotropy = QUALITY[quality]
    return tex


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


def _interleave(positions, normals, texcoords, layer, indices=None) -> np.ndarray:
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
    q = np.floor(v[:, 0:3] / size).astype(np.int64)
    q -= q.min(axis=0)
    nq = np.round(v[:, 3:6] * 1.5).astype(np.int64) + 2  # 0..4
    layer = v[:, 8].astype(np.int64)
    if q.max() < (1 << 16) and layer.max() < (1 << 6):
        # One int64 per vertex (3 x 16 bits of position, 3 x 3 of normal, 6 of layer):
        # much faster to np.unique than rows.
        key = (q[:, 0] << 47) | (q[:, 1] << 31) | (q[:, 2] << 15) | (nq[:, 0] << 12)
        key |= (nq[:, 1] << 9) | (nq[:, 2] << 6) | layer
        _, first, inverse = np.unique(key, return_index=True, return_inverse=True)
    else:
        key = np.concatenate([q, nq, layer[:, None]], axis=1)
        _, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
    rep = first[inverse.ravel()]
    t = rep[tris]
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


@dataclass
class Cell:
    first: int  # first index (in indices, not triangles)
    count: int  # number of indices
    lo: np.ndarray  # (3,) AABB
    hi: np.ndarray
    lod_first: int = 0  # the clustered version of the same triangles
    lod_count: int = 0


@dataclass
class MoverBatch:
    """A mover's full and clustered index ranges in the :class:`InstancedBatch`."""

    name: str
    count: int
    offset: np.ndarray  # node.matrix (offset in the mover frame)
    radius: float = 0.0  # bounding radius in the mover frame
    lod_count: int = 0  # indices of the clustered version, after the full one
    first: int = 0
    lod_first: int = 0


class LodGroup:
    """Static nodes that share a mesh and its levels of detail, drawn instanced.

    Every level's vertices and indices go into the scene's :class:`InstancedBatch`; ``ranges``
    are each level's (first index, index count) there, ``matrices`` the instances' model
    matrices (column-major float32), of which a frame draws the ones at each level.
    """

    def __init__(self, scene: Scene, nodes: list) -> None:
        first = nodes[0]
        flip = mirrors(first.matrix)  # the same for every node of a group (SceneBuffers)
        meshes = [drawn_faces(scene, m, flip) for m in (first.mesh, *(m for m, _ in first.lods))]
        self.errors = np.array([0.0] + [e for _, e in first.lods])  # metres, ascending
        self.meshes = meshes
        self.ranges: list[tuple[int, int]] = []  # set by InstancedBatch
        self.triangles = [len(m.indices) for m in meshes]
        M = np.stack([np.asarray(n.matrix, np.float64) for n in nodes])
        self.matrices = np.ascontiguousarray(M.transpose(0, 2, 1), np.float32)  # column-major
        # bounding sphere of level 0 (levels are the same object), per instance in world space
        centre = (meshes[0].positions.min(axis=0) + meshes[0].positions.max(axis=0)) / 2.0
        self.radius = float(np.linalg.norm(meshes[0].positions - centre, axis=1).max())
        self.centres = M[:, :3, :3] @ centre + M[:, :3, 3]


# One indirect draw command (glMultiDrawElementsIndirect): count, instances, first index,
# base vertex, base instance; uint32 each.
INDIRECT_COMMAND = 5


class InstancedBatch:
    """Everything drawn with a per-instance model matrix, in one vertex and index buffer:
    every level of every :class:`LodGroup` and every mover (its full and clustered index
    ranges). A frame lists (index range, instance matrices) and draws them all with one
    multi-draw-indirect call, each command's instances at its ``base instance`` in the one
    instance buffer (GL 4.3); :meth:`draw` falls back to one instanced call per command, the
    matrices written before each, on a 3.3 context."""

    def __init__(self, ctx, program, groups: list[LodGroup], mover_parts: list) -> None:
        verts, idx, base, at = [], [], 0, 0

        def add(v: np.ndarray, i: np.ndarray) -> int:
            nonlocal base, at
            verts.append(v)
            idx.append(i.astype(np.uint32).ravel() + base)
            first = at
            base += len(v)
            at += idx[-1].size
            return first

        for g in groups:
            for mesh in g.meshes:
                v = _interleave(
                    mesh.positions, mesh.normals, mesh.texcoords, mesh.material, mesh.indices
                )
                g.ranges.append((add(v, mesh.indices), mesh.indices.size))
            g.meshes = []  # the CPU copies are no longer needed
        for mb, v, full, lod in mover_parts:
            first = add(v, np.concatenate([full.ravel(), lod.ravel()]))
            mb.first, mb.lod_first = first, first + full.size
        n_instances = sum(len(g.matrices) for g in groups) + len(mover_parts)
        n_commands = sum(len(g.ranges) for g in groups) + len(mover_parts)
        self.vao = None
        self.vbo = self.ibo = None
        self.instance_buffer = ctx.buffer(reserve=max(n_instances, 1) * 64)
        self.indirect = ctx.buffer(reserve=max(n_commands, 1) * 4 * INDIRECT_COMMAND)
        self.ctx = ctx
        if verts:
            self.vbo = ctx.buffer(np.concatenate(verts).tobytes())
            self.ibo = ctx.buffer(np.concatenate(idx).tobytes())
            self.vao = self.vao_for(program)

    def vao_for(self, program: moderngl.Program) -> moderngl.VertexArray | None:
        """A vertex array of this batch for ``program`` (a variant of the instanced program)."""
        if self.vbo is None:
            return None
        return self.ctx.vertex_array(
            program,
            [(self.vbo, VERTEX_FORMAT, *VERTEX_ATTRS), (self.instance_buffer, "16f/i", "in_model")],
            self.ibo,
            index_element_size=4,
        )

    def draw(
        self, commands: list[tuple[int, int, int]], matrices: list[np.ndarray], mdi, timed, vao=None
    ) -> int:
        """``commands``: (first index, index count, instances) with ``matrices`` the instances'
        column-major float32 (n, 4, 4) arrays in the same order. One multi-draw-indirect call
        with ``mdi``, else one instanced draw per command. Returns the number of GL draws."""
        vao = vao or self.vao
        if not commands or vao is None:
            return 0
        if mdi:
            self.instance_buffer.write(np.concatenate(matrices).tobytes())
            cmd = np.zeros((len(commands), INDIRECT_COMMAND), np.uint32)
            c = np.asarray(commands, np.int64)
            cmd[:, 0], cmd[:, 1], cmd[:, 2] = c[:, 1], c[:, 2], c[:, 0]
            cmd[1:, 4] = np.cumsum(c[:-1, 2])
            self.indirect.write(cmd.tobytes())
            timed(vao.render_indirect, self.indirect, moderngl.TRIANGLES, len(commands))
            return 1
        for (first, count, n), m in zip(commands, matrices, strict=True):
            self.instance_buffer.write(m.tobytes())
            timed(vao.render, moderngl.TRIANGLES, vertices=count, first=first, instances=n)
        return len(commands)

    def release(self) -> None:
        for o in (self.vao, self.vbo, self.ibo, self.instance_buffer, self.indirect):
            if o is not None:
                o.release()


class SceneBuffers:
    """The uploaded scene: texture arrays, the static batch with its cells, the movers."""

    def __init__(
        self,
        ctx: moderngl.Context,
        scene: Scene,
        program: moderngl.Program,
        grid: int = 6,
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

        # Static batch, world space.
        verts, tris = [], []
        base = 0
        groups: dict[tuple, list] = {}
        for node in scene.nodes:
            if node.mover is not None:
                continue
            if node.lods and instanced_program is not None:
                # mirrored instances are their own group: their triangles are reversed
                key = (node.mesh, node.lods, mirrors(node.matrix))
                groups.setdefault(key, []).append(node)
                continue
            M = np.asarray(node.matrix, np.float64)
            mesh = drawn_faces(scene, node.mesh, mirrors(M))
            p = mesh.positions @ M[:3, :3].T + M[:3, 3]
            nrm = mesh.normals @ M[:3, :3].T
            nrm /= np.maximum(np.linalg.norm(nrm, axis=1, keepdims=True), 1e-12)
            verts.append(_interleave(p, nrm, mesh.texcoords, mesh.material, mesh.indices))
            tris.append(mesh.indices.astype(np.uint32) + base)
            base += len(p)
        self.cells: list[Cell] = []
        self.static_vao = None
        self.static_vbo = self.static_ibo = None
        self.static_triangles = 0
        if verts:
            v = np.concatenate(verts)
            t = np.concatenate(tris)
            self.static_triangles = len(t)
            self._build_cells(v, t, grid, program)
        self.lod_groups = [LodGroup(scene, g) for g in groups.values()]
        self.static_triangles += sum(g.triangles[0] * len(g.centres) for g in self.lod_groups)
        # every group's instances in one set of arrays, so a frame picks all levels at once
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

        self.movers: list[MoverBatch] = []
        self.mover_triangles = 0
        mover_parts = []
        for node in scene.nodes:
            if node.mover is None:
                continue
            # (a mover's animation is rigid: only its offset matrix can mirror)
            mesh = drawn_faces(scene, node.mesh, mirrors(node.matrix))
            v = _interleave(
                mesh.positions, mesh.normals, mesh.texcoords, mesh.material, mesh.indices
            )
            full = mesh.indices.astype(np.uint32)
            lod = cluster_lod(v, full, LOD_CLUSTER_M)
            radius = float(np.linalg.norm(mesh.positions, axis=1).max()) if len(v) else 0.0
            mb = MoverBatch(
                node.mover,
                int(full.size),
                np.asarray(node.matrix, np.float64),
                radius,
                int(lod.size),
            )
            self.movers.append(mb)
            mover_parts.append((mb, v, full, lod))
            self.mover_triangles += len(mesh.indices)
        self.instanced = (
            InstancedBatch(ctx, instanced_program, self.lod_groups, mover_parts)
            if instanced_program is not None
            else None
        )
        self.indirect = ctx.buffer(reserve=max(len(self.cells), 1) * 4 * INDIRECT_COMMAND)

    def draw_static(self, ranges: list[tuple[int, int]], mdi: bool, timed, vao=None) -> int:
        """The static batch's (first, count) index ranges: one multi-draw-indirect call with
        ``mdi``, else one draw per range. Returns the number of GL draws."""
        vao = vao or self.static_vao
        if not ranges or vao is None:
            return 0
        if mdi:
            cmd = np.zeros((len(ranges), INDIRECT_COMMAND), np.uint32)
            r = np.asarray(ranges, np.int64)
            cmd[:, 0], cmd[:, 1], cmd[:, 2] = r[:, 1], 1, r[:, 0]
            self.indirect.write(cmd.tobytes())
            timed(vao.render_indirect, self.indirect, moderngl.TRIANGLES, len(ranges))
            return 1
        for first, count in ranges:
            timed(vao.render, moderngl.TRIANGLES, vertices=count, first=first)
        return len(ranges)

    def release(self) -> None:
        for o in (self.static_vao, self.indirect, self.day, self.night):
            if o is not None:
                o.release()
        if self.instanced is not None:
            self.instanced.release()

    def _build_cells(self, v: np.ndarray, t: np.ndarray, grid: int, program) -> None:
        cent = v[t, 0:3].mean(axis=1)  # (T, 3)
        lo, hi = cent.min(axis=0), cent.max(axis=0)
        span = np.maximum(hi - lo, 1e-6)
        gx = np.clip(((cent[:, 0] - lo[0]) / span[0] * grid).astype(int), 0, grid - 1)
        gz = np.clip(((cent[:, 2] - lo[2]) / span[2] * grid).astype(int), 0, grid - 1)
        # Serpentine order keeps neighbouring cells adjacent in the index buffer,
        # so runs of visible cells merge into one draw call.
        gx_s = np.where(gz % 2 == 0, gx, grid - 1 - gx)
        cell_id = gz * grid + gx_s
        order = np.argsort(cell_id, kind="stable")
        t = t[order]
        cell_id = cell_id[order]
        counts = np.bincount(cell_id, minlength=grid * grid)
        first = 0
        lods: list[np.ndarray] = []
        lod_first = len(t) * 3
        for cid in range(grid * grid):
            c = int(counts[cid])
            if c == 0:
                continue
            tri = t[first : first + c]
            pts = v[tri.ravel(), 0:3]
            lod = cluster_lod(v, tri, LOD_CLUSTER_M)
            lods.append(lod)
            self.cells.append(
                Cell(first * 3, c * 3, pts.min(axis=0), pts.max(axis=0), lod_first, lod.size)
            )
            lod_first += lod.size
            first += c
        self.cell_lo = np.array([c.lo for c in self.cells])
        self.cell_hi = np.array([c.hi for c in self.cells])
        self.lod_triangles = int(sum(len(x) for x in lods))
        vbo = self.ctx.buffer(v.tobytes())
        ibo = self.ctx.buffer(
            np.concatenate([t.astype(np.uint32).ravel()] + [x.ravel() for x in lods]).tobytes()
        )
        self.static_vbo, self.static_ibo = vbo, ibo
        self.static_vao = self.static_vao_for(program)

    def static_vao_for(self, program: moderngl.Program) -> moderngl.VertexArray:
        """A vertex array of the static batch for ``program`` (a variant of the scene program)."""
        return self.ctx.vertex_array(
            program,
            [(self.static_vbo, VERTEX_FORMAT, *VERTEX_ATTRS)],
            self.static_ibo,
            index_element_size=4,
        )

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
        cells whose box is further than ``lod_distance_m`` from it use their clustered
        index range. ``planes`` are :func:`frustum_planes` of ``viewproj`` if the caller
        has them already. ``min_size`` = (k, eye) drops cells whose box diagonal is less than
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
        ranges: list[tuple[int, int]] = []
        far = np.zeros(len(self.cells), bool)
        if lod_eye is not None:
            nearest = np.clip(lod_eye, self.cell_lo, self.cell_hi)
            far = np.sum((nearest - lod_eye) ** 2, axis=1) > lod_distance_m**2
        for k in vis:
            c = self.cells[int(k)]
            first, count = (c.lod_first, c.lod_count) if far[k] else (c.first, c.count)
            if count == 0:
                continue
            if ranges and ranges[-1][0] + ranges[-1][1] == first:
                ranges[-1] = (ranges[-1][0], ranges[-1][1] + count)
            else:
                ranges.append((first, count))
        return ranges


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
    n = planes[:, None, :3]
    # The box corner furthest along each plane normal (the "p-vertex").
    p = np.where(n >= 0, hi[None], lo[None])
    dist = np.sum(n * p, axis=2) + planes[:, 3:4]
    return np.all(dist >= 0, axis=0)
