"""simplugin import-airport on the real data in ../shared/external (aptdat/, loww/):
LOWW with the FlightGear buildings, ENTC and KSFO from apt.dat alone, and every bad
input. LOWW is imported once per session (module fixture, 512-texel pages).

Without ../shared/external (or $SIMPLUGIN_EXTERNAL) the data tests are skipped with a
message naming the missing folder (shown by ``-ra``); the bad-input tests still run.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np
import pytest
from import_helpers import AC
from import_helpers import glb_json as _glb_json

from simplugin.cli import main
from simplugin.geodesy import LocalFrame
from simplugin.importers.aptdat import AptDatError, read_aptdat

shapely = pytest.importorskip("shapely")

_ROOT = Path(__file__).resolve().parents[1]
EXTERNAL = Path(os.environ.get("SIMPLUGIN_EXTERNAL", _ROOT.parent / "shared" / "external"))
HAVE = (EXTERNAL / "aptdat" / "LOWW.dat").is_file() and (EXTERNAL / "loww" / "loww.stg").is_file()
_skip = pytest.mark.skipif(
    not HAVE,
    reason=f"MISSING real data: {EXTERNAL}/aptdat and {EXTERNAL}/loww not found "
    "(set SIMPLUGIN_EXTERNAL to the shared/external folder)",
)


def needs_data(f):
    """Marked ``external`` (counted and reported by tests/conftest.py) and skipped, with
    the missing folder named, without the data."""
    return pytest.mark.external(_skip(f))


APT = EXTERNAL / "aptdat"
STG = EXTERNAL / "loww" / "loww.stg"


@pytest.fixture(scope="module")
def loww(tmp_path_factory):
    if not HAVE:
        pytest.skip(f"MISSING real data: {EXTERNAL}")
    from simplugin.importers.build import write_scene
    from simplugin.scene.gltf import load_gltf

    out = tmp_path_factory.mktemp("loww") / "loww.glb"
    rep = write_scene(APT / "LOWW.dat", out, stg_paths=[STG], texture_size=512)
    return rep, load_gltf(out), _glb_json(out), out


@pytest.fixture(scope="module")
def loww_apt():
    """LOWW's apt.dat, its local frame and its ground layout, read once per module."""
    if not HAVE:
        pytest.skip(f"MISSING real data: {EXTERNAL}")
    from simplugin.importers.layout import build_layout

    apt = read_aptdat(APT / "LOWW.dat")
    f = LocalFrame(*apt.reference, apt.elevation_m)
    return apt, f, build_layout(apt, f)


@needs_data
def test_runway_bearings_from_thresholds(loww_apt):
    apt, f, _ = loww_apt
    got = {}
    for r in apt.runways:
        a, b = r.ends
        got[a.designator] = f.bearing_deg(a.lat, a.lon, b.lat, b.lon)
        got[b.designator] = f.bearing_deg(b.lat, b.lon, a.lat, a.lon)
    # the file's own geometry: its PAPI rows give the approach course of each runway
    papi = {p.name.split()[0]: p.heading for p in apt.points if p.kind == "papi"}
    for rwy in ("11", "16", "29", "34"):
        papi_rwy = next(h for p, h in papi.items() if p == rwy) if rwy in papi else None
        assert papi_rwy is None or abs((got[rwy] - papi_rwy + 180) % 360 - 180) < 0.1, rwy
    assert abs(got["11"] - 115.93) < 0.05 and abs(got["16"] - 164.19) < 0.05
    assert abs((got["29"] - got["11"]) % 360 - 180) < 0.05  # reciprocal within convergence


