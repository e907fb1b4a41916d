"""The host's eyepoint and the channel's frustum: NMEA and CANaerospace position decoding,
the conversion to the scene's local frame, offsets, channel matrices, and a render."""

from __future__ import annotations

import math
import struct

import numpy as np
import pymap3d
import pytest

from bus_adapters.canaerospace import CanAerospaceProfile
from bus_adapters.nmea import decode_sentence, sentence
from bus_adapters.updates import PositionUpdate, TimeUpdate
from simplugin.eyepoint import Channel, EyepointTracker, look_angles, roll_angle
from simplugin.scene.model import Airport, Camera

LOWW = Airport()  # 48.1103 N, 16.5697 E, 183 m


def test_nmea_position_only_when_asked():
    rmc = sentence("GPRMC,042002,A,4806.5440,N,01634.5347,E,0.0,0.0,010524,6.0,E,A")
    assert [type(u) for u in decode_sentence(rmc).updates] == [TimeUpdate]
    t, p = decode_sentence(rmc, position=True).updates
    assert p.lat == pytest.approx(48 + 6.544 / 60) and p.lon == pytest.approx(16 + 34.5347 / 60)
    gga = sentence("GPGGA,042005,3348.1200,S,15112.6000,W,1,08,0.9,212.5,M,0.0,M,,")
    assert decode_sentence(gga).ignored == "GGA"
    (g,) = decode_sentence(gga, position=True).updates
    assert (g.lat, g.lon, g.alt_m) == (pytest.approx(-33.802), pytest.approx(-151.21), 212.5)
    no_fix = sentence("GPGGA,042005,,,,,0,00,,,M,,M,,")
    assert decode_sentence(no_fix, position=True).ignored == "no_fix"
    (h,) = decode_sentence(sentence("HEHDT,271.5,T"), position=True).updates
    assert h.heading_deg == 271.5
    assert decode_sentence(sentence("HEHDT,400.0,T"), position=True).reject == "out_of_range"


def test_can_body_attitude_and_position_frames():
    p = CanAerospaceProfile()

    def frame(value):
        return bytes([1, 2, 0, 0]) + struct.pack(">f", value)

    for can_id, field, value in [
        (311, "pitch_deg", -3.5),
        (312, "roll_deg", 12.0),
        (321, "heading_deg", 116.0),
        (1036, "lat", 48.12),
        (1037, "lon", 16.56),
        (1038, "alt_m", 250.0),
    ]:
        (u,) = p.decode(can_id, frame(value)).updates
        assert isinstance(u, PositionUpdate)
        assert getattr(u, field) == pytest.approx(value, abs=1e-5)
    assert p.decode(311, frame(95.0)).reject == "out_of_range"


# The CANaerospace v1.7 identifier table (normal operation data), as transcribed in
# Pavel Kirienko's libcanaerospace, canaerospace/include/canaerospace/param_id/nod_default.h
# (CANAS_NOD_DEF_*): the ids the shipped DBC gives the standard roles.
CANAS_V17 = {
    "body_pitch": 311,  # BODY_PITCH_ANGLE, deg, nose up +
    "body_roll": 312,  # BODY_ROLL_ANGLE, deg, roll right +
    "heading": 321,  # HEADING_ANGLE, deg
    "air_temperature": 324,  # STATIC_AIR_TEMPERATURE, K
    "static_pressure": 326,  # STATIC_PRESSURE, hPa
    "wind_speed": 333,  # WIND_SPEED, m/s
    "wind_direction": 334,  # WIND_DIRECTION, deg
    "latitude": 1036,  # GPS_AIRCRAFT_LATITUDE, deg
    "longitude": 1037,  # GPS_AIRCRAFT_LONGITUDE, deg
    "altitude": 1038,  # GPS_AIRCRAFT_HEIGHT_ABOVE_ELLIPSOID, m
    "utc": 1200,  # UTC
    "date": 1206,  # DATE
}


