"""Build a real airport scene: apt.dat ground + FlightGear models -> one ``.glb``.

Reuses the procedural airport's writer (``scene.airport.glb.GlbWriter``), its lamp-pool
bake and night-texture composition (``lamps.bake_lamp_pools``, ``paint.compose_night``)
and its parked aircraft (``models.aircraft``, ``atlases.paint_aircraft``).

Textures: the renderer keeps one texture array per day/night with every layer the same
size, so the importer packs what it has into few square pages of ``texture_size``:

* ``grass``, ``asphalt``, ``concrete``, ``shoulder``, ``paint_white``, ``paint_yellow``:
  one layer each, covering the whole airport extent (the night layers carry the baked
  lamp pools and light strings).
* ``models_N``: the FlightGear model textures, each resampled to fit a page (at most
  ``texture_size`` per side, powers of two) and packed in columns; untextured AC
  materials become small colour swatches in the same pages.
* ``aircraft``: the procedural aircraft atlas.

Night textures, in linear light: ground = albedo x (night ambient + lamp pools) + light
glows; a model texture ``X.png`` with ``X_LIT.png`` beside it (case-insensitive) = albedo
x night ambient + the ``_LIT`` light map; without ``_LIT`` = albedo x night ambient only;
objects lit by an ``emission`` material animation in their ``.xml`` (lamp heads) = the
day texture itself.
"""

from __future__ import annotations

import io
import logging
import math
import os
import tempfile
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from PIL import Image

from ..colour import u8_to_linear
from ..errors import SimPluginError
from ..geodesy import LocalFrame
from ..scene.airport import atlases as A
from ..scene.airport import models as M
from ..scene.airport.glb import GlbWriter, look_rotation, matrix_to_quat, yaw_quat
from ..scene.airport.ground import LED, MAST_INTENSITY, NIGHT_AMBIENT
from ..scene.airport.lamps import Lamp, bake_lamp_pools
from ..scene.airport.paint import add_glows, compose_night, encode, fractal_noise
from . import ac3d
from . import furniture as F
from .aptdat import Airport as AptAirport
from .aptdat import read_aptdat, skipped_by_kind
from .layout import DECAL_HEIGHT, Layout, Light, build_layout, triangulate
from .stg import ModelSpec, StgObject, read_model_xml, read_stg
from .terrain import Terrain, fit_terrain

log = logging.getLogger(__name__)


class AirportImportError(SimPluginError):
    """The import failed (bad texture, unreadable model ...)."""


GROUND_DAY = {  # sRGB albedo, noise amplitude
    "grass": ((78, 104, 52), 0.28),
    "asphalt": ((72, 73, 76), 0.12),
    "concrete": ((148, 146, 140), 0.10),
    "shoulder": ((96, 94, 86), 0.15),
    "paint_white": ((222, 222, 216), 0.04),
    "paint_yellow": ((214, 170, 40), 0.04),
}
COEFFS = {
    "ground": {"ka": 1.0, "kd": 1.0, "ks": 0.05, "shininess": 12},
    "paint": {"ka": 1.0, "kd": 1.0, "ks": 0.1, "shininess": 16},
    "models": {"ka": 1.0, "kd": 1.0, "ks": 0.15, "shininess": 32},
    "aircraft": {"ka": 1.0, "kd": 1.0, "ks": 0.5, "shininess": 64},
}
LAMP_INTENSITY = MAST_INTENSITY
# peak of a light's glow in the ground's night texture, by kind (the light points drawn
# by the renderer carry the lights themselves; the glow is their spill on the pavement)
GLOW = {
    "taxiway_centre": 0.05,
    "taxiway_edge": 0.06,
    "hold_short": 0.05,
    "runway_guard": 0.05,
    "ils_critical": 0.05,
    "runway_centre": 0.08,
    "tdz": 0.08,
    "runway_edge": 0.2,
    "threshold": 0.2,
    "runway_end": 0.2,
    "approach": 0.25,
    "apron_flood": 0.0,
    "obstruction": 0.0,
    "beacon": 0.0,
}