@needs_data
def test_loww_scene(loww):
    rep, scene, doc, _ = loww
    a = scene.airport
    assert (a.icao, a.timezone) == ("LOWW", "Europe/Vienna")
    assert abs(a.lat - 48.1057) < 0.01 and abs(a.elevation_m - 182.9) < 0.1
    assert [c.name for c in scene.cameras] == ["tower_cab", "apron", "runway_threshold", "overview"]
    # every .stg object placed
    placed = [n for n in doc["nodes"] if "stg" in n.get("extras", {}).get("simplugin", {})]
    assert len(placed) == rep.objects == 70
    assert sum(n["extras"]["simplugin"]["model"] == "loww-apronlamp.xml" for n in placed) == 57
    # every pavement polygon went in; lights stored for light points
    assert doc["scenes"][0]["extras"]["simplugin"]["importer"]["counts"]["pavement polygons"] == 33
    lights = doc["scenes"][0]["extras"]["simplugin"]["lights"]
    kinds: dict = {}
    for g in lights:
        kinds[g["kind"]] = kinds.get(g["kind"], 0) + len(g["positions"])
    assert kinds["runway_edge"] > 100 and kinds["obstruction"] == 24
    assert kinds["apron_flood"] == 57  # the .stg lamps (the 4 windsocks are unlit)
    assert kinds["papi"] == 16 + 2 * 2  # 4 PAPI-4 and 2 VASI-2
    assert kinds["beacon"] == 2  # one beacon: white and green beams
    # the windsocks (row 19) and the beacon (row 18) as generic models
    generic = [n["extras"]["simplugin"].get("generic") for n in doc["nodes"] if "extras" in n]
    assert generic.count("windsock") == 4 and generic.count("beacon") == 1
    assert "tower" not in generic and "terminal" not in generic  # the .stg has the buildings
    # approach lights by each runway end's code: 11 and 34 ALSF-I, 29 and 16 ALSF-II
    assert rep.counts["approach lights ALSF-I"] == rep.counts["approach lights ALSF-II"] == 2
    assert len(scene.lights) == len(lights)  # the loader reads them back
    # each model with a _LIT texture uses it at night (12 buildings + the tower)
    notes = rep.counts
    assert notes["textures with _LIT night"] == 13
    assert notes["textures without _LIT (night = day x night ambient)"] == 1  # the apron lamp
    assert rep.skipped == {"ATC frequency": 12, "taxiway sign": 252}
    # and the night page really holds the light map: at the terminals' texels the night
    # is brighter than albedo x night ambient (the rule for a model without _LIT)
    from simplugin.colour import u8_to_linear

    node = next(n for n in scene.nodes if n.name.startswith("loww-terminals-west"))
    mesh = scene.meshes[node.mesh]
    mat = scene.materials[mesh.material]
    h, w = mat.night.shape[:2]
    px = np.clip((mesh.texcoords[:, 0] * w).astype(int), 0, w - 1)
    py = np.clip(((1 - mesh.texcoords[:, 1]) * h).astype(int), 0, h - 1)
    night = u8_to_linear(mat.night[py, px, :3]).mean()
    day = u8_to_linear(mat.day[py, px, :3]).mean()
    assert night > 3 * 0.015 * day
    assert scene.triangle_count == rep.triangles


@needs_data
def test_loww_radar_turns_on_the_tower(loww, loww_apt):
    rep, scene, doc, _ = loww
    apt, f, _ = loww_apt
    radar = [m for m in scene.movers.values() if m.kind == "radar"]
    assert len(radar) == 1 and radar[0].period_s == pytest.approx(1.0)
    m0, m1 = radar[0].transform_at(0.0), radar[0].transform_at(0.25)
    # a quarter turn about the vertical in a quarter second, turning in place
    np.testing.assert_allclose(m1[:3, 1], [0, 1, 0], atol=1e-6)
    assert abs(np.degrees(np.arccos(np.clip(m0[:3, 0] @ m1[:3, 0], -1, 1))) - 90) < 1e-3
    node = next(nd for nd in scene.nodes if nd.mover == radar[0].name)
    c = np.append(scene.meshes[node.mesh].positions.mean(axis=0), 1.0)
    np.testing.assert_allclose(m0 @ c, m1 @ c, atol=0.3)  # turns about its own centre
    # on top of the tower, which stands on apt.dat's tower viewpoint (row 14)
    t = apt.points_of("tower")[0]
    e, n = f.en(t.lat, t.lon)
    x, y, z = (m0 @ c)[:3]
    a, b, c0 = doc["scenes"][0]["extras"]["simplugin"]["importer"]["terrain"]["plane"]
    assert math.hypot(x - e, -z - n) < 30.0 and 100 < y - (a * x - b * z + c0) < 110


