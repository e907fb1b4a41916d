"""One ``--json`` behaviour across the commands: with it, stdout is JSON Lines (every line
one JSON object, nothing else) and messages go to stderr; without it, text with no Python
dict or list reprs. Every command is run for real (EGL renders, a virtual CAN bus, a replay)."""

from __future__ import annotations

import json
import math
import re

import pytest

from bus_adapters.nmea import encode_zda, sentence
from simplugin.cli import main
from simplugin.clioutput import counts_text, fields_text, jsonable

pytestmark = pytest.mark.timeout(300)

REPR = re.compile(r"\{'|\['|\[\d|': |\bNone\b|\bTrue\b|\bFalse\b")


def json_lines(out: str) -> list[dict]:
    lines = out.splitlines()
    assert lines, "no output"
    objs = [json.loads(line) for line in lines]  # every line, not just some
    assert all(isinstance(o, dict) for o in objs)
    return objs


def no_reprs(out: str) -> None:
    assert out.strip()
    bad = [line for line in out.splitlines() if REPR.search(line)]
    assert not bad, bad


@pytest.fixture
def nmea_file(tmp_path):
    p = tmp_path / "in.nmea"
    lines = [encode_zda(36000.0 + i, __import__("datetime").date(2024, 6, 21)) for i in range(5)]
    lines += ["$GPZDA,bad*00", sentence("PSIMW,fog,1,800,1")]
    p.write_text("\r\n".join(lines) + "\r\n")
    return p


def commands(tmp_path, nmea_file):
    """(name, argv without --json) of every command that runs in seconds."""
    t = str(tmp_path)
    return [
        ("sun", ["sun", "--lat", "48.11", "--lon", "16.57", "--date", "2024-06-21"]),
        ("sun-polar", ["sun", "--lat", "78.25", "--lon", "15.47", "--date", "2024-06-21"]),
        ("scene-info", ["scene-info"]),
        (
            "bake-ambient",
            ["bake-ambient", "--lat", "48", "--lon", "16", "--date", "2024-06-21", "--no-plot"]
            + ["--minutes-per-texel", "10", "-o", f"{t}/a.png"],
        ),
        (
            "render",
            ["render", "--scene", "test", "--time", "12:00", "--size", "32x18", "--msaa", "0"]
            + ["-o", f"{t}/r.png"],
        ),
        (
            "timelapse",
            ["timelapse", "--scene", "test", "--from", "11:00", "--to", "12:00", "--step", "30min"]
            + ["--size", "32x18", "--msaa", "0", "-o", f"{t}/t.gif"],
        ),
        (
            "run",
            ["run", "--scene", "test", "--offscreen", "--size", "32x18", "--frames", "5"]
            + ["--status-every", "0", "--source", f"replay://{nmea_file}?speed=0"],
        ),
        (
            "demo",
            ["demo", "--scene", "test", "--offscreen", "--size", "32x18", "--frames", "5"]
            + ["--out", f"{t}/demo"],
        ),
        ("monitor", ["monitor", "--source", f"replay://{nmea_file}?speed=0"]),
        ("host", ["host", "--bus", "can://virtual/json-host", "--duration", "0.3"]),
        ("flightgear-protocol", ["flightgear-protocol"]),
        (
            "bench",
            ["bench", "--scene", "test", "--cameras", "tower_cab", "--sizes", "32x18"]
            + ["--times", "12:00", "--weathers", "clear", "--frames", "1"],
        ),
    ]


NAMES = [
    "sun",
    "sun-polar",
    "scene-info",
    "bake-ambient",
    "render",
    "timelapse",
    "run",
    "demo",
    "monitor",
    "host",
    "flightgear-protocol",
    "bench",
]


@pytest.mark.parametrize("name", NAMES)
def test_json_flag_gives_json_lines_and_text_has_no_reprs(name, tmp_path, capsys, nmea_file):
    argv = dict(commands(tmp_path, nmea_file))[name]
    assert main([*argv, "--json"]) == 0
    out, err = capsys.readouterr()
    objs = json_lines(out)
    for line in err.splitlines():  # whatever went to stderr is not the JSON
        assert not line.startswith("{")
    if name in ("run", "demo"):
        (rep,) = objs
        assert rep["frames"] + rep["warmup_frames"] == 5 and "p95_ms" in rep
    if name == "monitor":
        assert {o["type"] for o in objs} == {"update", "state"}
        state = objs[-1]
        assert state["counters"]["rejects"] == {"bad_checksum": 1}
    if name == "render":
        assert objs[0]["utc"].startswith(objs[0]["date"]) and objs[0]["size"] == [32, 18]
    if name == "bench":
        (res,) = objs
        assert res["cases"][0]["size"] == "32x18" and res["cases"][0]["median_ms"] > 0
    if name == "flightgear-protocol":
        assert "simplugin.xml" in objs[0]["files"] and objs[0]["fgfs"][0].startswith("--addon=")
    # and the text form of the same command: lines for people
    for p in tmp_path.glob("*.*"):
        if p.suffix in (".png", ".gif", ".json") and p.is_file():
            p.unlink()
    if name == "demo":
        import shutil

        shutil.rmtree(tmp_path / "demo", ignore_errors=True)
    assert main(argv) == 0
    no_reprs(capsys.readouterr().out)


def test_monitor_text_counts_are_words_not_dicts(capsys, nmea_file):
    assert main(["monitor", "--source", f"replay://{nmea_file}?speed=0"]) == 0
    out = capsys.readouterr().out
    assert "rejects bad_checksum 1;" in out
    assert "TimeUpdate" in out and "seconds=36000 " in out


def test_helpers():
    assert counts_text({}) == "none"
    assert counts_text({"too_long": 1, "bad_checksum": 3}) == "bad_checksum 3, too_long 1"
    assert fields_text({"a": 1.23456789, "b": None, "c": [1, 2], "d": True}) == (
        "a=1.23457 b=- c=1, 2 d=yes"
    )
    import numpy as np

    assert jsonable({"x": math.nan, "y": (1, np.float32(2.5)), 3: np.int64(4)}) == {
        "x": None,
        "y": [1, 2.5],
        "3": 4,
    }
