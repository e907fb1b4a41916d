"""Back faces are culled (glTF's rule: counter-clockwise is the front); a double-sided
material (glTF ``doubleSided``) is drawn from both sides, lit with the normal of the side in
view; a node matrix that mirrors (negative determinant) keeps its faces. Real EGL context,
pixels read back; each case against the same quad drawn front-on."""

from __future__ import annotations

import json

import numpy as np
import pytest

from simplugin.frame import FrameComposer, to_utc
from simplugin.render.meshdata import drawn_faces, mirrors
from simplugin.render.offscreen import OffscreenTarget
from simplugin.render.renderer import Renderer
from simplugin.scene.model import Airport, Camera, Material, Mover, Node, Scene
from simplugin.scene.primitives import quad
from simplugin.state import Weather
from simplugin.sun import DEFAULT_DATE

SIZE = (64, 48)
CENTRE = (SIZE[1] // 2, SIZE[0] // 2)


def _material(double_sided: bool) -> Material:
    px = np.full((4, 4, 4), (150, 120, 90, 255), np.uint8)
    return Material("m", px, px.copy(), ks=0.0, double_sided=double_sided)


def _scene(facing_camera: bool, double_sided: bool, matrix=None, moving=False) -> Scene:
    # the camera at the origin looks down -z at a quad 20 m away; its normal right x up is
    # +z (towards the camera) or -z (away: only its back face is in view)
    right = (3.0, 0.0, 0.0) if facing_camera else (-3.0, 0.0, 0.0)
    mesh = quad((0.0, 0.0, -20.0), right, (0.0, 3.0, 0.0), 0)
    cam = Camera("c", np.zeros(3), np.array([0.0, 0.0, -1.0]), yfov_deg=40.0, znear=0.5, zfar=500)
    node = Node("n", 0, np.eye(4) if matrix is None else np.asarray(matrix, float))
    movers = {}
    if moving:
        node.mover = "mv"
        movers["mv"] = Mover("mv", "vehicle", lambda t: np.eye(4), 10.0)
    return Scene([_material(double_sided)], [mesh], [node], [cam], movers, Airport())


@pytest.fixture(scope="module")
def inputs():
    comp = FrameComposer(Airport(), None, keyframes="sun", fade_s=0.0)
    li = comp.inputs(to_utc(DEFAULT_DATE, 12 * 3600.0, "Europe/Vienna"), Weather("clear"))
    return comp.ambient, li


def _centre(ctx, scene: Scene, inputs) -> np.ndarray:
    ambient, li = inputs
    r = Renderer(ctx, scene, ambient)
    target = OffscreenTarget(ctx, SIZE)
    try:
        r.render(target.fbo, scene.cameras[0], (0, 0, *SIZE), li)
        return target.read().astype(int)[CENTRE]
    finally:
        target.release()
        r.release()


@pytest.mark.gl
@pytest.mark.parametrize("moving", [False, True], ids=["static", "mover"])
def test_back_face_culled_unless_double_sided(ctx, inputs, moving):
    front = _centre(ctx, _scene(True, False, moving=moving), inputs)
    behind = np.eye(4)
    behind[2, 3] = 40.0  # the quad moved behind the camera: the centre pixel is sky
    sky = _centre(ctx, _scene(True, False, matrix=behind), inputs)
    back = _centre(ctx, _scene(False, False, moving=moving), inputs)
    both = _centre(ctx, _scene(False, True, moving=moving), inputs)
    assert np.abs(front - sky).max() > 20  # the quad is in the picture
    assert np.array_equal(back, sky)  # its back face is not drawn
    # drawn from behind with the flipped normal: the same light as the quad seen front-on
    assert np.array_equal(both, front)


@pytest.mark.gl
def test_mirrored_node_keeps_its_faces(ctx, inputs):
    front = _centre(ctx, _scene(True, False), inputs)
    mirrored = np.diag([-1.0, 1.0, 1.0, 1.0])  # x -> -x: the winding turns around
    assert mirrors(mirrored) and not mirrors(np.eye(4))
    assert np.array_equal(_centre(ctx, _scene(True, False, matrix=mirrored), inputs), front)


def test_drawn_faces_duplicates_only_double_sided():
    one = _scene(True, False)
    two = _scene(True, True)
    assert drawn_faces(one, 0) is one.meshes[0]
    m = drawn_faces(two, 0)
    assert len(m.indices) == 4 and len(m.positions) == 8
    assert np.array_equal(m.normals[4:], -m.normals[:4])
    flipped = drawn_faces(one, 0, mirrored=True)
    assert np.array_equal(flipped.indices, one.meshes[0].indices[:, ::-1])


def test_gltf_double_sided_is_read(tmp_path):
    from simplugin.scene.gltf import load_gltf

    doc = {
        "asset": {"version": "2.0"},
        "materials": [{"name": "a", "doubleSided": True}, {"name": "b"}],
    }
    pos = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32).tobytes()
    doc["buffers"] = [{"byteLength": len(pos), "uri": "data:application/octet-stream;base64,"}]
    import base64

    doc["buffers"][0]["uri"] += base64.b64encode(pos).decode()
    doc["bufferViews"] = [{"buffer": 0, "byteLength": len(pos)}]
    doc["accessors"] = [
        {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
         "min": [0, 0, 0], "max": [1, 1, 0]}
    ]  # fmt: skip
    doc["meshes"] = [
        {"primitives": [{"attributes": {"POSITION": 0}, "material": 0}]},
        {"primitives": [{"attributes": {"POSITION": 0}, "material": 1}]},
    ]
    doc["nodes"] = [{"mesh": 0}, {"mesh": 1}]
    doc["scenes"] = [{"nodes": [0, 1]}]
    path = tmp_path / "two.gltf"
    path.write_text(json.dumps(doc))
    scene = load_gltf(path)
    sides = {m.name: m.double_sided for m in scene.materials}
    assert sides == {"a": True, "b": False}
