"""Parts of an imported airport built from apt.dat alone, on small synthetic files (no
real data needed): approach lighting by the runway end's code, the generic windsock and
beacon models with their light points."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("shapely")

from import_helpers import AC
from import_helpers import glb_json as _glb_json

from simplugin.importers.approach import FT, RED, approach_points  # noqa: E402

MINI = """I
1000 Version - test
1 600 1 0 TEST Test field
100 45.00 1 1 0.00 1 2 1 09 48.00000000 016.00000000 0 0 3 {app} 0 0 27 48.00000000 016.04000000 0 0 3 0 0 0
110 1 0.25 0.00 apron
111 48.00100000 016.01000000
112 48.00100000 016.02000000 48.00150000 016.02500000
111 48.00300000 016.02000000
113 48.00300000 016.01000000
14 48.00200000 016.01500000 100 0 Tower
15 48.00200000 016.01800000 90.0 Stand 1
18 48.00250000 016.03000000 {beacon} BCN
19 48.00050000 016.03000000 1 WS lit
19 48.00050000 016.01000000 0 WS unlit
99
"""


def _far(pts) -> float:
    return max(s for s, _t, _c in pts)


def _rows(pts, colour=None) -> dict[float, float]:
    """Width of the row of lights at each distance (m)."""
    out: dict[float, list[float]] = {}
    for s, t, c in pts:
        if colour is None or c == colour:
            out.setdefault(round(s, 1), []).append(t)
    return {s: max(ts) - min(ts) for s, ts in out.items()}


def test_approach_light_systems_by_code():
    assert approach_points(0, 45.0) == [] and approach_points(13, 45.0) is None
    alsf1, alsf2 = approach_points(1, 45.0), approach_points(2, 45.0)
    assert _far(alsf1) == pytest.approx(2400 * FT) == _far(alsf2)
    assert _rows(alsf1)[round(1000 * FT, 1)] == pytest.approx(30.0)  # the 1,000 ft bar
    red1 = [(s, t) for s, t, c in alsf1 if c == RED]
    assert red1 and all(abs(s - 200 * FT) < 1e-6 for s, _ in red1)  # terminating bar
    red2 = [(s, t) for s, t, c in alsf2 if c == RED]
    assert max(s for s, _ in red2) == pytest.approx(1000 * FT)  # side rows to 1,000 ft
    assert min(abs(t) for _, t in red2) == pytest.approx(11.0)
    assert len(red2) == 10 * 6
    cal, cal2 = approach_points(3, 45.0), approach_points(4, 45.0)
    assert _far(cal) == pytest.approx(900.0)
    assert sorted(w for w in _rows(cal).values() if w > 5) == pytest.approx([12, 30, 36, 42, 48])
    assert not any(c == RED for _, _, c in cal)
    assert max(s for s, _, c in cal2 if c == RED) == pytest.approx(270.0)
    for code in (5, 8):  # SSALR / MALSR: barrettes to 1,400 ft, RAIL to 2,400 ft
        p = approach_points(code, 45.0)
        assert _far(p) == pytest.approx(2400 * FT)
        assert sum(1 for s, _, _ in p if s > 1401 * FT) == 5
    for code in (6, 9, 10):  # SSALF / MALSF / MALS
        p = approach_points(code, 45.0)
        assert _far(p) == pytest.approx(1400 * FT) and len(p) == 7 * 5 + 14
    assert _far(approach_points(7, 45.0)) == pytest.approx(1500 * FT)
    odals = approach_points(11, 45.0)
    assert len(odals) == 7 and sorted(abs(t) for _, t, _ in odals)[-2:] == [34.5, 34.5]
    rail = approach_points(12, 45.0)
    assert len(rail) == 6 and all(t == 0 for _, t, _ in rail)


def _mini(tmp_path: Path, app: int = 8, beacon: int = 1) -> Path:
    p = tmp_path / f"mini_{app}_{beacon}.dat"
    p.write_text(MINI.format(app=app, beacon=beacon))
    return p


def test_approach_lights_in_layout_before_their_threshold(tmp_path):
    from simplugin.geodesy import LocalFrame
    from simplugin.importers.aptdat import read_aptdat
    from simplugin.importers.layout import build_layout

    apt = read_aptdat(_mini(tmp_path, app=8))
    f = LocalFrame(*apt.reference, apt.elevation_m)
    lay = build_layout(apt, f)
    thr = f.en(48.0, 16.0)  # runway 09's threshold; the runway runs east
    app = np.array([(li.x, li.y) for li in lay.lights if li.kind == "approach"])
    assert len(app) == len(approach_points(8, 45.0))  # none before runway 27
    before = thr[0] - app[:, 0]
    assert before.min() > 0 and before.max() == pytest.approx(2400 * FT, abs=0.5)
    assert np.abs(app[:, 1] - thr[1]).max() == pytest.approx(10.0, abs=0.2)  # the crossbar
    assert lay.counts["approach lights MALSR"] == 1
    lay = build_layout(read_aptdat(_mini(tmp_path, app=13)), f)
    assert lay.counts["approach light code 13 (unknown)"] == 1


@pytest.fixture(scope="module")
def mini_scene(tmp_path_factory):
    from simplugin.importers.build import write_scene
    from simplugin.scene.gltf import load_gltf

    d = tmp_path_factory.mktemp("mini")
    out = d / "mini.glb"
    rep = write_scene(_mini(d, beacon=2), out, texture_size=512)
    return rep, load_gltf(out), _glb_json(out)


def _world(scene, node):
    p = scene.meshes[node.mesh].positions
    return p @ node.matrix[:3, :3].T + node.matrix[:3, 3]


def test_windsocks_and_beacon_have_geometry(mini_scene):
    from simplugin.geodesy import LocalFrame

    rep, scene, doc = mini_scene
    a = scene.airport
    f = LocalFrame(a.lat, a.lon, a.elevation_m)
    generic = [n for n in doc["nodes"] if "generic" in n.get("extras", {}).get("simplugin", {})]
    kinds = sorted(n["extras"]["simplugin"]["generic"] for n in generic)
    # the mini field's one stand faces along its apron: no terminal block, the tower
    assert kinds == ["beacon", "tower", "windsock", "windsock"]
    socks = [n for n in scene.nodes if n.name.startswith("windsock_") and n.mesh is not None]
    assert len(socks) == 2
    want = [f.en(48.0005, 16.03), f.en(48.0005, 16.01)]
    for node in socks:
        p = _world(scene, node)
        foot = np.array([node.matrix[0, 3], -node.matrix[2, 3]])
        assert min(np.linalg.norm(foot - w) for w in want) < 0.05
        assert p[:, 1].min() == pytest.approx(0.0, abs=1e-6)
        assert 6.0 <= p[:, 1].max() <= 6.5
        sock = p[p[:, 1] > 5.0]  # streams 3.6 m along the runway (09 -> 27: east)
        assert sock[:, 0].max() - foot[0] == pytest.approx(3.6, abs=0.1)
        assert np.ptp(sock[:, 2]) < 1.0
    # the sock is orange and white in the day texture
    node = socks[0]
    mesh = scene.meshes[node.mesh]
    day = scene.materials[mesh.material].day
    h, w = day.shape[:2]
    high = _world(scene, node)[:, 1] > 5.0
    uv = mesh.texcoords[high]
    px = day[((1 - uv[:, 1]) * h).astype(int).clip(0, h - 1), (uv[:, 0] * w).astype(int)]
    colours = {tuple(c) for c in px[:, :3]}
    assert (232, 88, 24) in colours and (236, 236, 230) in colours
    beacon = next(n for n in scene.nodes if n.name.startswith("beacon_") and n.mesh is not None)
    top = _world(scene, beacon)[:, 1].max()
    assert top == pytest.approx(20.0, abs=0.01)
    # light points: the lit windsock at its mast head (not the unlit one), the beacon
    # above its housing with the type 2 (seaplane base) white and yellow beams
    ws = [li for li in scene.lights if li.kind == "apron_flood"]
    assert sum(len(li.positions) for li in ws) == 1
    assert 6.0 < ws[0].positions[0, 1] < 6.5
    beams = [li for li in scene.lights if li.kind == "beacon"]
    assert len(beams) == 2 and all(li.positions[0, 1] > top for li in beams)
    assert {li.colour for li in beams} == {(1.0, 0.95, 0.88), (1.0, 0.8, 0.1)}
    assert rep.model_triangles == sum(
        scene.meshes[n.mesh].triangle_count for n in scene.nodes if n.mesh is not None and (
            n.name.startswith(("windsock_", "beacon_", "tower_")))
    )  # fmt: skip


def test_terrain_fit_rules():
    from simplugin.importers.terrain import fit_terrain

    en = np.array([[0.0, 0.0], [1000.0, 0.0], [0.0, 1000.0], [700.0, 400.0]])
    z = 100.0 + 0.004 * en[:, 0] - 0.009 * en[:, 1]  # a known plane
    t = fit_terrain(en, z, datum_m=95.0)
    assert t.rule == "plane" and t.samples == 4 and t.rms_m < 1e-9
    assert (t.a, t.b, t.c) == pytest.approx((0.004, -0.009, 5.0))
    assert t.at(500.0, 500.0) == pytest.approx(5.0 + 2.0 - 4.5)
    np.testing.assert_allclose(t.normal @ [1.0, 0.004, 0.0], 0.0, atol=1e-12)  # along east
    assert fit_terrain(np.zeros((0, 2)), [], 95.0).rule.startswith("flat: no")
    two = fit_terrain(en[:2], z[:2], 95.0)  # too few: flat at their mean
    assert (two.a, two.b, two.c) == (0.0, 0.0, pytest.approx(z[:2].mean() - 95.0))
    line = fit_terrain([[0, 0], [10, 10], [20, 20]], [1, 2, 3], 0.0)
    assert line.rule.startswith("flat") and line.c == pytest.approx(2.0)
    steep = fit_terrain(en, 0.2 * en[:, 0], 0.0)
    assert "too steep" in steep.rule and steep.a == 0.0


def test_models_stand_on_the_stg_ground(tmp_path):
    """Three .stg objects on a tilted plane: the ground, the models, the lights, the
    parked aircraft and the cameras all follow it, in metres above apt.dat's 600 ft."""
    from PIL import Image

    from simplugin.geodesy import LocalFrame
    from simplugin.importers.aptdat import read_aptdat
    from simplugin.importers.build import write_scene
    from simplugin.scene.gltf import load_gltf

    sc = tmp_path / "scenery"
    sc.mkdir()
    (sc / "m.ac").write_text(AC)
    Image.new("RGBA", (8, 8), (200, 100, 50, 255)).save(sc / "t.png")
    apt_path = _mini(tmp_path, app=0)
    apt = read_aptdat(apt_path)
    f = LocalFrame(*apt.reference, apt.elevation_m)
    plane = (0.003, 0.006, 2.0)  # y = a e + b n + c above 182.88 m
    lines = []
    for lat, lon in ((48.002, 16.005), (48.0025, 16.03), (47.999, 16.02)):
        e, n = f.en(lat, lon)
        elev = 182.88 + plane[0] * e + plane[1] * n + plane[2]
        lines.append(f"OBJECT_STATIC m.ac {lon} {lat} {elev:.6f} 0")
    (sc / "a.stg").write_text("\n".join(lines) + "\n")
    out = tmp_path / "t.glb"
    rep = write_scene(apt_path, out, stg_paths=[sc / "a.stg"], texture_size=512)
    t = rep.terrain
    assert t["rule"] == "plane" and t["rms_m"] < 1e-3
    assert t["plane"] == pytest.approx(list(plane), abs=1e-5)
    s = load_gltf(out)

    def ground(p):
        return plane[0] * p[..., 0] - plane[1] * p[..., 2] + plane[2]

    boxes = [n for n in s.nodes if n.name.startswith("m_")]
    assert len(boxes) == 3
    for node in boxes:  # the box's base on the ground
        p = _world(s, node)
        assert p[:, 1].min() == pytest.approx(ground(node.matrix[:3, 3]), abs=1e-3)
    ac = next(n for n in s.nodes if n.name.startswith("parked_"))
    assert ac.matrix[1, 3] == pytest.approx(ground(ac.matrix[:3, 3]), abs=1e-3)
    edge = next(li for li in s.lights if li.kind == "runway_edge").positions
    np.testing.assert_allclose(edge[:, 1] - ground(edge), 0.3, atol=0.01)
    for cam in s.cameras:
        assert cam.eye[1] - ground(cam.eye) > 1.0


