"""The ground of an apt.dat airport in metres: surfaces, painted markings and lights.

Everything is in the local frame's east/north metres (``geodesy.LocalFrame``). The
ground is a planar partition (no two surfaces overlap, so nothing fights for depth):
markings are cut out of the pavement they are painted on, runways out of the taxiways
and aprons, all of them out of the grass. Polygon booleans with shapely, triangulation
with shapely (GEOS constrained Delaunay, `tessellate.py`).

Markings (ICAO Annex 14 proportions): by the runway's markings code, 1 visual
(designator, centre line), 2 non-precision (+ threshold bars, side stripes), 3 precision
(+ touchdown zone and aiming point; 4/5 as 2/3). Painted lines from the 110/120 node
line codes; light strings from their light codes and from the runway row.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, field

import numpy as np
import shapely
from shapely.geometry import LineString, MultiPolygon, Polygon, box
from shapely.geometry.base import BaseGeometry
from shapely.ops import substring, unary_union

from ..geodesy import LocalFrame
from ..scene.airport.paint import _GLYPHS
from .approach import NAMES as APPROACH_NAMES
from .approach import approach_points
from .aptdat import Airport, Chain
from .furniture import BEACON_LIGHT_M, WINDSOCK_LIGHT_M

WHITE = (1.0, 0.93, 0.75)
GREEN = (0.2, 1.0, 0.45)
BLUE = (0.25, 0.4, 1.0)
RED = (1.0, 0.12, 0.08)
AMBER = (1.0, 0.6, 0.1)

# light codes of 111-116 nodes: kind, colour, spacing (m)
LIGHT_CODES = {
    101: ("taxiway_centre", GREEN, 15.0),
    102: ("taxiway_edge", BLUE, 30.0),
    103: ("hold_short", AMBER, 3.0),
    104: ("runway_guard", AMBER, 6.0),
    105: ("ils_critical", AMBER, 15.0),
    106: ("taxiway_edge", RED, 30.0),
    107: ("taxiway_centre", GREEN, 15.0),
    108: ("ils_critical", AMBER, 15.0),
}
DECAL_HEIGHT = 0.05  # m: painted taxi lines lie on the pavement as decals
LINE_MIN_WIDTH = 0.3  # m: painted lines are 0.15 m; drawn no thinner than this
# m: Bezier edges stay this close to the true curve (a segment count by curvature; the
# former 5 m steps, 2 to 16 per curve, were up to 0.77 m off at LOWW, with 10 % more points)
CURVE_TOLERANCE = 0.2
LINE_TOLERANCE = 0.1  # m: painted lines (and each dash) simplified to this
MAX_SEGMENTS = 48  # per Bezier segment
DASH = 3.0  # m: painted dash (and gap) length


@dataclass
class Light:
    kind: str
    x: float  # east (m)
    y: float  # north (m)
    h: float  # height above the ground (m)
    colour: tuple[float, float, float]
    code: int = 0  # the beacon's row 18 type


@dataclass
class Layout:
    """Disjoint ground surfaces (shapely, east/north metres) and the lights."""

    surfaces: dict[str, object]  # class -> (Multi)Polygon
    decals: dict[str, list]  # class -> polygons drawn DECAL_HEIGHT above the ground
    lights: list[Light]
    extent: tuple[float, float, float, float]  # e0, n0, e1, n1
    counts: Counter = field(default_factory=Counter)
    runway_polys: list[Polygon] = field(default_factory=list)
    pavement_poly: BaseGeometry | None = None


# -- chains and Bezier curves


def _bezier(p0, c0, c1, p1, n):
    t = np.linspace(0.0, 1.0, n + 1)[:-1, None]
    if c0 is not None and c1 is not None:
        return (1 - t) ** 3 * p0 + 3 * (1 - t) ** 2 * t * c0 + 3 * (1 - t) * t**2 * c1 + t**3 * p1
    c = c0 if c0 is not None else c1
    if c is not None:
        return (1 - t) ** 2 * p0 + 2 * (1 - t) * t * c + t**2 * p1
    return (1 - t) * p0 + t * p1


def _bezier_segments(p0, c0, c1, p1) -> int:
    """Segments that keep a Bezier curve within ``CURVE_TOLERANCE`` of its chords: a
    curve of degree d whose control points' second differences reach M departs from
    an n-segment chord polygon by at most d (d - 1) M / (8 n^2)."""
    if c0 is None and c1 is None:
        return 1
    if c0 is not None and c1 is not None:
        m = float(max(np.linalg.norm(p0 - 2 * c0 + c1), np.linalg.norm(c0 - 2 * c1 + p1)))
        k = 6.0
    else:
        c = c0 if c0 is not None else c1
        m = float(np.linalg.norm(p0 - 2 * c + p1))
        k = 2.0
    return int(np.clip(math.ceil(math.sqrt(k * m / (8.0 * CURVE_TOLERANCE))), 1, MAX_SEGMENTS))


def chain_points(chain: Chain, frame: LocalFrame):
    """Tessellated chain: (M, 2) points and the (line, light) codes of the segment
    starting at each point. Bezier segments: the control point of a node is ahead of
    it; the control point behind it is its mirror image."""
    nodes = chain.nodes
    p = frame.en([n.lat for n in nodes], [n.lon for n in nodes])
    cps = [None if n.bezier is None else frame.en(*n.bezier) for n in nodes]
    m = len(nodes)
    segs = m if chain.closed else m - 1
    pts, codes = [], []
    for i in range(segs):
        j = (i + 1) % m
        c0 = cps[i]
        c1 = None if cps[j] is None else 2 * p[j] - cps[j]
        n = _bezier_segments(p[i], c0, c1, p[j])
        seg = _bezier(p[i], c0, c1, p[j], n)
        pts.append(seg)
        codes.extend([(nodes[i].line, nodes[i].light)] * len(seg))
    if not chain.closed:
        pts.append(p[-1:])
        codes.append((0, 0))
    return np.concatenate(pts), codes


def _ring(chain: Chain, frame: LocalFrame) -> np.ndarray:
    return chain_points(chain, frame)[0]


def _valid(geom):
    if geom.is_empty:
        return geom
    if not geom.is_valid:
        geom = shapely.make_valid(geom)
    polys = [g for g in getattr(geom, "geoms", [geom]) if isinstance(g, Polygon | MultiPolygon)]
    return unary_union(polys) if polys else Polygon()


def _spaced(pts: np.ndarray, spacing: float, offset: float = 0.0) -> np.ndarray:
    """Points every ``spacing`` metres along a polyline."""
    if len(pts) < 2:
        return pts[:0]
    d = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(d)])
    if s[-1] <= 0:
        return pts[:0]
    at = np.arange(offset, s[-1] + 1e-6, spacing)
    return np.stack([np.interp(at, s, pts[:, 0]), np.interp(at, s, pts[:, 1])], axis=1)


# -- runways


class _Rwy:
    """A runway end's own frame: s along the runway from this end, t to the right."""

    def __init__(self, a: np.ndarray, b: np.ndarray, width: float):
        self.a = a
        d = b - a
        self.length = float(np.linalg.norm(d))
        self.d = d / self.length
        self.r = np.array([self.d[1], -self.d[0]])  # right of the direction of travel
        self.w = width

    def pt(self, s, t) -> np.ndarray:
        return self.a + s * self.d + t * self.r

    def rect(self, s0, s1, t0, t1) -> Polygon:
        return Polygon([self.pt(s0, t0), self.pt(s1, t0), self.pt(s1, t1), self.pt(s0, t1)])


