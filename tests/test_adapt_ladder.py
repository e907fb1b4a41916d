"""The adapt policy's ladder: render scale first, then the detail levels (LOD bias, objects
dropped by projected size, specular off), walked with the same hysteresis. Frame costs are
injected (FrameMonitor.record), so nothing here depends on this machine's speed."""

from __future__ import annotations

from itertools import pairwise

import numpy as np

from simplugin.budget import LOG_COLUMNS, AdaptPolicy, FrameMonitor
from simplugin.render.detail import DETAIL_LEVELS, detail_at

TOP = len(DETAIL_LEVELS) - 1


def drive(mon, cost, frames, rng=None):
    """``cost(scale, level)`` in ms per frame; returns the (scale, level) of every frame."""
    seen = []
    for _ in range(frames):
        noise = 1.0 + (rng.normal(0, 0.03) if rng is not None else 0.0)
        mon.record(cost(mon.scale, mon.detail_level) * noise)
        seen.append((mon.scale, mon.detail_level))
    return seen


def geometry_bound(scale, level):
    """A frame that is mostly geometry: 11 ms of vertex work at full detail, 1.2 ms less
    per detail level, plus 6 ms of pixels at full scale."""
    return 11.0 - 1.2 * level + 6.0 * scale * scale


def test_geometry_bound_frames_walk_past_the_scale_floor_and_hold_the_budget():
    rng = np.random.default_rng(5)
    mon = FrameMonitor(100, AdaptPolicy(min_scale=0.5), warmup_frames=0)
    seen = drive(mon, geometry_bound, 2000, rng)
    scales = np.array([s for s, _ in seen])
    levels = np.array([lv for _, lv in seen])
    # the scale went to its floor first, and only there did the detail level move
    assert scales.min() == 0.5
    assert np.all(scales[levels > 0] == 0.5)
    assert levels.max() >= 3
    # settled (the last 1,000 frames): the budget is held, without hunting
    settled = mon.frame_log()[-1000:, LOG_COLUMNS.index("frame_ms")]
    assert np.percentile(settled, 95) <= 10.0
    assert np.count_nonzero(np.diff(levels[-1000:])) <= 4
    rep = mon.report()
    assert rep["detail_level"]["max"] == levels.max()
    assert sum(rep["detail_level"]["frames"].values()) == 2000
    assert rep["policy"]["detail_levels"][TOP]["specular"] is False


def test_when_the_load_goes_detail_comes_back_before_the_scale():
    mon = FrameMonitor(100, AdaptPolicy(min_scale=0.5), warmup_frames=0)
    drive(mon, geometry_bound, 1500)
    assert mon.detail_level > 0
    light = lambda s, lv: 2.0 + 2.0 * s * s  # noqa: E731 - 4 ms at full quality
    seen = drive(mon, light, 1500)
    assert seen[-1] == (1.0, 0)
    # on the way up, the scale moves only once the detail is full again
    first_scale_up = next(i for i, (s, _) in enumerate(seen) if s > 0.5)
    assert all(lv == 0 for _, lv in seen[first_scale_up:])
    assert any(lv > 0 for _, lv in seen[:first_scale_up])


def test_a_hopeless_load_ends_at_the_last_level_and_stays():
    # no last resort (floor_scale = min_scale): the last detail level at min_scale
    mon = FrameMonitor(100, AdaptPolicy(min_scale=0.5, floor_scale=0.5), warmup_frames=0)
    drive(mon, lambda s, lv: 40.0, 800)
    assert (mon.scale, mon.detail_level) == (0.5, TOP)
    assert detail_at(mon.detail_level).specular is False
    assert mon.report()["detail_level"]["final"] == TOP
    # with it (the default floor 0.25): the floor scale at the last level
    mon = FrameMonitor(100, AdaptPolicy(min_scale=0.5), warmup_frames=0)
    drive(mon, lambda s, lv: 40.0, 800)
    assert (mon.scale, mon.detail_level) == (0.25, TOP)
    assert mon.report()["render_scale"]["min"] == 0.25


def pixel_bound_at_the_floor(scale, level):
    """Over budget at min_scale even at the last detail level (4 ms + 30 ms x scale^2:
    11.5 ms at 0.5), in budget from about 0.4 down."""
    return 4.0 - 0.2 * level + 30.0 * scale * scale


