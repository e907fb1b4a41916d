"""glTF 2.0 (``.gltf`` and ``.glb``) loader -> :class:`simplugin.scene.model.Scene`.

The convention (see ``docs/scene.md``):

* ``pbrMetallicRoughness.baseColorTexture`` is the **day** texture (albedo), multiplied
  by ``baseColorFactor``; ``emissiveTexture`` times ``emissiveFactor`` (and
  ``KHR_materials_emissive_strength``) is the **night** texture.
* Material ``extras.simplugin`` may hold the Eq. 5 coefficients ``ka``, ``kd``, ``ks``,
  ``shininess``.
* Animated nodes (``translation``/``rotation``/``scale`` channels, LINEAR, STEP or
  CUBICSPLINE) become :class:`~simplugin.scene.model.Mover` objects; every animation
  loops over its own duration. Node ``extras.simplugin.kind`` names the kind.
* Perspective cameras on nodes become :class:`~simplugin.scene.model.Camera` objects named
  after their node, in the order of the file's ``cameras`` array.
* The scene's ``extras.simplugin.airport`` places the scene on Earth.
* ``MSFT_lod`` on a static node lists its coarser levels of detail (nodes outside the
  scene hierarchy, drawn at the base node's transform). Each level's deviation from the
  full mesh is read from its node's ``extras.simplugin.lod_error_m`` (metres) or, where
  absent, measured at load (:func:`simplugin.scene.lod.surface_deviation`).

Parsing is done here from the raw JSON and binary chunks (no third-party glTF library:
animations, cameras and extras are exactly what general loaders drop). Everything is
built in local variables and returned at the end, so a failure leaves nothing
half-loaded; every failure is a :class:`~simplugin.errors.SceneError` naming the file.
"""

from __future__ import annotations

import base64
import bisect
import io
import json
import logging
import math
import struct
import urllib.parse
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PIL import Image

from ..colour import linear_to_u8, u8_to_linear
from ..errors import SceneError
from .lights import lights_from_json
from .model import Airport, Camera, Material, Mesh, Mover, Node, Scene

log = logging.getLogger(__name__)

#: Largest scene accepted: the file itself plus every external buffer and image it names.
MAX_SCENE_BYTES = 256 * 1024 * 1024
#: Largest texture accepted, in pixels (width * height): 64 MiB decoded as RGBA8.
MAX_TEXTURE_PIXELS = 4096 * 4096
#: Largest sum of decoded texture pixels (day and night, derived ones included): 256 MiB.
MAX_TOTAL_TEXTURE_PIXELS = 64 * 1024 * 1024
#: Most nodes a file may hold, and most MSFT_lod levels one node may list.
MAX_NODES = 100_000
MAX_LOD_LEVELS = 8
#: Most animated nodes above a node (each one is evaluated every frame for each mover).
MAX_ANIMATED_DEPTH = 32
#: Most materials: the size of u_material[] in shaders/scene.glsl (render.meshdata.MAX_MATERIALS).
MAX_MATERIALS = 32
#: Largest vertex coordinate accepted, metres from the scene origin (about the Earth's size).
MAX_COORDINATE_M = 1.0e7
#: Night texture used for a material without any emissive data: the day albedo times this
#: (linear), a dim "moonlight" so such a scene is not pitch black at night.
NIGHT_FALLBACK_FACTOR = 0.03

_GLB_MAGIC = b"glTF"
_CHUNK_JSON = 0x4E4F534A
_CHUNK_BIN = 0x004E4942

_COMPONENT = {
    5120: np.int8,
    5121: np.uint8,
    5122: np.int16,
    5123: np.uint16,
    5125: np.uint32,
    5126: np.float32,
}
_NCOMP = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}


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


class _Bad(Exception):
    """Internal: a structural problem, turned into SceneError with the file name."""


def _index(value, what: str) -> int:
    """A JSON index: a non-negative integer (no bool, no float, no negative wrap-around)."""
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise _Bad(f"{what} must be a non-negative integer index, got {value!r}")
    return value


def _item(doc: dict, key: str, value, what: str | None = None):
    """``doc[key][value]`` with ``value`` checked as an index into that array."""
    arr = doc.get(key)
    i = _index(value, what or f"{key} index")
    if not isinstance(arr, list) or i >= len(arr):
        raise _Bad(f"{what or key} index {i} is not in {key} ({len(arr or ())} entries)")
    item = arr[i]
    if not isinstance(item, dict):
        raise _Bad(f"{key}[{i}] is not an object")
    return item


def _numbers(value, n: int, what: str, *, lo: float = -math.inf) -> tuple[float, ...]:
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


def _lut_apply(img_rgb: np.ndarray, factor) -> np.ndarray:
    """``linear_to_u8(u8_to_linear(img) * factor)`` per channel through 256-entry tables:
    no float temporaries the size of the image (an 8-bit input has 256 values)."""
    levels = u8_to_linear(np.arange(256, dtype=np.uint8))
    out = np.empty_like(img_rgb)
    for c in range(img_rgb.shape[-1]):
        lut = linear_to_u8(levels * float(np.asarray(factor, float)[c]))
        np.take(lut, img_rgb[..., c], out=out[..., c])
    return out


# --------------------------------------------------------------------------- maths


