"""Checks on the glTF JSON: indices, arrays, numbers, ``extras.simplugin``.

A failure raises :class:`_Bad`, which :func:`simplugin.scene.gltf.load_gltf` turns into a
:class:`~simplugin.errors.SceneError` naming the file.
"""

from __future__ import annotations

import json
import math
from typing import Any

#: A JSON object of the glTF file.
Json = dict[str, Any]


class _Bad(Exception):
    """Internal: a structural problem, turned into SceneError with the file name."""


def _index(value: Any, what: str) -> int:
    """A JSON index: a non-negative integer (no bool, no float, no negative wrap-around)."""
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise _Bad(f"{what} must be a non-negative integer index, got {value!r}")
    return value


def _item(doc: Json, key: str, value: Any, what: str | None = None) -> Json:
    """``doc[key][value]`` with ``value`` checked as an index into that array."""
    arr = doc.get(key)
    i = _index(value, what or f"{key} index")
    if not isinstance(arr, list) or i >= len(arr):
        raise _Bad(f"{what or key} index {i} is not in {key} ({len(arr or ())} entries)")
    item = arr[i]
    if not isinstance(item, dict):
        raise _Bad(f"{key}[{i}] is not an object")
    return item


def _numbers(value: Any, n: int, what: str, *, lo: float = -math.inf) -> tuple[float, ...]:
    """``n`` finite numbers >= ``lo`` (NaN and infinities rejected)."""
    if not isinstance(value, list | tuple) or len(value) != n:
        raise _Bad(f"{what} must be {n} numbers")
    out = []
    for v in value:
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise _Bad(f"{what} must be {n} numbers, got {value!r}")
        f = float(v)
        if not math.isfinite(f) or f < lo:
            raise _Bad(f"{what} must be finite numbers >= {lo:g}, got {value!r}")
        out.append(f)
    return tuple(out)


def _sp_extras(obj: Json, where: str) -> Json:
    """``obj.extras.simplugin`` as a dict (a JSON string is accepted too: that is what a
    Blender custom property typed in the UI exports)."""
    ex = (obj.get("extras") or {}) if isinstance(obj.get("extras"), dict) else {}
    v = ex.get("simplugin")
    if v is None:
        return {}
    if isinstance(v, str):
        try:
            v = json.loads(v)
        except json.JSONDecodeError as exc:
            raise _Bad(f"{where}: extras.simplugin is not valid JSON: {exc}") from exc
    if not isinstance(v, dict):
        raise _Bad(f"{where}: extras.simplugin must be an object")
    return v
