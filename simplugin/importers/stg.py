"""FlightGear scenery placement: ``.stg`` files and the ``.xml`` model wrappers.

``.stg``: one object per line, ``OBJECT_STATIC <path> <lon> <lat> <elev-m> <hdg-deg>
[<pitch-deg> <roll-deg>]`` (``OBJECT_SHARED`` the same). FlightGear's conventions, from
SimGear's source (``ReaderWriterSTG``, ``makeZUpFrame``, the AC3D ``ACProcessPolicy``)
and checked on the LOWW data (the terminals stand on apt.dat's apron, the tower on
apt.dat's tower viewpoint, ``tests/test_import_airport.py``):

* the object frame is "Z up": **+X south, +Y east, +Z up** at the object's position;
* the heading turns the model **counter-clockwise** seen from above about +Z (not a
  compass heading), then pitch about +Y, then roll about +X;
* an AC3D model's own axes (``x, y, z``, ``y`` up) are turned into that frame as
  ``(x, -z, y)``: AC3D ``+x`` is south, ``-z`` east and ``+y`` up at heading 0.

``OBJECT_STATIC`` paths are relative to the ``.stg`` file's folder and must stay inside
it; ``OBJECT_SHARED`` paths are relative to FlightGear's data folder (``$FG_ROOT``,
``--fg-root``) and must stay inside that; without it those objects are skipped and
reported with their path. A path that is missing or leaves its folder is refused
(:class:`StgError`). ``*_AGL`` kinds give the elevation above the ground. Other line kinds
(``OBJECT_BASE``, ``OBJECT_SIGN``, ``BUILDING_LIST``, ...) are counted and skipped.

``.xml`` wrappers (``PropertyList``): ``path`` (the ``.ac``), ``offsets`` (``x-m``, ``y-m``,
``z-m``, ``heading-deg``, ``pitch-deg``, ``roll-deg``), nested ``model`` entries and
``animation`` entries. ``rotate`` and ``spin`` animations driven by the clock become
glTF rotation animations; ``select`` and ``material`` animations decide what is drawn
(see ``ModelSpec.hidden`` and ``self_lit``); every other animation is counted.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import SimPluginError


class StgError(SimPluginError):
    """A bad ``.stg`` line or model wrapper (the message names the file and line)."""


@dataclass
class StgObject:
    kind: str  # OBJECT_STATIC / OBJECT_SHARED
    path: Path  # resolved model file (.xml or .ac)
    lon: float
    lat: float
    elev_m: float
    heading: float  # degrees, counter-clockwise from north (FlightGear's convention)
    pitch: float
    roll: float
    source: str  # "file:line"
    root: Path | None = None  # the folder the model must stay in (scenery or FG_ROOT)

    @property
    def agl(self) -> bool:
        """``*_AGL``: the elevation is metres above the ground, not above sea level."""
        return self.kind.endswith("_AGL")


@dataclass
class Spin:
    """A clock-driven rotation of named AC objects about an axis through a centre (both in
    FlightGear model axes: +X south... before the object's heading)."""

    objects: list[str]
    centre: tuple[float, float, float]
    axis: tuple[float, float, float]
    deg_per_s: float


@dataclass
class ModelSpec:
    """What an ``.xml`` wrapper (or a bare ``.ac``) asks to draw."""

    ac: Path
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)  # metres, FlightGear model axes
    offset_hpr: tuple[float, float, float] = (0.0, 0.0, 0.0)  # degrees
    spins: list[Spin] = field(default_factory=list)
    hidden: set[str] = field(default_factory=set)  # AC object names not drawn
    self_lit: set[str] = field(default_factory=set)  # emissive objects: night = day
    lights: list[tuple[str, tuple[float, float, float]]] = field(default_factory=list)
    counts: Counter = field(default_factory=Counter)  # animations and models not used


def _inside(path: Path, root: Path) -> bool:
    try:
        path.resolve().relative_to(root.resolve())
        return True
    except ValueError:
        return False


