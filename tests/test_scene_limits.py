"""Scene limits (issue 16, item 2): decoded memory, accessor counts against the real bytes,
node and LOD counts, linear-time walks, strict indices and strides, NaN, the material cap.

Each file is built here as a small glTF JSON with one data: buffer; every case was a crash,
a multi-gigabyte allocation or a minutes-long load before.
"""

from __future__ import annotations

import base64
import io
import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from simplugin.errors import SceneError
from simplugin.scene import gltf
from simplugin.scene.gltf import animation, limits, load_gltf, materials

TRI = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32)


def _doc(positions=TRI, indices=None, *, nodes=None, materials=None, extra_accessors=()):
    """A glTF dict with one mesh (positions, optional uint16 indices) and its buffer."""
    blob = positions.astype(np.float32).tobytes()
    views = [{"buffer": 0, "byteOffset": 0, "byteLength": len(blob)}]
    accessors = [{"bufferView": 0, "componentType": 5126, "count": len(positions), "type": "VEC3"}]
    prim = {"attributes": {"POSITION": 0}}
    if indices is not None:
        ib = np.asarray(indices, np.uint16).tobytes()
        views.append({"buffer": 0, "byteOffset": len(blob), "byteLength": len(ib)})
        accessors.append(
            {"bufferView": 1, "componentType": 5123, "count": len(indices), "type": "SCALAR"}
        )
        prim["indices"] = 1
        blob += ib
    accessors.extend(extra_accessors)
    if materials is not None:
        prim["material"] = 0
    doc = {
        "asset": {"version": "2.0"},
        "buffers": [
            {
                "byteLength": len(blob),
                "uri": "data:application/octet-stream;base64," + base64.b64encode(blob).decode(),
            }
        ],
        "bufferViews": views,
        "accessors": accessors,
        "meshes": [{"name": "m", "primitives": [prim]}],
        "nodes": nodes if nodes is not None else [{"mesh": 0}],
    }
    if materials is not None:
        doc["materials"] = materials
    return doc


def _write(tmp_path: Path, doc: dict, name="s.gltf") -> Path:
    p = tmp_path / name
    p.write_text(json.dumps(doc))
    return p


def _png_bytes(w, h) -> bytes:
    buf = io.BytesIO()
    Image.new("RGB", (w, h), (200, 120, 40)).save(buf, "PNG")
    return buf.getvalue()


def _textured(tmp_path, w, h) -> Path:
    doc = _doc(materials=[{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}])
    (tmp_path / "t.png").write_bytes(_png_bytes(w, h))
    doc["images"] = [{"uri": "t.png"}]
    doc["textures"] = [{"source": 0}]
    return _write(tmp_path, doc)


def _rss_of(code: str) -> tuple[int, str]:
    """(peak RSS in MiB, stdout) of ``python -c code``: the child's VmHWM (per address
    space, so unlike ru_maxrss it does not carry this test process's RSS over the exec)."""
    wrapped = (
        code + "\nhwm = [l for l in open('/proc/self/status') if l.startswith('VmHWM')][0]\n"
        "print('RSS', int(hwm.split()[1]) // 1024)\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", wrapped], capture_output=True, text=True, timeout=120
    )
    assert out.returncode == 0, out.stderr
    rss = int(out.stdout.split("RSS")[-1])
    return rss, out.stdout


# ---- decoded memory -------------------------------------------------------------------


def test_texture_over_the_pixel_limit_is_refused_before_decoding(tmp_path):
    p = _textured(tmp_path, 8192, 8192)  # a 276 KB PNG that decodes to 256 MiB
    with pytest.raises(SceneError, match="over the limit of 16777216 pixels"):
        load_gltf(p)


