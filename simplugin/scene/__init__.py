"""Scenes: the in-memory model (:mod:`.model`), the glTF loader (:mod:`.gltf`) and the
procedural airport (:mod:`.airport`)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..paths import asset_path
from .model import Scene

DEFAULT_SCENE = "airport.glb"


def default_scene_path() -> Path:
    """The committed airport, ``assets/airport.glb``."""
    return asset_path(DEFAULT_SCENE)


def load_scene(path: str | Path | None = None) -> Scene:
    """Load a glTF 2.0 scene (``.glb`` or ``.gltf``); ``None`` loads the committed airport.

    Raises :class:`simplugin.errors.SceneError` naming the file when it is missing,
    corrupt, unsafe or too big."""
    from .gltf import load_gltf

    return load_gltf(default_scene_path() if path is None else path)


def load_scene_named(name: str | Path | None) -> Scene:
    """The scene a ``--scene`` argument or ``[scene] path`` names: None = the committed
    airport, ``"test"`` = the built-in test scene, else a glTF file."""
    if name == "test":
        # imported here: the test scene's primitives need trimesh (0.35 s, 45 MB), which
        # loading and rendering a file do without (tests/test_lod.py)
        from .testscene import build_test_scene

        return build_test_scene()
    return load_scene(name)


def scene_summary(scene: Scene) -> dict[str, Any]:
    """What ``simplugin scene-info`` prints: counts, meshes, materials, movers, cameras."""
    uses: dict[int, int] = {}
    for n in scene.nodes:
        uses[n.mesh] = uses.get(n.mesh, 0) + 1
    meshes = [
        {
            "name": me.name,
            "triangles": me.triangle_count,
            "material": scene.materials[me.material].name,
            "instances": uses.get(i, 0),
        }
        for i, me in enumerate(scene.meshes)
    ]
    movers = [
        {"name": mv.name, "kind": mv.kind, "period_s": round(mv.period_s, 3)}
        for mv in scene.movers.values()
    ]
    cams = [
        {
            "name": c.name,
            "eye": [round(float(v), 2) for v in c.eye],
            "target": [round(float(v), 2) for v in c.target],
            "yfov_deg": round(c.yfov_deg, 2),
        }
        for c in scene.cameras
    ]
    a = scene.airport
    return {
        "source": scene.source,
        "airport": {
            "name": a.name,
            "icao": a.icao,
            "lat": a.lat,
            "lon": a.lon,
            "elevation_m": a.elevation_m,
            "timezone": a.timezone,
        },
        "triangles": scene.triangle_count,
        "nodes": len(scene.nodes),
        "meshes": meshes,
        "levels_of_detail": _lod_groups(scene),
        "materials": _material_summaries(scene),
        "movers": movers,
        "cameras": cams,
    }


def _material_summaries(scene: Scene) -> list[dict[str, Any]]:
    from .gltf import GltfMaterial

    mats = []
    for m in scene.materials:
        has_day = m.has_day_texture if isinstance(m, GltfMaterial) else True
        has_night = m.has_night_texture if isinstance(m, GltfMaterial) else True
        mats.append(
            {
                "name": m.name,
                "day_texture": has_day,
                "night_texture": has_night,
                "day_size": [int(m.day.shape[1]), int(m.day.shape[0])],
                "night_size": [int(m.night.shape[1]), int(m.night.shape[0])],
                "ka": m.ka,
                "kd": m.kd,
                "ks": m.ks,
                "shininess": m.shininess,
            }
        )
    return mats


def _lod_groups(scene: Scene) -> list[dict[str, Any]]:
    """Static nodes with levels of detail, one entry per mesh and its levels."""
    lod_groups: dict[tuple[Any, ...], dict[str, Any]] = {}
    for n in scene.nodes:
        if not n.lods:
            continue
        g = lod_groups.setdefault(
            (n.mesh, n.lods),
            {
                "mesh": scene.meshes[n.mesh].name,
                "instances": 0,
                "triangles": [scene.meshes[n.mesh].triangle_count]
                + [scene.meshes[m].triangle_count for m, _ in n.lods],
                "error_m": [0.0] + [round(e, 3) for _, e in n.lods],
            },
        )
        g["instances"] += 1
    return list(lod_groups.values())


__all__ = ["DEFAULT_SCENE", "Scene", "default_scene_path", "load_scene", "scene_summary"]
