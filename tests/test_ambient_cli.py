"""``simplugin bake-ambient`` on the command line."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
from PIL import Image

from simplugin.ambient import AmbientTable
from simplugin.cli import main


def test_bake_writes_all_four_files(tmp_path, capsys):
    out = tmp_path / "loww.png"
    rc = main(["bake-ambient", "--lat", "48.1103", "--lon", "16.5697", "--date", "2024-05-01",
               "-o", str(out), "--json"])  # fmt: skip
    assert rc == 0
    report = json.loads(capsys.readouterr().out)
    assert report["seconds"] > 0.0  # how long is a figure (bench/bench_ambient.py), not a test
    for name in ("loww.png", "loww_sky.png", "loww.json", "loww_plot.png"):
        assert (tmp_path / name).is_file(), name
    meta = json.loads((tmp_path / "loww.json").read_text())
    assert meta["date"] == "2024-05-01" and meta["tz"] == "Europe/Vienna"
    assert meta["columns"] == 1440
    t = AmbientTable.load(out)
    assert t.rows.shape == (5, 1440, 3)
    # the same as the committed default bake (same place and date)
    d = AmbientTable.default()
    assert np.abs(t.rows - d.rows).max() < 1e-6


def test_bake_coarser_texels_and_other_place(tmp_path, capsys):
    out = tmp_path / "yssy.png"
    rc = main(["bake-ambient", "--lat", "-33.9399", "--lon", "151.1753", "--date", "2024-12-21",
               "--tz", "Australia/Sydney", "--minutes-per-texel", "5", "--no-plot",
               "-o", str(out), "--json"])  # fmt: skip
    assert rc == 0
    with Image.open(out) as im:
        assert im.size == (288, 5)
    assert not (tmp_path / "yssy_plot.png").exists()
    meta = json.loads((tmp_path / "yssy.json").read_text())
    assert meta["tz"] == "Australia/Sydney" and meta["minutes_per_texel"] == 5.0


def test_bad_arguments_exit_2_with_one_line(tmp_path):
    base = [sys.executable, "-m", "simplugin", "bake-ambient", "-o", str(tmp_path / "a.png")]
    for extra in (
        ["--lat", "48", "--lon", "200", "--date", "2024-05-01"],
        ["--lat", "48", "--lon", "16", "--date", "yesterday"],
        ["--lat", "48", "--lon", "16", "--date", "2024-05-01", "--minutes-per-texel", "7"],
        ["--lon", "16", "--date", "2024-05-01"],
    ):
        p = subprocess.run(base + extra, capture_output=True, text=True)
        assert p.returncode == 2, extra
        assert len(p.stderr.strip().splitlines()) == 1, p.stderr
    assert not (tmp_path / "a.png").exists()
