"""Assemble the procedural airport and write it as one ``.glb``."""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import atlases as A
from . import ground as G
from . import layout as L
from . import models as M
from . import movers as MV
from .geometry import MeshBuilder
from .glb import GlbWriter, look_rotation, yaw_quat
from .paint import encode

log = logging.getLogger(__name__)

DEFAULT_SEED = 2026
AIRPORT = {
    "name": "Wien-Schwechat (procedural)",
    "icao": "LOWW",
    "lat": 48.1103,
    "lon": 16.5697,
    "elevation_m": 183.0,
    "timezone": "Europe/Vienna",
}
COEFFS = {  # Eq. 5 per material
    "grass": {"ka": 1.0, "kd": 1.0, "ks": 0.02, "shininess": 8},
    "runway": {"ka": 1.0, "kd": 1.0, "ks": 0.08, "shininess": 16},
    "pavement": {"ka": 1.0, "kd": 1.0, "ks": 0.08, "shininess": 16},
    "apron": {"ka": 1.0, "kd": 1.0, "ks": 0.1, "shininess": 24},
    "terminal": {"ka": 1.0, "kd": 1.0, "ks": 0.35, "shininess": 64},
    "buildings": {"ka": 1.0, "kd": 1.0, "ks": 0.15, "shininess": 32},
    "aircraft": {"ka": 1.0, "kd": 1.0, "ks": 0.5, "shininess": 64},
    "vehicles": {"ka": 1.0, "kd": 1.0, "ks": 0.4, "shininess": 48},
}


@dataclass(frozen=True)
class BuildReport:
    path: str
    seed: int
    bytes: int
    triangles: int
    materials: int
    movers: int
    cameras: int
    seconds: float


def _textures(seed: int) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    lamps = G.apron_lamps()

    # one generator per texture, so each is independent of the others' draw counts
    def rng(k):
        return np.random.default_rng([seed, k])

    return {
        "grass": G.paint_grass(rng(1), lamps),
        "runway": G.paint_runway(rng(2)),
        "pavement": G.paint_pavement(rng(3)),
        "apron": G.paint_apron(rng(4), lamps),
        "terminal": A.paint_terminal(rng(5)),
        "buildings": A.paint_buildings(rng(6)),
        "aircraft": A.paint_aircraft(rng(7)),
        "vehicles": A.paint_vehicles(rng(8)),
    }


def _camera(w: GlbWriter, name, eye, target, yfov=50.0, znear=0.5, zfar=20000.0) -> int:
    cam = w.add_camera(name, yfov, znear, zfar)
    return w.add_node(name, camera=cam, translation=eye, rotation=look_rotation(eye, target))


def aircraft_lod_errors() -> dict[str, list[float]]:
    """Per aircraft type, the deviation (metres) of each level of detail from level 0."""
    # scipy and trimesh only here: the renderer imports this module, the build alone needs them
    from ..lod import surface_deviation

    out = {}
    for kind in M.AIRCRAFT_TYPES:
        p0, _, _, i0 = M.aircraft(kind, 0).arrays()
        errs = [0.0]
        for d in range(1, len(M.AIRCRAFT_DETAIL)):
            p, _, _, i = M.aircraft(kind, 0, d).arrays()
            errs.append(surface_deviation(p0, i0.reshape(-1, 3), p, i.reshape(-1, 3)))
        out[kind] = errs
    return out


#: The stages build_glb reports to its ``stage`` callback (a progress bar's steps).
BUILD_STAGES = (
    "textures",
    "ground and buildings",
    "parked aircraft",
    "parked vehicles",
    "movers",
    "airfield lights",
    "encoding",
)


