"""Generic buildings for an airport imported without FlightGear scenery (no ``.stg``).

apt.dat has no buildings, only hints of where they stand; from those, and clearly
generic (no real shape is known), the importer builds:

* **a control tower** at the tower viewpoint (row 14): a round shaft, a glazed cab
  whose floor is at the viewpoint's height (the ``tower_cab`` camera stands just
  outside its glazing) and a roof. The cab glazing is self-lit at night.
* **terminal blocks** at the gates: nose-in parking puts the terminal ahead of a
  start-up location (row 15) where the pavement ends. For each location whose
  heading meets the pavement's edge within ``REACH_M``, a ``DEPTH_M`` x ``WIDTH_M``
  block stands from ``GAP_M`` beyond that edge; overlapping blocks merge; nothing is
  built on pavement (kept ``GAP_M`` off it) or within ``RUNWAY_CLEAR_M`` of a runway;
  pieces under ``MIN_AREA_M2`` are dropped. Flat-roofed prisms ``TERMINAL_HEIGHT_M``
  high.

Models are sRGB colour -> :class:`MeshBuilder` in glTF axes (+X east, +Y up, -Z
north); the terminals in scene coordinates (placed at the origin), the tower about its
foot. Their night: albedo x night ambient (the rule for a model without ``_LIT``),
the tower cab's glazing its day colour (self-lit).
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Polygon
from shapely.geometry.polygon import orient

from ..geodesy import LocalFrame
from ..scene.airport.geometry import MeshBuilder
from .aptdat import Airport
from .furniture import _UP, REGION, Parts
from .layout import Layout
from .tessellate import triangulate

CONCRETE = (176, 172, 164)
ROOF = (96, 98, 102)
GLASS = (70, 96, 110)  # the tower cab: self-lit at night
SHAFT = (196, 192, 184)
LIT = {GLASS}

REACH_M = 120.0
GAP_M = 3.0
DEPTH_M = 40.0
WIDTH_M = 60.0
RUNWAY_CLEAR_M = 150.0
MIN_AREA_M2 = 300.0
TERMINAL_HEIGHT_M = 14.0


def tower(cab_floor_m: float) -> Parts:
    """A generic control tower whose cab floor is at ``cab_floor_m`` above its foot."""
    f = max(cab_floor_m, 8.0)
    parts: Parts = {}
    for colour, stations, segs, cap in (
        (SHAFT, [(0.0, 0, 3.4, 3.4), (-(f - 1.0), 0, 2.8, 2.8), (-f, 0, 5.6, 5.6)], 16, False),
        (GLASS, [(-f, 0, 5.6, 5.6), (-(f + 3.2), 0, 6.0, 6.0)], 12, False),
        (ROOF, [(-(f + 3.2), 0, 6.4, 6.4), (-(f + 3.8), 0, 6.4, 6.4)], 12, True),
    ):
        t = MeshBuilder()
        t.tube(stations, segs, REGION, cap_front=REGION if cap else None)
        parts.setdefault(colour, MeshBuilder()).extend(t, _UP)
    return parts


def terminal_footprints(apt: Airport, frame: LocalFrame, lay: Layout) -> list[Polygon]:
    """Footprints (east/north metres) of the terminal blocks at the gates."""
    pavement = lay.pavement_poly
    if pavement is None or pavement.is_empty:
        return []
    blocks = []
    for s in apt.points_of("startup"):
        p = frame.en(s.lat, s.lon)
        hd = math.radians(s.heading)
        d = np.array([math.sin(hd), math.cos(hd)])
        ray = shapely.LineString([p, p + REACH_M * d])
        outside = ray.difference(pavement)
        if outside.is_empty or not pavement.contains(shapely.Point(p)):
            continue
        edge = min(np.linalg.norm(np.asarray(g.coords[0]) - p) for g in shapely.get_parts(outside))
        r = np.array([d[1], -d[0]])
        a = p + (edge + GAP_M) * d
        b = a + DEPTH_M * d
        h = WIDTH_M / 2
        blocks.append(Polygon([a - h * r, b - h * r, b + h * r, a + h * r]))
    if not blocks:
        return []
    keep_off = pavement.buffer(GAP_M)
    if lay.runway_polys:
        keep_off = keep_off.union(shapely.unary_union(lay.runway_polys).buffer(RUNWAY_CLEAR_M))
    area = shapely.unary_union(blocks).difference(keep_off)
    polys = [g for g in shapely.get_parts(area) if isinstance(g, Polygon)]
    return [orient(g.simplify(0.5), 1.0) for g in polys if g.area >= MIN_AREA_M2]


def terminal(footprint: Polygon | MultiPolygon, height: float, ground) -> Parts:
    """A flat-roofed prism over ``footprint`` standing on ``ground(east, north)``."""
    parts: Parts = {}
    walls = parts.setdefault(CONCRETE, MeshBuilder())
    for poly in shapely.get_parts(footprint):
        y0 = float(ground(*np.asarray(poly.centroid.coords[0])))
        for ring in (poly.exterior, *poly.interiors):  # exterior CCW, holes CW: outward
            c = np.asarray(ring.coords)
            for (e0, n0), (e1, n1) in zip(c[:-1], c[1:], strict=True):
                walls.quad(
                    (e0, y0, -n0), (e1, y0, -n1), (e1, y0 + height, -n1), (e0, y0 + height, -n0),
                    REGION,
                )  # fmt: skip
        v, t = triangulate(poly)
        if len(t):
            pos = np.stack([v[:, 0], np.full(len(v), y0 + height), -v[:, 1]], axis=1)
            up = np.tile([0.0, 1.0, 0.0], (len(v), 1))
            parts.setdefault(ROOF, MeshBuilder()).add(pos, up, np.zeros((len(v), 2)), t)
    return parts
