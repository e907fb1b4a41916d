"""FlightGear models in the scene: AC3D geometry in glTF axes on the texture pages,
the ``.stg`` placement rotation, and the nodes (with the ``rotate``/``spin`` animations)
of every placement. The generic models (``furniture``, ``generic``) go the same way.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..colour import u8_to_linear
from ..geodesy import LocalFrame
from ..scene.airport.glb import GlbWriter, matrix_to_quat
from ..scene.airport.ground import NIGHT_AMBIENT
from ..scene.airport.paint import compose_night
from . import ac3d
from .stg import ModelSpec, StgObject
from .textures import AirportImportError, Atlas, _fit, _lit_for, _load_image, _swatch

# AC3D axes -> glTF model axes at heading 0: FG model (x, -z, y) = (south, east, up);
# glTF (east, up, south) = (-z, y, x)
AC_TO_GL = np.array([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])


def _lit_night(lm: np.ndarray) -> Callable[[np.ndarray], np.ndarray]:
    """The night texture of a day texture ``d`` with FlightGear's ``_LIT`` image ``lm``: the
    lit image's light (times its alpha) over the day albedo at night ambient."""

    def night(d: np.ndarray) -> np.ndarray:
        m = _fit(lm, d.shape[1], d.shape[0])
        emission = u8_to_linear(m[..., :3]) * (m[..., 3:4] / 255.0)
        return compose_night(d, NIGHT_AMBIENT, emission)

    return night


def _ambient_night(d: np.ndarray) -> np.ndarray:
    """The night texture of a day texture with no ``_LIT`` image: the albedo at night ambient."""
    return compose_night(d, NIGHT_AMBIENT)


def _fg_to_gl(v) -> np.ndarray:
    """A FlightGear model-axes vector (x south, y east, z up) in glTF axes."""
    x, y, z = v
    return np.array([y, z, x], float)


@dataclass
class ModelGeometry:
    # (page key, self_lit) -> list of (positions, normals, uv, ac-material colours)
    static: dict
    spins: list  # (Spin, {page: (p, n, uv)})
    tris: int
    counts: Counter
    top: float  # highest point (m)


def _load_model(spec: ModelSpec, atlas: Atlas, counts: Counter) -> ModelGeometry:
    model = ac3d.read_ac(spec.ac)
    counts.update(model.counts)
    folder = spec.ac.parent
    off = _fg_to_gl(spec.offset)
    spin_of = {n: s for s in spec.spins for n in s.objects}
    static: dict = {}
    spins: dict = {}
    tris = 0
    top = 0.0
    for obj, mat, _path in ac3d.iter_objects(model.root):
        if obj.name in spec.hidden:
            counts["AC objects hidden (translucent effects)"] += 1
            continue
        tr = ac3d.triangles(obj, mat, counts)
        if tr is None:
            continue
        p = tr.positions @ AC_TO_GL.T + off
        n = tr.normals @ AC_TO_GL.T
        top = max(top, float(p[:, 1].max()))
        lit = obj.name in spec.self_lit
        if obj.texture:
            tex = folder / obj.texture
            if not tex.is_file():
                raise AirportImportError(f"{spec.ac}: texture {obj.texture!r} not found")
            key = (str(tex.resolve()), lit)
            if key not in atlas.items:
                day = _load_image(tex)
                lit_path = _lit_for(tex)
                night: np.ndarray | Callable[[np.ndarray], np.ndarray]
                if lit:
                    night = day
                elif lit_path is not None:
                    night = _lit_night(_load_image(lit_path))
                    counts["textures with _LIT night"] += 1
                else:
                    night = _ambient_night
                    counts["textures without _LIT (night = day x night ambient)"] += 1
                atlas.add(key, day, night)
            keys = [key] * len(tr.materials)
        else:  # untextured: a swatch of the AC material colour per triangle
            keys = []
            for mi in tr.materials:
                rgb = model.materials[mi].rgb if mi < len(model.materials) else (0.8, 0.8, 0.8)
                c = tuple(int(round(255 * min(max(v, 0.0), 1.0))) for v in rgb)
                keys.append(_swatch(atlas, c, lit))
            tr.texcoords[:] = 0.5
        target = static if obj.name not in spin_of else spins.setdefault(obj.name, {})
        keys_arr = np.array([hash(k) for k in keys])
        for key in dict.fromkeys(keys):
            sel = keys_arr == hash(key)
            sel3 = np.repeat(sel, 3)
            page, uv = atlas.remap(key, tr.texcoords[sel3])
            target.setdefault(page, []).append((p[sel3], n[sel3], uv))
        tris += len(tr.materials)
    spin_list = []
    for name, pages in spins.items():
        spin_list.append((spin_of[name], name, pages))
    return ModelGeometry(static, spin_list, tris, model.counts, top)