def test_the_shipped_ids_are_the_standard_table():
    roles = CanAerospaceProfile().roles
    assert {r: roles[r] for r in CANAS_V17} == CANAS_V17


def test_1038_is_height_above_the_ellipsoid_lowered_by_the_geoid():
    def frame(value):
        return bytes([1, 2, 0, 0]) + struct.pack(">f", value)

    (u,) = CanAerospaceProfile(geoid_m=45.5).decode(1038, frame(250.0)).updates
    assert u.alt_m == pytest.approx(204.5)
    (u,) = CanAerospaceProfile().decode(1038, frame(250.0)).updates
    assert u.alt_m == pytest.approx(250.0)  # default: the host sends MSL there
    with pytest.raises(ValueError):
        CanAerospaceProfile(geoid_m=float("nan"))
    from bus_adapters import open_source

    with open_source("can://virtual/geoid_test?geoid_m=45.5") as src:
        assert src.profile.geoid_m == 45.5


BASE = Camera("tower", np.array([0.0, 50.0, 0.0]), np.array([0.0, 40.0, -100.0]))


def test_host_eyepoint_in_the_scene_frame():
    e = EyepointTracker(LOWW, "host")
    assert e.camera(BASE) is BASE  # nothing from the host yet
    # 1 km north-east of the reference, 300 m above it, heading east, nose 5 deg down
    lat, lon, h = pymap3d.enu2geodetic(1000.0, 1000.0, 300.0, LOWW.lat, LOWW.lon, LOWW.elevation_m)
    e.apply(PositionUpdate(lat=lat, lon=lon, alt_m=h))
    e.apply(PositionUpdate(heading_deg=90.0, pitch_deg=-5.0))
    cam = e.camera(BASE)
    assert cam.eye == pytest.approx([1000.0, 300.0, -1000.0], abs=1e-3)  # +X east, -Z north
    assert look_angles(cam) == pytest.approx((90.0, -5.0))
    # RMC only (no altitude): the base camera's height is kept
    e2 = EyepointTracker(LOWW, "host")
    e2.apply(PositionUpdate(lat=lat, lon=lon))
    assert e2.camera(BASE).eye[1] == pytest.approx(50.0, abs=0.2)
    assert EyepointTracker(LOWW, "fixed").camera(BASE) is BASE


def test_host_eyepoint_with_a_body_offset_and_roll():
    e = EyepointTracker(LOWW, "host+offset", offset_m=(10.0, 0.0, 2.0))
    e.apply(PositionUpdate(lat=LOWW.lat, lon=LOWW.lon, alt_m=LOWW.elevation_m))
    e.apply(PositionUpdate(heading_deg=0.0, pitch_deg=0.0, roll_deg=30.0))
    cam = e.camera(BASE)
    # 10 m ahead (north: -Z), 2 m along the rolled up axis (up and to the right)
    assert cam.eye == pytest.approx(
        [2.0 * math.sin(math.radians(30)), 2.0 * math.cos(math.radians(30)), -10.0], abs=1e-6
    )
    assert roll_angle(cam, *look_angles(cam)) == pytest.approx(30.0)
    with pytest.raises(ValueError):
        EyepointTracker(LOWW, "moving")


def test_channel_heading_offset_keeps_the_horizon_and_the_roll():
    base = EyepointTracker(LOWW, "host")
    base.apply(
        PositionUpdate(lat=LOWW.lat, lon=LOWW.lon, heading_deg=10.0, pitch_deg=-15.0, roll_deg=5.0)
    )
    cam = base.camera(BASE)
    side = Channel(heading_deg=60.0, pitch_deg=2.0).camera(cam)
    assert look_angles(side) == pytest.approx((70.0, -13.0))
    assert roll_angle(side, *look_angles(side)) == pytest.approx(5.0)


