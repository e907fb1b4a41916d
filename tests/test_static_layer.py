"""The static layer (simplugin.render.staticlayer): a still view draws the airport and the sky
once and copies them into the frames after; only the movers are drawn each frame.

Real EGL context, the committed airport (movers included) and the test scene, pixels read
back: a frame through the layer equals the frame drawn without it, the layer is drawn again
when the view or the light changes, and a view that changes every frame never draws it.
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from simplugin.cli import main
from simplugin.frame import FrameComposer, to_utc
from simplugin.render.offscreen import OffscreenTarget, ScaledRender
from simplugin.render.relight import parts_for as relight_parts
from simplugin.render.renderer import Renderer
from simplugin.render.staticlayer import (
    LIGHT_TOLERANCE,
    TRIANGLE_PIXELS,
    StaticLayer,
    can_copy_into,
    part_plan,
    tail_parts,
    triangle_pixels,
)
from simplugin.scene import load_scene_named
from simplugin.state import Weather
from simplugin.sun import DEFAULT_DATE
from simplugin.timeofday import parse_hhmm

SIZE = (192, 108)


@pytest.fixture(scope="module")
def airport():
    return load_scene_named(None)


def _inputs(scene, hhmm: str, weather: str = "clear"):
    comp = FrameComposer(scene.airport, None, keyframes="sun", fade_s=0.0)
    utc = to_utc(DEFAULT_DATE, parse_hhmm(hhmm), scene.airport.timezone)
    return comp.ambient, comp.inputs(utc, Weather(weather, visibility_m=6000.0), wall=0.0)


def _redrawing(ctx, r: Renderer) -> StaticLayer:
    """``r``'s static layer replaced by one without the G-buffer: a drift draws it again."""
    r.static_layer.release()
    r.static_layer = StaticLayer(ctx, gbuffer=False)
    return r.static_layer


def _read(target) -> np.ndarray:
    return np.frombuffer(target.fbo.read(components=3), np.uint8).astype(np.int16)


@pytest.mark.parametrize("hhmm", ["05:00", "06:20", "12:00", "19:30", "22:30"])
def test_frames_through_the_layer_equal_frames_drawn_without_it(ctx, airport, hhmm):
    ambient, li = _inputs(airport, hhmm, "fog" if hhmm == "19:30" else "clear")
    cam = airport.camera("tower_cab")
    with_layer, without = (
        Renderer(ctx, airport, ambient),
        Renderer(ctx, airport, ambient, static_layer=False),
    )
    ta, tb = OffscreenTarget(ctx, SIZE), OffscreenTarget(ctx, SIZE)
    uses = []
    try:
        # the movers move between the frames (sim time 0, 7, 14... s): drawn over the copy
        for k in range(4):
            t = 7.0 * k
            with_layer.render(ta.fbo, cam, (0, 0, *SIZE), li, sim_time_s=t)
            without.render(tb.fbo, cam, (0, 0, *SIZE), li, sim_time_s=t)
            uses.append(with_layer.stats.layer)
            assert np.array_equal(_read(ta), _read(tb)), (hhmm, k, uses)
        assert uses == ["direct", "drawn", "copied", "copied"]
        assert without.stats.layer == ""
        # a copied frame submits the movers only
        assert 0 < with_layer.stats.triangles < without.stats.triangles
    finally:
        for o in (with_layer, without, ta, tb):
            o.release()


