"""sRGB <-> linear (IEC 61966-2-1), the one colour convention of the project.

Textures (day and night, as glTF says for base-colour and emissive) are stored
sRGB-encoded. The GPU decodes them to linear when it samples them (sRGB texture
formats); lighting (Eq. 5) and the day/night blend (Eq. 6) happen in linear light;
the fragment shader encodes to sRGB once, at the very end. The numpy oracle in
:mod:`simplugin.lighting` follows the same steps with these functions.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray


def srgb_to_linear(c: ArrayLike) -> NDArray[np.float64]:
    """sRGB-encoded values in [0, 1] -> linear light."""
    c = np.asarray(c, dtype=np.float64)
    return np.asarray(np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4), np.float64)


def linear_to_srgb(c: ArrayLike) -> NDArray[np.float64]:
    """Linear light -> sRGB-encoded values in [0, 1] (clamped first)."""
    c = np.clip(np.asarray(c, dtype=np.float64), 0.0, 1.0)
    out = np.where(c <= 0.0031308, c * 12.92, 1.055 * np.power(c, 1.0 / 2.4) - 0.055)
    return np.asarray(out, np.float64)


def u8_to_linear(img: ArrayLike) -> NDArray[np.float64]:
    """uint8 sRGB image -> float64 linear."""
    return srgb_to_linear(np.asarray(img, dtype=np.float64) / 255.0)


def linear_to_u8(c: ArrayLike) -> NDArray[np.uint8]:
    """Linear light -> uint8 sRGB (round to nearest)."""
    return np.round(linear_to_srgb(c) * 255.0).astype(np.uint8)