def test_channel_projection_symmetric_and_off_axis():
    cam = Camera("c", np.zeros(3), np.array([0.0, 0.0, -1.0]), yfov_deg=40.0, znear=1.0, zfar=100.0)
    # no channel settings: the camera's own projection
    assert Channel().matrices(cam, 1.6) == {}
    assert np.allclose(Channel().projection(1.6, cam), cam.projection_matrix(1.6))
    # hfov 60 at aspect 2: vfov from it
    left, right, _bottom, t = Channel(hfov_deg=60.0).edges(2.0, 40.0)
    assert (left, right) == pytest.approx((-30.0, 30.0))
    assert math.tan(math.radians(t)) == pytest.approx(math.tan(math.radians(30)) / 2.0)
    # off-axis: a point on the left edge direction lands on NDC x = -1, the top on y = +1
    ch = Channel(frustum_deg=(-20.0, 40.0, -10.0, 25.0))
    P = ch.projection(1.0, cam)
    for ax, ay, nx, ny in [
        (-20.0, 0.0, -1.0, None),
        (40.0, 0.0, 1.0, None),
        (0.0, 25.0, None, 1.0),
        (0.0, -10.0, None, -1.0),
    ]:
        d = np.array([math.tan(math.radians(ax)), math.tan(math.radians(ay)), -1.0, 1.0]) * 10.0
        d[3] = 1.0
        clip = P @ d
        if nx is not None:
            assert clip[0] / clip[3] == pytest.approx(nx)
        if ny is not None:
            assert clip[1] / clip[3] == pytest.approx(ny)
    with pytest.raises(ValueError):
        Channel(frustum_deg=(10.0, -10.0, -5.0, 5.0))
    with pytest.raises(ValueError):
        Channel(hfov_deg=200.0)


def test_settings_and_run_flags_reach_the_channel(tmp_path):
    import json

    from simplugin.cli import main

    report = tmp_path / "r.json"
    rc = main(
        ["run", "--source", "none", "--offscreen", "--scene", "test", "--size", "160x100",
         "--frames", "5", "--channel-heading", "45", "--frustum=-20,40,-10,25",
         "--eyepoint", "host", "--report", str(report)]
    )  # fmt: skip
    assert rc == 0
    rep = json.loads(report.read_text())
    assert rep["channel"]["heading_deg"] == 45.0
    assert rep["channel"]["frustum_deg"] == [-20.0, 40.0, -10.0, 25.0]
    assert rep["eyepoint"]["mode"] == "host" and rep["eyepoint"]["updates"] == 0
    P = np.array(rep["channel"]["projection"])
    assert P[0, 2] == pytest.approx(
        (math.tan(math.radians(40)) + math.tan(math.radians(-20)))
        / (math.tan(math.radians(40)) - math.tan(math.radians(-20)))
    )
    with pytest.raises(SystemExit) as exc:
        main(["run", "--frustum=1,2,3", "--source", "none"])
    assert exc.value.code == 2