def test_the_last_resort_lowers_the_scale_only_after_the_last_detail_level():
    rng = np.random.default_rng(7)
    mon = FrameMonitor(100, AdaptPolicy(min_scale=0.5), warmup_frames=0)
    seen = drive(mon, pixel_bound_at_the_floor, 2500, rng)
    scales = np.array([s for s, _ in seen])
    levels = np.array([lv for _, lv in seen])
    assert scales.min() < 0.5
    assert np.all(levels[scales < 0.5] == TOP)  # below min_scale only at the last level
    first_below = int(np.argmax(scales < 0.5))
    assert levels[:first_below].max() == TOP  # every detail level was tried before
    settled = mon.frame_log()[-1000:, LOG_COLUMNS.index("frame_ms")]
    assert np.percentile(settled, 95) <= 10.0
    assert 0.25 <= scales[-1] <= 0.45
    assert mon.policy.describe()["floor_scale"] == 0.25


def test_from_the_last_resort_the_scale_comes_back_before_the_detail():
    mon = FrameMonitor(100, AdaptPolicy(min_scale=0.5), warmup_frames=0)
    drive(mon, pixel_bound_at_the_floor, 2000)
    assert mon.scale < 0.5 and mon.detail_level == TOP
    seen = drive(mon, lambda s, lv: 2.0 + 2.0 * s * s, 3000)
    assert seen[-1] == (1.0, 0)
    first_detail_up = next(i for i, (_, lv) in enumerate(seen) if lv < TOP)
    assert all(s == 0.5 for s, _ in seen[first_detail_up : first_detail_up + 5])
    assert all(s < 0.5 or s == 0.5 for s, _ in seen[:first_detail_up])
    assert any(s < 0.5 for s, _ in seen[:first_detail_up])


def moving_view(scale, level):
    """Like the moving view at 1280x720 (bench frame logs): mostly pixels, the detail levels
    taking little off: 64 ms at full scale, 19 ms at 0.5, 7.3 ms at 0.3 at the last level."""
    return 4.0 - 0.3 * level + 60.0 * scale * scale


def test_frames_far_over_at_min_scale_shed_every_detail_level_at_once():
    mon = FrameMonitor(100, AdaptPolicy(min_scale=0.5), warmup_frames=0)
    seen = drive(mon, moving_view, 600)
    # 1.0, then 0.5 at full detail (19 ms: over 1.5 x budget), then the last level at the
    # scale the median asks for (0.5 x sqrt(8 / 19) = 0.32 -> 0.30): no level between
    assert {lv for _, lv in seen} == {0, TOP}
    assert seen[-1] == (0.3, TOP)
    slow = [i for i, (s, lv) in enumerate(seen) if moving_view(s, lv) > 10.0]
    assert len(slow) <= 8 and max(slow) < 8
    # without a last resort: the last detail level at min_scale
    mon = FrameMonitor(100, AdaptPolicy(min_scale=0.5, floor_scale=0.5), warmup_frames=0)
    assert {lv for _, lv in drive(mon, moving_view, 100)} == {0, TOP}
    assert (mon.scale, mon.detail_level) == (0.5, TOP)


def test_frames_a_little_over_at_min_scale_shed_one_detail_level_at_a_time():
    # 13 ms at 0.5 (under 1.5 x budget), 1 ms less per level: in budget at level 4
    mon = FrameMonitor(100, AdaptPolicy(min_scale=0.5), warmup_frames=0)
    seen = drive(mon, lambda s, lv: 8.0 - 1.0 * lv + 20.0 * s * s, 600)
    entered = [b[1] for a, b in pairwise(seen) if b[1] != a[1]]
    assert entered == [1, 2, 3, 4]
    assert seen[-1] == (0.5, 4)


def test_floor_scale_is_checked():
    import pytest

    with pytest.raises(ValueError, match="floor_scale"):
        AdaptPolicy(min_scale=0.5, floor_scale=0.6)
    with pytest.raises(ValueError, match="floor_scale"):
        AdaptPolicy(min_scale=0.5, floor_scale=0.0)


def test_the_detail_levels_hold_inside_the_hysteresis_band():
    # 8 ms at every level: between low (6.5) and high (9.0): nothing moves
    mon = FrameMonitor(100, AdaptPolicy(min_scale=0.5), warmup_frames=0)
    mon.scale, mon.detail_level = 0.5, 3
    drive(mon, lambda s, lv: 8.0, 600)
    assert (mon.scale, mon.detail_level) == (0.5, 3) and mon.policy.changes == 0


def test_a_cliff_between_two_detail_levels_is_not_retried_every_second():
    # 12 ms at level 2 or better, 6 ms from level 3 on: settle at 3, retry 2 with backoff
    mon = FrameMonitor(100, AdaptPolicy(min_scale=0.5), warmup_frames=0)
    seen = drive(mon, lambda s, lv: 6.0 if lv >= 3 else 12.0, 3000)
    better = np.array([lv < 3 for _, lv in seen])
    retries = int(np.count_nonzero(better[1:] & ~better[:-1]))
    assert retries <= 5, retries
    assert seen[-1][1] >= 3
    assert mon.run_stats().overrun_ratio < 0.05


