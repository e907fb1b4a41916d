"""glTF 2.0 (``.gltf`` and ``.glb``) loader -> :class:`simplugin.scene.model.Scene`.

The convention (see ``docs/scene.md``):

* ``pbrMetallicRoughness.baseColorTexture`` is the **day** texture (albedo), multiplied
  by ``baseColorFactor``; ``emissiveTexture`` times ``emissiveFactor`` (and
  ``KHR_materials_emissive_strength``) is the **night** texture.
* Material ``extras.simplugin`` may hold the Eq. 5 coefficients ``ka``, ``kd``, ``ks``,
  ``shininess``.
* Animated nodes (``translation``/``rotation``/``scale`` channels, LINEAR, STEP or
  CUBICSPLINE) become :class:`~simplugin.scene.model.Mover` objects; every animation
  loops over its own duration. Node ``extras.simplugin.kind`` names the kind.
* Perspective cameras on nodes become :class:`~simplugin.scene.model.Camera` objects named
  after their node, in the order of the file's ``cameras`` array.
* The scene's ``extras.simplugin.airport`` places the scene on Earth.
* ``MSFT_lod`` on a static node lists its coarser levels of detail (nodes outside the
  scene hierarchy, drawn at the base node's transform). Each level's deviation from the
  full mesh is read from its node's ``extras.simplugin.lod_error_m`` (metres) or, where
  absent, measured at load (:func:`simplugin.scene.lod.surface_deviation`).

Parsing is done in this package from the raw JSON and binary chunks (no third-party glTF
library: animations, cameras and extras are exactly what general loaders drop). Everything
is built in local state and returned at the end, so a failure leaves nothing half-loaded;
every failure is a :class:`~simplugin.errors.SceneError` naming the file.

The modules: ``limits`` (what a file may hold), ``checks`` (indices, numbers and
``extras.simplugin`` in the JSON), ``reader`` (the GLB/JSON container, buffers, accessors,
images), ``materials`` (day and night textures), ``meshes`` (primitives -> triangles),
``animation`` (node transforms and channels), ``build`` (the node walk -> :class:`Scene`).
"""

from __future__ import annotations

import logging
import struct
from pathlib import Path

from ...errors import SceneError
from ..model import Scene
from .build import _build
from .checks import _Bad
from .limits import (
    MAX_ANIMATED_DEPTH,
    MAX_COORDINATE_M,
    MAX_LOD_LEVELS,
    MAX_MATERIALS,
    MAX_NODES,
    MAX_SCENE_BYTES,
    MAX_TEXTURE_PIXELS,
    MAX_TOTAL_TEXTURE_PIXELS,
)
from .materials import NIGHT_FALLBACK_FACTOR, GltfMaterial
from .reader import _Reader

__all__ = [
    "MAX_ANIMATED_DEPTH",
    "MAX_COORDINATE_M",
    "MAX_LOD_LEVELS",
    "MAX_MATERIALS",
    "MAX_NODES",
    "MAX_SCENE_BYTES",
    "MAX_TEXTURE_PIXELS",
    "MAX_TOTAL_TEXTURE_PIXELS",
    "NIGHT_FALLBACK_FACTOR",
    "GltfMaterial",
    "load_gltf",
]

log = logging.getLogger(__name__)


def load_gltf(path: str | Path, *, max_bytes: int = MAX_SCENE_BYTES) -> Scene:
    """Load a ``.gltf`` or ``.glb`` file into a :class:`Scene`.

    Raises :class:`SceneError` (naming the file) for a missing, unreadable, corrupt,
    unsafe (URI outside the scene folder) or too big (``max_bytes``, counting every
    external buffer and image) file, and for a missing texture.
    """
    path = Path(path)
    if max_bytes <= 0:
        raise ValueError("max_bytes must be positive")
    reader = _Reader(path, max_bytes)
    try:
        doc = reader.read_top()
        scene = _build(reader, doc)
    except SceneError:
        raise
    except _Bad as exc:
        raise SceneError(f"{path}: corrupt glTF: {exc}") from exc
    except RecursionError:
        raise SceneError(f"{path}: corrupt glTF: JSON nested too deeply") from None
    except (KeyError, IndexError, TypeError, ValueError, AttributeError, struct.error) as exc:
        raise SceneError(f"{path}: corrupt glTF: {type(exc).__name__}: {exc}") from exc
    log.info(
        "loaded %s: %d triangles, %d materials, %d movers, %d cameras",
        path,
        scene.triangle_count,
        len(scene.materials),
        len(scene.movers),
        len(scene.cameras),
    )
    return scene
