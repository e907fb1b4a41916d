"""Pure parts of the GPU batching: level of detail by vertex clustering, frustum tests."""

from __future__ import annotations

import numpy as np
import pytest

from simplugin.render.gpu import CELL_M, MAX_CELLS_ACROSS, cells_across, frustum_test
from simplugin.render.meshdata import (
    LOD_CLUSTERS_M,
    cluster_levels,
    cluster_lod,
    lod_distance,
    lod_level,
)
from simplugin.render.meshdata import interleave as _interleave
from simplugin.scene.model import Camera
from simplugin.scene.primitives import box, uv_sphere


def _verts(mesh):
    return _interleave(mesh.positions, mesh.normals, mesh.texcoords, mesh.material)


def test_cluster_lod_coarsens_fine_detail_and_keeps_big_faces():
    s = uv_sphere(2.0, 0, segments=64, rings=32)
    v = _verts(s)
    lod = cluster_lod(v, s.indices, 1.0)
    assert 0 < len(lod) < len(s.indices) / 4
    assert lod.max() < len(v)
    assert np.all((lod[:, 0] != lod[:, 1]) & (lod[:, 1] != lod[:, 2]))  # no degenerate triangles
    b = box((20, 10, 30), 1)
    vb = _verts(b)
    assert np.array_equal(cluster_lod(vb, b.indices, 1.0), b.indices)  # nothing below 1 m


def test_cluster_lod_keeps_materials_apart():
    a = uv_sphere(1.0, 0, segments=32, rings=16)
    b = uv_sphere(1.0, 1, segments=32, rings=16)
    v = np.concatenate([_verts(a), _verts(b)])
    tris = np.concatenate([a.indices, b.indices + len(a.positions)])
    lod = cluster_lod(v, tris, 0.5)
    layer = v[lod, 8]
    assert np.all(layer[:, 0] == layer[:, 1]) and np.all(layer[:, 1] == layer[:, 2])
    assert set(np.unique(layer)) == {0.0, 1.0}


def test_lod_distance_is_where_a_cluster_is_lod_max_pixels():
    from simplugin.render.meshdata import LOD_CLUSTER_M, LOD_MAX_PIXELS

    d = lod_distance(360, 50.0)
    px = 2 * np.tan(np.radians(25.0)) * d / 360  # metres per pixel at that distance
    assert abs(LOD_CLUSTER_M / px - LOD_MAX_PIXELS) < 1e-9
    assert lod_distance(1080, 50.0) == 3 * d


def test_frustum_test_keeps_boxes_in_view_and_drops_those_behind():
    cam = Camera(
        "c", np.array([0.0, 10.0, 0.0]), np.array([0.0, 10.0, -100.0]), yfov_deg=60, zfar=1000
    )
    vp = cam.projection_matrix(16 / 9) @ cam.view_matrix()
    lo = np.array([[-5, 0, -60], [-5, 0, 50], [400, 0, -60], [-5, 0, -2000]], float)
    hi = lo + 10
    assert frustum_test(vp, lo, hi).tolist() == [True, False, False, False]


