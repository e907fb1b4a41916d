"""Plain values that flow from the time source to the renderer once per frame.

:class:`Weather` and :func:`typical_weather` are the bus's values
(:mod:`bus_adapters.values`, the bottom of the import graph); :data:`WEATHERS` is the
renderer's own: the row order of the ambient texture. It names the same conditions as the
bus but its order is free: the wire codes are :mod:`bus_adapters.codes`, not this order.
"""

from __future__ import annotations

from bus_adapters.values import CONDITIONS, TYPICAL_VISIBILITY_M, Weather, typical_weather

WEATHERS = ("clear", "overcast", "rain", "snow", "fog")  # row order of the ambient texture

__all__ = [
    "CONDITIONS",
    "TYPICAL_VISIBILITY_M",
    "WEATHERS",
    "Weather",
    "texture_row",
    "typical_weather",
]


def texture_row(condition: str) -> int:
    """The ambient texture's row for a weather condition."""
    return WEATHERS.index(condition)
