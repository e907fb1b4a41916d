"""Generic geometry for what apt.dat places only as a point: windsocks (row 19) and
aerodrome beacons (row 18).

The file gives a position (and for a windsock whether it is lit, for a beacon its type),
no shape, so every windsock and every beacon is the same generic model, built here in
glTF axes (+X east, +Y up, -Z north) with its foot at the origin:

* **windsock**: a 6 m mast (grey) with a 3.6 m sock (5 bands, orange and white, ICAO
  Annex 14 5.1.1) streaming horizontally along model -Z from the mast head; the scene
  turns it to stream along the airport's longest runway (the file has no wind). A lit
  windsock's light point is at the mast head (``WINDSOCK_LIGHT_M``).
* **beacon**: a 19 m mast with a 1 m lamp housing on top; the rotating light point is
  at ``BEACON_LIGHT_M``. Its beams' colours follow the row 18 type (:data:`BEACON_BEAMS`).

Each model is a dict of sRGB colour -> :class:`MeshBuilder`; the importer turns the
colours into swatches of its texture pages (as it does for untextured AC3D materials).
"""

from __future__ import annotations

import numpy as np

from ..scene.airport.geometry import MeshBuilder

REGION = (0.0, 0.0, 1.0, 1.0)  # texture coordinates are replaced by the swatch's
ORANGE = (232, 88, 24)
WHITE = (236, 236, 230)
GREY = (150, 152, 155)
DARK = (58, 60, 64)

WINDSOCK_MAST_M = 6.0
WINDSOCK_LIGHT_M = WINDSOCK_MAST_M + 0.3
BEACON_MAST_M = 19.0
BEACON_LIGHT_M = BEACON_MAST_M + 1.3  # above the 1 m housing

# row 18 beacon type -> beams (linear colour, phase in degrees), 12 rpm
_W, _G, _Y = (1.0, 0.95, 0.88), (0.15, 1.0, 0.4), (1.0, 0.8, 0.1)
BEACON_BEAMS = {
    1: ((_W, 0.0), (_G, 180.0)),  # civil land airport: white and green
    2: ((_W, 0.0), (_Y, 180.0)),  # seaplane base: white and yellow
    3: ((_W, 0.0), (_Y, 120.0), (_G, 240.0)),  # heliport: white, yellow, green
    4: ((_W, 0.0), (_W, 20.0), (_G, 180.0)),  # military: split white, green
}

Parts = dict[tuple[int, int, int], MeshBuilder]

# local -Z (a tube's axis) -> +Y: stands a tube up
_UP = np.array([[1, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]], float)


def _mast(parts: Parts, colour, height: float, r0: float, r1: float, segments: int) -> None:
    t = MeshBuilder()
    t.tube([(0.0, 0.0, r0, r0), (-height, 0.0, r1, r1)], segments, REGION)
    parts.setdefault(colour, MeshBuilder()).extend(t, _UP)


def windsock() -> Parts:
    parts: Parts = {}
    _mast(parts, GREY, WINDSOCK_MAST_M, 0.09, 0.06, 6)
    y = WINDSOCK_MAST_M - 0.35
    radii = np.linspace(0.45, 0.2, 6)
    band = 3.6 / 5
    for k in range(5):  # bands from the mast: orange, white, orange, white, orange
        colour = ORANGE if k % 2 == 0 else WHITE
        b = parts.setdefault(colour, MeshBuilder())
        z0, z1 = -k * band, -(k + 1) * band
        cap = REGION if k == 4 else None
        b.tube([(z0, y, radii[k], radii[k]), (z1, y, radii[k + 1], radii[k + 1])], 10, REGION, cap)
    return parts


def beacon() -> Parts:
    parts: Parts = {}
    _mast(parts, WHITE, BEACON_MAST_M, 0.9, 0.35, 4)
    t = MeshBuilder()
    t.tube(
        [(-BEACON_MAST_M, 0.0, 0.45, 0.45), (-(BEACON_MAST_M + 1.0), 0.0, 0.45, 0.45)],
        8,
        REGION,
        cap_front=REGION,
    )
    parts.setdefault(DARK, MeshBuilder()).extend(t, _UP)
    return parts
