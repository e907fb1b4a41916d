"""Output files (issue 16, item 3): temp file + rename, only onto a regular file or a new
path; devices, FIFOs and (unless --force) symlinks refused; 0644 under umask 022; every
path checked before the run; nothing left behind; one folder rule for every command."""

from __future__ import annotations

import inspect
import os
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest

from simplugin import outputs
from simplugin.cli import main
from simplugin.outputs import OutputError, check_file, write_bytes

RENDER = ["render", "--time", "12:00", "--scene", "test", "--size", "32x18", "--msaa", "0"]


def _cli(*argv, timeout=120):
    return subprocess.run(
        [sys.executable, "-m", "simplugin", *argv], capture_output=True, text=True, timeout=timeout
    )


def test_devices_fifos_folders_are_refused(tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    for path, why in (("/dev/null", "a device"), (fifo, "a FIFO"), (tmp_path, "a folder")):
        with pytest.raises(OutputError, match=why):
            check_file(path)
    with pytest.raises(OutputError, match="does not exist"):
        check_file(tmp_path / "missing" / "x.png")


def test_render_onto_a_fifo_is_refused_and_the_fifo_stays(tmp_path):
    fifo = tmp_path / "out.png"
    os.mkfifo(fifo)
    out = _cli(*RENDER, "-o", str(fifo))
    assert out.returncode == 2 and "a FIFO" in out.stderr and "Traceback" not in out.stderr
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)


def test_render_symlink_needs_force_and_never_writes_through(tmp_path):
    target = tmp_path / "precious.txt"
    target.write_text("keep me")
    link = tmp_path / "out.png"
    link.symlink_to(target)
    out = _cli(*RENDER, "-o", str(link))
    assert out.returncode == 2 and "symbolic link" in out.stderr
    assert link.is_symlink() and target.read_text() == "keep me"
    out = _cli(*RENDER, "-o", str(link), "--force")
    assert out.returncode == 0, out.stderr
    assert not link.is_symlink() and link.read_bytes()[:4] == b"\x89PNG"
    assert target.read_text() == "keep me"


