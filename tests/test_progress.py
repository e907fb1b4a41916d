"""Progress bars: on stderr when it is a terminal (a real pty here), never when it is a pipe
or with ``-q``, never on stdout."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest
from ttys import run_with_tty_stderr

from simplugin import clioutput

pytestmark = [
    pytest.mark.timeout(120),
    pytest.mark.skipif(not hasattr(os, "openpty"), reason="needs ptys"),
]


TIMELAPSE = ["timelapse", "--scene", "test", "--from", "10:00", "--to", "12:00"]
TIMELAPSE += ["--step", "30min", "--size", "32x18", "--msaa", "0"]


def test_timelapse_bar_on_a_terminal(tmp_path):
    code, out, tty = run_with_tty_stderr([*TIMELAPSE, "-o", str(tmp_path / "a.gif")])
    assert code == 0, tty
    assert "timelapse" in tty and "/4 [" in tty and "frame/s" in tty
    assert "frame/s" not in out and "%" not in out  # stdout has the result line only


def test_no_bar_with_q_or_into_a_pipe(tmp_path):
    code, out, tty = run_with_tty_stderr(["-q", *TIMELAPSE, "-o", str(tmp_path / "b.gif")])
    assert code == 0 and tty.strip() == ""
    proc = subprocess.run(
        [sys.executable, "-m", "simplugin", *TIMELAPSE, "-o", str(tmp_path / "c.gif")],
        capture_output=True,
        text=True,
        timeout=90,
    )
    assert proc.returncode == 0 and proc.stderr == ""


def drain(fd: int) -> bytes:
    """Everything the terminal has received so far."""
    import select

    got = b""
    while select.select([fd], [], [], 0.2)[0]:
        got += os.read(fd, 65536)
    return got


def test_stages_bar_names_each_stage(monkeypatch):
    master, slave = os.openpty()
    tty_err = open(os.ttyname(slave), "w")  # noqa: SIM115 - closed below
    try:
        monkeypatch.setattr(sys, "stderr", tty_err)
        clioutput.set_quiet(False)
        with clioutput.Stages(3, "build") as bar:
            for name in ("one", "two", "three"):
                bar.stage(name)
        tty_err.flush()
        shown = drain(master).decode()
        assert "build: one" in shown and "build: three" in shown and "2/3" in shown
        clioutput.set_quiet(True)
        with clioutput.Stages(3, "quiet") as bar:
            bar.stage("one")
        tty_err.flush()
        assert drain(master) == b""  # nothing written
    finally:
        clioutput.set_quiet(False)
        tty_err.close()
        os.close(master)
        os.close(slave)


def test_progress_passes_every_item_whether_shown_or_not():
    assert list(clioutput.progress(range(5), 5, "x")) == [0, 1, 2, 3, 4]  # not a terminal