@dataclass
class ImportReport:
    path: str
    icao: str
    name: str
    timezone: str
    objects: int = 0  # placed .stg objects
    nodes: int = 0
    triangles: int = 0
    ground_triangles: int = 0
    model_triangles: int = 0
    aircraft: int = 0
    textures: int = 0
    texture_bytes_gpu: int = 0  # day + night arrays with mipmaps
    lights: int = 0
    movers: int = 0
    bytes: int = 0
    seconds: float = 0.0
    skipped: dict = field(default_factory=dict)
    counts: dict = field(default_factory=dict)
    terrain: dict = field(default_factory=dict)  # Terrain.to_json()


# -- images


def _load_image(path: Path) -> np.ndarray:
    try:
        with Image.open(path) as im:
            im.load()
            return np.asarray(im.convert("RGBA"))
    except (OSError, ValueError, Image.DecompressionBombError) as exc:
        raise AirportImportError(f"{path}: texture cannot be decoded ({exc})") from None


def _lit_for(tex: Path) -> Path | None:
    want = (tex.stem + "_LIT" + tex.suffix).lower()
    try:
        for p in tex.parent.iterdir():
            if p.name.lower() == want:
                return p
    except OSError:
        return None
    return None


def _pow2_floor(n: int) -> int:
    return 1 << max(0, int(math.floor(math.log2(max(1, n)))))


def _fit(img: np.ndarray, w: int, h: int) -> np.ndarray:
    if img.shape[1] == w and img.shape[0] == h:
        return img
    return np.asarray(Image.fromarray(img, "RGBA").resize((w, h), Image.LANCZOS))


class Atlas:
    """Column packing of textures into square pages (``size`` x ``size``)."""

    def __init__(self, size: int):
        self.size = size
        self.items: dict = {}  # key -> (page, x, y, w, h)
        self.pages: list[list] = []  # page -> columns [x, w, used_h]
        self.images: list[tuple] = []  # (key, day, night, page, x, y)

    def add(self, key, day: np.ndarray, night) -> None:
        """Place a texture. ``night`` is an image, or a function of the day image
        resampled to its cell (the night is composed at the cell's size: cheaper)."""
        if key in self.items:
            return
        s = self.size
        w = min(_pow2_floor(day.shape[1]), s)
        h = min(_pow2_floor(day.shape[0]), s)
        day = _fit(day, w, h)
        night = night(day) if callable(night) else _fit(night, w, h)
        for pi, cols in enumerate(self.pages):
            for col in cols:
                if col[1] >= w and s - col[2] >= h:
                    self._place(key, day, night, pi, col[0], col[2], w, h)
                    col[2] += h
                    return
            x_next = sum(c[1] for c in cols)
            if s - x_next >= w:
                cols.append([x_next, w, h])
                self._place(key, day, night, pi, x_next, 0, w, h)
                return
        self.pages.append([[0, w, h]])
        self._place(key, day, night, len(self.pages) - 1, 0, 0, w, h)

    def _place(self, key, day, night, page, x, y, w, h):
        self.items[key] = (page, x, y, w, h)
        self.images.append((key, day, night, page, x, y))

    def page_images(self):
        s = self.size
        out = []
        for pi in range(len(self.pages)):
            d = np.zeros((s, s, 4), np.uint8)
            n = np.zeros((s, s, 4), np.uint8)
            d[..., 3] = n[..., 3] = 255
            for _key, day, night, page, x, y in self.images:
                if page == pi:
                    d[y : y + day.shape[0], x : x + day.shape[1]] = day
                    n[y : y + night.shape[0], x : x + night.shape[1]] = night
            out.append((d, n))
        return out

    def remap(self, key, uv: np.ndarray) -> tuple[int, np.ndarray]:
        """Page and atlas UVs (v = 0 at the bottom) of per-corner UVs of whole triangles."""
        page, x, y, w, h = self.items[key]
        s = self.size
        t = uv.reshape(-1, 3, 2)
        shift = np.floor(t.min(axis=1, keepdims=True) + 1e-6)  # wrap each triangle into [0, 1)
        t = np.clip(t - shift, 0.0, 1.0)
        u = x / s + t[..., 0] * (w / s)
        v = 1.0 - (y + h) / s + t[..., 1] * (h / s)
        return page, np.stack([u, v], axis=-1).reshape(-1, 2)


