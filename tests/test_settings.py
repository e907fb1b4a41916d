"""Settings: defaults, TOML loading, strict keys and values, flag overrides."""

from __future__ import annotations

import re
from datetime import date
from pathlib import Path

import pytest

from simplugin.errors import ConfigError
from simplugin.settings import Settings, describe, load_settings

DOCS = Path(__file__).resolve().parents[1] / "docs"


def write(tmp_path, text: str) -> Path:
    p = tmp_path / "rig.toml"
    p.write_text(text)
    return p


def test_defaults_are_documented_and_sane():
    s = Settings()
    assert s.source.url == "none"
    assert s.budget.fps == 100.0 and s.budget.policy == "report"
    assert s.display.size == (1280, 720) and s.display.vsync is False
    rows = describe()
    assert len(rows) == len({k for k, _, _ in rows}) >= 30
    assert all(doc.strip() for _, _, doc in rows)


def test_example_file_loads_and_names_every_key():
    path = DOCS / "rig.example.toml"
    s = Settings.load(path)
    assert s == Settings(), "the example's uncommented values must be the defaults"
    text = path.read_text()
    for dotted, _, _ in describe():
        section, key = dotted.split(".")
        assert f"[{section}]" in text
        assert re.search(rf"^#?\s*{key}\s*=", text, re.M), f"{dotted} missing from the example"


def test_full_file(tmp_path):
    p = write(
        tmp_path,
        """
[source]
url = "can://virtual/rig1"
dbc = "profiles/rig.dbc"
ids = { utc = 1300 }
node_id = 7
host_node = 1
status_rate_hz = 2.0
[airport]
lat = 47.26
lon = 11.34
timezone = "Europe/Vienna"
[scene]
path = "test"
keyframes = { t2 = "06:00", t4 = "07:30", t6 = "18:30", t7 = "20:00" }
[clock]
date = 2024-12-21
time = "16:30"
rate = 60
weather = "snow"
[display]
mode = "offscreen"
size = [640, 360]
[budget]
fps = 60
policy = "adapt"
min_scale = 0.4
""",
    )
    s = Settings.load(p)
    assert s.source.url == "can://virtual/rig1" and s.source.ids == {"utc": 1300}
    assert s.source.dbc == str(tmp_path / "profiles" / "rig.dbc")  # relative to the file
    assert s.source.node_id == 7 and s.source.host_node == 1
    assert s.scene.path == "test"
    assert s.scene.keyframes["t6"] == "18:30"
    assert s.clock.date == date(2024, 12, 21) and s.clock.rate == 60.0
    assert s.start_seconds == 16 * 3600 + 30 * 60
    assert s.display.size == (640, 360) and s.display.mode == "offscreen"
    assert s.budget.fps == 60.0 and s.budget.policy == "adapt" and s.budget.min_scale == 0.4

    from simplugin.scene.model import Airport

    a = s.airport_for(Airport())
    assert a.lat == 47.26 and a.lon == 11.34 and a.icao == "LOWW"  # unset: the scene's