def test_largest_texture_with_a_derived_night_stays_small(tmp_path):
    """4096x4096, no emissive: the derived night (LUT, no float64 image temporaries) keeps
    the peak RSS of the whole load under 600 MiB (8.6 GB for 8192x8192 before)."""
    p = _textured(tmp_path, 4096, 4096)
    rss, out = _rss_of(
        "from simplugin.scene.gltf import load_gltf\n"
        f"s = load_gltf({str(p)!r})\n"
        "m = s.materials[0]\n"
        "print(m.night_source, m.night.shape, int(m.night[0, 0, 0]))\n"
    )
    print(f"\npeak RSS loading a 4096x4096 texture with derived night: {rss} MiB")
    assert "derived (4096, 4096, 4)" in out
    assert rss < 600


def test_derived_night_equals_the_float_formula():
    from simplugin.colour import linear_to_u8, u8_to_linear

    img = np.random.default_rng(1).integers(0, 256, (17, 13, 3), dtype=np.uint8)
    want = linear_to_u8(u8_to_linear(img) * gltf.NIGHT_FALLBACK_FACTOR)
    got = materials._lut_apply(img, [gltf.NIGHT_FALLBACK_FACTOR] * 3)
    assert np.array_equal(got, want)


def test_total_texture_pixels_are_bounded(tmp_path, monkeypatch):
    monkeypatch.setattr(limits, "MAX_TOTAL_TEXTURE_PIXELS", 64 * 64)
    p = _textured(tmp_path, 64, 64)  # day 64x64 + derived night 64x64 = twice the limit
    with pytest.raises(SceneError, match="textures exceed the limit"):
        load_gltf(p)


def test_accessor_without_buffer_view_counts_against_the_size_limit(tmp_path):
    """count 150,000,000 zeros (1.8 GB): refused by the byte budget, not a MemoryError."""
    doc = _doc()
    doc["accessors"].append({"componentType": 5126, "count": 150_000_000, "type": "VEC3"})
    doc["meshes"][0]["primitives"][0]["attributes"]["NORMAL"] = 1
    with pytest.raises(SceneError, match="size limit"):
        load_gltf(_write(tmp_path, doc))


# ---- strict indices and strides -------------------------------------------------------


@pytest.mark.parametrize(
    "mutate, pattern",
    [
        (lambda d: d["bufferViews"][0].update(byteStride=-12), "byteStride"),
        (lambda d: d["bufferViews"][0].update(byteStride=6), "byteStride"),
        (lambda d: d["bufferViews"][0].update(byteStride=8), "byteStride 8 < element size"),
        (lambda d: d["accessors"][0].update(count=-1), "count"),
        (lambda d: d["accessors"][0].update(byteOffset=-4), "byteOffset"),
        (lambda d: d["nodes"][0].update(mesh=-1), "non-negative integer"),
        (lambda d: d["meshes"][0]["primitives"][0]["attributes"].update(POSITION=-1), "index"),
        (lambda d: d.update(scenes=[{"nodes": [-1]}]), "non-negative"),
        (lambda d: d["nodes"].append({"children": [-1]}), "non-negative"),
        (lambda d: d["nodes"][0].update(mesh=True), "non-negative integer"),
        (lambda d: d["nodes"][0].update(translation=[0, float("nan"), 0]), "finite"),
        (lambda d: d["nodes"][0].update(rotation=[0, 0, 0, float("inf")]), "finite"),
        (lambda d: d["nodes"][0].update(matrix=[float("nan")] * 16), "finite"),
    ],
)
def test_strict_indices_strides_and_finite_transforms(tmp_path, mutate, pattern):
    doc = _doc()
    mutate(doc)
    text = json.dumps(doc)  # NaN/Infinity: Python's json writes and reads them
    p = tmp_path / "s.gltf"
    p.write_text(text)
    with pytest.raises(SceneError, match=pattern):
        load_gltf(p)


def test_negative_stride_never_reads_outside_the_buffer(tmp_path):
    """A negative stride used to pass the bounds check; as_strided then read heap bytes."""
    doc = _doc(np.arange(12 * 3, dtype=np.float32).reshape(12, 3))
    doc["bufferViews"][0]["byteStride"] = -12
    doc["accessors"][0]["count"] = 3
    doc["accessors"][0]["byteOffset"] = 120
    with pytest.raises(SceneError, match="byteStride"):
        load_gltf(_write(tmp_path, doc))