def test_a_one_off_frame_is_counted_but_does_not_move_the_ladder():
    """The static layer drawn for a new view or scale (FrameMonitor.mark_one_off): the frame is
    in the statistics, its overrun too, but the adapt policy does not judge the level by
    it. Without the flag the same frames make the policy step down."""
    for one_off, should_move in ((True, False), (False, True)):
        mon = FrameMonitor(100, AdaptPolicy(min_scale=0.5), warmup_frames=0)
        for k in range(300):
            slow = k % 10 == 0  # every tenth frame costs 40 ms, the rest 3 ms
            if one_off and slow:
                mon.mark_one_off(1)
            mon.record(40.0 if slow else 3.0)
        moved = mon.scale < 1.0 or mon.detail_level > 0
        assert moved == should_move, (one_off, mon.scale, mon.detail_level)
        rep = mon.report()
        assert rep["overruns"] == 30
        assert rep["one_off_frames"] == (30 if one_off else 0)
        flags = mon.frame_log()[:, LOG_COLUMNS.index("one_off")]
        assert list(np.flatnonzero(flags)) == (list(range(0, 300, 10)) if one_off else [])


def test_one_slow_frame_in_a_window_is_let_pass_and_two_wait_for_the_whole_window():
    """A still view: 3 ms frames with one 30 ms frame (a refresh's heavier part, a
    collection). The window's p95 is its second-slowest frame (20 frames), so one such frame
    does not step down at all (at 1920x1080 one 10 ms frame among 4-5 ms ones sent the
    ladder down, and each step's refresh overran); two in a window do, after the whole
    window, not after 4 frames."""
    for slow, steps_at in ((1, None), (2, 20)):
        mon = FrameMonitor(100, AdaptPolicy(min_scale=0.5), warmup_frames=0)
        mon.scale = 0.5
        costs = [3.0] + [30.0] * slow + [3.0] * 100
        frames = 0
        while not mon.policy.changes and frames < len(costs):
            mon.record(costs[frames])
            frames += 1
        if steps_at is None:  # no step down (after three quiet windows, one up)
            assert mon.detail_level == 0 and mon.scale > 0.5
        else:
            assert frames == steps_at == mon.policy.window
            assert mon.detail_level == 1


def test_a_step_down_that_makes_the_frames_slower_is_undone_and_held_off():
    """A still view at 1920x1080: at scale 1 the frames are the static layer's copy (9.5 ms,
    just over 0.9 x budget); below it they pay the upscale too (14 ms). The step down is
    undone, the ladder holds at scale 1 (over budget) instead of walking down to level 7,
    and it tries again only after the hold, which doubles each time."""
    mon = FrameMonitor(100, AdaptPolicy(min_scale=0.5, cooldown_frames=200), warmup_frames=0)
    seen = []
    for _ in range(3000):
        mon.record(9.5 if mon.scale >= 0.999 else 14.0)
        seen.append((mon.scale, mon.detail_level))
    assert max(level for _, level in seen) == 0  # never down the detail ladder
    below = [k for k, (s, _) in enumerate(seen) if s < 0.999]
    assert below and min(s for s, _ in seen) >= 0.85  # one step, not a walk down
    # the excursions: each begins after a hold twice as long as the one before
    starts = [k for k in below if k - 1 not in below]
    gaps = [b - a for a, b in pairwise(starts)]
    assert len(starts) >= 3 and all(g2 > 1.8 * g1 for g1, g2 in pairwise(gaps)), gaps
    assert sum(1 for s, _ in seen if s >= 0.999) > 0.97 * len(seen)


def test_a_step_down_that_helps_a_little_is_not_undone():
    """A moving view's descent: each detail level takes 10 % off the frame; noise of 15 %
    does not make the policy take a step for one that hurts."""
    rng = np.random.default_rng(3)
    mon = FrameMonitor(100, AdaptPolicy(min_scale=0.5), warmup_frames=0)
    for _ in range(1500):
        cost = 60.0 * mon.scale**2 * 0.9**mon.detail_level
        mon.record(cost * float(rng.uniform(0.85, 1.15)))
        assert not mon.policy._no_help  # no step was taken for one that hurts
    assert mon.detail_level >= 5  # 15 ms at scale 0.5, level 0: at least 5 levels down