def _glyph_boxes(rw: _Rwy, text: str, s0: float, height: float, width: float) -> list[Polygon]:
    """Block glyphs of ``text`` on the runway, readable from the approach: the first
    character on the pilot's left, the glyph's top row farthest from the threshold."""
    cw, ch = width / 5.0, height / 7.0
    gap = width * 0.5
    total = len(text) * width + (len(text) - 1) * gap
    out = []
    for i, c in enumerate(text):
        rows = _GLYPHS.get(c.upper())
        if rows is None:
            continue
        t_left = -total / 2 + i * (width + gap)
        for r, row in enumerate(rows.split()):
            for k, bit in enumerate(row):
                if bit == "1":
                    s_hi = s0 + height - r * ch
                    out.append(rw.rect(s_hi - ch, s_hi, t_left + k * cw, t_left + (k + 1) * cw))
    return out


def runway_markings(rw: _Rwy, end, half: float) -> list[Polygon]:
    """White markings of one runway end, up to ``half`` metres from it."""
    code = end.markings
    if code <= 0:
        return []
    w = rw.w
    s0 = end.displaced_m
    out: list[Polygon] = []
    s = s0 + 6.0
    if code >= 2:  # threshold bars: 1.8 m wide, 30 m long, a 3.6 m gap on the centre line
        n_side = max(2, min(8, int((w / 2 - 2.5) / 3.6)))
        for k in range(n_side):
            t = 1.8 + 0.9 + k * 3.6
            for sign in (-1, 1):
                out.append(rw.rect(s, s + 30.0, sign * t - 0.9, sign * t + 0.9))
        s += 30.0 + 12.0
        # side stripes along both edges
        out.append(rw.rect(s0, half, -w / 2 + 0.5, -w / 2 + 1.4))
        out.append(rw.rect(s0, half, w / 2 - 1.4, w / 2 - 0.5))
    des = end.designator.strip()
    num = "".join(c for c in des if c.isdigit())
    letter = "".join(c for c in des if c.isalpha())
    if letter:
        out += _glyph_boxes(rw, letter, s, 9.0, 3.0)
        s += 9.0 + 3.0
    if num:
        out += _glyph_boxes(rw, num, s, 9.0, 3.0)
        s += 9.0 + 12.0
    # centre line: 30 m dashes, 20 m gaps, 0.9 m wide (0.45 m on a visual runway)
    cw = 0.9 if code >= 3 else 0.45
    while s + 30.0 <= half:
        out.append(rw.rect(s, s + 30.0, -cw / 2, cw / 2))
        s += 50.0
    if code in (3, 5) and half > 900:  # touchdown zone and aiming point
        aim = s0 + (400.0 if rw.length >= 2400 else 300.0)
        for sign in (-1, 1):
            out.append(rw.rect(aim, aim + 45.0, sign * 9.0, sign * 19.0))
        for at, n in ((150, 3), (300, 3), (450, 2), (600, 2), (750, 1), (900, 1)):
            ss = s0 + at
            if abs(ss - aim) < 60:
                continue
            for k in range(n):
                t = 9.0 + k * 3.3
                for sign in (-1, 1):
                    out.append(rw.rect(ss, ss + 22.5, sign * t, sign * (t + 1.8)))
    return out