@needs_data
def test_loww_ground_elevation_from_the_stg(loww, loww_apt):
    """The ground is the plane through the 70 .stg elevations (FlightGear's terrain,
    167.2-182.1 m) in metres above apt.dat's 600 ft; every object stands on it."""
    from simplugin.importers.stg import read_stg

    rep, scene, doc, _ = loww
    t = doc["scenes"][0]["extras"]["simplugin"]["importer"]["terrain"]
    assert rep.terrain == t and t["rule"] == "plane" and t["samples"] == 70
    a, b, c = t["plane"]
    assert c == pytest.approx(188.47 - 182.88, abs=0.01)  # at the reference point
    assert 1000 * math.hypot(a, b) == pytest.approx(9.02, abs=0.01)  # m/km, down to the north
    assert t["rms_m"] == pytest.approx(0.96, abs=0.01) and t["max_m"] == pytest.approx(
        2.98, abs=0.01
    )
    apt, f, _ = loww_apt
    objs = {o.source: o for o in read_stg(STG)}
    placed = [n for n in doc["nodes"] if "stg" in n.get("extras", {}).get("simplugin", {})]
    off = []
    for node in placed:
        o = objs[node["extras"]["simplugin"]["stg"]]
        x, y, z = node["translation"]
        e, n = f.en(o.lat, o.lon)
        assert (x, -z) == pytest.approx((e, n), abs=1e-3)
        assert y == pytest.approx(a * x - b * z + c, abs=1e-4)  # on the ground plane
        off.append(y - (o.elev_m - apt.elevation_m))  # against its own .stg elevation
    assert max(abs(v) for v in off) == pytest.approx(t["max_m"], abs=1e-3)
    tower = next(n for n in placed if n["extras"]["simplugin"]["model"] == "LOWW_tower.xml")
    assert tower["translation"][1] == pytest.approx(171.27 - 182.88 + 0.29, abs=0.02)
    # the ground mesh lies on the plane, the painted lines 5 cm above it
    for node in scene.nodes:
        if node.name.startswith(("ground_", "lines_")):
            p = scene.meshes[node.mesh].positions
            h = p[:, 1] - (a * p[:, 0] - b * p[:, 2] + c)
            np.testing.assert_allclose(
                h, 0.05 if node.name.startswith("lines_") else 0.0, atol=1e-3
            )


@needs_data
def test_loww_buildings_on_apron_not_on_runways(loww, loww_apt):
    """FlightGear's axis and heading conventions checked on the data: the terminals'
    footprints lie on apt.dat's apron, and no building touches a runway."""
    from shapely.geometry import MultiPoint

    rep, scene, doc, _ = loww
    _apt, _f, lay = loww_apt
    a, b, c = doc["scenes"][0]["extras"]["simplugin"]["importer"]["terrain"]["plane"]
    runways = shapely.unary_union(lay.runway_polys)
    pavement = lay.pavement_poly.union(runways)
    feet: dict[str, list] = {}
    for node in scene.nodes:
        if node.mover is not None or not node.name.startswith(("loww-", "LOWW_")):
            continue
        mesh = scene.meshes[node.mesh]
        p = mesh.positions @ node.matrix[:3, :3].T + node.matrix[:3, 3]
        base = p[p[:, 1] - (a * p[:, 0] - b * p[:, 2] + c) < 2.0]  # above the ground
        feet.setdefault(node.name.rsplit("_", 2)[0], []).append(base[:, [0, 2]] * [1, -1])
    assert len(feet) == 14  # 13 models + the apron lamp
    for name, parts in feet.items():
        hull = MultiPoint(np.concatenate(parts)).convex_hull
        assert not hull.intersects(runways), f"{name} crosses a runway"
        if name.startswith("loww-terminals"):
            # the terminals front the apron: their footprints touch it, and lie within
            # 100 m of pavement (the piers reach into it)
            on = hull.intersection(pavement.buffer(100.0)).area / hull.area
            print(name, round(hull.distance(pavement), 2), round(on, 3))
            assert hull.distance(pavement) < 1.0, name
            assert on > 0.8, f"{name}: only {on:.0%} of its footprint near the apron"


