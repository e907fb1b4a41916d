"""Painting helpers for the generated textures: a bitmap font, noise, light glows,
the night-texture composition and image encoding. Everything is deterministic."""

from __future__ import annotations

import io
from collections.abc import Iterable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from PIL import Image, ImageDraw

from ...colour import linear_to_u8, u8_to_linear

SIZE = 1024  # every texture of the generated airport is SIZE x SIZE

# 5x7 block glyphs (runway designators, stand and gate numbers, signs)
_GLYPHS = {
    "0": "01110 10001 10011 10101 11001 10001 01110",
    "1": "00100 01100 00100 00100 00100 00100 01110",
    "2": "01110 10001 00001 00010 00100 01000 11111",
    "3": "11110 00001 00001 01110 00001 00001 11110",
    "4": "00010 00110 01010 10010 11111 00010 00010",
    "5": "11111 10000 11110 00001 00001 10001 01110",
    "6": "00110 01000 10000 11110 10001 10001 01110",
    "7": "11111 00001 00010 00100 01000 01000 01000",
    "8": "01110 10001 10001 01110 10001 10001 01110",
    "9": "01110 10001 10001 01111 00001 00010 01100",
    "A": "01110 10001 10001 11111 10001 10001 10001",
    "B": "11110 10001 10001 11110 10001 10001 11110",
    "C": "01110 10001 10000 10000 10000 10001 01110",
    "D": "11110 10001 10001 10001 10001 10001 11110",
    "E": "11111 10000 10000 11110 10000 10000 11111",
    "F": "11111 10000 10000 11110 10000 10000 10000",
    "G": "01110 10001 10000 10111 10001 10001 01111",
    "H": "10001 10001 10001 11111 10001 10001 10001",
    "I": "01110 00100 00100 00100 00100 00100 01110",
    "K": "10001 10010 10100 11000 10100 10010 10001",
    "L": "10000 10000 10000 10000 10000 10000 11111",
    "M": "10001 11011 10101 10101 10001 10001 10001",
    "N": "10001 11001 10101 10011 10001 10001 10001",
    "O": "01110 10001 10001 10001 10001 10001 01110",
    "P": "11110 10001 10001 11110 10000 10000 10000",
    "R": "11110 10001 10001 11110 10100 10010 10001",
    "S": "01111 10000 10000 01110 00001 00001 11110",
    "T": "11111 00100 00100 00100 00100 00100 00100",
    "U": "10001 10001 10001 10001 10001 10001 01110",
    "V": "10001 10001 10001 10001 10001 01010 00100",
    "W": "10001 10001 10001 10101 10101 10101 01010",
    "X": "10001 10001 01010 00100 01010 10001 10001",
    "Y": "10001 10001 01010 00100 00100 00100 00100",
    "Z": "11111 00001 00010 00100 01000 10000 11111",
    "-": "00000 00000 00000 11111 00000 00000 00000",
    " ": "00000 00000 00000 00000 00000 00000 00000",
}


def text_width(text: str, cell: float) -> float:
    return len(text) * 6 * cell - cell


def draw_text(
    draw: ImageDraw.ImageDraw,
    x: float,
    y: float,
    text: str,
    cell: float,
    fill: Any,
    cell_h: float | None = None,
) -> None:
    """Block text, top-left at (x, y), each glyph pixel ``cell`` wide (``cell_h`` tall)."""
    ch = cell if cell_h is None else cell_h
    for i, c in enumerate(text.upper()):
        rows = _GLYPHS[c].split()
        gx = x + i * 6 * cell
        for r, row in enumerate(rows):
            for k, bit in enumerate(row):
                if bit == "1":
                    draw.rectangle(
                        [gx + k * cell, y + r * ch, gx + (k + 1) * cell - 1, y + (r + 1) * ch - 1],
                        fill=fill,
                    )


