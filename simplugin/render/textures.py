"""Textures and framebuffer copies on the current GL context.

* Day and night textures go into two ``sampler2DArray`` (one layer per material, every
  layer the same size, resized where needed) with an sRGB internal format, so the sampler
  decodes to linear. moderngl cannot ask for an sRGB texture *array*, so the storage is
  re-specified with ``glTexImage3D`` through ctypes on the current context (libOpenGL/libGL,
  dispatched by glvnd to EGL, glfw or the host).
* :func:`blit_framebuffer`: ``glBlitFramebuffer`` (moderngl has no blit), for the upscale.
* :func:`colour_texture`: a render target's colour texture, stored in B, G, R, A order
  where the driver allows it (``glTexImage2D`` with ``GL_BGRA``, through ctypes: moderngl
  always uploads ``GL_RGBA``). llvmpipe copies BGRA8 to BGRA8 on a fast path that skips
  its shader pipeline; on any other pair of formats the adapt policy's upscale costs 2-3x
  as much (docs/performance.md, "Session 8").
"""

from __future__ import annotations

import ctypes

import moderngl
import numpy as np
from PIL import Image

from ..errors import ContextError
from .glstate import system_gl

GL_TEXTURE_2D = 0x0DE1
GL_TEXTURE_2D_ARRAY = 0x8C1A
GL_BGRA = 0x80E1
GL_SRGB8_ALPHA8 = 0x8C43
GL_RGBA = 0x1908
GL_UNSIGNED_BYTE = 0x1401
MAX_LAYER_SIZE = 2048


def _libgl() -> ctypes.CDLL:
    _gl = system_gl()
    if _gl is None:
        raise ContextError("no system GL library (libOpenGL/libGL) for glTexImage3D")
    if _gl.glTexImage3D.argtypes is None:
        _gl.glTexImage3D.argtypes = (
            [ctypes.c_uint, ctypes.c_int, ctypes.c_int]
            + [ctypes.c_int] * 4
            + [
                ctypes.c_uint,
                ctypes.c_uint,
                ctypes.c_void_p,
            ]
        )
        _gl.glTexImage2D.argtypes = (
            [ctypes.c_uint, ctypes.c_int, ctypes.c_int]
            + [ctypes.c_int] * 3
            + [ctypes.c_uint, ctypes.c_uint, ctypes.c_void_p]
        )
        _gl.glBindTexture.argtypes = [ctypes.c_uint, ctypes.c_uint]
        _gl.glBindFramebuffer.argtypes = [ctypes.c_uint, ctypes.c_uint]
        _gl.glBlitFramebuffer.argtypes = [ctypes.c_int] * 8 + [ctypes.c_uint, ctypes.c_uint]
    return _gl


GL_READ_FRAMEBUFFER = 0x8CA8
GL_DRAW_FRAMEBUFFER = 0x8CA9
GL_COLOR_BUFFER_BIT = 0x4000
GL_NEAREST = 0x2600
GL_LINEAR = 0x2601


def blit_framebuffer(
    ctx: moderngl.Context,
    src: moderngl.Framebuffer,
    src_rect: tuple[int, int, int, int],
    dst: moderngl.Framebuffer,
    dst_rect: tuple[int, int, int, int],
    *,
    linear: bool = True,
) -> None:
    """``glBlitFramebuffer`` of the colour buffer from ``src_rect`` of ``src`` to ``dst_rect``
    of ``dst`` (x, y, w, h), stretched with linear (or nearest) filtering: the adapt policy's
    upscale. moderngl's ``copy_framebuffer`` blits only same-size, nearest. The draw binding
    is left on ``dst``."""
    gl = _libgl()
    sx, sy, sw, sh = src_rect
    dx, dy, dw, dh = dst_rect
    dst.use()
    gl.glBindFramebuffer(GL_READ_FRAMEBUFFER, src.glo)
    gl.glBindFramebuffer(GL_DRAW_FRAMEBUFFER, dst.glo)
    gl.glBlitFramebuffer(
        sx, sy, sx + sw, sy + sh, dx, dy, dx + dw, dy + dh,
        GL_COLOR_BUFFER_BIT, GL_LINEAR if linear else GL_NEAREST,
    )  # fmt: skip
    gl.glBindFramebuffer(GL_READ_FRAMEBUFFER, dst.glo)