@pytest.mark.gl
def test_renderer_uses_lod_far_away_and_not_near(gl_handle, ctx):
    """The static batch draws fewer triangles with LOD from far, the same from near."""
    from simplugin.frame import LightingInputs
    from simplugin.render.offscreen import OffscreenTarget
    from simplugin.render.renderer import Renderer
    from simplugin.scene.model import Airport, Material, Node, Scene

    img = np.full((8, 8, 4), 200, np.uint8)
    mat = Material("m", img, img)
    spheres = [uv_sphere(3.0, 0, segments=48, rings=24)]
    nodes = []
    for i in range(5):
        m = np.eye(4)
        m[0, 3] = i * 400.0
        nodes.append(Node(f"s{i}", 0, m))
    near = Camera(
        "near", np.array([0.0, 5.0, 30.0]), np.array([800.0, 0.0, 0.0]), yfov_deg=50, zfar=5000
    )
    far = Camera(
        "far", np.array([-3000.0, 50.0, 0.0]), np.array([800.0, 0.0, 0.0]), yfov_deg=50, zfar=8000
    )
    scene = Scene([mat], spheres, nodes, [near, far], {}, Airport())
    li = LightingInputs(
        0.0, (0.0, 0.0, 86400.0, 86400.0), np.array([0, 1.0, 0]), np.ones(3), np.ones(3)
    )
    assert ctx is gl_handle.ctx
    target = OffscreenTarget(ctx, (320, 180))
    counts = {}
    for lod in (False, True):
        r = Renderer(ctx, scene, np.full((5, 4, 3), 0.2, np.float32), lod=lod, cull=False)
        for cam in (near, far):
            counts[(lod, cam.name)] = r.render(target.fbo, cam, (0, 0, 320, 180), li).triangles
        r.release()
    target.release()
    assert counts[(True, "far")] < counts[(False, "far")] / 2
    assert counts[(True, "near")] > counts[(True, "far")]


def test_lod_distance_from_a_projection_matrix():
    from simplugin.render.meshdata import lod_distance_for

    cam = Camera("c", np.zeros(3), np.array([0.0, 0.0, -1.0]), yfov_deg=55.0)
    assert (
        abs(lod_distance_for(cam.projection_matrix(16 / 9), 720) - lod_distance(720, 55.0)) < 1e-6
    )
    ortho = np.eye(4)
    assert lod_distance_for(ortho, 720) == float("inf")


def test_cluster_lod_of_some_triangles_uses_only_their_vertices():
    # two spheres in one buffer: clustering the second alone gives the same triangles as
    # clustering both and keeping the second's (representatives are its own vertices)
    a = uv_sphere(2.0, 0, segments=48, rings=24)
    b = uv_sphere(2.0, 0, segments=48, rings=24)
    vb = _verts(b)
    vb[:, 0] += 1.3  # overlapping, so a shared cube could pick the other sphere's vertex
    v = np.concatenate([_verts(a), vb])
    tb = b.indices.reshape(-1, 3) + len(a.positions)
    lod_b = cluster_lod(v, tb, 1.0)
    assert lod_b.min() >= len(a.positions)  # only the second sphere's vertices
    alone = cluster_lod(vb, b.indices.reshape(-1, 3), 1.0) + len(a.positions)
    assert np.array_equal(lod_b, alone)


def test_cells_are_about_cell_m_on_a_side():
    assert cells_across(4000.0) == 16  # the airport: 4 km of triangle centres
    assert cells_across(4001.0) == 17
    assert cells_across(10.0) == 1
    assert cells_across(0.0) == 1
    assert cells_across(1e6) == MAX_CELLS_ACROSS
    assert cells_across(1000.0, 100.0) == 10
    with pytest.raises(ValueError, match="cell size"):
        cells_across(100.0, 0.0)
    assert CELL_M == 250.0


def test_the_airport_batch_is_cut_into_cells_of_about_cell_m(gl_handle, ctx):
    from simplugin.render.renderer import Renderer
    from simplugin.scene import load_scene_named

    r = Renderer(ctx, load_scene_named(None))
    b = r.buffers
    nx, nz = b.grid
    assert nx >= 8 and nz >= 8, b.grid
    side = np.median(b.cell_hi - b.cell_lo, axis=0)  # boxes of the triangles in each cell
    assert side[0] < 1.5 * CELL_M and side[2] < 1.5 * CELL_M, side
    # the cells' full ranges tile the batch's triangles, and the clustered ones follow
    firsts = sorted(c.levels[0] for c in b.cells)
    assert firsts[0][0] == 0
    assert all(f0 + n0 == f1 for (f0, n0), (f1, _) in zip(firsts[:-1], firsts[1:], strict=True))
    end = firsts[-1][0] + firsts[-1][1]
    assert min(c.levels[1][0] for c in b.cells) == end
    # each level has no more triangles than the one before, and the coarser ones shed some
    counts = b.cell_levels[:, :, 1].sum(axis=0)
    assert len(counts) == 1 + len(LOD_CLUSTERS_M)
    assert all(a >= c for a, c in zip(counts[:-1], counts[1:], strict=True)), counts
    assert counts[-1] < 0.6 * counts[1], counts


