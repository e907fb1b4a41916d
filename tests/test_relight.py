"""The static layer's relight (simplugin.render.relight): a still view's layer lit anew from
its G-buffer, whole or in strips, instead of drawn again.

Real EGL context, the committed airport, pixels read back: a relit layer is within 1/255 of
the frame drawn afresh at that light at the paper's five times; a detail level that lights
per vertex has no G-buffer and is drawn again; the strips cover the layer once.
"""

from __future__ import annotations

import dataclasses
import datetime as dt

import numpy as np
import pytest

from simplugin.frame import FrameComposer, to_utc
from simplugin.render.offscreen import OffscreenTarget
from simplugin.render.relight import parts_for, strip
from simplugin.render.renderer import Renderer
from simplugin.render.staticlayer import SCENE_VALUES, lighting_signature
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


def test_the_level_lit_per_vertex_draws_its_layer_with_the_gbuffer_too(ctx, airport):
    """At VERTEX_LIT (the adapt policy's last level) a still view's layer is still drawn
    with the G-buffer, per pixel, and a jump of the light relights it: within one step of
    the full-detail frame without the layer at the last level's culling and levels of
    detail (a still view under a fast clock is relit every frame there)."""
    comp = FrameComposer(airport.airport, None, keyframes="sun", fade_s=0.0)
    cam = airport.camera("tower_cab")
    r = Renderer(ctx, airport, comp.ambient)
    fresh = Renderer(ctx, airport, comp.ambient, static_layer=False)
    last = {"lod_bias": 2.0, "min_pixels": 12.0, "specular": False}
    r.set_detail(**last, vertex_lit=True)
    fresh.set_detail(**last)  # per pixel, without the specular term, as the relight
    ta, tb = OffscreenTarget(ctx, SIZE), OffscreenTarget(ctx, SIZE)
    try:
        li, later = _light(comp, airport, "06:20"), _light(comp, airport, "06:40")
        uses = []
        for x in (li, li, li, later, later):
            r.render(ta.fbo, cam, (0, 0, *SIZE), x)
            uses.append(r.stats.layer)
        assert uses == ["direct", "drawn", "copied", "relit", "copied"]
        assert r.static_layer.front_g
        fresh.render(tb.fbo, cam, (0, 0, *SIZE), later)
        diff = np.abs(_read(ta) - _read(tb)).reshape(-1, 3).max(axis=1)
        # the movers (drawn every frame, lit per vertex at this level) differ, nothing else
        assert (diff > 1).mean() < 0.005
    finally:
        for o in (r, fresh, ta, tb):
            o.release()