def generic_geometry(parts, atlas: Atlas, lit=frozenset()) -> ModelGeometry:
    """A generic model (``furniture`` or ``generic``: sRGB colour -> MeshBuilder, glTF
    axes) as model geometry on colour swatches; the colours in ``lit`` are self-lit."""
    static: dict = {}
    tris = 0
    top = 0.0
    for colour, b in parts.items():
        p, n, _uv, i = b.arrays()
        corners = np.asarray(i, np.int64).ravel()
        key = _swatch(atlas, colour, colour in lit)
        page, uv = atlas.remap(key, np.full((len(corners), 2), 0.5))
        static.setdefault(page, []).append((p[corners], n[corners], uv))
        tris += len(i)
        top = max(top, float(p[:, 1].max()))
    return ModelGeometry(static, [], tris, Counter(), top)


def _merge(parts):
    p = np.concatenate([a[0] for a in parts])
    n = np.concatenate([a[1] for a in parts])
    uv = np.concatenate([a[2] for a in parts])
    return p, n, uv, np.arange(len(p), dtype=np.uint32).reshape(-1, 3)


def _rot_y(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _rot_x(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _rot_z(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def stg_rotation(frame: LocalFrame, obj: StgObject) -> np.ndarray:
    """3 x 3 model -> world rotation of an .stg object (glTF axes): heading
    counter-clockwise about up (+ the meridian convergence), then pitch about FG's +Y
    (glTF +X), then roll about FG's +X (glTF +Z)."""
    h = math.radians(obj.heading) + frame.north_offset_rad(obj.lat, obj.lon)
    return _rot_y(h) @ _rot_x(math.radians(obj.pitch)) @ _rot_z(math.radians(obj.roll))


def _add_rotation_animation(w: GlbWriter, name: str, node: int, axis, period: float) -> None:
    times = np.linspace(0.0, period, 5)
    ax = np.asarray(axis, float)
    quats = []
    for k in range(5):
        a = 2 * math.pi * k / 4
        quats.append([*(ax * math.sin(a / 2)), math.cos(a / 2)])
    t = w._accessor(np.asarray(times, np.float32), "SCALAR", None, minmax=True)
    q = w._accessor(np.asarray(quats, np.float32), "VEC4", None)
    w.doc["animations"].append(
        {
            "name": name,
            "samplers": [{"input": t, "output": q, "interpolation": "LINEAR"}],
            "channels": [{"sampler": 0, "target": {"node": node, "path": "rotation"}}],
        }
    )


@dataclass
class Placed:
    """One placement of a model: ``key`` into the geometries, glTF position and 3 x 3
    rotation, the node's ``extras.simplugin``, and the model's offset (spin pivots)."""

    name: str
    key: str
    pos: np.ndarray
    rot: np.ndarray
    extras: dict
    offset: np.ndarray = field(default_factory=lambda: np.zeros(3))


def _model_meshes(w: GlbWriter, key: str, g: ModelGeometry, mats: dict) -> tuple[list, list]:
    stem = Path(key).stem
    meshes = []
    for page, parts in sorted(g.static.items()):
        p, n, uv, i = _merge(parts)
        meshes.append(w.add_mesh(f"{stem}_{page}", p, n, uv, i, mats[f"models_{page}"]))
    spin_meshes = []
    for spin, name, sp_pages in g.spins:
        for page, parts in sorted(sp_pages.items()):
            p, n, uv, i = _merge(parts)
            mesh = w.add_mesh(f"{stem}_{name}_{page}", p, n, uv, i, mats[f"models_{page}"])
            spin_meshes.append((spin, name, mesh))
    return meshes, spin_meshes


def _add_models(w: GlbWriter, placements: list[Placed], geoms: dict, mats: dict):
    """Nodes of every placement (its meshes written once per model); (roots, triangles,
    movers)."""
    model_mesh: dict = {}
    roots: list[int] = []
    tris = movers = 0
    for idx, pl in enumerate(placements):
        g = geoms[pl.key]
        if pl.key not in model_mesh:
            model_mesh[pl.key] = _model_meshes(w, pl.key, g, mats)
        meshes, spin_meshes = model_mesh[pl.key]
        base_name = f"{pl.name}_{idx}"
        kids = [w.add_node(f"{base_name}_{k}", mesh=m) for k, m in enumerate(meshes)]
        for spin, name, mesh in spin_meshes:
            c = pl.offset + _fg_to_gl(spin.centre)
            child = w.add_node(f"{base_name}_{name}_mesh", mesh=mesh, translation=-c)
            pivot = w.add_node(
                f"{name}_{idx}",
                translation=c,
                rotation=[0, 0, 0, 1],
                extras={"simplugin": {"kind": "radar"}},
            )
            w.doc["nodes"][pivot]["children"] = [child]
            _add_rotation_animation(
                w, f"{name}_{idx}", pivot, _fg_to_gl(spin.axis), 360.0 / abs(spin.deg_per_s)
            )
            if spin.deg_per_s < 0:
                w.doc["animations"][-1]["name"] += "_reverse"
            kids.append(pivot)
            movers += 1
        node = w.add_node(base_name, translation=pl.pos, rotation=matrix_to_quat(pl.rot))
        w.doc["nodes"][node]["children"] = kids
        w.doc["nodes"][node]["extras"] = {"simplugin": pl.extras}
        roots.append(node)
        tris += g.tris
    return roots, tris, movers