def build_glb(
    seed: int = DEFAULT_SEED, stage: Callable[[str], None] | None = None
) -> tuple[bytes, dict]:
    """The airport for ``seed`` as GLB bytes, and a summary dict. ``stage(name)`` (if
    given) is called as each of :data:`BUILD_STAGES` starts."""
    step = stage or (lambda name: None)
    rng = np.random.default_rng([seed, 0])
    step(BUILD_STAGES[0])
    a = _Assembly(GlbWriter(), _textures(seed))
    # cameras first: tower_cab is the default
    a.cameras()
    step(BUILD_STAGES[1])
    a.ground_and_buildings(rng)
    step(BUILD_STAGES[2])
    a.parked_aircraft(rng)
    step(BUILD_STAGES[3])
    a.parked_vehicles(rng)
    step(BUILD_STAGES[4])
    a.moving_objects()

    from ..lights import lights_to_json
    from .airfield_lights import airfield_lights

    step(BUILD_STAGES[5])
    extras = {
        "simplugin": {
            "airport": AIRPORT,
            "generator": {"seed": seed, "version": 1},
            "lights": lights_to_json(airfield_lights()),
        }
    }
    step(BUILD_STAGES[6])
    data = a.w.to_bytes(a.roots, "airport", extras)
    summary = {"triangles": a.tri, "materials": len(a.mats), "movers": a.movers, "cameras": 4}
    return data, summary


