"""Reader of AC3D ``.ac`` models (the format of FlightGear's scenery objects).

Reads ``MATERIAL`` rows and the object tree: ``OBJECT world|poly|group|light``, ``name``
(Latin-1, quoted), ``data``, ``texture``, ``texrep``, ``texoff``, ``rot`` (3 x 3, row
major), ``loc``, ``crease``, ``url``, ``numvert``, ``numsurf`` with ``SURF`` flags,
``mat``, ``refs``, and ``kids``. A child's vertices are in its own frame: the world
position is ``parent(rot @ v + loc)``.

SURF flags: the low nibble is the type (0 polygon, 1 closed line, 2 line); 0x10 smooth
shading (vertex normals averaged over the faces at a vertex, split at the ``crease``
angle), 0x20 double-sided. Polygons with more than four corners are triangulated with
``mapbox_earcut`` in their own plane; lines are not drawn (counted).

Every malformed input raises :class:`AcError` naming the file and line.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import SimPluginError


class AcError(SimPluginError):
    """A malformed AC3D file (the message names the file and line)."""


@dataclass
class AcMaterial:
    name: str
    rgb: tuple[float, float, float]
    emis: tuple[float, float, float] = (0.0, 0.0, 0.0)
    shi: float = 0.0
    trans: float = 0.0


@dataclass
class AcObject:
    kind: str
    name: str = ""
    loc: np.ndarray = field(default_factory=lambda: np.zeros(3))
    rot: np.ndarray = field(default_factory=lambda: np.eye(3))
    texture: str | None = None
    texrep: tuple[float, float] = (1.0, 1.0)
    texoff: tuple[float, float] = (0.0, 0.0)
    crease: float = 61.0  # AC3D's default crease angle (degrees)
    verts: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    # surfaces: (flags, material, [(vertex, u, v), ...])
    surfaces: list[tuple[int, int, list[tuple[int, float, float]]]] = field(default_factory=list)
    kids: list[AcObject] = field(default_factory=list)


@dataclass
class AcModel:
    path: Path
    materials: list[AcMaterial]
    root: AcObject
    counts: Counter = field(default_factory=Counter)  # lines skipped, degenerate faces ...


class _Lines:
    def __init__(self, path: Path):
        self.path = path
        try:
            self.lines = path.read_bytes().decode("latin-1").splitlines()
        except OSError as exc:
            raise AcError(f"{path}: cannot read: {exc.strerror}") from None
        self.i = 0

    def err(self, msg: str, line: int | None = None) -> AcError:
        return AcError(f"{self.path}: line {line or self.i}: {msg}")

    def next(self) -> list[str] | None:
        while self.i < len(self.lines):
            raw = self.lines[self.i]
            self.i += 1
            if raw.strip():
                return _split(raw)
        return None

    def need(self, what: str) -> list[str]:
        tok = self.next()
        if tok is None:
            raise self.err(f"file ends early (expected {what})", len(self.lines))
        return tok

    def rows(self, n: int, what: str) -> list[list[str]]:
        """The next ``n`` non-blank lines, split. Fast path: when none of the next ``n``
        lines is blank or quoted, they are split in one go (vertex and reference blocks
        are); else line by line. ``self.i`` is then past the block's last line."""
        chunk = self.lines[self.i : self.i + n]
        out = [c.split() for c in chunk]
        if len(out) == n and all(out) and not any('"' in c for c in chunk):
            self.i += n
            return out
        return [self.need(what) for _ in range(n)]


def _three(tok: list[str], at: int) -> tuple[float, float, float]:
    """The three numbers after ``tok[at]`` (a MATERIAL row's ``rgb``, ``emis``)."""
    return float(tok[at + 1]), float(tok[at + 2]), float(tok[at + 3])


def _split(raw: str) -> list[str]:
    """Whitespace tokens; a double-quoted string (a name, a texture path) is one token."""
    if '"' not in raw:
        return raw.split()
    out: list[str] = []
    cur: list[str] = []
    q = False
    for ch in raw.strip():
        if ch == '"':
            q = not q
            if not q:
                out.append("".join(cur))
                cur = []
            continue
        if ch.isspace() and not q:
            if cur:
                out.append("".join(cur))
                cur = []
            continue
        cur.append(ch)
    if cur:
        out.append("".join(cur))
    return out


