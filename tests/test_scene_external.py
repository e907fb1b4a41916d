"""A third-party scene through the loader: the real FlightGear LOWW control tower (AC3D,
day texture + ``_LIT`` night texture, a rotating radar), converted here to a ``.gltf``
with external files that follows the convention, then loaded.

Reads ``shared/external/loww`` (never copied into the repository); skipped without it.
"""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest

from simplugin.scene.gltf import load_gltf

pytestmark = pytest.mark.external

_ROOT = Path(__file__).resolve().parents[1]
_CANDIDATES = [
    _ROOT / "shared" / "external" / "loww",
    _ROOT.parent / "shared" / "external" / "loww",
]
LOWW = next((p for p in _CANDIDATES if (p / "LOWW_tower.ac").is_file()), None)


def _parse_ac(path: Path) -> list[dict]:
    """The tower through the package's AC3D reader (simplugin.importers.ac3d): poly
    objects with their texture, vertices and triangles (model frame, AC3D axes)."""
    from collections import Counter

    from simplugin.importers.ac3d import iter_objects, read_ac, triangles

    model = read_ac(path)
    objs = []
    for obj, matrix, _ in iter_objects(model.root):
        tr = triangles(obj, matrix, Counter())
        if tr is None:
            continue
        n = len(tr.materials)
        pos, uv = tr.positions.reshape(n, 3, 3), tr.texcoords.reshape(n, 3, 2)
        objs.append(
            {
                "type": obj.kind,
                "name": obj.name,
                "loc": np.zeros(3),  # positions are already in the model frame
                "texture": obj.texture,
                "pos": pos,
                "tris": [
                    tuple(
                        (k, float(uv[t, j, 0]), float(uv[t, j, 1])) for j, k in enumerate((0, 1, 2))
                    )
                    for t in range(n)
                ],
            }
        )
    return objs


def _write_gltf(objs: list[dict], folder: Path) -> tuple[Path, int]:
    blob = bytearray()
    views, accessors, meshes, nodes = [], [], [], []

    def add(arr: np.ndarray, typ: str, comp: int) -> int:
        while len(blob) % 4:
            blob.append(0)
        views.append({"buffer": 0, "byteOffset": len(blob), "byteLength": arr.nbytes})
        blob.extend(arr.tobytes())
        acc = {"bufferView": len(views) - 1, "componentType": comp, "count": len(arr), "type": typ}
        if typ == "VEC3":
            acc["min"], acc["max"] = arr.min(0).tolist(), arr.max(0).tolist()
        accessors.append(acc)
        return len(accessors) - 1

    total = 0
    for o in objs:
        pos, uv = [], []
        for t, tri in enumerate(o["tris"]):
            for vi, u, v in tri:
                pos.append(o["pos"][t, vi])
                uv.append((u, 1.0 - v))  # AC3D v is up (OpenGL), glTF v is down
        pos = np.asarray(pos, "<f4")
        idx = np.arange(len(pos), dtype="<u4")
        total += len(pos) // 3
        mat = 0 if o["texture"] else 1
        prim = {
            "attributes": {
                "POSITION": add(pos, "VEC3", 5126),
                "TEXCOORD_0": add(np.asarray(uv, "<f4"), "VEC2", 5126),
            },
            "indices": add(idx, "SCALAR", 5125),
            "material": mat,
        }
        meshes.append({"name": o["name"], "primitives": [prim]})
        node = {"name": o["name"], "mesh": len(meshes) - 1, "translation": o["loc"].tolist()}
        nodes.append(node)
    # the SMR radar turns once a second about its own vertical axis
    smr = next(i for i, o in enumerate(objs) if o["name"] == "SMR")
    times = np.array([0.0, 0.25, 0.5, 0.75, 1.0], "<f4")
    quats = np.array(
        [[0, math.sin(a / 2), 0, math.cos(a / 2)] for a in np.radians([0, 90, 180, 270, 360])],
        "<f4",
    )
    t_acc = add(times, "SCALAR", 5126)
    accessors[t_acc]["min"], accessors[t_acc]["max"] = [0.0], [1.0]
    q_acc = add(quats, "VEC4", 5126)
    nodes[smr]["extras"] = {"simplugin": {"kind": "radar"}}
    (folder / "tower.bin").write_bytes(bytes(blob))
    shutil.copy(LOWW / "LOWW_tower.png", folder / "LOWW_tower.png")
    shutil.copy(LOWW / "LOWW_Tower_LIT.png", folder / "LOWW_Tower_LIT.png")
    doc = {
        "asset": {"version": "2.0", "generator": "test_scene_external"},
        "buffers": [{"byteLength": len(blob), "uri": "tower.bin"}],
        "bufferViews": views,
        "accessors": accessors,
        "images": [{"uri": "LOWW_tower.png"}, {"uri": "LOWW_Tower_LIT.png"}],
        "textures": [{"source": 0}, {"source": 1}],
        "materials": [
            {
                "name": "tower",
                "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}},
                "emissiveTexture": {"index": 1},
                "emissiveFactor": [1, 1, 1],
                "extras": {"simplugin": {"ks": 0.2, "shininess": 24}},
            },
            {"name": "radar", "pbrMetallicRoughness": {"baseColorFactor": [0.21, 0.21, 0.21, 1]}},
        ],
        "meshes": meshes,
        "nodes": nodes + [{"name": "view", "camera": 0, "translation": [0, 60, 200]}],
        "cameras": [{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 1.0}}],
        "animations": [
            {
                "samplers": [{"input": t_acc, "output": q_acc}],
                "channels": [{"sampler": 0, "target": {"node": smr, "path": "rotation"}}],
            }
        ],
        "scenes": [
            {
                "nodes": list(range(len(nodes) + 1)),
                "extras": {"simplugin": {"airport": {"name": "LOWW tower", "icao": "LOWW"}}},
            }
        ],
    }
    p = folder / "loww_tower.gltf"
    p.write_text(json.dumps(doc))
    return p, total