def test_bezier_segments_by_curvature_and_dash_quads():
    from simplugin.importers import layout as L
    from simplugin.importers.tessellate import triangulate_many

    p0, c0, c1, p1 = (np.array(v, float) for v in ([0, 0], [40, 0], [80, 40], [80, 80]))
    for ctrl in ((c0, c1), (c0, None)):
        n = L._bezier_segments(p0, *ctrl, p1)
        fine = np.vstack([L._bezier(p0, *ctrl, p1, 2000), p1])
        poly = np.vstack([L._bezier(p0, *ctrl, p1, n), p1])
        seg_a, seg_b = poly[:-1], poly[1:]
        d = np.full(len(fine), np.inf)
        for a, b in zip(seg_a, seg_b, strict=True):
            t = np.clip((fine - a) @ (b - a) / ((b - a) @ (b - a)), 0, 1)
            d = np.minimum(d, np.linalg.norm(fine - (a + t[:, None] * (b - a)), axis=1))
        assert d.max() <= L.CURVE_TOLERANCE  # within the tolerance
        half = L.CURVE_TOLERANCE
        L.CURVE_TOLERANCE = half / 4
        try:  # a 4x tighter tolerance: about twice the segments (error ~ 1 / n^2)
            assert 1.7 * n <= L._bezier_segments(p0, *ctrl, p1) <= 2.3 * n + 1
        finally:
            L.CURVE_TOLERANCE = half
    assert L._bezier_segments(p0, None, None, p1) == 1
    # a dashed line: every dash one quad (2 triangles), 3 m on, 3 m off
    polys = L._paint_line(np.array([[0.0, 0.0], [60.0, 0.0]]), L._line_style(2))
    assert len(polys) == 10
    assert len(triangulate_many(polys)[1]) == 20


