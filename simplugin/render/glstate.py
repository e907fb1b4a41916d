"""Raw OpenGL through the system's GL library (ctypes): the one loader, the host-state guard.

:func:`system_gl` loads libOpenGL / libGL once (glvnd, Linux); :class:`GLState` reads and
restores the GL state the embedding API promises to leave as found;
:func:`software_renderer` tells a CPU rasteriser from a GPU by the context's renderer string.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import logging
from typing import Any

log = logging.getLogger(__name__)

_SOFTWARE_NAMES = ("llvmpipe", "softpipe", "swrast", "swiftshader", "software")
_gl: ctypes.CDLL | None = None
_gl_tried = False


def system_gl() -> ctypes.CDLL | None:
    """The system's GL library (libOpenGL.so.0, libGL.so.1, ...), loaded once; None if absent."""
    global _gl, _gl_tried
    if not _gl_tried:
        _gl_tried = True
        names = (
            "libOpenGL.so.0",
            "libGL.so.1",
            ctypes.util.find_library("OpenGL"),
            ctypes.util.find_library("GL"),
        )
        for name in names:
            if not name:
                continue
            try:
                _gl = ctypes.CDLL(name)
                break
            except OSError:
                continue
        if _gl is None:
            log.info("no system GL library found (tried %s)", ", ".join(n for n in names if n))
    return _gl


def software_renderer(ctx: Any) -> bool:
    """True when the GL renderer is a CPU rasteriser (llvmpipe, softpipe, swrast, SwiftShader)."""
    try:
        renderer = str(ctx.info.get("GL_RENDERER", ""))
    except Exception:  # noqa: BLE001 - an odd context must not break timing
        return False
    low = renderer.lower()
    return any(k in low for k in _SOFTWARE_NAMES)


_GL_CONSTS = {
    "FRAMEBUFFER_BINDING": 0x8CA6,
    "READ_FRAMEBUFFER_BINDING": 0x8CAA,
    "VIEWPORT": 0x0BA2,
    "SCISSOR_BOX": 0x0C10,
    "CURRENT_PROGRAM": 0x8B8D,
    "VERTEX_ARRAY_BINDING": 0x85B5,
    "ARRAY_BUFFER_BINDING": 0x8894,
    "ACTIVE_TEXTURE": 0x84E0,
    "TEXTURE_BINDING_2D": 0x8069,
    "TEXTURE_BINDING_2D_ARRAY": 0x8C1D,
    "SAMPLER_BINDING": 0x8919,
    "BLEND_SRC_RGB": 0x80C9,
    "BLEND_DST_RGB": 0x80C8,
    "BLEND_SRC_ALPHA": 0x80CB,
    "BLEND_DST_ALPHA": 0x80CA,
    "BLEND_EQUATION_RGB": 0x8009,
    "BLEND_EQUATION_ALPHA": 0x883D,
    "DEPTH_FUNC": 0x0B74,
    "DEPTH_WRITEMASK": 0x0B72,
    "COLOR_WRITEMASK": 0x0C23,
    "CULL_FACE_MODE": 0x0B45,
    "FRONT_FACE": 0x0B46,
    "UNPACK_ALIGNMENT": 0x0CF5,
    "PACK_ALIGNMENT": 0x0D05,
    "POLYGON_MODE": 0x0B40,
}
_GL_CAPS = {
    "BLEND": 0x0BE2,
    "DEPTH_TEST": 0x0B71,
    "CULL_FACE": 0x0B44,
    "SCISSOR_TEST": 0x0C11,
    "STENCIL_TEST": 0x0B90,
    "FRAMEBUFFER_SRGB": 0x8DB9,
    "PROGRAM_POINT_SIZE": 0x8642,
    "POLYGON_OFFSET_FILL": 0x8037,
}
_GL_TEXTURE0 = 0x84C0
_GL_UNITS = 4  # texture units the renderer and the overlay use (0..3)