def _ground_day(rng, kind: str, q: int) -> np.ndarray:
    col, amp = GROUND_DAY[kind]
    noise = fractal_noise(rng, (q, q), base=16, octaves=4)
    img = np.asarray(col, float)[None, None, :] * (1.0 + amp * (noise[..., None] - 0.5) * 2)
    out = np.empty((q, q, 4), np.uint8)
    out[..., :3] = np.clip(img, 0, 255)
    out[..., 3] = 255
    return out


def ground_textures(lay: Layout, lamps: list[Lamp], size: int, seed: int):
    """(day, night) per ground class, each covering the whole airport extent at
    ``size // 2`` texels (the renderer resamples layers to one size). One layer per
    class, not an atlas: the renderer's far level of detail welds vertices of one layer
    regardless of their texture coordinates."""
    q = size // 2
    e0, n0, e1, n1 = lay.extent
    pools = bake_lamp_pools((e0, -n1, e1, -n0), (q, q), lamps) if lamps else np.zeros((q, q, 3))
    em = np.zeros((q, q, 3))
    px = q / (e1 - e0)
    by_colour: dict = {}
    for li in lay.lights:
        key = (li.colour, GLOW.get(li.kind, 0.15))
        by_colour.setdefault(key, []).append(((li.x - e0) * px, (n1 - li.y) * px))
    for (colour, peak), pts in by_colour.items():
        add_glows(em, pts, colour, 0.4, 0.6, peak)
    illum = NIGHT_AMBIENT + pools + 0.1 * em.mean(axis=2, keepdims=True)
    out = {}
    for k, kind in enumerate(GROUND_DAY):
        rng = np.random.default_rng([seed, 100 + k])
        d = _ground_day(rng, kind, q)
        out[kind] = (d, compose_night(d, illum, em))
    return out


def _ground_uv(en: np.ndarray, extent) -> np.ndarray:
    e0, n0, e1, n1 = extent
    u = (en[:, 0] - e0) / (e1 - e0)
    v = (en[:, 1] - n0) / (n1 - n0)  # v = 0 at the bottom: the south edge
    return np.clip(np.stack([u, v], axis=1), 0.0, 1.0)


# -- FlightGear models


# AC3D axes -> glTF model axes at heading 0: FG model (x, -z, y) = (south, east, up);
# glTF (east, up, south) = (-z, y, x)
AC_TO_GL = np.array([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])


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
                if lit:
                    night = day
                elif lit_path is not None:
                    lm = _load_image(lit_path)

                    def night(d, lm=lm):
                        m = _fit(lm, d.shape[1], d.shape[0])
                        emission = u8_to_linear(m[..., :3]) * (m[..., 3:4] / 255.0)
                        return compose_night(d, NIGHT_AMBIENT, emission)

                    counts["textures with _LIT night"] += 1
                else:

                    def night(d):
                        return compose_night(d, NIGHT_AMBIENT)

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


def _swatch(atlas: Atlas, colour, lit: bool = False) -> tuple:
    """The atlas key of a plain colour swatch (sRGB 0-255), added on first use."""
    key = ("swatch", tuple(int(c) for c in colour), lit)
    if key not in atlas.items:
        sw = np.empty((16, 16, 4), np.uint8)
        sw[..., :3] = colour
        sw[..., 3] = 255
        atlas.add(key, sw, sw if lit else compose_night(sw, NIGHT_AMBIENT))
    return key


def generic_geometry(parts, atlas: Atlas) -> ModelGeometry:
    """A generic model (``furniture`` or ``generic``: sRGB colour -> MeshBuilder, glTF
    axes) as model geometry on colour swatches."""
    static: dict = {}
    tris = 0
    top = 0.0
    for colour, b in parts.items():
        p, n, _uv, i = b.arrays()
        corners = np.asarray(i, np.int64).ravel()
        page, uv = atlas.remap(_swatch(atlas, colour), np.full((len(corners), 2), 0.5))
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


