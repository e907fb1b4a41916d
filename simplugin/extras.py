"""Optional dependencies, installed as extras (``pip install 'simplugin[build,plots]'``).

``run``, ``demo``, ``render`` and ``monitor`` need none of them. :func:`need` imports a
module and, where it is missing, raises :class:`MissingExtra` (a ConfigError: exit 2) with
one line naming the extra to install.

=======  ==========================  ==================================================
extra    packages                    for
=======  ==========================  ==================================================
build    scipy, trimesh              build-airport; LOD deviations a file does not state
plots    matplotlib                  --plot / [report] plot, bake-ambient's plot, figures
video    imageio, imageio-ffmpeg     timelapse -o day.mp4
test     pytest, hypothesis, ...     the test suite (pynmea2 is its NMEA oracle)
=======  ==========================  ==================================================
"""

from __future__ import annotations

import importlib
from types import ModuleType

from .errors import ConfigError

EXTRAS = {"scipy": "build", "trimesh": "build", "matplotlib": "plots", "imageio": "video"}


class MissingExtra(ConfigError):
    """An optional dependency is not installed (names the extra)."""


def available(module: str) -> bool:
    try:
        importlib.import_module(module)
    except ImportError:
        return False
    return True


def need(module: str, purpose: str) -> ModuleType:
    """``module``, imported; :class:`MissingExtra` naming its extra if it is not installed."""
    try:
        return importlib.import_module(module)
    except ImportError:
        extra = EXTRAS.get(module.partition(".")[0], "")
        hint = f"pip install 'simplugin[{extra}]'" if extra else f"pip install {module}"
        raise MissingExtra(
            f"{purpose} needs {module.partition('.')[0]}, in the {extra!r} extra: {hint}"
        ) from None
