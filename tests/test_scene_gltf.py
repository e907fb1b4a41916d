"""The glTF loader: conventions (v flip, image rows, coefficients, airport), animations,
cameras, and every error case naming the file."""

from __future__ import annotations

import base64
import io
import json
import math
import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from simplugin.errors import SceneError
from simplugin.scene.airport.glb import GlbWriter, look_rotation, yaw_quat
from simplugin.scene.gltf import GltfMaterial, load_gltf


def _png(rgb_top, rgb_bottom, size=(4, 4)) -> bytes:
    w, h = size
    a = np.zeros((h, w, 3), np.uint8)
    a[: h // 2] = rgb_top
    a[h // 2 :] = rgb_bottom
    buf = io.BytesIO()
    Image.fromarray(a).save(buf, format="PNG")
    return buf.getvalue()


def _tiny(tmp_path: Path, *, animate=True, name="tiny.glb", extras=None) -> Path:
    """One textured quad (static), one animated box, one camera."""
    w = GlbWriter("test")
    day = w.add_texture(_png((255, 0, 0), (0, 0, 255)), "image/png", "day")
    night = w.add_texture(_png((10, 10, 10), (200, 200, 0)), "image/png", "night")
    mat = w.add_material(
        "m", day, night, extras or {"ka": 0.5, "kd": 0.8, "ks": 0.2, "shininess": 10}
    )
    pos = np.array([[0, 0, 0], [1, 0, 0], [1, 0, -1], [0, 0, -1]], float)
    nrm = np.tile([0.0, 1.0, 0.0], (4, 1))
    uv = np.array([[0.25, 0.1], [1, 0.1], [1, 1], [0.25, 1]], float)
    quad = w.add_mesh("quad", pos, nrm, uv, [[0, 1, 2], [0, 2, 3]], mat)
    roots = [w.add_node("ground", mesh=quad, translation=(5.0, 0.0, 0.0))]
    if animate:
        node = w.add_node("car", mesh=quad, extras={"simplugin": {"kind": "vehicle"}})
        times = [0.0, 10.0, 20.0]
        tr = [[0, 0, 0], [100, 0, 0], [0, 0, 0]]
        ro = [yaw_quat(0.0), yaw_quat(math.pi / 2), yaw_quat(0.0)]
        w.add_animation("drive", node, times, tr, ro)
        roots.append(node)
    cam = w.add_camera("cam", 40.0, 0.3, 5000.0)
    eye, target = (0.0, 10.0, 20.0), (0.0, 0.0, 0.0)
    roots.append(
        w.add_node("view", camera=cam, translation=eye, rotation=look_rotation(eye, target))
    )
    ex = {
        "simplugin": {
            "airport": {
                "name": "T",
                "icao": "TEST",
                "lat": 10.5,
                "lon": -20.0,
                "elevation_m": 5.0,
                "timezone": "UTC",
            }
        }
    }
    p = tmp_path / name
    p.write_bytes(w.to_bytes(roots, "s", ex))
    return p


def test_conventions_round_trip(tmp_path):
    s = load_gltf(_tiny(tmp_path))
    assert s.source.endswith("tiny.glb")
    m = s.materials[0]
    assert isinstance(m, GltfMaterial) and m.has_day_texture and m.has_night_texture
    assert (m.ka, m.kd, m.ks, m.shininess) == (0.5, 0.8, 0.2, 10.0)
    # images: (H, W, 4) uint8, row 0 at the top of the PNG
    assert m.day.shape == (4, 4, 4) and m.day.dtype == np.uint8
    assert tuple(m.day[0, 0, :3]) == (255, 0, 0) and tuple(m.day[-1, 0, :3]) == (0, 0, 255)
    assert tuple(m.night[-1, 0, :3]) == (200, 200, 0)
    # texcoords come back in the project convention (v = 0 at the bottom)
    np.testing.assert_allclose(s.meshes[0].texcoords[0], [0.25, 0.1], atol=1e-6)
    assert s.triangle_count == 4
    ground = next(n for n in s.nodes if n.name == "ground")
    assert ground.mover is None
    np.testing.assert_allclose(ground.matrix[:3, 3], [5, 0, 0])
    a = s.airport
    assert (a.name, a.icao, a.lat, a.lon, a.elevation_m, a.timezone) == (
        "T",
        "TEST",
        10.5,
        -20.0,
        5.0,
        "UTC",
    )


def test_raw_gltf_v_is_flipped(tmp_path):
    p = _tiny(tmp_path)
    data = p.read_bytes()
    jlen = struct.unpack_from("<I", data, 12)[0]
    doc = json.loads(data[20 : 20 + jlen])
    acc = doc["accessors"][doc["meshes"][0]["primitives"][0]["attributes"]["TEXCOORD_0"]]
    view = doc["bufferViews"][acc["bufferView"]]
    binoff = 20 + jlen + 8
    uv = np.frombuffer(data, "<f4", 8, binoff + view["byteOffset"]).reshape(4, 2)
    np.testing.assert_allclose(uv[0], [0.25, 0.9], atol=1e-6)  # glTF: v = 0 at the top


def test_mover_is_a_pure_looping_function_of_time(tmp_path):
    s = load_gltf(_tiny(tmp_path))
    mv = s.movers["car"]
    assert mv.kind == "vehicle" and mv.period_s == 20.0
    car = next(n for n in s.nodes if n.name == "car")
    assert car.mover == "car"
    np.testing.assert_array_equal(car.matrix, np.eye(4))  # the mover is the whole placement
    np.testing.assert_allclose(mv.transform_at(5.0)[:3, 3], [50, 0, 0], atol=1e-9)
    # pure: asking for other times in between does not change the pose at 5 s
    first = mv.transform_at(5.0)
    for t in (17.0, -3.0, 5.5, 1e4):
        mv.transform_at(t)
    np.testing.assert_array_equal(mv.transform_at(5.0), first)
    np.testing.assert_allclose(mv.transform_at(25.0), mv.transform_at(5.0), atol=1e-9)
    np.testing.assert_allclose(mv.transform_at(-15.0), mv.transform_at(5.0), atol=1e-9)
    # rotation is slerped: half-way between 0 and 90 degrees of yaw is 45 degrees
    r = mv.transform_at(5.0)[:3, :3]
    fwd = r @ np.array([0.0, 0.0, -1.0])
    assert math.degrees(math.atan2(-fwd[0], -fwd[2])) == pytest.approx(45.0, abs=1e-6)
    assert not np.allclose(mv.transform_at(5.0), mv.transform_at(7.0))


def test_camera_from_node(tmp_path):
    s = load_gltf(_tiny(tmp_path))
    c = s.camera(None)
    assert c.name == "view"
    np.testing.assert_allclose(c.eye, [0, 10, 20], atol=1e-9)
    d = (c.target - c.eye) / np.linalg.norm(c.target - c.eye)
    np.testing.assert_allclose(d, np.array([0, -10, -20]) / math.hypot(10, 20), atol=1e-6)
    assert c.yfov_deg == pytest.approx(40.0) and c.znear == pytest.approx(0.3)
    assert c.zfar == pytest.approx(5000.0)


def _gltf_with_image_uri(tmp_path: Path, uri: str, write_png: str | None = None) -> Path:
    folder = tmp_path / "scene"
    folder.mkdir(exist_ok=True)
    if write_png:
        (folder / write_png).parent.mkdir(parents=True, exist_ok=True)
        (folder / write_png).write_bytes(_png((1, 2, 3), (4, 5, 6)))
    pos = np.array([[0, 0, 0], [1, 0, 0], [0, 0, -1]], "<f4")
    idx = np.array([0, 1, 2], "<u4")
    blob = pos.tobytes() + idx.tobytes()
    doc = {
        "asset": {"version": "2.0"},
        "buffers": [
            {
                "byteLength": len(blob),
                "uri": "data:application/octet-stream;base64," + base64.b64encode(blob).decode(),
            }
        ],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 36},
            {"buffer": 0, "byteOffset": 36, "byteLength": 12},
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"},
            {"bufferView": 1, "componentType": 5125, "count": 3, "type": "SCALAR"},
        ],
        "images": [{"uri": uri}],
        "textures": [{"source": 0}],
        "materials": [
            {
                "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}},
                "emissiveTexture": {"index": 0},
                "emissiveFactor": [1, 1, 1],
            }
        ],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "material": 0}]}],
        "nodes": [{"mesh": 0, "name": "tri"}],
        "scenes": [{"nodes": [0]}],
    }
    p = folder / "scene.gltf"
    p.write_text(json.dumps(doc))
    return p


