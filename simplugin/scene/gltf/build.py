"""The scene assembly: the node hierarchy walked once into meshes, nodes, movers, cameras,
levels of detail and the airport, built in local state and returned at the end."""

from __future__ import annotations

import logging
import math
from typing import Any, NamedTuple

import numpy as np

from ...errors import SceneError
from ..lights import lights_from_json
from ..model import Airport, Camera, Material, Mesh, Mover, Node, Scene
from . import limits
from .animation import StepsTransform, _animations, _node_trs, _NodeTRS
from .checks import Json, _Bad, _index, _item, _sp_extras
from .materials import _material
from .meshes import _primitive
from .reader import _Reader

log = logging.getLogger(__name__)


def _airport(ex: Json | None) -> Airport:
    d = Airport()
    if not ex:
        return d
    if not isinstance(ex, dict):
        raise _Bad("extras.simplugin.airport must be an object")

    def num(key: str, lo: float, hi: float, default: float) -> float:
        v = ex.get(key, default)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not lo <= v <= hi:
            raise _Bad(
                f"extras.simplugin.airport.{key} must be a number in [{lo}, {hi}], got {v!r}"
            )
        return float(v)

    def text(key: str, default: str) -> str:
        v = ex.get(key, default)
        if not isinstance(v, str) or not v:
            raise _Bad(f"extras.simplugin.airport.{key} must be a non-empty string")
        return v

    lat, lon = num("lat", -90.0, 90.0, d.lat), num("lon", -180.0, 180.0, d.lon)
    zone = d.timezone
    if "timezone" not in ex and ("lat" in ex or "lon" in ex):
        from ...timezones import timezone_at  # the place's own zone, not the default's

        zone = timezone_at(lat, lon)
    tz = text("timezone", zone)
    try:
        from zoneinfo import ZoneInfo

        ZoneInfo(tz)
    except (ValueError, OSError, LookupError):  # "Europe" is a folder of zones: OSError
        raise _Bad(f"extras.simplugin.airport.timezone {tz!r} is not an IANA time zone") from None
    return Airport(
        name=text("name", d.name),
        icao=text("icao", d.icao),
        lat=lat,
        lon=lon,
        elevation_m=num("elevation_m", -1000.0, 10000.0, d.elevation_m),
        timezone=tz,
    )


def _hierarchy(doc: Json) -> tuple[list[Json], list[Any], Json]:
    """The file's nodes, the scene's root nodes and the scene object (checked)."""
    asset = doc.get("asset") or {}
    ver = str(asset.get("version", ""))
    if not ver.startswith("2"):
        raise _Bad(f"asset.version is {ver!r}; only glTF 2.x is supported")
    nodes_json = doc.get("nodes") or []
    if not isinstance(nodes_json, list) or not all(isinstance(n, dict) for n in nodes_json):
        raise _Bad("nodes must be a list of objects")
    if len(nodes_json) > limits.MAX_NODES:
        raise _Bad(f"{len(nodes_json)} nodes, over the limit of {limits.MAX_NODES}")
    scenes = doc.get("scenes") or []
    if scenes:
        scene_json = _item(doc, "scenes", doc.get("scene", 0), "scene")
        roots = list(scene_json.get("nodes") or [])
    else:
        scene_json = {}
        children = {c for n in nodes_json for c in n.get("children", [])}
        roots = [i for i in range(len(nodes_json)) if i not in children]
    return nodes_json, roots, scene_json


def _build(reader: _Reader, doc: Json) -> Scene:
    nodes_json, roots, scene_json = _hierarchy(doc)
    sp_extras = _sp_extras(scene_json, "scene") or _sp_extras(doc, "asset")
    airport = _airport(sp_extras.get("airport"))
    try:
        lights = lights_from_json(sp_extras.get("lights"))
    except ValueError as exc:
        raise _Bad(str(exc)) from exc
    builder = _SceneBuilder(reader, doc, nodes_json)
    builder.walk(roots)
    return builder.scene(airport, lights)


