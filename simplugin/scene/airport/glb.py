"""A small glTF 2.0 binary (``.glb``) writer for the generated airport.

Writes exactly the convention :mod:`simplugin.scene.gltf` reads: day texture as
``baseColorTexture``, night texture as ``emissiveTexture`` with ``emissiveFactor``
``[1, 1, 1]``, Eq. 5 coefficients in material ``extras.simplugin``, LINEAR animations
for movers, perspective cameras on named nodes, the airport in the scene's extras.
Texture coordinates are given in the project convention (``v = 0`` at the image
bottom) and flipped to glTF's here. Output is byte-for-byte deterministic.
"""

from __future__ import annotations

import json
import math
import struct

import numpy as np

_FLOAT, _UINT32 = 5126, 5125
_ARRAY_BUFFER, _ELEMENT_ARRAY_BUFFER = 34962, 34963


def look_rotation(eye, target, up=(0.0, 1.0, 0.0)) -> list[float]:
    """Quaternion ``[x, y, z, w]`` turning a glTF camera (looking down -Z) towards ``target``."""
    f = np.asarray(target, float) - np.asarray(eye, float)
    f /= np.linalg.norm(f)
    s = np.cross(f, up)
    s /= np.linalg.norm(s)
    u = np.cross(s, f)
    m = np.stack([s, u, -f], axis=1)  # columns: local X, Y, Z in world
    return matrix_to_quat(m)


def yaw_quat(yaw: float) -> list[float]:
    """Rotation about +Y by ``yaw`` radians (counter-clockwise seen from above)."""
    return [0.0, math.sin(yaw / 2), 0.0, math.cos(yaw / 2)]


def matrix_to_quat(m: np.ndarray) -> list[float]:
    tr = m[0, 0] + m[1, 1] + m[2, 2]
    if tr > 0:
        s = math.sqrt(tr + 1.0) * 2
        w, x, y, z = (
            0.25 * s,
            (m[2, 1] - m[1, 2]) / s,
            (m[0, 2] - m[2, 0]) / s,
            (m[1, 0] - m[0, 1]) / s,
        )
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2]) * 2
        w, x, y, z = (
            (m[2, 1] - m[1, 2]) / s,
            0.25 * s,
            (m[0, 1] + m[1, 0]) / s,
            (m[0, 2] + m[2, 0]) / s,
        )
    elif m[1, 1] > m[2, 2]:
        s = math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2]) * 2
        w, x, y, z = (
            (m[0, 2] - m[2, 0]) / s,
            (m[0, 1] + m[1, 0]) / s,
            0.25 * s,
            (m[1, 2] + m[2, 1]) / s,
        )
    else:
        s = math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1]) * 2
        w, x, y, z = (
            (m[1, 0] - m[0, 1]) / s,
            (m[0, 2] + m[2, 0]) / s,
            (m[1, 2] + m[2, 1]) / s,
            0.25 * s,
        )
    q = np.array([x, y, z, w])
    q /= np.linalg.norm(q)
    return [float(v) for v in q]


