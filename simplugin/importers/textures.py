"""Texture pages of an imported airport: the FlightGear model textures packed into
square pages, colour swatches for untextured materials, and the ground classes' day and
night layers.

The renderer keeps one texture array per day/night with every layer the same size, so
the importer packs what it has into few square pages of ``texture_size``:

* ``grass``, ``asphalt``, ``concrete``, ``shoulder``, ``paint_white``, ``paint_yellow``:
  one layer each, covering the whole airport extent (the night layers carry the baked
  lamp pools and light strings).
* ``models_N``: the FlightGear model textures, each resampled to fit a page (at most
  ``texture_size`` per side, powers of two) and packed in columns; untextured AC
  materials and the generic models' colours become small swatches in the same pages.
* ``aircraft``: the procedural aircraft atlas.

Night textures, in linear light: ground = albedo x (night ambient + lamp pools) + light
glows; a model texture ``X.png`` with ``X_LIT.png`` beside it (case-insensitive) = albedo
x night ambient + the ``_LIT`` light map; without ``_LIT`` = albedo x night ambient only;
objects lit by an ``emission`` material animation in their ``.xml`` (lamp heads) = the
day texture itself.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from PIL import Image

from ..errors import SimPluginError
from ..scene.airport.ground import NIGHT_AMBIENT
from ..scene.airport.lamps import Lamp, bake_lamp_pools
from ..scene.airport.paint import add_glows, compose_night, fractal_noise
from .layout import Layout


class AirportImportError(SimPluginError):
    """The import failed (bad texture, unreadable model ...)."""


GROUND_DAY = {  # sRGB albedo, noise amplitude
    "grass": ((78, 104, 52), 0.28),
    "asphalt": ((72, 73, 76), 0.12),
    "concrete": ((148, 146, 140), 0.10),
    "shoulder": ((96, 94, 86), 0.15),
    "paint_white": ((222, 222, 216), 0.04),
    "paint_yellow": ((214, 170, 40), 0.04),
}
# peak of a light's glow in the ground's night texture, by kind (the light points drawn
# by the renderer carry the lights themselves; the glow is their spill on the pavement)
GLOW = {
    "taxiway_centre": 0.05,
    "taxiway_edge": 0.06,
    "hold_short": 0.05,
    "runway_guard": 0.05,
    "ils_critical": 0.05,
    "runway_centre": 0.08,
    "tdz": 0.08,
    "runway_edge": 0.2,
    "threshold": 0.2,
    "runway_end": 0.2,
    "approach": 0.25,
    "apron_flood": 0.0,
    "obstruction": 0.0,
    "beacon": 0.0,
}


# -- images


def _load_image(path: Path) -> np.ndarray:
    try:
        with Image.open(path) as im:
            im.load()
            return np.asarray(im.convert("RGBA"))
    except (OSError, ValueError, Image.DecompressionBombError) as exc:
        raise AirportImportError(f"{path}: texture cannot be decoded ({exc})") from None


def _lit_for(tex: Path) -> Path | None:
    want = (tex.stem + "_LIT" + tex.suffix).lower()
    try:
        for p in tex.parent.iterdir():
            if p.name.lower() == want:
                return p
    except OSError:
        return None
    return None


def _pow2_floor(n: int) -> int:
    return 1 << max(0, int(math.floor(math.log2(max(1, n)))))


def _fit(img: np.ndarray, w: int, h: int) -> np.ndarray:
    if img.shape[1] == w and img.shape[0] == h:
        return img
    return np.asarray(Image.fromarray(img, "RGBA").resize((w, h), Image.Resampling.LANCZOS))


class Atlas:
    """Column packing of textures into square pages (``size`` x ``size``)."""

    def __init__(self, size: int):
        self.size = size
        self.items: dict = {}  # key -> (page, x, y, w, h)
        self.pages: list[list] = []  # page -> columns [x, w, used_h]
        self.images: list[tuple] = []  # (key, day, night, page, x, y)

    def add(self, key, day: np.ndarray, night) -> None:
        """Place a texture. ``night`` is an image, or a function of the day image
        resampled to its cell (the night is composed at the cell's size: cheaper)."""
        if key in self.items:
            return
        s = self.size
        w = min(_pow2_floor(day.shape[1]), s)
        h = min(_pow2_floor(day.shape[0]), s)
        day = _fit(day, w, h)
        night = night(day) if callable(night) else _fit(night, w, h)
        for pi, cols in enumerate(self.pages):
            for col in cols:
                if col[1] >= w and s - col[2] >= h:
                    self._place(key, day, night, pi, col[0], col[2], w, h)
                    col[2] += h
                    return
            x_next = sum(c[1] for c in cols)
            if s - x_next >= w:
                cols.append([x_next, w, h])
                self._place(key, day, night, pi, x_next, 0, w, h)
                return
        self.pages.append([[0, w, h]])
        self._place(key, day, night, len(self.pages) - 1, 0, 0, w, h)

    def _place(self, key, day, night, page, x, y, w, h):
        self.items[key] = (page, x, y, w, h)
        self.images.append((key, day, night, page, x, y))

    def page_images(self):
        s = self.size
        out = []
        for pi in range(len(self.pages)):
            d = np.zeros((s, s, 4), np.uint8)
            n = np.zeros((s, s, 4), np.uint8)
            d[..., 3] = n[..., 3] = 255
            for _key, day, night, page, x, y in self.images:
                if page == pi:
                    d[y : y + day.shape[0], x : x + day.shape[1]] = day
                    n[y : y + night.shape[0], x : x + night.shape[1]] = night
            out.append((d, n))
        return out

    def remap(self, key, uv: np.ndarray) -> tuple[int, np.ndarray]:
        """Page and atlas UVs (v = 0 at the bottom) of per-corner UVs of whole triangles."""
        page, x, y, w, h = self.items[key]
        s = self.size
        t = uv.reshape(-1, 3, 2)
        shift = np.floor(t.min(axis=1, keepdims=True) + 1e-6)  # wrap each triangle into [0, 1)
        t = np.clip(t - shift, 0.0, 1.0)
        u = x / s + t[..., 0] * (w / s)
        v = 1.0 - (y + h) / s + t[..., 1] * (h / s)
        return page, np.stack([u, v], axis=-1).reshape(-1, 2)


def _ground_day(rng, kind: str, q: int) -> np.ndarray:
    col, amp = GROUND_DAY[kind]
    noise = fractal_noise(rng, (q, q), base=16, octaves=4)
    img = np.asarray(col, float)[None, None, :] * (1.0 + amp * (noise[..., None] - 0.5) * 2)
    out = np.empty((q, q, 4), np.uint8)
    out[..., :3] = np.clip(img, 0, 255)
    out[..., 3] = 255
    return out


def ground_textures(lay: Layout, lamps: list[Lamp], size: int, seed: int):
    """(day, night) per ground class, each covering the whole airport extent at
    ``size // 2`` texels (the renderer resamples layers to one size). One layer per
    class, not an atlas: the renderer's far level of detail welds vertices of one layer
    regardless of their texture coordinates."""
    q = size // 2
    e0, n0, e1, n1 = lay.extent
    pools = bake_lamp_pools((e0, -n1, e1, -n0), (q, q), lamps) if lamps else np.zeros((q, q, 3))
    em = np.zeros((q, q, 3))
    px = q / (e1 - e0)
    by_colour: dict = {}
    for li in lay.lights:
        key = (li.colour, GLOW.get(li.kind, 0.15))
        by_colour.setdefault(key, []).append(((li.x - e0) * px, (n1 - li.y) * px))
    for (colour, peak), pts in by_colour.items():
        add_glows(em, pts, colour, 0.4, 0.6, peak)
    illum = NIGHT_AMBIENT + pools + 0.1 * em.mean(axis=2, keepdims=True)
    out = {}
    for k, kind in enumerate(GROUND_DAY):
        rng = np.random.default_rng([seed, 100 + k])
        d = _ground_day(rng, kind, q)
        out[kind] = (d, compose_night(d, illum, em))
    return out


def _ground_uv(en: np.ndarray, extent) -> np.ndarray:
    e0, n0, e1, n1 = extent
    u = (en[:, 0] - e0) / (e1 - e0)
    v = (en[:, 1] - n0) / (n1 - n0)  # v = 0 at the bottom: the south edge
    return np.clip(np.stack([u, v], axis=1), 0.0, 1.0)


def _swatch(atlas: Atlas, colour, lit: bool = False) -> tuple:
    """The atlas key of a plain colour swatch (sRGB 0-255), added on first use."""
    key = ("swatch", tuple(int(c) for c in colour), lit)
    if key not in atlas.items:
        sw = np.empty((16, 16, 4), np.uint8)
        sw[..., :3] = colour
        sw[..., 3] = 255
        atlas.add(key, sw, sw if lit else compose_night(sw, NIGHT_AMBIENT))
    return key