def test_gltf_with_external_texture_loads(tmp_path):
    p = _gltf_with_image_uri(tmp_path, "tex/day%20one.png", write_png="tex/day one.png")
    s = load_gltf(p)
    assert tuple(s.materials[0].day[0, 0, :3]) == (1, 2, 3)
    assert len(s.cameras) == 1 and s.cameras[0].name == "default"  # no camera in the file
    np.testing.assert_allclose(s.meshes[0].normals, np.tile([0, 1, 0], (3, 1)), atol=1e-6)


@pytest.mark.parametrize(
    "uri, pattern",
    [
        ("missing.png", "not found"),
        ("../outside.png", "outside the scene folder"),
        ("/etc/passwd", "absolute path"),
        ("http://example.com/x.png", "not a relative file path"),
        ("file:///etc/passwd", "not a relative file path"),
    ],
)
def test_unsafe_or_missing_texture(tmp_path, uri, pattern):
    (tmp_path / "outside.png").write_bytes(_png((0, 0, 0), (0, 0, 0)))
    p = _gltf_with_image_uri(tmp_path, uri)
    with pytest.raises(SceneError, match=pattern) as e:
        load_gltf(p)
    assert str(p) in str(e.value)


def test_symlink_out_of_the_folder_is_refused(tmp_path):
    (tmp_path / "secret.png").write_bytes(_png((0, 0, 0), (0, 0, 0)))
    p = _gltf_with_image_uri(tmp_path, "link.png")
    (p.parent / "link.png").symlink_to(tmp_path / "secret.png")
    with pytest.raises(SceneError, match="outside the scene folder"):
        load_gltf(p)


