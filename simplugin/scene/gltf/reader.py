"""Reading a glTF file: the JSON or GLB container, buffers (embedded, data: URIs or files
inside the scene folder), buffer views, accessors and images, all counted against the
size limits."""

from __future__ import annotations

import base64
import io
import json
import struct
import urllib.parse
from pathlib import Path

import numpy as np
from PIL import Image

from ...errors import SceneError
from . import limits
from .checks import Json, _Bad, _index, _item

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


class _Reader:
    def __init__(self, path: Path, max_bytes: int):
        self.path = path
        self.folder = path.parent.resolve()
        self.max_bytes = max_bytes
        self.bytes_read = 0
        self.bin_chunk: bytes | None = None
        self._buffers: dict[int, bytes] = {}
        self._images: dict[int, np.ndarray] = {}
        self.pixels = 0  # decoded texture pixels so far (limits.MAX_TOTAL_TEXTURE_PIXELS)

    def count_pixels(self, n: int, what: str) -> None:
        self.pixels += n
        if self.pixels > limits.MAX_TOTAL_TEXTURE_PIXELS:
            raise SceneError(
                f"{self.path}: textures exceed the limit of {limits.MAX_TOTAL_TEXTURE_PIXELS} decoded "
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

    def read_top(self) -> Json:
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

    def _parse_glb(self, data: bytes) -> Json:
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
    def buffer(self, doc: Json, i: int) -> bytes:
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

    def view_bytes(self, doc: Json, vi: int) -> tuple[memoryview, int, int | None]:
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

    def accessor(self, doc: Json, ai: int) -> np.ndarray:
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
    def image(self, doc: Json, ii: int) -> np.ndarray:
        if ii in self._images:
            return self._images[ii]
        im = _item(doc, "images", ii, "image")
        name = im.get("uri") or im.get("name") or f"image {ii}"
        raw: bytes | memoryview
        if "bufferView" in im:
            raw, _, _ = self.view_bytes(doc, _index(im["bufferView"], f"image {ii}.bufferView"))
        elif "uri" in im:
            raw = self._uri_bytes(im["uri"], f"image {name!r}")
        else:
            raise _Bad(f"image {ii} has neither uri nor bufferView")
        try:
            with Image.open(io.BytesIO(raw)) as pil:
                if pil.width * pil.height > limits.MAX_TEXTURE_PIXELS:
                    raise SceneError(
                        f"{self.path}: texture {name!r} is {pil.width}x{pil.height}, over the "
                        f"limit of {limits.MAX_TEXTURE_PIXELS} pixels"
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
