"""Reader of ``apt.dat`` airport layouts (the X-Plane 1000 layout, also FlightGear's).

One airport (the first, or the one named by ``icao``) is read into plain dataclasses;
geometry stays in degrees here (``build`` converts it to metres). Row codes read:

====  ==========================================================================
1     airport header (elevation ft, ICAO, name)
100   land runway: width, surface, shoulder, lights, both ends (designator,
      threshold lat/lon, displaced threshold, blast pad, markings, approach
      lights, touchdown-zone lights, REIL)
110   pavement (taxiway / apron) polygon, 111-116 nodes; rings after the first
      are holes
120   linear feature (painted lines, light strings) on 111-116 nodes
130   airport boundary on 111-116 nodes
111   node; 112 node with Bezier control point; 113/114 closing node (plain /
      Bezier); 115/116 ending node of an open chain; optional line and light codes
14    tower viewpoint;  15 start-up location;  18 beacon;  19 windsock
21    light fixture (VASI, PAPI)
====  ==========================================================================

Every other row code is skipped and counted (``Airport.skipped``: code -> count). A
file in the legacy 810/850 layout (version line 810/850, row code 10 for runways and
taxiways) is refused with :class:`AptDatError`, as is a file that ends before its
closing ``99`` line or inside a polygon (truncated), naming the file and line.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import SimPluginError

FT = 0.3048


class AptDatError(SimPluginError):
    """An apt.dat file that cannot be read (the message names the file and line)."""


@dataclass
class Node:
    lat: float
    lon: float
    bezier: tuple[float, float] | None = None  # control point (lat, lon) ahead of the node
    line: int = 0  # painted line code of the segment starting here
    light: int = 0  # light string code of the segment starting here


@dataclass
class Chain:
    nodes: list[Node]
    closed: bool


@dataclass
class RunwayEnd:
    designator: str
    lat: float
    lon: float
    displaced_m: float
    blastpad_m: float
    markings: int
    approach_lights: int
    tdz_lights: int
    reil: int


@dataclass
class Runway:
    width_m: float
    surface: int
    shoulder: int
    centre_lights: int
    edge_lights: int
    ends: tuple[RunwayEnd, RunwayEnd]


@dataclass
class Pavement:
    surface: int
    name: str
    rings: list[Chain]  # first: outer boundary, then holes


@dataclass
class LinearFeature:
    name: str
    chains: list[Chain]


@dataclass
class PointFeature:
    kind: str  # "tower", "startup", "beacon", "windsock", "papi", "vasi", ...
    lat: float
    lon: float
    heading: float = 0.0  # true degrees (start-up, PAPI)
    value: float = 0.0  # tower height (m), beacon type, windsock lit, glide slope (deg)
    name: str = ""
    code: int = 0  # light fixture type (21), beacon type (18)


@dataclass
class Airport:
    icao: str
    name: str
    elevation_m: float
    source: str
    runways: list[Runway] = field(default_factory=list)
    pavements: list[Pavement] = field(default_factory=list)
    linear: list[LinearFeature] = field(default_factory=list)
    boundaries: list[LinearFeature] = field(default_factory=list)
    points: list[PointFeature] = field(default_factory=list)
    skipped: Counter = field(default_factory=Counter)  # row code -> count

    def points_of(self, kind: str) -> list[PointFeature]:
        return [p for p in self.points if p.kind == kind]

    @property
    def reference(self) -> tuple[float, float]:
        """The reference point (lat, lon): the middle of the runway ends' bounding box
        (the 1000 layout has no datum row), else of all pavement nodes."""
        pts = [(e.lat, e.lon) for r in self.runways for e in r.ends]
        if not pts:
            pts = [(n.lat, n.lon) for p in self.pavements for c in p.rings for n in c.nodes]
        if not pts:
            pts = [(p.lat, p.lon) for p in self.points]
        if not pts:
            raise AptDatError(f"{self.source}: airport {self.icao} has no geometry")
        lats = [p[0] for p in pts]
        lons = [p[1] for p in pts]
        return (min(lats) + max(lats)) / 2, (min(lons) + max(lons)) / 2


# row codes that are part of the layout but not drawn: counted by name in the summary
IGNORED = {
    20: "taxiway sign",
    50: "ATC frequency",
    51: "ATC frequency",
    52: "ATC frequency",
    53: "ATC frequency",
    54: "ATC frequency",
    55: "ATC frequency",
    56: "ATC frequency",
    101: "water runway",
    102: "helipad",
    1000: "traffic flow",
    1001: "traffic flow",
    1002: "traffic flow",
    1003: "traffic flow",
    1004: "traffic flow",
    1100: "traffic flow",
    1101: "traffic flow",
    1110: "traffic flow",
    1200: "taxi routing",
    1201: "taxi routing",
    1202: "taxi routing",
    1204: "taxi routing",
    1300: "start-up metadata",
    1301: "start-up metadata",
    1302: "metadata",
}
NODES = {111, 112, 113, 114, 115, 116}


def _f(tok: list[str], i: int, where: str) -> float:
    try:
        return float(tok[i])
    except (IndexError, ValueError):
        raise AptDatError(f"{where}: expected a number in field {i + 1}") from None


def _i(tok: list[str], i: int, where: str, default: int | None = None) -> int:
    if i >= len(tok) and default is not None:
        return default
    try:
        return int(float(tok[i]))
    except (IndexError, ValueError):
        raise AptDatError(f"{where}: expected an integer in field {i + 1}") from None


def _latlon(lat: float, lon: float, where: str) -> None:
    if not (-90.0 <= lat <= 90.0 and -180.0 <= lon <= 180.0):
        raise AptDatError(f"{where}: coordinates out of range ({lat}, {lon})")


def _node(tok: list[str], where: str) -> Node:
    code = int(tok[0])
    lat, lon = _f(tok, 1, where), _f(tok, 2, where)
    _latlon(lat, lon, where)
    k = 3
    bez = None
    if code in (112, 114, 116):
        bez = (_f(tok, 3, where), _f(tok, 4, where))
        _latlon(*bez, where)
        k = 5
    codes = [int(float(t)) for t in tok[k : k + 2] if t.lstrip("-").replace(".", "", 1).isdigit()]
    line = light = 0
    for c in codes:  # line codes are < 100, light codes 101-108
        if c >= 100:
            light = c
        else:
            line = c
    return Node(lat, lon, bez, line, light)


def read_aptdat(path: str | Path, icao: str | None = None) -> Airport:
    """Read one airport from an apt.dat file (the first, or ``icao``)."""
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise AptDatError(f"{path}: cannot read: {exc.strerror}") from None
    text = raw.decode("latin-1")  # the version line carries a Latin-1 copyright sign
    lines = text.splitlines()
    if not lines or lines[0].strip() not in ("I", "A"):
        raise AptDatError(f"{path}: line 1: not an apt.dat file (expected 'I' or 'A')")
    if len(lines) < 2 or not lines[1].split():
        raise AptDatError(f"{path}: line 2: missing the version line")
    version = lines[1].split()[0]
    if version in ("810", "850", "715", "700"):
        raise AptDatError(
            f"{path}: line 2: legacy apt.dat {version} layout (row code 10 runways); "
            "only the 1000 layout is supported (convert with WorldEditor)"
        )
    if not version.isdigit() or int(version) < 1000:
        raise AptDatError(f"{path}: line 2: unknown apt.dat version {version!r}")

    airport: Airport | None = None
    done = False
    ended = False
    # the open record that collects nodes: (kind, object, current ring nodes)
    open_rec: tuple[str, object] | None = None
    ring: list[Node] = []
    open_line = 0

    def close_ring(closed: bool) -> None:
        nonlocal ring
        kind, obj = open_rec
        chain = Chain(ring, closed)
        if kind == "pavement":
            obj.rings.append(chain)
        else:
            obj.chains.append(chain)
        ring = []

    def finish_record(lineno: int) -> None:
        nonlocal open_rec
        if open_rec is not None and ring:
            raise AptDatError(
                f"{path}: line {lineno}: the polygon of line {open_line} is not closed "
                "(no 113/114/115/116 node)"
            )
        open_rec = None

    for lineno, line in enumerate(lines[2:], start=3):
        tok = line.split()
        if not tok:
            continue
        where = f"{path}: line {lineno}"
        try:
            code = int(tok[0])
        except ValueError:
            raise AptDatError(f"{where}: row code {tok[0]!r} is not a number") from None
        if code in NODES:
            if open_rec is None:
                if airport is not None and not done:
                    airport.skipped[code] += 1
                continue
            if done:
                continue
            ring.append(_node(tok, where))
            if code in (113, 114):
                close_ring(True)
            elif code in (115, 116):
                close_ring(False)
            continue
        finish_record(lineno)
        if code == 99:
            ended = True
            break
        if code in (1, 16, 17):  # airport, seaplane base, heliport header
            if airport is not None:
                if icao is None or airport.icao.upper() == icao.upper():
                    done = True
                    continue  # keep scanning for the 99 line
            if done:
                continue
            if len(tok) < 5:
                raise AptDatError(f"{where}: airport header needs elevation, 2 flags, ICAO")
            airport = Airport(
                icao=tok[4],
                name=" ".join(tok[5:]),
                elevation_m=_f(tok, 1, where) * FT,
                source=str(path),
            )
            continue
        if code == 10:
            raise AptDatError(
                f"{where}: row code 10 is the legacy 810/850 runway/taxiway layout; "
                "only the 1000 layout is supported"
            )
        if airport is None or done:
            continue
        if code == 100:
            if len(tok) < 26:
                raise AptDatError(f"{where}: runway row needs 26 fields, has {len(tok)}")
            ends = []
            for k in (8, 17):
                lat, lon = _f(tok, k + 1, where), _f(tok, k + 2, where)
                _latlon(lat, lon, where)
                ends.append(
                    RunwayEnd(
                        designator=tok[k],
                        lat=lat,
                        lon=lon,
                        displaced_m=_f(tok, k + 3, where),
                        blastpad_m=_f(tok, k + 4, where),
                        markings=_i(tok, k + 5, where),
                        approach_lights=_i(tok, k + 6, where),
                        tdz_lights=_i(tok, k + 7, where),
                        reil=_i(tok, k + 8, where),
                    )
                )
            width = _f(tok, 1, where)
            if not 1.0 <= width <= 300.0:
                raise AptDatError(f"{where}: runway width {width} m out of range")
            airport.runways.append(
                Runway(
                    width_m=width,
                    surface=_i(tok, 2, where),
                    shoulder=_i(tok, 3, where),
                    centre_lights=_i(tok, 5, where),
                    edge_lights=_i(tok, 6, where),
                    ends=(ends[0], ends[1]),
                )
            )
        elif code == 110:
            pav = Pavement(_i(tok, 1, where), " ".join(tok[4:]), [])
            airport.pavements.append(pav)
            open_rec, open_line = ("pavement", pav), lineno
        elif code in (120, 130):
            feat = LinearFeature(" ".join(tok[1:]) if code == 120 else " ".join(tok[1:]), [])
            (airport.linear if code == 120 else airport.boundaries).append(feat)
            open_rec, open_line = ("linear", feat), lineno
        elif code == 14:
            lat, lon = _f(tok, 1, where), _f(tok, 2, where)
            _latlon(lat, lon, where)
            airport.points.append(
                PointFeature(
                    "tower", lat, lon, value=_f(tok, 3, where) * FT, name=" ".join(tok[5:])
                )
            )
        elif code == 15:
            lat, lon = _f(tok, 1, where), _f(tok, 2, where)
            _latlon(lat, lon, where)
            airport.points.append(
                PointFeature("startup", lat, lon, heading=_f(tok, 3, where), name=" ".join(tok[4:]))
            )
        elif code == 18:
            lat, lon = _f(tok, 1, where), _f(tok, 2, where)
            _latlon(lat, lon, where)
            btype = _i(tok, 3, where, 0)
            if btype:
                airport.points.append(
                    PointFeature("beacon", lat, lon, code=btype, name=" ".join(tok[4:]))
                )
        elif code == 19:
            lat, lon = _f(tok, 1, where), _f(tok, 2, where)
            _latlon(lat, lon, where)
            airport.points.append(
                PointFeature(
                    "windsock", lat, lon, value=_i(tok, 3, where, 0), name=" ".join(tok[4:])
                )
            )
        elif code == 21:
            lat, lon = _f(tok, 1, where), _f(tok, 2, where)
            _latlon(lat, lon, where)
            ftype = _i(tok, 3, where)
            kind = {1: "vasi", 2: "papi", 3: "papi", 4: "papi", 5: "tricolor", 6: "wigwag"}.get(
                ftype, "fixture"
            )
            airport.points.append(
                PointFeature(
                    kind,
                    lat,
                    lon,
                    heading=_f(tok, 4, where),
                    value=_f(tok, 5, where),
                    name=" ".join(tok[6:]),
                    code=ftype,
                )
            )
        else:
            airport.skipped[code] += 1
    else:
        # fell off the end of the file without a 99 line
        if open_rec is not None and ring:
            raise AptDatError(
                f"{path}: line {len(lines)}: file ends inside the polygon of line {open_line} "
                "(truncated)"
            )
        if not ended:
            raise AptDatError(
                f"{path}: line {len(lines)}: file ends without the closing '99' line (truncated)"
            )
    if airport is None or (icao is not None and airport.icao.upper() != icao.upper()):
        raise AptDatError(f"{path}: no airport {icao or ''} in the file".replace("  ", " "))
    return airport


def skipped_by_kind(airport: Airport) -> dict[str, int]:
    """The skipped rows counted by what they are (``"ATC frequency": 9``, ``"row 1500": 2``)."""
    out: Counter = Counter()
    for code, n in airport.skipped.items():
        out[IGNORED.get(code, f"unknown row code {code}")] += n
    return dict(sorted(out.items()))
