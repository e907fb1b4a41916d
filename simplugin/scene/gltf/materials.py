"""glTF materials -> :class:`GltfMaterial`: the day texture (base colour) and the night
texture (emissive), or constant colours from the factors, or a night derived from the day."""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ...colour import linear_to_u8, u8_to_linear
from ..model import Material
from .checks import Json, _Bad, _index, _item, _numbers, _sp_extras
from .reader import _Reader

log = logging.getLogger(__name__)

#: Night texture used for a material without any emissive data: the day albedo times this
#: (linear), a dim "moonlight" so such a scene is not pitch black at night.
NIGHT_FALLBACK_FACTOR = 0.03


@dataclass
class GltfMaterial(Material):
    """A :class:`Material` that also says where its textures came from.

    ``day_source`` / ``night_source``: ``"texture"`` (read from the file), ``"factor"``
    (a constant colour from the factors) or ``"derived"`` (night made from the day
    albedo because the file had no emissive data).
    """

    day_source: str = "texture"
    night_source: str = "texture"

    @property
    def has_day_texture(self) -> bool:
        return self.day_source == "texture"

    @property
    def has_night_texture(self) -> bool:
        return self.night_source == "texture"


def _lut_apply(img_rgb: np.ndarray, factor: ArrayLike) -> np.ndarray:
    """``linear_to_u8(u8_to_linear(img) * factor)`` per channel through 256-entry tables:
    no float temporaries the size of the image (an 8-bit input has 256 values)."""
    levels = u8_to_linear(np.arange(256, dtype=np.uint8))
    out = np.empty_like(img_rgb)
    for c in range(img_rgb.shape[-1]):
        lut = linear_to_u8(levels * float(np.asarray(factor, float)[c]))
        np.take(lut, img_rgb[..., c], out=out[..., c])
    return out


def _texture_image(reader: _Reader, doc: Json, texinfo: Json | None) -> np.ndarray | None:
    if not texinfo:
        return None
    if not isinstance(texinfo, dict):
        raise _Bad("texture info must be an object")
    tex = _item(doc, "textures", texinfo.get("index"), "texture")
    src = tex.get("source")
    if src is None:
        for ext in (tex.get("extensions") or {}).values():
            if isinstance(ext, dict) and "source" in ext:
                src = ext["source"]
                break
    if src is None:
        raise _Bad(f"texture {texinfo['index']} has no image source")
    if int(texinfo.get("texCoord", 0)) != 0:
        log.warning(
            "%s: texture uses TEXCOORD_%s; TEXCOORD_0 is used", reader.path, texinfo["texCoord"]
        )
    return reader.image(doc, _index(src, "texture source"))


def _solid(rgb_linear: ArrayLike) -> np.ndarray:
    c = linear_to_u8(np.clip(np.asarray(rgb_linear, float)[:3], 0.0, 1.0))
    img = np.empty((4, 4, 4), np.uint8)
    img[..., :3] = c
    img[..., 3] = 255
    return img


def _scaled(img: np.ndarray, factor: ArrayLike) -> np.ndarray:
    f = np.asarray(factor, float)
    if np.allclose(f[:3], 1.0):
        return img
    out: np.ndarray = img.copy()
    out[..., :3] = _lut_apply(img[..., :3], f[:3])
    return out


def _coef(extras: Json, key: str, default: float, where: str) -> float:
    v = extras.get(key, default)
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
        raise _Bad(f"{where}: extras.simplugin.{key} must be a non-negative number, got {v!r}")
    return float(v)


def _material(reader: _Reader, doc: Json, mi: int | None) -> GltfMaterial:
    if mi is None:
        m: Json = {"name": "default"}
    else:
        m = _item(doc, "materials", mi, "material")
    name = m.get("name") or f"material_{mi}"
    pbr = m.get("pbrMetallicRoughness") or {}
    bcf = _numbers(
        pbr.get("baseColorFactor", [1.0, 1.0, 1.0, 1.0]),
        4,
        f"material {name!r}: baseColorFactor",
        lo=0.0,
    )
    day = _texture_image(reader, doc, pbr.get("baseColorTexture"))
    if day is not None:
        day, day_src = _scaled(day, bcf), "texture"
    else:
        day, day_src = _solid(bcf), "factor"
    ef = np.asarray(
        _numbers(
            m.get("emissiveFactor", [0.0, 0.0, 0.0]),
            3,
            f"material {name!r}: emissiveFactor",
            lo=0.0,
        )
    )
    strength = (m.get("extensions") or {}).get("KHR_materials_emissive_strength", {})
    ef = ef * _numbers([strength.get("emissiveStrength", 1.0)], 1, "emissiveStrength", lo=0.0)[0]
    night = _texture_image(reader, doc, m.get("emissiveTexture"))
    if night is not None:
        night, night_src = _scaled(night, ef), "texture"
    elif np.any(ef > 0):
        night, night_src = _solid(ef), "factor"
    else:
        reader.count_pixels(day.shape[0] * day.shape[1], f"the night texture of {name!r}")
        night = day.copy()
        night[..., :3] = _lut_apply(day[..., :3], [NIGHT_FALLBACK_FACTOR] * 3)
        night_src = "derived"
        log.warning(
            "%s: material %r has no emissive texture; night texture derived from the day albedo",
            reader.path,
            name,
        )
    where = f"material {name!r}"
    ex = _sp_extras(m, where)
    return GltfMaterial(
        name=name,
        day=day,
        night=night,
        ka=_coef(ex, "ka", 1.0, where),
        kd=_coef(ex, "kd", 1.0, where),
        ks=_coef(ex, "ks", 0.1, where),
        shininess=_coef(ex, "shininess", 32.0, where),
        double_sided=m.get("doubleSided") is True,
        day_source=day_src,
        night_source=night_src,
    )
