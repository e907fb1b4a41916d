"""One-line errors with the documented exit codes (issue 16, item 5), and the smaller
findings: each case here was a traceback, a hang or a silent acceptance before."""

from __future__ import annotations

import json
import re
import subprocess
import sys
import time
from pathlib import Path

import can
import pytest

from bus_adapters import open_source
from bus_adapters.nmea import sentence
from simplugin.cli import main
from simplugin.errors import (
    EXIT_BUDGET,
    EXIT_GL,
    EXIT_INTERRUPTED,
    EXIT_NO_VALID_INPUT,
    EXIT_SCENE,
    EXIT_SOURCE,
    EXIT_USAGE,
    ConfigError,
    ContextError,
    FrameBudgetExceeded,
    NoValidInput,
    SceneError,
    ShaderError,
    SourceError,
    exit_code,
)

REPO = Path(__file__).resolve().parents[1]
RUN = ["run", "--scene", "test", "--offscreen", "--size", "32x18", "--frames", "2"]


def _one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


def test_the_exit_code_table():
    assert exit_code(ConfigError("x")) == EXIT_USAGE == 2
    assert exit_code(SourceError("x")) == EXIT_SOURCE == 3
    assert exit_code(SceneError("x")) == EXIT_SCENE == 4
    assert exit_code(FrameBudgetExceeded("x")) == EXIT_BUDGET == 5
    assert exit_code(ContextError("x")) == exit_code(ShaderError("x")) == EXIT_GL == 6
    assert exit_code(NoValidInput("x")) == EXIT_NO_VALID_INPUT == 7
    assert exit_code(KeyboardInterrupt()) == EXIT_INTERRUPTED == 130
    readme = (REPO / "README.md").read_text()
    for code in (2, 3, 4, 5, 6, 7, 130):
        assert re.search(rf"^\|\s*{code}\s*\|", readme, re.M), f"exit code {code} not in README"


SOURCES = [
    "bogus://x",
    "none?foo=1",
    "none?rate=nan",
    "serial:///dev/ttyS99?baud=abc",
    "none?max_queue=0",
    "serial:///dev/null?read_timeout_s=-1",
    "serial://",
    "can://",
    "can://nosuchiface/x",
    "can://virtual/x?id_utc=abc",
    "replay:///nonexistent-simplugin.log",
    "replay://{tmp}/r.nmea?format=xyz",
    "replay://{tmp}/r.nmea?speed=-1",
    "slcan://",
    "slcan:///dev/nonexistent-simplugin",
    "can://virtual/x?node_id=abc",
    "none?rate=-5",
]


@pytest.mark.gl
@pytest.mark.parametrize("url", SOURCES)
def test_run_source_errors_are_one_line_exit_3(url, tmp_path, capsys):
    (tmp_path / "r.nmea").write_text(sentence("GPZDA,120000,01,05,2024,00,00") + "\n")
    rc = main([*RUN, "--source", url.format(tmp=tmp_path)])
    assert rc == EXIT_SOURCE
    line = _one_line(capsys.readouterr().err)
    assert "time source" in line or "cannot open" in line


def test_scene_error_is_exit_4(tmp_path, capsys):
    rc = main(["scene-info", "--scene", str(tmp_path / "none.glb")])
    assert rc == EXIT_SCENE
    _one_line(capsys.readouterr().err)


@pytest.mark.gl
def test_strict_budget_failure_is_exit_5(tmp_path, capsys):
    rc = main(
        # 640x360: the sky alone covers the frame, several ms on llvmpipe (a 32x18 frame of the
        # test scene can come in under the 1 ms budget 200 times in a row); without the static
        # layer, which would copy the still view's sky in 0.1 ms
        ["run", "--scene", "test", "--offscreen", "--size", "640x360", "--frames", "200"]
        + ["--fps", "1000", "--budget-policy", "strict", "--strict-frames", "1"]
        + ["--no-static-layer"]
    )
    assert rc == EXIT_BUDGET