# -- the scene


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


def _streaming_yaw(apt: AptAirport, frame: LocalFrame) -> float:
    """The yaw that turns a windsock (streaming along model -Z) along the longest
    runway, from its first end to its second (the file has no wind)."""
    d = np.array([0.0, 1.0])
    best = 0.0
    for r in apt.runways:
        a = frame.en(r.ends[0].lat, r.ends[0].lon)
        b = frame.en(r.ends[1].lat, r.ends[1].lon)
        if np.linalg.norm(b - a) > best:
            best = float(np.linalg.norm(b - a))
            d = (b - a) / best
    return math.atan2(-d[0], d[1])


def _furniture(
    apt: AptAirport, frame: LocalFrame, atlas: Atlas, geoms: dict, terrain: Terrain
) -> list[Placed]:
    """Placements of the generic windsock and beacon models at the row 19 and 18 points."""
    out: list[Placed] = []
    sock_rot = _rot_y(_streaming_yaw(apt, frame))
    for kind, make in (("windsock", F.windsock), ("beacon", F.beacon)):
        points = apt.points_of(kind)
        if not points:
            continue
        key = f"generic_{kind}"
        geoms[key] = generic_geometry(make(), atlas)
        rot = sock_rot if kind == "windsock" else np.eye(3)
        for pf in points:
            e, n = frame.en(pf.lat, pf.lon)
            extras = {"generic": kind, "name": pf.name}
            pos = np.array([e, float(terrain.at(e, n)), -n])
            out.append(Placed(kind, key, pos, rot, extras))
    return out


def _progress(total: int, enabled: bool):
    from tqdm import tqdm

    return tqdm(total=total, disable=not enabled, unit="step", desc="import-airport", leave=False)