@pytest.mark.parametrize("gbuffer", [False, True])
def test_a_changed_view_or_light_draws_the_layer_again(ctx, airport, gbuffer):
    """A new view draws the layer again; a light that jumps draws it again too, or with
    its G-buffer relights it whole (render/relight.py), also every frame while the light
    goes on changing (a fast clock), where the layer without it goes without."""
    ambient, li = _inputs(airport, "12:00")
    cam = airport.camera("tower_cab")
    moved = dataclasses.replace(cam, eye=np.asarray(cam.eye) + [5.0, 0.0, 0.0])
    r = Renderer(ctx, airport, ambient)
    if not gbuffer:
        _redrawing(ctx, r)
    again = "relit" if gbuffer else "drawn"
    t = OffscreenTarget(ctx, SIZE)

    def use(camera, inputs, viewport=(0, 0, *SIZE)):
        r.render(t.fbo, camera, viewport, inputs)
        return r.stats.layer

    try:
        assert [use(cam, li) for _ in range(3)] == ["direct", "drawn", "copied"]
        assert r.stats.view_kind == "still"  # a still view's frame (FrameMonitor.mark_view)
        assert [use(moved, li) for _ in range(3)] == ["direct", "drawn", "copied"]
        # a smaller viewport (a new render scale) in a still view: drawn again in parts,
        # the old layer stretched over the viewport meanwhile
        small = (0, 0, 96, 54)
        parts = r.static_layer.parts_for((96, 54))
        assert [use(moved, li, small) for _ in range(parts + 1)] == ["refresh"] * parts + ["copied"]
        # a light that drifts a little keeps it (a refresh begins only when the drift, at
        # its rate, would pass the tolerance before the refresh ends); a jump beyond the
        # tolerance draws it again at once
        dim = dataclasses.replace(li, ipd=li.ipd - 0.1 * LIGHT_TOLERANCE)
        assert use(moved, dim, small) == "copied"
        dimmer = dataclasses.replace(li, ipd=li.ipd - 4 * LIGHT_TOLERANCE)
        assert [use(moved, dimmer, small) for _ in range(3)] == [again, "copied", "copied"]
        assert r.stats.one_off is False
        other_sky = dataclasses.replace(dimmer, zenith=dimmer.zenith + 0.01)
        assert use(moved, other_sky, small) == again  # a jump: one-off, drawn whole; the
        assert r.stats.one_off != gbuffer  # sky alone redrawn with the G-buffer (cheap)
        assert use(moved, other_sky, small) == "copied"
        # a light that goes on changing every frame (a fast clock): drawn once, then
        # direct; or relit every frame, which then is not one-off
        fast = [dataclasses.replace(li, ipd=li.ipd - k * 4 * LIGHT_TOLERANCE) for k in range(5)]
        uses = []
        for x in fast:
            uses.append(use(moved, x, small))
            assert r.stats.one_off == (len(uses) == 1)
        assert uses == ["relit"] * 5 if gbuffer else uses == ["drawn"] + ["direct"] * 4
    finally:
        r.release()
        t.release()


