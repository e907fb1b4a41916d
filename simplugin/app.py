"""The public embedding and loop API, re-exported from the modules that hold it.

``from simplugin.app import SimPlugin`` keeps working; new code imports from the rooms:

* :mod:`simplugin.plugin`: :class:`SimPlugin` (the embedding API, docs/embedding.md)
* :mod:`simplugin.frameloop`: :class:`FrameLoop`, :class:`LoopOptions` (``run``, ``demo``)
* :mod:`simplugin.simulation`: :class:`Simulation`, :class:`Tick`, :class:`LocalControl`
* :mod:`simplugin.render.glstate`: :class:`GLState` (the host's GL state, saved and restored)
* :mod:`simplugin.render.offscreen`: :class:`ScaledRender`, :class:`ImageWriter`, ...
* :mod:`simplugin.scene.orbit`: :class:`OrbitCamera`
"""

from __future__ import annotations

from .frameloop import FrameLoop, LoopOptions
from .plugin import SimPlugin
from .render.glstate import GLState
from .render.offscreen import ImageWriter, OffscreenTarget, ScaledRender, read_rgb
from .scene.orbit import OrbitCamera
from .simulation import LocalControl, Simulation, Tick, open_time_source, start_utc

__all__ = [
    "FrameLoop",
    "GLState",
    "ImageWriter",
    "LocalControl",
    "LoopOptions",
    "OffscreenTarget",
    "OrbitCamera",
    "ScaledRender",
    "SimPlugin",
    "Simulation",
    "Tick",
    "open_time_source",
    "read_rgb",
    "start_utc",
]
