"""Meshes of the airport's objects: buildings, masts, jet bridges, aircraft, vehicles.

Models are built in their own frame with the nose along local -Z, +Y up, +X to
starboard, and placed with :func:`geometry.placement`."""

from __future__ import annotations

import math

import numpy as np

from . import atlases as A
from . import layout as L
from .geometry import MeshBuilder, placement
from .lamps import Lamp

_RX90 = np.array([[1, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]], float)  # -Z -> +Y


def _vertical(builder: MeshBuilder, x: float, z: float, y0: float = 0.0) -> np.ndarray:
    m = _RX90.copy()
    m[:3, 3] = (x, y0, z)
    return m


def wall(b: MeshBuilder, p0, p1, y0, y1, regions) -> None:
    """A vertical wall from p0=(x, z) to p1 (outside on the right when walking p0 -> p1
    seen from above with north up is the left... i.e. front face is seen looking from the
    side to which (p1 - p0) rotated clockwise points), split into len(regions) segments."""
    n = len(regions)
    for i, reg in enumerate(regions):
        a = (p0[0] + (p1[0] - p0[0]) * i / n, p0[1] + (p1[1] - p0[1]) * i / n)
        c = (p0[0] + (p1[0] - p0[0]) * (i + 1) / n, p0[1] + (p1[1] - p0[1]) * (i + 1) / n)
        b.quad((a[0], y0, a[1]), (c[0], y0, c[1]), (c[0], y1, c[1]), (a[0], y1, a[1]), reg)


def block(b: MeshBuilder, rect, y0, y1, side_regions, roof_region, seg=40.0) -> None:
    """A building block over rect (x0, z0, x1, z1): walls split in ~``seg`` m segments, each
    segment's region from ``side_regions(face, i)``; a flat roof."""
    x0, z0, x1, z1 = rect
    faces = {
        "-z": ((x1, z0), (x0, z0)),
        "+z": ((x0, z1), (x1, z1)),
        "+x": ((x1, z1), (x1, z0)),
        "-x": ((x0, z0), (x0, z1)),
    }
    for face, (p0, p1) in faces.items():
        length = math.hypot(p1[0] - p0[0], p1[1] - p0[1])
        n = max(1, int(round(length / seg)))
        wall(b, p0, p1, y0, y1, [side_regions(face, i) for i in range(n)])
    if roof_region is not None:
        b.quad((x0, y1, z1), (x1, y1, z1), (x1, y1, z0), (x0, y1, z0), roof_region)


# --------------------------------------------------------------------------- buildings


