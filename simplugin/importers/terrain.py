"""The ground's elevation, from the FlightGear ``.stg`` objects' elevations.

FlightGear places every ``.stg`` object on its own terrain, so the objects' elevations
sample that terrain (at LOWW 70 samples, 167.2-182.1 m, against apt.dat's field
elevation of 600 ft = 182.88 m). apt.dat itself has one elevation per airport (row 1)
and FlightGear's terrain files (``.btg``) are not read, so the ground is modelled as
the least-squares **plane** through the samples, in metres above the airport's apt.dat
elevation (the scene's y = 0, which the eyepoint conversion also uses: a host's MSL
altitude minus the field elevation). A plane keeps every ground triangle, painted line
and light exactly on the surface. The objects stand on that plane at their position
(snapped: the plane's residual at each object, reported as ``rms_m``/``max_m``, is
FlightGear's terrain relief the plane does not follow). Rules:

* no samples: flat at the apt.dat elevation (y = 0);
* one or two samples, or all on a line: flat at their mean elevation;
* a fitted slope over ``MAX_SLOPE`` (a plane through a few far-apart objects on hilly
  terrain): flat at the mean elevation, and said so in ``rule``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

MAX_SLOPE = 0.05  # 5 %: steeper than any airport


@dataclass
class Terrain:
    """Ground height ``y = a * east + b * north + c`` (metres above the apt.dat elevation)."""

    a: float = 0.0
    b: float = 0.0
    c: float = 0.0
    samples: int = 0
    rms_m: float = 0.0
    max_m: float = 0.0
    rule: str = "flat: no .stg elevations"

    def at(self, east, north):
        """Ground height at east/north metres (scalars or arrays)."""
        return self.a * np.asarray(east, float) + self.b * np.asarray(north, float) + self.c

    @property
    def normal(self) -> np.ndarray:
        """The ground's unit normal in glTF axes (+X east, +Y up, +Z south)."""
        n = np.array([-self.a, 1.0, self.b])
        return n / np.linalg.norm(n)

    @property
    def slope(self) -> float:
        return math.hypot(self.a, self.b)

    def to_json(self) -> dict:
        return {
            "plane": [round(self.a, 8), round(self.b, 8), round(self.c, 4)],
            "samples": self.samples,
            "rms_m": round(self.rms_m, 3),
            "max_m": round(self.max_m, 3),
            "rule": self.rule,
        }


def fit_terrain(en, elevation_m, datum_m: float) -> Terrain:
    """The ground plane through objects at east/north ``en`` (N, 2) with elevations
    ``elevation_m`` (N,), in metres above ``datum_m`` (the apt.dat elevation)."""
    en = np.asarray(en, float).reshape(-1, 2)
    z = np.asarray(elevation_m, float).reshape(-1) - datum_m
    if len(z) == 0:
        return Terrain()
    mean = float(z.mean())
    a = np.c_[en, np.ones(len(z))]
    if len(z) < 3 or np.linalg.matrix_rank(a - [*en.mean(axis=0), 0.0], tol=1.0) < 2:
        t = Terrain(c=mean, samples=len(z), rule="flat: fewer than 3 samples off one line")
    else:
        coef, *_ = np.linalg.lstsq(a, z, rcond=None)
        t = Terrain(float(coef[0]), float(coef[1]), float(coef[2]), len(z), rule="plane")
        if t.slope > MAX_SLOPE:
            t = Terrain(c=mean, samples=len(z), rule=f"flat: fitted slope {t.slope:.1%} too steep")
    r = z - t.at(en[:, 0], en[:, 1])
    t.rms_m = float(np.sqrt(np.mean(r**2)))
    t.max_m = float(np.abs(r).max())
    return t
