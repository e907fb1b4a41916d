"""``simplugin render`` end to end: arguments, determinism, the paper's five times."""

from __future__ import annotations

import copy
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from simplugin import cliargs
from simplugin.cli import main

pytestmark = pytest.mark.gl  # renders through EGL (in-process and in subprocesses)

PAPER_TIMES = ("05:00", "06:20", "12:00", "19:30", "22:30")


def _run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "simplugin", *args], capture_output=True, text=True, timeout=120
    )


@pytest.mark.parametrize(
    "args, words",
    [
        (["--time", "25:00"], "invalid time"),
        (["--time", "12:61"], "invalid time"),
        (["--time", "noon"], "invalid time"),
        (["--time", "12:00", "--weather", "hail"], "unknown weather"),
        (["--time", "12:00", "--size", "12x"], "invalid size"),
        (["--time", "12:00", "--date", "2024-13-01"], "invalid date"),
    ],
)
def test_bad_arguments_exit_2_with_one_line_and_write_nothing(tmp_path, capsys, args, words):
    out = tmp_path / "x.png"
    with pytest.raises(SystemExit) as e:
        main(["render", "--scene", "test", *args, "-o", str(out)])
    assert e.value.code == 2
    err = capsys.readouterr().err.strip()
    assert words in err and len(err.splitlines()) == 1
    assert not out.exists()


def test_unwritable_output_exits_2(tmp_path, capsys):
    out = tmp_path / "missing-folder" / "x.png"
    with pytest.raises(SystemExit) as e:
        main(["render", "--scene", "test", "--time", "12:00", "-o", str(out)])
    assert e.value.code == 2
    assert "does not exist" in capsys.readouterr().err
    assert not out.parent.exists()


def test_unknown_camera_exits_2(tmp_path, capsys):
    out = tmp_path / "x.png"
    assert (
        main(["render", "--scene", "test", "--time", "12:00", "--camera", "nope", "-o", str(out)])
        == 2
    )
    assert "no camera 'nope'" in capsys.readouterr().err
    assert not out.exists()


@pytest.fixture(scope="module")
def five(tmp_path_factory):
    """The paper's five times, built-in test scene, 320x180."""
    d = tmp_path_factory.mktemp("five")
    imgs = {}
    for t in PAPER_TIMES:
        p = d / f"{t.replace(':', '')}.png"
        assert (
            main(["render", "--scene", "test", "--time", t, "--size", "320x180", "-o", str(p)]) == 0
        )
        imgs[t] = np.asarray(Image.open(p).convert("RGB")).astype(int)
    return imgs


def test_five_times_tell_apart(five):
    mean = {t: five[t].mean() for t in PAPER_TIMES}
    # Noon is by far the brightest; the blends sit between night and noon.
    assert mean["12:00"] > mean["06:20"] > mean["05:00"]
    assert mean["12:00"] > mean["19:30"] > mean["22:30"]
    # All five differ visibly from each other.
    for i, a in enumerate(PAPER_TIMES):
        for b in PAPER_TIMES[i + 1 :]:
            if {a, b} == {"05:00", "22:30"}:
                continue  # both pure night texture: only the sky and the moving vehicle differ
            assert np.abs(five[a] - five[b]).mean() > 3.0, (a, b)


def _blackened(scene, which: str):
    s = copy.copy(scene)
    s.materials = [copy.copy(m) for m in scene.materials]
    for m in s.materials:
        img = np.zeros_like(getattr(m, which))
        img[..., 3] = 255
        setattr(m, which, img)
    return s


@pytest.mark.parametrize("hhmm", PAPER_TIMES)
def test_night_lights_only_at_night_both_in_the_blends(gl_handle, ctx, hhmm):
    """Which texture contributes, by rendering with the other one blackened:
    05:00 and 22:30 are the night texture only, 12:00 the lit day texture only,
    06:20 and 19:30 need both."""
    from simplugin.frame import to_utc
    from simplugin.render.offscreen import render_image
    from simplugin.scene.testscene import build_test_scene
    from simplugin.sun import DEFAULT_DATE

    scene = build_test_scene()
    utc = to_utc(DEFAULT_DATE, cliargs.time_of_day(hhmm), scene.airport.timezone)

    def img(s):
        return render_image(s, utc, size=(160, 90), samples=0, handle=gl_handle).astype(int)

    full = img(scene)
    no_day = img(_blackened(scene, "day"))
    no_night = img(_blackened(scene, "night"))
    # At 05:00 on DEFAULT_DATE the last-quarter moon is up: its light falls on the day
    # albedo at night (simplugin.moon, scene.glsl), a few levels at most; at 22:30 it is down.
    moonlit = hhmm == "05:00"
    uses_day = np.abs(full - no_day).max() > (12 if moonlit else 0)
    uses_night = np.abs(full - no_night).max() > 0
    expected = {"05:00": (False, True), "22:30": (False, True), "12:00": (True, False)}
    assert (uses_day, uses_night) == expected.get(hhmm, (True, True))
    if moonlit:
        assert np.abs(full - no_day).max() > 0  # the moonlight shows
    if hhmm != "12:00":
        # The night lights are visible: a good part of the image is lit by them.
        assert np.mean(np.abs(full - no_night).sum(-1) > 60) > 0.01


def test_render_is_deterministic(tmp_path):
    paths = [tmp_path / "a.png", tmp_path / "b.png"]
    for p in paths:
        assert (
            main(
                [
                    "render",
                    "--scene",
                    "test",
                    "--time",
                    "06:20:30",
                    "--size",
                    "160x90",
                    "-o",
                    str(p),
                ]
            )
            == 0
        )
    a, b = (np.asarray(Image.open(p)) for p in paths)
    assert np.array_equal(a, b)


def test_render_subprocess_prints_one_line_and_exits_0(tmp_path):
    out = tmp_path / "noon.png"
    r = _run(
        "render",
        "--scene",
        "test",
        "--time",
        "12:00",
        "--size",
        "64x36",
        "--weather",
        "fog",
        "-o",
        str(out),
    )
    assert r.returncode == 0, r.stderr
    assert out.exists() and Image.open(out).size == (64, 36)
    assert "fog" in r.stdout
