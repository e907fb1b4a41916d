"""The lamp-pool bake: light of point lamps on flat ground, for the night textures.

A lamp of luminous intensity ``I`` (the same in every downward direction) at height
``h`` above the ground gives, at a ground point a distance ``d`` away, the irradiance

    E = I * cos(theta) / d**2 = I * h / d**3,      d**2 = h**2 + r**2

(inverse-square fall-off times the cosine of the angle of incidence on the horizontal
ground; ``r`` is the horizontal distance). Directly under the lamp ``E = I / h**2``, the
maximum; at ``r`` it is ``E(0) * (h**2 / (h**2 + r**2)) ** 1.5``.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Lamp:
    """A point lamp: world ``x`` (east) and ``z`` (south), ``height`` above the ground (m),
    ``intensity`` (any consistent unit, e.g. cd) and a linear RGB ``colour`` multiplier."""

    x: float
    z: float
    height: float
    intensity: float
    colour: tuple[float, float, float] = (1.0, 1.0, 1.0)


def bake_lamp_pools(
    ground_extent: Sequence[float],
    resolution: Sequence[int],
    lamps: Iterable[Lamp],
) -> np.ndarray:
    """Irradiance of ``lamps`` on the ground rectangle, sampled at texel centres.

    ``ground_extent`` is ``(x0, z0, x1, z1)`` in world metres; ``resolution`` is
    ``(width, height)`` in texels. Returns ``(height, width, 3)`` float64 (linear RGB:
    ``E`` times each lamp's colour), row 0 along ``z0`` and column 0 along ``x0`` (with
    ``z0 < z1`` row 0 is the north edge: the texture reads like a map).
    """
    x0, z0, x1, z1 = (float(v) for v in ground_extent)
    w, h = (int(v) for v in resolution)
    if w <= 0 or h <= 0:
        raise ValueError(f"resolution must be positive, got {resolution!r}")
    if x1 == x0 or z1 == z0:
        raise ValueError(f"ground_extent is empty: {ground_extent!r}")
    xs = x0 + (np.arange(w) + 0.5) * (x1 - x0) / w
    zs = z0 + (np.arange(h) + 0.5) * (z1 - z0) / h
    out = np.zeros((h, w, 3), np.float64)
    for lamp in lamps:
        if lamp.height <= 0:
            raise ValueError(f"lamp height must be positive: {lamp!r}")
        dx2 = (xs - lamp.x) ** 2
        dz2 = (zs - lamp.z) ** 2
        d2 = dz2[:, None] + dx2[None, :] + lamp.height**2
        e = lamp.intensity * lamp.height / (d2 * np.sqrt(d2))
        out += e[:, :, None] * np.asarray(lamp.colour, np.float64)[None, None, :]
    return out


# --------------------------------------------------------------------------- light points