def test_signed_index_accessor_is_refused(tmp_path):
    doc = _doc(indices=[0, 1, 2])
    doc["accessors"][1]["componentType"] = 5122  # int16: -1 would wrap
    with pytest.raises(SceneError, match="unsigned"):
        load_gltf(_write(tmp_path, doc))


@pytest.mark.parametrize(
    "factor", [[float("nan"), 1, 1, 1], [1, 1, 1], [1, 1, -1, 1], [1, 1, 1, float("inf")]]
)
def test_bad_base_color_factor(tmp_path, factor):
    doc = _doc(materials=[{"pbrMetallicRoughness": {"baseColorFactor": factor}}])
    with pytest.raises(SceneError, match="baseColorFactor"):
        load_gltf(_write(tmp_path, doc))


def test_nan_emissive_factor(tmp_path):
    doc = _doc(materials=[{"emissiveFactor": [float("nan"), 0, 0]}])
    with pytest.raises(SceneError, match="emissiveFactor"):
        load_gltf(_write(tmp_path, doc))


def test_huge_vertices_are_refused(tmp_path):
    """3e38 is a finite float32; its normals overflowed and render failed (LinAlgError)."""
    with pytest.raises(SceneError, match="beyond"):
        load_gltf(_write(tmp_path, _doc(TRI * np.float32(3e38))))


def test_deep_json_is_one_scene_error(tmp_path):
    p = tmp_path / "deep.gltf"
    p.write_text('{"asset": {"version": "2.0"}, "extras": ' + "[" * 100_000 + "]" * 100_000 + "}")
    with pytest.raises(SceneError, match="nested too deeply"):
        load_gltf(p)


# ---- counts and linear walks ----------------------------------------------------------