def _approach_lights(rw: _Rwy, end, lights: list[Light], counts: Counter) -> None:
    """The approach lighting system of a runway end, by its code (``approach``)."""
    pts = approach_points(end.approach_lights, rw.w)
    if pts is None:
        counts[f"approach light code {end.approach_lights} (unknown)"] += 1
        return
    if pts:
        counts[f"approach lights {APPROACH_NAMES[end.approach_lights]}"] += 1
    for s, t, colour in pts:
        e, n = rw.pt(end.displaced_m - s, t)
        lights.append(Light("approach", e, n, 1.0, colour))


def runway_lights(rw: _Rwy, end, rwy, lights: list[Light], counts: Counter) -> None:
    """Lights of one runway end (its half of the edge and centre lights)."""
    w, half = rw.w, rw.length / 2
    if rwy.edge_lights:
        for s in np.arange(0.0, half, 60.0):
            for sign in (-1, 1):
                e, n = rw.pt(s, sign * (w / 2 + 0.6))
                lights.append(Light("runway_edge", e, n, 0.3, WHITE))
    if rwy.centre_lights:
        for s in np.arange(7.5, half, 15.0):
            colour = RED if s < 300 else (RED if (s < 900 and int(s / 15) % 2) else WHITE)
            e, n = rw.pt(s, 0.0)
            lights.append(Light("runway_centre", e, n, 0.05, colour))
    s0 = end.displaced_m
    for t in np.arange(-w / 2, w / 2 + 0.1, 3.0):  # threshold (green) and end (red) bars
        e, n = rw.pt(s0, t)
        lights.append(Light("threshold", e, n, 0.3, GREEN))
        e, n = rw.pt(0.0, t)
        lights.append(Light("runway_end", e, n, 0.3, RED))
    _approach_lights(rw, end, lights, counts)
    if end.tdz_lights:
        for s in np.arange(s0 + 60.0, s0 + 900.0, 30.0):
            for sign in (-1, 1):
                for t in (9.0, 10.5, 12.0):
                    e, n = rw.pt(s, sign * t)
                    lights.append(Light("tdz", e, n, 0.05, WHITE))
    if end.reil:
        for sign in (-1, 1):
            e, n = rw.pt(s0, sign * (w / 2 + 10.0))
            lights.append(Light("reil", e, n, 0.5, WHITE))