def test_render_output_mode_honours_the_umask(tmp_path):
    for umask, want in ((0o022, 0o644), (0o077, 0o600)):
        p = tmp_path / f"u{umask:o}.png"
        out = subprocess.run(
            ["sh", "-c", f'umask {umask:o}; exec "$0" -m simplugin "$@"', sys.executable]
            + RENDER
            + ["-o", str(p)],
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert out.returncode == 0, out.stderr
        assert stat.S_IMODE(p.stat().st_mode) == want
    assert not [x for x in tmp_path.iterdir() if x.name.startswith(".")]  # no temp left


def test_a_failed_write_leaves_nothing_behind(tmp_path, monkeypatch):
    target = tmp_path / "x.bin"
    target.write_bytes(b"old")

    class Boom(Exception):
        pass

    with pytest.raises(Boom), outputs.atomic_write(target) as fh:
        fh.write(b"half")
        raise Boom
    assert target.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.bin"]
    write_bytes(target, b"new")
    assert target.read_bytes() == b"new"


def test_build_airport_into_a_folder_fails_at_once_leaving_nothing(tmp_path):
    folder = tmp_path / "dir"
    folder.mkdir()
    t0 = time.perf_counter()
    out = _cli("build-airport", "-o", str(folder))
    took = time.perf_counter() - t0
    assert out.returncode == 2 and "is a folder" in out.stderr
    assert took < 20  # it failed after the 27 s build before
    assert list(folder.iterdir()) == [] and sorted(p.name for p in tmp_path.iterdir()) == ["dir"]


def test_report_json_to_a_folder_fails_before_the_run(tmp_path, capsys):
    (tmp_path / "r").mkdir()
    cfg = tmp_path / "rig.toml"
    cfg.write_text(f'[scene]\npath = "test"\n[report]\njson = "{tmp_path / "r"}"\n')
    rc = main(["run", "--config", str(cfg), "--offscreen", "--frames", "100000"])
    assert rc == 2
    err = capsys.readouterr().err
    assert "[report] json" in err and "is a folder" in err


def test_demo_out_onto_a_file_fails_before_the_run(tmp_path, capsys):
    f = tmp_path / "afile"
    f.write_text("x")
    rc = main(["demo", "--offscreen", "--scene", "test", "--out", str(f), "--frames", "100000"])
    assert rc == 2
    assert "exists and is not a folder" in capsys.readouterr().err


def test_bake_ambient_does_not_create_folders_like_every_command(tmp_path, capsys):
    argv = ["bake-ambient", "--lat", "48", "--lon", "16", "--date", "2024-06-21"]
    rc = main([*argv, "-o", str(tmp_path / "no/x.png")])
    assert rc == 2
    assert "does not exist" in capsys.readouterr().err
    assert not (tmp_path / "no").exists()


def test_timelapse_streams_its_frames():
    from simplugin.commands import timelapse

    assert inspect.isgeneratorfunction(timelapse._render_frames)


def test_timelapse_writes_a_gif_atomically(tmp_path):
    p = tmp_path / "day.gif"
    out = _cli(
        "timelapse",
        "--scene",
        "test",
        "--from",
        "11:00",
        "--to",
        "12:00",
        "--step",
        "30min",
        "--size",
        "32x18",
        "--msaa",
        "0",
        "-o",
        str(p),
    )
    assert out.returncode == 0, out.stderr
    assert p.read_bytes()[:3] == b"GIF" and "2 frames" in out.stdout
    assert sorted(x.name for x in Path(tmp_path).iterdir()) == ["day.gif"]


# ---- screenshots (the loop's PNG writer) and `bench -o` go through simplugin.outputs -----


def test_screenshots_follow_the_output_rules(tmp_path):
    import numpy as np

    from simplugin.render.offscreen import ImageWriter

    img = np.zeros((4, 6, 3), np.uint8)
    img[1, 2] = (255, 128, 7)
    fifo = tmp_path / "fifo.png"
    os.mkfifo(fifo)
    target = tmp_path / "target.png"
    target.write_bytes(b"keep")
    link = tmp_path / "link.png"
    link.symlink_to(target)
    writer = ImageWriter()
    for path in (tmp_path / "ok.png", fifo, link, tmp_path / "missing" / "x.png"):
        writer.put(path, img)
    writer.close()
    assert writer.written == [str(tmp_path / "ok.png")] and writer.errors == 3
    from PIL import Image

    with Image.open(tmp_path / "ok.png") as im:
        assert (np.asarray(im) == img).all()
    assert stat.S_IMODE(os.stat(tmp_path / "ok.png").st_mode) == 0o666 & ~_current_umask()
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)  # left a FIFO (was: replaced by a file)
    assert link.is_symlink() and target.read_bytes() == b"keep"  # never written through
    assert not (tmp_path / "missing").exists()  # no folder created (was: mkdir -p)
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]


def _current_umask() -> int:
    old = os.umask(0)
    os.umask(old)
    return old


def test_demo_screenshots_are_written_atomically(tmp_path, capsys):
    out = tmp_path / "demo"
    argv = ["demo", "--scene", "test", "--offscreen", "--size", "32x18", "--frames", "8"]
    assert main([*argv, "--out", str(out), "--screenshot-at", "3"]) == 0
    shot = out / "screenshot.png"
    assert shot.is_file() and stat.S_IMODE(shot.stat().st_mode) == 0o666 & ~_current_umask()
    assert not [p for p in out.iterdir() if p.name.startswith(".")]  # no temporaries left
    capsys.readouterr()


def test_bench_output_is_written_atomically_and_refuses_a_fifo(tmp_path, capsys):
    import json

    base = ["bench", "--scene", "test", "--sizes", "32x18", "--frames", "1"]
    base += ["--times", "12:00", "--weathers", "clear"]
    out = tmp_path / "bench.json"
    out.write_text("old")
    assert main([*base, "-o", str(out)]) == 0
    assert json.loads(out.read_text())["scene"]
    assert stat.S_IMODE(out.stat().st_mode) == 0o666 & ~_current_umask()
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]
    fifo = tmp_path / "fifo.json"
    os.mkfifo(fifo)
    with pytest.raises(SystemExit) as exc:
        main([*base, "-o", str(fifo)])
    assert exc.value.code == 2 and "FIFO" in capsys.readouterr().err
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)
