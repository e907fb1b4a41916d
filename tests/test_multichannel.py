"""Three ``simplugin run`` processes, one channel each, on one host link (a pty fan-out):
they render the same simulated instant within one frame, and their frames stitch into a
panorama whose overlaps agree (bench/multichannel.py runs the same with the airport)."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))

import multichannel  # noqa: E402

pytestmark = pytest.mark.timeout(240)


def test_three_processes_render_the_same_instant_and_stitch(tmp_path):
    from PIL import Image

    res = multichannel.run_rig(tmp_path, scene="test", size=(320, 200))
    sync = res["sync"]
    # the same wall time: every channel's simulated time within one frame of the others
    assert sync["max_spread_frames"] <= 1.0, sync
    # the saved frames: the same simulated instant, within one frame. Each channel saves
    # the first of its frames at or after the instant, so the bound is one of the saved
    # frames' own steps (the frame before it to it), not the median period: a frame that
    # starts a fraction of a millisecond late makes its step that much longer (a CI run
    # saw 1.0035 median periods)
    assert all(g > 0 for g in sync["capture_steps_s"]), sync
    assert sync["capture_spread_s"] <= max(sync["capture_steps_s"]), sync
    assert sync["capture_spread_frames"] <= 1.5, sync  # and no more than that in periods
    for rep in res["reports"]:
        assert rep["clock"]["state"] == "locked" and rep["clock"]["jumps"] == 1
        assert rep["clock"]["rate_source"] == "host"
        assert rep["channel"]["hfov_deg"] == multichannel.HFOV
    assert [r["channel"]["heading_deg"] for r in res["reports"]] == list(multichannel.HEADINGS)
    images = [np.asarray(Image.open(p).convert("RGB")) for p in res["images"]]
    views = [r["channel"]["view"] for r in res["reports"]]
    projs = [r["channel"]["projection"] for r in res["reports"]]
    pano, layers, az = multichannel.reproject(images, views, projs)
    assert az[-1] - az[0] > 180.0 and pano.shape[0] > 50
    seams = multichannel.seam_figures(layers)
    # no visible seam: where neighbours overlap they agree to about a grey level on average
    # (resampling two renders of the same rays; the airport: 0.4-1.1, see README)
    print(seams)
    for seam in seams:
        assert seam["overlap_px"] >= 18
        assert seam["mean_abs_diff"] < 1.5
    # and the check can fail: the right channel taken as 1.5 degrees off shows a seam
    heads = [multichannel._look(np.asarray(v))[0] for v in views]
    _, wrong, _ = multichannel.reproject(
        images, views, projs, headings=(heads[0], heads[1], heads[2] + 1.5)
    )
    bad = multichannel.seam_figures(wrong)[1]
    assert bad["mean_abs_diff"] > 3 * seams[1]["mean_abs_diff"]
