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

import logging
import os
import tempfile
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..geodesy import LocalFrame
from ..scene.airport import atlases as A
from ..scene.airport.glb import GlbWriter
from ..scene.airport.ground import LED, MAST_INTENSITY
from ..scene.airport.lamps import Lamp
from ..scene.airport.paint import encode
from .aptdat import read_aptdat, skipped_by_kind
from .fgmodels import Placed, _add_models, _fg_to_gl, _load_model, stg_rotation
from .layout import DECAL_HEIGHT, Light, build_layout
from .parts import _cameras, _furniture, _generic_buildings, _lights_json, _parked_aircraft
from .stg import StgObject, read_model_xml, read_stg
from .terrain import Terrain, fit_terrain
from .tessellate import triangulate_many
from .textures import AirportImportError, Atlas, _ground_uv, ground_textures

log = logging.getLogger(__name__)

COEFFS = {
    "ground": {"ka": 1.0, "kd": 1.0, "ks": 0.05, "shininess": 12},
    "paint": {"ka": 1.0, "kd": 1.0, "ks": 0.1, "shininess": 16},
    "models": {"ka": 1.0, "kd": 1.0, "ks": 0.15, "shininess": 32},
    "aircraft": {"ka": 1.0, "kd": 1.0, "ks": 0.5, "shininess": 64},
}
LAMP_INTENSITY = MAST_INTENSITY
FLOOD = (1.0, 0.94, 0.84)  # the .stg apron lamps' light points
OBSTRUCTION = {"red": (1.0, 0.1, 0.05), "white": (1.0, 1.0, 1.0)}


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


def _progress(total: int, enabled: bool):
    from tqdm import tqdm

    return tqdm(total=total, disable=not enabled, unit="step", desc="import-airport", leave=False)


@dataclass
class _Models:
    """The ``.stg`` objects read, their models loaded once each, and their placements
    ``(object, key, glTF position, rotation)`` on the ground plane."""

    atlas: Atlas
    specs: dict = field(default_factory=dict)
    geoms: dict = field(default_factory=dict)
    placed: list = field(default_factory=list)


def _load_models(stg_objs, frame, terrain, models: _Models, counts, bar) -> None:
    for obj in stg_objs:
        key = str(obj.path)
        if key not in models.specs:
            # the model stays in the folder its .stg line may reach: the .stg file's
            # (OBJECT_STATIC) or FlightGear's data folder (OBJECT_SHARED)
            spec = read_model_xml(obj.path, obj.root or Path(obj.path).parent)
            models.specs[key] = spec
            counts.update(spec.counts)
            models.geoms[key] = _load_model(spec, models.atlas, counts)
        e, n = frame.en(obj.lat, obj.lon)  # on the ground plane fitted to the elevations
        pos = np.array([e, float(terrain.at(e, n)) + (obj.elev_m if obj.agl else 0.0), -n])
        models.placed.append((obj, key, pos, stg_rotation(frame, obj)))
        bar.update(1)


def _model_lights(models: _Models) -> tuple[list[Lamp], list[Light]]:
    """The lamps (their pools are baked into the ground's night) and the light points
    of the placed models: the self-lit lamp heads and the models' light entries."""
    lamps: list[Lamp] = []
    lights: list[Light] = []
    for _obj, key, pos, rot in models.placed:
        spec, g = models.specs[key], models.geoms[key]
        if spec.self_lit:  # a lamp: its light falls on the ground
            lamps.append(Lamp(pos[0], pos[2], max(g.top, 4.0), LAMP_INTENSITY, LED))
            lights.append(Light("apron_flood", pos[0], -pos[2], pos[1] + g.top, FLOOD))
        for colour, xyz in spec.lights:
            wp = pos + rot @ _fg_to_gl(xyz)
            lights.append(Light("obstruction", wp[0], -wp[2], wp[1], OBSTRUCTION[colour]))
    return lamps, lights