@needs_data
@pytest.mark.parametrize(
    "icao, zone, runways", [("ENTC", "Europe/Oslo", 1), ("KSFO", "America/Los_Angeles", 4)]
)
def test_apt_only_airports_import(tmp_path, icao, zone, runways, capsys):
    from simplugin.scene.gltf import load_gltf

    out = tmp_path / f"{icao}.glb"
    rc = main(["import-airport", "--apt", str(APT / f"{icao}.dat"), "--texture-size", "512",
               "--no-progress", "-o", str(out)])  # fmt: skip
    assert rc == 0
    s = load_gltf(out)
    assert s.airport.icao == icao and s.airport.timezone == zone
    text = capsys.readouterr().out
    assert "triangles" in text and "skipped: ATC frequency" in text
    apt = read_aptdat(APT / f"{icao}.dat")
    assert len(apt.runways) == runways
    _generic_buildings_stand_clear(apt, s, out, terminals={"ENTC": 3, "KSFO": 6}[icao])
    if icao == "ENTC":  # polar night in December, polar day in June, from the sun keyframes
        import datetime as dt

        from simplugin.sun import keyframes_for

        dec = keyframes_for(s.airport, dt.date(2024, 12, 21))
        jun = keyframes_for(s.airport, dt.date(2024, 6, 21))
        assert dec.polar == "night" and jun.polar == "day"
        assert dec.night_weight(12 * 3600) > 0.0  # never full day at noon in December
        assert jun.night_weight(0) < 1.0  # never full night at midnight in June


def _generic_buildings_stand_clear(apt, scene, path, terminals: int) -> None:
    """Without .stg scenery: a generic tower on the row 14 viewpoint, its cab at the
    viewpoint's height, and terminal blocks ahead of the gates, off the pavement and
    away from the runways."""
    from simplugin.importers import generic as G
    from simplugin.importers.layout import build_layout

    f = LocalFrame(scene.airport.lat, scene.airport.lon, scene.airport.elevation_m)
    lay = build_layout(apt, f)
    doc = _glb_json(path)
    kinds = [n["extras"]["simplugin"].get("generic") for n in doc["nodes"] if "extras" in n]
    assert kinds.count("tower") == 1 and kinds.count("terminal") == terminals
    t = apt.points_of("tower")[0]
    tower = next(n for n in scene.nodes if n.name.startswith("tower_"))
    p = scene.meshes[tower.mesh].positions @ tower.matrix[:3, :3].T + tower.matrix[:3, 3]
    e, n = f.en(t.lat, t.lon)
    assert np.hypot(p[:, 0].mean() - e, -p[:, 2].mean() - n) < 0.5
    assert t.value < p[:, 1].max() < t.value + 4.0  # the cab just above the eye height
    cab = scene.cameras[0]
    assert cab.name == "tower_cab" and np.hypot(cab.eye[0] - e, -cab.eye[2] - n) > 6.4
    runways = shapely.unary_union(lay.runway_polys)
    stands = shapely.MultiPoint([f.en(s.lat, s.lon) for s in apt.points_of("startup")])
    feet = G.terminal_footprints(apt, f, lay)
    assert len(feet) == terminals
    for fp in feet:
        assert fp.distance(lay.pavement_poly) > G.GAP_M - 0.6  # off the apron (simplified 0.5)
        assert fp.distance(runways) > G.RUNWAY_CLEAR_M - 0.6
        assert fp.distance(stands) < G.REACH_M and fp.area >= G.MIN_AREA_M2  # at the gates
    nodes = [n for n in scene.nodes if n.name.startswith("terminal_")]
    assert len(nodes) == terminals
    for node, fp in zip(nodes, feet, strict=True):  # each block stands on its footprint
        q = scene.meshes[node.mesh].positions
        assert set(np.round(q[:, 1], 3)) == {0.0, G.TERMINAL_HEIGHT_M}
        d = shapely.distance(fp.boundary, shapely.points(q[:, [0, 2]] * [1, -1]))
        assert d.max() < 0.01


# -- bad input: clear one-line error, exit 2, nothing written


