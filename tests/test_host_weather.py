"""Weather a rig can see: the timeout back to the configured default, the weather in the
status back to the host, the HUD line and the report; the FlightGear capture through
``simplugin monitor``."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from bus_adapters.nmea import decode_sentence, encode_status
from bus_adapters.updates import HostStatus, WeatherUpdate
from simplugin.cli import main
from simplugin.state import Weather, typical_weather
from simplugin.weather_track import WeatherTracker

FG = Path(__file__).resolve().parents[2] / "shared/external/flightgear/fg2020_loww_link.nmea"


def test_weather_times_out_to_the_configured_default_with_a_flag():
    default = typical_weather("clear")
    t = WeatherTracker(default, timeout_s=5.0)
    assert t.now(0.0).source == "configured" and t.now(0.0).age_s is None
    t.apply(WeatherUpdate(condition="fog", visibility_m=300.0, temperature_c=4.0), 1.0)
    r = t.now(5.9)
    assert r.weather.condition == "fog" and r.weather.visibility_m == 300.0
    assert r.source == "host" and r.age_s == pytest.approx(4.9) and r.extra["temperature_c"] == 4.0
    r = t.now(6.1)
    assert r.timed_out and r.weather == default and r.extra == {} and t.timeouts == 1
    assert r.as_dict()["timed_out"] is True and "timed_out" in r.text()
    # the host comes back: its fields over the default again
    t.apply(WeatherUpdate(visibility_m=800.0), 7.0)
    r = t.now(7.0)
    assert r.source == "host" and r.weather.condition == "clear" and r.weather.visibility_m == 800.0


def test_no_timeout_keeps_the_last_weather():
    t = WeatherTracker(Weather(), timeout_s=0.0)
    t.apply(WeatherUpdate(condition="snow"), 0.0)
    assert t.now(1e6).weather.condition == "snow" and t.now(1e6).source == "host"


def test_status_back_to_the_host_carries_the_weather():
    s = HostStatus(42, 60.0, 5.5, 0, 1.0, 1, "fog", 600.0, "host", 0.4)
    text = encode_status(s)
    assert text.startswith("$PSIMS,42,60.0,5.50,0,1,fog,600,host,0.4*")
    r = decode_sentence(text, accept="ig").updates[0]
    assert (r.frame, r.weather, r.visibility_m, r.weather_source, r.weather_age_s) == (
        42,
        "fog",
        600.0,
        "host",
        0.4,
    )
    # the five-field form (before the weather) still decodes
    old = encode_status(HostStatus(1, 60.0, 5.0, 0, 1.0, 1))
    assert old.count(",") == 5 and decode_sentence(old, accept="ig").updates[0].weather is None


def test_simulation_weather_timeout_hud_and_report(tmp_path):
    from simplugin.app import FrameLoop, LoopOptions, Simulation
    from simplugin.scene.testscene import build_test_scene
    from simplugin.settings import Settings

    class Queue:
        def __init__(self, batches):
            self.batches = batches
            self.clock_options = {"weather_timeout_s": 2.0}

        def poll(self):
            return self.batches.pop(0) if self.batches else []

    src = Queue([[WeatherUpdate(condition="rain", intensity=0.5, pressure_hpa=1000.0)]])
    sim = Simulation(Settings(), build_test_scene().airport, src, wall=0.0)
    t1 = sim.step(1.0)
    assert t1.weather.condition == "rain" and t1.weather_info.source == "host"
    assert "1000.0 hPa" in t1.weather_info.text()
    t2 = sim.step(3.5)
    assert t2.weather.condition == "clear" and t2.weather_info.timed_out

    s = Settings().override(
        {
            "scene.path": "test",
            "display.mode": "offscreen",
            "display.size": (160, 90),
            "clock.weather": "overcast",
            "report.json": str(tmp_path / "r.json"),
        }
    )
    FrameLoop(s, LoopOptions(frames=5), say=lambda m: None).run()
    rep = json.loads((tmp_path / "r.json").read_text())
    assert rep["weather"]["condition"] == "overcast" and rep["weather"]["source"] == "configured"
    assert rep["clock"]["rate_source"] in ("configured", "host")


def run_monitor(capsys, url):
    assert main(["monitor", "--source", url, "--json"]) == 0
    return [json.loads(line) for line in capsys.readouterr().out.splitlines() if line.strip()]


@pytest.mark.external
def test_flightgear_capture_through_the_monitor(capsys):
    """The real FlightGear 2020.3.16 link: locked, weather decoded, the junk first seconds
    rejected by field with their valid fields kept."""
    if not FG.is_file():
        pytest.skip(f"capture {FG} absent")
    lines = run_monitor(capsys, f"replay://{FG}?speed=0")
    last = lines[-1]
    assert last["type"] == "state" and last["clock"] == "locked" and last["source"] == "ended"
    w = last["weather"]
    assert w["source"] == "host" and w["condition"] == "fog" and w["visibility_m"] == 600.0
    assert w["temperature_c"] == pytest.approx(9.2) and w["pressure_hpa"] == pytest.approx(
        1013.5, abs=0.1
    )
    c = last["counters"]
    # 1.4370 bar in the first three checksummed MDA: the pressure only is rejected
    assert c["field_rejects"] == {"MDA.pressure_hpa:out_of_range": 3}
    # the Nasal-free protocol's sentences carry no checksum: rejected whole by default
    assert c["rejects"] == {"no_checksum": 872}
    assert c["accepted"]["TimeUpdate"] == 436 and c["accepted"]["RateUpdate"] == 436
    updates = [x for x in lines if x["type"] == "update" and x["kind"] == "WeatherUpdate"]
    junk = [u for u in updates if u.get("temperature_c") == 34.8]
    assert junk and all("pressure_hpa" not in u for u in junk)  # temperature kept, pressure not
    assert {u.get("condition") for u in updates} >= {"clear", "overcast", "fog"}


@pytest.mark.external
def test_flightgear_capture_without_checksums_keeps_xdr_fields(capsys):
    if not FG.is_file():
        pytest.skip(f"capture {FG} absent")
    last = run_monitor(capsys, f"replay://{FG}?speed=0&require_checksum=false")[-1]
    c = last["counters"]
    assert c["rejects"] == {}
    assert c["field_rejects"] == {
        "MDA.pressure_hpa:out_of_range": 3,
        "XDR.pressure_hpa:out_of_range": 3,
    }
