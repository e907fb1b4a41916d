"""``simplugin bench --ab``: the interleaved A/B harness runs its variants and measures, and
its difference mode finds the pixels a variant changes (real EGL context, the airport)."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from simplugin.perf_ab import main, parse_variant


def test_variant_specs_parse_and_bad_ones_are_clear_errors():
    name, v = parse_variant("x=D:NO_SPECULAR|R:mdi=false|S:lod_bias=2|E:a=>b")
    assert name == "x" and v["defines"] == ["NO_SPECULAR"] and v["kwargs"] == {"mdi": False}
    assert v["detail"] == {"lod_bias": 2} and v["edits"] == [("a", "b")]
    for bad in ("nosuchpreset", "x=Q:1", "x=E:no arrow"):
        with pytest.raises(SystemExit):
            parse_variant(bad)


@pytest.mark.gl
def test_ab_prints_every_variant_with_min_median_and_cpu(gl_handle, capsys):
    assert (
        main(["base", "floor", "nospec", "--rounds", "2", "--frames", "1", "--size", "64x36"]) == 0
    )
    out = capsys.readouterr().out
    rows = [
        ln
        for ln in out.splitlines()
        if ln.startswith("| ") and " ms " not in ln and "---" not in ln
    ]
    assert [r.split("|")[1].strip() for r in rows] == ["base", "floor", "nospec"]
    base = rows[0].split("|")
    assert float(base[4]) == 1.0 and float(base[2]) > 0  # min / first of the first is 1


@pytest.mark.gl
def test_ab_diff_finds_the_specular_highlights(gl_handle, tmp_path, capsys):
    png = tmp_path / "d.png"
    assert main(["base", "nospec", "--size", "160x90", "--diff", str(png)]) == 0
    out = capsys.readouterr().out
    row = next(line for line in out.splitlines() if line.startswith("| nospec"))
    changed = float(row.split("|")[2].strip().rstrip("%"))
    assert changed > 0.5  # noon, clear: the specular term lights part of the frame
    img = np.asarray(Image.open(png))
    assert img.shape == (90, 160, 3) and np.any(np.all(img == (255, 0, 0), axis=2))


@pytest.mark.gl
def test_an_edit_that_matches_nothing_is_an_error(gl_handle):
    with pytest.raises(SystemExit, match="edit not found"):
        main(["x=E:no such text=>y", "--rounds", "1", "--frames", "1", "--size", "32x18"])