def _cli_fails(capsys, tmp_path, *args) -> str:
    out = tmp_path / "out.glb"
    rc = main(["import-airport", *args, "--no-progress", "-o", str(out)])
    err = capsys.readouterr().err
    assert rc == 2 and len(err.strip().splitlines()) == 1, err
    assert not out.exists() and not list(tmp_path.glob("out.glb.*"))
    return err


MINI = """I
1000 Version - test
1 600 1 0 TEST Test field
100 45.00 1 1 0.00 1 2 1 09 48.00000000 016.00000000 0 0 3 1 0 0 27 48.00000000 016.04000000 0 0 3 1 0 0
110 1 0.25 0.00 apron
111 48.00100000 016.01000000
112 48.00100000 016.02000000 48.00150000 016.02500000
111 48.00300000 016.02000000
113 48.00300000 016.01000000
14 48.00200000 016.01500000 100 0 Tower
15 48.00200000 016.01800000 90.0 Stand 1
"""


def test_mini_file_and_unknown_codes(tmp_path, capsys):
    p = tmp_path / "mini.dat"
    p.write_text(MINI + "1500 some future row\n1500 again\n99\n")
    apt = read_aptdat(p)
    assert apt.skipped == {1500: 2}
    assert len(apt.runways) == 1 and len(apt.pavements) == 1
    assert main(["import-airport", "--apt", str(p), "--texture-size", "512", "--no-progress",
                 "-o", str(tmp_path / "m.glb")]) == 0  # fmt: skip
    assert "unknown row code 1500 2" in capsys.readouterr().out


def test_truncated_file(tmp_path, capsys):
    p = tmp_path / "cut.dat"
    p.write_text(MINI)  # no 99 line
    assert "truncated" in _cli_fails(capsys, tmp_path, "--apt", str(p))
    p.write_text(MINI.split("113")[0])  # ends inside the pavement polygon
    err = _cli_fails(capsys, tmp_path, "--apt", str(p))
    assert "inside the polygon of line 5" in err


def test_legacy_layout_refused(tmp_path, capsys):
    p = tmp_path / "old.dat"
    p.write_text(
        "I\n850 Version - old\n1 600 1 0 OLD Old\n10 48.0 16.0 09x 90.0 3000 0.0 0.0 150 111111 1 0 0 0.25 0 0000.0000\n99\n"
    )
    assert "legacy apt.dat 850 layout (row code 10" in _cli_fails(capsys, tmp_path, "--apt", str(p))
    p.write_text("I\n1000 Version\n1 600 1 0 OLD Old\n10 48.0 16.0 09x 90.0 3000\n99\n")
    with pytest.raises(AptDatError, match="row code 10 is the legacy 810/850"):
        read_aptdat(p)


def _scenery(tmp_path: Path, stg_line: str, ac: str = AC, png: bytes | None = None) -> Path:
    from PIL import Image

    sc = tmp_path / "scenery"
    sc.mkdir()
    (sc / "m.ac").write_text(ac)
    if png is None:
        Image.new("RGBA", (8, 8), (200, 100, 50, 255)).save(sc / "t.png")
    else:
        (sc / "t.png").write_bytes(png)
    (sc / "a.stg").write_text(stg_line + "\n")
    (tmp_path / "mini.dat").write_text(MINI + "99\n")
    return sc / "a.stg"


def test_stg_model_missing_or_outside(tmp_path, capsys):
    stg = _scenery(tmp_path, "OBJECT_STATIC nothere.ac 16.01 48.002 180 0")
    err = _cli_fails(capsys, tmp_path, "--apt", str(tmp_path / "mini.dat"), "--stg", str(stg))
    assert "line 1: model 'nothere.ac' not found" in err
    stg.write_text("OBJECT_STATIC ../mini.dat 16.01 48.002 180 0\n")
    err = _cli_fails(capsys, tmp_path, "--apt", str(tmp_path / "mini.dat"), "--stg", str(stg))
    assert "outside the scenery folder" in err


