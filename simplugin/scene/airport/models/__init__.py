"""Meshes of the airport's objects: buildings, masts, jet bridges, aircraft, vehicles.

Models are built in their own frame with the nose along local -Z, +Y up, +X to
starboard, and placed with :func:`geometry.placement`. The package: ``buildings``,
``airliners``, ``vehicles``; everything is re-exported here (``from . import models as M``).
"""

from __future__ import annotations

from .airliners import AIRCRAFT_DETAIL, AIRCRAFT_TYPES, aircraft
from .buildings import (
    block,
    hangars_and_sheds,
    jet_bridges,
    masts,
    street_lamps,
    terminal,
    tower,
    wall,
)
from .vehicles import VEHICLE_DIMS, cars, cars_single, vehicle

__all__ = [
    "AIRCRAFT_DETAIL",
    "AIRCRAFT_TYPES",
    "VEHICLE_DIMS",
    "aircraft",
    "block",
    "cars",
    "cars_single",
    "hangars_and_sheds",
    "jet_bridges",
    "masts",
    "street_lamps",
    "terminal",
    "tower",
    "vehicle",
    "wall",
]
