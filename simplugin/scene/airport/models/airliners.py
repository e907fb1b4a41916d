"""The parked and taxiing airliners (narrow and wide body) at three levels of detail.

Built with the nose along local -Z, +Y up, +X to starboard."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import atlases as A
from ..geometry import MeshBuilder, Region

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


@dataclass(frozen=True)
class _Plan:
    """The dimensions every part of one aircraft is laid out from."""

    kind: str
    livery: int
    length: float
    r: float  # fuselage radius
    span: float
    er: float  # engine radius
    foil: list[tuple[float, float]]
    yc: float  # fuselage centre above the ground
    root_z: float  # wing root, along the body
    chord: float  # at the root

    @property
    def hl(self) -> float:
        return self.length / 2

    @property
    def half(self) -> float:
        return self.span / 2

    @property
    def sweep(self) -> float:
        return math.tan(math.radians(27))


def aircraft(kind: str, livery: int, detail: int = 0) -> MeshBuilder:
    length, r, span, er = AIRCRAFT_TYPES[kind]
    sides, n_body, engine_sides, gear_on = AIRCRAFT_DETAIL[detail]
    plan = _Plan(
        kind=kind,
        livery=livery,
        length=length,
        r=r,
        span=span,
        er=er,
        foil=_AIRFOIL if detail < 2 else _AIRFOIL_COARSE,
        yc=r + 1.3,
        root_z=-length * 0.06,
        chord=length * 0.17,
    )
    b = MeshBuilder()
    b.tube(_fuselage_stations(plan, detail, n_body), sides, A.fuselage_region(livery))
    for side, reg in ((1.0, A.WING_R), (-1.0, A.WING_L)):
        _wing(b, plan, side, reg)
        _engine_and_pylon(b, plan, side, engine_sides)
        _stabiliser(b, plan, side, reg)
    _fin(b, plan)
    _gear(b, plan, gear_on)
    return b


def _fuselage_stations(
    p: _Plan, detail: int, n_body: int
) -> list[tuple[float, float, float, float]]:
    """(z, y, rx, ry) from the tail (s = 0) to the nose."""
    hl, r, yc = p.hl, p.r, p.yc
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
    return stations


def _wing(b: MeshBuilder, p: _Plan, side: float, reg: Region) -> None:
    r, yc, chord, half = p.r, p.yc, p.chord, p.half
    sections = [
        (r * 0.8, chord, 0.16 * chord),
        (half * 0.35, chord * 0.62, 0.11 * chord),
        (half, chord * 0.24, 0.05 * chord),
    ]
    for (s0, c0, t0), (s1, c1, t1) in zip(sections[:-1], sections[1:], strict=True):
        o0 = (side * s0, yc - r * 0.55 + s0 * 0.09, p.root_z + s0 * p.sweep)
        o1 = (side * s1, yc - r * 0.55 + s1 * 0.09, p.root_z + s1 * p.sweep)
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
            p.foil,
            sub,
        )


def _engine_and_pylon(b: MeshBuilder, p: _Plan, side: float, engine_sides: int) -> None:
    """The engine under the wing, and its pylon."""
    er, half = p.er, p.half
    ex = side * half * 0.34
    ez = p.root_z + half * 0.34 * p.sweep - er * 2.2
    ey = p.yc - p.r * 0.55 + half * 0.34 * 0.09 - er * 1.25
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
        A.engine_region(p.livery),
        cap_front=A.engine_region(p.livery),
    )
    m = np.eye(4)
    m[:3, 3] = (ex, ey, ez)
    b.extend(e, m)
    b.slab(
        ((ex, ey + er * 0.9, ez - el * 0.2), (0, 0, 1), el * 0.8, (1, 0, 0), 0.25),
        ((ex, ey + er * 1.35, ez - el * 0.1), (0, 0, 1), el * 0.8, (1, 0, 0), 0.25),
        p.foil,
        A.engine_region(p.livery),
    )


def _stabiliser(b: MeshBuilder, p: _Plan, side: float, reg: Region) -> None:
    """The horizontal stabiliser on one side."""
    hs = p.span * 0.19
    o0 = (side * p.r * 0.5, p.yc + p.r * 0.5, p.hl * 0.78)
    o1 = (side * hs, p.yc + p.r * 0.5 + hs * 0.1, p.hl * 0.78 + hs * 0.6)
    b.slab(
        (o0, (0, 0, 1), p.length * 0.09, (0, 1, 0), 0.35),
        (o1, (0, 0, 1), p.length * 0.035, (0, 1, 0), 0.12),
        p.foil,
        reg,
    )


def _fin(b: MeshBuilder, p: _Plan) -> None:
    """The vertical fin."""
    fin_h = p.length * 0.2
    o0 = (0.0, p.yc + p.r * 0.6, p.hl * 0.62)
    o1 = (0.0, p.yc + p.r * 0.6 + fin_h, p.hl * 0.62 + fin_h * 0.75)
    b.slab(
        (o0, (0, 0, 1), p.length * 0.16, (1, 0, 0), 0.5),
        (o1, (0, 0, 1), p.length * 0.06, (1, 0, 0), 0.2),
        p.foil,
        A.tail_region(p.livery),
    )


def _gear(b: MeshBuilder, p: _Plan, gear_on: bool) -> None:
    """Landing gear: struts and wheels as boxes; one box per leg in the coarsest level."""
    grey = A.engine_region(p.livery)
    grey = (grey[0] + 2, grey[1] + 2, grey[0] + 10, grey[1] + 10)
    gear = {"+x": grey, "-x": grey, "+z": grey, "-z": grey, "+y": grey}
    top = p.yc - p.r * 0.8
    for gx, gz in (
        (0.0, -p.hl + 5.0),
        (2.6 if p.kind == "narrow" else 5.5, p.root_z + p.chord * 0.6),
        (-2.6 if p.kind == "narrow" else -5.5, p.root_z + p.chord * 0.6),
    ):
        if not gear_on:
            b.box((gx - 0.6, 0.0, gz - 0.6), (gx + 0.6, top, gz + 0.6), gear)
            continue
        b.box((gx - 0.15, 0.5, gz - 0.15), (gx + 0.15, top, gz + 0.15), gear)
        b.box((gx - 0.6, 0.0, gz - 0.6), (gx + 0.6, 1.1, gz + 0.6), gear)