def _nums(r: _Lines, tok: list[str], n: int, start: int = 1) -> list[float]:
    try:
        vals = [float(t) for t in tok[start : start + n]]
    except ValueError:
        raise r.err(f"expected {n} numbers after {tok[0]!r}") from None
    if len(vals) != n or not all(math.isfinite(v) for v in vals):
        raise r.err(f"expected {n} finite numbers after {tok[0]!r}")
    return vals


def _int(r: _Lines, tok: list[str], k: int = 1) -> int:
    try:
        return int(tok[k], 0) if tok[k].lower().startswith("0x") else int(tok[k])
    except (IndexError, ValueError):
        raise r.err(f"expected an integer after {tok[0]!r}") from None


def read_ac(path: str | Path) -> AcModel:
    """Parse an AC3D file into its materials and object tree."""
    path = Path(path)
    r = _Lines(path)
    head = r.next()
    if not head or not head[0].startswith("AC3D"):
        raise r.err("not an AC3D file (expected the 'AC3Db' header)", 1)
    materials: list[AcMaterial] = []
    counts: Counter = Counter()
    tok = r.need("MATERIAL or OBJECT")
    while tok[0] == "MATERIAL":
        try:
            k = {t: i for i, t in enumerate(tok)}
            rgb = _three(tok, k["rgb"])
            emis = _three(tok, k["emis"]) if "emis" in k else (0.0, 0.0, 0.0)
            shi = float(tok[k["shi"] + 1]) if "shi" in k else 0.0
            trans = float(tok[k["trans"] + 1]) if "trans" in k else 0.0
        except (KeyError, IndexError, ValueError):
            raise r.err("malformed MATERIAL row") from None
        materials.append(AcMaterial(tok[1] if len(tok) > 1 else "", rgb, emis, shi, trans))
        tok = r.need("MATERIAL or OBJECT")
    if tok[0] != "OBJECT":
        raise r.err(f"expected OBJECT, found {tok[0]!r}")
    root = _object(r, tok, materials, counts)
    return AcModel(path, materials, root, counts)


# object properties: token -> how it sets the object
_PROPERTIES = {
    "texrep": lambda r, o, tok: setattr(o, "texrep", tuple(_nums(r, tok, 2))),
    "texoff": lambda r, o, tok: setattr(o, "texoff", tuple(_nums(r, tok, 2))),
    "rot": lambda r, o, tok: setattr(o, "rot", np.array(_nums(r, tok, 9)).reshape(3, 3)),
    "loc": lambda r, o, tok: setattr(o, "loc", np.array(_nums(r, tok, 3))),
    "crease": lambda r, o, tok: setattr(o, "crease", _nums(r, tok, 1)[0]),
    "name": lambda r, o, tok: setattr(o, "name", tok[1] if len(tok) > 1 else ""),
    "texture": lambda r, o, tok: setattr(o, "texture", tok[1] if len(tok) > 1 else None),
}
_IGNORED = ("url", "subdiv", "hidden", "locked", "folded")


def _verts(r: _Lines, tok: list[str]) -> np.ndarray:
    n = _int(r, tok)
    if n < 0:
        raise r.err("negative numvert")
    rows = r.rows(n, "a vertex")
    try:
        verts = np.array(rows, np.float64).reshape(n, 3)
        if np.isfinite(verts).all():
            return verts
    except ValueError:
        pass
    end = r.i  # a bad row: find it, for its line number
    for k, vt in enumerate(rows):
        try:
            ok = len(vt) == 3 and all(math.isfinite(float(t)) for t in vt)
        except ValueError:
            ok = False
        if not ok:
            raise r.err("expected 3 finite numbers (a vertex)", _line_of(r, end, n - k))
    raise r.err("bad vertex block")