def _fg_tree(tmp_path: Path) -> tuple[Path, Path]:
    """A tiny FlightGear data folder (Models/Airport/hut.xml + .ac + texture) and a
    scenery folder whose .stg names the hut with OBJECT_SHARED."""
    from PIL import Image

    fg = tmp_path / "fgdata"
    models = fg / "Models" / "Airport"
    models.mkdir(parents=True)
    (models / "hut.ac").write_text(AC)
    Image.new("RGBA", (8, 8), (90, 120, 200, 255)).save(models / "t.png")
    (models / "hut.xml").write_text(
        "<?xml version='1.0'?>\n<PropertyList><path>hut.ac</path>"
        "<offsets><z-m>0</z-m></offsets></PropertyList>\n"
    )
    sc = tmp_path / "scenery"
    sc.mkdir()
    return fg, sc


def _cli(tmp_path, *args):
    from simplugin.cli import main

    out = tmp_path / "out.glb"
    return main(["import-airport", *args, "--no-progress", "-o", str(out)]), out


def test_object_shared_resolved_under_fg_root(tmp_path, capsys, monkeypatch):
    from simplugin.scene.gltf import load_gltf

    monkeypatch.delenv("FG_ROOT", raising=False)

    fg, sc = _fg_tree(tmp_path)
    apt = _mini(tmp_path, app=0)
    (sc / "a.stg").write_text(
        "OBJECT_SHARED Models/Airport/hut.xml 16.005 48.002 186.88 0\n"
        "OBJECT_SHARED_AGL Models/Airport/hut.xml 16.02 48.0025 3.0 90\n"
    )
    base = ["--apt", str(apt), "--stg", str(sc / "a.stg"), "--texture-size", "512"]
    # without FlightGear's data folder: skipped and counted, by path
    rc, out = _cli(tmp_path, *base)
    text = capsys.readouterr().out
    assert rc == 0 and "OBJECT_SHARED Models/Airport/hut.xml (needs --fg-root) 2" in text
    assert not [n for n in load_gltf(out).nodes if n.name.startswith("hut_")]
    # with it: both placed, the AGL one 3 m above the ground (the other one's 4 m)
    rc, out = _cli(tmp_path, *base, "--fg-root", str(fg))
    text = capsys.readouterr().out
    assert rc == 0 and "needs --fg-root" not in text
    s = load_gltf(out)
    huts = sorted((n for n in s.nodes if n.name.startswith("hut_")), key=lambda n: n.matrix[0, 3])
    assert len(huts) == 2
    doc = _glb_json(out)
    assert doc["scenes"][0]["extras"]["simplugin"]["importer"]["terrain"]["samples"] == 1
    assert huts[0].matrix[1, 3] == pytest.approx(4.0, abs=1e-4)  # 186.88 - 182.88
    assert huts[1].matrix[1, 3] == pytest.approx(4.0 + 3.0, abs=1e-4)
    # the shared model's texture is in the scene's pages
    mesh = s.meshes[huts[0].mesh]
    day = s.materials[mesh.material].day
    uv = mesh.texcoords[:3].mean(axis=0)  # inside the first triangle
    h, w = day.shape[:2]
    assert tuple(day[int((1 - uv[1]) * h) % h, int(uv[0] * w) % w, :3]) == (90, 120, 200)