def read_stg(
    path: str | Path, counts: Counter | None = None, fg_root: str | Path | None = None
) -> list[StgObject]:
    """The objects of an ``.stg`` file; unsupported line kinds are counted in ``counts``.
    ``OBJECT_SHARED`` models are found under ``fg_root`` (FlightGear's data folder);
    without it they are counted and skipped."""
    path = Path(path)
    counts = Counter() if counts is None else counts
    try:
        text = path.read_bytes().decode("latin-1")
    except OSError as exc:
        raise StgError(f"{path}: cannot read: {exc.strerror}") from None
    root = path.parent
    out = []
    for lineno, raw in enumerate(text.splitlines(), start=1):
        tok = raw.split()
        if not tok or tok[0].startswith("#"):
            continue
        where = f"{path}: line {lineno}"
        kind = tok[0]
        if kind not in ("OBJECT_STATIC", "OBJECT_SHARED", "OBJECT_STATIC_AGL", "OBJECT_SHARED_AGL"):
            counts[f"stg {kind}"] += 1
            continue
        if len(tok) < 6:
            raise StgError(f"{where}: {kind} needs path, lon, lat, elevation, heading")
        try:
            lon, lat, elev, hdg = (float(t) for t in tok[2:6])
            pitch = float(tok[6]) if len(tok) > 6 else 0.0
            roll = float(tok[7]) if len(tok) > 7 else 0.0
        except ValueError:
            raise StgError(f"{where}: lon, lat, elevation, heading must be numbers") from None
        if not all(math.isfinite(v) for v in (lon, lat, elev, hdg, pitch, roll)):
            raise StgError(f"{where}: non-finite number")
        if not (-180 <= lon <= 180 and -90 <= lat <= 90):
            raise StgError(f"{where}: coordinates out of range ({lon}, {lat})")
        if kind.startswith("OBJECT_SHARED"):
            if fg_root is None:
                counts[f"OBJECT_SHARED {tok[1]} (needs --fg-root)"] += 1
                continue
            base, what = Path(fg_root), "FlightGear data folder (--fg-root)"
        else:
            base, what = root, "scenery folder"
        rel = tok[1]
        model = base / rel
        if Path(rel).is_absolute() or not _inside(model, base):
            raise StgError(f"{where}: model {rel!r} is outside the {what} {base}")
        if not model.is_file():
            raise StgError(f"{where}: model {rel!r} not found in the {what} {base}")
        src = f"{path.name}:{lineno}"
        out.append(
            StgObject(kind, model.resolve(), lon, lat, elev, hdg, pitch, roll, src, base.resolve())
        )
    return out


def _num(el: ET.Element | None, tag: str, default: float = 0.0) -> float:
    if el is None:
        return default
    sub = el.find(tag)
    if sub is None or sub.text is None:
        return default
    try:
        return float(sub.text)
    except ValueError:
        return default


def _condition_text(anim: ET.Element) -> str:
    cond = anim.find("condition")
    return "" if cond is None else " ".join(t.strip() for t in cond.itertext() if t.strip())


def _xml_root(path: Path) -> ET.Element:
    try:
        tree = ET.parse(path)
    except ET.ParseError as exc:
        raise StgError(f"{path}: line {exc.position[0]}: not well-formed XML ({exc})") from None
    except OSError as exc:
        raise StgError(f"{path}: cannot read: {exc.strerror}") from None
    root = tree.getroot()
    if root.tag != "PropertyList":
        raise StgError(f"{path}: not a FlightGear PropertyList (root <{root.tag}>)")
    return root


def _model_path(root: ET.Element, path: Path, scenery_root: Path) -> Path:
    p = root.findtext("path")
    if not p:
        raise StgError(f"{path}: no <path> to a model")
    ac = path.parent / p.strip()
    if not _inside(ac, scenery_root):
        raise StgError(f"{path}: model path {p!r} is outside the scenery folder {scenery_root}")
    if not ac.is_file():
        raise StgError(f"{path}: model {p!r} not found")
    return ac.resolve()