# -- painted lines


def _line_style(code: int):
    """(colour class, [(offset m, dashed)]) of a painted line code (None: not painted)."""
    if code <= 0:
        return None
    colour = "white" if 20 <= code <= 22 else "yellow"
    base = code - 50 if code > 50 else code
    w = LINE_MIN_WIDTH
    if base in (3,):  # double solid (taxiway edge)
        return colour, [(-w, False), (w, False)], w
    if base in (4,):  # runway hold position: two solid, two dashed
        return colour, [(-3 * w, False), (-w, False), (w, True), (3 * w, True)], w
    if base in (5, 6):  # other / ILS hold
        return colour, [(-w, False), (w, False)], w
    if base in (2, 8, 9) or code == 22:
        return colour, [(0.0, True)], w
    return colour, [(0.0, False)], w


def _paint_line(pts: np.ndarray, style) -> list:
    colour, strokes, w = style
    ls = LineString(pts).simplify(LINE_TOLERANCE)
    out = []
    for off, dashed in strokes:
        line = ls if off == 0 else ls.offset_curve(off)
        if line.is_empty:
            continue
        if dashed:
            # each dash one quad where it is straight enough: a 3 m dash on a curve of
            # radius r departs from its chord by 9 / (8 r) m (under 0.1 m for r > 11 m)
            L = line.length
            parts = [
                substring(line, a, min(a + DASH, L)).simplify(LINE_TOLERANCE)
                for a in np.arange(0.0, L, 2 * DASH)
            ]
        else:
            parts = [line]
        out += list(
            shapely.buffer(
                np.array(parts, dtype=object), w / 2, cap_style="flat", join_style="mitre"
            )
        )
    return out


def _runways(apt: Airport, frame: LocalFrame, lights: list[Light], counts: Counter):
    """Runway rectangles, shoulders and blast pads, white markings; their lights."""
    runways, shoulders, white = [], [], []
    for r in apt.runways:
        a = frame.en(r.ends[0].lat, r.ends[0].lon)
        b = frame.en(r.ends[1].lat, r.ends[1].lon)
        fwd, back = _Rwy(a, b, r.width_m), _Rwy(b, a, r.width_m)
        runways.append(fwd.rect(0.0, fwd.length, -r.width_m / 2, r.width_m / 2))
        sw = 7.5 if r.shoulder else 0.0
        pad0, pad1 = r.ends[0].blastpad_m, r.ends[1].blastpad_m
        if sw or pad0 or pad1:
            shoulders.append(
                fwd.rect(-pad0, fwd.length + pad1, -r.width_m / 2 - sw, r.width_m / 2 + sw)
            )
        for rw, end in ((fwd, r.ends[0]), (back, r.ends[1])):
            white += runway_markings(rw, end, rw.length / 2)
            runway_lights(rw, end, r, lights, counts)
    return runways, shoulders, white


def _pavements(apt: Airport, frame: LocalFrame, counts: Counter):
    """The pavement polygons (with their holes): (asphalt, concrete) lists."""
    asphalt: list[BaseGeometry] = []
    concrete: list[BaseGeometry] = []
    for p in apt.pavements:
        if not p.rings:
            continue
        outer = _ring(p.rings[0], frame)
        if len(outer) < 3:
            counts["degenerate pavement"] += 1
            continue
        holes = [_ring(c, frame) for c in p.rings[1:] if len(c.nodes) >= 3]
        (concrete if p.surface == 2 else asphalt).append(_valid(Polygon(outer, holes)))
        counts["pavement polygons"] += 1
    return asphalt, concrete


