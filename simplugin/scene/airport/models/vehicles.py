"""Apron vehicles and parked cars."""

from __future__ import annotations

import numpy as np

from .. import atlases as A
from .. import layout as L
from ..geometry import MeshBuilder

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