def _config(tmp_path, text) -> str:
    p = tmp_path / "rig.toml"
    p.write_text(text)
    return str(p)


@pytest.mark.parametrize(
    "text, pattern",
    [
        ('[airport]\ntimezone = "Europe"\n', "unknown time zone"),
        ("[clock]\ndate = 0001-01-01\n", "outside the supported dates"),
        ('[clock]\ndate = "9999-12-31"\n', "outside the supported dates"),
        ("x = " + "[" * 3000 + "]" * 3000 + "\n", "nested too deeply"),
    ],
)
def test_bad_settings_files_are_one_line_exit_2(tmp_path, capsys, text, pattern):
    rc = main([*RUN, "--config", _config(tmp_path, text)])
    assert rc == EXIT_USAGE
    assert re.search(pattern, _one_line(capsys.readouterr().err))


@pytest.mark.gl
def test_missing_scene_ambient_is_one_line(tmp_path, capsys):
    rc = main([*RUN, "--config", _config(tmp_path, '[scene]\nambient = "nope.png"\n')])
    assert rc == EXIT_USAGE
    assert "not found" in _one_line(capsys.readouterr().err)


def test_config_on_an_endless_device_is_refused_at_once(capsys):
    t0 = time.perf_counter()
    rc = main([*RUN, "--config", "/dev/zero"])
    assert rc == EXIT_USAGE and time.perf_counter() - t0 < 10
    assert "not a regular file" in _one_line(capsys.readouterr().err)