class _Entry(NamedTuple):
    """One node still to visit, with what its parent computed (never the whole chain)."""

    node: int
    parent_static: np.ndarray  # the parent's static world matrix
    steps: tuple[Any, ...]  # constant matrices and animated _NodeTRS from the root
    kind: str | None  # the nearest extras.simplugin.kind above
    depth: int  # animated nodes above
    period: float  # the longest animation period above


def _add_step(entry: _Entry, trs: _NodeTRS, local: np.ndarray) -> tuple[tuple[Any, ...], int]:
    """The parent's steps and animated depth with this node's transform appended."""
    steps, depth = entry.steps, entry.depth
    if trs.matrix is None and trs.channels:
        depth += 1
        if depth > limits.MAX_ANIMATED_DEPTH:
            raise _Bad(
                f"node {entry.node}: over {limits.MAX_ANIMATED_DEPTH} animated nodes above it"
            )
        return steps + (trs,), depth
    if steps and isinstance(steps[-1], np.ndarray):
        return steps[:-1] + (steps[-1] @ local,), depth
    return steps + (np.array(local, dtype=float),), depth


def _perspective_camera(name: str, world: np.ndarray, p: Json) -> Camera:
    """A glTF perspective camera at the node's world matrix (looking down its -Z)."""
    eye = world[:3, 3].copy()
    fwd = -world[:3, 2]
    up = world[:3, 1]
    nf, nu = np.linalg.norm(fwd), np.linalg.norm(up)
    if nf < 1e-12 or nu < 1e-12:
        raise _Bad(f"camera node {name!r} has a degenerate transform")
    yfov = float(p["yfov"])
    if not 0.0 < yfov < math.pi:
        raise _Bad(f"camera {name!r}: yfov must be in (0, pi) radians")
    znear = float(p.get("znear", 0.5))
    zfar = float(p.get("zfar", 20000.0))
    if not 0.0 < znear < zfar:
        raise _Bad(f"camera {name!r}: needs 0 < znear < zfar")
    return Camera(
        name=name,
        eye=eye,
        target=eye + fwd / nf * 100.0,
        up=up / nu,
        yfov_deg=math.degrees(yfov),
        znear=znear,
        zfar=zfar,
    )


