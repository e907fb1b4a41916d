"""The static layer's light: every lighting value its programs read, as one vector, and
the tolerance within which a kept layer still holds (render/staticlayer.py)."""

from __future__ import annotations

import numpy as np

# the largest change of any lighting value (linear colour, unit vector component, Eq. 6
# weight, the moon's phase; the fog's extinction per km and its top in km) that keeps the layer
LIGHT_TOLERANCE = 2.5e-4

# the first values of lighting_signature: those the scene program reads (the Eq. 6 weight,
# the fog, the moon's phase; Ipa, the sun's direction, Ipd, Ips, the fog's colour, the
# moonlight); the rest (the sky's colours and table) only the sky pass reads
SCENE_VALUES = 4 + 6 * 3


def lighting_signature(li, w: float, ipa) -> np.ndarray:
    """Every lighting value the scene and sky programs read, as one float64 vector:
    compared with :data:`LIGHT_TOLERANCE` to decide whether a kept layer still holds."""
    parts = [
        (w, li.fog_beta * 1000.0, li.fog_top_m / 1000.0, li.moon_phase),
        ipa,
        li.sun_dir,
        li.ipd,
        li.ips,
        li.fog_colour,
        li.moon_ambient,
        li.zenith,
        li.horizon,
        li.ground,
        li.sun_colour,
        li.moon_dir,
        li.moon_colour,
    ]
    vec = np.concatenate([np.asarray(p, np.float64).ravel() for p in parts])
    if li.sky is not None:
        vec = np.concatenate([vec, np.asarray(li.sky, np.float64).ravel()])
    return vec