def build_scene(
    apt_path,
    icao: str | None = None,
    stg_paths=(),
    *,
    texture_size: int = 2048,
    seed: int = 2026,
    progress: bool = False,
) -> tuple[bytes, ImportReport]:
    t0 = time.perf_counter()
    counts: Counter = Counter()
    stg_objs: list[StgObject] = []
    apt = read_aptdat(apt_path, icao)
    for sp in stg_paths:
        stg_objs += read_stg(sp, counts)
    from ..timezones import timezone_at

    lat0, lon0 = apt.reference
    frame = LocalFrame(lat0, lon0, apt.elevation_m)
    stg_en = [frame.en(o.lat, o.lon) for o in stg_objs]
    terrain = fit_terrain(stg_en, [o.elev_m for o in stg_objs], apt.elevation_m)
    tz = timezone_at(lat0, lon0)
    rep = ImportReport(path="", icao=apt.icao, name=apt.name, timezone=tz)
    bar = _progress(6 + len(stg_objs), progress)

    # FlightGear models first: their lamps light the ground
    atlas = Atlas(texture_size)
    specs: dict = {}
    geoms: dict = {}
    placed = []
    for k, obj in enumerate(stg_objs):
        root = Path(obj.path).parent
        key = str(obj.path)
        if key not in specs:
            stg_root = next(
                (Path(s).parent.resolve() for s in stg_paths if _inside(obj.path, Path(s).parent)),
                root,
            )
            specs[key] = read_model_xml(obj.path, stg_root)
            counts.update(specs[key].counts)
            geoms[key] = _load_model(specs[key], atlas, counts)
        e, n = stg_en[k]  # on the ground plane fitted to the .stg elevations
        placed.append(
            (obj, key, np.array([e, float(terrain.at(e, n)), -n]), stg_rotation(frame, obj))
        )
        bar.update(1)
    lamps: list[Lamp] = []
    stg_lights: list[Light] = []
    for _obj, key, pos, rot in placed:
        spec, g = specs[key], geoms[key]
        if spec.self_lit:  # a lamp: its light falls on the ground
            lamps.append(Lamp(pos[0], pos[2], max(g.top, 4.0), LAMP_INTENSITY, LED))
            stg_lights.append(
                Light("apron_flood", pos[0], -pos[2], pos[1] + g.top, (1.0, 0.94, 0.84))
            )
        for colour, xyz in spec.lights:
            wp = pos + rot @ _fg_to_gl(xyz)
            stg_lights.append(
                Light(
                    "obstruction",
                    wp[0],
                    -wp[2],
                    wp[1],
                    (1.0, 0.1, 0.05) if colour == "red" else (1, 1, 1),
                )
            )

    extra = [(p[0], -p[2]) for _o, _k, p, _r in placed]
    lay = build_layout(apt, frame, extra_points=extra)
    for li in lay.lights:  # heights above the ground -> scene y
        li.h += float(terrain.at(li.x, li.y))
    lay.lights += stg_lights
    furniture = _furniture(apt, frame, atlas, geoms, terrain)
    counts.update(lay.counts)
    bar.update(1)

    w = GlbWriter(generator="simplugin import-airport")
    tex = ground_textures(lay, lamps, texture_size, seed)
    bar.update(1)
    mats: dict[str, int] = {}

    def material(name, day, night, coeffs, fmt="jpeg"):
        d_bytes, d_mime = encode(day, fmt)
        n_bytes, n_mime = encode(night, "png")
        dt = w.add_texture(d_bytes, d_mime, f"{name}_day")
        nt = w.add_texture(n_bytes, n_mime, f"{name}_night")
        mats[name] = w.add_material(name, dt, nt, coeffs)

    for kind, (d, n) in tex.items():
        material(kind, d, n, COEFFS["paint" if kind.startswith("paint") else "ground"])
    pages = atlas.page_images()
    for i, (d, n) in enumerate(pages):
        material(f"models_{i}", d, n, COEFFS["models"], fmt="png")
    rng = np.random.default_rng([seed, 7])
    ac_day, ac_night = A.paint_aircraft(rng)
    material("aircraft", ac_day, ac_night, COEFFS["aircraft"])
    bar.update(1)

    roots: list[int] = []
    tri = 0
    # cameras first: tower_cab is the default
    roots += _cameras(w, apt, frame, lay, terrain)

    # ground
    up = terrain.normal
    g_tris = 0
    for cls, geom in lay.surfaces.items():
        v, t = triangulate(geom)
        if not len(t):
            continue
        mat = "asphalt" if cls == "runway" else cls
        pos = np.stack([v[:, 0], terrain.at(v[:, 0], v[:, 1]), -v[:, 1]], axis=1)
        mesh = w.add_mesh(
            f"ground_{cls}", pos, np.tile(up, (len(v), 1)), _ground_uv(v, lay.extent), t, mats[mat]
        )
        roots.append(w.add_node(f"ground_{cls}", mesh=mesh))
        g_tris += len(t)
    for cls, polys in lay.decals.items():
        vs, ts, base = [], [], 0
        for poly in polys:
            v, t = triangulate(poly)
            vs.append(v)
            ts.append(t + base)
            base += len(v)
        if not base:
            continue
        v, t = np.concatenate(vs), np.concatenate(ts)
        pos = np.stack([v[:, 0], terrain.at(v[:, 0], v[:, 1]) + DECAL_HEIGHT, -v[:, 1]], axis=1)
        mesh = w.add_mesh(
            f"lines_{cls}", pos, np.tile(up, (len(v), 1)), _ground_uv(v, lay.extent), t, mats[cls]
        )
        roots.append(w.add_node(f"lines_{cls}", mesh=mesh))
        g_tris += len(t)
    tri += g_tris
    rep.ground_triangles = g_tris
    bar.update(1)

    # FlightGear models and the generic furniture: one mesh per model and atlas page,
    # shared by every placement
    placements = [
        Placed(
            Path(key).stem,
            key,
            pos,
            rot,
            {"stg": obj.source, "model": Path(key).name, "elevation_m": obj.elev_m},
            _fg_to_gl(specs[key].offset),
        )
        for obj, key, pos, rot in placed
    ]
    placements += furniture
    m_roots, m_tris, movers = _add_models(w, placements, geoms, mats)
    roots += m_roots
    tri += m_tris
    rep.model_triangles = m_tris
    bar.update(1)

    # parked aircraft at the start-up locations
    n_ac, ac_tris = _parked_aircraft(w, apt, frame, lay, mats["aircraft"], rng, roots, terrain)
    tri += ac_tris
    bar.update(1)

    lights_json = _lights_json(lay.lights)
    airport = {
        "name": apt.name,
        "icao": apt.icao,
        "lat": round(lat0, 7),
        "lon": round(lon0, 7),
        "elevation_m": round(apt.elevation_m, 2),
        "timezone": tz,
    }
    gpu_bytes = int(len(mats) * texture_size * texture_size * 4 * 2 * 4 / 3)
    rep.skipped = {
        **skipped_by_kind(apt),
        **{k: v for k, v in counts.items() if "stg " in k or "OBJECT_SHARED" in k},
    }
    rep.counts = {k: v for k, v in counts.items() if k not in rep.skipped}
    extras = {
        "simplugin": {
            "airport": airport,
            "lights": lights_json,
            "importer": {
                "apt": Path(apt_path).name,
                "stg": [Path(s).name for s in stg_paths],
                "reference_point": [round(lat0, 8), round(lon0, 8)],
                "terrain": terrain.to_json(),
                "skipped": rep.skipped,
                "counts": rep.counts,
            },
        }
    }
    data = w.to_bytes(roots, apt.icao, extras)
    bar.update(1)
    bar.close()
    rep.objects = len(placed)
    rep.nodes = len(w.doc["nodes"])
    rep.triangles = tri
    rep.aircraft = n_ac
    rep.textures = len(mats)
    rep.texture_bytes_gpu = gpu_bytes
    rep.lights = len(lay.lights)
    rep.movers = movers
    rep.terrain = terrain.to_json()
    rep.bytes = len(data)
    rep.seconds = time.perf_counter() - t0
    return data, rep