@pytest.mark.parametrize("gbuffer", [False, True])
def test_a_drifting_light_refreshes_the_layer_in_parts(ctx, airport, gbuffer):
    """Past half the tolerance the layer is refreshed over ``parts`` frames with the light
    of the frame the refresh began on, while the frames stay within one step of the layer
    before. Without the G-buffer it is drawn again into the second buffer and the two swap
    (then the frames are those drawn whole at that light); with it, relit in place, a strip
    of rows a frame (render/relight.py: within one step of those drawn whole)."""
    ambient, li = _inputs(airport, "06:20")
    cam = airport.camera("tower_cab")
    r = Renderer(ctx, airport, ambient)
    layer = r.static_layer if gbuffer else _redrawing(ctx, r)
    whole = Renderer(ctx, airport, ambient, static_layer=False)
    ta, tb = OffscreenTarget(ctx, SIZE), OffscreenTarget(ctx, SIZE)
    drift = dataclasses.replace(li, ipd=li.ipd + 0.7 * LIGHT_TOLERANCE, ips=li.ips + 1e-4)
    exact = 0 if not gbuffer else 1
    uses = []
    try:
        for _ in range(2):
            r.render(ta.fbo, cam, (0, 0, *SIZE), li, sim_time_s=2.0)
        before = _read(ta)
        most = relight_parts(SIZE) if gbuffer else layer.parts_for(SIZE)
        frames = most + 2
        for k in range(frames):
            r.render(ta.fbo, cam, (0, 0, *SIZE), drift, sim_time_s=2.0)
            uses.append(r.stats.layer)
            assert not r.stats.one_off  # a drift's refresh recurs: the policy judges it
            assert r.stats.view_kind == "still"  # judged by its window's median (AdaptPolicy)
            if r.stats.layer == "refresh" and k < layer.parts - 1:  # (until its last part)
                assert layer.relighting == gbuffer
            if k < layer.parts - 1:  # the refresh: the first buffer, the movers lit anew
                assert np.abs(_read(ta) - before).max() <= 1
        # a step this big for the frames since the layer was drawn: few parts (_due)
        assert min(4, most) <= layer.parts <= most
        assert uses == ["refresh"] * layer.parts + ["copied"] * (frames - layer.parts)
        assert layer.counts["refresh"] == layer.parts and layer.counts["drawn"] == 1
        whole.render(tb.fbo, cam, (0, 0, *SIZE), drift, sim_time_s=2.0)
        # swapped, or relit: drawn at the drifted light
        assert np.abs(_read(ta) - _read(tb)).max() <= exact
        # a jump of the light during a refresh drops it and draws the layer whole
        more = dataclasses.replace(drift, ipd=drift.ipd + 0.7 * LIGHT_TOLERANCE)
        jump = dataclasses.replace(drift, ipd=drift.ipd + 10 * LIGHT_TOLERANCE)
        uses = []
        for inputs in (more, more, jump, jump, jump):
            r.render(ta.fbo, cam, (0, 0, *SIZE), inputs, sim_time_s=2.0)
            uses.append(r.stats.layer)
        assert uses == ["refresh", "refresh", "relit" if gbuffer else "drawn", "copied", "copied"]
        whole.render(tb.fbo, cam, (0, 0, *SIZE), jump, sim_time_s=2.0)
        assert np.abs(_read(ta) - _read(tb)).max() <= exact
    finally:
        for o in (r, whole, ta, tb):
            o.release()


def test_the_back_buffer_is_cleared_on_a_copied_frame_for_the_next_refresh(ctx, airport):
    """After a swap the back buffer holds the old picture. A copied frame clears it (the
    first part of a refresh then need not: at 1920x1080 the clear made that part the
    slowest); the next refresh, drawn into it, equals the frame drawn whole. Without a
    copied frame between two refreshes, the first part clears it itself. (A layer without
    the G-buffer: with it, a drift is relit in place.)"""
    ambient, li = _inputs(airport, "06:20")
    cam = airport.camera("tower_cab")
    r = Renderer(ctx, airport, ambient)
    whole = Renderer(ctx, airport, ambient, static_layer=False)
    ta, tb = OffscreenTarget(ctx, SIZE), OffscreenTarget(ctx, SIZE)
    layer, vp = _redrawing(ctx, r), (0, 0, *SIZE)
    try:
        for _ in range(2):
            r.render(ta.fbo, cam, vp, li, sim_time_s=2.0)
        assert layer.back_clean  # made and cleared with the layer drawn whole
        for k in (1, 2):
            drift = dataclasses.replace(li, ipd=li.ipd + 0.7 * k * LIGHT_TOLERANCE)
            r.render(ta.fbo, cam, vp, drift, sim_time_s=2.0)
            while r.stats.layer == "refresh":
                assert not layer.back_clean
                r.render(ta.fbo, cam, vp, drift, sim_time_s=2.0)
            assert r.stats.layer == "copied" and layer.back_clean
            back = np.frombuffer(layer._back.read(components=3), np.uint8)
            assert not back.any()  # cleared to black
            whole.render(tb.fbo, cam, vp, drift, sim_time_s=2.0)
            assert np.array_equal(_read(ta), _read(tb))
        # a refresh that begins with the back buffer not cleared clears it in its first part
        layer._back.clear(1.0, 0.0, 1.0, 1.0, depth=0.5)
        layer.back_clean = False
        drift = dataclasses.replace(li, ipd=li.ipd + 2.1 * LIGHT_TOLERANCE)
        r.render(ta.fbo, cam, vp, drift, sim_time_s=2.0)
        while r.stats.layer == "refresh":
            r.render(ta.fbo, cam, vp, drift, sim_time_s=2.0)
        whole.render(tb.fbo, cam, vp, drift, sim_time_s=2.0)
        assert np.array_equal(_read(ta), _read(tb))
    finally:
        for o in (r, whole, ta, tb):
            o.release()