def trs_matrix(t, r, s) -> np.ndarray:
    """Translation, rotation quaternion ``[x,y,z,w]`` and scale -> 4x4 (T @ R @ S)."""
    x, y, z, w = map(float, r)
    n = math.sqrt(x * x + y * y + z * z + w * w)
    if n == 0.0:
        x, y, z, w = 0.0, 0.0, 0.0, 1.0
    else:
        x, y, z, w = x / n, y / n, z / n, w / n
    sx, sy, sz = map(float, s)
    tx, ty, tz = map(float, t)
    # Plain floats: this runs for every moving node every frame, where numpy's
    # per-call overhead on 3x3 arrays would dominate.
    return np.array(
        [
            [
                (1 - 2 * (y * y + z * z)) * sx,
                2 * (x * y - z * w) * sy,
                2 * (x * z + y * w) * sz,
                tx,
            ],
            [
                2 * (x * y + z * w) * sx,
                (1 - 2 * (x * x + z * z)) * sy,
                2 * (y * z - x * w) * sz,
                ty,
            ],
            [
                2 * (x * z - y * w) * sx,
                2 * (y * z + x * w) * sy,
                (1 - 2 * (x * x + y * y)) * sz,
                tz,
            ],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def _slerp(q0, q1, a: float) -> tuple:
    """Spherical interpolation of unit quaternions (plain floats; see trs_matrix)."""
    x0, y0, z0, w0 = map(float, q0)
    x1, y1, z1, w1 = map(float, q1)
    d = x0 * x1 + y0 * y1 + z0 * z1 + w0 * w1
    if d < 0.0:
        x1, y1, z1, w1, d = -x1, -y1, -z1, -w1, -d
    if d > 0.9995:
        k0, k1 = 1.0 - a, a
    else:
        th = math.acos(min(1.0, d))
        st = math.sin(th)
        k0, k1 = math.sin((1 - a) * th) / st, math.sin(a * th) / st
    x, y, z, w = k0 * x0 + k1 * x1, k0 * y0 + k1 * y1, k0 * z0 + k1 * z1, k0 * w0 + k1 * w1
    n = math.sqrt(x * x + y * y + z * z + w * w)
    return (x / n, y / n, z / n, w / n)


@dataclass(frozen=True)
class _Channel:
    path: str  # translation | rotation | scale
    times: np.ndarray  # (K,)
    values: np.ndarray  # (K, C) (or (3K, C) for CUBICSPLINE)
    interpolation: str
    duration: float  # of the animation it belongs to: the loop period

    def __post_init__(self) -> None:
        # Plain-float copies for the LINEAR path, which runs for every animated node every
        # frame: bisect and tuple arithmetic instead of numpy calls on tiny arrays.
        object.__setattr__(self, "_times", [float(x) for x in self.times])
        vals = [tuple(float(c) for c in row) for row in np.asarray(self.values)]
        object.__setattr__(self, "_vals", vals)

    def at(self, t: float):
        """The channel's value at ``t`` (looping): a tuple for LINEAR, else an array."""
        if self.duration > 0.0:
            t = math.fmod(t, self.duration)
            if t < 0.0:
                t += self.duration
        if self.interpolation == "LINEAR":
            return self._linear(t)
        times = self.times
        cubic = self.interpolation == "CUBICSPLINE"
        vals = self.values[1::3] if cubic else self.values
        if t <= times[0] or len(times) == 1:
            return vals[0].copy()
        if t >= times[-1]:
            return vals[-1].copy()
        k = int(np.searchsorted(times, t, side="right")) - 1
        t0, t1 = float(times[k]), float(times[k + 1])
        a = (t - t0) / (t1 - t0) if t1 > t0 else 0.0
        if self.interpolation == "STEP":
            return vals[k].copy()
        if cubic:
            dt = t1 - t0
            p0, m0 = vals[k], self.values[3 * k + 2] * dt
            p1, m1 = vals[k + 1], self.values[3 * (k + 1)] * dt
            a2, a3 = a * a, a * a * a
            v = (
                (2 * a3 - 3 * a2 + 1) * p0
                + (a3 - 2 * a2 + a) * m0
                + (-2 * a3 + 3 * a2) * p1
                + (a3 - a2) * m1
            )
            if self.path == "rotation":
                v = v / np.linalg.norm(v)
            return v
        if self.path == "rotation":
            return _slerp(vals[k], vals[k + 1], a)
        return vals[k] * (1 - a) + vals[k + 1] * a

    def _linear(self, t: float) -> tuple:
        times, vals = self._times, self._vals
        if t <= times[0] or len(times) == 1:
            return vals[0]
        if t >= times[-1]:
            return vals[-1]
        k = bisect.bisect_right(times, t) - 1
        t0, t1 = times[k], times[k + 1]
        a = (t - t0) / (t1 - t0) if t1 > t0 else 0.0
        if self.path == "rotation":
            return _slerp(vals[k], vals[k + 1], a)
        b = 1.0 - a
        return tuple(p * b + q * a for p, q in zip(vals[k], vals[k + 1], strict=True))


@dataclass(frozen=True)
class _NodeTRS:
    t: tuple
    r: tuple
    s: tuple
    matrix: np.ndarray | None  # explicit matrix (then never animated)
    channels: tuple  # of _Channel

    def local(self, time: float | None) -> np.ndarray:
        if self.matrix is not None:
            return self.matrix
        t, r, s = self.t, self.r, self.s
        if time is not None:
            for ch in self.channels:
                v = ch.at(time)
                if ch.path == "translation":
                    t = v
                elif ch.path == "rotation":
                    r = v
                elif ch.path == "scale":
                    s = v
        return trs_matrix(t, r, s)


def _make_transform(chain: tuple) -> Callable[[float], np.ndarray]:
    """Pure function of time: the world matrix of the last node of ``chain`` (root first).

    Runs of nodes without animation channels are multiplied once, here, so a frame
    only evaluates the animated nodes.
    """
    steps: list = []  # constant 4x4 matrices and animated _NodeTRS, in order
    for trs in chain:
        if trs.matrix is not None or not trs.channels:
            m = trs.local(None)
            if steps and isinstance(steps[-1], np.ndarray):
                steps[-1] = steps[-1] @ m
            else:
                steps.append(np.array(m, dtype=float))
        else:
            steps.append(trs)
    return _steps_transform(tuple(steps))


def _steps_transform(steps: tuple) -> Callable[[float], np.ndarray]:
    """The world matrix at time t from ``steps``: constant matrices and animated
    :class:`_NodeTRS`, root first (what :func:`_make_transform` builds from a chain)."""

    def transform_at(t_seconds: float) -> np.ndarray:
        t = float(t_seconds)
        m = None
        for step in steps:
            local = step if isinstance(step, np.ndarray) else step.local(t)
            m = local if m is None else m @ local
        return np.eye(4) if m is None else m.copy()

    return transform_at


# --------------------------------------------------------------------------- reader


class _Reader:
    def __init__(self, path: Path, max_bytes: int):
        self.path = path
        self.folder = path.parent.resolve()
        self.max_bytes = max_bytes
        self.bytes_read = 0
        self.bin_chunk: bytes | None = None
        self._buffers: dict[int, bytes] = {}
        self._images: dict[int, np.ndarray] = {}
        self.pixels = 0  # decoded texture pixels so far (MAX_TOTAL_TEXTURE_PIXELS)

    def count_pixels(self, n: int, what: str) -> None:
        self.pixels += n
        if self.pixels > MAX_TOTAL_TEXTURE_PIXELS:
            raise SceneError(
                f"{self.path}: textures exceed the limit of {MAX_TOTAL_TEXTURE_PIXELS} decoded "
                f"pixels (at {what})"
            )

    # -- files
    def _count(self, n: int, what: str) -> None:
        self.bytes_read += n
        if self.bytes_read > self.max_bytes:
            raise SceneError(
                f"{self.path}: scene exceeds the size limit of {self.max_bytes} bytes "
                f"(reading {what})"
            )

    def read_top(self) -> dict:
        try:
            size = self.path.stat().st_size
        except FileNotFoundError:
            raise SceneError(f"{self.path}: scene file not found") from None
        except OSError as exc:
            raise SceneError(f"{self.path}: cannot read scene file: {exc}") from exc
        if not self.path.is_file():
            raise SceneError(f"{self.path}: not a file")
        if size > self.max_bytes:
            raise SceneError(
                f"{self.path}: file is {size} bytes, over the size limit of {self.max_bytes} bytes"
            )
        try:
            data = self.path.read_bytes()
        except OSError as exc:
            raise SceneError(f"{self.path}: cannot read scene file: {exc}") from exc
        self._count(len(data), "the file")
        if data[:4] == _GLB_MAGIC:
            return self._parse_glb(data)
        try:
            doc = json.loads(data.decode("utf-8-sig"))
        except (UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise SceneError(f"{self.path}: not a glTF file (neither GLB nor JSON): {exc}") from exc
        except RecursionError:
            raise SceneError(f"{self.path}: JSON nested too deeply") from None
        if not isinstance(doc, dict):
            raise SceneError(f"{self.path}: not a glTF file (JSON is not an object)")
        return doc

    def _parse_glb(self, data: bytes) -> dict:
        if len(data) < 20:
            raise _Bad("truncated GLB header")
        _magic, version, length = struct.unpack_from("<4sII", data, 0)
        if version != 2:
            raise _Bad(f"GLB version {version}, only 2 is supported")
        if length > len(data):
            raise _Bad(f"truncated GLB: header says {length} bytes, file has {len(data)}")
        off, doc = 12, None
        while off + 8 <= length:
            clen, ctype = struct.unpack_from("<II", data, off)
            off += 8
            if off + clen > length:
                raise _Bad("truncated GLB chunk")
            chunk = data[off : off + clen]
            off += clen
            if ctype == _CHUNK_JSON and doc is None:
                try:
                    doc = json.loads(chunk.decode("utf-8-sig"))
                except (UnicodeDecodeError, json.JSONDecodeError) as exc:
                    raise _Bad(f"GLB JSON chunk is not valid JSON: {exc}") from exc
                except RecursionError:
                    raise _Bad("GLB JSON chunk nested too deeply") from None
            elif ctype == _CHUNK_BIN and self.bin_chunk is None:
                self.bin_chunk = chunk
        if not isinstance(doc, dict):
            raise _Bad("GLB has no JSON chunk")
        return doc

    def _safe_local(self, uri: str) -> Path:
        """Resolve a relative URI inside the scene's folder, refusing anything outside it."""
        parsed = urllib.parse.urlsplit(uri)
        if parsed.scheme or parsed.netloc:
            raise SceneError(
                f"{self.path}: URI {uri!r} is not a relative file path (only data: URIs "
                "and files inside the scene folder are read)"
            )
        rel = urllib.parse.unquote(parsed.path)
        if rel.startswith(("/", "\\")) or Path(rel).is_absolute():
            raise SceneError(
                f"{self.path}: URI {uri!r} is an absolute path outside the scene folder"
            )
        target = (self.folder / rel).resolve()
        if not target.is_relative_to(self.folder):
            raise SceneError(f"{self.path}: URI {uri!r} points outside the scene folder")
        if not target.is_file():
            raise SceneError(f"{self.path}: file {uri!r} (referenced by the scene) not found")
        size = target.stat().st_size
        if size + self.bytes_read > self.max_bytes:
            raise SceneError(
                f"{self.path}: {uri!r} would take the scene over the size limit of "
                f"{self.max_bytes} bytes"
            )
        return target

    def _uri_bytes(self, uri: str, what: str) -> bytes:
        if uri.startswith("data:"):
            head, sep, payload = uri.partition(",")
            if not sep:
                raise _Bad(f"malformed data URI in {what}")
            if head.endswith(";base64"):
                try:
                    raw = base64.b64decode(payload, validate=False)
                except ValueError as exc:
                    raise _Bad(f"bad base64 in {what}: {exc}") from exc
            else:
                raw = urllib.parse.unquote_to_bytes(payload)
            self._count(len(raw), what)
            return raw
        target = self._safe_local(uri)
        try:
            raw = target.read_bytes()
        except OSError as exc:
            raise SceneError(f"{self.path}: cannot read {uri!r}: {exc}") from exc
        self._count(len(raw), what)
        return raw

    # -- buffers and accessors
    def buffer(self, doc: dict, i: int) -> bytes:
        if i in self._buffers:
            return self._buffers[i]
        b = _item(doc, "buffers", i, "buffer")
        uri = b.get("uri")
        if uri is None:
            if self.bin_chunk is None:
                raise _Bad(f"buffer {i} has no URI and the file has no BIN chunk")
            data = self.bin_chunk
        else:
            data = self._uri_bytes(uri, f"buffer {i}")
        if len(data) < int(b.get("byteLength", 0)):
            raise _Bad(f"buffer {i} is shorter than its byteLength")
        self._buffers[i] = data
        return data

    def view_bytes(self, doc: dict, vi: int) -> tuple[bytes, int, int | None]:
        v = _item(doc, "bufferViews", vi, "bufferView")
        data = self.buffer(doc, _index(v.get("buffer"), f"bufferView {vi}.buffer"))
        off = _index(v.get("byteOffset", 0), f"bufferView {vi}.byteOffset")
        n = _index(v.get("byteLength"), f"bufferView {vi}.byteLength")
        if off + n > len(data):
            raise _Bad(f"bufferView {vi} lies outside its buffer")
        stride = v.get("byteStride")
        if stride is not None:
            stride = _index(stride, f"bufferView {vi}.byteStride")
            if not 4 <= stride <= 252 or stride % 4:
                raise _Bad(f"bufferView {vi}: byteStride {stride} is not a multiple of 4 in 4..252")
        return memoryview(data)[off : off + n], n, stride

    def accessor(self, doc: dict, ai: int) -> np.ndarray:
        a = _item(doc, "accessors", ai, "accessor")
        if "sparse" in a:
            raise _Bad(f"accessor {ai}: sparse accessors are not supported")
        ctype = a.get("componentType")
        if ctype not in _COMPONENT or isinstance(ctype, bool):
            raise _Bad(f"accessor {ai}: unknown componentType {ctype!r}")
        if a.get("type") not in _NCOMP:
            raise _Bad(f"accessor {ai}: unknown type {a.get('type')!r}")
        dtype = np.dtype(_COMPONENT[ctype]).newbyteorder("<")
        nc = _NCOMP[a["type"]]
        count = _index(a.get("count"), f"accessor {ai}.count")
        elem = dtype.itemsize * nc
        if "bufferView" not in a:
            # zeros the file does not store: counted as if it did, against the size limit
            self._count(count * elem, f"accessor {ai} ({count} zero elements)")
            out = np.zeros((count, nc), dtype=dtype)
        else:
            data, n, stride = self.view_bytes(doc, _index(a["bufferView"], "accessor.bufferView"))
            off = _index(a.get("byteOffset", 0), f"accessor {ai}.byteOffset")
            if stride is not None and stride < elem:
                raise _Bad(f"accessor {ai}: byteStride {stride} < element size {elem}")
            stride = stride or elem
            if off % dtype.itemsize:
                raise _Bad(f"accessor {ai}: byteOffset {off} not aligned to its component")
            if count and off + (count - 1) * stride + elem > n:
                raise _Bad(f"accessor {ai} reads past the end of its bufferView")
            if count == 0:
                out = np.zeros((0, nc), dtype=dtype)
            elif stride == elem:
                out = np.frombuffer(data, dtype=dtype, count=count * nc, offset=off).reshape(
                    count, nc
                )
            else:
                raw = np.frombuffer(
                    data, dtype=np.uint8, count=(count - 1) * stride + elem, offset=off
                )
                rows = np.lib.stride_tricks.as_strided(
                    raw, shape=(count, elem), strides=(stride, 1)
                )
                out = np.ascontiguousarray(rows).view(dtype).reshape(count, nc)
        if a.get("normalized") and dtype.kind in "iu":
            info = np.iinfo(dtype)
            out = np.maximum(out.astype(np.float64) / info.max, -1.0)
        return out

    # -- images
    def image(self, doc: dict, ii: int) -> np.ndarray:
        if ii in self._images:
            return self._images[ii]
        im = _item(doc, "images", ii, "image")
        name = im.get("uri") or im.get("name") or f"image {ii}"
        if "bufferView" in im:
            raw, _, _ = self.view_bytes(doc, _index(im["bufferView"], f"image {ii}.bufferView"))
        elif "uri" in im:
            raw = self._uri_bytes(im["uri"], f"image {name!r}")
        else:
            raise _Bad(f"image {ii} has neither uri nor bufferView")
        try:
            with Image.open(io.BytesIO(raw)) as pil:
                if pil.width * pil.height > MAX_TEXTURE_PIXELS:
                    raise SceneError(
                        f"{self.path}: texture {name!r} is {pil.width}x{pil.height}, over the "
                        f"limit of {MAX_TEXTURE_PIXELS} pixels"
                    )
                self.count_pixels(pil.width * pil.height, f"texture {name!r}")
                rgba = pil if pil.mode == "RGBA" else pil.convert("RGBA")
                arr = np.array(rgba, dtype=np.uint8)  # one copy, writeable
                del rgba
        except SceneError:
            raise
        except (OSError, ValueError, Image.DecompressionBombError) as exc:
            raise SceneError(f"{self.path}: texture {name!r} cannot be decoded: {exc}") from exc
        self._images[ii] = arr
        return arr


# --------------------------------------------------------------------------- pieces


def _texture_image(reader: _Reader, doc: dict, texinfo: dict | None) -> np.ndarray | None:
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


def _solid(rgb_linear) -> np.ndarray:
    c = linear_to_u8(np.clip(np.asarray(rgb_linear, float)[:3], 0.0, 1.0))
    img = np.empty((4, 4, 4), np.uint8)
    img[..., :3] = c
    img[..., 3] = 255
    return img


def _scaled(img: np.ndarray, factor) -> np.ndarray:
    f = np.asarray(factor, float)
    if np.allclose(f[:3], 1.0):
        return img
    out = img.copy()
    out[..., :3] = _lut_apply(img[..., :3], f[:3])
    return out


def _sp_extras(obj: dict, where: str) -> dict:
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


def _coef(extras: dict, key: str, default: float, where: str) -> float:
    v = extras.get(key, default)
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
        raise _Bad(f"{where}: extras.simplugin.{key} must be a non-negative number, got {v!r}")
    return float(v)


def _material(reader: _Reader, doc: dict, mi: int | None) -> GltfMaterial:
    if mi is None:
        m: dict = {"name": "default"}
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


def _vertex_normals(pos: np.ndarray, idx: np.ndarray) -> np.ndarray:
    p = pos.astype(np.float64)
    fn = np.cross(p[idx[:, 1]] - p[idx[:, 0]], p[idx[:, 2]] - p[idx[:, 0]])
    n = np.zeros_like(p)
    for k in range(3):
        np.add.at(n, idx[:, k], fn)
    return n


def _primitive(reader: _Reader, doc: dict, prim: dict, name: str) -> tuple | None:
    mode = int(prim.get("mode", 4))
    attrs = prim.get("attributes") or {}
    if "POSITION" not in attrs:
        raise _Bad(f"mesh {name!r}: primitive without POSITION")
    pos = reader.accessor(doc, attrs["POSITION"]).astype(np.float32)
    if pos.shape[1] != 3:
        raise _Bad(f"mesh {name!r}: POSITION is not VEC3")
    if len(pos) and not np.isfinite(pos).all():
        raise _Bad(f"mesh {name!r}: non-finite vertex data")
    if len(pos) and float(np.abs(pos).max()) > MAX_COORDINATE_M:
        raise _Bad(f"mesh {name!r}: vertex coordinates beyond {MAX_COORDINATE_M:g} m")
    nv = len(pos)
    if "indices" in prim:
        ia = reader.accessor(doc, prim["indices"])
        if ia.dtype.kind != "u" or ia.shape[1] != 1:
            raise _Bad(f"mesh {name!r}: indices must be an unsigned SCALAR accessor")
        idx = ia.reshape(-1).astype(np.int64)
    else:
        idx = np.arange(nv, dtype=np.int64)
    if len(idx) and (idx.min() < 0 or idx.max() >= nv):
        raise _Bad(f"mesh {name!r}: index out of range of its {nv} vertices")
    if mode == 4:
        tris = idx[: len(idx) // 3 * 3].reshape(-1, 3)
    elif mode == 5:  # strip
        k = np.arange(len(idx) - 2)
        tris = np.stack([idx[k], idx[k + 1 + (k % 2)], idx[k + 2 - (k % 2)]], axis=1)
    elif mode == 6:  # fan
        k = np.arange(1, len(idx) - 1)
        tris = np.stack([np.full_like(k, idx[0]), idx[k], idx[k + 1]], axis=1)
    else:
        log.warning(
            "%s: mesh %r: primitive mode %d (not triangles) skipped", reader.path, name, mode
        )
        return None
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
    nrm = np.where(bad[:, None], np.array([0.0, 1.0, 0.0]), nrm / np.where(bad[:, None], 1.0, ln))
    if "TEXCOORD_0" in attrs:
        uv = reader.accessor(doc, attrs["TEXCOORD_0"]).astype(np.float32)
        if uv.shape != (nv, 2):
            raise _Bad(f"mesh {name!r}: TEXCOORD_0 and POSITION counts differ")
        uv = uv.copy()
        uv[:, 1] = 1.0 - uv[:, 1]  # glTF v=0 at image top -> ours v=0 at bottom
    else:
        uv = np.zeros((nv, 2), np.float32)
    if not (np.isfinite(pos).all() and np.isfinite(uv).all()):
        raise _Bad(f"mesh {name!r}: non-finite vertex data")
    return pos, nrm.astype(np.float32), uv, tris.astype(np.uint32)


def _node_trs(node: dict, channels: tuple) -> _NodeTRS:
    if "matrix" in node:
        m = np.asarray(_numbers(node["matrix"], 16, "node matrix"), float)
        return _NodeTRS((0, 0, 0), (0, 0, 0, 1), (1, 1, 1), m.reshape(4, 4).T.copy(), ())
    t = _numbers(node.get("translation", [0.0, 0.0, 0.0]), 3, "node translation")
    r = _numbers(node.get("rotation", [0.0, 0.0, 0.0, 1.0]), 4, "node rotation")
    s = _numbers(node.get("scale", [1.0, 1.0, 1.0]), 3, "node scale")
    return _NodeTRS(t, r, s, None, channels)


def _animations(reader: _Reader, doc: dict) -> tuple[dict[int, list[_Channel]], dict[int, float]]:
    by_node: dict[int, list[_Channel]] = {}
    period: dict[int, float] = {}
    for ai, anim in enumerate(doc.get("animations") or []):
        samplers = anim.get("samplers") or []
        chans = []
        duration = 0.0
        for ch in anim.get("channels") or []:
            target = ch.get("target") or {}
            path = target.get("path")
            if "node" not in target or path not in ("translation", "rotation", "scale"):
                continue  # morph weights / pointer targets are not used here
            si = _index(ch.get("sampler"), f"animation {ai} sampler")
            if si >= len(samplers):
                raise _Bad(f"animation {ai}: sampler {si} does not exist")
            s = samplers[si]
            times = reader.accessor(doc, s["input"]).reshape(-1).astype(np.float64)
            vals = reader.accessor(doc, s["output"]).astype(np.float64)
            if not np.isfinite(vals).all():
                raise _Bad(f"animation {ai}: non-finite key values")
            interp = s.get("interpolation", "LINEAR")
            if interp not in ("LINEAR", "STEP", "CUBICSPLINE"):
                raise _Bad(f"animation {ai}: unknown interpolation {interp!r}")
            want = (3 if interp == "CUBICSPLINE" else 1) * len(times)
            if len(times) == 0 or len(vals) != want:
                raise _Bad(f"animation {ai}: sampler input/output counts do not match")
            if np.any(np.diff(times) <= 0) or not np.isfinite(times).all():
                raise _Bad(f"animation {ai}: key times are not strictly increasing")
            duration = max(duration, float(times[-1]))
            chans.append(
                (_index(target["node"], "animation target node"), path, times, vals, interp)
            )
        for node, path, times, vals, interp in chans:
            c = _Channel(path, times, vals, interp, duration)
            by_node.setdefault(node, []).append(c)
            period[node] = max(period.get(node, 0.0), duration)
    return by_node, period


def _airport(ex: dict | None) -> Airport:
    d = Airport()
    if not ex:
        return d
    if not isinstance(ex, dict):
        raise _Bad("extras.simplugin.airport must be an object")

    def num(key, lo, hi, default):
        v = ex.get(key, default)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not lo <= v <= hi:
            raise _Bad(
                f"extras.simplugin.airport.{key} must be a number in [{lo}, {hi}], got {v!r}"
            )
        return float(v)

    def text(key, default):
        v = ex.get(key, default)
        if not isinstance(v, str) or not v:
            raise _Bad(f"extras.simplugin.airport.{key} must be a non-empty string")
        return v

    lat, lon = num("lat", -90.0, 90.0, d.lat), num("lon", -180.0, 180.0, d.lon)
    zone = d.timezone
    if "timezone" not in ex and ("lat" in ex or "lon" in ex):
        from ..timezones import timezone_at  # the place's own zone, not the default's

        zone = timezone_at(lat, lon)
    tz = text("timezone", zone)
    try:
        from zoneinfo import ZoneInfo

        ZoneInfo(tz)
    except (ValueError, OSError, LookupError):  # "Europe" is a folder of zones: OSError
        raise _Bad(f"extras.simplugin.airport.timezone {tz!r} is not an IANA time zone") from None
    return Airport(
        name=text("name", d.name),
        icao=text("icao", d.icao),
        lat=lat,
        lon=lon,
        elevation_m=num("elevation_m", -1000.0, 10000.0, d.elevation_m),
        timezone=tz,
    )


def _build(reader: _Reader, doc: dict) -> Scene:
    asset = doc.get("asset") or {}
    ver = str(asset.get("version", ""))
    if not ver.startswith("2"):
        raise _Bad(f"asset.version is {ver!r}; only glTF 2.x is supported")
    nodes_json = doc.get("nodes") or []
    if not isinstance(nodes_json, list) or not all(isinstance(n, dict) for n in nodes_json):
        raise _Bad("nodes must be a list of objects")
    if len(nodes_json) > MAX_NODES:
        raise _Bad(f"{len(nodes_json)} nodes, over the limit of {MAX_NODES}")
    scenes = doc.get("scenes") or []
    if scenes:
        scene_json = _item(doc, "scenes", doc.get("scene", 0), "scene")
        roots = list(scene_json.get("nodes") or [])
    else:
        scene_json = {}
        children = {c for n in nodes_json for c in n.get("children", [])}
        roots = [i for i in range(len(nodes_json)) if i not in children]
    sp_extras = _sp_extras(scene_json, "scene") or _sp_extras(doc, "asset")
    airport = _airport(sp_extras.get("airport"))
    try:
        lights = lights_from_json(sp_extras.get("lights"))
    except ValueError as exc:
        raise _Bad(str(exc)) from exc

    chans, periods = _animations(reader, doc)
    materials: list[Material] = []
    mat_index: dict[int | None, int] = {}
    meshes: list[Mesh] = []
    mesh_index: dict[tuple[int, int], int | None] = {}
    nodes: list[Node] = []
    movers: dict[str, Mover] = {}
    cams: list[tuple[int, int, Camera]] = []
    used_names: set[str] = set()

    def unique(name: str) -> str:
        base, k = name, 1
        while name in used_names:
            k += 1
            name = f"{base}.{k}"
        used_names.add(name)
        return name

    def get_material(mi):
        if mi not in mat_index:
            mat_index[mi] = len(materials)
            materials.append(_material(reader, doc, mi))
        return mat_index[mi]

    def get_mesh(gi: int, pi: int) -> int | None:
        key = (gi, pi)
        if key not in mesh_index:
            gm = _item(doc, "meshes", gi, "mesh")
            mname = gm.get("name") or f"mesh_{gi}"
            prims = gm.get("primitives") or []
            got = _primitive(reader, doc, prims[pi], mname)
            if got is None:
                mesh_index[key] = None
            else:
                pos, nrm, uv, tris = got
                mat = get_material(prims[pi].get("material"))
                nm = mname if len(prims) == 1 else f"{mname}.{pi}"
                mesh_index[key] = len(meshes)
                meshes.append(Mesh(nm, pos, nrm, uv, tris, mat))
        return mesh_index[key]

    def levels_of_detail(nj: dict, name: str, mi: int) -> tuple[tuple[int, float], ...]:
        """MSFT_lod: the node's coarser levels as (mesh index, deviation in metres)."""
        ext = (nj.get("extensions") or {}).get("MSFT_lod")
        if ext is None:
            return ()
        ids = ext.get("ids") if isinstance(ext, dict) else None
        if not isinstance(ids, list) or not all(isinstance(i, int) for i in ids):
            raise _Bad(f"node {name!r}: MSFT_lod.ids must be a list of node indices")
        if len(ids) > MAX_LOD_LEVELS:
            raise _Bad(
                f"node {name!r}: {len(ids)} MSFT_lod levels, over the limit of {MAX_LOD_LEVELS}"
            )
        out = []
        for i in ids:
            if not 0 <= i < len(nodes_json) or nodes_json[i] is nj:
                raise _Bad(f"node {name!r}: MSFT_lod id {i} is not another node of the file")
            lj = nodes_json[i]
            lgi = _index(lj["mesh"], f"node {i}.mesh") if "mesh" in lj else None
            prims = (
                (_item(doc, "meshes", lgi, "mesh").get("primitives") or [])
                if lgi is not None
                else []
            )
            if len(prims) != 1:
                raise _Bad(f"node {name!r}: MSFT_lod node {i} needs a mesh with one primitive")
            lmi = get_mesh(lgi, 0)
            if lmi is None:
                continue
            err = _sp_extras(lj, f"node {i}").get("lod_error_m")
            if err is None and (mi, lmi) in deviations:
                err = deviations[(mi, lmi)]
            elif err is None:
                from ..extras import MissingExtra, need

                try:  # scipy and trimesh (the 'build' extra): only when the file lacks the error
                    need("scipy", "measuring an MSFT_lod level's deviation")
                    need("trimesh", "measuring an MSFT_lod level's deviation")
                except MissingExtra as exc:
                    raise SceneError(
                        f"{reader.path}: node {i} has no extras.simplugin.lod_error_m; {exc}"
                    ) from None
                from .lod import surface_deviation

                full, lod = meshes[mi], meshes[lmi]
                err = surface_deviation(full.positions, full.indices, lod.positions, lod.indices)
                deviations[(mi, lmi)] = err
            elif not (isinstance(err, (int, float)) and math.isfinite(err) and err >= 0):
                raise _Bad(f"node {i}: extras.simplugin.lod_error_m must be a number >= 0")
            out.append((lmi, float(err)))
        return tuple(sorted(out, key=lambda x: x[1]))

    deviations: dict[tuple[int, int], float] = {}
    seen: set[int] = set()
    # iterative depth-first walk, linear in the number of nodes: each entry carries what its
    # parent computed (the static world matrix, the animated steps from the root, the kind,
    # the longest animation period above), never the whole chain
    #   (node index, parent world matrix, steps, kind, animated depth, period)
    stack: list = [
        (_index(r, "scene root node"), np.eye(4), (), None, 0, 0.0) for r in reversed(roots)
    ]
    while stack:
        ni, parent_static, steps, kind, depth, period = stack.pop()
        if ni >= len(nodes_json):
            raise _Bad(f"node index {ni} is not in nodes ({len(nodes_json)} entries)")
        if ni in seen:
            raise _Bad(f"node {ni} appears twice in the hierarchy (cycle or shared child)")
        seen.add(ni)
        nj = nodes_json[ni]
        trs = _node_trs(nj, tuple(chans.get(ni, ())))
        local = trs.local(None)
        static = parent_static @ local
        if trs.matrix is None and trs.channels:
            depth += 1
            if depth > MAX_ANIMATED_DEPTH:
                raise _Bad(f"node {ni}: over {MAX_ANIMATED_DEPTH} animated nodes above it")
            steps = steps + (trs,)
        elif steps and isinstance(steps[-1], np.ndarray):
            steps = steps[:-1] + (steps[-1] @ local,)
        else:
            steps = steps + (np.array(local, dtype=float),)
        animated = depth > 0
        period = max(period, periods.get(ni, 0.0))
        name = nj.get("name") or f"node_{ni}"
        nex = _sp_extras(nj, f"node {name!r}")
        if isinstance(nex.get("kind"), str):
            kind = nex["kind"]
        if "mesh" in nj:
            gi = _index(nj["mesh"], f"node {name!r}.mesh")
            mover_name = None
            transform = None
            if animated:
                mover_name = unique(name)
                transform = _steps_transform(steps)
                movers[mover_name] = Mover(mover_name, kind or "object", transform, period)
            prims = _item(doc, "meshes", gi, "mesh").get("primitives") or []
            for pi in range(len(prims)):
                mi = get_mesh(gi, pi)
                if mi is None:
                    continue
                nname = name if len(prims) == 1 else f"{name}.{pi}"
                # a moving node's matrix is its offset in the mover's frame: identity, because
                # the mover is the node's whole local -> world transform
                matrix = np.eye(4) if transform else static
                lods = () if transform or len(prims) != 1 else levels_of_detail(nj, name, mi)
                nodes.append(Node(nname, mi, matrix, mover_name, lods))
        if "camera" in nj:
            ci = _index(nj["camera"], f"node {name!r}.camera")
            cj = _item(doc, "cameras", ci, "camera")
            if cj.get("type") != "perspective" or "perspective" not in cj:
                log.warning("%s: camera on node %r is not perspective; skipped", reader.path, name)
            else:
                p = cj["perspective"]
                world = _steps_transform(steps)(0.0) if animated else static
                eye = world[:3, 3].copy()
                fwd = -world[:3, 2]
                up = world[:3, 1]
                nf, nu = np.linalg.norm(fwd), np.linalg.norm(up)
                if nf < 1e-12 or nu < 1e-12:
                    raise _Bad(f"camera node {name!r} has a degenerate transform")
                yfov = float(p["yfov"])
                if not 0.0 < yfov < math.pi:
                    raise _Bad(f"camera {name!r}: yfov must be in (0, pi) radians")
                znear = float(p.get("znear", 0.5))
                zfar = float(p.get("zfar", 20000.0))
                if not 0.0 < znear < zfar:
                    raise _Bad(f"camera {name!r}: needs 0 < znear < zfar")
                cams.append(
                    (
                        ci,
                        len(cams),
                        Camera(
                            name=name,
                            eye=eye,
                            target=eye + fwd / nf * 100.0,
                            up=up / nu,
                            yfov_deg=math.degrees(yfov),
                            znear=znear,
                            zfar=zfar,
                        ),
                    )
                )
        for c in reversed(nj.get("children") or []):
            stack.append((_index(c, f"node {ni} child"), static, steps, kind, depth, period))

    if not nodes:
        raise _Bad("the scene has no triangle meshes")
    if len(materials) > MAX_MATERIALS:
        raise _Bad(f"{len(materials)} materials, over the renderer's limit of {MAX_MATERIALS}")
    cameras = [c for _, _, c in sorted(cams, key=lambda x: (x[0], x[1]))]
    if not cameras:
        cameras = [_default_camera(meshes, nodes)]
        log.warning("%s: no cameras in the file; using a default overview", reader.path)
    return Scene(
        materials=materials,
        meshes=meshes,
        nodes=nodes,
        cameras=cameras,
        movers=movers,
        airport=airport,
        source=str(reader.path),
        lights=lights,
    )


def _default_camera(meshes: list[Mesh], nodes: list[Node]) -> Camera:
    pts = []
    for n in nodes:
        p = meshes[n.mesh].positions.astype(np.float64)
        pts.append(p @ n.matrix[:3, :3].T + n.matrix[:3, 3])
    allp = np.concatenate(pts)
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    centre = (lo + hi) / 2
    r = max(float(np.linalg.norm(hi - lo)) / 2, 1.0)
    eye = centre + np.array([0.0, 0.6, 1.0]) * r * 1.6
    return Camera("default", eye, centre, zfar=max(20000.0, 6 * r))


def load_gltf(path: str | Path, *, max_bytes: int = MAX_SCENE_BYTES) -> Scene:
    """Load a ``.gltf`` or ``.glb`` file into a :class:`Scene`.

    Raises :class:`SceneError` (naming the file) for a missing, unreadable, corrupt,
    unsafe (URI outside the scene folder) or too big (``max_bytes``, counting every
    external buffer and image) file, and for a missing texture.
    """
    path = Path(path)
    if max_bytes <= 0:
        raise ValueError("max_bytes must be positive")
    reader = _Reader(path, max_bytes)
    try:
        doc = reader.read_top()
        scene = _build(reader, doc)
    except SceneError:
        raise
    except _Bad as exc:
        raise SceneError(f"{path}: corrupt glTF: {exc}") from exc
    except RecursionError:
        raise SceneError(f"{path}: corrupt glTF: JSON nested too deeply") from None
    except (KeyError, IndexError, TypeError, ValueError, AttributeError, struct.error) as exc:
        raise SceneError(f"{path}: corrupt glTF: {type(exc).__name__}: {exc}") from exc
    log.info(
        "loaded %s: %d triangles, %d materials, %d movers, %d cameras",
        path,
        scene.triangle_count,
        len(scene.materials),
        len(scene.movers),
        len(scene.cameras),
    )
    return scene