def test_clustered_levels_get_coarser_and_start_where_their_cube_is_half_a_pixel():
    s = uv_sphere(30.0, 0, segments=96, rings=48)
    v = _verts(s)
    levels = cluster_levels(v, s.indices.reshape(-1, 3))
    assert len(levels) == len(LOD_CLUSTERS_M)
    sizes = [len(x) for x in levels]
    assert sizes == sorted(sizes, reverse=True) and sizes[-1] < sizes[0] / 4, sizes
    # level k from the first level's distance times LOD_CLUSTERS_M[k - 1] / LOD_CLUSTERS_M[0]
    d1 = 1000.0
    starts = [d1 * m / LOD_CLUSTERS_M[0] for m in LOD_CLUSTERS_M]
    assert lod_level(0.0, d1) == 0
    for k, start in enumerate(starts):
        assert lod_level(start - 1.0, d1) == k
        assert lod_level(start + 1.0, d1) == k + 1
    assert lod_level(starts[0] + 50.0, d1, radius_m=100.0) == 0  # its near side is nearer
    assert lod_level(np.array([0.0, 1e9]), d1).tolist() == [0, len(LOD_CLUSTERS_M)]


def test_cells_pick_coarser_levels_only_at_the_adapt_floor(gl_handle, ctx):
    from simplugin.render.meshdata import lod_distance_for
    from simplugin.render.renderer import Renderer
    from simplugin.scene import load_scene_named

    scene = load_scene_named(None)
    b = Renderer(ctx, scene).buffers
    cam = scene.camera("tower_cab")
    eye = np.asarray(cam.eye, np.float64)
    P = cam.projection_matrix(16 / 9)
    VP = P @ cam.view_matrix()

    def levels_used(height_px: int, lod_bias: float) -> set[int]:
        lod_d = lod_distance_for(P, height_px) / 2.0**lod_bias
        ranges = b.visible_ranges(VP, eye=eye, lod_eye=eye, lod_distance_m=lod_d)
        starts: dict[int, int] = {}  # a level the same as the one before shares its range
        for c in b.cells:
            for k, (first, n) in enumerate(c.levels):
                if n:
                    starts.setdefault(first, k)
        return {starts[first] for first, _ in ranges if first in starts}

    assert max(levels_used(720, 0.0)) <= 1  # full quality at 1280x720: the 1.5 m level at most
    floor = levels_used(180, 3.0)  # 1280x720 at scale 0.25, the ladder's LOD bias 3
    assert {0, len(LOD_CLUSTERS_M)} <= floor, floor  # the cab's own cell full, far ones 24 m


def _reference_ranges(b, VP, eye, lod_d):
    """visible_ranges the long way: each box's p-vertex against each plane, then each
    visible cell in turn, merged into the range before it where they touch."""
    from simplugin.render.gpu import frustum_planes
    from simplugin.render.meshdata import lod_level

    planes = frustum_planes(VP)
    n = planes[:, None, :3]
    p = np.where(n >= 0, b.cell_hi[None], b.cell_lo[None])
    vis = np.flatnonzero(np.all(np.sum(n * p, axis=2) + planes[:, 3:4] >= 0, axis=0))
    centre = (b.cell_lo[vis] + b.cell_hi[vis]) * 0.5
    vis = vis[np.argsort(np.sum((centre - eye) ** 2, axis=1), kind="stable")]
    ranges: list[tuple[int, int]] = []
    for ci in vis.tolist():
        d = float(np.linalg.norm(np.clip(eye, b.cell_lo[ci], b.cell_hi[ci]) - eye))
        first, count = (int(x) for x in b.cells[ci].levels[int(lod_level(d, lod_d))])
        if count and ranges and ranges[-1][0] + ranges[-1][1] == first:
            ranges[-1] = (ranges[-1][0], ranges[-1][1] + count)
        elif count:
            ranges.append((first, count))
    return ranges