def _object(r: _Lines, tok: list[str], materials, counts) -> AcObject:
    if len(tok) < 2:
        raise r.err("OBJECT without a type")
    obj = AcObject(kind=tok[1].lower())
    while True:
        tok = r.need("kids")
        key = tok[0]
        if key in _PROPERTIES:
            _PROPERTIES[key](r, obj, tok)
        elif key == "data":
            n = _int(r, tok)
            r.i += max(1, math.ceil(n / 80)) if n else 0  # the data string's line(s)
        elif key in _IGNORED:
            pass
        elif key == "numvert":
            obj.verts = _verts(r, tok)
        elif key == "numsurf":
            for _ in range(_int(r, tok)):
                obj.surfaces.append(_surface(r, len(obj.verts), len(materials), counts))
        elif key == "kids":
            for _ in range(_int(r, tok)):
                kt = r.need("OBJECT")
                if kt[0] != "OBJECT":
                    raise r.err(f"expected OBJECT (kid), found {kt[0]!r}")
                obj.kids.append(_object(r, kt, materials, counts))
            return obj
        else:
            raise r.err(f"unknown AC3D token {key!r}")


def _surface(r: _Lines, nverts: int, nmats: int, counts) -> tuple:
    tok = r.need("SURF")
    if tok[0] != "SURF":
        raise r.err(f"expected SURF, found {tok[0]!r}")
    try:
        flags = int(tok[1], 16)
    except (IndexError, ValueError):
        raise r.err("SURF flags are not hexadecimal") from None
    mat = 0
    tok = r.need("refs")
    if tok[0] == "mat":
        mat = _int(r, tok)
        if not 0 <= mat < max(nmats, 1):
            raise r.err(f"material {mat} out of range ({nmats} materials)")
        tok = r.need("refs")
    if tok[0] != "refs":
        raise r.err(f"expected refs, found {tok[0]!r}")
    n = _int(r, tok)
    rows = r.rows(n, "a surface reference")
    end = r.i
    refs = []
    for k, rt in enumerate(rows):
        if len(rt) < 3:
            raise r.err("a surface reference needs vertex index, u, v", _line_of(r, end, n - k))
        try:
            vi = int(rt[0])
            u, v = float(rt[1]), float(rt[2])
        except ValueError:
            raise r.err("bad surface reference", _line_of(r, end, n - k)) from None
        if not 0 <= vi < nverts:
            raise r.err(
                f"vertex index {vi} out of range ({nverts} vertices)", _line_of(r, end, n - k)
            )
        refs.append((vi, u, v))
    return flags, mat, refs


def _line_of(r: _Lines, end: int, back: int) -> int:
    """The 1-based number of the non-blank line ``back`` lines before line index ``end``."""
    i = end
    while back > 0 and i > 0:
        i -= 1
        if r.lines[i].strip():
            back -= 1
    return i + 1


# -- geometry


def iter_objects(obj: AcObject, matrix: np.ndarray | None = None, path: tuple[str, ...] = ()):
    """Depth first: (object, 4x4 object -> model matrix, names from the root)."""
    m = np.eye(4) if matrix is None else matrix
    local = np.eye(4)
    local[:3, :3] = obj.rot
    local[:3, 3] = obj.loc
    m = m @ local
    path = path + (obj.name,)
    yield obj, m, path
    for k in obj.kids:
        yield from iter_objects(k, m, path)


@dataclass
class Triangles:
    """Triangle soup of one object in the model frame (AC3D axes, metres)."""

    positions: np.ndarray  # (3T, 3)
    normals: np.ndarray  # (3T, 3)
    texcoords: np.ndarray  # (3T, 2) AC3D/OpenGL convention: v = 0 at the image bottom
    materials: np.ndarray  # (T,) AC material index per triangle


def _poly_tris(pts: np.ndarray) -> list[tuple[int, int, int]]:
    n = len(pts)
    if n == 3:
        return [(0, 1, 2)]
    if n == 4:
        return [(0, 1, 2), (0, 2, 3)]
    import mapbox_earcut

    # project onto the polygon's plane (Newell normal)
    nrm = np.zeros(3)
    for i in range(n):
        a, b = pts[i], pts[(i + 1) % n]
        nrm += np.array(
            [
                (a[1] - b[1]) * (a[2] + b[2]),
                (a[2] - b[2]) * (a[0] + b[0]),
                (a[0] - b[0]) * (a[1] + b[1]),
            ]
        )
    ax = int(np.argmax(np.abs(nrm)))
    keep = [k for k in range(3) if k != ax]
    p2 = pts[:, keep].astype(np.float64)
    idx = mapbox_earcut.triangulate_float64(p2, np.array([n], np.uint32)).reshape(-1, 3)
    if len(idx) == 0:
        return [(0, k, k + 1) for k in range(1, n - 1)]
    # earcut's winding follows the 2D projection; restore the polygon's own order
    out = []
    for a, b, c in idx:
        tri = (int(a), int(b), int(c))
        tn = np.cross(pts[tri[1]] - pts[tri[0]], pts[tri[2]] - pts[tri[0]])
        if np.dot(tn, nrm) < 0:
            tri = (tri[0], tri[2], tri[1])
        out.append(tri)
    return out