class _Assembly:
    """The GLB being written: materials, shared meshes, root nodes and the counts. The
    parts are added in a fixed order (the random draws and the file's bytes depend on it)."""

    def __init__(self, w: GlbWriter, tex: dict[str, tuple[np.ndarray, np.ndarray]]) -> None:
        self.w = w
        self.mats: dict[str, int] = {}
        for name, (day, night) in tex.items():
            d_bytes, d_mime = encode(day, "jpeg")
            n_bytes, n_mime = encode(night, "png")
            dt = w.add_texture(d_bytes, d_mime, f"{name}_day")
            nt = w.add_texture(n_bytes, n_mime, f"{name}_night")
            self.mats[name] = w.add_material(name, dt, nt, COEFFS[name])
        self.roots: list[int] = []
        self.tri = 0
        self.movers = 0
        self._ac_mesh: dict[tuple[str, int, int], int] = {}
        self._v_mesh: dict[str, int] = {}
        self.ac_tris = {k: M.aircraft(k, 0).triangle_count for k in M.AIRCRAFT_TYPES}
        self.v_tris = {k: M.vehicle(k).triangle_count for k in M.VEHICLE_DIMS}

    def static(self, name: str, b: MeshBuilder, material: str) -> None:
        p, n, uv, i = b.arrays()
        mesh = self.w.add_mesh(name, p, n, uv, i, self.mats[material])
        self.roots.append(self.w.add_node(name, mesh=mesh))
        self.tri += len(i)

    def aircraft_mesh(self, kind: str, livery: int, detail: int = 0) -> int:
        """Meshes shared between stands (and movers) of the same type and livery."""
        key = (kind, livery, detail)
        if key not in self._ac_mesh:
            p, n, uv, i = M.aircraft(kind, livery, detail).arrays()
            suffix = f"_lod{detail}" if detail else ""
            self._ac_mesh[key] = self.w.add_mesh(
                f"aircraft_{kind}_{A.LIVERIES[livery][0]}{suffix}",
                p,
                n,
                uv,
                i,
                self.mats["aircraft"],
            )
        return self._ac_mesh[key]

    def vehicle_mesh(self, kind: str) -> int:
        if kind not in self._v_mesh:
            p, n, uv, i = M.vehicle(kind).arrays()
            self._v_mesh[kind] = self.w.add_mesh(
                f"vehicle_{kind}", p, n, uv, i, self.mats["vehicles"]
            )
        return self._v_mesh[kind]

    def mover(self, name: str, mesh: int, kf: MV.Keyframes, kind: str) -> None:
        node = self.w.add_node(
            name,
            mesh=mesh,
            translation=kf.translations[0],
            rotation=kf.rotations[0],
            extras={"simplugin": {"kind": kind}},
        )
        self.w.add_animation(name, node, kf.times, kf.translations, kf.rotations)
        self.roots.append(node)
        self.movers += 1

    # -- the parts, in the file's order
    def cameras(self) -> None:
        w = self.w
        tx, tz = L.TOWER_XZ
        target = np.array([-60.0, 0.0, -400.0])
        d = target[[0, 2]] - np.array([tx, tz])
        d /= np.linalg.norm(d)
        eye = (tx + 10.0 * d[0], L.TOWER_CAB_FLOOR + 4.8, tz + 10.0 * d[1])
        self.roots.append(_camera(w, "tower_cab", eye, target, 55.0))
        self.roots.append(_camera(w, "apron", (150.0, 14.0, -335.0), (-110.0, 5.0, -165.0), 55.0))
        self.roots.append(
            _camera(w, "runway_threshold", (-1475.0, 6.0, L.RWY_Z), (0.0, 0.0, L.RWY_Z), 40.0)
        )
        self.roots.append(
            _camera(w, "overview", (1100.0, 750.0, 700.0), (-100.0, 0.0, -420.0), 50.0, 2.0)
        )

    def ground_and_buildings(self, rng: np.random.Generator) -> None:
        for mat, (pos, uv, tris) in L.ground_cells().items():
            b = MeshBuilder()
            b.add(pos, np.tile([0.0, 1.0, 0.0], (len(pos), 1)), uv, tris)
            self.static(f"ground_{mat}", b, mat)
        self.static("terminal", M.terminal(rng), "terminal")
        self.static("jet_bridges", M.jet_bridges(), "terminal")
        self.static("tower", M.tower(), "buildings")
        self.static("hangars_cargo_offices", M.hangars_and_sheds(rng), "buildings")
        self.static("apron_masts", M.masts(G.apron_lamps()), "buildings")
        self.static("street_lamps", M.street_lamps(), "buildings")
        self.static("car_park_cars", M.cars(rng, L.CARPARKS), "vehicles")

    def parked_aircraft(self, rng: np.random.Generator) -> None:
        """One per stand, each with two coarser levels of detail (MSFT_lod) that carry their
        deviation from the full mesh."""
        ac_error = aircraft_lod_errors()
        empty = {"A4", "A9", "R2"}
        for sid, x, zn, heading, kind in G.stands():
            if sid in empty:
                continue
            livery = int(rng.integers(0, len(A.LIVERIES)))
            length = M.AIRCRAFT_TYPES[kind][0]
            # model origin is the fuselage middle; heading 180 = nose south: centre is north
            cz = zn - length / 2
            lods = [
                self.w.add_node(
                    f"parked_{sid}_lod{d}",
                    mesh=self.aircraft_mesh(kind, livery, d),
                    extras={"simplugin": {"lod_error_m": round(ac_error[kind][d], 4)}},
                )
                for d in range(1, len(M.AIRCRAFT_DETAIL))
            ]
            node = self.w.add_node(
                f"parked_{sid}",
                mesh=self.aircraft_mesh(kind, livery),
                translation=(x, 0.0, cz),
                rotation=yaw_quat(-math.radians(heading)),
                lods=lods,
            )
            self.roots.append(node)
            self.tri += self.ac_tris[kind]

    def parked_vehicles(self, rng: np.random.Generator) -> None:
        """Service vehicles parked at the gates."""
        for k, gx in enumerate(L.GATE_X):
            for j, kind in enumerate(("catering", "tug", "pushback")):
                if rng.random() < 0.55:
                    hd = float(rng.choice([0.0, 90.0, 180.0, 270.0]))
                    node = self.w.add_node(
                        f"parked_{kind}_{k}_{j}",
                        mesh=self.vehicle_mesh(kind),
                        translation=(gx - 16.0 + 10 * j, 0.0, -190.0 - 6 * j),
                        rotation=yaw_quat(-math.radians(hd)),
                    )
                    self.roots.append(node)
                    self.tri += self.v_tris[kind]

    def moving_objects(self) -> None:
        """The taxiing and landing aircraft, the apron vehicles and the landside cars."""
        mover, vm = self.mover, self.vehicle_mesh
        taxi = [
            (400.0, L.TAXILANE_Z),
            (400.0, L.TWY_A_Z),
            (-400.0, L.TWY_A_Z),
            (-400.0, L.TAXILANE_Z),
        ]
        # counter-clockwise seen from above: east along the taxilane, north, west, south
        taxi = [taxi[3], taxi[0], taxi[1], taxi[2]]
        mover("taxi_1", self.aircraft_mesh("narrow", 0), MV.loop(taxi, 30.0, 8.0), "aircraft")
        kf = MV.loop(taxi, 30.0, 8.0, phase=0.5)
        mover("taxi_2", self.aircraft_mesh("narrow", 3), kf, "aircraft")
        mover("landing_09", self.aircraft_mesh("wide", 1), _landing(), "aircraft")
        for name, kind, corners, radius, speed in _VEHICLE_LOOPS:
            mover(name, vm(kind), MV.loop(corners, radius, speed), "vehicle")
        rz = L.LANDSIDE_ROAD_Z
        cars = []
        for name, colour in (("car_red", 0), ("car_blue", 1)):
            p, n, uv, i = M.cars_single(colour).arrays()
            cars.append(self.w.add_mesh(name, p, n, uv, i, self.mats["vehicles"]))
        car0, car1 = cars
        road = [(-880.0, rz + 4.5), (880.0, rz + 4.5), (880.0, rz - 4.5), (-880.0, rz - 4.5)]
        mover("car_landside_1", car0, MV.loop(road, 4.0, 13.0), "vehicle")
        mover("car_landside_2", car1, MV.loop(road, 4.0, 11.0, phase=0.4), "vehicle")
        self.tri += sum(
            self.v_tris[k] for k in ("bus", "tug", "fuel", "followme", "catering", "pushback")
        )
        self.tri += (
            2 * self.ac_tris["narrow"] + self.ac_tris["wide"] + 2 * M.cars_single(0).triangle_count
        )