def value_noise(rng: np.random.Generator, shape: tuple[int, int], cells: int) -> np.ndarray:
    """Smooth noise in [0, 1]: a ``cells`` x ``cells`` random grid, bilinearly upsampled."""
    g = rng.random((cells + 1, cells + 1))
    h, w = shape
    ys = np.linspace(0, cells, h, endpoint=False) + 0.5 * cells / h
    xs = np.linspace(0, cells, w, endpoint=False) + 0.5 * cells / w
    y0, x0 = np.floor(ys).astype(int), np.floor(xs).astype(int)
    fy, fx = (ys - y0)[:, None], (xs - x0)[None, :]
    fy, fx = fy * fy * (3 - 2 * fy), fx * fx * (3 - 2 * fx)
    y1, x1 = np.minimum(y0 + 1, cells), np.minimum(x0 + 1, cells)
    a = g[y0][:, x0] * (1 - fx) + g[y0][:, x1] * fx
    b = g[y1][:, x0] * (1 - fx) + g[y1][:, x1] * fx
    out: np.ndarray = a * (1 - fy) + b * fy
    return out


def fractal_noise(
    rng: np.random.Generator, shape: tuple[int, int], base: int = 8, octaves: int = 4
) -> np.ndarray:
    out = np.zeros(shape)
    amp, tot = 1.0, 0.0
    for o in range(octaves):
        out += amp * value_noise(rng, shape, base * 2**o)
        tot += amp
        amp *= 0.5
    return out / tot


def add_glows(
    light: np.ndarray,
    points: Iterable[tuple[float, float]],
    colour: ArrayLike,
    core: float,
    sigma: float,
    peak: float = 1.0,
) -> None:
    """Add light spots to a linear (H, W, 3) image in place: a bright disc of radius
    ``core`` px plus a gaussian halo of ``sigma`` px, at each (x, y) pixel position."""
    h, w = light.shape[:2]
    col = np.asarray(colour, float)
    rad = int(np.ceil(max(core, 3 * sigma))) + 1
    for x, y in points:
        xi0, xi1 = max(int(x) - rad, 0), min(int(x) + rad + 1, w)
        yi0, yi1 = max(int(y) - rad, 0), min(int(y) + rad + 1, h)
        if xi0 >= xi1 or yi0 >= yi1:
            continue
        yy, xx = np.mgrid[yi0:yi1, xi0:xi1]
        d2 = (xx + 0.5 - x) ** 2 + (yy + 0.5 - y) ** 2
        val = 0.35 * np.exp(-d2 / (2 * sigma * sigma)) + (d2 <= core * core) * 1.0
        light[yi0:yi1, xi0:xi1] += peak * val[..., None] * col


def compose_night(
    day: np.ndarray, illumination: float | np.ndarray, emission: np.ndarray | None = None
) -> np.ndarray:
    """Night texture (uint8 sRGB RGBA) = day albedo x illumination + emission, in linear light.

    ``illumination`` is a scalar or (H, W, 3) linear multiplier (night ambient plus baked
    lamp light), ``emission`` a (H, W, 3) linear image of the object's own lights."""
    lin = u8_to_linear(day[..., :3]) * illumination
    if emission is not None:
        lin = lin + emission
    out = np.empty(day.shape[:2] + (4,), np.uint8)
    out[..., :3] = linear_to_u8(lin)
    out[..., 3] = 255
    return out


def to_rgba(img: Image.Image | np.ndarray) -> np.ndarray:
    arr = np.asarray(img.convert("RGB") if isinstance(img, Image.Image) else img, np.uint8)
    if arr.shape[2] == 4:
        rgba: np.ndarray = arr.copy()
        return rgba
    out = np.empty(arr.shape[:2] + (4,), np.uint8)
    out[..., :3] = arr
    out[..., 3] = 255
    return out


def encode(img: np.ndarray, fmt: str) -> tuple[bytes, str]:
    """Encode an RGBA uint8 image: ``"png"`` (lossless) or ``"jpeg"`` (for noisy albedo)."""
    pil = Image.fromarray(np.ascontiguousarray(img[..., :3]), "RGB")
    buf = io.BytesIO()
    if fmt == "jpeg":
        pil.save(buf, format="JPEG", quality=90, subsampling=0, optimize=True)
        return buf.getvalue(), "image/jpeg"
    pil.save(buf, format="PNG", optimize=False, compress_level=6)
    return buf.getvalue(), "image/png"


def lin(c: ArrayLike) -> np.ndarray:
    """sRGB uint8 triple -> linear floats."""
    return u8_to_linear(np.asarray(c, float))
