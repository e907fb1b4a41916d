"""Buildings, masts, jet bridges and street lamps of the procedural airport."""

from __future__ import annotations

import math

import numpy as np

from .. import atlases as A
from .. import layout as L
from ..geometry import MeshBuilder, placement
from ..lamps import Lamp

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
