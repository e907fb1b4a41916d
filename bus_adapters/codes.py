"""Code tables on the wire, owned by the bus: what number a host sends for what.

The weather condition code is the same in CANaerospace (message 1300's ``condition`` byte)
and in NMEA ``$PSIMW`` (a digit in place of the name). It is a fixed table, independent of
the order of the ambient texture's rows (:data:`simplugin.state.WEATHERS`): reordering the
texture cannot change what a host's 2 means (tests/test_architecture.py).
"""

from __future__ import annotations

WEATHER_CODES: dict[str, int] = {"clear": 0, "overcast": 1, "rain": 2, "snow": 3, "fog": 4}
WEATHER_BY_CODE: dict[int, str] = {code: name for name, code in WEATHER_CODES.items()}
