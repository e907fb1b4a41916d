"""Time sources: the simulator host's clock and weather over CAN and serial.

``open_source(url, **options)`` picks the source by the URL's scheme:

=====================================  ==================================================
``can://INTERFACE/CHANNEL[?opts]``     CANaerospace over any python-can interface
``slcan://PORT[@BAUD][?opts]``         CANaerospace over an SLCAN (Lawicel) serial adapter
``serial://PORT[?baud=N&...]``         NMEA 0183 (any pyserial URL or device)
``replay://FILE[?speed=X&loop=true]``  a recording (NMEA text or a python-can log)
``stdin[?opts]`` or ``-``              NMEA 0183 lines on standard input (a pipe, a file)
``none[?rate=X]``                      no host: the clock free-runs
=====================================  ==================================================

``open_source(url, record=FILE)`` also writes the bus input to ``FILE`` as it arrives, in a
form ``replay://FILE`` plays back (:mod:`bus_adapters.record`: a python-can log for CAN, the
raw lines for NMEA).

Other schemes can be added with :func:`register_source` or the ``simplugin.sources`` entry
point group (``scheme = "package.module:Class"``). Every source is a
:class:`~bus_adapters.base.TimeSource`.
"""

from __future__ import annotations

import importlib
import logging
from collections.abc import Callable
from importlib.metadata import entry_points
from typing import Any

from .base import SourceCounters, TimeSource
from .updates import (
    DateUpdate,
    Decoded,
    HostStatus,
    RateUpdate,
    StatusReport,
    TimeUpdate,
    Update,
    WeatherUpdate,
)
from .urls import split_url

log = logging.getLogger(__name__)

__all__ = [
    "DateUpdate",
    "Decoded",
    "HostStatus",
    "RateUpdate",
    "SourceCounters",
    "StatusReport",
    "TimeSource",
    "TimeUpdate",
    "Update",
    "WeatherUpdate",
    "open_source",
    "register_source",
    "schemes",
    "source_class",
]

# scheme -> "module:Class", imported on first use
_REGISTRY: dict[str, str | Callable[..., TimeSource]] = {
    "can": "bus_adapters.can_source:CanSource",
    "slcan": "bus_adapters.can_source:CanSource",
    "serial": "bus_adapters.serial_source:NmeaSerialSource",
    "replay": "bus_adapters.replay:ReplaySource",
    "stdin": "bus_adapters.stdin_source:StdinSource",
    "none": "bus_adapters.null:NullSource",
}
_entry_points_loaded = False


def register_source(scheme: str, factory: str | Callable[..., TimeSource]) -> None:
    """Make ``scheme://...`` open with ``factory(url, **options)`` ("module:Class" or a callable)."""
    if not scheme.isidentifier():
        raise ValueError(f"bad scheme {scheme!r}")
    _REGISTRY[scheme] = factory


def _load_entry_points() -> None:
    global _entry_points_loaded
    if _entry_points_loaded:
        return
    _entry_points_loaded = True
    for ep in entry_points(group="simplugin.sources"):
        _REGISTRY.setdefault(ep.name, ep.value)


def schemes() -> list[str]:
    _load_entry_points()
    return sorted(_REGISTRY)


def _resolve(factory: str | Callable[..., TimeSource]) -> Callable[..., TimeSource]:
    if callable(factory):
        return factory
    module, _, name = factory.partition(":")
    factory_: Callable[..., TimeSource] = getattr(importlib.import_module(module), name)
    return factory_


def _scheme(url: str) -> str:
    if url == "-":  # standard input
        return "stdin"
    return url.partition("://")[0] if "://" in url else url.partition("?")[0]


def source_class(url: str) -> Callable[..., TimeSource]:
    """The class (or factory) that opens ``url``; its ``SETTINGS_OPTIONS`` say which
    ``[source]`` settings it takes. Raises ``ValueError`` for an unknown scheme."""
    _load_entry_points()
    factory = _REGISTRY.get(_scheme(url))
    if factory is None:
        raise ValueError(f"unknown time source {url!r}; schemes: {', '.join(schemes())}")
    return _resolve(factory)


def open_source(url: str, **options: Any) -> TimeSource:
    """Open the time source ``url`` names (see the module docstring).

    ``record=FILE``: also write the bus input to ``FILE`` (see the module docstring).
    Raises ``ValueError`` for a URL or option that makes no sense and
    :class:`simplugin.errors.SourceError` when the port cannot be opened (pass
    ``must_open=False`` to start in ``"reconnecting"`` and keep trying instead).
    """
    factory = source_class(url)
    scheme = _scheme(url)
    if scheme == "none":  # "none" or "none?rate=720": options in the query
        _, query = split_url("none://?" + url.partition("?")[2], "none")
        options = {**query, **options}
    record = options.pop("record", None)
    if not record:
        log.debug("opening time source %s", url)
        return factory(url, **options)
    from .record import recording_options

    options, recorder = recording_options(scheme, url, record, options)
    log.debug("opening time source %s, recording to %s", url, record)
    try:
        source = factory(url, **options)
    except BaseException:
        recorder.close()
        raise
    close = source.close

    def close_and_stop_recording(*args: Any, **kwargs: Any) -> None:
        try:
            close(*args, **kwargs)
        finally:
            recorder.close()

    source.close = close_and_stop_recording  # type: ignore[method-assign]
    return source