class GLState:
    """Raw OpenGL state, read and written through the system's GL library (ctypes).

    :meth:`capture` returns a snapshot dict, :meth:`restore` puts one back. The embedding
    API uses it to leave a host's state exactly as found; the tests use it to check that.
    Linux (libOpenGL / libGL through glvnd) only; elsewhere ``available`` is False.
    """

    def __init__(self) -> None:
        self.gl: Any = system_gl()  # ctypes functions: untyped by nature
        self.available = self.gl is not None

    def _ints(self, pname: int, n: int = 4) -> tuple[int, ...]:
        buf = (ctypes.c_int * 16)()
        self.gl.glGetIntegerv(ctypes.c_uint(pname), buf)
        return tuple(buf[:n])

    def _floats(self, pname: int, n: int = 4) -> tuple[float, ...]:
        buf = (ctypes.c_float * 16)()
        self.gl.glGetFloatv(ctypes.c_uint(pname), buf)
        return tuple(round(v, 6) for v in buf[:n])

    def capture(self) -> dict[str, Any]:
        if not self.available:
            return {}
        gl = self.gl
        gl.glIsEnabled.restype = ctypes.c_ubyte
        st: dict[str, Any] = {}
        counts = {"VIEWPORT": 4, "SCISSOR_BOX": 4, "COLOR_WRITEMASK": 4, "POLYGON_MODE": 2}
        for name, pname in _GL_CONSTS.items():
            if name in ("TEXTURE_BINDING_2D", "TEXTURE_BINDING_2D_ARRAY", "SAMPLER_BINDING"):
                continue
            st[name] = self._ints(pname, counts.get(name, 1))
        for name, cap in _GL_CAPS.items():
            st[name] = bool(gl.glIsEnabled(ctypes.c_uint(cap)))
        st["COLOR_CLEAR_VALUE"] = self._floats(0x0C22, 4)
        st["DEPTH_CLEAR_VALUE"] = self._floats(0x0B73, 1)
        active = st["ACTIVE_TEXTURE"][0]
        units = []
        for i in range(_GL_UNITS):
            gl.glActiveTexture(ctypes.c_uint(_GL_TEXTURE0 + i))
            units.append(
                (
                    self._ints(_GL_CONSTS["TEXTURE_BINDING_2D"], 1)[0],
                    self._ints(_GL_CONSTS["TEXTURE_BINDING_2D_ARRAY"], 1)[0],
                    self._ints(_GL_CONSTS["SAMPLER_BINDING"], 1)[0],
                )
            )
        gl.glActiveTexture(ctypes.c_uint(active))
        st["TEXTURE_UNITS"] = tuple(units)
        return st

    def restore(self, st: dict[str, Any]) -> None:
        if not self.available or not st:
            return
        gl = self.gl
        u = ctypes.c_uint
        for name, cap in _GL_CAPS.items():
            (gl.glEnable if st[name] else gl.glDisable)(u(cap))
        gl.glBindFramebuffer(u(0x8CA9), u(st["FRAMEBUFFER_BINDING"][0]))  # DRAW_FRAMEBUFFER
        gl.glBindFramebuffer(u(0x8CA8), u(st["READ_FRAMEBUFFER_BINDING"][0]))  # READ_FRAMEBUFFER
        gl.glViewport(*map(ctypes.c_int, st["VIEWPORT"]))
        gl.glScissor(*map(ctypes.c_int, st["SCISSOR_BOX"]))
        gl.glBlendFuncSeparate(
            u(st["BLEND_SRC_RGB"][0]),
            u(st["BLEND_DST_RGB"][0]),
            u(st["BLEND_SRC_ALPHA"][0]),
            u(st["BLEND_DST_ALPHA"][0]),
        )
        gl.glBlendEquationSeparate(u(st["BLEND_EQUATION_RGB"][0]), u(st["BLEND_EQUATION_ALPHA"][0]))
        gl.glDepthFunc(u(st["DEPTH_FUNC"][0]))
        gl.glDepthMask(ctypes.c_ubyte(st["DEPTH_WRITEMASK"][0]))
        gl.glColorMask(*(ctypes.c_ubyte(v) for v in st["COLOR_WRITEMASK"]))
        gl.glCullFace(u(st["CULL_FACE_MODE"][0]))
        gl.glFrontFace(u(st["FRONT_FACE"][0]))
        gl.glPolygonMode(u(0x0408), u(st["POLYGON_MODE"][0]))  # FRONT_AND_BACK
        gl.glPixelStorei(u(0x0CF5), ctypes.c_int(st["UNPACK_ALIGNMENT"][0]))
        gl.glPixelStorei(u(0x0D05), ctypes.c_int(st["PACK_ALIGNMENT"][0]))
        gl.glClearColor(*(ctypes.c_float(v) for v in st["COLOR_CLEAR_VALUE"]))
        gl.glClearDepth(ctypes.c_double(st["DEPTH_CLEAR_VALUE"][0]))
        for i, (tex2d, tex2da, sampler) in enumerate(st["TEXTURE_UNITS"]):
            gl.glActiveTexture(u(_GL_TEXTURE0 + i))
            gl.glBindTexture(u(0x0DE1), u(tex2d))  # TEXTURE_2D
            gl.glBindTexture(u(0x8C1A), u(tex2da))  # TEXTURE_2D_ARRAY
            gl.glBindSampler(u(i), u(sampler))
        gl.glActiveTexture(u(st["ACTIVE_TEXTURE"][0]))
        gl.glUseProgram(u(st["CURRENT_PROGRAM"][0]))
        gl.glBindVertexArray(u(st["VERTEX_ARRAY_BINDING"][0]))
        gl.glBindBuffer(u(0x8892), u(st["ARRAY_BUFFER_BINDING"][0]))  # ARRAY_BUFFER

    def reset_defaults(self) -> None:
        """The state the renderer expects on entry (GL defaults for what it does not set)."""
        if not self.available:
            return
        gl = self.gl
        u = ctypes.c_uint
        for cap in _GL_CAPS.values():
            gl.glDisable(u(cap))
        gl.glDepthFunc(u(0x0201))  # LESS
        gl.glDepthMask(ctypes.c_ubyte(1))
        gl.glColorMask(*(ctypes.c_ubyte(1) for _ in range(4)))
        gl.glPolygonMode(u(0x0408), u(0x1B02))  # FILL
        gl.glBlendEquationSeparate(u(0x8006), u(0x8006))  # FUNC_ADD
        gl.glPixelStorei(u(0x0CF5), ctypes.c_int(1))
        gl.glPixelStorei(u(0x0D05), ctypes.c_int(1))