def _spin(anim: ET.Element, typ: str, names: list[str], prop: str, spec: ModelSpec) -> None:
    """A ``rotate``/``spin`` animation: a :class:`Spin` when the clock drives it."""
    factor = _num(anim, "factor", 1.0)
    if typ == "rotate" and prop.endswith("elapsed-sec"):
        rate = factor  # degrees per second of the clock
    elif typ == "spin" and (prop == "" or prop.endswith("elapsed-sec")):
        rate = factor * 360.0 / 60.0  # spin factors are rpm
    else:
        spec.counts[f"{typ} animation on {prop or 'no property'} (not the clock)"] += 1
        return
    c = anim.find("center")
    a = anim.find("axis")
    axis = (_num(a, "x"), _num(a, "y"), _num(a, "z", 1.0))
    if a is not None and a.find("x1-m") is not None:  # axis given by two points
        p1 = (_num(a, "x1-m"), _num(a, "y1-m"), _num(a, "z1-m"))
        p2 = (_num(a, "x2-m"), _num(a, "y2-m"), _num(a, "z2-m"))
        axis = (p2[0] - p1[0], p2[1] - p1[1], p2[2] - p1[2])
        c_xyz = ((p1[0] + p2[0]) / 2, (p1[1] + p2[1]) / 2, (p1[2] + p2[2]) / 2)
    else:
        c_xyz = (_num(c, "x-m"), _num(c, "y-m"), _num(c, "z-m"))
    n = math.sqrt(sum(v * v for v in axis))
    if n < 1e-9 or not names:
        spec.counts[f"{typ} animation without axis or object"] += 1
        return
    spec.spins.append(Spin(names, c_xyz, (axis[0] / n, axis[1] / n, axis[2] / n), rate))


def _material(anim: ET.Element, names: list[str], spec: ModelSpec) -> None:
    if anim.find("transparency") is not None:
        spec.counts["material animation: translucent objects not drawn"] += 1
        spec.hidden.update(f"!{n}" for n in names)
    elif (anim.findtext("texture") or "").strip():
        # FlightGear's light map switch (X_LIT.png at night): the _LIT rule
        spec.counts["material animation: _LIT texture at night"] += 1
    elif anim.find("emission") is not None:
        spec.self_lit.update(names)
        spec.counts["material animation: emission (night = day texture)"] += 1
    else:
        spec.counts["material animation (other)"] += 1


def _animation(anim: ET.Element, spec: ModelSpec) -> None:
    typ = (anim.findtext("type") or "").strip()
    names = [n.text.strip() for n in anim.findall("object-name") if n.text]
    prop = (anim.findtext("property") or "").strip()
    if typ in ("rotate", "spin"):
        _spin(anim, typ, names, prop, spec)
    elif typ == "select":
        cond = _condition_text(anim)
        spec.hidden.update(names)  # decided below with the material animations
        spec.counts["select animation (condition: %s)" % (cond or "none")] += 1
    elif typ == "material":
        _material(anim, names, spec)
    elif typ == "" and anim.find("enable-hot") is not None:
        spec.counts["enable-hot (ignored)"] += 1
    else:
        spec.counts[f"{typ or 'untyped'} animation (not drawn)"] += 1


def _nested_models(root: ET.Element, spec: ModelSpec) -> None:
    """Nested ``model`` entries: FlightGear's light effects become light points."""
    for sub in root.findall("model"):
        sp = (sub.findtext("path") or "").strip()
        o = sub.find("offsets")
        xyz = (_num(o, "x-m"), _num(o, "y-m"), _num(o, "z-m"))
        name = Path(sp).name.lower()
        if "light" in name:
            colour = "red" if "red" in name else "white"
            spec.lights.append((colour, xyz))
            spec.counts[f"light model {Path(sp).name} (a light point)"] += 1
        else:
            spec.counts[f"nested model {sp} (not loaded)"] += 1


def read_model_xml(path: str | Path, scenery_root: Path) -> ModelSpec:
    """Read a FlightGear ``.xml`` model wrapper (or wrap a bare ``.ac``)."""
    path = Path(path)
    if path.suffix.lower() == ".ac":
        return ModelSpec(ac=path)
    root = _xml_root(path)
    off = root.find("offsets")
    spec = ModelSpec(
        ac=_model_path(root, path, scenery_root),
        offset=(_num(off, "x-m"), _num(off, "y-m"), _num(off, "z-m")),
        offset_hpr=(_num(off, "heading-deg"), _num(off, "pitch-deg"), _num(off, "roll-deg")),
    )
    for anim in root.findall("animation"):
        _animation(anim, spec)
    # select: an object lit by an emission animation is a lamp (drawn, self-lit); an object
    # that is translucent (light cones and pools) is not drawn; other selected objects are
    # drawn (their condition cannot be evaluated here)
    hidden = {n[1:] for n in spec.hidden if n.startswith("!")}
    spec.hidden = hidden
    spec.self_lit -= hidden
    _nested_models(root, spec)
    return spec