def test_a_light_that_moves_every_frame_is_lit_straight_into_each_frame(ctx, airport):
    """A fast clock in a still view: from its second frame on, each frame is lit from the
    G-buffer straight into the output (into a viewport off the target's corner here, as a
    channel of a wider window), the front buffer left as it was; each frame within one
    step of the frame drawn afresh; once the light holds, it is relit into the layer and
    copied."""
    comp = FrameComposer(airport.airport, None, keyframes="sun", fade_s=0.0)
    cam = airport.camera("tower_cab")
    r = Renderer(ctx, airport, comp.ambient)
    fresh = Renderer(ctx, airport, comp.ambient, static_layer=False)
    big = (SIZE[0] + 24, SIZE[1] + 12)
    vp = (16, 8, *SIZE)
    ta, tb = OffscreenTarget(ctx, big), OffscreenTarget(ctx, big)
    try:
        lights = [_light(comp, airport, "06:10", 2.0 * k) for k in range(6)]
        lights += [lights[-1]] * 3
        uses, moving = [], []
        inside = (slice(8, 8 + SIZE[1]), slice(16, 16 + SIZE[0]))
        known = None  # pixels where the drawn layer already differs (see below)
        for k, li in enumerate(lights):
            r.render(ta.fbo, cam, vp, li, sim_time_s=3.0)
            uses.append(r.stats.layer)
            moving.append(r.static_layer.relit_moving and r.stats.layer == "relit")
            assert (r.stats.view_kind == "lit") == moving[-1]  # FrameMonitor.mark_view
            fresh.render(tb.fbo, cam, vp, li, sim_time_s=3.0)
            diff = np.abs(
                _read(ta).reshape(big[1], big[0], 3)[inside]
                - _read(tb).reshape(big[1], big[0], 3)[inside]
            ).max(axis=2)
            if k == 1:
                # the layer (drawn at its own buffer's corner, copied into the viewport)
                # differs from the frame drawn afresh into the viewport at a few edge
                # pixels: the rasterizer's, whose window coordinates round differently at
                # another x offset (two frames drawn afresh at (0, 0) and (16, 8), no
                # layer, differ at the same 2 pixels, by up to 47); the relight must add none
                known = diff > 1
                assert known.mean() < 0.001
            elif k > 1:
                assert diff[~known].max() <= 1, (k, uses)
        # the first relit frame lights the front buffer (a jump looks the same), the next
        # three the frames; the first with the light held lights the front buffer again
        assert uses == ["direct", "drawn"] + ["relit"] * 5 + ["copied"] * 2
        assert moving == [False] * 3 + [True] * 3 + [False] * 3
    finally:
        for o in (r, fresh, ta, tb):
            o.release()


def test_a_step_of_the_sky_alone_redraws_only_the_sky(ctx, airport):
    """The sky's table steps (it is remade every 30 s) while the scene's light holds: the
    sky is redrawn into the layer after the frame's movers (shown from the next frame), the
    scene's pixels are not lit again; the next frames copy a layer within one step of the
    frame drawn afresh. The signature's first SCENE_VALUES values are the scene's."""
    comp = FrameComposer(airport.airport, None, keyframes="sun", fade_s=0.0)
    cam = airport.camera("tower_cab")
    li = _light(comp, airport, "06:20")
    sky = dataclasses.replace(
        li, zenith=np.asarray(li.zenith) * 1.05, sky=None if li.sky is None else li.sky * 1.05
    )
    w, ipa = 0.5, (0.1, 0.1, 0.1)
    a, b = lighting_signature(li, w, ipa), lighting_signature(sky, w, ipa)
    assert np.array_equal(a[:SCENE_VALUES], b[:SCENE_VALUES]) and np.abs(a - b).max() > 0
    lit = lighting_signature(dataclasses.replace(li, ipd=np.asarray(li.ipd) + 0.1), w, ipa)
    assert np.abs(lit - a)[:SCENE_VALUES].max() > 0 and np.array_equal(
        lit[SCENE_VALUES:], a[SCENE_VALUES:]
    )
    r = Renderer(ctx, airport, comp.ambient)
    fresh = Renderer(ctx, airport, comp.ambient, static_layer=False)
    ta, tb = OffscreenTarget(ctx, SIZE), OffscreenTarget(ctx, SIZE)
    relit_calls: list = []
    draw = r.relight.draw
    r.relight.draw = lambda *args, **kw: relit_calls.append(1) or draw(*args, **kw)
    try:
        uses = []
        for x in (li, li, li, sky, sky, sky):
            r.render(ta.fbo, cam, (0, 0, *SIZE), x, sim_time_s=3.0)
            uses.append(r.stats.layer)
            if uses[-1] == "relit":
                assert r.static_layer.relit_sky_only and not r.stats.one_off
                assert relit_calls == []  # no pixel of the scene lit again
        assert uses == ["direct", "drawn", "copied", "relit", "copied", "copied"]
        fresh.render(tb.fbo, cam, (0, 0, *SIZE), sky, sim_time_s=3.0)
        assert np.abs(_read(ta) - _read(tb)).max() <= 1
    finally:
        for o in (r, fresh, ta, tb):
            o.release()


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
