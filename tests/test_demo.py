"""``simplugin demo``: offscreen with a complete report (CI), and in a real glfw window under
Xvfb with the HUD visible in a screenshot."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image
from xvfb import start_xvfb

from simplugin.cli import main

pytestmark = pytest.mark.gl

REQUIRED = (
    "target_fps budget_ms frames overruns overrun_ratio longest_streak p50_ms p95_ms p99_ms "
    "max_ms fps_mean one_percent_low_fps timing_source render_scale per_second"
).split()


def test_demo_offscreen_300_frames_report_is_complete(tmp_path, capsys):
    report = tmp_path / "r.json"
    rc = main(
        ["demo", "--offscreen", "--frames", "300", "--report", str(report), "--size", "192x108",
         "--out", str(tmp_path / "out")]
    )  # fmt: skip
    out = capsys.readouterr().out
    assert rc == 0
    assert out.startswith("offscreen:")  # says so
    rep = json.loads(report.read_text())
    for key in REQUIRED:
        assert key in rep and rep[key] is not None, key
    assert rep["frames"] + rep["warmup_frames"] == 300
    assert set(rep["render_scale"]) >= {"min", "mean"}
    assert rep["policy"]["name"] == "adapt"  # the demo's default: it holds its frame rate
    assert rep["per_second"] and all(e["frames"] > 0 for e in rep["per_second"])
    assert rep["scene"]["triangles"] > 50_000  # the airport
    # the host emulator drove the clock over the in-process virtual CAN bus
    assert rep["source"]["url"].startswith("can://virtual/")
    assert rep["clock"]["state"] == "locked"
    accepted = rep["source"]["counters"]["accepted"]
    assert accepted.get("TimeUpdate", 0) > 0 and accepted.get("WeatherUpdate", 0) > 0
    assert rep["source"]["counters"]["status_sent"] >= 1  # and heard the IG's status back
    # a few frames as PNG, with the HUD
    assert len(rep["captures"]) == 4
    for path in rep["captures"]:
        with Image.open(path) as im:
            assert im.size == (192, 108)
    assert "host:" in out and "report:" in out
    # the HUD is in the frames: white text on the dark panel in the top-left corner
    with Image.open(rep["captures"][-1]) as im:
        corner = np.asarray(im.convert("RGB"))[2:30, 2:90].astype(int)
    assert (np.all(corner > 200, axis=-1)).mean() > 0.01


def test_demo_without_a_display_falls_back_to_offscreen_and_says_so(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    res = subprocess.run(
        [sys.executable, "-m", "simplugin", "demo", "--frames", "20", "--size", "64x36",
         "--scene", "test", "--out", str(tmp_path / "out")],
        capture_output=True, text=True, timeout=120, env=env, cwd=tmp_path,
    )  # fmt: skip
    assert res.returncode == 0, res.stderr[-2000:]
    first = res.stdout.splitlines()[0]
    assert first.startswith("offscreen: no display"), first
    rep = json.loads((tmp_path / "out" / "report.json").read_text())  # written by default
    assert rep["mode"] == "offscreen" and rep["offscreen_reason"].startswith("no display")
    assert (tmp_path / "out" / "budget.png").is_file() and len(rep["captures"]) >= 2


# ------------------------------------------------------------------ a real window under Xvfb


@pytest.fixture
def xvfb_display():
    proc, display = start_xvfb("1280x800x24")
    yield display
    proc.terminate()
    proc.wait(10)


@pytest.mark.window
def test_demo_in_a_window_under_xvfb_with_hud_screenshot(xvfb_display, tmp_path):
    env = dict(os.environ, DISPLAY=xvfb_display)
    out = tmp_path / "out"
    res = subprocess.run(
        [sys.executable, "-m", "simplugin", "demo", "--window", "--frames", "60", "--size",
         "480x270", "--screenshot-at", "45", "--out", str(out), "--report", str(tmp_path / "r.json")],
        capture_output=True, text=True, timeout=180, env=env,
    )  # fmt: skip
    assert res.returncode == 0, res.stderr[-3000:]
    assert "offscreen" not in res.stdout.split("\n")[0]  # a real window this time
    rep = json.loads((tmp_path / "r.json").read_text())
    assert rep["mode"] == "window" and rep["size"] == [480, 270]
    assert "swap_buffers()" in rep["timing_source"]
    shot = out / "screenshot.png"
    img = np.asarray(Image.open(shot).convert("RGB")).astype(int)
    assert img.shape == (270, 480, 3)
    # the HUD: a dark translucent panel top-left with white text on it
    panel = img[8:60, 8:200]
    white = np.all(panel > 200, axis=-1).mean()
    assert 0.01 < white < 0.5, white
    assert img[150:, :].std() > 3.0  # and the airport below it


@pytest.mark.parametrize(
    "argv, text",
    [
        (["--start", "7 o'clock"], "invalid time"),
        (["--speed", "-5"], "invalid speed"),
        (["--speed", "fast"], "invalid speed"),
        (["--weather", "hail"], "invalid choice"),
        (["--size", "0x10"], "invalid size"),
    ],
)
def test_demo_bad_arguments_exit_2_with_one_line(argv, text, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["demo", *argv])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and text in err, err