@pytest.mark.parametrize(
    "text, names",
    [
        ("[budget]\npolcy = 'strict'\n", ["[budget] polcy", "policy"]),
        ("[budgets]\n", ["[budgets]", "budget"]),
        ("[budget]\npolicy = 'fast'\n", ["[budget] policy", "report, adapt, strict"]),
        ("[budget]\nfps = 0\n", ["[budget] fps", ">= 1"]),
        ("[budget]\nfps = 'many'\n", ["[budget] fps", "number"]),
        ("[budget]\nstrict_consecutive = 2.5\n", ["strict_consecutive", "integer"]),
        ("[display]\nsize = '1280by720'\n", ["[display] size", "WIDTHxHEIGHT"]),
        ("[display]\nsize = '0x720'\n", ["[display] size", "1 to 8192"]),
        ("[display]\nvsync = 'yes'\n", ["[display] vsync", "true or false"]),
        ("[airport]\nlat = 91\n", ["[airport] lat", "<= 90"]),
        ("[airport]\ntimezone = 'Mars/Olympus'\n", ["[airport] timezone", "Mars/Olympus"]),
        ("[clock]\ntime = '25:00'\n", ["[clock] time", "HH:MM"]),
        ("[clock]\ndate = 'tomorrow'\n", ["[clock] date", "YYYY-MM-DD"]),
        ("[clock]\nweather = 'hail'\n", ["[clock] weather", "clear"]),
        ("[source]\nurl = ''\n", ["[source] url", "none"]),
        ("[source]\nnode_id = 300\n", ["[source] node_id", "0 to 255"]),
        ("[source]\nids = { utcc = 5 }\n", ["[source] ids", "utcc"]),
        ("[scene]\nkeyframes = 'moon'\n", ["[scene] keyframes", "sun"]),
        (
            "[scene]\nkeyframes = { t2 = '08:00', t4 = '07:00', t6 = '18:00', t7 = '19:00' }\n",
            ["[scene] keyframes", "in order"],
        ),
        ("[scene]\nkeyframes = { t2 = '08:00' }\n", ["keyframes", "missing t4, t6, t7"]),
        ("budget = 5\n", ["[budget] must be a table"]),
    ],
)
def test_a_bad_key_or_value_names_it(tmp_path, text, names):
    p = write(tmp_path, text)
    with pytest.raises(ConfigError) as exc:
        Settings.load(p)
    msg = str(exc.value)
    assert str(p) in msg
    for n in names:
        assert n in msg, (n, msg)


def test_broken_toml_and_missing_file(tmp_path):
    p = write(tmp_path, "[budget\nfps = 1\n")
    with pytest.raises(ConfigError, match="not valid TOML"):
        Settings.load(p)
    with pytest.raises(ConfigError, match="cannot read settings file"):
        Settings.load(tmp_path / "nope.toml")


def test_flags_override_the_file(tmp_path):
    p = write(tmp_path, "[budget]\npolicy = 'adapt'\nfps = 60\n[display]\nsize = '640x360'\n")
    s = load_settings(
        p, {"budget.policy": "strict", "display.size": (1920, 1080), "budget.fps": None}
    )
    assert s.budget.policy == "strict"  # flag wins
    assert s.budget.fps == 60.0  # flag not given: the file's value stays
    assert s.display.size == (1920, 1080)
    with pytest.raises(ConfigError, match=r"command line: \[budget\] policy = 'quick'"):
        s.override({"budget.policy": "quick"})
    with pytest.raises(ConfigError, match="unknown setting budget.polcy"):
        s.override({"budget.polcy": "report"})
    assert Settings().override({}) == Settings()


def test_command_defaults_apply_only_where_the_file_is_silent(tmp_path):
    # The demo's default policy is adapt (simplugin.commands.demo.DEMO_DEFAULTS); a rig
    # file that names a policy keeps it, and a flag still wins over both.
    from simplugin.commands.demo import DEMO_DEFAULTS
    from simplugin.settings import load_settings

    assert load_settings(None).budget.policy == "report"
    assert load_settings(None, command_defaults=DEMO_DEFAULTS).budget.policy == "adapt"
    silent = tmp_path / "silent.toml"
    silent.write_text("[budget]\nfps = 60\n")
    s = load_settings(silent, command_defaults=DEMO_DEFAULTS)
    assert s.budget.policy == "adapt" and s.budget.fps == 60.0
    named = tmp_path / "named.toml"
    named.write_text('[budget]\npolicy = "report"\n')
    assert load_settings(named, command_defaults=DEMO_DEFAULTS).budget.policy == "report"
    flag = {"budget.policy": "strict"}
    assert load_settings(named, flag, command_defaults=DEMO_DEFAULTS).budget.policy == "strict"
