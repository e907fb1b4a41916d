"""Approach lighting systems by the apt.dat runway end's approach-light code.

The 1000 layout gives each runway end one code (row 100, the field after the markings):

====  ==========  ===========================================================
code  system      drawn here (distances before the threshold)
====  ==========  ===========================================================
0     none        nothing
1     ALSF-I      5-light barrettes every 100 ft to 2,400 ft, a 1,000 ft
                  crossbar, a red terminating bar at 200 ft
2     ALSF-II     barrettes every 100 ft to 2,400 ft, crossbars at 500 and
                  1,000 ft, red side-row barrettes to 1,000 ft
3     Calvert     ICAO CAT I: barrettes every 30 m to 900 m, crossbars every
                  150 m widening outwards
4     Calvert II  CAT I + red side-row barrettes to 270 m (ILS CAT II/III)
5     SSALR       barrettes every 200 ft to 1,400 ft, 1,000 ft crossbar,
                  runway alignment lights (RAIL) 1,600-2,400 ft
6     SSALF       barrettes every 200 ft to 1,400 ft, 1,000 ft crossbar
7     SALS        barrettes every 100 ft to 1,500 ft, 1,000 ft crossbar
8     MALSR       as SSALR
9     MALSF       as SSALF
10    MALS        as SSALF
11    ODALS       5 single lights every 300 ft to 1,500 ft and 2 beside the
                  threshold
12    RAIL        single lights every 200 ft from 1,400 to 2,400 ft
====  ==========  ===========================================================

Proportions follow FAA AC 150/5340-30 and ICAO Annex 14 (a barrette is 5 lights
across ~4.3 m); the pattern is generic: no site survey is in the file. Sequenced
flashers cannot flash in the light-point format (only a rotating beam), so they are
drawn steady where they stand alone (RAIL) and not duplicated where a barrette stands.
"""

from __future__ import annotations

import numpy as np

FT = 0.3048
WHITE = (1.0, 0.93, 0.75)
RED = (1.0, 0.12, 0.08)

NAMES = {
    0: "none",
    1: "ALSF-I",
    2: "ALSF-II",
    3: "Calvert",
    4: "Calvert ILS CAT II/III",
    5: "SSALR",
    6: "SSALF",
    7: "SALS",
    8: "MALSR",
    9: "MALSF",
    10: "MALS",
    11: "ODALS",
    12: "RAIL",
}

Point = tuple[float, float, tuple[float, float, float]]  # s before threshold, t right, colour


def _row(s: float, half: float, step: float, colour=WHITE, centre: float = 0.0) -> list[Point]:
    """Lights across the approach at ``s``: from ``centre - half`` to ``centre + half``."""
    n = int(round(2 * half / step))
    return [(s, centre - half + k * step, colour) for k in range(n + 1)]


def _barrettes(s0: float, s1: float, step: float) -> list[Point]:
    """Centre-line barrettes (5 lights across 4.3 m) every ``step`` from s0 to s1."""
    out: list[Point] = []
    for s in np.arange(s0, s1 + 1e-6, step):
        out += _row(float(s), 2.15, 1.075)
    return out


def _singles(s0: float, s1: float, step: float) -> list[Point]:
    return [(float(s), 0.0, WHITE) for s in np.arange(s0, s1 + 1e-6, step)]


def _side_rows(s0: float, s1: float, step: float, inner: float) -> list[Point]:
    """Red side-row barrettes (3 lights) on both sides, from ``inner`` outwards."""
    out: list[Point] = []
    for s in np.arange(s0, s1 + 1e-6, step):
        for sign in (-1.0, 1.0):
            out += [(float(s), sign * (inner + k * 1.5), RED) for k in range(3)]
    return out


def _alsf1() -> list[Point]:
    return (
        _barrettes(100 * FT, 2400 * FT, 100 * FT)
        + _row(1000 * FT, 15.0, 1.5)
        + _row(200 * FT, 2.6, 1.3, RED, centre=-5.5)
        + _row(200 * FT, 2.6, 1.3, RED, centre=5.5)
    )


def _alsf2() -> list[Point]:
    return (
        _barrettes(100 * FT, 2400 * FT, 100 * FT)
        + _row(500 * FT, 7.6, 1.5)
        + _row(1000 * FT, 15.0, 1.5)
        + _side_rows(100 * FT, 1000 * FT, 100 * FT, 11.0)
    )


def _calvert() -> list[Point]:
    out = _barrettes(30.0, 900.0, 30.0)
    for k, half in enumerate((6.0, 15.0, 18.0, 21.0, 24.0)):
        out += _row(150.0 * (k + 1), half, 1.5)
    return out


def _calvert2() -> list[Point]:
    return _calvert() + _side_rows(30.0, 270.0, 30.0, 9.0)


def _ssal(rail: bool) -> list[Point]:
    out = _barrettes(200 * FT, 1400 * FT, 200 * FT) + _row(1000 * FT, 10.0, 1.5)
    if rail:
        out += _singles(1600 * FT, 2400 * FT, 200 * FT)
    return out


def _sals() -> list[Point]:
    return _barrettes(100 * FT, 1500 * FT, 100 * FT) + _row(1000 * FT, 10.0, 1.5)


def _odals(width: float) -> list[Point]:
    side = [(0.0, -(width / 2 + 12.0), WHITE), (0.0, width / 2 + 12.0, WHITE)]
    return _singles(300 * FT, 1500 * FT, 300 * FT) + side


def _rail() -> list[Point]:
    return _singles(1400 * FT, 2400 * FT, 200 * FT)


_SYSTEMS = {
    1: _alsf1,
    2: _alsf2,
    3: _calvert,
    4: _calvert2,
    5: lambda: _ssal(True),
    6: lambda: _ssal(False),
    7: _sals,
    8: lambda: _ssal(True),
    9: lambda: _ssal(False),
    10: lambda: _ssal(False),
    12: _rail,
}


def approach_points(code: int, runway_width: float) -> list[Point] | None:
    """The lights of approach-light system ``code`` in the threshold's frame: ``(s, t,
    colour)`` with ``s`` metres before the threshold and ``t`` metres right of the
    centre line seen on the approach. ``[]`` for code 0, ``None`` for an unknown code."""
    if code == 0:
        return []
    if code == 11:
        return _odals(runway_width)
    make = _SYSTEMS.get(code)
    return None if make is None else make()
