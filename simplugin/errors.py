"""The error tree. Everything simplugin raises on purpose derives from one root::

    SimPluginError
    ├── ConfigError          bad settings file, key or value (names the key)
    ├── SceneError           scene file missing, corrupt, unsafe or too big (names the file)
    ├── ShaderError          GLSL compile/link failure (names file and line)
    ├── ContextError         no OpenGL context could be made or attached
    ├── SourceError          a time source could not be opened or failed (chained with ``from``)
    │   ├── NoValidInput     ``monitor``: input came, and every message of it was rejected
    │   └── DecodeError      one frame/sentence could not be decoded (counted, never raised
    │                        into the frame loop)
    └── FrameBudgetExceeded  ``strict`` budget policy: too many consecutive overruns

Bad arguments to a function are plain ``ValueError``.

Exit codes of the ``simplugin`` command (the same in every sub-command; README "Exit codes"):

====  ==================================================================================
0     success
1     an internal error (a bug: the traceback is printed)
2     usage or configuration: bad arguments, settings file, output path (ConfigError)
3     time source: cannot be opened, a bad source URL or option (SourceError)
4     scene: missing, corrupt, unsafe or over a limit (SceneError)
5     frame budget failed under ``--budget-policy strict`` (FrameBudgetExceeded)
6     OpenGL: no context, or a shader failed to build (ContextError, ShaderError)
7     ``monitor``: the source sent input and every message was rejected (NoValidInput)
130   stopped by SIGINT (Ctrl-C), SIGTERM or SIGHUP, after writing the report
====  ==================================================================================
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
    "NoValidInput",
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


class NoValidInput(SourceError):
    """Input arrived and none of it could be used (a wrong baud rate, protocol or DBC)."""


EXIT_OK = 0
EXIT_INTERNAL = 1
EXIT_USAGE = 2
EXIT_SOURCE = 3
EXIT_SCENE = 4
EXIT_BUDGET = 5
EXIT_GL = 6
EXIT_NO_VALID_INPUT = 7
EXIT_INTERRUPTED = 130

_EXIT_BY_CLASS = (
    (NoValidInput, EXIT_NO_VALID_INPUT),
    (FrameBudgetExceeded, EXIT_BUDGET),
    (SceneError, EXIT_SCENE),
    (SourceError, EXIT_SOURCE),
    (ContextError, EXIT_GL),
    (ShaderError, EXIT_GL),
    (ConfigError, EXIT_USAGE),
)


def exit_code(exc: BaseException) -> int:
    """The documented exit code for an error (see the module docstring)."""
    if isinstance(exc, KeyboardInterrupt):
        return EXIT_INTERRUPTED
    for cls, code in _EXIT_BY_CLASS:
        if isinstance(exc, cls):
            return code
    return EXIT_USAGE if isinstance(exc, SimPluginError) else EXIT_INTERNAL
