"""glTF mesh primitives -> positions, normals, texture coordinates and triangles."""

from __future__ import annotations

import logging
from typing import Any

import numpy as np

from . import limits
from .checks import Json, _Bad
from .reader import _Reader

log = logging.getLogger(__name__)


def _vertex_normals(pos: np.ndarray, idx: np.ndarray) -> np.ndarray:
    p = pos.astype(np.float64)
    fn = np.cross(p[idx[:, 1]] - p[idx[:, 0]], p[idx[:, 2]] - p[idx[:, 0]])
    n = np.zeros_like(p)
    for k in range(3):
        np.add.at(n, idx[:, k], fn)
    return n


def _positions(reader: _Reader, doc: Json, attrs: Json, name: str) -> np.ndarray:
    if "POSITION" not in attrs:
        raise _Bad(f"mesh {name!r}: primitive without POSITION")
    pos = reader.accessor(doc, attrs["POSITION"]).astype(np.float32)
    if pos.shape[1] != 3:
        raise _Bad(f"mesh {name!r}: POSITION is not VEC3")
    if len(pos) and not np.isfinite(pos).all():
        raise _Bad(f"mesh {name!r}: non-finite vertex data")
    if len(pos) and float(np.abs(pos).max()) > limits.MAX_COORDINATE_M:
        raise _Bad(f"mesh {name!r}: vertex coordinates beyond {limits.MAX_COORDINATE_M:g} m")
    return pos


def _indices(reader: _Reader, doc: Json, prim: Json, nv: int, name: str) -> np.ndarray:
    if "indices" in prim:
        ia = reader.accessor(doc, prim["indices"])
        if ia.dtype.kind != "u" or ia.shape[1] != 1:
            raise _Bad(f"mesh {name!r}: indices must be an unsigned SCALAR accessor")
        idx = ia.reshape(-1).astype(np.int64)
    else:
        idx = np.arange(nv, dtype=np.int64)
    if len(idx) and (idx.min() < 0 or idx.max() >= nv):
        raise _Bad(f"mesh {name!r}: index out of range of its {nv} vertices")
    return idx


def _triangles(idx: np.ndarray, mode: int) -> np.ndarray | None:
    """(N, 3) triangles of a TRIANGLES (4), TRIANGLE_STRIP (5) or TRIANGLE_FAN (6)
    primitive; None for the other modes (points, lines)."""
    if mode == 4:
        return idx[: len(idx) // 3 * 3].reshape(-1, 3)
    if mode == 5:  # strip
        k = np.arange(len(idx) - 2)
        return np.stack([idx[k], idx[k + 1 + (k % 2)], idx[k + 2 - (k % 2)]], axis=1)
    if mode == 6:  # fan
        k = np.arange(1, len(idx) - 1)
        return np.stack([np.full_like(k, idx[0]), idx[k], idx[k + 1]], axis=1)
    return None


def _normals(
    reader: _Reader, doc: Json, attrs: Json, pos: np.ndarray, tris: np.ndarray, name: str
) -> np.ndarray:
    """Unit normals: the file's, or the area-weighted face normals; +Y where degenerate."""
    if "NORMAL" in attrs:
        nrm = reader.accessor(doc, attrs["NORMAL"]).astype(np.float64)
        if not np.isfinite(nrm).all():
            raise _Bad(f"mesh {name!r}: non-finite NORMAL")
        if nrm.shape != pos.shape:
            raise _Bad(f"mesh {name!r}: NORMAL and POSITION counts differ")
    else:
        nrm = _vertex_normals(pos, tris)
    ln = np.linalg.norm(nrm, axis=1, keepdims=True)
    bad = ln[:, 0] < 1e-12
    return np.where(bad[:, None], np.array([0.0, 1.0, 0.0]), nrm / np.where(bad[:, None], 1.0, ln))


def _uvs(reader: _Reader, doc: Json, attrs: Json, nv: int, name: str) -> np.ndarray:
    if "TEXCOORD_0" not in attrs:
        return np.zeros((nv, 2), np.float32)
    uv = reader.accessor(doc, attrs["TEXCOORD_0"]).astype(np.float32)
    if uv.shape != (nv, 2):
        raise _Bad(f"mesh {name!r}: TEXCOORD_0 and POSITION counts differ")
    out: np.ndarray = uv.copy()
    out[:, 1] = 1.0 - out[:, 1]  # glTF v=0 at image top -> ours v=0 at bottom
    return out


def _primitive(reader: _Reader, doc: Json, prim: Json, name: str) -> tuple[Any, ...] | None:
    """(positions, normals, uvs, triangles) of one primitive, or None if it has no
    triangles (then a warning is logged)."""
    mode = int(prim.get("mode", 4))
    attrs = prim.get("attributes") or {}
    pos = _positions(reader, doc, attrs, name)
    nv = len(pos)
    tris = _triangles(_indices(reader, doc, prim, nv, name), mode)
    if tris is None:
        log.warning(
            "%s: mesh %r: primitive mode %d (not triangles) skipped", reader.path, name, mode
        )
        return None
    nrm = _normals(reader, doc, attrs, pos, tris, name)
    uv = _uvs(reader, doc, attrs, nv, name)
    if not (np.isfinite(pos).all() and np.isfinite(uv).all()):
        raise _Bad(f"mesh {name!r}: non-finite vertex data")
    return pos, nrm.astype(np.float32), uv, tris.astype(np.uint32)
