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


def _lines(path: Path) -> list[str]:
    """The file's lines, after checking its first line and the 1000 layout's version."""
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise AptDatError(f"{path}: cannot read: {exc.strerror}") from None
    lines = raw.decode("latin-1").splitlines()  # the version line has a Latin-1 copyright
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
    return lines


def _point(tok: list[str], where: str) -> tuple[float, float]:
    lat, lon = _f(tok, 1, where), _f(tok, 2, where)
    _latlon(lat, lon, where)
    return lat, lon


def _runway(tok: list[str], where: str) -> Runway:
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
    return Runway(
        width_m=width,
        surface=_i(tok, 2, where),
        shoulder=_i(tok, 3, where),
        centre_lights=_i(tok, 5, where),
        edge_lights=_i(tok, 6, where),
        ends=(ends[0], ends[1]),
    )


FIXTURES = {1: "vasi", 2: "papi", 3: "papi", 4: "papi", 5: "tricolor", 6: "wigwag"}


def _tower(tok, where):
    lat, lon = _point(tok, where)
    return PointFeature("tower", lat, lon, value=_f(tok, 3, where) * FT, name=" ".join(tok[5:]))


def _startup(tok, where):
    lat, lon = _point(tok, where)
    return PointFeature("startup", lat, lon, heading=_f(tok, 3, where), name=" ".join(tok[4:]))


def _beacon(tok, where):
    lat, lon = _point(tok, where)
    btype = _i(tok, 3, where, 0)  # 0: no beacon
    return PointFeature("beacon", lat, lon, code=btype, name=" ".join(tok[4:])) if btype else None


def _windsock(tok, where):
    lat, lon = _point(tok, where)
    return PointFeature("windsock", lat, lon, value=_i(tok, 3, where, 0), name=" ".join(tok[4:]))


def _fixture(tok, where):
    lat, lon = _point(tok, where)
    ftype = _i(tok, 3, where)
    return PointFeature(
        FIXTURES.get(ftype, "fixture"),
        lat,
        lon,
        heading=_f(tok, 4, where),
        value=_f(tok, 5, where),
        name=" ".join(tok[6:]),
        code=ftype,
    )


POINT_ROWS = {14: _tower, 15: _startup, 18: _beacon, 19: _windsock, 21: _fixture}


class _Reader:
    """The state of one pass over the file: the airport being read, and the open
    record (pavement, linear feature or boundary) that collects 111-116 nodes."""

    def __init__(self, path: Path, icao: str | None):
        self.path, self.icao = path, icao
        self.airport: Airport | None = None
        self.done = False  # the wanted airport is complete: skip to the 99 line
        self.open_rec: Pavement | LinearFeature | None = None
        self.open_line = 0
        self.ring: list[Node] = []

    def node(self, code: int, tok: list[str], where: str) -> None:
        if self.open_rec is None:
            if self.airport is not None and not self.done:
                self.airport.skipped[code] += 1
            return
        if self.done:
            return
        self.ring.append(_node(tok, where))
        if code in (113, 114, 115, 116):  # closing (113/114) or ending (115/116) node
            chain = Chain(self.ring, code in (113, 114))
            rec = self.open_rec
            (rec.rings if isinstance(rec, Pavement) else rec.chains).append(chain)
            self.ring = []

    def finish_record(self, lineno: int) -> None:
        if self.open_rec is not None and self.ring:
            raise AptDatError(
                f"{self.path}: line {lineno}: the polygon of line {self.open_line} is not "
                "closed (no 113/114/115/116 node)"
            )
        self.open_rec = None

    def wanted(self, airport: Airport) -> bool:
        return self.icao is None or airport.icao.upper() == self.icao.upper()

    def header(self, tok: list[str], where: str) -> None:
        if self.airport is not None and self.wanted(self.airport):
            self.done = True
        if self.done:
            return
        if len(tok) < 5:
            raise AptDatError(f"{where}: airport header needs elevation, 2 flags, ICAO")
        self.airport = Airport(
            icao=tok[4],
            name=" ".join(tok[5:]),
            elevation_m=_f(tok, 1, where) * FT,
            source=str(self.path),
        )

    def row(self, code: int, tok: list[str], where: str, lineno: int) -> None:
        """A row of the airport being read (not a node, header or 99 line)."""
        apt = self.airport
        assert apt is not None
        if code == 100:
            apt.runways.append(_runway(tok, where))
        elif code == 110:
            pav = Pavement(_i(tok, 1, where), " ".join(tok[4:]), [])
            apt.pavements.append(pav)
            self.open_rec, self.open_line = pav, lineno
        elif code in (120, 130):
            feat = LinearFeature(" ".join(tok[1:]), [])
            (apt.linear if code == 120 else apt.boundaries).append(feat)
            self.open_rec, self.open_line = feat, lineno
        elif code in POINT_ROWS:
            pf = POINT_ROWS[code](tok, where)
            if pf is not None:
                apt.points.append(pf)
        else:
            apt.skipped[code] += 1


def _code(tok: list[str], where: str) -> int:
    try:
        return int(tok[0])
    except ValueError:
        raise AptDatError(f"{where}: row code {tok[0]!r} is not a number") from None


def read_aptdat(path: str | Path, icao: str | None = None) -> Airport:
    """Read one airport from an apt.dat file (the first, or ``icao``)."""
    path = Path(path)
    lines = _lines(path)
    r = _Reader(path, icao)
    ended = False
    for lineno, line in enumerate(lines[2:], start=3):
        tok = line.split()
        if not tok:
            continue
        where = f"{path}: line {lineno}"
        code = _code(tok, where)
        if code in NODES:
            r.node(code, tok, where)
            continue
        r.finish_record(lineno)
        if code == 99:
            ended = True
            break
        if code in (1, 16, 17):  # airport, seaplane base, heliport header
            r.header(tok, where)
        elif code == 10:
            raise AptDatError(
                f"{where}: row code 10 is the legacy 810/850 runway/taxiway layout; "
                "only the 1000 layout is supported"
            )
        elif r.airport is not None and not r.done:
            r.row(code, tok, where, lineno)
    if not ended:  # fell off the end of the file without a 99 line
        if r.open_rec is not None and r.ring:
            raise AptDatError(
                f"{path}: line {len(lines)}: file ends inside the polygon of line "
                f"{r.open_line} (truncated)"
            )
        raise AptDatError(
            f"{path}: line {len(lines)}: file ends without the closing '99' line (truncated)"
        )
    if r.airport is None or not r.wanted(r.airport):
        raise AptDatError(f"{path}: no airport {icao or ''} in the file".replace("  ", " "))
    return r.airport


def skipped_by_kind(airport: Airport) -> dict[str, int]:
    """The skipped rows counted by what they are (``"ATC frequency": 9``, ``"row 1500": 2``)."""
    out: Counter = Counter()
    for code, n in airport.skipped.items():
        out[IGNORED.get(code, f"unknown row code {code}")] += n
    return dict(sorted(out.items()))