def _materials(w: GlbWriter, ground_tex: dict, atlas: Atlas, rng) -> dict[str, int]:
    """Every material (a day and a night texture each): the ground classes, the model
    pages and the aircraft atlas."""
    mats: dict[str, int] = {}

    def material(name, day, night, coeffs, fmt="jpeg"):
        d_bytes, d_mime = encode(day, fmt)
        n_bytes, n_mime = encode(night, "png")
        dt = w.add_texture(d_bytes, d_mime, f"{name}_day")
        nt = w.add_texture(n_bytes, n_mime, f"{name}_night")
        mats[name] = w.add_material(name, dt, nt, coeffs)

    for kind, (d, n) in ground_tex.items():
        material(kind, d, n, COEFFS["paint" if kind.startswith("paint") else "ground"])
    for i, (d, n) in enumerate(atlas.page_images()):
        material(f"models_{i}", d, n, COEFFS["models"], fmt="png")
    ac_day, ac_night = A.paint_aircraft(rng)
    material("aircraft", ac_day, ac_night, COEFFS["aircraft"])
    return mats


def _ground_mesh(w, name, polys, lay, terrain: Terrain, material: int, lift: float = 0.0):
    """One mesh of ground polygons on the ground plane (``lift`` metres above it);
    (node, triangles), node None when there is nothing to draw."""
    v, t = triangulate_many(polys)
    if not len(t):
        return None, 0
    pos = np.stack([v[:, 0], terrain.at(v[:, 0], v[:, 1]) + lift, -v[:, 1]], axis=1)
    up = np.tile(terrain.normal, (len(v), 1))
    mesh = w.add_mesh(name, pos, up, _ground_uv(v, lay.extent), t, material)
    return w.add_node(name, mesh=mesh), len(t)


def _ground(w, lay, terrain: Terrain, mats) -> tuple[list[int], int]:
    """The ground partition and the painted-line decals: (root nodes, triangles)."""
    roots, tris = [], 0
    parts = [
        (f"ground_{c}", [g], "asphalt" if c == "runway" else c, 0.0)
        for c, g in lay.surfaces.items()
    ]
    parts += [(f"lines_{c}", polys, c, DECAL_HEIGHT) for c, polys in lay.decals.items()]
    for name, polys, mat, lift in parts:
        node, n = _ground_mesh(w, name, polys, lay, terrain, mats[mat], lift)
        if node is not None:
            roots.append(node)
            tris += n
    return roots, tris


def _placements(models: _Models) -> list[Placed]:
    return [
        Placed(
            Path(key).stem,
            key,
            pos,
            rot,
            {"stg": obj.source, "model": Path(key).name, "elevation_m": obj.elev_m},
            _fg_to_gl(models.specs[key].offset),
        )
        for obj, key, pos, rot in models.placed
    ]


def _scene_extras(apt, apt_path, stg_paths, frame, tz, lay, terrain, rep) -> dict:
    lat0, lon0 = frame.lat0, frame.lon0
    airport = {
        "name": apt.name,
        "icao": apt.icao,
        "lat": round(lat0, 7),
        "lon": round(lon0, 7),
        "elevation_m": round(apt.elevation_m, 2),
        "timezone": tz,
    }
    importer = {
        "apt": Path(apt_path).name,
        "stg": [Path(s).name for s in stg_paths],
        "reference_point": [round(lat0, 8), round(lon0, 8)],
        "terrain": terrain.to_json(),
        "skipped": rep.skipped,
        "counts": rep.counts,
    }
    return {
        "simplugin": {"airport": airport, "lights": _lights_json(lay.lights), "importer": importer}
    }


def _skipped_and_notes(apt, counts: Counter) -> tuple[dict, dict]:
    """What was skipped (apt.dat rows, .stg lines) and the other notes, by kind."""
    skipped = {
        **skipped_by_kind(apt),
        **{k: v for k, v in counts.items() if "stg " in k or "OBJECT_SHARED" in k},
    }
    return skipped, {k: v for k, v in counts.items() if k not in skipped}