@pytest.mark.gl
def test_visible_ranges_equal_the_cell_by_cell_reference_over_many_views(gl_handle, ctx):
    """The vectorised culling, LOD choice and merging give the same ranges, in the same
    order, as the cell-by-cell reference, from 200 eyepoints and headings over the airport."""
    from simplugin.render.meshdata import lod_distance_for
    from simplugin.render.renderer import Renderer
    from simplugin.scene import load_scene_named
    from simplugin.scene.model import Camera

    scene = load_scene_named(None)
    b = Renderer(ctx, scene).buffers
    rng = np.random.default_rng(3)
    lo, hi = b.cell_lo.min(axis=0), b.cell_hi.max(axis=0)
    for _ in range(200):
        eye = rng.uniform(lo, hi) + (0.0, rng.uniform(2.0, 400.0), 0.0)
        look = eye + rng.normal(size=3) * (1.0, 0.2, 1.0)
        cam = Camera("c", eye, look, yfov_deg=float(rng.uniform(20, 90)), zfar=30000.0)
        P = cam.projection_matrix(16 / 9)
        VP = P @ cam.view_matrix()
        lod_d = lod_distance_for(P, int(rng.choice([180, 360, 720]))) / 2.0 ** rng.integers(0, 4)
        got = b.visible_ranges(VP, eye=eye, lod_eye=eye, lod_distance_m=lod_d)
        assert got == _reference_ranges(b, VP, eye, lod_d)


@pytest.mark.gl
def test_movers_pick_their_clustered_level_by_the_cells_rule(gl_handle, ctx):
    from simplugin.frame import LightingInputs
    from simplugin.render.meshdata import lod_distance_for
    from simplugin.render.offscreen import OffscreenTarget
    from simplugin.render.renderer import Renderer
    from simplugin.scene.model import Airport, Material, Mover, Node, Scene

    img = np.full((8, 8, 4), 200, np.uint8)
    where = {"d": 0.0}

    def transform_at(_t):
        m = np.eye(4)
        m[2, 3] = -where["d"]
        return m

    sphere = uv_sphere(20.0, 0, segments=96, rings=48)
    scene = Scene(
        [Material("m", img, img)],
        [sphere],
        [Node("m0", 0, np.eye(4), mover="m0")],
        [Camera("c", np.zeros(3), np.array([0.0, 0.0, -1.0]), yfov_deg=50, zfar=50000)],
        {"m0": Mover("m0", "vehicle", transform_at, 1.0)},
        Airport(),
    )
    li = LightingInputs(
        0.0, (0.0, 0.0, 86400.0, 86400.0), np.array([0, 1.0, 0]), np.ones(3), np.ones(3)
    )
    r = Renderer(ctx, scene, np.full((5, 4, 3), 0.2, np.float32))
    mb = r.buffers.movers[0]
    drawn = []
    draw = r.buffers.instanced.draw
    r.buffers.instanced.draw = lambda cmds, *a: drawn.append(tuple(cmds[-1])) or draw(cmds, *a)
    target = OffscreenTarget(ctx, (320, 180))
    lod_d = lod_distance_for(scene.cameras[0].projection_matrix(320 / 180), 180)
    seen = set()
    for d in (30.0, 2 * lod_d, 6 * lod_d, 40 * lod_d):
        where["d"] = d
        r.render(target.fbo, scene.cameras[0], (0, 0, 320, 180), li)
        level = int(lod_level(d - mb.radius, lod_d))
        assert drawn[-1][:2] == mb.levels[level], (d, level)
        seen.add(level)
    assert seen == {0, 1, 2, 3}
    r.release()