def release_framebuffer(fbo: moderngl.Framebuffer) -> None:
    """Release ``fbo``. When it is the context's current framebuffer, framebuffer 0 is bound
    first: else moderngl binds the deleted name again the next time it restores its binding
    (a framebuffer made later: GL_INVALID_OPERATION, "non-gen name")."""
    ctx = fbo.ctx
    if ctx.fbo is not None and ctx.fbo.glo == fbo.glo:
        ctx.detect_framebuffer(0).use()
    fbo.release()


def colour_texture(ctx: moderngl.Context, size: tuple[int, int]) -> moderngl.Texture:
    """An RGBA colour texture of ``size`` to render into, its storage re-specified in
    B, G, R, A order (``GL_RGBA`` with ``GL_BGRA`` data: the driver picks a BGRA8 format
    where it has one). Reads and writes through moderngl still see R, G, B, A: GL converts.
    Without the system GL library it is moderngl's RGBA8 texture, which is only slower."""
    w, h = int(size[0]), int(size[1])
    tex = ctx.texture((w, h), 4)
    if system_gl() is None:
        return tex
    gl = _libgl()
    tex.use(0)
    gl.glBindTexture(GL_TEXTURE_2D, tex.glo)
    gl.glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA, w, h, 0, GL_BGRA, GL_UNSIGNED_BYTE, None)
    # a refused call has no effect (the texture keeps moderngl's storage); clear the flag
    _ = ctx.error
    return tex


def _fit(img: np.ndarray, size: int) -> np.ndarray:
    img = np.asarray(img)
    if img.ndim == 2:
        img = np.repeat(img[..., None], 3, axis=2)
    if img.shape[2] == 3:
        img = np.concatenate([img, np.full(img.shape[:2] + (1,), 255, np.uint8)], axis=2)
    if img.shape[0] != size or img.shape[1] != size:
        img = np.asarray(
            Image.fromarray(img, "RGBA").resize((size, size), Image.Resampling.LANCZOS)
        )
    return np.ascontiguousarray(img, dtype=np.uint8)


# Texture filtering by quality. On llvmpipe 8x anisotropic filtering costs about 3x the
# frame time of plain trilinear (measured: 125 ms vs 38 ms at 640x360, tower view, on a
# loaded machine), and nearest-mip bilinear another ~20 %, so "auto" picks "fast" on a
# software rasterizer and "high" on a GPU.
QUALITY = {
    "high": ((moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR), 8.0),
    "fast": ((moderngl.LINEAR_MIPMAP_NEAREST, moderngl.LINEAR), 1.0),
}


def srgb_texture_array(
    ctx: moderngl.Context, images: list[np.ndarray], size: int, quality: str = "high"
) -> moderngl.TextureArray:
    """One sRGB8_ALPHA8 texture array (mipmapped) from top-row-first images."""
    # GL's row 0 is v = 0, the image bottom (texcoords use v = 0 at the bottom).
    data = np.stack([_fit(im, size)[::-1] for im in images])
    data = np.ascontiguousarray(data)
    tex = ctx.texture_array((size, size, len(images)), 4, data.tobytes())
    gl = _libgl()
    tex.use(0)
    gl.glBindTexture(GL_TEXTURE_2D_ARRAY, tex.glo)
    gl.glTexImage3D(
        GL_TEXTURE_2D_ARRAY,
        0,
        GL_SRGB8_ALPHA8,
        size,
        size,
        len(images),
        0,
        GL_RGBA,
        GL_UNSIGNED_BYTE,
        data.ctypes.data_as(ctypes.c_void_p),
    )
    tex.build_mipmaps()
    tex.filter, tex.anisotropy = QUALITY[quality]
    return tex