def _scaled_pair(ctx, airport, hhmm: str, redraw: bool = False):
    """A renderer with the static layer (``redraw``: refreshed by drawing, not relit) and
    one without, each behind a ScaledRender into a target of SIZE, the first's layer drawn
    and copied at scale 1 (three frames of the tower cab at ``hhmm``). Returns the light,
    the camera, the viewport and the six objects to release."""
    ambient, li = _inputs(airport, hhmm)
    cam = airport.camera("tower_cab")
    r = Renderer(ctx, airport, ambient)
    if redraw:
        _redrawing(ctx, r)
    whole = Renderer(ctx, airport, ambient, static_layer=False)
    scaled, scaled_whole = ScaledRender(ctx), ScaledRender(ctx)
    ta, tb = OffscreenTarget(ctx, SIZE), OffscreenTarget(ctx, SIZE)
    vp = (0, 0, *SIZE)
    for _ in range(3):
        scaled.render(r, ta.fbo, vp, cam, li, 1.0, 1.0, 0)
    return li, cam, vp, (r, whole, scaled, scaled_whole, ta, tb)


def test_a_new_render_scale_in_a_still_view_is_drawn_in_parts_over_the_old_one(ctx, airport):
    """The adapt policy's steps in a still view: while the new scale's layer is drawn in
    parts, the frames are drawn at the old scale (the old layer copied, not stretched: the
    picture of the frame before); then they are those drawn whole at the new scale. The
    same on the way back up to scale 1."""
    li, cam, vp, (r, whole, scaled, scaled_whole, ta, tb) = _scaled_pair(ctx, airport, "12:00")
    try:
        assert r.stats.layer == "copied"
        for old, new in ((1.0, 0.5), (0.5, 1.0)):
            before, uses, sizes, one_off = _read(ta), [], [], []
            parts = r.static_layer.parts_for((round(SIZE[0] * new), round(SIZE[1] * new)))
            for k in range(parts + 3):
                sizes.append(scaled.render(r, ta.fbo, vp, cam, li, 1.0, new, 0))
                uses.append(r.stats.layer)
                one_off.append(r.stats.one_off)
                if k < parts - 1:  # the old scale's picture, drawn at the old scale
                    assert np.array_equal(_read(ta), before), (new, k)
            assert uses[:parts] == ["refresh"] * parts and set(uses[parts:]) == {"copied"}
            # the adapt policy judges the new scale by its own frames, not by these
            assert one_off == [True] * parts + [False] * 3
            old_size = (round(SIZE[0] * old), round(SIZE[1] * old))
            assert sizes[0] == old_size and sizes[-1] == (
                round(SIZE[0] * new),
                round(SIZE[1] * new),
            )
            scaled_whole.render(whole, tb.fbo, vp, cam, li, 1.0, new, 0)
            assert np.array_equal(_read(ta), _read(tb)), new
        assert r.static_layer.counts["drawn"] == 1  # only the very first layer
    finally:
        for o in (r, whole, scaled, scaled_whole, ta, tb):
            o.release()