def terminal(rng) -> MeshBuilder:
    b = MeshBuilder()
    x0, z0, x1, z1 = L.TERMINAL
    h = L.TERMINAL_H
    gate_seg = {int((gx - x0) // 40): k for k, gx in enumerate(L.GATE_X)}
    landside = [int(v) for v in rng.integers(0, 4, 64)]
    airside = [int(v) for v in rng.integers(0, 8, 64)]

    def regions(face, i):
        if face == "-z":  # airside, walked east -> west: segment i counts from the east
            j = 24 - i
            return A.terminal_tile(
                A.t_gate(gate_seg[j]) if j in gate_seg else A.t_airside(airside[j])
            )
        if face == "+z":
            return A.terminal_tile(A.t_landside(landside[i]))
        return A.terminal_tile(A.T_END)

    block(b, L.TERMINAL, 0.0, h, regions, None)
    for i in range(25):  # roof in 40 m x 15 m panels
        for j in range(4):
            a0, a1 = x0 + 40 * i, x0 + 40 * (i + 1)
            c0, c1 = z0 + 15 * j, z0 + 15 * (j + 1)
            reg = A.terminal_tile(A.t_roof(int(rng.integers(0, 4))))
            b.quad((a0, h, c1), (a1, h, c1), (a1, h, c0), (a0, h, c0), reg)
    unit = A.terminal_tile(A.T_ROOFUNIT)
    for _ in range(30):  # plant on the roof
        cx, cz = rng.uniform(x0 + 20, x1 - 20), rng.uniform(z0 + 12, z1 - 12)
        sx, sz, sy = rng.uniform(4, 12), rng.uniform(3, 8), rng.uniform(1.5, 3.5)
        b.box(
            (cx - sx, h, cz - sz),
            (cx + sx, h + sy, cz + sz),
            {"+x": unit, "-x": unit, "+z": unit, "-z": unit, "+y": unit},
        )
    # landside canopy over the kerb
    end = A.terminal_tile(A.T_BRIDGE_ROOF)
    b.box(
        (x0 + 40, 5.5, z1),
        (x1 - 40, 6.3, z1 + 10),
        {"+x": end, "-x": end, "+z": end, "-z": end, "+y": end, "-y": end},
        bottom=True,
    )
    for x in np.arange(x0 + 60, x1 - 40, 40.0):
        b.box(
            (x - 0.3, 0, z1 + 8.5),
            (x + 0.3, 5.5, z1 + 9.1),
            {"+x": end, "-x": end, "+z": end, "-z": end},
        )
    return b


def jet_bridges() -> MeshBuilder:
    b = MeshBuilder()
    side = A.terminal_tile(A.T_BRIDGE)
    roof = A.terminal_tile(A.T_BRIDGE_ROOF)
    faces = {"+x": side, "-x": side, "+y": roof, "-y": roof, "-z": roof, "+z": roof}
    for gx in L.GATE_X:
        start = (gx + 14.0, L.TERMINAL[1])
        door = (gx + 3.2, L.STAND_NOSE_Z - 6.0)
        dx, dz = door[0] - start[0], door[1] - start[1]
        length = math.hypot(dx, dz)
        heading = math.degrees(math.atan2(dx, -dz))
        m = placement(start[0], start[1], heading)
        t = MeshBuilder()
        t.box((-1.6, 4.2, -length + 2.5), (1.6, 7.2, 0.0), faces, bottom=True)
        t.box((-2.2, 3.9, -length), (2.2, 7.6, -length + 2.5), faces, bottom=True)  # cab
        t.box((-1.8, 0.0, -length + 3.0), (-1.2, 4.2, -length + 3.6), faces)  # legs
        t.box((1.2, 0.0, -length + 3.0), (1.8, 4.2, -length + 3.6), faces)
        t.box((-2.0, 0.0, -length + 2.6), (2.0, 0.8, -length + 4.0), faces)  # bogie
        b.extend(t, m)
        r = MeshBuilder()  # rotunda
        r.tube([(0.0, 0.0, 2.6, 2.6), (-7.6, 0.0, 2.6, 2.6)], 12, side, cap_front=roof)
        b.extend(r, _vertical(r, start[0], start[1] + 1.0))
    return b


def tower() -> MeshBuilder:
    b = MeshBuilder()
    x, z = L.TOWER_XZ
    f = L.TOWER_CAB_FLOOR
    bt = A.building_tile
    shaft = MeshBuilder()
    shaft.tube(
        [
            (0.0, 0, 4.5, 4.5),
            (-10.0, 0, 3.8, 3.8),
            (-(f - 6), 0, 3.6, 3.6),
            (-(f - 2), 0, 6.0, 6.0),
            (-f, 0, 7.6, 7.6),
        ],
        32,
        bt(A.B_TOWER_SHAFT),
    )
    b.extend(shaft, _vertical(shaft, x, z))
    cab = MeshBuilder()
    cab.tube([(-f, 0, 7.6, 7.6), (-(f + 5.5), 0, 8.6, 8.6)], 16, bt(A.B_TOWER_CAB))
    cab.tube(
        [(-(f + 5.5), 0, 9.2, 9.2), (-(f + 7.0), 0, 9.2, 9.2), (-(f + 7.6), 0, 4.0, 4.0)],
        16,
        bt(A.B_TOWER_ROOF),
        cap_front=bt(A.B_TOWER_ROOF),
        cap_back=bt(A.B_TOWER_ROOF),
    )
    cab.tube([(-(f + 7.6), 0, 0.25, 0.25), (-(f + 16.0), 0, 0.1, 0.1)], 6, bt(A.B_MAST))
    b.extend(cab, _vertical(cab, x, z))
    conc = bt(A.B_OFFICE_A)
    b.box(
        (x - 22, 0, z - 4),
        (x + 22, 9, z + 20),
        {"+x": conc, "-x": conc, "+z": conc, "-z": conc, "+y": bt(A.B_ROOF)},
    )
    return b


def _arched_roof(b, x0, x1, z0, z1, y, rise, region, n=12):
    pts = [(x0 + (x1 - x0) * i / n, y + rise * math.sin(math.pi * i / n)) for i in range(n + 1)]
    for i in range(n):
        (a, ya), (c, yc) = pts[i], pts[i + 1]
        b.quad((a, ya, z1), (c, yc, z1), (c, yc, z0), (a, ya, z0), region, s=(i / n, (i + 1) / n))
    for zz, sign in ((z0, -1), (z1, 1)):  # gable infill
        for i in range(n):
            (a, ya), (c, yc) = pts[i], pts[i + 1]
            tri = [(a, y, zz), (c, y, zz), (c, yc, zz), (a, ya, zz)]
            if sign < 0:
                tri = [tri[1], tri[0], tri[3], tri[2]]
            b.quad(*tri, region, t=(0.0, 0.1))


def hangars_and_sheds(rng) -> MeshBuilder:
    b = MeshBuilder()
    bt = A.building_tile
    for rect in L.HANGARS:
        x0, z0, x1, z1 = rect

        def regions(face, i):
            return bt(A.B_HANGAR_DOOR) if face == "-z" else bt(A.B_HANGAR_WALL)

        block(b, rect, 0.0, 22.0, regions, None, seg=32.0)
        _arched_roof(b, x0, x1, z0, z1, 22.0, 7.0, bt(A.B_HANGAR_ROOF), 14)
    for rect in L.CARGO_SHEDS:
        block(b, rect, 0.0, 13.0, lambda f, i: bt(A.B_CARGO_WALL), bt(A.B_ROOF), seg=30.0)
    for rect in L.GARAGES:
        block(b, rect, 0.0, 14.0, lambda f, i: bt(A.B_GARAGE), bt(A.B_GARAGE_DECK), seg=30.0)
    # offices and the fire station, landside and at the cargo area
    for i, (a, c, e, g, hgt) in enumerate(L.OFFICES):
        tile = bt(A.B_OFFICE_A if i % 2 else A.B_OFFICE_B)
        block(b, (a, c, e, g), 0.0, float(hgt), lambda f, k, t=tile: t, bt(A.B_ROOF), seg=20.0)
    # fuel farm
    for cx, cz in L.FUEL_TANKS:
        t = MeshBuilder()
        t.tube(
            [(0.0, 0, 16, 16), (-14.0, 0, 16, 16), (-15.5, 0, 12, 12)],
            28,
            bt(A.B_TANK),
            cap_front=bt(A.B_TANK),
        )
        b.extend(t, _vertical(t, cx, cz))
    return b


def masts(lamps: list[Lamp]) -> MeshBuilder:
    b = MeshBuilder()
    bt = A.building_tile
    head = bt(A.B_MAST_HEAD)
    for lp in lamps:
        t = MeshBuilder()
        t.tube([(0.0, 0, 0.45, 0.45), (-(lp.height - 1.0), 0, 0.25, 0.25)], 8, bt(A.B_MAST))
        b.extend(t, _vertical(t, lp.x, lp.z))
        b.box(
            (lp.x - 2.0, lp.height - 1.0, lp.z - 1.2),
            (lp.x + 2.0, lp.height, lp.z + 1.2),
            {"+x": head, "-x": head, "+z": head, "-z": head, "+y": head, "-y": head},
            bottom=True,
        )
    return b


def street_lamps() -> MeshBuilder:
    """Poles of the road and car-park lamps, where their light is baked into the tiles."""
    b = MeshBuilder()
    bt = A.building_tile
    head = bt(A.B_MAST_HEAD)
    for x, z in L.street_lamp_positions():
        t = MeshBuilder()
        t.tube([(0.0, 0, 0.15, 0.15), (-10.0, 0, 0.1, 0.1)], 5, bt(A.B_MAST))
        b.extend(t, _vertical(t, x, z))
        b.box(
            (x - 0.6, 9.8, z - 0.3),
            (x + 0.6, 10.2, z + 0.3),
            {"+x": head, "-x": head, "+z": head, "-z": head, "-y": head},
            bottom=True,
        )
    return b


# --------------------------------------------------------------------------- aircraft

AIRCRAFT_TYPES = {
    # length, fuselage radius, span, engine radius
    "narrow": (37.6, 1.98, 34.0, 0.95),
    "wide": (58.8, 2.82, 60.3, 1.45),
}
_AIRFOIL = [
    (0.0, 0.0),
    (0.05, 0.55),
    (0.25, 1.0),
    (0.6, 0.7),
    (1.0, 0.0),
    (0.6, -0.35),
    (0.25, -0.5),
    (0.05, -0.3),
]
_AIRFOIL_COARSE = [(0.0, 0.0), (0.25, 1.0), (1.0, 0.0), (0.25, -0.5)]


# Levels of detail of an aircraft: (fuselage sides, body stations, engine sides, gear
# struts and wheels as separate boxes).
# Level 0 is the full model; the others are the same shape with fewer facets, written
# to the glTF as MSFT_lod alternatives and used where their deviation from level 0
# projects to at most half a pixel (simplugin.render.meshdata.LOD_MAX_PIXELS).
AIRCRAFT_DETAIL = ((32, 14, 20, True), (12, 5, 8, True), (6, 2, 6, False))


def aircraft(kind: str, livery: int, detail: int = 0) -> MeshBuilder:
    length, r, span, er = AIRCRAFT_TYPES[kind]
    sides, n_body, engine_sides, gear_on = AIRCRAFT_DETAIL[detail]
    foil = _AIRFOIL if detail < 2 else _AIRFOIL_COARSE
    b = MeshBuilder()
    yc = r + 1.3  # fuselage centre above the ground
    hl = length / 2
    prof = [
        (-hl, 0.02),
        (-hl + 0.35, 0.3),
        (-hl + 1.0, 0.52),
        (-hl + 2.0, 0.7),
        (-hl + 3.5, 0.85),
        (-hl + 5.5, 0.95),
        (-hl + 8.0, 1.0),
    ]
    if detail:
        prof = prof[::2] + ([prof[-1]] if len(prof) % 2 == 0 else [])
    stations = []
    for z, f in prof:
        stations.append((z, yc - (1 - f) * r * 0.25, r * f, r * f))
    body = np.linspace(-hl + 9.5, hl * 0.35, n_body)
    for z in body:
        stations.append((float(z), yc, r, r))
    tail = [
        (0.45, 0.95, 0.1),
        (0.6, 0.82, 0.25),
        (0.75, 0.62, 0.45),
        (0.88, 0.4, 0.62),
        (0.97, 0.2, 0.75),
        (1.0, 0.08, 0.8),
    ]
    if detail:
        tail = tail[::2] + [tail[-1]]
    for fz, f, up in tail:
        stations.append((hl * fz, yc + up * r * 0.9, r * f, r * f))
    stations.reverse()  # tail first: s = 0 at the tail
    b.tube(stations, sides, A.fuselage_region(livery))
    # wings
    root_z = -length * 0.06
    chord = length * 0.17
    half = span / 2
    sweep = math.tan(math.radians(27))
    for side, reg in ((1.0, A.WING_R), (-1.0, A.WING_L)):
        sections = [
            (r * 0.8, chord, 0.16 * chord),
            (half * 0.35, chord * 0.62, 0.11 * chord),
            (half, chord * 0.24, 0.05 * chord),
        ]
        for (s0, c0, t0), (s1, c1, t1) in zip(sections[:-1], sections[1:], strict=True):
            o0 = (side * s0, yc - r * 0.55 + s0 * 0.09, root_z + s0 * sweep)
            o1 = (side * s1, yc - r * 0.55 + s1 * 0.09, root_z + s1 * sweep)
            t_s0, t_s1 = s0 / half, s1 / half
            sub = (
                reg[0],
                reg[1] + (reg[3] - reg[1]) * (1 - t_s1),
                reg[2],
                reg[1] + (reg[3] - reg[1]) * (1 - t_s0),
            )
            b.slab(
                (o0, (0, 0, 1), c0, (0, 1, 0), t0),
                (o1, (0, 0, 1), c1, (0, 1, 0), t1),
                foil,
                sub,
            )
        # engine under the wing
        ex = side * half * 0.34
        ez = root_z + half * 0.34 * sweep - er * 2.2
        ey = yc - r * 0.55 + half * 0.34 * 0.09 - er * 1.25
        e = MeshBuilder()
        el = er * 3.6
        e.tube(
            [
                (el * 0.5, 0, er * 0.55, er * 0.55),
                (el * 0.2, 0, er * 0.95, er * 0.95),
                (-el * 0.3, 0, er, er),
                (-el * 0.5, 0, er * 0.92, er * 0.92),
            ],
            engine_sides,
            A.engine_region(livery),
            cap_front=A.engine_region(livery),
        )
        m = np.eye(4)
        m[:3, 3] = (ex, ey, ez)
        b.extend(e, m)
        # pylon
        b.slab(
            ((ex, ey + er * 0.9, ez - el * 0.2), (0, 0, 1), el * 0.8, (1, 0, 0), 0.25),
            ((ex, ey + er * 1.35, ez - el * 0.1), (0, 0, 1), el * 0.8, (1, 0, 0), 0.25),
            foil,
            A.engine_region(livery),
        )
        # horizontal stabiliser
        hs = span * 0.19
        o0 = (side * r * 0.5, yc + r * 0.5, hl * 0.78)
        o1 = (side * hs, yc + r * 0.5 + hs * 0.1, hl * 0.78 + hs * 0.6)
        b.slab(
            (o0, (0, 0, 1), length * 0.09, (0, 1, 0), 0.35),
            (o1, (0, 0, 1), length * 0.035, (0, 1, 0), 0.12),
            foil,
            reg,
        )
    # vertical fin
    fin_h = length * 0.2
    o0 = (0.0, yc + r * 0.6, hl * 0.62)
    o1 = (0.0, yc + r * 0.6 + fin_h, hl * 0.62 + fin_h * 0.75)
    b.slab(
        (o0, (0, 0, 1), length * 0.16, (1, 0, 0), 0.5),
        (o1, (0, 0, 1), length * 0.06, (1, 0, 0), 0.2),
        foil,
        A.tail_region(livery),
    )
    # landing gear (struts and wheels as boxes; one box per leg in the coarsest level)
    grey = A.engine_region(livery)
    grey = (grey[0] + 2, grey[1] + 2, grey[0] + 10, grey[1] + 10)
    gear = {"+x": grey, "-x": grey, "+z": grey, "-z": grey, "+y": grey}
    for gx, gz in (
        (0.0, -hl + 5.0),
        (2.6 if kind == "narrow" else 5.5, root_z + chord * 0.6),
        (-2.6 if kind == "narrow" else -5.5, root_z + chord * 0.6),
    ):
        if not gear_on:
            b.box((gx - 0.6, 0.0, gz - 0.6), (gx + 0.6, yc - r * 0.8, gz + 0.6), gear)
            continue
        b.box((gx - 0.15, 0.5, gz - 0.15), (gx + 0.15, yc - r * 0.8, gz + 0.15), gear)
        b.box((gx - 0.6, 0.0, gz - 0.6), (gx + 0.6, 1.1, gz + 0.6), gear)
    return b


# --------------------------------------------------------------------------- vehicles

VEHICLE_DIMS = {  # length, width, height
    "tug": (3.2, 1.6, 1.9),
    "fuel": (10.0, 2.5, 3.2),
    "bus": (13.5, 3.0, 3.1),
    "followme": (4.6, 1.9, 1.5),
    "catering": (8.0, 2.5, 3.6),
    "pushback": (6.0, 3.0, 1.6),
}


def _vbox(b, lo, hi, regs, s_side=(0.0, 1.0)):
    x0, y0, z0 = lo
    x1, y1, z1 = hi
    # sides: +x (starboard) and -x (port), front (-z), back (+z), top
    b.quad((x1, y0, z1), (x1, y0, z0), (x1, y1, z0), (x1, y1, z1), regs["side"], s=s_side)
    b.quad(
        (x0, y0, z0),
        (x0, y0, z1),
        (x0, y1, z1),
        (x0, y1, z0),
        regs["side"],
        s=(s_side[1], s_side[0]),
    )
    b.quad((x1, y0, z0), (x0, y0, z0), (x0, y1, z0), (x1, y1, z0), regs["front"])
    b.quad((x0, y0, z1), (x1, y0, z1), (x1, y1, z1), (x0, y1, z1), regs["back"])
    b.quad((x0, y1, z1), (x1, y1, z1), (x1, y1, z0), (x0, y1, z0), regs["top"])


def _wheels(b: MeshBuilder, ln: float, hw: float, radius: float, region) -> None:
    for wz in (-ln / 2 + 1.3 * radius + 0.2, ln / 2 - 1.3 * radius - 0.2):
        for side in (-1.0, 1.0):
            t = MeshBuilder()
            t.tube(
                [(0.15, 0, radius, radius), (-0.15, 0, radius, radius)],
                10,
                region,
                cap_front=region,
                cap_back=region,
            )
            m = np.array(
                [[0, 0, 1, side * (hw - 0.1)], [0, 1, 0, radius], [-1, 0, 0, wz], [0, 0, 0, 1]],
                float,
            )  # axle along X
            b.extend(t, m)


def vehicle(kind: str) -> MeshBuilder:
    b = MeshBuilder()
    ln, w, h = VEHICLE_DIMS[kind]
    regs = A.vehicle_regions(kind)
    hw = w / 2
    tyre = regs["side"]
    tyre = (tyre[0] + 62, tyre[3] - 12, tyre[0] + 94, tyre[3] - 2)
    _wheels(b, ln, hw, 0.35 if kind in ("tug", "followme") else 0.5, tyre)
    if kind in ("bus", "followme", "pushback"):
        _vbox(b, (-hw, 0.35, -ln / 2), (hw, h, ln / 2), regs)
    elif kind == "tug":
        _vbox(b, (-hw, 0.3, -ln / 2), (hw, h, ln / 2), regs)
        for k in range(3):  # baggage carts
            z0 = ln / 2 + 1.0 + k * 4.0
            _vbox(
                b,
                (-0.8, 0.4, z0),
                (0.8, 1.9, z0 + 3.0),
                A.vehicle_regions("catering"),
                s_side=(0.0, 0.4),
            )
    elif kind == "fuel":
        _vbox(b, (-hw, 0.4, -ln / 2), (hw, h, -ln / 2 + 2.4), regs, s_side=(0.75, 1.0))
        t = MeshBuilder()
        t.tube(
            [(ln / 2, 0, hw, 1.1), (-ln / 2 + 2.6, 0, hw, 1.1)],
            12,
            regs["side"],
            cap_front=regs["back"],
            cap_back=regs["back"],
        )
        m = np.eye(4)
        m[:3, 3] = (0, 1.9, 0)
        b.extend(t, m)
    elif kind == "catering":
        _vbox(b, (-hw, 0.4, -ln / 2), (hw, 2.6, -ln / 2 + 2.2), regs, s_side=(0.75, 1.0))
        _vbox(b, (-hw, 1.2, -ln / 2 + 2.4), (hw, h, ln / 2), regs, s_side=(0.0, 0.7))
    return b


def cars(rng, rects, per_tile: int = 6) -> MeshBuilder:
    """Parked cars in the car parks' bays (the bay layout of the car-park tile)."""
    b = MeshBuilder()
    rows = (2.5, 14.5, 19.5, 31.5, 36.5, 48.5, 53.5)  # bay centres across each 60 m tile
    for x0, z0, x1, z1 in rects:
        for tx in np.arange(x0, x1 - 1, L.CARPARK_TILE):
            for tz in np.arange(z0, z1 - 1, L.CARPARK_TILE):
                for _ in range(per_tile):
                    bay = int(rng.integers(0, 24))
                    cz = tz + rows[int(rng.integers(0, len(rows)))]
                    cx = tx + 1.25 + 2.5 * bay
                    c = int(rng.integers(0, len(A.CAR_COLOURS)))
                    reg, glass = A.car_region(c), A.car_glass_region(c)
                    f = {"+x": reg, "-x": reg, "+z": reg, "-z": reg, "+y": reg}
                    g = {"+x": glass, "-x": glass, "+z": glass, "-z": glass, "+y": reg}
                    b.box((cx - 0.9, 0.15, cz - 2.2), (cx + 0.9, 0.9, cz + 2.2), f)
                    b.box((cx - 0.8, 0.9, cz - 1.2), (cx + 0.8, 1.45, cz + 1.0), g)
    return b


def cars_single(colour: int) -> MeshBuilder:
    """One car, nose along -Z (for the movers on the landside road)."""
    b = MeshBuilder()
    reg, glass = A.car_region(colour), A.car_glass_region(colour)
    f = {"+x": reg, "-x": reg, "+z": reg, "-z": reg, "+y": reg}
    g = {"+x": glass, "-x": glass, "+z": glass, "-z": glass, "+y": reg}
    b.box((-0.9, 0.15, -2.2), (0.9, 0.9, 2.2), f)
    b.box((-0.8, 0.9, -1.0), (0.8, 1.45, 1.2), g)
    return b