def _lines_and_strings(apt, frame, lights: list[Light], counts: Counter):
    """Painted lines (white, yellow polygons) and light strings of the 110/120 chains,
    from the line and light codes of their nodes (runs of equal codes)."""
    white: list[BaseGeometry] = []
    yellow: list[BaseGeometry] = []
    chains = [c for p in apt.pavements for c in p.rings] + [c for f in apt.linear for c in f.chains]
    for c in chains:
        pts, codes = chain_points(c, frame)
        k = 0
        while k < len(pts) - 1:
            j = k
            while j + 1 < len(pts) - 1 and codes[j + 1] == codes[k]:
                j += 1
            run = pts[k : j + 2]
            line, light = codes[k]
            style = _line_style(line)
            if style is not None and len(run) >= 2:
                (white if style[0] == "white" else yellow).extend(_paint_line(run, style))
                counts[f"painted line code {line}"] += 1
            if light in LIGHT_CODES:
                kind, colour, spacing = LIGHT_CODES[light]
                for e, n in _spaced(run, spacing):
                    lights.append(Light(kind, float(e), float(n), 0.1, colour))
            elif light:
                counts[f"light code {light} (unknown)"] += 1
            k = j + 1
    return white, yellow


def _point_lights(apt: Airport, frame: LocalFrame, lights: list[Light]) -> None:
    """PAPI and VASI units, the beacon, lit windsocks."""
    for pf in apt.points:
        e, n = (float(v) for v in frame.en(pf.lat, pf.lon))
        if pf.kind == "papi":
            hd = math.radians(pf.heading)
            right = np.array([math.cos(hd), -math.sin(hd)])
            for k in range(4):
                q = np.array([e, n]) + (k - 1.5) * 9.0 * right
                lights.append(Light("papi", float(q[0]), float(q[1]), 1.0, WHITE))
        elif pf.kind == "vasi":
            for k in range(2):
                lights.append(Light("vasi", e + k * 2.0, n, 1.0, WHITE))
        elif pf.kind == "beacon":
            lights.append(Light("beacon", e, n, BEACON_LIGHT_M, (0.6, 1.0, 0.6), pf.code))
        elif pf.kind == "windsock" and pf.value:
            lights.append(Light("windsock", e, n, WINDSOCK_LIGHT_M, WHITE))


def _union(polys) -> BaseGeometry:
    return unary_union(polys) if polys else Polygon()


def build_layout(apt: Airport, frame: LocalFrame, extra_points=(), margin: float = 600.0) -> Layout:
    """The airport's ground as a planar partition, its decals and its lights."""
    counts: Counter = Counter()
    lights: list[Light] = []
    runways, shoulders, white = _runways(apt, frame, lights, counts)
    pav_asphalt, pav_concrete = _pavements(apt, frame, counts)
    line_white, yellow = _lines_and_strings(apt, frame, lights, counts)
    _point_lights(apt, frame, lights)
    runway_u, pav_a, pav_c = _union(runways), _union(pav_asphalt), _union(pav_concrete)
    paint, shoulder_u = _union(white), _union(shoulders)
    # the partition: paint, runway, concrete, asphalt, shoulder, grass
    surfaces = {"paint_white": paint, "runway": runway_u.difference(paint)}
    used = runway_u.union(paint)
    for name, geom in (("concrete", pav_c), ("asphalt", pav_a), ("shoulder", shoulder_u)):
        surfaces[name] = geom.difference(used)
        used = used.union(geom)
    allg = [used] + [shapely.Point(p).buffer(1) for p in extra_points]
    e0, n0, e1, n1 = unary_union(allg).bounds
    cx, cy = (e0 + e1) / 2, (n0 + n1) / 2
    half = max(e1 - e0, n1 - n0) / 2 + margin
    extent = (cx - half, cy - half, cx + half, cy + half)
    surfaces["grass"] = box(*extent).difference(used)
    decals = {"paint_yellow": yellow, "paint_white": line_white}
    lay = Layout(surfaces, decals, lights, extent, counts)
    lay.runway_polys = runways
    lay.pavement_poly = pav_a.union(pav_c)
    return lay