def _inside(path, root) -> bool:
    try:
        Path(path).resolve().relative_to(Path(root).resolve())
        return True
    except ValueError:
        return False


# importer kind -> (renderer kind, night intensity cd, size px at 720 lines): the values
# of the procedural airport's light points (scene/airport/airfield_lights.py)
LIGHT_KINDS = {
    "runway_edge": ("runway_edge", 2000.0, 3.0),
    "threshold": ("runway_threshold", 2000.0, 3.5),
    "runway_end": ("runway_end", 750.0, 3.0),
    "runway_centre": ("runway_centreline", 1000.0, 2.5),
    "tdz": ("runway_tdz", 1000.0, 2.5),
    "approach": ("approach", 4000.0, 3.5),
    "reil": ("approach", 4000.0, 3.5),
    "papi": ("papi", 2000.0, 3.5),
    "vasi": ("papi", 2000.0, 3.5),
    "taxiway_centre": ("taxiway_centreline", 100.0, 2.0),
    "taxiway_edge": ("taxiway_edge", 50.0, 2.5),
    "hold_short": ("taxiway_centreline", 100.0, 2.0),
    "runway_guard": ("taxiway_edge", 200.0, 2.5),
    "ils_critical": ("taxiway_centreline", 100.0, 2.0),
    "apron_flood": ("apron_flood", 8000.0, 5.0),
    "obstruction": ("obstruction", 100.0, 3.0),
    "windsock": ("apron_flood", 200.0, 2.0),
}