_LANE = L.APRON_LANE_Z
#: The apron vehicles' loops: (name, vehicle, corners, corner radius m, speed m/s).
_VEHICLE_LOOPS = (
    (
        "apron_bus",
        "bus",
        [(-700.0, _LANE + 2.5), (530.0, _LANE + 2.5), (530.0, -153.0), (-700.0, -153.0)],
        8.0,
        9.0,
    ),
    (
        "baggage_train",
        "tug",
        [(300.0, _LANE - 2.5), (-300.0, _LANE - 2.5), (-300.0, -154.0), (300.0, -154.0)],
        6.0,
        6.0,
    ),
    (
        "fuel_truck",
        "fuel",
        [(130.0, _LANE), (780.0, _LANE), (780.0, -400.0), (130.0, -400.0)],
        10.0,
        10.0,
    ),
    (
        "follow_me",
        "followme",
        [
            (-1000.0, L.TWY_A_Z - 4),
            (1000.0, L.TWY_A_Z - 4),
            (1000.0, L.TWY_A_Z + 4),
            (-1000.0, L.TWY_A_Z + 4),
        ],
        3.5,
        14.0,
    ),
    (
        "catering_truck",
        "catering",
        [(-480.0, _LANE), (-520.0, -154.0), (-620.0, -154.0), (-640.0, _LANE)],
        8.0,
        7.0,
    ),
    (
        "pushback_tug",
        "pushback",
        [(-780.0, -275.0), (-520.0, -275.0), (-520.0, -398.0), (-780.0, -398.0)],
        8.0,
        5.0,
    ),
)


def _landing() -> MV.Keyframes:
    """Final approach to runway 09, landing roll, exit at the 720 m connector, taxi west."""
    gs = math.tan(math.radians(3.0))
    td = L.RWY_X0 + 300.0
    x_start = -2000.0
    pts = [
        (x_start, (td - x_start) * gs, L.RWY_Z),
        (td, 0.0, L.RWY_Z),
        (720.0, 0.0, L.RWY_Z),
        (720.0, 0.0, L.TWY_A_Z),
        (560.0, 0.0, L.TWY_A_Z),
    ]
    path = MV.fillet(pts, 40.0, closed=False)
    s_td = td - x_start
    s_exit = 720.0 - 40.0 - x_start

    def speed(s: float) -> float:
        if s < s_td:
            return 70.0
        if s < s_exit:  # constant deceleration from 70 to 12 m/s
            f = (s - s_td) / (s_exit - s_td)
            return math.sqrt(70.0**2 + f * (12.0**2 - 70.0**2))
        return 12.0

    return MV.sample(path, speed, dt=0.5, hold_s=15.0)


def write_airport(
    path: str | Path, seed: int = DEFAULT_SEED, stage: Callable[[str], None] | None = None
) -> BuildReport:
    from ...outputs import check_file, write_bytes

    t0 = time.perf_counter()
    path = check_file(path, "airport output")  # before the build, not 27 s later
    data, summary = build_glb(seed, stage)
    write_bytes(path, data, what="airport output")  # temp file beside it, then rename
    rep = BuildReport(
        str(path),
        seed,
        len(data),
        summary["triangles"],
        summary["materials"],
        summary["movers"],
        summary["cameras"],
        time.perf_counter() - t0,
    )
    log.info(
        "wrote %s: %d bytes, %d triangles in %.1f s", path, rep.bytes, rep.triangles, rep.seconds
    )
    return rep