def triangles(obj: AcObject, matrix: np.ndarray, counts: Counter) -> Triangles | None:
    """The object's polygons as triangles in the model frame (``matrix``: object -> model)."""
    if obj.kind != "poly" or not obj.surfaces or len(obj.verts) == 0:
        return None
    v = obj.verts @ matrix[:3, :3].T + matrix[:3, 3]
    ru, rv = obj.texrep
    ou, ov = obj.texoff
    # corners of every triangle: vertex index, u, v; then per triangle: material,
    # smooth flag, double-sided flag (all gathered in Python lists, computed in numpy)
    cv: list[int] = []
    cu: list[float] = []
    cw: list[float] = []
    tmat: list[int] = []
    tsmooth: list[bool] = []
    tdouble: list[bool] = []
    for flags, mat, refs in obj.surfaces:
        if flags & 0xF:
            counts["line surfaces (not drawn)"] += 1
            continue
        n = len(refs)
        if n < 3:
            counts["degenerate surfaces"] += 1
            continue
        order: Sequence[int]
        if n <= 4:
            order = (0, 1, 2) if n == 3 else (0, 1, 2, 0, 2, 3)
        else:
            order = [k for tri in _poly_tris(v[[r[0] for r in refs]]) for k in tri]
        for k in order:
            r = refs[k]
            cv.append(r[0])
            cu.append(r[1])
            cw.append(r[2])
        nt = len(order) // 3
        tmat += [mat] * nt
        tsmooth += [bool(flags & 0x10)] * nt
        tdouble += [bool(flags & 0x20)] * nt
    if not cv:
        return None
    vi = np.asarray(cv, np.int64).reshape(-1, 3)
    uv = np.stack([np.asarray(cu) * ru + ou, np.asarray(cw) * rv + ov], axis=1).reshape(-1, 3, 2)
    p = v[vi]
    fn = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    ln = np.linalg.norm(fn, axis=1)
    ok = ln > 1e-12
    counts["degenerate triangles"] += int((~ok).sum())
    vi, uv, p, fn, ln = vi[ok], uv[ok], p[ok], fn[ok], ln[ok]
    fn = fn / ln[:, None]
    mats = np.asarray(tmat)[ok]
    smooth = np.asarray(tsmooth)[ok]
    double = np.asarray(tdouble)[ok]
    normals = np.repeat(fn[:, None, :], 3, axis=1)
    # smooth shading: average the face normals at each vertex, kept where the face is
    # within the crease angle of that average (else the corner keeps its face normal)
    if smooth.any():
        acc = np.zeros((len(obj.verts), 3))
        np.add.at(acc, vi[smooth].ravel(), np.repeat(fn[smooth], 3, axis=0))
        la = np.linalg.norm(acc, axis=1, keepdims=True)
        avg = np.divide(acc, la, out=np.zeros_like(acc), where=la > 1e-12)
        cand = avg[vi]  # (T, 3, 3)
        keep = smooth[:, None] & (
            np.einsum("tcj,tj->tc", cand, fn) >= math.cos(math.radians(obj.crease))
        )
        normals[keep] = cand[keep]
    if double.any():  # the back faces: reversed winding, flipped normals
        counts["double-sided triangles (duplicated)"] += int(double.sum())
        b = np.flatnonzero(double)
        p = np.concatenate([p, p[b][:, ::-1]])
        uv = np.concatenate([uv, uv[b][:, ::-1]])
        normals = np.concatenate([normals, -normals[b][:, ::-1]])
        mats = np.concatenate([mats, mats[b]])
    return Triangles(p.reshape(-1, 3), normals.reshape(-1, 3), uv.reshape(-1, 2), mats)