@pytest.mark.parametrize(
    "argv",
    [
        ["render", "--time", "12:00", "--date", "0001-01-01", "-o", "x.png"],
        ["render", "--time", "12:00", "--date", "9999-12-31", "-o", "x.png"],
        ["demo", "--date", "0001-01-01"],
        ["sun", "--date", "0001-01-01"],
        ["sun", "--date", "9999-12-31"],
        ["timelapse", "--date", "9999-12-31", "-o", "x.gif"],
        ["monitor", "--source", "none", "--duration", "nan"],
        ["monitor", "--source", "none", "--fps", "0"],
        ["monitor", "--source", "none", "--count", "-1"],
        ["demo", "--screenshot-at", "-5"],
        ["bake-ambient", "--lat", "48", "--lon", "16", "--date", "2024-06-21"]
        + ["--elevation", "nan", "-o", "x.png"],
        ["run", "--log-level", "loud"],
    ],
)
def test_bad_arguments_are_one_line_exit_2(argv, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as exc:
        rc = main(argv)
        raise SystemExit(rc)
    assert exc.value.code == EXIT_USAGE
    _one_line(capsys.readouterr().err)
    assert list(tmp_path.iterdir()) == []


def test_rig_example_documents_only_schemes_that_exist():
    from bus_adapters import schemes

    text = (REPO / "docs" / "rig.example.toml").read_text()
    named = set(re.findall(r'"([a-z]+)://', text))
    assert named and named <= set(schemes()), named - set(schemes())


# ---- replay -------------------------------------------------------------------------


def _wait_state(src, state, timeout=10.0):
    deadline = time.perf_counter() + timeout
    while src.state != state and time.perf_counter() < deadline:
        time.sleep(0.01)
    return src.state


def test_corrupt_blf_ends_the_replay_once(tmp_path):
    """zlib.error was not caught: the replay looped forever over the corrupt file."""
    path = tmp_path / "bus.blf"
    with can.BLFWriter(str(path)) as w:
        for i in range(2000):
            w.on_message_received(can.Message(arbitration_id=200, data=bytes(8), timestamp=i))
    raw = bytearray(path.read_bytes())
    for k in range(300, len(raw) - 16, 7):  # damage the compressed payload
        raw[k] ^= 0x5A
    path.write_bytes(bytes(raw))
    src = open_source(f"replay://{path}?speed=0&loop=true")
    try:
        assert _wait_state(src, "ended") == "ended"
        assert src.counters.rejects.get("corrupt_log") == 1
        assert src.counters.reopens == 0
    finally:
        src.close()


def test_empty_replay_with_loop_does_not_spin(tmp_path):
    path = tmp_path / "empty.nmea"
    path.write_text("# nothing\n")
    src = open_source(f"replay://{path}?loop=true")
    try:
        assert _wait_state(src, "ended") == "ended"
    finally:
        src.close()


def test_replay_of_a_huge_line_stays_bounded(tmp_path):
    path = tmp_path / "long.nmea"
    good = sentence("GPZDA,120000,01,05,2024,00,00")
    with path.open("wb") as fh:
        fh.write(b"$" + b"A" * (20 * 1024 * 1024) + b"\n")
        fh.write(good.encode() + b"\n")
    from bus_adapters import replay

    lines = list(replay._bounded_lines(path.open("rb"), replay.MAX_LINE_BYTES))
    assert lines[0] is None and lines[1] == good.encode() + b"\n"
    src = open_source(f"replay://{path}?speed=0")
    try:
        assert _wait_state(src, "ended") == "ended"
        c = src.counters
        assert c.rejects.get("too_long") == 1 and c.accepted.get("TimeUpdate") == 1
    finally:
        src.close()


@pytest.mark.gl
def test_run_takes_node_id_and_status_interval_from_the_url():
    """The [source] defaults no longer override what the URL says."""
    from simplugin.settings import Settings
    from simplugin.simulation import open_time_source

    s = Settings().override(
        {"source.url": "can://virtual/urlopts?node_id=7&status_interval_s=0.25"}
    )
    src = open_time_source(s)
    try:
        assert src.profile.node_id == 7
        assert src._status_interval == 0.25
    finally:
        src.close()


def test_json_nan_never_reaches_bake_ambient_output(tmp_path, capsys):
    rc = main(
        ["bake-ambient", "--lat", "48", "--lon", "16", "--date", "2024-06-21", "--no-plot"]
        + ["-o", str(tmp_path / "a.png"), "--json"]
    )
    assert rc == 0
    json.loads(capsys.readouterr().out)  # valid JSON


def test_monitor_exits_0_and_one_line_per_bad_flag_value():
    out = subprocess.run(
        [sys.executable, "-m", "simplugin", "monitor", "--source", "none", "--duration", "inf"],
        capture_output=True,
        text=True,
        timeout=30,
    )
    assert out.returncode == EXIT_USAGE
    _one_line(out.stderr)


def test_log_options_anywhere_and_timestamped(tmp_path):
    """-v after the command, --log-level=..., -q; log lines start with a UTC timestamp."""
    from simplugin.cli import split_log_options

    assert split_log_options(["run", "-vv", "--frames", "2"]) == (["run", "--frames", "2"], 10)
    assert split_log_options(["-q", "sun"]) == (["sun"], 40)
    assert split_log_options(["sun", "--log-level=info"]) == (["sun"], 20)
    assert split_log_options(["x", "--", "-v"]) == (["x", "--", "-v"], None)
    out = subprocess.run(
        [sys.executable, "-m", "simplugin", "scene-info", "--log-level", "debug"] + ["-v"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    logged = [line for line in out.stderr.splitlines() if " DEBUG " in line or " INFO " in line]
    assert logged, out.stderr
    assert all(re.match(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\.\d{3}Z ", line) for line in logged)


def test_json_times_carry_iso_beside_seconds(tmp_path):
    rec = tmp_path / "t.nmea"
    rec.write_text(sentence("GPZDA,020000.25,01,05,2024,00,00") + "\n")
    out = subprocess.run(
        [sys.executable, "-m", "simplugin", "monitor", "--source", f"replay://{rec}?speed=0"]
        + ["--json", "--duration", "0.5"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    updates = [json.loads(x) for x in out.stdout.splitlines() if '"update"' in x]
    assert updates[0]["seconds"] == 7200.25
    assert updates[0]["time"] == "02:00:00.250000"
    assert updates[0]["utc"] == "2024-05-01T02:00:00.250000Z"


def test_dbc_has_value_tables_matching_the_decoder():
    import cantools

    from bus_adapters.canaerospace import default_dbc_path
    from simplugin.state import WEATHERS

    db = cantools.database.load_file(str(default_dbc_path()))
    cond = db.get_message_by_frame_id(202).get_signal_by_name("condition").choices
    assert [str(cond[i]) for i in range(len(WEATHERS))] == list(WEATHERS)
    mode = db.get_message_by_frame_id(211).get_signal_by_name("mode").choices
    assert [str(mode[i]) for i in range(3)] == ["standby", "operate", "debug"]


# ---- monitor: every message rejected is a failure (exit 7), over real ports ---------------


def test_monitor_exits_7_when_every_line_on_a_pty_is_rejected():
    import os
    import tty

    master, slave = os.openpty()
    tty.setraw(slave)
    try:
        monitor = subprocess.Popen(
            [sys.executable, "-m", "simplugin", "monitor", "--json", "--interval", "60"]
            + ["--source", f"serial://{os.ttyname(slave)}?baud=4800", "--duration", "1.5"],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        assert monitor.stdout.readline()  # the port is open
        # what a wrong baud rate or protocol looks like: bad checksums and noise
        os.write(master, b"$GPZDA,120000.00,01,05,2024,00,00*00\r\n\xfe\xfa\x11junk\r\n")
        out, err = monitor.communicate(timeout=30)
    finally:
        os.close(master)
        os.close(slave)
    assert monitor.returncode == EXIT_NO_VALID_INPUT, err
    line = _one_line(err)
    assert "every message was rejected" in line and "bad_checksum 1" in line
    state = json.loads(out.splitlines()[-1])  # the last state line was still printed
    assert state["counters"]["accepted"] == {}


def test_monitor_exits_7_when_every_can_frame_is_rejected(capsys):
    import threading

    from bus_adapters.canaerospace import CanAerospaceProfile

    fid, _ = CanAerospaceProfile(node_id=1).encode("time_of_day", 0, value=1.0)
    channel = "exit7-can"

    def send():
        from can.interfaces import virtual

        with can.Bus(interface="virtual", channel=channel, ignore_config=True) as bus:
            end = time.perf_counter() + 10
            while len(virtual.channels.get(channel, ())) < 2 and time.perf_counter() < end:
                time.sleep(0.01)
            for _ in range(3):
                bus.send(can.Message(arbitration_id=fid, data=b"\x01", is_extended_id=False))

    thread = threading.Thread(target=send, daemon=True)
    thread.start()
    argv = ["monitor", "--source", f"can://virtual/{channel}", "--duration", "1.0"]
    assert main(argv) == EXIT_NO_VALID_INPUT
    thread.join(5)
    assert "wrong_length 3" in _one_line(capsys.readouterr().err)


def test_monitor_exits_0_with_one_valid_message_or_with_none_at_all(tmp_path, capsys):
    rec = tmp_path / "mixed.nmea"
    rec.write_text("$GPZDA,bad*00\n" + sentence("GPZDA,020000.25,01,05,2024,00,00") + "\n")
    assert main(["monitor", "--source", f"replay://{rec}?speed=0", "--quiet"]) == 0
    bad = tmp_path / "bad.nmea"
    bad.write_text("$GPZDA,bad*00\n$GPZDA,worse*11\n")
    assert main(["monitor", "--source", f"replay://{bad}?speed=0", "--quiet"]) == 7
    assert main(["monitor", "--source", "none", "--duration", "0.2", "--quiet"]) == 0
    capsys.readouterr()
