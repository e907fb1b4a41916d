"""The static layer's relight (simplugin.render.relight): a still view's layer lit anew from
its G-buffer, whole or in strips, instead of drawn again.

Real EGL context, the committed airport, pixels read back: a relit layer is within 1/255 of
the frame drawn afresh at that light at the paper's five times; a detail level that lights
per vertex has no G-buffer and is drawn again; the strips cover the layer once.
"""

from __future__ import annotations

import datetime as dt

import numpy as np
import pytest

from simplugin.frame import FrameComposer, to_utc
from simplugin.render.offscreen import OffscreenTarget
from simplugin.render.relight import parts_for, strip
from simplugin.render.renderer import Renderer
from simplugin.scene import load_scene_named
from simplugin.state import Weather
from simplugin.sun import DEFAULT_DATE
from simplugin.timeofday import parse_hhmm

SIZE = (192, 108)


@pytest.fixture(scope="module")
def airport():
    return load_scene_named(None)


def _light(comp, scene, hhmm: str, minutes: float = 0.0, weather: str = "clear"):
    utc = to_utc(DEFAULT_DATE, parse_hhmm(hhmm), scene.airport.timezone)
    utc += dt.timedelta(minutes=minutes)
    return comp.inputs(utc, Weather(weather, visibility_m=6000.0), wall=0.0)


def _read(target) -> np.ndarray:
    return np.frombuffer(target.fbo.read(components=3), np.uint8).astype(np.int16)


@pytest.mark.parametrize("hhmm", ["05:00", "06:20", "12:00", "19:30", "22:30"])
def test_a_relit_layer_is_within_one_step_of_the_frame_drawn_at_that_light(ctx, airport, hhmm):
    """The layer drawn at another time (noon, or 06:20 for noon), then the light jumps to
    ``hhmm``: relit whole (no triangle drawn; the Eq. 6 regime changes too), within 1/255
    of a renderer without the layer; most pixels equal."""
    comp = FrameComposer(airport.airport, None, keyframes="sun", fade_s=0.0)
    weather = "fog" if hhmm == "19:30" else "clear"
    before = _light(comp, airport, "06:20" if hhmm == "12:00" else "12:00", 0.0, weather)
    li = _light(comp, airport, hhmm, 0.0, weather)
    cam = airport.camera("tower_cab")
    r = Renderer(ctx, airport, comp.ambient)
    fresh = Renderer(ctx, airport, comp.ambient, static_layer=False)
    ta, tb = OffscreenTarget(ctx, SIZE), OffscreenTarget(ctx, SIZE)
    try:
        for _ in range(2):
            r.render(ta.fbo, cam, (0, 0, *SIZE), before, sim_time_s=3.0)
        r.render(ta.fbo, cam, (0, 0, *SIZE), li, sim_time_s=3.0)
        assert r.stats.layer == "relit" and r.stats.one_off
        assert r.static_layer.counts["drawn"] == 1  # only the first layer
        fresh.render(tb.fbo, cam, (0, 0, *SIZE), li, sim_time_s=3.0)
        a, b = _read(ta), _read(tb)
        assert np.abs(a - before_frame(ctx, airport, comp, cam, before)).max() > 1  # it moved
        diff = np.abs(a - b).reshape(-1, 3).max(axis=1)
        assert diff.max() <= 1, (hhmm, diff.max())
        assert (diff > 0).mean() < 0.1, (hhmm, (diff > 0).mean())
    finally:
        for o in (r, fresh, ta, tb):
            o.release()


def before_frame(ctx, airport, comp, cam, li) -> np.ndarray:
    """The frame drawn afresh at ``li``."""
    r = Renderer(ctx, airport, comp.ambient, static_layer=False)
    t = OffscreenTarget(ctx, SIZE)
    try:
        r.render(t.fbo, cam, (0, 0, *SIZE), li, sim_time_s=3.0)
        return _read(t)
    finally:
        r.release()
        t.release()


def test_a_level_lit_per_vertex_has_no_gbuffer_and_is_drawn_again(ctx, airport):
    """VERTEX_LIT (the adapt policy's last level) is not the per-pixel maths the relight
    does: its layer is drawn without the G-buffer, and a jump of the light draws it again."""
    comp = FrameComposer(airport.airport, None, keyframes="sun", fade_s=0.0)
    cam = airport.camera("tower_cab")
    r = Renderer(ctx, airport, comp.ambient)
    r.set_detail(specular=False, vertex_lit=True)
    t = OffscreenTarget(ctx, SIZE)
    try:
        li, later = _light(comp, airport, "06:20"), _light(comp, airport, "06:40")
        uses = []
        for x in (li, li, li, later, later):
            r.render(t.fbo, cam, (0, 0, *SIZE), x)
            uses.append(r.stats.layer)
        assert uses == ["direct", "drawn", "copied", "drawn", "copied"]
        assert not r.static_layer.front_g
        r.set_detail()  # full detail: drawn with the G-buffer again (in parts), then relit
        for _ in range(r.static_layer.parts_for(SIZE) + 2):
            r.render(t.fbo, cam, (0, 0, *SIZE), later)
        assert r.static_layer.front_g
        r.render(t.fbo, cam, (0, 0, *SIZE), li)
        assert r.stats.layer == "relit"
    finally:
        r.release()
        t.release()


@pytest.mark.parametrize("size", [(192, 108), (640, 360), (1280, 720), (1920, 1080), (64, 8)])
def test_the_strips_of_a_relight_cover_the_layer_once(size):
    parts = parts_for(size)
    assert 3 <= parts <= max(3, size[1] // 8)
    covered = np.zeros(size[1], int)
    for k in range(parts):
        x, y, w, h = strip(k, parts, size)
        assert (x, w) == (0, size[0]) and h > 0
        covered[y : y + h] += 1
    assert (covered == 1).all()
    # about the pixels a part lights, where the rows allow
    if size[1] // 8 >= 3:
        assert size[0] * size[1] / parts <= 30_000 or parts == size[1] // 8