@pytest.mark.parametrize("gbuffer", [False, True])
def test_a_new_render_scale_goes_on_through_a_drift_past_the_tolerance(ctx, airport, gbuffer):
    """The light drifts past the tolerance while a new scale's layer is drawn in parts (a
    slow refresh at dawn). With the G-buffer the refresh goes on (its parts do not depend on
    the light) and, swapped in, the layer is relit whole at the frame's light: no frame is
    drawn whole. Without it the refresh is dropped and the layer drawn whole."""
    li, cam, vp, (r, whole, scaled, scaled_whole, ta, tb) = _scaled_pair(
        ctx, airport, "06:20", redraw=not gbuffer
    )
    try:
        layer = r.static_layer
        parts = layer.parts_for((SIZE[0] // 2, SIZE[1] // 2))
        uses, lit = [], li
        for k in range(parts + 4):  # the light passes the tolerance half-way through
            lit = dataclasses.replace(li, ipd=li.ipd + 2.4 * LIGHT_TOLERANCE * k / parts)
            scaled.render(r, ta.fbo, vp, cam, lit, 1.0, 0.5, 0)
            uses.append(r.stats.layer)
        if gbuffer:
            assert uses[:parts] == ["refresh"] * parts, uses
            assert "drawn" not in uses and "relit" in uses[parts:], uses
        else:
            assert "drawn" in uses[:parts], uses
        scaled_whole.render(whole, tb.fbo, vp, cam, lit, 1.0, 0.5, 0)
        # the last frames copy a layer within the tolerance of their light
        assert np.abs(_read(ta) - _read(tb)).max() <= 1
    finally:
        for o in (r, whole, scaled, scaled_whole, ta, tb):
            o.release()


@pytest.mark.parametrize("detail", [{"lod_bias": 2.0, "min_pixels": 12.0}, {"specular": False}])
def test_a_new_detail_level_in_a_still_view_converges_to_that_level(ctx, airport, detail):
    """A step of the detail ladder (and the step back) in a still view: after the refresh
    the frames are those a renderer without the layer draws at that level (within one
    step where only the shading changed, the specular term: relit from the G-buffer)."""
    ambient, li = _inputs(airport, "12:00")
    cam = airport.camera("tower_cab")
    r = Renderer(ctx, airport, ambient)
    whole = Renderer(ctx, airport, ambient, static_layer=False)
    ta, tb = OffscreenTarget(ctx, SIZE), OffscreenTarget(ctx, SIZE)
    vp = (0, 0, *SIZE)
    try:
        for level in (detail, {}):
            r.set_detail(**level)
            whole.set_detail(**level)
            uses = []
            for _ in range(r.static_layer.parts_for(SIZE) + 4):
                r.render(ta.fbo, cam, vp, li, sim_time_s=2.0)
                uses.append(r.stats.layer)
            assert uses[-1] == "copied", uses
            whole.render(tb.fbo, cam, vp, li, sim_time_s=2.0)
            relit = "relit" in uses
            assert relit == ("specular" in detail and not level), uses  # the step back
            assert np.abs(_read(ta) - _read(tb)).max() <= (1 if relit else 0), level
        # the first level's layer was drawn whole (a new renderer), the step back in parts
        # or relit
        counts = r.static_layer.counts
        assert counts["drawn"] == 1 and counts["refresh"] + counts["relit"] > 0
    finally:
        for o in (r, whole, ta, tb):
            o.release()


def test_a_refresh_in_many_parts_splits_the_sky_and_the_parked_aircraft(ctx, airport):
    """With 48 parts (a big layer) the parked aircraft and the sky are drawn over several
    parts each (tail_parts), and the swapped layer is still the frame drawn whole."""
    ambient, li = _inputs(airport, "19:30")
    cam = airport.camera("tower_cab")
    r = Renderer(ctx, airport, ambient)
    r.set_static_layer(False)
    r.static_layer = StaticLayer(ctx, parts=48, gbuffer=False)  # a drift drawn again
    whole = Renderer(ctx, airport, ambient, static_layer=False)
    ta, tb = OffscreenTarget(ctx, SIZE), OffscreenTarget(ctx, SIZE)
    vp = (0, 0, *SIZE)
    assert tail_parts(48) == (2, 4)
    try:
        for _ in range(3):
            r.render(ta.fbo, cam, vp, li, sim_time_s=2.0)
        uses = []
        for k in range(200):  # a slow drift: the refresh keeps all its parts
            lit = dataclasses.replace(li, ipd=li.ipd + k * LIGHT_TOLERANCE / 200)
            r.render(ta.fbo, cam, vp, lit, sim_time_s=2.0)
            uses.append(r.stats.layer)
            if uses[-1] == "copied" and "refresh" in uses:
                break
        assert uses.count("refresh") == 48 and r.static_layer.counts["drawn"] == 1
        # the layer holds the light its refresh began with
        began = dataclasses.replace(li, ipd=li.ipd + uses.index("refresh") * LIGHT_TOLERANCE / 200)
        whole.render(tb.fbo, cam, vp, began, sim_time_s=2.0)
        assert np.abs(_read(ta) - _read(tb)).max() <= 1
    finally:
        for o in (r, whole, ta, tb):
            o.release()


@pytest.mark.parametrize("frames_per_tolerance", [60, 240, 4000])
def test_a_steady_drift_is_refreshed_before_it_passes_the_tolerance(frames_per_tolerance):
    """A still view whose light drifts steadily (dawn: the tolerance in about a second at
    the simulated rate of 1; noon: far slower), 1280x720 (64 parts): after the first layer
    it is never drawn whole again, and the layer copied is always within the tolerance.
    decide() and the parts' bookkeeping need no GL."""
    layer = StaticLayer(None)
    uses = []
    for i in range(4000):
        light = np.array([i, 0.3 * i]) * (LIGHT_TOLERANCE / frames_per_tolerance)
        use = layer.decide(("view",), light, size=(1280, 720))
        uses.append(use)
        if use == "drawn":
            layer.drawn()
        elif use == "refresh":
            layer.part_drawn()
        if use in ("copied", "refresh"):
            assert layer.holds(("view",), light) or layer._refresh is None
            assert np.max(np.abs(layer._light - light)) <= LIGHT_TOLERANCE * (1 + 1e-9)
    assert uses[:2] == ["direct", "drawn"] and uses.count("drawn") == 1, uses.count("drawn")
    assert "direct" not in uses[2:]


def test_the_long_frame_after_the_first_layer_does_not_begin_a_refresh():
    """At start-up the frame after the first layer comes long after it (the layer drawn
    whole: 100 ms against 10), so its light moved ten steps at once. Put over 64 parts as
    a rate, that step began a refresh at once, and another after it: a second of heavier
    frames. The light of a noon start-up (the tolerance in 370 frames, measured) now waits
    until its steady rate asks for the refresh."""
    layer = StaticLayer(None)
    step = LIGHT_TOLERANCE / 370
    uses, light = [], 0.0
    for i in range(200):
        light += 10 * step if i == 2 else step
        use = layer.decide(("view",), np.array([light]), size=(1280, 720))
        uses.append(use)
        if use == "drawn":
            layer.drawn()
        elif use == "refresh":
            layer.part_drawn()
    assert uses[:2] == ["direct", "drawn"]
    assert set(uses[2:]) == {"copied"}


@pytest.mark.parametrize("parts", [3, 4, 16, 41, 64])
def test_the_refresh_parts_split_the_cells_once_each(parts):
    counts = [3, 300, 30, 3000, 9, 900, 90, 6, 60, 6000]
    ranges = [(100_000 * i, c) for i, c in enumerate(counts)]
    rng = np.random.default_rng(parts)
    for pixels in (None, rng.exponential(50.0, sum(counts) // 3)):
        got = part_plan(ranges, parts, pixels)
        assert len(got) == parts
        tail = sum(tail_parts(parts))
        assert tail >= 2 and all(p == [] for p in got[-tail:])  # the LOD groups, the sky
        runs = [r for p in got for r in p]
        # every index of every range exactly once, whole triangles, in draw order
        assert all(c > 0 and c % 3 == 0 for _, c in runs)
        drawn = np.concatenate([np.arange(f, f + c) for f, c in runs])
        want = np.concatenate([np.arange(f, f + c) for f, c in ranges])
        assert np.array_equal(drawn, want)
    assert part_plan([], parts) == [[] for _ in range(parts)]


def test_the_refresh_parts_share_the_pixels_not_the_triangles():
    """One range of big near triangles (what made two parts of 64 take 11-12 ms at
    1280x720) is spread over several parts; every part costs about the same."""
    ranges = [(0, 3 * 256), (10_000, 3 * 5000)]
    pixels = np.concatenate([np.full(256, 600.0), np.full(5000, 2.0)])
    plan = part_plan(ranges, 24, pixels)
    cost = TRIANGLE_PIXELS + pixels

    def part_cost(part):  # the triangles' positions in the ranges laid end to end
        at = [f // 3 if f < 10_000 else 256 + (f - 10_000) // 3 for f, _ in part]
        return sum(cost[a : a + c // 3].sum() for a, (_, c) in zip(at, part, strict=True))

    costs = [part_cost(p) for p in plan[: 24 - sum(tail_parts(24))]]
    assert max(costs) <= np.mean(costs) + cost.max()
    assert sum(1 for p in plan if any(f < 10_000 for f, _ in p)) >= 10  # the big run, shared


def test_triangle_pixels_is_the_projected_area_on_the_screen():
    """A square facing the camera that covers a known share of the screen, one behind the
    eye (no pixels) and one far beyond the screen's edge (its box on the screen: none)."""
    W, H = 200, 100
    square = np.array([[-1, -1, -5], [1, -1, -5], [1, 1, -5], [-1, 1, -5]], np.float32)
    positions = np.concatenate([square, square * [1, 1, -1], square + [40, 0, 0]])
    quads = np.array([[0, 1, 2, 0, 2, 3]], np.uint32)
    indices = (quads + 4 * np.arange(3, dtype=np.uint32)[:, None]).ravel()
    f = 1.0 / np.tan(np.radians(45.0))  # 90 degrees vertical field of view
    P = np.array([[f * H / W, 0, 0, 0], [0, f, 0, 0], [0, 0, -1, -1], [0, 0, -1, 0]], float)
    px = triangle_pixels([(0, 18)], indices, positions, P, (W, H))
    # at 5 m a 2 m square spans 2/5 of the half-height: 20 x 20 px of the 100 px screen
    assert px[:2].sum() == pytest.approx(20 * 20, rel=1e-5)
    assert px[2:].sum() == 0.0


def test_a_bigger_layer_is_refreshed_in_more_parts(ctx):
    layer = StaticLayer(ctx, parts=16)
    assert layer.parts_for((640, 360)) == layer.parts_for((320, 180)) == 16
    assert layer.parts_for((1280, 720)) == 64 and layer.parts_for((1920, 1080)) == 144
    assert layer.parts_for((3840, 2160)) == 256  # at most 16x


def test_a_kept_layer_is_within_one_step_of_a_frame_drawn_afresh(ctx, airport):
    """The tolerance's promise: light drifting by up to LIGHT_TOLERANCE (every colour and
    the sun's direction at once) changes no pixel by more than 1/255."""
    ambient, li = _inputs(airport, "07:10")
    cam = airport.camera("tower_cab")
    r = Renderer(ctx, airport, ambient)
    fresh = Renderer(ctx, airport, ambient, static_layer=False)
    ta, tb = OffscreenTarget(ctx, SIZE), OffscreenTarget(ctx, SIZE)
    d = 0.9 * LIGHT_TOLERANCE
    sun = np.asarray(li.sun_dir) + [0.5 * d, -0.5 * d, 0.0]
    drift = dataclasses.replace(
        li,
        sun_dir=sun / np.linalg.norm(sun),
        ipd=li.ipd + d,
        ips=li.ips + d,
        fog_colour=li.fog_colour + d,
        zenith=li.zenith + d,
        horizon=li.horizon + d,
    )
    try:
        for _ in range(2):
            r.render(ta.fbo, cam, (0, 0, *SIZE), li)
        r.render(ta.fbo, cam, (0, 0, *SIZE), drift)
        assert r.stats.layer == "refresh"  # shows the first buffer, drawn at li
        fresh.render(tb.fbo, cam, (0, 0, *SIZE), drift)
        diff = np.abs(_read(ta) - _read(tb))
        assert diff.max() <= 1, diff.max()
    finally:
        for o in (r, fresh, ta, tb):
            o.release()


def test_a_view_that_changes_every_frame_never_draws_the_layer(ctx, airport):
    ambient, li = _inputs(airport, "12:00")
    cam = airport.camera("tower_cab")
    r = Renderer(ctx, airport, ambient)
    t = OffscreenTarget(ctx, SIZE)
    try:
        for k in range(6):  # a camera being panned
            turned = dataclasses.replace(cam, target=np.asarray(cam.target) + [0.0, 0.0, k])
            r.render(t.fbo, turned, (0, 0, *SIZE), li)
        assert r.static_layer.counts == {
            "drawn": 0,
            "relit": 0,
            "refresh": 0,
            "copied": 0,
            "direct": 6,
        }
        assert r.static_layer.fbo is None  # not even made
    finally:
        r.release()
        t.release()


def test_only_framebuffers_that_take_the_copy_use_the_layer(ctx, airport):
    ambient, li = _inputs(airport, "12:00")
    cam = airport.camera("tower_cab")
    r = Renderer(ctx, airport, ambient)
    plain = OffscreenTarget(ctx, SIZE)
    no_depth = ctx.framebuffer([ctx.texture(SIZE, 4)])
    multisampled = ctx.framebuffer(
        [ctx.renderbuffer(SIZE, 4, samples=4)], ctx.depth_renderbuffer(SIZE, samples=4)
    )
    try:
        assert can_copy_into(plain.fbo)
        assert not can_copy_into(no_depth)
        assert not can_copy_into(multisampled)
        assert not can_copy_into(ctx.detect_framebuffer())  # a window's, a host's
        for _ in range(3):
            r.render(multisampled, cam, (0, 0, *SIZE), li)
            assert r.stats.layer == ""
        # the scaled render (adapt, or a window without depth) goes through its own
        # texture, which takes the copy
        scaled = ScaledRender(ctx)
        for _ in range(3):
            scaled.render(r, no_depth, (0, 0, *SIZE), cam, li, 0.0, 0.5, 0)
        assert r.stats.layer == "copied"
        scaled.release()
        r.set_static_layer(False)
        r.render(plain.fbo, cam, (0, 0, *SIZE), li)
        assert r.stats.layer == "" and r.static_layer is None
    finally:
        for o in (r, plain, no_depth, multisampled):
            o.release()


@pytest.mark.parametrize("flag", [[], ["--no-static-layer"]])
def test_the_run_report_counts_the_layers_frames(tmp_path, capsys, flag):
    report = tmp_path / "r.json"
    argv = ["run", "--source", "none", "--offscreen", "--size", "160x90", "--frames", "12"]
    assert main([*argv, "--no-pace", "--report", str(report), *flag]) == 0
    out = capsys.readouterr().out
    counts = json.loads(report.read_text())["static_layer"]
    if flag:
        assert counts is None and "static layer" not in out
    else:
        # a still tower view at the clock's rate of 1: drawn once, then copied
        assert sum(counts.values()) >= 12 and counts["drawn"] >= 1
        assert counts["copied"] >= 12 - 2 * counts["drawn"]
        assert f"static layer copied {counts['copied']}" in out
