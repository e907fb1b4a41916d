"""Levels of detail from the file (glTF MSFT_lod): the deviation measure, the loader, the
pixel rule that picks a level, and the instanced draw that renders them."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from simplugin.errors import SceneError
from simplugin.scene.airport.glb import GlbWriter
from simplugin.scene.gltf import load_gltf
from simplugin.scene.lod import surface_deviation
from simplugin.scene.model import Airport, Camera, Material, Node, Scene
from simplugin.scene.primitives import box, uv_sphere

# ----------------------------------------------------------------------------- deviation


def _grid(n: int, size: float = 2.0):
    """A flat n x n quad grid on y = 0 centred at the origin."""
    xs = np.linspace(-size / 2, size / 2, n + 1)
    gx, gz = np.meshgrid(xs, xs)
    pos = np.stack([gx.ravel(), np.zeros(gx.size), gz.ravel()], axis=1)
    tris = []
    for i in range(n):
        for j in range(n):
            a = i * (n + 1) + j
            tris += [[a, a + 1, a + n + 2], [a, a + n + 2, a + n + 1]]
    return pos, np.array(tris)


def test_deviation_of_a_mesh_from_itself_and_from_a_coarser_tiling_of_the_same_plane_is_zero():
    pos, tris = _grid(8)
    coarse_pos, coarse_tris = _grid(1)
    assert surface_deviation(pos, tris, pos, tris) == pytest.approx(0.0, abs=1e-12)
    assert surface_deviation(pos, tris, coarse_pos, coarse_tris) == pytest.approx(0.0, abs=1e-12)


def test_deviation_finds_a_raised_vertex_and_a_scaled_cube():
    pos, tris = _grid(8)
    bumped = pos.copy()
    bumped[40, 1] = 0.3  # an inner vertex of the 9 x 9 grid
    coarse_pos, coarse_tris = _grid(1)
    assert surface_deviation(bumped, tris, coarse_pos, coarse_tris) == pytest.approx(0.3)
    # it is symmetric: the same from the other side
    assert surface_deviation(coarse_pos, coarse_tris, bumped, tris) == pytest.approx(0.3)
    small = box((2.0, 2.0, 2.0), 0)
    big = box((2.2, 2.2, 2.2), 0)
    big_pos = big.positions - [0.0, 0.1, 0.0]  # same centre (boxes stand on y = 0)
    # the farthest point is a corner: 0.1 along each axis
    assert surface_deviation(small.positions, small.indices, big_pos, big.indices) == (
        pytest.approx(0.1 * math.sqrt(3.0))
    )


def test_deviation_of_a_coarse_sphere_is_about_its_sagitta():
    fine = uv_sphere(10.0, 0, segments=96, rings=48)
    coarse = uv_sphere(10.0, 0, segments=12, rings=6)
    d = surface_deviation(fine.positions, fine.indices, coarse.positions, coarse.indices)
    # a 12-sided ring departs from its circle by r (1 - cos(pi / 12)) = 0.34 m at the edge
    # midpoints; the quads between rings sag further, but less than a 6-ring meridian chord
    assert 10.0 * (1 - math.cos(math.pi / 12)) <= d <= 10.0 * (1 - math.cos(math.pi / 6)) + 0.01


def test_deviation_needs_triangles():
    pos, tris = _grid(1)
    with pytest.raises(ValueError, match="triangles"):
        surface_deviation(pos, tris, pos, tris[:0])


# ----------------------------------------------------------------------------- loader

_PNG = None


def _png() -> bytes:
    import io

    from PIL import Image

    global _PNG
    if _PNG is None:
        buf = io.BytesIO()
        Image.fromarray(np.full((4, 4, 3), 180, np.uint8)).save(buf, format="PNG")
        _PNG = buf.getvalue()
    return _PNG


def _lod_file(tmp_path, *, ids=None, error_m=0.25, lod_mesh=True, mutate=None, name="lod.glb"):
    """A fine sphere node with two coarser levels (MSFT_lod), the first with a stated
    deviation, the second without (the loader measures it)."""
    w = GlbWriter("test")
    day = w.add_texture(_png(), "image/png", "day")
    mat = w.add_material("m", day, day, {"ka": 0.5, "kd": 0.8, "ks": 0.0, "shininess": 1})
    meshes = []
    for seg, ring in ((48, 24), (16, 8), (8, 4)):
        s = uv_sphere(2.0, 0, segments=seg, rings=ring)
        meshes.append(w.add_mesh(f"s{seg}", s.positions, s.normals, s.texcoords, s.indices, mat))
    extras = {"simplugin": {"lod_error_m": error_m}} if error_m is not None else None
    lod1 = w.add_node("ball_lod1", mesh=meshes[1] if lod_mesh else None, extras=extras)
    lod2 = w.add_node("ball_lod2", mesh=meshes[2])
    base = w.add_node(
        "ball", mesh=meshes[0], translation=(10.0, 0.0, 0.0), lods=ids or [lod2, lod1]
    )
    cam = w.add_camera("cam", 40.0, 0.3, 5000.0)
    view = w.add_node("view", camera=cam, translation=(0.0, 2.0, 30.0))
    p = tmp_path / name
    raw = w.to_bytes([base, view], "s", {})
    p.write_bytes(mutate(raw) if mutate else raw)
    return p


def test_loader_reads_msft_lod_levels_sorted_by_deviation(tmp_path):
    import json

    p = _lod_file(tmp_path)
    raw = p.read_bytes()
    doc = json.loads(raw[20 : 20 + int.from_bytes(raw[12:16], "little")])
    assert doc["extensionsUsed"] == ["MSFT_lod"]
    scene = load_gltf(p)
    # the levels are not drawn on their own: one node, with two levels
    (node,) = [n for n in scene.nodes]
    assert node.name == "ball"
    (m1, e1), (m2, e2) = node.lods
    assert scene.meshes[m1].name == "s16" and e1 == 0.25  # stated in the file
    measured = surface_deviation(
        scene.meshes[node.mesh].positions,
        scene.meshes[node.mesh].indices,
        scene.meshes[m2].positions,
        scene.meshes[m2].indices,
    )
    assert scene.meshes[m2].name == "s8" and e2 == pytest.approx(measured) and e2 > e1
    # the scene's triangle count is the full detail only
    assert scene.triangle_count == len(scene.meshes[node.mesh].indices)


@pytest.mark.parametrize(
    "kw, pattern",
    [
        (dict(ids=[99]), r"MSFT_lod id 99 is not another node"),
        (dict(ids=[2]), r"MSFT_lod id 2 is not another node"),  # itself
        (
            dict(mutate=lambda b: b.replace(b'"ids":[1,0]', b'"ids":["a"]')),
            r"MSFT_lod.ids must be a list of node indices",
        ),
        (dict(lod_mesh=False), r"MSFT_lod node 0 needs a mesh with one primitive"),
        (dict(error_m=-1.0), r"lod_error_m must be a number >= 0"),
        (dict(error_m="far"), r"lod_error_m must be a number >= 0"),
    ],
)
def test_bad_msft_lod_is_a_clear_error_naming_the_file(tmp_path, kw, pattern):
    p = _lod_file(tmp_path, **kw)
    with pytest.raises(SceneError, match=pattern) as info:
        load_gltf(p)
    assert "lod.glb" in str(info.value)


def test_committed_airport_has_aircraft_levels_of_detail():
    from simplugin.scene import load_scene, scene_summary

    scene = load_scene()
    with_lods = [n for n in scene.nodes if n.lods]
    assert len(with_lods) >= 12 and all(n.mover is None for n in with_lods)
    for n in with_lods:
        tris = [len(scene.meshes[n.mesh].indices)] + [
            len(scene.meshes[m].indices) for m, _ in n.lods
        ]
        errors = [e for _, e in n.lods]
        assert tris == sorted(tris, reverse=True) and tris[-1] < tris[0] / 4
        assert errors == sorted(errors) and 0.0 < errors[0] < 1.0
    groups = scene_summary(scene)["levels_of_detail"]  # what scene-info prints
    assert sum(g["instances"] for g in groups) == len(with_lods)
    assert all(len(g["triangles"]) == len(g["error_m"]) == 3 for g in groups)


# ----------------------------------------------------------------------------- renderer


def _lod_scene(distances, *, with_lods=True):
    """A fine sphere at each distance along -z, with a coarse level of stated deviation."""
    img = np.full((8, 8, 4), 200, np.uint8)
    mat = Material("m", img, img)
    fine = uv_sphere(3.0, 0, segments=64, rings=32)
    coarse = dataclasses.replace(uv_sphere(3.0, 0, segments=8, rings=4), name="coarse")
    err = surface_deviation(fine.positions, fine.indices, coarse.positions, coarse.indices)
    nodes = []
    for i, d in enumerate(distances):
        m = np.eye(4)
        m[:3, 3] = (0.0, 0.0, -d)
        nodes.append(Node(f"s{i}", 0, m, None, ((1, err),) if with_lods else ()))
    cam = Camera("c", np.zeros(3), np.array([0.0, 0.0, -1.0]), yfov_deg=50.0, zfar=20000.0)
    scene = Scene([mat], [fine, coarse], nodes, [cam], {}, Airport())
    return scene, err


def _inputs():
    from simplugin.frame import LightingInputs

    return LightingInputs(
        43200.0, (0.0, 0.0, 86400.0, 86400.0), np.array([0.3, 0.8, 0.5]), np.ones(3), np.ones(3)
    )


@pytest.mark.gl
def test_lod_level_switches_where_the_deviation_projects_to_half_a_pixel(gl_handle, ctx):
    from simplugin.render.meshdata import LOD_MAX_PIXELS, metres_per_pixel_at_1m
    from simplugin.render.renderer import Renderer

    scene, err = _lod_scene([10.0])
    r = Renderer(ctx, scene, np.full((5, 4, 3), 0.2, np.float32))
    cam = scene.cameras[0]
    P = cam.projection_matrix(16 / 9)
    mpp = metres_per_pixel_at_1m(P, 360)
    assert mpp == pytest.approx(2 * math.tan(math.radians(25.0)) / 360)
    b = r.buffers
    radius = b.lod_radius[0]
    # the distance to the nearest point of the sphere at which err is LOD_MAX_PIXELS
    switch = err / (LOD_MAX_PIXELS * mpp)
    VP = P @ cam.view_matrix()
    for d, expected in ((0.9 * switch, 0), (1.1 * switch, 1)):
        b.lod_centres[0] = (0.0, 0.0, -(d + radius))
        assert b.lod_levels(VP, cam.eye, mpp).tolist() == [expected], d
    # no LOD (mpp 0), and an instance behind the camera is culled (-1)
    assert b.lod_levels(VP, cam.eye, 0.0).tolist() == [0]
    b.lod_centres[0] = (0.0, 0.0, 5000.0)
    assert b.lod_levels(VP, cam.eye, mpp).tolist() == [-1]
    assert b.lod_levels(VP, cam.eye, mpp, cull=False).tolist() == [1]
    r.release()


@pytest.mark.gl
def test_instanced_full_detail_matches_the_static_batch(gl_handle, ctx):
    """With LOD off, the instanced path draws what the batch would: same pixels."""
    from simplugin.render.offscreen import OffscreenTarget
    from simplugin.render.renderer import Renderer

    distances = [8.0, 15.0, 30.0, 60.0]
    target = OffscreenTarget(ctx, (320, 180))
    images, stats = [], []
    for with_lods in (True, False):
        scene, _ = _lod_scene(distances, with_lods=with_lods)
        r = Renderer(ctx, scene, np.full((5, 4, 3), 0.2, np.float32), lod=False)
        assert bool(r.buffers.lod_groups) is with_lods
        s = r.render(target.fbo, scene.cameras[0], (0, 0, 320, 180), _inputs())
        stats.append((s.triangles, s.draw_calls))
        images.append(target.read().astype(int))
        r.release()
    target.release()
    assert stats[0][0] == stats[1][0]  # the same triangles
    diff = np.abs(images[0] - images[1]).max(axis=2)
    assert images[0].std() > 10  # the spheres are in the picture
    # matrices applied in the vertex shader instead of on the CPU: rounding only
    assert diff.max() <= 2 and np.count_nonzero(diff) <= 0.001 * diff.size


@pytest.mark.gl
def test_far_instances_draw_the_coarse_level_and_look_nearly_the_same(gl_handle, ctx):
    from simplugin.render.offscreen import OffscreenTarget
    from simplugin.render.renderer import Renderer

    scene, _ = _lod_scene([10.0, 400.0, 800.0, 1600.0])
    target = OffscreenTarget(ctx, (320, 180))
    out = {}
    for lod in (False, True):
        r = Renderer(ctx, scene, np.full((5, 4, 3), 0.2, np.float32), lod=lod)
        s = r.render(target.fbo, scene.cameras[0], (0, 0, 320, 180), _inputs())
        out[lod] = (s.triangles, target.read().astype(int))
        r.release()
    target.release()
    fine, coarse = len(scene.meshes[0].indices), len(scene.meshes[1].indices)
    assert out[False][0] == 4 * fine
    assert out[True][0] == fine + 3 * coarse  # the near one stays fine
    diff = np.abs(out[True][1] - out[False][1]).max(axis=2)
    # a deviation of at most half a pixel moves edge pixels only, a few of them
    assert np.count_nonzero(diff > 16) <= 20


def test_loading_and_rendering_do_not_import_the_build_only_libraries():
    """scipy and trimesh (the deviation measure) cost about 45 MB resident and 0.35 s of
    start-up: the renderer, the demo and a file that states its errors do without them."""
    import subprocess
    import sys

    code = (
        "import sys\n"
        "import simplugin.app, simplugin.plugin, simplugin.frameloop, simplugin.cli\n"
        "import simplugin.scene.airport.build\n"
        "from simplugin.scene import load_scene\n"
        "load_scene()\n"
        "print(sorted({m.split('.')[0] for m in sys.modules} & {'scipy', 'trimesh'}))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_lod_level_counts_the_level_starts_nearer_than_the_distance():
    from simplugin.render.meshdata import LOD_START_RATIOS, lod_level

    rng = np.random.default_rng(11)
    lod_d = 250.0
    starts = lod_d * np.asarray(LOD_START_RATIOS)
    d = np.concatenate([rng.uniform(0.0, 2.0 * starts[-1], 500), starts, starts + 1e-9])
    want = np.count_nonzero(d[:, None] > starts, axis=1)  # the rule, start by start
    assert np.array_equal(lod_level(d, lod_d), want)
    assert np.array_equal(lod_level(d + 30.0, lod_d, radius_m=30.0), want)
    assert lod_level(0.0, lod_d) == 0 and lod_level(1e9, lod_d) == len(starts)