def test_corrupt_texture(tmp_path):
    p = _gltf_with_image_uri(tmp_path, "bad.png")
    (p.parent / "bad.png").write_bytes(b"\x89PNG\r\n\x1a\nnot really")
    with pytest.raises(SceneError, match="cannot be decoded") as e:
        load_gltf(p)
    assert str(p) in str(e.value)


def test_missing_file(tmp_path):
    p = tmp_path / "nope.glb"
    with pytest.raises(SceneError, match="not found") as e:
        load_gltf(p)
    assert str(p) in str(e.value)


@pytest.mark.parametrize(
    "mutate",
    [
        lambda b: b"garbage that is not a scene",
        lambda b: b[: len(b) // 2],  # truncated GLB
        lambda b: b[:12] + b"\x00" * 8 + b[20:],  # chunk header wiped
        lambda b: b.replace(b'"POSITION"', b'"POSITIOX"'),  # no positions
        lambda b: b.replace(b'"bufferView":', b'"bufferView":9', 1),  # index out of range
    ],
)
def test_corrupt_file(tmp_path, mutate):
    good = _tiny(tmp_path)
    bad = tmp_path / "bad.glb"
    bad.write_bytes(mutate(good.read_bytes()))
    with pytest.raises(SceneError) as e:
        load_gltf(bad)
    assert str(bad) in str(e.value)


def test_size_limit(tmp_path):
    p = _tiny(tmp_path)
    size = p.stat().st_size
    load_gltf(p, max_bytes=size)  # exactly at the limit is fine
    with pytest.raises(SceneError, match="size limit") as e:
        load_gltf(p, max_bytes=size - 1)
    assert str(p) in str(e.value)


def test_size_limit_counts_external_files(tmp_path):
    p = _gltf_with_image_uri(tmp_path, "t.png", write_png="t.png")
    limit = p.stat().st_size + 10  # the scene file fits, its texture does not
    with pytest.raises(SceneError, match="size limit"):
        load_gltf(p, max_bytes=limit)


def test_bad_coefficients(tmp_path):
    p = _tiny(tmp_path, extras={"ka": -1})
    with pytest.raises(SceneError, match="ka"):
        load_gltf(p)


def test_material_without_emissive_gets_a_derived_night(tmp_path):
    p = _gltf_with_image_uri(tmp_path, "t.png", write_png="t.png")
    doc = json.loads(p.read_text())
    del doc["materials"][0]["emissiveTexture"]
    del doc["materials"][0]["emissiveFactor"]
    p.write_text(json.dumps(doc))
    m = load_gltf(p).materials[0]
    assert m.has_day_texture and not m.has_night_texture and m.night_source == "derived"
    assert m.night.shape == m.day.shape and m.night[..., :3].max() < m.day[..., :3].max()


def test_cli_error_exits_4_with_one_line(tmp_path):
    p = tmp_path / "missing.glb"
    r = subprocess.run(
        [sys.executable, "-m", "simplugin", "scene-info", "--scene", str(p)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 4  # the scene exit code (simplugin.errors)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and str(p) in lines[0]


def test_extras_as_json_string_like_a_blender_custom_property(tmp_path):
    p = _gltf_with_image_uri(tmp_path, "t.png", write_png="t.png")
    doc = json.loads(p.read_text())
    doc["materials"][0]["extras"] = {"simplugin": '{"ks": 0.4, "shininess": 50}'}
    doc["scenes"][0]["extras"] = {"simplugin": '{"airport": {"icao": "EDDF", "lat": 50.03}}'}
    p.write_text(json.dumps(doc))
    s = load_gltf(p)
    assert (s.materials[0].ks, s.materials[0].shininess) == (0.4, 50.0)
    assert (s.airport.icao, s.airport.lat, s.airport.lon) == ("EDDF", 50.03, 16.5697)
    doc["materials"][0]["extras"] = {"simplugin": "{not json"}
    p.write_text(json.dumps(doc))
    with pytest.raises(SceneError, match="not valid JSON"):
        load_gltf(p)


def test_linear_channels_match_independent_interpolation():
    """The plain-float LINEAR path (run per animated node per frame) against numpy's interp
    for translations and scipy's Slerp for rotations, looping included."""
    from scipy.spatial.transform import Rotation, Slerp

    from simplugin.scene.gltf.animation import _Channel

    rng = np.random.default_rng(7)
    times = np.cumsum(rng.uniform(0.5, 3.0, 12))
    times -= times[0]
    duration = float(times[-1]) + 2.0  # the animation runs on 2 s after the last key
    pos = rng.normal(size=(12, 3)) * 50
    quats = Rotation.random(12, random_state=3).as_quat()  # x, y, z, w like glTF
    tr = _Channel("translation", times, pos, "LINEAR", duration)
    ro = _Channel("rotation", times, quats, "LINEAR", duration)
    slerp = Slerp(times, Rotation.from_quat(quats))
    for t in rng.uniform(-duration, 3 * duration, 400):
        local = math.fmod(t, duration) % duration
        want_p = [np.interp(min(local, times[-1]), times, pos[:, k]) for k in range(3)]
        assert np.allclose(tr.at(t), want_p, atol=1e-9)
        want_q = slerp(min(local, times[-1])).as_quat()
        got_q = np.asarray(ro.at(t))
        assert min(np.abs(got_q - want_q).max(), np.abs(got_q + want_q).max()) < 1e-6
