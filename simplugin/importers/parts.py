"""The parts of an imported scene that apt.dat places: the generic windsocks and
beacons, the parked aircraft at the start-up locations, the cameras, and the light
points in the renderer's format."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import shapely

from ..geodesy import LocalFrame
from ..scene.airport import atlases as A
from ..scene.airport import models as M
from ..scene.airport.glb import GlbWriter, look_rotation, yaw_quat
from . import furniture as F
from . import generic as G
from .aptdat import Airport as AptAirport
from .fgmodels import Placed, _rot_y, generic_geometry
from .layout import Layout, Light
from .terrain import Terrain
from .textures import Atlas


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


def _generic_buildings(
    apt, frame, lay: Layout, atlas: Atlas, geoms: dict, terrain: Terrain, counts
):
    """The generic tower (row 14) and terminal blocks (at the gates) of an airport
    imported without FlightGear scenery (``generic.py``)."""
    out: list[Placed] = []
    towers = apt.points_of("tower")
    if towers:
        t = towers[0]
        e, n = frame.en(t.lat, t.lon)
        geoms["generic_tower"] = generic_geometry(G.tower(t.value - 0.5), atlas, G.LIT)
        pos = np.array([e, float(terrain.at(e, n)), -n])
        out.append(
            Placed("tower", "generic_tower", pos, np.eye(3), {"generic": "tower", "name": t.name})
        )
        counts["generic buildings: tower"] += 1
    for k, fp in enumerate(G.terminal_footprints(apt, frame, lay)):
        key = f"generic_terminal_{k}"
        geoms[key] = generic_geometry(G.terminal(fp, G.TERMINAL_HEIGHT_M, terrain.at), atlas)
        extras = {"generic": "terminal", "footprint_m2": round(fp.area, 1)}
        out.append(Placed("terminal", key, np.zeros(3), np.eye(3), extras))
        counts["generic buildings: terminal blocks"] += 1
    return out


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
    apron = lay.pavement_poly.buffer(2.0)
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
        if not apron.contains(shapely.Point(p)):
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
    high = (mid[0] + 0.35 * size, 0.22 * size, -(mid[1] - 0.35 * size))
    out.append(_camera(w, "overview", high, (mid[0], 0.0, -mid[1]), 50.0, 5.0, 40000.0))
    return out