def test_a_slow_first_frame_at_the_new_scale_does_not_undo_the_step():
    """The first frame at a new scale makes its render target (a one-off cost, 60 ms here)
    and the frames there are still over budget at first: the new level is judged by its
    median, so the step that helps stays (the frame loop's test under load undid it when
    the new level's p95 was compared)."""
    mon = FrameMonitor(100, AdaptPolicy(min_scale=0.3), warmup_frames=0)
    last = mon.scale
    for _ in range(400):
        first = mon.scale != last
        last = mon.scale
        mon.record(60.0 if first else 6.0 + 30.0 * mon.scale**2)
    assert not mon.policy._no_help and mon.scale < 0.5


def test_the_report_gives_the_frames_after_the_first_quiet_window_as_settled():
    """The descent from full quality is in the whole run's figures and not in "settled":
    those start with the first 20 counted frames in a row at one scale and level, and they
    are exactly the frame log's frames from there on."""
    from simplugin.commands.run import summary_line

    rng = np.random.default_rng(11)
    mon = FrameMonitor(100, AdaptPolicy(min_scale=0.5), warmup_frames=3)
    seen = drive(mon, geometry_bound, 1500, rng)
    rep = mon.report()
    st = rep["settled"]
    log = mon.frame_log()
    counted = log[log[:, LOG_COLUMNS.index("warmup")] == 0]
    state = [
        tuple(r)
        for r in counted[:, [LOG_COLUMNS.index("scale"), LOG_COLUMNS.index("detail_level")]]
    ]
    start = next(i for i in range(len(state)) if len(set(state[i : i + 20])) == 1)
    assert len(set(state[:20])) > 1 and start > 0  # there was a descent to leave out
    assert st["from_frame"] == start + 3  # frame indices count the warm-up frames
    assert st["frames"] == len(seen) - 3 - start
    ms = np.sort(counted[start:, LOG_COLUMNS.index("frame_ms")])
    assert len(ms) == st["frames"]
    exact_p99 = ms[int(np.ceil(0.99 * len(ms))) - 1]
    assert abs(st["p99_ms"] - exact_p99) <= 0.002 * exact_p99  # the histogram's bin width
    assert st["p99_ms"] < rep["p99_ms"]  # the descent's slow frames left out
    assert "settled from frame" in summary_line({**rep, "size": (1280, 720), "mode": "offscreen"})


def test_a_policy_that_never_holds_still_reports_no_settled_frames():
    mon = FrameMonitor(100, AdaptPolicy(min_scale=0.5), warmup_frames=0)
    for _ in range(15):
        mon.record(5.0)
    assert mon.report()["settled"] is None  # fewer than 20 frames
    report_policy = FrameMonitor(100, "report", warmup_frames=0)
    report_policy.record(5.0)
    assert report_policy.report()["settled"] is None


def test_frames_lit_from_the_layer_pass_the_detail_levels_by():
    """A still view under a fast clock (FrameMonitor.mark_view("lit")): its frames are the
    pixels lit from the static layer's G-buffer, which no detail level changes, and each
    level drew the layer anew. Down from min_scale the policy goes straight to a last-resort
    scale, at full detail, and back up from there straight to min_scale; the same frames of
    a drawn view walk the levels one by one, and a last resort is at the last level."""
    cost = lambda s: 1.0 + 40.0 * s * s  # noqa: E731 - 41 ms at full size, 11 ms at 0.5
    for kind in ("lit", ""):
        mon = FrameMonitor(100, AdaptPolicy(min_scale=0.5), warmup_frames=0)
        levels = set()
        for _ in range(600):
            mon.mark_view(kind)
            mon.record(cost(mon.scale))
            levels.add(mon.detail_level)
        assert mon.scale < 0.5
        if kind == "lit":
            assert levels == {0}, levels  # lit at a last resort: full detail
        else:
            assert len(levels) > 2 and mon.detail_level == 7, levels
        # the load goes: back up
        for _ in range(3000):
            mon.mark_view(kind)
            mon.record(2.0)
            levels.add(mon.detail_level)
        assert mon.scale == 1.0 and mon.detail_level == 0
        if kind == "lit":
            assert levels == {0}, levels
    # at a last resort, frames that stop being lit (the view moves) get the last level
    # at the next window, and full detail again once they are lit again
    mon = FrameMonitor(100, AdaptPolicy(min_scale=0.5), warmup_frames=0)
    mon.scale = 0.3
    for kind, level in (("lit", 0), ("", 7), ("lit", 0)):
        for _ in range(30):
            mon.mark_view(kind)
            mon.record(8.0)  # in the band: the scale holds
        assert (mon.scale, mon.detail_level) == (0.3, level), kind