def test_run_with_the_host_eyepoint_from_a_replayed_nmea_host(tmp_path):
    """RMC + GGA + HDT replayed into ``simplugin run --eyepoint host``: the report's eyepoint
    is where the host said, in the scene's frame, and the picture differs from the fixed
    camera's."""
    import json

    from PIL import Image

    from simplugin.cli import main

    lat, lon, h = pymap3d.enu2geodetic(0.0, 100.0, 50.0, LOWW.lat, LOWW.lon, LOWW.elevation_m)

    def ddmm(value, width):
        d = int(abs(value))
        return f"{d:0{width}d}{(abs(value) - d) * 60:07.4f}"

    lat_s, lon_s = ddmm(lat, 2), ddmm(lon, 3)
    lines = [
        sentence(f"GPRMC,100000,A,{lat_s},N,{lon_s},E,0.0,180.0,010524,,,A"),
        sentence(f"GPGGA,100000,{lat_s},N,{lon_s},E,1,08,0.9,{h:.1f},M,0.0,M,,"),
        sentence("HEHDT,180.0,T"),
    ]
    log = tmp_path / "host.nmea"
    log.write_text("\n".join(lines) + "\n")
    shots = {}
    for mode in ("fixed", "host"):
        report = tmp_path / f"{mode}.json"
        rc = main(
            ["run", "--source", f"replay://{log}?speed=0", "--offscreen", "--scene", "test",
             "--size", "160x100", "--frames", "8", "--eyepoint", mode, "--capture-at", "10:00",
             "--capture", str(tmp_path / f"{mode}.png"), "--report", str(report),
             "--channel-heading", "30", "--hfov", "50"]
        )  # fmt: skip
        assert rc == 0
        rep = json.loads(report.read_text())
        shots[mode] = np.asarray(Image.open(tmp_path / f"{mode}.png"), dtype=float)
    eye = rep["eyepoint"]
    assert eye["mode"] == "host" and eye["heading_deg"] == 180.0
    assert eye["enu_m"] == pytest.approx([0.0, 100.0, 50.0], abs=0.2)  # 4-decimal minutes
    assert np.abs(shots["host"] - shots["fixed"]).mean() > 5.0
    # the view the frame was rendered with: at the host's eye, turned by the channel
    view = eye["view"]
    assert view["eye_m"] == pytest.approx([0.0, 50.0, -100.0], abs=0.2)  # world: -Z north
    assert view["heading_deg"] == pytest.approx(210.0)  # the host's 180 + the channel's 30
    pitch = view["pitch_deg"]  # the host sent none: the base camera's
    assert rep["channel"]["edges_deg"][:2] == [-25.0, 25.0]
    assert rep["hud"] is None  # no --hud
    lat_text = f"{lat:.5f}N {lon:.5f}E"
    assert (
        view["text"][0] == f"eyepoint host  {lat_text}  {h:.0f} m  hdg 180.0  (E +0 N +100 U +50 m)"
    )
    assert view["text"][1].startswith(
        f"view hdg 210.0 pitch {pitch:+.1f}  channel hdg +30.0 pitch +0.0  fov 50.0x"
    )


def test_the_hud_shows_the_eyepoint_and_the_channel(tmp_path):
    import json

    from simplugin.cli import main

    log = tmp_path / "host.nmea"
    log.write_text(sentence("HEHDT,90.0,T") + "\n")
    report = tmp_path / "r.json"
    rc = main(
        ["run", "--source", f"replay://{log}?speed=0", "--offscreen", "--scene", "test",
         "--size", "160x100", "--frames", "6", "--hud", "--eyepoint", "host+offset",
         "--frustum=-20,40,-10,25", "--report", str(report)]
    )  # fmt: skip
    assert rc == 0
    rep = json.loads(report.read_text())
    hud = rep["hud"]
    assert "eyepoint host+offset [0, 0, 0] m  hdg 90.0" in hud
    (line,) = [x for x in hud if x.startswith("view ")]
    assert line.startswith("view hdg 90.0 pitch ")  # the host's heading, the base pitch
    assert line.endswith("channel hdg +0.0 pitch +0.0  fov 60.0x35.0 (edges -20, 40, -10, 25)")


def test_eyepoint_and_channel_texts():
    from simplugin.eyepoint import Channel, EyepointTracker

    t = EyepointTracker(LOWW, mode="fixed")
    assert t.text() == "fixed"
    t = EyepointTracker(LOWW, mode="host")
    assert t.text() == "host (nothing from the host yet: the fixed camera)"
    t.apply(type("P", (), {"lat": -33.5, "lon": -70.25, "pitch_deg": -2.0})())
    assert t.text().startswith("host  33.50000S 70.25000W  pitch -2.0  (E ")
    assert t.text().endswith(" U - m)")  # no altitude from the host
    assert Channel().text(16 / 9, 40.0).startswith("default  fov ")
    assert Channel(heading_deg=-60, hfov_deg=60, vfov_deg=40).text(1.5, 40.0) == (
        "hdg -60.0 pitch +0.0  fov 60.0x40.0"
    )
