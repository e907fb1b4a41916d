"""The committed airport (assets/airport.glb) through the loader: what the issue asks of it."""

from __future__ import annotations

import numpy as np
import pytest

from simplugin.scene import default_scene_path, load_scene, scene_summary
from simplugin.scene.airport import layout as L
from simplugin.scene.airport.ground import apron_lamps
from simplugin.scene.gltf import GltfMaterial


@pytest.fixture(scope="module")
def scene():
    return load_scene()


def test_default_path_and_size():
    p = default_scene_path()
    assert p.name == "airport.glb" and p.is_file()
    assert p.stat().st_size <= 20 * 1024 * 1024


def test_counts(scene):
    assert 67_000 <= scene.triangle_count <= 82_000
    assert len(scene.materials) <= 16
    for m in scene.materials:
        assert isinstance(m, GltfMaterial) and m.has_day_texture and m.has_night_texture
        assert m.day.shape == (1024, 1024, 4) and m.night.shape == (1024, 1024, 4)
    assert len(scene.movers) >= 6
    kinds = {m.kind for m in scene.movers.values()}
    assert kinds == {"aircraft", "vehicle"}
    names = [c.name for c in scene.cameras]
    assert names[0] == "tower_cab"
    assert {"tower_cab", "apron", "runway_threshold", "overview"} <= set(names)
    a = scene.airport
    assert (a.icao, a.lat, a.lon, a.elevation_m, a.timezone) == (
        "LOWW",
        48.1103,
        16.5697,
        183.0,
        "Europe/Vienna",
    )


def test_summary_matches(scene):
    info = scene_summary(scene)
    assert info["triangles"] == scene.triangle_count
    assert sum(m["triangles"] * m["instances"] for m in info["meshes"]) == scene.triangle_count
    assert len(info["movers"]) == len(scene.movers)


def _ndc(cam, p, aspect=16 / 9):
    clip = cam.projection_matrix(aspect) @ cam.view_matrix() @ np.append(p, 1.0)
    return clip[:3] / clip[3], clip[3]


@pytest.mark.parametrize(
    "what, point",
    [
        ("runway centre", (0.0, 0.0, L.RWY_Z)),
        ("terminal airside façade", (0.0, 8.0, L.TERMINAL[1])),
        ("gate A12 aircraft", (L.GATE_X[11], 4.0, L.STAND_NOSE_Z - 15.0)),
        ("gate A6 aircraft", (L.GATE_X[5], 4.0, L.STAND_NOSE_Z - 25.0)),
    ],
)
def test_tower_cab_sees(scene, what, point):
    ndc, w = _ndc(scene.camera("tower_cab"), np.asarray(point))
    assert w > 0, what
    assert np.all(np.abs(ndc[:2]) < 1.0), (what, ndc)


def test_tower_cab_eye_is_at_the_cab(scene):
    c = scene.camera("tower_cab")
    assert L.TOWER_CAB_FLOOR < c.eye[1] < L.TOWER_CAB_FLOOR + 7
    assert np.hypot(c.eye[0] - L.TOWER_XZ[0], c.eye[2] - L.TOWER_XZ[1]) < 12


def test_movers_are_pure_and_move(scene):
    moved = 0
    for mv in scene.movers.values():
        # pure: the same time gives the same pose whatever was asked before (forward,
        # then backward through the same times; issue 17: this compared a call with itself)
        times = (0.0, 123.4, 57.0, 3600.0 * 7.25, 123.4)
        forward = [mv.transform_at(t) for t in times]
        backward = [mv.transform_at(t) for t in reversed(times)][::-1]
        for f, b in zip(forward, backward, strict=True):
            np.testing.assert_array_equal(f, b)
        np.testing.assert_array_equal(forward[1], forward[4])
        a, b = mv.transform_at(100.0), mv.transform_at(103.0)
        if np.linalg.norm(a[:3, 3] - b[:3, 3]) > 1.0:
            moved += 1
        # loops: one period later it is where it was
        np.testing.assert_allclose(
            mv.transform_at(40.0), mv.transform_at(40.0 + mv.period_s), atol=1e-6
        )
        for t in np.linspace(0, mv.period_s, 50):
            p = mv.transform_at(float(t))[:3, 3]
            assert np.all(np.abs(p[[0, 2]]) <= L.HALF_EXTENT), (mv.name, t, p)
            if mv.kind == "vehicle":
                assert abs(p[1]) < 1e-6
    assert moved >= 6


def test_mover_nodes_reference_movers(scene):
    refs = {n.mover for n in scene.nodes if n.mover}
    assert refs == set(scene.movers)


def _night_rgb(material, x, z):
    px, py = L._px("apron", L.APRON, x, z, x, z)
    return material.night[int(py), int(px), :3].astype(float)


def test_apron_night_has_lamp_pools(scene):
    apron = next(m for m in scene.materials if m.name == "apron")
    masts = [lp for lp in apron_lamps() if L.APRON[0] < lp.x < L.APRON[2] and lp.z == -440.0]
    for lp in masts[2:6]:
        under = _night_rgb(apron, lp.x + 0.5, lp.z + 0.5).mean()
        between = _night_rgb(apron, lp.x + 50.0, lp.z + 0.5).mean()
        far = _night_rgb(apron, lp.x + 0.5, lp.z + 60.0).mean()
        assert under > between + 15 and under > far + 30, (lp, under, between, far)
    # the day texture has no such pattern: the pool is baked into the night texture only
    day = apron.day[..., :3].astype(float).mean(axis=2)
    assert day.std() < 40


def test_terminal_windows_partly_lit(scene):
    term = next(m for m in scene.materials if m.name == "terminal")
    day = term.day[: 5 * 128, :, :3].astype(float)
    night = term.night[: 5 * 128, :, :3].astype(float)
    glass = day[..., 2] > day[..., 0] + 15  # bluish glazing
    lit = glass & (night.mean(axis=2) > 60)
    frac = lit.sum() / glass.sum()
    assert 0.25 < frac < 0.9, frac


def test_street_lamp_pools_sit_under_the_poles(scene):
    pav = next(m for m in scene.materials if m.name == "pavement")
    rect = next(s for s in L.surfaces() if s.name == "road_h").rects[0]
    x0, x1, _ = L.ROADS_H[0]
    checked = 0
    for x, z in L.street_lamp_positions():
        if not (x0 + 20 < x < x1 - 20 and abs(z - L.LANDSIDE_ROAD_Z) < L.ROAD_HALF):
            continue
        at = []
        for dx in (0.0, 20.0):
            px, py = L._px("road_h", rect, x + dx, z, x + dx, z)
            at.append(pav.night[min(int(py), 1023), min(int(px), 1023), :3].astype(float).mean())
        assert at[0] > 1.5 * at[1], (x, z, at)
        checked += 1
    assert checked > 20
