"""Where everything is (metres; +X east, +Z south, so north is -Z) and the ground.

The ground is one conforming grid: every rectangle edge and every texture-tile
boundary is a grid line, each cell takes the surface of the highest-priority
rectangle over its centre, and neighbouring cells share their corner positions (no
overlapping, z-fighting layers, no T-junction cracks).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .paint import SIZE

HALF_EXTENT = 2000.0  # the ground is 4 km x 4 km around the origin

# runway 09/27
RWY_X0, RWY_X1, RWY_Z = -1440.0, 1440.0, -700.0
RWY_HALF = 22.5  # runway proper
RWY_PAVED_HALF = 30.0  # with shoulders: the texture's width
RWY_TILE = 240.0

TWY_HALF = 15.0  # taxiway with shoulders (23 m + 2 x 3.5 m)
TWY_TILE = 240.0
TWY_A_Z = -520.0
TWY_A_X0, TWY_A_X1 = -1440.0, 1440.0
RWY_CONNECTORS_X = (-1425.0, -720.0, 0.0, 720.0, 1425.0)
APRON_CONNECTORS_X = (-400.0, 400.0)

APRON = (-800.0, -450.0, 800.0, -150.0)  # x0, z0, x1, z1
TERMINAL = (-500.0, -148.0, 500.0, -88.0)
TERMINAL_H = 16.0
GATE_X = tuple(-440.0 + 80.0 * k for k in range(12))
STAND_NOSE_Z = -160.0
TAXILANE_Z = -262.0  # apron taxilane behind the stands
APRON_LANE_Z = -232.0  # apron service road (vehicles) just behind the stands' tails

ROAD_HALF = 9.0
ROAD_TILE = 240.0
LANDSIDE_ROAD_Z = -71.0
ROADS_H = ((-900.0, 900.0, LANDSIDE_ROAD_Z),)  # x0, x1, z centre
ROADS_V = ((0.0, -62.0, 2000.0), (906.0, -470.0, -80.0), (-906.0, -470.0, -80.0))  # x, z0, z1

CARPARK_TILE = 60.0
CARPARKS = ((-460.0, -50.0, -40.0, 130.0), (40.0, -50.0, 460.0, 130.0))
PLAZA_TILE = 60.0
PLAZAS = (
    (-720.0, -150.0, 720.0, -80.0),  # under and around the terminal
    (-720.0, -62.0, -480.0, 40.0),  # garage west
    (480.0, -62.0, 720.0, 40.0),  # garage east + tower base
    (-1260.0, -480.0, -800.0, -300.0),  # hangar apron
    (800.0, -480.0, 1260.0, -200.0),  # cargo apron
    (960.0, -190.0, 1200.0, -90.0),  # fuel farm
)

TOWER_XZ = (600.0, -196.0)
TOWER_CAB_FLOOR = 68.0
HANGARS = tuple((-1230.0 + 150.0 * k, -420.0, -1100.0 + 150.0 * k, -320.0) for k in range(3))
CARGO_SHEDS = ((840.0, -300.0, 1000.0, -230.0), (1040.0, -300.0, 1220.0, -230.0))
GARAGES = ((-700.0, -50.0, -500.0, 30.0), (500.0, -40.0, 560.0, 30.0))
OFFICES = (
    (-900, 40, -780, 90, 24),
    (-760, 60, -700, 120, 18),
    (620, 60, 720, 110, 30),
    (760, 40, 860, 80, 16),
    (840, -200, 900, -160, 10),
    (-1000, -260, -940, -200, 12),
)
FUEL_TANKS = tuple(
    (995.0 + 55.0 * (k % 2) + 110.0 * (k // 2), -165.0 + 50.0 * (k % 2)) for k in range(4)
)
OFFICES_RECTS = tuple((float(a), float(b), float(c), float(d)) for a, b, c, d, _ in OFFICES)


# --------------------------------------------------------------------------- surfaces


@dataclass(frozen=True)
class Surface:
    name: str
    material: str
    rects: tuple[tuple[float, float, float, float], ...]  # (x0, z0, x1, z1)


def surfaces() -> list[Surface]:
    """Ground surfaces, highest priority first."""
    rwy = ((RWY_X0, RWY_Z - RWY_PAVED_HALF, RWY_X1, RWY_Z + RWY_PAVED_HALF),)
    twy_h = ((TWY_A_X0, TWY_A_Z - TWY_HALF, TWY_A_X1, TWY_A_Z + TWY_HALF),)
    twy_v = tuple(
        (x - TWY_HALF, RWY_Z + RWY_PAVED_HALF, x + TWY_HALF, TWY_A_Z - TWY_HALF)
        for x in RWY_CONNECTORS_X
    ) + tuple(
        (x - TWY_HALF, TWY_A_Z + TWY_HALF, x + TWY_HALF, APRON[1]) for x in APRON_CONNECTORS_X
    )
    # hangar and cargo aprons join the taxiway too
    twy_v += (
        (-1050.0 - TWY_HALF, TWY_A_Z + TWY_HALF, -1050.0 + TWY_HALF, -480.0),
        (1050.0 - TWY_HALF, TWY_A_Z + TWY_HALF, 1050.0 + TWY_HALF, -480.0),
    )
    roads_h = tuple((x0, z - ROAD_HALF, x1, z + ROAD_HALF) for x0, x1, z in ROADS_H)
    roads_v = tuple((x - ROAD_HALF, z0, x + ROAD_HALF, z1) for x, z0, z1 in ROADS_V)
    return [
        Surface("runway", "runway", rwy),
        Surface("taxiway_h", "pavement", twy_h),
        Surface("taxiway_v", "pavement", twy_v),
        Surface("apron", "apron", (APRON,)),
        Surface("road_h", "pavement", roads_h),
        Surface("road_v", "pavement", roads_v),
        Surface("carpark", "pavement", CARPARKS),
        Surface("plaza", "pavement", PLAZAS),
        Surface("grass", "grass", ((-HALF_EXTENT, -HALF_EXTENT, HALF_EXTENT, HALF_EXTENT),)),
    ]


# pavement atlas (pixels): taxiway column, plain taxiway column, road column, car park tile,
# plaza tile
PAV_TWY = (0, 0, 128, 1024)
PAV_TWY_PLAIN = (128, 0, 256, 1024)
PAV_ROAD = (256, 0, 384, 1024)
PAV_ROAD_UNLIT = (384, 0, 512, 1024)
ROAD_LIT_UNTIL_Z = 600.0  # the access road south has street lamps up to here
# street lamps of a road tile (across, along) in metres: both kerbs, staggered, every 40 m
ROAD_LAMPS = tuple((0.5, a) for a in range(0, 240, 40)) + tuple(
    (2 * ROAD_HALF - 0.5, a + 20) for a in range(0, 240, 40)
)
CARPARK_LAMP = (30.0, 26.0)  # in each 60 m car-park tile
PLAZA_LAMP = (30.0, 30.0)  # in each 60 m plaza tile
PAV_CARPARK = (512, 0, 1024, 512)
PAV_PLAZA = (512, 512, 1024, 1024)
# runway atlas columns
RWY_COL_09, RWY_COL_27, RWY_COL_TDZ, RWY_COL_PLAIN = 0, 1, 2, 3


def _tile_lines(a0: float, a1: float, tile: float) -> list[float]:
    n = int(np.floor((a1 - a0) / tile + 1e-9))
    return [a0 + k * tile for k in range(1, n + 1) if a0 + k * tile < a1]


def grid_lines(surfs: list[Surface]) -> tuple[np.ndarray, np.ndarray]:
    xs: set[float] = {0.0}
    zs: set[float] = set()
    for s in surfs:
        for x0, z0, x1, z1 in s.rects:
            xs.update((x0, x1))
            zs.update((z0, z1))
            if s.name == "runway":
                xs.update(_tile_lines(x0, x1, RWY_TILE))
            elif s.name in ("taxiway_h", "road_h"):
                xs.update(_tile_lines(x0, x1, TWY_TILE))
            elif s.name in ("taxiway_v", "road_v"):
                zs.update(_tile_lines(z0, z1, TWY_TILE))
            elif s.name in ("carpark", "plaza"):
                xs.update(_tile_lines(x0, x1, CARPARK_TILE))
                zs.update(_tile_lines(z0, z1, CARPARK_TILE))
            elif s.name == "grass":
                # a coarse grid over the field, so the ground is not a few huge triangles
                xs.update(np.arange(x0, x1 + 1, 250.0).tolist())
                zs.update(np.arange(z0, z1 + 1, 250.0).tolist())
    clip = HALF_EXTENT
    return (
        np.array(sorted(v for v in xs if -clip <= v <= clip)),
        np.array(sorted(v for v in zs if -clip <= v <= clip)),
    )


def _px(
    surface: str, rect: tuple[float, float, float, float], x: float, z: float, cx: float, cz: float
) -> tuple[float, float]:
    """Atlas pixel of ground point (x, z) in a cell centred (cx, cz) of ``surface``."""
    x0, z0, x1, z1 = rect
    if surface == "grass":
        return (x + HALF_EXTENT) / (2 * HALF_EXTENT) * SIZE, (z + HALF_EXTENT) / (
            2 * HALF_EXTENT
        ) * SIZE
    if surface == "apron":
        side = 0 if cx < 0 else 1
        ax0 = APRON[0] + 800.0 * side
        return (x - ax0) / 800.0 * SIZE, side * 512 + (z - APRON[1]) / (APRON[3] - APRON[1]) * 512
    if surface == "runway":
        n = int(round((RWY_X1 - RWY_X0) / RWY_TILE))
        k = int((cx - RWY_X0) // RWY_TILE)
        if k >= n // 2:  # east half: measured from the east end, turned 180 degrees
            kk = int((RWY_X1 - cx) // RWY_TILE)
            along = (RWY_X1 - x) - kk * RWY_TILE
            across = (z - (RWY_Z - RWY_PAVED_HALF)) / (2 * RWY_PAVED_HALF)
            col = RWY_COL_27 if kk == 0 else RWY_COL_TDZ if kk == 1 else RWY_COL_PLAIN
        else:
            along = (x - RWY_X0) - k * RWY_TILE
            across = ((RWY_Z + RWY_PAVED_HALF) - z) / (2 * RWY_PAVED_HALF)
            col = RWY_COL_09 if k == 0 else RWY_COL_TDZ if k == 1 else RWY_COL_PLAIN
        return col * 256 + across * 256, along / RWY_TILE * SIZE
    if surface in ("taxiway_h", "road_h"):
        reg = PAV_TWY if surface == "taxiway_h" else PAV_ROAD
        half = TWY_HALF if surface == "taxiway_h" else ROAD_HALF
        zc = (z0 + z1) / 2
        if surface == "taxiway_h" and _on_crossing_h(cx):
            reg = PAV_TWY_PLAIN
        tile = (cx - x0) // TWY_TILE
        along = x - x0 - tile * TWY_TILE
        across = ((zc + half) - z) / (2 * half)
        return reg[0] + across * (reg[2] - reg[0]), along / TWY_TILE * SIZE
    if surface in ("taxiway_v", "road_v"):
        reg = PAV_TWY if surface == "taxiway_v" else PAV_ROAD
        half = TWY_HALF if surface == "taxiway_v" else ROAD_HALF
        xc = (x0 + x1) / 2
        tile = (cz - z0) // TWY_TILE
        if surface == "road_v" and z0 + (tile + 1) * TWY_TILE > ROAD_LIT_UNTIL_Z:
            reg = PAV_ROAD_UNLIT
        along = z - z0 - tile * TWY_TILE
        across = (x - (xc - half)) / (2 * half)
        return reg[0] + across * (reg[2] - reg[0]), along / TWY_TILE * SIZE
    if surface in ("carpark", "plaza"):
        reg = PAV_CARPARK if surface == "carpark" else PAV_PLAZA
        t = CARPARK_TILE
        kx, kz = (cx - x0) // t, (cz - z0) // t
        return reg[0] + (x - x0 - kx * t) / t * 512, reg[1] + (z - z0 - kz * t) / t * 512
    raise ValueError(surface)


def street_lamp_positions() -> list[tuple[float, float]]:
    """World (x, z) of every street lamp whose light is baked into the road and car-park
    tiles (the pole geometry stands exactly there)."""
    out = []
    for x0, x1, zc in ROADS_H:
        n = int(round((x1 - x0) / ROAD_TILE))
        for k in range(n + 1):
            for a, along in ROAD_LAMPS:
                x = x0 + k * ROAD_TILE + along
                if x0 <= x <= x1:
                    out.append((x, zc + ROAD_HALF - a))
    for xc, z0, z1 in ROADS_V:
        n = int(np.ceil((z1 - z0) / ROAD_TILE))
        for k in range(n):
            if z0 + (k + 1) * ROAD_TILE > ROAD_LIT_UNTIL_Z:
                break
            for a, along in ROAD_LAMPS:
                z = z0 + k * ROAD_TILE + along
                if z0 + ROAD_HALF < z <= z1:
                    out.append((xc - ROAD_HALF + a, z))
    for rects, lamp in ((CARPARKS, CARPARK_LAMP), (PLAZAS, PLAZA_LAMP)):
        for x0, z0, x1, z1 in rects:
            for tx in np.arange(x0, x1 - 1, CARPARK_TILE):
                for tz in np.arange(z0, z1 - 1, CARPARK_TILE):
                    x, z = float(tx + lamp[0]), float(tz + lamp[1])
                    if x < x1 and z < z1 and not _in_building(x, z):
                        out.append((x, z))
    return out


def building_footprints() -> list[tuple[float, float, float, float]]:
    tx, tz = TOWER_XZ
    fuel = [(x - 16, z - 16, x + 16, z + 16) for x, z in FUEL_TANKS]
    return [
        TERMINAL,
        *HANGARS,
        *CARGO_SHEDS,
        *GARAGES,
        *OFFICES_RECTS,
        (tx - 12, tz - 9, tx + 12, tz + 9),
        *fuel,
    ]


def _in_building(x: float, z: float, margin: float = 2.0) -> bool:
    return any(
        a - margin <= x <= c + margin and b - margin <= z <= d + margin
        for a, b, c, d in building_footprints()
    )


def _on_crossing_h(cx: float) -> bool:
    xs = RWY_CONNECTORS_X + APRON_CONNECTORS_X + (-1050.0, 1050.0)
    return any(abs(cx - x) < TWY_HALF for x in xs)


def ground_cells() -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """The ground as quads per material: ``{material: (positions, uvs, triangles)}``."""
    surfs = surfaces()
    xs, zs = grid_lines(surfs)
    cx = (xs[:-1] + xs[1:]) / 2
    cz = (zs[:-1] + zs[1:]) / 2
    label = np.full((len(cz), len(cx)), -1, int)
    rect_of = np.full((len(cz), len(cx)), -1, int)
    flat_rects: list[tuple[float, float, float, float]] = []
    for si in reversed(range(len(surfs))):
        for r in surfs[si].rects:
            x0, z0, x1, z1 = r
            mx = (cx > x0) & (cx < x1)
            mz = (cz > z0) & (cz < z1)
            m = mz[:, None] & mx[None, :]
            label[m] = si
            rect_of[m] = len(flat_rects)
            flat_rects.append(r)
    out: dict[str, tuple[list[Any], list[Any], list[Any]]] = {}
    for j in range(len(cz)):
        for i in range(len(cx)):
            si = label[j, i]
            s = surfs[si]
            r = flat_rects[rect_of[j, i]]
            x0, x1, z0, z1 = xs[i], xs[i + 1], zs[j], zs[j + 1]
            # corners counter-clockwise seen from above (+Y): (x0,z1) (x1,z1) (x1,z0) (x0,z0)
            corners = [(x0, z1), (x1, z1), (x1, z0), (x0, z0)]
            pos, uv, tri = out.setdefault(s.material, ([], [], []))
            base = len(pos)
            for x, z in corners:
                px, py = _px(s.name, r, x, z, cx[i], cz[j])
                pos.append((x, 0.0, z))
                uv.append((px / SIZE, 1.0 - py / SIZE))
            tri += [(base, base + 1, base + 2), (base, base + 2, base + 3)]
    return {k: (np.array(p), np.array(u), np.array(t)) for k, (p, u, t) in out.items()}