def _lights_json(lights: list[Light]) -> list[dict]:
    """The light points as ``extras.simplugin.lights`` (simplugin.scene.lights format)."""
    from ..scene.lights import LightGroup, lights_to_json

    groups: dict = {}
    out: list = []
    for li in lights:
        if li.kind == "beacon":  # rotating at 12 rpm, beams by the row 18 type
            for col, phase in F.BEACON_BEAMS.get(li.code, F.BEACON_BEAMS[1]):
                out.append(
                    LightGroup(
                        "beacon",
                        np.array([[li.x, li.h, -li.y]]),
                        col,
                        20000.0,
                        6.0,
                        {"rpm": 12.0, "phase_deg": phase, "beam_deg": 6.0},
                    )
                )
            continue
        kind, cd, size = LIGHT_KINDS.get(li.kind, (li.kind, 1000.0, 3.0))
        groups.setdefault((kind, li.colour, cd, size), []).append((li.x, li.h, -li.y))
    for (kind, col, cd, size), pts in sorted(groups.items(), key=lambda kv: kv[0][0]):
        out.append(LightGroup(kind, np.array(pts, np.float64), col, cd, size))
    return lights_to_json(out)


def _parked_aircraft(
    w, apt: AptAirport, frame, lay, material, rng, roots, terrain: Terrain
) -> tuple[int, int]:
    stands = apt.points_of("startup")
    pts = [(frame.en(s.lat, s.lon), s) for s in stands]
    errors = _lod_errors()
    placed: list[np.ndarray] = []
    mesh: dict = {}
    n_ac = tris = 0
    for p, s in pts:
        others = [np.linalg.norm(p - q) for q, t in pts if t is not s]
        nearest = min(others) if others else 1e9
        if any(np.linalg.norm(p - q) < 42.0 for q in placed):
            continue
        if nearest < 30.0:  # GA parking: too tight for the airliner models
            continue
        kind = "wide" if nearest >= 75.0 else "narrow"
        if not lay.pavement_poly.buffer(2.0).contains(__import__("shapely").Point(p)):
            continue
        livery = int(rng.integers(0, len(A.LIVERIES)))
        key = (kind, livery)
        if key not in mesh:
            b = M.aircraft(kind, livery)
            pp, nn, uv, ii = b.arrays()
            mesh[key] = (
                w.add_mesh(f"aircraft_{kind}_{A.LIVERIES[livery][0]}", pp, nn, uv, ii, material),
                b.triangle_count,
            )
        for d in range(1, len(M.AIRCRAFT_DETAIL)):
            if (kind, livery, d) not in mesh:
                pp, nn, uv, ii = M.aircraft(kind, livery, d).arrays()
                mesh[(kind, livery, d)] = (
                    w.add_mesh(
                        f"aircraft_{kind}_{A.LIVERIES[livery][0]}_lod{d}", pp, nn, uv, ii, material
                    ),
                    0,
                )
        nm = f"parked_{s.name.replace(' ', '_')}"
        lods = [
            w.add_node(
                f"{nm}_lod{d}",
                mesh=mesh[(kind, livery, d)][0],
                extras={"simplugin": {"lod_error_m": round(errors[kind][d], 4)}},
            )
            for d in range(1, len(M.AIRCRAFT_DETAIL))
        ]
        hd = math.radians(s.heading) - frame.north_offset_rad(s.lat, s.lon)
        node = w.add_node(
            nm,
            mesh=mesh[key][0],
            translation=(p[0], float(terrain.at(*p)), -p[1]),
            rotation=yaw_quat(-hd),
            lods=lods,
        )
        roots.append(node)
        placed.append(p)
        n_ac += 1
        tris += mesh[key][1]
    return n_ac, tris


def _lod_errors() -> dict[str, list[float]]:
    """The aircraft models' level-of-detail deviations: as measured and stored by
    ``build-airport`` in the committed airport (same models), else measured now (~20 s)."""
    import json
    import struct

    from ..paths import asset_path

    try:
        data = Path(asset_path("airport.glb")).read_bytes()
        n = struct.unpack_from("<I", data, 12)[0]
        doc = json.loads(data[20 : 20 + n])
        out: dict[str, list[float]] = {}
        for node in doc["nodes"]:
            err = node.get("extras", {}).get("simplugin", {}).get("lod_error_m")
            if err is None or "mesh" not in node:
                continue
            mname = doc["meshes"][node["mesh"]]["name"]  # aircraft_<kind>_<livery>_lod<d>
            kind, d = mname.split("_")[1], int(mname.rsplit("_lod", 1)[1])
            out.setdefault(kind, [0.0] * len(M.AIRCRAFT_DETAIL))[d] = float(err)
        if set(out) >= set(M.AIRCRAFT_TYPES) and all(all(v[1:]) for v in out.values()):
            return out
    except (OSError, ValueError, KeyError, IndexError, struct.error):
        pass
    from ..scene.airport.build import aircraft_lod_errors

    return aircraft_lod_errors()