def test_object_shared_bad_paths(tmp_path, capsys):
    fg, sc = _fg_tree(tmp_path)
    apt = _mini(tmp_path, app=0)
    stg = sc / "a.stg"
    base = ["--apt", str(apt), "--stg", str(stg), "--texture-size", "512"]
    cases = [
        ("OBJECT_SHARED ../scenery/a.stg 16.0 48.0 180 0", ["--fg-root", str(fg)],
         "outside the FlightGear data folder (--fg-root)"),
        ("OBJECT_SHARED Models/none.xml 16.0 48.0 180 0", ["--fg-root", str(fg)],
         "model 'Models/none.xml' not found in the FlightGear data folder"),
        ("OBJECT_SHARED Models/Airport/hut.xml 16.0 48.0 180 0", ["--fg-root", str(fg / "no")],
         "not a folder"),
    ]  # fmt: skip
    for line, extra, msg in cases:
        stg.write_text(line + "\n")
        rc, out = _cli(tmp_path, *base, *extra)
        err = capsys.readouterr().err
        assert rc == 2 and msg in err and len(err.strip().splitlines()) == 1, err
        assert not out.exists()
    # a shared model's own <path> may not leave the data folder either
    (fg / "Models" / "Airport" / "out.xml").write_text(
        "<PropertyList><path>../../../scenery/a.stg</path></PropertyList>"
    )
    stg.write_text("OBJECT_SHARED Models/Airport/out.xml 16.0 48.0 180 0\n")
    rc, _ = _cli(tmp_path, *base, "--fg-root", str(fg))
    assert rc == 2 and "outside the scenery folder" in capsys.readouterr().err
