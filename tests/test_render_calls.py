"""The frame's GL calls: one uniform buffer per frame, multi-draw indirect (GL 4.3) with a
3.3-style fallback, the per-view caches, and the detail the adapt policy sheds
(Renderer.set_detail). Real EGL contexts, the committed airport, pixels read back."""

from __future__ import annotations

import numpy as np
import pytest

from simplugin.frame import FrameComposer, to_utc
from simplugin.render.offscreen import OffscreenTarget
from simplugin.render.renderer import Renderer
from simplugin.state import Weather
from simplugin.sun import DEFAULT_DATE

SIZE = (320, 180)


@pytest.fixture(scope="module")
def airport():
    from simplugin.scene import load_scene

    scene = load_scene()
    comp = FrameComposer(scene.airport, None, keyframes="sun", fade_s=0.0)
    utc = to_utc(DEFAULT_DATE, 12 * 3600.0, scene.airport.timezone)
    inputs = comp.inputs(utc, Weather("clear"), wall=0.0)
    return scene, comp.ambient, inputs


def _frame(ctx, r, scene, inputs, camera="tower_cab", t=3.0):
    target = OffscreenTarget(ctx, SIZE)
    try:
        st = r.render(target.fbo, scene.camera(camera), (0, 0, *SIZE), inputs, sim_time_s=t)
        return target.read().astype(int), st
    finally:
        target.release()


@pytest.mark.gl
def test_multi_draw_indirect_and_the_fallback_draw_the_same_pixels(ctx, airport):
    scene, ambient, inputs = airport
    assert ctx.version_code >= 430  # llvmpipe has GL 4.5: the MDI path is the one in use
    images, calls = {}, {}
    for name, kw in {
        "mdi+ubo": {},
        "per-call+ubo": {"mdi": False},
        "per-call+uniforms": {"mdi": False, "ubo": False},
    }.items():
        r = Renderer(ctx, scene, ambient, **kw)
        assert r.mdi is kw.get("mdi", True)
        for cam in ("tower_cab", "overview"):
            img, st = _frame(ctx, r, scene, inputs, cam)
            images[name, cam] = img
            calls[name, cam] = (st.draw_calls, st.triangles)
        r.release()
    for cam in ("tower_cab", "overview"):
        ref = images["mdi+ubo", cam]
        assert ref.std() > 10  # the airport is in the picture
        for name in ("per-call+ubo", "per-call+uniforms"):
            assert np.array_equal(images[name, cam], ref), (name, cam)
            assert calls[name, cam][1] == calls["mdi+ubo", cam][1]  # same triangles
        # static batch + instanced batch (LOD groups and movers) + sky (the dome's chunks in
        # view; the sun's cap is below the horizon at this time)
        assert calls["mdi+ubo", cam][0] == 3
        assert calls["per-call+ubo", cam][0] > 20


@pytest.mark.gl
def test_the_per_view_cache_follows_the_camera(ctx, airport):
    """Culling and LOD are reused while the camera stands still, recomputed when it moves:
    one renderer going tower -> overview -> tower draws what fresh renderers draw."""
    scene, ambient, inputs = airport
    r = Renderer(ctx, scene, ambient)
    seq = [_frame(ctx, r, scene, inputs, c)[0] for c in ("tower_cab", "overview", "tower_cab")]
    r.release()
    fresh = {}
    for c in ("tower_cab", "overview"):
        r = Renderer(ctx, scene, ambient)
        fresh[c] = _frame(ctx, r, scene, inputs, c)[0]
        r.release()
    assert np.array_equal(seq[0], fresh["tower_cab"])
    assert np.array_equal(seq[1], fresh["overview"])
    assert np.array_equal(seq[2], fresh["tower_cab"])
    assert not np.array_equal(seq[0], seq[1])


@pytest.mark.gl
def test_shedding_detail_drops_triangles_and_specular_off_only_darkens(ctx, airport):
    # each level drawn whole: with the static layer a new level in a still view is refreshed
    # over several frames behind the old picture (tests/test_static_layer.py)
    scene, ambient, inputs = airport
    r = Renderer(ctx, scene, ambient, static_layer=False)
    full, st_full = _frame(ctx, r, scene, inputs, "tower_cab")
    r.set_detail(lod_bias=2.0)
    biased, st_bias = _frame(ctx, r, scene, inputs, "tower_cab")
    r.set_detail(lod_bias=2.0, min_pixels=12.0)
    dropped, st_drop = _frame(ctx, r, scene, inputs, "tower_cab")
    r.set_detail(lod_bias=2.0, min_pixels=12.0, specular=False)
    nospec, st_nospec = _frame(ctx, r, scene, inputs, "tower_cab")
    r.set_detail()
    back, st_back = _frame(ctx, r, scene, inputs, "tower_cab")
    r.release()
    assert st_full.triangles > st_bias.triangles > st_drop.triangles
    assert st_nospec.triangles == st_drop.triangles
    assert np.array_equal(back, full) and st_back.triangles == st_full.triangles
    # the picture stays the airport: most pixels within a few levels
    for img in (biased, dropped):
        d = np.abs(img - full).max(axis=2)
        assert np.mean(d > 16) < 0.05
    # without the specular term nothing gets brighter, and the noon highlights go
    d = nospec - dropped
    assert d.max() <= 1 and d.min() < -4
    with pytest.raises(ValueError):
        r.set_detail(lod_bias=-1.0)


@pytest.mark.gl
def test_mdi_on_a_33_context_is_refused(ctx, airport, monkeypatch):
    """A 3.3 context gets the per-call path by default, and asking for MDI there is an error."""
    scene, ambient, _ = airport
    monkeypatch.setattr(ctx, "version_code", 330)
    r = Renderer(ctx, scene, ambient)
    assert r.mdi is False
    r.release()
    with pytest.raises(ValueError, match="4.3"):
        Renderer(ctx, scene, ambient, mdi=True)


def _rss_mb() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * 4096 / 2**20


@pytest.mark.gl
def test_a_released_renderer_gives_its_gl_memory_back(ctx, airport):
    """Renderer.release frees its buffers, program variants and vertex arrays: before,
    each airport renderer left about 20 MB of llvmpipe memory behind (its vertex and index
    buffers were never released); now about 2 MB (what Mesa keeps of compiled programs)."""
    scene, ambient, inputs = airport
    rss = []
    for _ in range(6):
        r = Renderer(ctx, scene, ambient)
        _frame(ctx, r, scene, inputs)
        r.release()
        rss.append(_rss_mb())
    growth = (rss[-1] - rss[1]) / (len(rss) - 2)
    assert growth < 8.0, f"{growth:.1f} MB per renderer: {rss}"