def _camera_at(w: GlbWriter, name, eye, target, yfov=50.0, znear=1.0, zfar=20000.0) -> int:
    cam = w.add_camera(name, yfov, znear, zfar)
    return w.add_node(name, camera=cam, translation=eye, rotation=look_rotation(eye, target))


def _cameras(
    w: GlbWriter, apt: AptAirport, frame: LocalFrame, lay: Layout, terrain: Terrain
) -> list[int]:
    """The named cameras, their heights above the ground."""
    out = []

    def _camera(w, name, eye, target, *args):
        eye, target = ((p[0], p[1] + float(terrain.at(p[0], -p[2])), p[2]) for p in (eye, target))
        return _camera_at(w, name, eye, target, *args)

    rwys = []
    for r in apt.runways:
        a = frame.en(r.ends[0].lat, r.ends[0].lon)
        b = frame.en(r.ends[1].lat, r.ends[1].lon)
        rwys.append((a, b, r))
    mid = np.mean([(a + b) / 2 for a, b, _ in rwys], axis=0) if rwys else np.zeros(2)
    towers = apt.points_of("tower")
    if towers:
        t = towers[0]
        tp = frame.en(t.lat, t.lon)
        h = max(t.value, 10.0)
        d = mid - tp
        if np.linalg.norm(d) < 100:  # tower in the middle: look along the longest runway
            a, b, _ = max(rwys, key=lambda x: np.linalg.norm(x[1] - x[0]))
            d = b - a
        d = d / np.linalg.norm(d)
        # the eye just outside the cab glazing (the cab model stands on the viewpoint)
        eye_en = tp + 14.0 * d
        target_en = tp + 1500.0 * d
        out.append(
            _camera(
                w,
                "tower_cab",
                (eye_en[0], h + 2.0, -eye_en[1]),
                (target_en[0], 0.0, -target_en[1]),
                55.0,
            )
        )
    stands = apt.points_of("startup")
    if stands:
        s = stands[len(stands) // 2]
        sp = frame.en(s.lat, s.lon)
        hd = math.radians(s.heading)
        fwd = np.array([math.sin(hd), math.cos(hd)])
        eye = sp + 70.0 * fwd + np.array([fwd[1], -fwd[0]]) * 25.0
        out.append(_camera(w, "apron", (eye[0], 12.0, -eye[1]), (sp[0], 3.0, -sp[1]), 55.0))
    if rwys:
        a, b, r = rwys[0]
        d = (b - a) / np.linalg.norm(b - a)
        eye = a - 150.0 * d
        tgt = a + 1000.0 * d
        out.append(
            _camera(w, "runway_threshold", (eye[0], 8.0, -eye[1]), (tgt[0], 0.0, -tgt[1]), 40.0)
        )
    e0, n0, e1, n1 = lay.extent
    size = max(e1 - e0, n1 - n0)
    eye = (mid[0] + 0.35 * size, 0.22 * size, -(mid[1] - 0.35 * size))
    out.append(_camera(w, "overview", eye, (mid[0], 0.0, -mid[1]), 50.0, 5.0, 40000.0))
    return out


def write_scene(apt_path, output, icao=None, stg_paths=(), **kw) -> ImportReport:
    """Build and write atomically: a temporary file beside ``output``, renamed at the end
    (nothing is left behind on failure)."""
    output = Path(output)
    data, rep = build_scene(apt_path, icao, stg_paths, **kw)
    output.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=output.name + ".", suffix=".tmp", dir=output.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.replace(tmp, output)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    rep.path = str(output)
    return rep


__all__ = ["ImportReport", "build_scene", "write_scene", "AirportImportError", "io"]