def build_scene(
    apt_path,
    icao: str | None = None,
    stg_paths=(),
    *,
    texture_size: int = 2048,
    seed: int = 2026,
    progress: bool = False,
    fg_root=None,
) -> tuple[bytes, ImportReport]:
    """The scene of ``apt_path`` (and the ``.stg`` files) as ``.glb`` bytes, and its report."""
    from ..timezones import timezone_at

    t0 = time.perf_counter()
    counts: Counter = Counter()
    apt = read_aptdat(apt_path, icao)
    stg_objs: list[StgObject] = [o for sp in stg_paths for o in read_stg(sp, counts, fg_root)]
    frame = LocalFrame(*apt.reference, apt.elevation_m)
    samples = [o for o in stg_objs if not o.agl]  # *_AGL elevations are above the ground
    terrain = fit_terrain(
        [frame.en(o.lat, o.lon) for o in samples], [o.elev_m for o in samples], apt.elevation_m
    )
    tz = timezone_at(frame.lat0, frame.lon0)
    rep = ImportReport(path="", icao=apt.icao, name=apt.name, timezone=tz)
    bar = _progress(6 + len(stg_objs), progress)

    # FlightGear models first: their lamps light the ground
    models = _Models(Atlas(texture_size))
    _load_models(stg_objs, frame, terrain, models, counts, bar)
    lamps, model_lights = _model_lights(models)
    lay = build_layout(apt, frame, extra_points=[(p[0], -p[2]) for _o, _k, p, _r in models.placed])
    for li in lay.lights:  # heights above the ground -> scene y
        li.h += float(terrain.at(li.x, li.y))
    lay.lights += model_lights
    furniture = _furniture(apt, frame, models.atlas, models.geoms, terrain)
    if not stg_paths:  # no FlightGear scenery: generic buildings from apt.dat's hints
        furniture += _generic_buildings(
            apt, frame, lay, models.atlas, models.geoms, terrain, counts
        )
    counts.update(lay.counts)
    bar.update(1)

    w = GlbWriter(generator="simplugin import-airport")
    ground_tex = ground_textures(lay, lamps, texture_size, seed)
    bar.update(1)
    rng = np.random.default_rng([seed, 7])
    mats = _materials(w, ground_tex, models.atlas, rng)
    bar.update(1)

    roots = _cameras(w, apt, frame, lay, terrain)  # cameras first: tower_cab is the default
    g_roots, rep.ground_triangles = _ground(w, lay, terrain, mats)
    roots += g_roots
    bar.update(1)
    # FlightGear models and the generic furniture: one mesh per model and page
    m_roots, rep.model_triangles, rep.movers = _add_models(
        w, _placements(models) + furniture, models.geoms, mats
    )
    roots += m_roots
    bar.update(1)
    # parked aircraft at the start-up locations
    rep.aircraft, ac_tris = _parked_aircraft(
        w, apt, frame, lay, mats["aircraft"], rng, roots, terrain
    )
    bar.update(1)

    rep.skipped, rep.counts = _skipped_and_notes(apt, counts)
    extras = _scene_extras(apt, apt_path, stg_paths, frame, tz, lay, terrain, rep)
    data = w.to_bytes(roots, apt.icao, extras)
    bar.update(1)
    bar.close()
    rep.objects = len(models.placed)
    rep.nodes = len(w.doc["nodes"])
    rep.triangles = rep.ground_triangles + rep.model_triangles + ac_tris
    rep.textures = len(mats)
    rep.texture_bytes_gpu = int(len(mats) * texture_size * texture_size * 4 * 2 * 4 / 3)
    rep.lights = len(lay.lights)
    rep.terrain = terrain.to_json()
    rep.bytes = len(data)
    rep.seconds = time.perf_counter() - t0
    return data, rep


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


__all__ = ["ImportReport", "build_scene", "write_scene", "AirportImportError"]