def test_more_materials_than_the_renderer_takes_fail_in_scene_info(tmp_path):
    from simplugin.render.meshdata import MAX_MATERIALS

    assert gltf.MAX_MATERIALS == MAX_MATERIALS
    n = MAX_MATERIALS + 8
    doc = _doc(materials=[{"name": f"m{i}"} for i in range(n)])
    doc["meshes"] = [
        {"primitives": [{"attributes": {"POSITION": 0}, "material": i}]} for i in range(n)
    ]
    doc["nodes"] = [{"mesh": i} for i in range(n)]
    p = _write(tmp_path, doc)
    out = subprocess.run(
        [sys.executable, "-m", "simplugin", "scene-info", "--scene", str(p)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert out.returncode != 0
    assert "40 materials, over the renderer's limit of 32" in out.stderr
    assert "Traceback" not in out.stderr


def test_too_many_nodes(tmp_path, monkeypatch):
    monkeypatch.setattr(limits, "MAX_NODES", 10)
    with pytest.raises(SceneError, match="over the limit of 10"):
        load_gltf(_write(tmp_path, _doc(nodes=[{"mesh": 0}] * 11)))


def _count_local_calls(monkeypatch):
    calls = {"n": 0}
    real = animation._NodeTRS.local

    def counting(self, t):
        calls["n"] += 1
        return real(self, t)

    monkeypatch.setattr(animation._NodeTRS, "local", counting)
    return calls


def test_a_chain_of_4000_nodes_loads_in_linear_time(tmp_path, monkeypatch):
    """Each node's matrix is made once (it was once per ancestor: 8 million for 4,000)."""
    n = 4000
    nodes = [{"translation": [0.001, 0, 0], "children": [i + 1]} for i in range(n - 1)]
    nodes.append({"mesh": 0})
    calls = _count_local_calls(monkeypatch)
    t0 = time.perf_counter()
    scene = load_gltf(_write(tmp_path, _doc(nodes=nodes)))
    took = time.perf_counter() - t0
    print(f"\n4,000-node chain: {took:.2f} s, {calls['n']} local-matrix evaluations")
    assert calls["n"] <= n + 10
    assert scene.nodes[0].matrix[0, 3] == pytest.approx(0.001 * (n - 1))


def _animated_root_doc(n_movers: int) -> dict:
    times = np.array([0.0, 1.0], np.float32).tobytes()
    vals = np.array([[0, 0, 0], [1, 0, 0]], np.float32).tobytes()
    doc = _doc(TRI)
    blob = base64.b64decode(doc["buffers"][0]["uri"].split(",")[1])
    off = len(blob)
    blob += times + vals
    doc["buffers"][0] = {
        "byteLength": len(blob),
        "uri": "data:application/octet-stream;base64," + base64.b64encode(blob).decode(),
    }
    doc["bufferViews"] += [
        {"buffer": 0, "byteOffset": off, "byteLength": 8},
        {"buffer": 0, "byteOffset": off + 8, "byteLength": 24},
    ]
    doc["accessors"] += [
        {"bufferView": 1, "componentType": 5126, "count": 2, "type": "SCALAR"},
        {"bufferView": 2, "componentType": 5126, "count": 2, "type": "VEC3"},
    ]
    doc["animations"] = [
        {
            "samplers": [{"input": 1, "output": 2}],
            "channels": [{"sampler": 0, "target": {"node": 0, "path": "translation"}}],
        }
    ]
    doc["nodes"] = [{"children": list(range(1, n_movers + 1))}] + [
        {"mesh": 0, "translation": [i, 0, 0]} for i in range(n_movers)
    ]
    return doc


def test_8000_movers_under_one_animated_root(tmp_path):
    """The mover period came from a parent map rebuilt for every mover (8.6 s)."""
    t0 = time.perf_counter()
    scene = load_gltf(_write(tmp_path, _animated_root_doc(8000)))
    took = time.perf_counter() - t0
    print(f"\n8,000 movers under one animated root: {took:.2f} s")
    assert len(scene.movers) == 8000
    m = scene.movers["node_8000"]
    assert m.period_s == 1.0
    assert m.transform_at(0.5)[0, 3] == pytest.approx(0.5 + 7999)
    assert took < 8.0  # linear: about 1 s here; the quadratic walk took 8.6 s unloaded


def test_animated_depth_is_bounded(tmp_path, monkeypatch):
    monkeypatch.setattr(limits, "MAX_ANIMATED_DEPTH", 0)
    with pytest.raises(SceneError, match="animated nodes above"):
        load_gltf(_write(tmp_path, _animated_root_doc(1)))


def _lod_doc(n_nodes: int, n_ids: int) -> dict:
    doc = _doc(TRI)
    doc["nodes"] = [
        {"mesh": 0, "extensions": {"MSFT_lod": {"ids": [n_nodes + k for k in range(n_ids)]}}}
        for _ in range(n_nodes)
    ] + [{"mesh": 0} for _ in range(n_ids)]
    doc["scenes"] = [{"nodes": list(range(n_nodes))}]
    return doc


def test_msft_lod_levels_per_node_are_bounded(tmp_path):
    """300 nodes x 30 ids took over 120 s (a deviation measured per node and level)."""
    with pytest.raises(SceneError, match="30 MSFT_lod levels, over the limit of 8"):
        load_gltf(_write(tmp_path, _lod_doc(300, 30)))


def test_msft_lod_deviation_measured_once_per_mesh_pair(tmp_path, monkeypatch):
    from simplugin.scene import lod

    calls = {"n": 0}
    real = lod.surface_deviation

    def counting(*a):
        calls["n"] += 1
        return real(*a)

    monkeypatch.setattr(lod, "surface_deviation", counting)
    scene = load_gltf(_write(tmp_path, _lod_doc(300, 8)))
    assert len(scene.nodes) == 300
    assert calls["n"] == 1  # one (full, lod) mesh pair in the file
