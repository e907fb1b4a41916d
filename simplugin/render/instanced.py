"""Everything drawn with a per-instance model matrix: the levels of detail of repeated
static objects (:class:`LodGroup`) and the movers (:class:`MoverBatch`), in one
:class:`InstancedBatch` drawn with one multi-draw-indirect call."""

from __future__ import annotations

from dataclasses import dataclass, field

import moderngl
import numpy as np

from ..scene.model import Scene
from .meshdata import VERTEX_ATTRS, VERTEX_FORMAT, drawn_faces, interleave, mirrors


@dataclass
class MoverBatch:
    """A mover's (first index, index count) in the :class:`InstancedBatch` per level of
    detail: its full triangles, then their clustered versions (meshdata.LOD_CLUSTERS_M)."""

    name: str
    offset: np.ndarray  # node.matrix (offset in the mover frame)
    radius: float = 0.0  # bounding radius in the mover frame
    levels: list[tuple[int, int]] = field(default_factory=list)  # set by InstancedBatch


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
                v = interleave(
                    mesh.positions, mesh.normals, mesh.texcoords, mesh.material, mesh.indices
                )
                g.ranges.append((add(v, mesh.indices), mesh.indices.size))
            g.meshes = []  # the CPU copies are no longer needed
        for mb, v, lists in mover_parts:  # lists: full, then each clustered level
            at_level = add(v, np.concatenate([x.ravel() for x in lists]))
            mb.levels = []
            for x in lists:
                mb.levels.append((at_level, x.size))
                at_level += x.size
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
            # a variant's compiler may drop inputs it does not read (EQ6_NIGHT: the normal)
            skip_errors=True,
        )

    def draw(self, commands: np.ndarray, matrices: np.ndarray, mdi, timed, vao=None) -> int:
        """``commands`` (k, 3): first index, index count, instances; ``matrices`` (n, 4, 4):
        the instances' column-major float32 matrices, command by command. One
        multi-draw-indirect call with ``mdi``, else one instanced draw per command. Returns
        the number of GL draws."""
        vao = vao or self.vao
        if not len(commands) or vao is None:
            return 0
        c = np.asarray(commands, np.int64)
        if mdi:
            self.instance_buffer.write(np.ascontiguousarray(matrices, np.float32).tobytes())
            cmd = np.zeros((len(c), INDIRECT_COMMAND), np.uint32)
            cmd[:, 0], cmd[:, 1], cmd[:, 2] = c[:, 1], c[:, 2], c[:, 0]
            cmd[1:, 4] = np.cumsum(c[:-1, 2])
            self.indirect.write(cmd.tobytes())
            timed(vao.render_indirect, self.indirect, moderngl.TRIANGLES, len(c))
            return 1
        at = 0
        for first, count, n in c.tolist():
            self.instance_buffer.write(np.ascontiguousarray(matrices[at : at + n]).tobytes())
            timed(vao.render, moderngl.TRIANGLES, vertices=count, first=first, instances=n)
            at += n
        return len(c)

    def release(self) -> None:
        # self.vao is released with the renderer's program variants (render/variants.py)
        for o in (self.vbo, self.ibo, self.instance_buffer, self.indirect):
            if o is not None:
                o.release()