def test_stg_small_model_placed_and_shared_skipped(tmp_path, capsys):
    stg = _scenery(
        tmp_path,
        "OBJECT_STATIC m.ac 16.01 48.002 180 90\nOBJECT_SHARED Models/x.xml 16 48 0 0\nOBJECT_SIGN x 16 48 0 0",
    )
    out = tmp_path / "s.glb"
    assert main(["import-airport", "--apt", str(tmp_path / "mini.dat"), "--stg", str(stg),
                 "--texture-size", "512", "--no-progress", "-o", str(out)]) == 0  # fmt: skip
    text = capsys.readouterr().out
    assert "OBJECT_SHARED Models/x.xml (needs --fg-root) 1" in text and "stg OBJECT_SIGN 1" in text
    doc = _glb_json(out)
    node = next(n for n in doc["nodes"] if "stg" in n.get("extras", {}).get("simplugin", {}))
    # heading 90 counter-clockwise: the model's AC3D +x (south at heading 0) points east
    from simplugin.scene.gltf import load_gltf

    s = load_gltf(out)
    box = next(n for n in s.nodes if n.name.startswith("m_0"))
    p = s.meshes[box.mesh].positions @ box.matrix[:3, :3].T
    span = p.max(axis=0) - p.min(axis=0)
    assert span[0] == pytest.approx(10.0, abs=1e-3) and span[2] == pytest.approx(0.0, abs=0.01)
    assert node["extras"]["simplugin"]["elevation_m"] == 180.0
    # double-sided (SURF 0x30): both faces
    assert s.meshes[box.mesh].triangle_count == 4


def test_malformed_ac_names_file_and_line(tmp_path, capsys):
    stg = _scenery(
        tmp_path, "OBJECT_STATIC m.ac 16.01 48.002 180 0", ac=AC.replace("10 5 0", "10 five 0")
    )
    err = _cli_fails(capsys, tmp_path, "--apt", str(tmp_path / "mini.dat"), "--stg", str(stg))
    assert "m.ac: line 11:" in err


def test_undecodable_texture(tmp_path, capsys):
    stg = _scenery(
        tmp_path, "OBJECT_STATIC m.ac 16.01 48.002 180 0", png=b"\x89PNG\r\n\x1a\nbroken"
    )
    err = _cli_fails(capsys, tmp_path, "--apt", str(tmp_path / "mini.dat"), "--stg", str(stg))
    assert "t.png: texture cannot be decoded" in err


def test_ac_reader_latin1_nested_crease():
    import tempfile
    from collections import Counter

    from simplugin.importers.ac3d import AcError, iter_objects, read_ac, triangles

    text = AC.replace('name "box"', 'name "Gebäude"').replace(
        "kids 0",
        'kids 1\nOBJECT poly\nname "kid"\nloc 0 0 5\nrot 0 0 1 0 1 0 -1 0 0\nnumvert 3\n0 0 0\n1 0 0\n0 1 0\nnumsurf 1\nSURF 0x10\nrefs 3\n0 0 0\n1 0 0\n2 0 0\nkids 0',
    )
    with tempfile.NamedTemporaryFile("wb", suffix=".ac", delete=False) as f:
        f.write(text.encode("latin-1"))
    m = read_ac(f.name)
    objs = list(iter_objects(m.root))
    assert [o.name for o, _, _ in objs] == ["", "Gebäude", "kid"]
    kid, mat, _ = objs[2]
    t = triangles(kid, mat, Counter())
    # rot then loc: x -> -z, moved 5 m along +z
    np.testing.assert_allclose(t.positions[1], [0, 0, 4], atol=1e-9)
    Path(f.name).write_text(AC.replace("refs 4", "refs 9"))
    with pytest.raises(AcError, match=r"line \d+:"):
        read_ac(f.name)
    os.unlink(f.name)


@needs_data
def test_import_airport_json_summary(tmp_path, capsys):

    out = tmp_path / "ENTC.glb"
    rc = main(["import-airport", "--apt", str(APT / "ENTC.dat"), "--texture-size", "512",
               "--no-progress", "--json", "-o", str(out)])  # fmt: skip
    assert rc == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 1  # one JSON object, nothing else on stdout
    rep = json.loads(lines[0])
    assert rep["icao"] == "ENTC" and rep["path"] == str(out) and rep["triangles"] > 0
    assert rep["skipped"]["ATC frequency"] > 0 and rep["seconds"] > 0