@pytest.mark.skipif(LOWW is None, reason="shared/external/loww not available")
def test_flightgear_loww_tower_loads(tmp_path):
    objs = _parse_ac(LOWW / "LOWW_tower.ac")
    assert {o["name"] for o in objs} >= {"Building", "Pulpit", "SMR"}
    path, triangles = _write_gltf(objs, tmp_path)
    s = load_gltf(path)
    assert s.triangle_count == triangles > 1000
    tower = next(m for m in s.materials if m.name == "tower")
    assert tower.has_day_texture and tower.has_night_texture
    assert tower.day.shape[2] == 4 and tower.night.shape[2] == 4
    assert (tower.ks, tower.shininess) == (0.2, 24.0)
    # the _LIT texture is the night: mostly dark with lit windows, unlike the day texture
    assert tower.night[..., :3].mean() < tower.day[..., :3].mean()
    radar = next(m for m in s.materials if m.name == "radar")
    assert not radar.has_day_texture and radar.night_source == "derived"
    mv = s.movers["SMR"]
    assert mv.kind == "radar" and mv.period_s == 1.0
    a, b = mv.transform_at(0.0), mv.transform_at(0.25)
    np.testing.assert_allclose(b[:3, :3] @ [1, 0, 0], [0, 0, -1], atol=1e-6)  # 90 degrees
    np.testing.assert_allclose(mv.transform_at(7.25), b, atol=1e-5)
    np.testing.assert_array_equal(a[:3, 3], mv.transform_at(0.6)[:3, 3])  # turns in place
    assert s.cameras[0].name == "view" and s.airport.name == "LOWW tower"
    # v flipped into the project convention: the AC3D file's own v values come back
    building = next(me for me in s.meshes if me.name == "Building")
    u0, v0 = objs[0]["tris"][0][0][1:]
    np.testing.assert_allclose(building.texcoords[0], [u0, v0], atol=1e-5)
