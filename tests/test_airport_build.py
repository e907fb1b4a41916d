"""The generator: deterministic for a seed, a conforming ground grid, the build command."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from simplugin.scene.airport import build_glb, layout
from simplugin.scene.gltf import load_gltf


# Two full builds of the airport: about 35 s on an idle 2-core machine, over 120 s with
# the machine loaded three times over (issue 17's stress run), so a longer limit here.
@pytest.mark.timeout(600)
def test_same_seed_same_bytes_and_loads(tmp_path):
    a, sa = build_glb(7)
    b, sb = build_glb(7)
    assert a == b and sa == sb
    p = tmp_path / "a.glb"
    p.write_bytes(a)
    s = load_gltf(p)
    assert s.triangle_count == sa["triangles"]
    assert 67_000 <= s.triangle_count <= 82_000
    assert len(s.movers) == sa["movers"] and len(s.materials) == sa["materials"]


def test_different_seed_differs():
    from simplugin.scene.airport.ground import apron_lamps, paint_grass

    d1, _ = paint_grass(np.random.default_rng([1, 1]), apron_lamps())
    d2, _ = paint_grass(np.random.default_rng([2, 1]), apron_lamps())
    d1b, _ = paint_grass(np.random.default_rng([1, 1]), apron_lamps())
    assert not np.array_equal(d1, d2)
    np.testing.assert_array_equal(d1, d1b)


def test_ground_is_one_conforming_grid():
    cells = layout.ground_cells()
    pos = np.concatenate([c[0] for c in cells.values()])
    tris = sum(len(c[2]) for c in cells.values())
    xs, zs = layout.grid_lines(layout.surfaces())
    # every cell of the grid exactly once: area and count
    assert tris == 2 * (len(xs) - 1) * (len(zs) - 1)
    quads = pos.reshape(-1, 4, 3)
    area = np.abs((quads[:, 1, 0] - quads[:, 0, 0]) * (quads[:, 0, 2] - quads[:, 2, 2])).sum()
    assert area == np.float64((2 * layout.HALF_EXTENT) ** 2)
    # shared corners only: the distinct vertices are the grid's nodes (no T-junctions)
    assert len(np.unique(pos[:, [0, 2]], axis=0)) == len(xs) * len(zs)
    for _mat, (_p, uv, _t) in cells.items():
        assert uv.min() >= -1e-9 and uv.max() <= 1 + 1e-9


@pytest.mark.timeout(600)
def test_build_command(tmp_path):
    out = tmp_path / "x" / "airport.glb"
    out.parent.mkdir()  # no command creates a file output's folder (simplugin.outputs)
    from ttys import run_with_tty_stderr

    # on a terminal: a progress bar over the build's stages on stderr, the JSON on stdout
    code, stdout, tty = run_with_tty_stderr(
        ["build-airport", "--seed", "3", "-o", str(out), "--json"], timeout=500
    )
    assert code == 0, tty
    import json

    built = json.loads(stdout)
    assert out.is_file() and built["triangles"] > 0 and built["output"] == str(out)
    assert "build-airport: textures" in tty and "build-airport: encoding" in tty
    r = subprocess.run(
        [sys.executable, "-m", "simplugin", "scene-info", "--scene", str(out), "--json"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 0, r.stderr
    info = json.loads(r.stdout)
    assert info["cameras"][0]["name"] == "tower_cab"
    assert all(m["day_texture"] and m["night_texture"] for m in info["materials"])
