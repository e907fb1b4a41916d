"""The root of the error tree and the errors the bus raises (re-exported by
:mod:`simplugin.errors`, which documents the whole tree and adds the renderer's).

They live here, at the bottom, so that ``bus_adapters`` never imports ``simplugin`` and
both packages still raise into one tree rooted at :class:`SimPluginError`.
"""

from __future__ import annotations


class SimPluginError(Exception):
    """Root of every error simplugin raises on purpose."""


class ConfigError(SimPluginError):
    pass


class SourceError(SimPluginError):
    pass


class DecodeError(SourceError):
    pass
