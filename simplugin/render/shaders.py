"""Shader loading: one ``.glsl`` file per program in ``shaders/``.

The file holds both stages behind ``#if defined VERTEX_SHADER`` /
``#elif defined FRAGMENT_SHADER`` (the moderngl-window convention). The loader
inserts the stage's ``#define`` after ``#version``, expands ``#include "path"``
(relative to ``shaders/``, depth-limited) and puts ``#line`` directives around
every included chunk, with a source-string number per file, so a compiler
error can be mapped back to *file:line*; :class:`~simplugin.errors.ShaderError`
carries that mapping.
"""

from __future__ import annotations

import re
from pathlib import Path

import moderngl

from ..errors import ShaderError
from ..paths import shaders_dir

_INCLUDE = re.compile(r'^\s*#include\s+"([^"]+)"\s*$')
_MAX_DEPTH = 8
_STAGES = ("VERTEX_SHADER", "FRAGMENT_SHADER")


def _expand(path: Path, files: list[Path], depth: int = 0) -> list[str]:
    if depth > _MAX_DEPTH:
        raise ShaderError(f"{path}: #include nested deeper than {_MAX_DEPTH}")
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ShaderError(f"cannot read shader {path}: {exc}") from exc
    if path not in files:
        files.append(path)
    file_no = files.index(path)
    out: list[str] = []
    for lineno, line in enumerate(text.splitlines(), start=1):
        m = _INCLUDE.match(line)
        if m:
            inc = (shaders_dir() / m.group(1)).resolve()
            out += _expand(inc, files, depth + 1)
            out.append(f"#line {lineno + 1} {file_no}")
        else:
            out.append(line)
    return out


def preprocess(name: str, stage: str, defines: tuple[str, ...] = ()) -> tuple[str, list[Path]]:
    """Source for one stage of ``shaders/<name>`` and the list of files (index = source number).

    ``defines`` are extra ``#define`` names for a variant of the program (e.g. ``INSTANCED``)."""
    files: list[Path] = []
    lines = _expand(shaders_dir() / name, files)
    if not lines or not lines[0].startswith("#version"):
        raise ShaderError(f"{name}: the first line must be #version")
    extra = [f"#define {d}" for d in defines]
    lines = [lines[0], f"#define {stage}", *extra, "#line 2 0"] + lines[1:]
    return "\n".join(lines) + "\n", files


def _explain(message: str, files: list[Path]) -> str:
    # Mesa: "0:12(3): error: ..."; NVIDIA: "0(12) : error ...": replace the source number.
    def sub(m: re.Match) -> str:
        i = int(m.group(1))
        name = files[i].name if i < len(files) else f"source {i}"
        return f"{name}:{m.group(2)}"

    return re.sub(r"\b(\d+)[:(](\d+)\)?", sub, message, count=3)


def load_program(
    ctx: moderngl.Context, name: str, defines: tuple[str, ...] = ()
) -> moderngl.Program:
    """Compile and link ``shaders/<name>`` (both stages), with ``defines`` for a variant."""
    vs, files = preprocess(name, _STAGES[0], defines)
    fs, _ = preprocess(name, _STAGES[1], defines)
    try:
        return ctx.program(vertex_shader=vs, fragment_shader=fs)
    except Exception as exc:  # moderngl raises a plain Error with the driver log
        raise ShaderError(f"{name}: {_explain(str(exc), files)}") from exc
