"""The error tree. Everything simplugin raises on purpose derives from one root::

    SimPluginError
    ├── ConfigError          bad settings file, key or value (names the key)
    ├── SceneError           scene file missing, corrupt, unsafe or too big (names the file)
    ├── ShaderError          GLSL compile/link failure (names file and line)
    ├── ContextError         no OpenGL context could be made or attached
    ├── SourceError          a time source could not be opened or failed (chained with ``from``)
    │   └── DecodeError      one frame/sentence could not be decoded (counted, never raised
    │                        into the frame loop)
    └── FrameBudgetExceeded  ``strict`` budget policy: too many consecutive overruns

Bad arguments to a function are plain ``ValueError``.
"""

from __future__ import annotations

# the root and the bus's errors live at the bottom of the import graph (bus_adapters never
# imports simplugin); they are the same classes here
from bus_adapters.errors import ConfigError, DecodeError, SimPluginError, SourceError

__all__ = [
    "ConfigError",
    "ContextError",
    "DecodeError",
    "FrameBudgetExceeded",
    "SceneError",
    "ShaderError",
    "SimPluginError",
    "SourceError",
]


class SceneError(SimPluginError):
    pass


class ShaderError(SimPluginError):
    pass


class ContextError(SimPluginError):
    pass


class FrameBudgetExceeded(SimPluginError):
    pass
