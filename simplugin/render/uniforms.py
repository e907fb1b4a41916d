"""Uniform data as the shaders want it: float32 bytes, GL's column-major matrices, and
uniforms that a shader variant's compiler removed skipped instead of raising."""

from __future__ import annotations

import moderngl
import numpy as np


def f4(m: np.ndarray) -> bytes:
    """A numpy row-major 4x4 as GL column-major float32 bytes."""
    return np.ascontiguousarray(np.asarray(m, np.float32).T).tobytes()


class Uniforms:
    """Writes a program's uniforms as float32 bytes; uniforms the GLSL compiler
    removed (unused in a variant of a shader) are skipped instead of raising."""

    def __init__(self, program: moderngl.Program):
        self._m: dict[str, moderngl.Uniform] = {}
        for name in program:
            member = program[name]
            if isinstance(member, moderngl.Uniform):
                self._m[name] = member

    def mat4(self, name: str, m: np.ndarray) -> None:
        if name in self._m:
            self._m[name].write(f4(m))

    def raw(self, name: str, data: bytes) -> None:
        if name in self._m:
            self._m[name].write(data)

    def vec(self, name: str, v) -> None:
        if name in self._m:
            self._m[name].write(np.asarray(v, np.float32).tobytes())

    def float(self, name: str, v: float) -> None:
        if name in self._m:
            self._m[name].value = float(v)