class GlbWriter:
    def __init__(self, generator: str = "simplugin build-airport"):
        self.doc: dict = {
            "asset": {"version": "2.0", "generator": generator},
            "buffers": [],
            "bufferViews": [],
            "accessors": [],
            "images": [],
            "samplers": [{"magFilter": 9729, "minFilter": 9987, "wrapS": 33071, "wrapT": 33071}],
            "textures": [],
            "materials": [],
            "meshes": [],
            "nodes": [],
            "cameras": [],
            "animations": [],
        }
        self.bin = bytearray()

    # -- raw data
    def _view(self, data: bytes, target: int | None = None) -> int:
        while len(self.bin) % 4:
            self.bin.append(0)
        view = {"buffer": 0, "byteOffset": len(self.bin), "byteLength": len(data)}
        if target is not None:
            view["target"] = target
        self.bin += data
        self.doc["bufferViews"].append(view)
        return len(self.doc["bufferViews"]) - 1

    def _accessor(self, arr: np.ndarray, typ: str, target: int | None, minmax: bool = False) -> int:
        if arr.dtype == np.uint32:
            comp = _UINT32
        else:
            arr = arr.astype("<f4")
            comp = _FLOAT
        arr = np.ascontiguousarray(arr)
        count = int(arr.size) if typ == "SCALAR" else int(arr.shape[0])
        acc = {
            "bufferView": self._view(arr.tobytes(), target),
            "componentType": comp,
            "count": count,
            "type": typ,
        }
        if minmax:
            a2 = arr.reshape(count, -1)
            acc["min"] = [float(v) for v in a2.min(axis=0)]
            acc["max"] = [float(v) for v in a2.max(axis=0)]
        self.doc["accessors"].append(acc)
        return len(self.doc["accessors"]) - 1

    # -- content
    def add_texture(self, encoded: bytes, mime: str, name: str) -> int:
        self.doc["images"].append(
            {"name": name, "mimeType": mime, "bufferView": self._view(encoded)}
        )
        self.doc["textures"].append({"sampler": 0, "source": len(self.doc["images"]) - 1})
        return len(self.doc["textures"]) - 1

    def add_material(self, name: str, day_tex: int, night_tex: int, coeffs: dict) -> int:
        self.doc["materials"].append(
            {
                "name": name,
                "pbrMetallicRoughness": {
                    "baseColorTexture": {"index": day_tex},
                    "metallicFactor": 0.0,
                    "roughnessFactor": 1.0,
                },
                "emissiveTexture": {"index": night_tex},
                "emissiveFactor": [1.0, 1.0, 1.0],
                "extras": {"simplugin": dict(coeffs)},
            }
        )
        return len(self.doc["materials"]) - 1

    def add_mesh(self, name, positions, normals, texcoords, indices, material: int) -> int:
        uv = np.asarray(texcoords, np.float32).copy()
        uv[:, 1] = 1.0 - uv[:, 1]  # project convention (v=0 bottom) -> glTF (v=0 top)
        attrs = {
            "POSITION": self._accessor(np.asarray(positions), "VEC3", _ARRAY_BUFFER, minmax=True),
            "NORMAL": self._accessor(np.asarray(normals), "VEC3", _ARRAY_BUFFER),
            "TEXCOORD_0": self._accessor(uv, "VEC2", _ARRAY_BUFFER),
        }
        idx = self._accessor(
            np.asarray(indices, np.uint32).reshape(-1), "SCALAR", _ELEMENT_ARRAY_BUFFER
        )
        self.doc["meshes"].append(
            {
                "name": name,
                "primitives": [
                    {"attributes": attrs, "indices": idx, "material": material, "mode": 4}
                ],
            }
        )
        return len(self.doc["meshes"]) - 1

    def add_node(
        self,
        name: str,
        *,
        mesh: int | None = None,
        camera: int | None = None,
        translation=None,
        rotation=None,
        extras: dict | None = None,
        lods: list[int] | None = None,
    ) -> int:
        """A node; ``lods`` are the nodes of its coarser levels of detail (MSFT_lod)."""
        node: dict = {"name": name}
        if lods:
            node["extensions"] = {"MSFT_lod": {"ids": [int(i) for i in lods]}}
        if mesh is not None:
            node["mesh"] = mesh
        if camera is not None:
            node["camera"] = camera
        if translation is not None:
            node["translation"] = [float(v) for v in translation]
        if rotation is not None:
            node["rotation"] = [float(v) for v in rotation]
        if extras:
            node["extras"] = extras
        self.doc["nodes"].append(node)
        return len(self.doc["nodes"]) - 1

    def add_camera(self, name: str, yfov_deg: float, znear: float, zfar: float, aspect=16 / 9):
        self.doc["cameras"].append(
            {
                "name": name,
                "type": "perspective",
                "perspective": {
                    "yfov": math.radians(yfov_deg),
                    "znear": znear,
                    "zfar": zfar,
                    "aspectRatio": aspect,
                },
            }
        )
        return len(self.doc["cameras"]) - 1

    def add_animation(self, name: str, node: int, times, translations, rotations) -> int:
        t = self._accessor(np.asarray(times, np.float32), "SCALAR", None, minmax=True)
        tr = self._accessor(np.asarray(translations, np.float32), "VEC3", None)
        ro = self._accessor(np.asarray(rotations, np.float32), "VEC4", None)
        self.doc["animations"].append(
            {
                "name": name,
                "samplers": [
                    {"input": t, "output": tr, "interpolation": "LINEAR"},
                    {"input": t, "output": ro, "interpolation": "LINEAR"},
                ],
                "channels": [
                    {"sampler": 0, "target": {"node": node, "path": "translation"}},
                    {"sampler": 1, "target": {"node": node, "path": "rotation"}},
                ],
            }
        )
        return len(self.doc["animations"]) - 1

    def to_bytes(self, roots: list[int], scene_name: str, scene_extras: dict) -> bytes:
        doc = dict(self.doc)
        while len(self.bin) % 4:
            self.bin.append(0)
        doc["buffers"] = [{"byteLength": len(self.bin)}]
        doc["scenes"] = [{"name": scene_name, "nodes": list(roots), "extras": scene_extras}]
        doc["scene"] = 0
        if any("MSFT_lod" in n.get("extensions", {}) for n in doc.get("nodes", [])):
            doc["extensionsUsed"] = ["MSFT_lod"]
        doc = {k: v for k, v in doc.items() if v != []}
        js = json.dumps(doc, separators=(",", ":"), sort_keys=False).encode("utf-8")
        js += b" " * (-len(js) % 4)
        total = 12 + 8 + len(js) + 8 + len(self.bin)
        out = bytearray(struct.pack("<4sII", b"glTF", 2, total))
        out += struct.pack("<II", len(js), 0x4E4F534A) + js
        out += struct.pack("<II", len(self.bin), 0x004E4942) + self.bin
        return bytes(out)
