"""Shared by the importer tests: an AC3D sample (one textured, double-sided quad in a world
object) and the JSON chunk of a written .glb."""

from __future__ import annotations

import json
import struct
from pathlib import Path


def glb_json(path: Path) -> dict:
    """The JSON chunk of a .glb file."""
    data = path.read_bytes()
    n = struct.unpack_from("<I", data, 12)[0]
    return json.loads(data[20 : 20 + n])


AC = """AC3Db
MATERIAL "m" rgb 0.5 0.5 0.5  amb 0.2 0.2 0.2  emis 0 0 0  spec 0 0 0  shi 10  trans 0
OBJECT world
kids 1
OBJECT poly
name "box"
texture "t.png"
numvert 4
0 0 0
10 0 0
10 5 0
0 5 0
numsurf 1
SURF 0x30
mat 0
refs 4
0 0 0
1 1 0
2 1 1
3 0 1
kids 0
"""
