"""The scene program's per-frame variants (shaders/scene.glsl: EQ6_DAY, EQ6_NIGHT,
NO_SPECULAR; Renderer._variant) give the same pixels as the full Eq. 6 blend program at the
same inputs, and each frame gets the variant its Eq. 6 weight and sun call for. Real EGL
context, the test scene and the airport's paper times, pixels read back."""

from __future__ import annotations

import numpy as np
import pytest

from simplugin.frame import FrameComposer, to_utc
from simplugin.render.offscreen import OffscreenTarget
from simplugin.render.renderer import Renderer
from simplugin.scene import load_scene_named
from simplugin.state import Weather
from simplugin.sun import DEFAULT_DATE
from simplugin.timeofday import parse_hhmm

SIZE = (160, 90)

# (local time, the defines the frame must get): night without the sun, the dawn blend with
# the sun up, full day, the dusk blend, night again
CASES = [
    ("05:00", ("EQ6_NIGHT", "NO_SPECULAR")),
    ("06:20", ()),
    ("12:00", ("EQ6_DAY",)),
    ("19:30", ()),
    ("22:30", ("EQ6_NIGHT", "NO_SPECULAR")),
]


@pytest.fixture(scope="module")
def scene():
    return load_scene_named("test")


def _inputs(scene, hhmm: str, weather: str = "clear"):
    comp = FrameComposer(scene.airport, None, keyframes="sun", fade_s=0.0)
    utc = to_utc(DEFAULT_DATE, parse_hhmm(hhmm), scene.airport.timezone)
    return comp.ambient, comp.inputs(utc, Weather(weather, visibility_m=8000.0), wall=0.0)


def _frame(ctx, r: Renderer, scene, li) -> np.ndarray:
    target = OffscreenTarget(ctx, SIZE)
    try:
        r.render(target.fbo, scene.cameras[0], (0, 0, *SIZE), li, sim_time_s=3.0)
        return target.read().astype(int)
    finally:
        target.release()


@pytest.mark.parametrize("hhmm,defines", CASES)
def test_each_variant_equals_the_full_blend_and_is_the_one_the_frame_needs(
    ctx, scene, hhmm, defines
):
    ambient, li = _inputs(scene, hhmm)
    r = Renderer(ctx, scene, ambient)
    try:
        chosen = r._variant(li)
        assert chosen is r.variants.programs[defines + r.variants.base_defines], hhmm
        got = _frame(ctx, r, scene, li)
        full = r.variants.programs[
            r.variants.base_defines
        ]  # the blend program with the specular term
        r._variant = lambda _li, _fc=None: full
        want = _frame(ctx, r, scene, li)
    finally:
        r.release()
    assert got.mean() > 3.0, "a black frame proves nothing"
    np.testing.assert_array_equal(got, want)


def test_the_adapt_levels_specular_switch_still_picks_a_variant_without_it(ctx, scene):
    ambient, li = _inputs(scene, "12:00")
    r = Renderer(ctx, scene, ambient)
    try:
        r.set_detail(specular=False)
        assert (
            r._variant(li)
            is r.variants.programs[("EQ6_DAY", "NO_SPECULAR") + r.variants.base_defines]
        )
        r.set_detail(specular=True)
        assert r._variant(li) is r.variants.programs[("EQ6_DAY",) + r.variants.base_defines]
    finally:
        r.release()


@pytest.mark.parametrize("hhmm,weather", [("12:00", "clear"), ("06:20", "clear"), ("22:30", "fog")])
def test_the_last_levels_vertex_lighting_differs_on_curved_surfaces_only_slightly(
    ctx, hhmm, weather
):
    """Level 7 (VERTEX_LIT): light, moonlight and haze per vertex. On the airport the
    frame differs from level 6's per-pixel frame where the surface is curved (fuselages,
    lamp posts) or the haze varies along a long face; measured at 640x360: 0.3-0.6 % of
    the pixels by more than 2/255 (docs/rendering.md)."""
    from simplugin.render.detail import DETAIL_LEVELS, detail_at

    airport = load_scene_named(None)
    ambient, li = _inputs(airport, hhmm, weather)
    r = Renderer(ctx, airport, ambient)
    top = len(DETAIL_LEVELS) - 1
    assert detail_at(top).vertex_lit and not detail_at(top - 1).vertex_lit
    frames = []
    try:
        for level in (top - 1, top):
            r.set_detail(**detail_at(level)._asdict())
            keys = [k for k, v in r.variants.programs.items() if v is r._variant(li)]
            assert ("VERTEX_LIT" in keys[0]) == (level == top)
            target = OffscreenTarget(ctx, (320, 180))
            r.render(target.fbo, airport.camera("tower_cab"), (0, 0, 320, 180), li)
            frames.append(target.read().astype(int))
            target.release()
    finally:
        r.release()
    diff = np.abs(frames[0] - frames[1]).max(axis=-1)
    assert frames[1].mean() > 3.0, "a black frame proves nothing"
    assert (diff > 2).mean() < 0.02, (diff > 2).mean()
    assert np.median(diff) == 0