class _SceneBuilder:
    """Walks the node hierarchy once (iterative depth-first, linear in the number of
    nodes), collecting everything in its own lists; :meth:`scene` returns the result."""

    def __init__(self, reader: _Reader, doc: Json, nodes_json: list[Any]) -> None:
        self.reader = reader
        self.doc = doc
        self.nodes_json = nodes_json
        self.chans, self.periods = _animations(reader, doc)
        self.materials: list[Material] = []
        self.mat_index: dict[int | None, int] = {}
        self.meshes: list[Mesh] = []
        self.mesh_index: dict[tuple[int, int], int | None] = {}
        self.nodes: list[Node] = []
        self.movers: dict[str, Mover] = {}
        self.cams: list[tuple[int, int, Camera]] = []
        self.used_names: set[str] = set()
        self.deviations: dict[tuple[int, int], float] = {}
        self.seen: set[int] = set()

    def _unique(self, name: str) -> str:
        base, k = name, 1
        while name in self.used_names:
            k += 1
            name = f"{base}.{k}"
        self.used_names.add(name)
        return name

    def _material(self, mi: int | None) -> int:
        if mi not in self.mat_index:
            self.mat_index[mi] = len(self.materials)
            self.materials.append(_material(self.reader, self.doc, mi))
        return self.mat_index[mi]

    def _mesh(self, gi: int, pi: int) -> int | None:
        key = (gi, pi)
        if key not in self.mesh_index:
            gm = _item(self.doc, "meshes", gi, "mesh")
            mname = gm.get("name") or f"mesh_{gi}"
            prims = gm.get("primitives") or []
            got = _primitive(self.reader, self.doc, prims[pi], mname)
            if got is None:
                self.mesh_index[key] = None
            else:
                pos, nrm, uv, tris = got
                mat = self._material(prims[pi].get("material"))
                nm = mname if len(prims) == 1 else f"{mname}.{pi}"
                self.mesh_index[key] = len(self.meshes)
                self.meshes.append(Mesh(nm, pos, nrm, uv, tris, mat))
        return self.mesh_index[key]

    # -- MSFT_lod
    def _levels_of_detail(self, nj: Json, name: str, mi: int) -> tuple[tuple[int, float], ...]:
        """MSFT_lod: the node's coarser levels as (mesh index, deviation in metres)."""
        ext = (nj.get("extensions") or {}).get("MSFT_lod")
        if ext is None:
            return ()
        ids = ext.get("ids") if isinstance(ext, dict) else None
        if not isinstance(ids, list) or not all(isinstance(i, int) for i in ids):
            raise _Bad(f"node {name!r}: MSFT_lod.ids must be a list of node indices")
        if len(ids) > limits.MAX_LOD_LEVELS:
            raise _Bad(
                f"node {name!r}: {len(ids)} MSFT_lod levels, over the limit of "
                f"{limits.MAX_LOD_LEVELS}"
            )
        out = []
        for i in ids:
            if not 0 <= i < len(self.nodes_json) or self.nodes_json[i] is nj:
                raise _Bad(f"node {name!r}: MSFT_lod id {i} is not another node of the file")
            lj = self.nodes_json[i]
            lmi = self._lod_mesh(lj, i, name)
            if lmi is None:
                continue
            out.append((lmi, self._lod_error(lj, i, mi, lmi)))
        return tuple(sorted(out, key=lambda x: x[1]))

    def _lod_mesh(self, lj: Json, i: int, name: str) -> int | None:
        lgi = _index(lj["mesh"], f"node {i}.mesh") if "mesh" in lj else None
        prims = (
            (_item(self.doc, "meshes", lgi, "mesh").get("primitives") or [])
            if lgi is not None
            else []
        )
        if lgi is None or len(prims) != 1:
            raise _Bad(f"node {name!r}: MSFT_lod node {i} needs a mesh with one primitive")
        return self._mesh(lgi, 0)

    def _lod_error(self, lj: Json, i: int, mi: int, lmi: int) -> float:
        """The level's deviation: from the file, or measured once per mesh pair."""
        err = _sp_extras(lj, f"node {i}").get("lod_error_m")
        if err is None and (mi, lmi) in self.deviations:
            err = self.deviations[(mi, lmi)]
        elif err is None:
            from ...extras import MissingExtra, need

            try:  # scipy and trimesh (the 'build' extra): only when the file lacks the error
                need("scipy", "measuring an MSFT_lod level's deviation")
                need("trimesh", "measuring an MSFT_lod level's deviation")
            except MissingExtra as exc:
                raise SceneError(
                    f"{self.reader.path}: node {i} has no extras.simplugin.lod_error_m; {exc}"
                ) from None
            from ..lod import surface_deviation

            full, lod = self.meshes[mi], self.meshes[lmi]
            err = surface_deviation(full.positions, full.indices, lod.positions, lod.indices)
            self.deviations[(mi, lmi)] = err
        elif not (isinstance(err, (int, float)) and math.isfinite(err) and err >= 0):
            raise _Bad(f"node {i}: extras.simplugin.lod_error_m must be a number >= 0")
        return float(err)

    # -- the walk
    def walk(self, roots: list[Any]) -> None:
        stack = [
            _Entry(_index(r, "scene root node"), np.eye(4), (), None, 0, 0.0)
            for r in reversed(roots)
        ]
        while stack:
            stack.extend(self._visit(stack.pop()))

    def _visit(self, entry: _Entry) -> list[_Entry]:
        """One node: its meshes, mover and camera; returns its children, last first."""
        ni = entry.node
        if ni >= len(self.nodes_json):
            raise _Bad(f"node index {ni} is not in nodes ({len(self.nodes_json)} entries)")
        if ni in self.seen:
            raise _Bad(f"node {ni} appears twice in the hierarchy (cycle or shared child)")
        self.seen.add(ni)
        nj = self.nodes_json[ni]
        trs = _node_trs(nj, tuple(self.chans.get(ni, ())))
        local = trs.local(None)
        static = entry.parent_static @ local
        steps, depth = _add_step(entry, trs, local)
        animated = depth > 0
        period = max(entry.period, self.periods.get(ni, 0.0))
        name = nj.get("name") or f"node_{ni}"
        nex = _sp_extras(nj, f"node {name!r}")
        kind = nex["kind"] if isinstance(nex.get("kind"), str) else entry.kind
        if "mesh" in nj:
            mover = self._mover(name, steps, kind, period) if animated else None
            self._mesh_nodes(nj, name, static, mover)
        if "camera" in nj:
            self._camera(nj, name, static, steps if animated else None)
        return [
            _Entry(_index(c, f"node {ni} child"), static, steps, kind, depth, period)
            for c in reversed(nj.get("children") or [])
        ]

    def _mover(self, name: str, steps: tuple[Any, ...], kind: str | None, period: float) -> str:
        mover_name = self._unique(name)
        transform = StepsTransform(steps)
        self.movers[mover_name] = Mover(mover_name, kind or "object", transform, period)
        return mover_name

    def _mesh_nodes(self, nj: Json, name: str, static: np.ndarray, mover: str | None) -> None:
        gi = _index(nj["mesh"], f"node {name!r}.mesh")
        prims = _item(self.doc, "meshes", gi, "mesh").get("primitives") or []
        for pi in range(len(prims)):
            mi = self._mesh(gi, pi)
            if mi is None:
                continue
            nname = name if len(prims) == 1 else f"{name}.{pi}"
            # a moving node's matrix is its offset in the mover's frame: identity, because
            # the mover is the node's whole local -> world transform
            matrix = np.eye(4) if mover else static
            lods = () if mover or len(prims) != 1 else self._levels_of_detail(nj, name, mi)
            self.nodes.append(Node(nname, mi, matrix, mover, lods))

    def _camera(
        self, nj: Json, name: str, static: np.ndarray, steps: tuple[Any, ...] | None
    ) -> None:
        """The node's camera; ``steps`` for an animated node (placed as at t = 0)."""
        ci = _index(nj["camera"], f"node {name!r}.camera")
        cj = _item(self.doc, "cameras", ci, "camera")
        if cj.get("type") != "perspective" or "perspective" not in cj:
            log.warning("%s: camera on node %r is not perspective; skipped", self.reader.path, name)
            return
        world = static if steps is None else StepsTransform(steps)(0.0)
        self.cams.append((ci, len(self.cams), _perspective_camera(name, world, cj["perspective"])))

    def scene(self, airport: Airport, lights: list[Any]) -> Scene:
        if not self.nodes:
            raise _Bad("the scene has no triangle meshes")
        if len(self.materials) > limits.MAX_MATERIALS:
            raise _Bad(
                f"{len(self.materials)} materials, over the renderer's limit of "
                f"{limits.MAX_MATERIALS}"
            )
        cameras = [c for _, _, c in sorted(self.cams, key=lambda x: (x[0], x[1]))]
        if not cameras:
            cameras = [_default_camera(self.meshes, self.nodes)]
            log.warning("%s: no cameras in the file; using a default overview", self.reader.path)
        return Scene(
            materials=self.materials,
            meshes=self.meshes,
            nodes=self.nodes,
            cameras=cameras,
            movers=self.movers,
            airport=airport,
            source=str(self.reader.path),
            lights=lights,
        )


def _default_camera(meshes: list[Mesh], nodes: list[Node]) -> Camera:
    pts = []
    for n in nodes:
        p = meshes[n.mesh].positions.astype(np.float64)
        pts.append(p @ n.matrix[:3, :3].T + n.matrix[:3, 3])
    allp = np.concatenate(pts)
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    centre = (lo + hi) / 2
    r = max(float(np.linalg.norm(hi - lo)) / 2, 1.0)
    eye = centre + np.array([0.0, 0.6, 1.0]) * r * 1.6
    return Camera("default", eye, centre, zfar=max(20000.0, 6 * r))
