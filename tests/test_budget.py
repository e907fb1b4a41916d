"""The frame-budget monitor on synthetic frame times: statistics, stalls, policies, pacing, reports."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from simplugin.budget import (
    LOG_COLUMNS,
    AdaptPolicy,
    FrameMonitor,
    Pacer,
    StrictPolicy,
    make_policy,
)
from simplugin.errors import FrameBudgetExceeded


def nearest_rank(x, q):
    return float(np.percentile(np.asarray(x), 100 * q, method="inverted_cdf"))


# ------------------------------------------------------------------ statistics


def test_whole_run_stats_match_numpy_on_synthetic_times():
    rng = np.random.default_rng(7)
    frames = rng.gamma(4.0, 1.6, 6000)  # mean 6.4 ms, a tail over 10 ms
    intervals = np.maximum(frames, 10.0) + rng.uniform(0.0, 0.05, frames.size)
    mon = FrameMonitor(100, warmup_frames=0)
    for f, i in zip(frames, intervals, strict=True):
        mon.record(float(f), interval_ms=float(i))
    s = mon.run_stats()
    assert s.frames == 6000
    for q, got in ((0.50, s.p50_ms), (0.95, s.p95_ms), (0.99, s.p99_ms)):
        assert got == pytest.approx(nearest_rank(frames, q), rel=2e-3)
    assert s.max_ms == pytest.approx(frames.max())
    assert s.mean_ms == pytest.approx(frames.mean())
    over = frames > 10.0
    assert s.overruns == int(over.sum())
    assert s.overrun_ratio == pytest.approx(over.mean())
    # longest run of consecutive overruns, computed independently
    runs = np.diff(np.flatnonzero(np.diff(np.r_[0, over.astype(int), 0])))[::2]
    assert s.longest_streak == int(runs.max())
    # fps from the intervals (the first counted frame has no predecessor)
    assert s.fps == pytest.approx((len(intervals) - 1) / (intervals[1:].sum() / 1000.0))
    assert s.one_percent_low_fps == pytest.approx(
        1000.0 / nearest_rank(intervals[1:], 0.99), rel=2e-3
    )


def test_rolling_window_covers_only_the_last_second():
    mon = FrameMonitor(100, warmup_frames=0)
    for _ in range(300):  # 3 s of 4 ms frames paced at 10 ms
        mon.record(4.0)
    for _ in range(50):  # then 0.5 s of 20 ms frames (unpaced: interval = frame time)
        mon.record(20.0)
    w = mon.window_stats()
    # last second = 50 frames of 20 ms (1.0 s) ... exactly at the edge, and nothing older
    assert 49 <= w.frames <= 51
    assert w.overruns >= 49 and w.longest_streak >= 49
    assert w.p50_ms == pytest.approx(20.0)
    assert w.fps == pytest.approx(50.0, rel=0.03)
    s = mon.run_stats()
    assert s.frames == 350 and s.overruns == 50 and s.longest_streak == 50
    # the window moves on: 1.5 s later with good frames, the stall is gone from it
    for _ in range(150):
        mon.record(4.0)
    w = mon.window_stats()
    assert w.overruns == 0 and w.p99_ms == pytest.approx(4.0)
    assert w.fps == pytest.approx(100.0, rel=0.02)


def test_injected_stalls_are_detected_and_counted():
    rng = np.random.default_rng(3)
    mon = FrameMonitor(100, warmup_frames=0)
    stalls = {100: 35.0, 101: 12.0, 500: 250.0, 900: 10.5, 901: 11.0, 902: 10.01}
    for i in range(1200):
        mon.record(stalls.get(i, float(rng.uniform(3.0, 7.0))))
    s = mon.run_stats()
    assert s.overruns == len(stalls)
    assert s.longest_streak == 3
    assert s.max_ms == 250.0
    per_s = mon.per_second
    assert sum(e["overruns"] for e in per_s) == len(stalls)  # every closed second
    assert [e["frames"] for e in per_s[:3]] == [100, 100, 100]
    log = mon.frame_log()
    over_rows = np.flatnonzero(log[:, LOG_COLUMNS.index("overrun")] > 0)
    assert list(over_rows) == sorted(stalls)


def test_exactly_on_budget_is_not_an_overrun():
    mon = FrameMonitor(100, warmup_frames=0)
    mon.record(10.0)
    mon.record(10.000001)
    assert mon.overruns == 1


def test_warmup_frames_are_logged_but_not_counted():
    mon = FrameMonitor(100, warmup_frames=3)
    for ms in (400.0, 90.0, 30.0, 5.0, 6.0):
        mon.record(ms)
    s = mon.run_stats()
    assert s.frames == 2 and s.overruns == 0 and s.max_ms == 6.0
    assert len(mon.frame_log()) == 5
    rep = mon.report()
    assert rep["warmup_frames"] == 3 and rep["frames_total"] == 5


def test_configurable_target():
    mon = FrameMonitor(60, warmup_frames=0)
    assert mon.budget_ms == pytest.approx(16.6667, rel=1e-4)
    mon.record(15.0)
    mon.record(17.0)
    assert mon.overruns == 1
    with pytest.raises(ValueError, match="target_fps"):
        FrameMonitor(0)


def test_live_begin_end_with_a_fake_clock():
    now = [100.0]
    cpu = [5.0]
    mon = FrameMonitor(100, warmup_frames=0, clock=lambda: now[0], cpu_clock=lambda: cpu[0])
    mon.begin_frame()
    now[0] += 0.006
    cpu[0] += 0.002
    mon.mark_sync()
    now[0] += 0.003
    rec = mon.end_frame()
    assert rec.frame_ms == pytest.approx(9.0)
    assert rec.cpu_ms == pytest.approx(2.0)
    assert rec.sync_ms == pytest.approx(3.0)
    assert math.isnan(rec.interval_ms) and not rec.overrun
    now[0] += 0.002  # paced sleep, outside the frame
    mon.begin_frame()
    now[0] += 0.012
    rec = mon.end_frame()
    assert rec.frame_ms == pytest.approx(12.0)
    assert rec.interval_ms == pytest.approx(14.0)
    assert rec.overrun and mon.overruns == 1


def test_tick_only_host_driving_uses_the_interval():
    now = [0.0]
    mon = FrameMonitor(100, warmup_frames=0, clock=lambda: now[0])
    mon.tick()  # starts the clock only
    for dt in (0.008, 0.009, 0.016, 0.008):
        now[0] += dt
        mon.tick()
    s = mon.run_stats()
    assert s.frames == 4 and s.overruns == 1 and s.max_ms == pytest.approx(16.0)


# ------------------------------------------------------------------ policies


def drive(mon: FrameMonitor, cost, frames: int, rng=None) -> list[float]:
    """Feed frames whose time depends on the monitor's current scale; returns the scales."""
    scales = []
    for _ in range(frames):
        noise = 1.0 + (rng.normal(0, 0.03) if rng is not None else 0.0)
        mon.record(cost(mon.scale) * noise)
        scales.append(mon.scale)
    return scales


def test_adapt_lowers_the_scale_under_load_and_restores_it_when_the_load_goes():
    rng = np.random.default_rng(11)
    policy = AdaptPolicy(min_scale=0.3)
    mon = FrameMonitor(100, policy, warmup_frames=0)
    heavy = lambda s: 2.0 + 14.0 * s * s  # noqa: E731 - 16 ms at full size
    light = lambda s: 1.0 + 5.0 * s * s  # noqa: E731 - 6 ms at full size
    drive(mon, light, 200, rng)
    assert mon.scale == 1.0 and mon.overruns == 0
    first = mon.frames
    scales = drive(mon, heavy, 1500, rng)
    assert min(scales) < 0.8
    # once settled (after 1 s), p95 of the frames is inside the budget
    settled = mon.frame_log()[first + 100 :, LOG_COLUMNS.index("frame_ms")]
    assert nearest_rank(settled, 0.95) <= 10.0
    # and the scale does not oscillate: few changes in the settled part
    changes = np.count_nonzero(np.diff(scales[100:]))
    assert changes <= 6, changes
    scales = drive(mon, light, 800, rng)
    assert scales[-1] == 1.0
    rep = mon.report()
    assert rep["render_scale"]["min"] < 0.8 and rep["render_scale"]["final"] == 1.0
    assert rep["policy"]["name"] == "adapt"


def test_adapt_respects_min_scale():
    # floor_scale = min_scale: no last resort below min_scale (tests/test_adapt_ladder.py)
    mon = FrameMonitor(100, AdaptPolicy(min_scale=0.5, floor_scale=0.5), warmup_frames=0)
    drive(mon, lambda s: 40.0, 600)  # hopeless: scale-independent cost
    assert mon.scale == 0.5
    assert mon.report()["render_scale"]["min"] == 0.5


def test_adapt_holds_inside_the_hysteresis_band():
    # 8 ms at every scale: between low (6.5) and high (9.0): nothing should move
    mon = FrameMonitor(100, AdaptPolicy(min_scale=0.3), warmup_frames=0)
    mon.scale = 0.7
    drive(mon, lambda s: 8.0, 500)
    assert mon.scale == 0.7 and mon.policy.changes == 0


@pytest.mark.parametrize("cost_ms,raises", [(6.6, False), (7.5, False), (6.4, True), (5.0, True)])
def test_adapt_raises_the_scale_only_under_the_low_threshold(cost_ms, raises):
    # The raise threshold is 0.65 of the 10 ms budget: 6.4 ms steps up, 6.6 ms holds
    # (issue 17: moving the threshold to 0.79 passed every other test).
    mon = FrameMonitor(100, AdaptPolicy(min_scale=0.3), warmup_frames=0)
    mon.scale = 0.6
    drive(mon, lambda s: cost_ms, 300)
    if raises:
        assert mon.scale > 0.6 and mon.policy.changes >= 1
    else:
        assert mon.scale == 0.6 and mon.policy.changes == 0


def test_adapt_does_not_oscillate_on_a_cliff():
    # a cost that jumps at 0.9: 6 ms below, 12 ms at or above; the policy must settle below
    mon = FrameMonitor(100, AdaptPolicy(min_scale=0.3), warmup_frames=0)
    scales = drive(mon, lambda s: 12.0 if s >= 0.9 - 1e-9 else 6.0, 3000)
    high = np.asarray(scales) >= 0.9 - 1e-9
    retries = int(np.count_nonzero(high[1:] & ~high[:-1]))
    # 30 s: retries after 2, 4, 8, 16 s of backoff at most, not one per second
    assert retries <= 5, retries
    assert scales[-1] < 0.9
    assert mon.run_stats().overrun_ratio < 0.03


def test_strict_raises_after_n_consecutive_overruns():
    mon = FrameMonitor(100, StrictPolicy(3), warmup_frames=0)
    for ms in (12.0, 12.0, 5.0, 12.0, 12.0):  # streaks of 2: allowed
        mon.record(ms)
    with pytest.raises(FrameBudgetExceeded, match=r"frame budget 10\.0 ms \(100 fps\)") as exc:
        mon.record(13.5)
    assert "3 consecutive" in str(exc.value)
    assert mon.overruns == 5 and mon.longest_streak == 3
    assert mon.frame_log().shape[0] == 6  # the failing frame is in the log


def test_make_policy_by_name():
    assert make_policy("report").name == "report"
    assert make_policy("adapt", min_scale=0.4).min_scale == 0.4
    assert make_policy("strict", strict_consecutive=7).consecutive == 7
    with pytest.raises(ValueError, match="report, adapt, strict"):
        make_policy("fast")
    with pytest.raises(ValueError):
        AdaptPolicy(min_scale=0.0)


# ------------------------------------------------------------------ pacing


class FakeTime:
    def __init__(self):
        self.t = 0.0
        self.sleeps = []

    def clock(self):
        self.t += 1e-6  # every read costs a microsecond (the spin terminates)
        return self.t

    def sleep(self, s):
        self.sleeps.append(s)
        self.t += s + 0.0002  # the OS oversleeps a little


def test_pacer_sleeps_to_the_deadline_then_spins():
    ft = FakeTime()
    pacer = Pacer(100, spin_s=0.001, clock=ft.clock, sleep=ft.sleep)
    start = pacer.wait()
    times = []
    for _ in range(50):
        ft.t += 0.004  # 4 ms of work
        times.append(pacer.wait())
    deadlines = start + 0.01 * np.arange(1, 51)
    late = np.asarray(times) - deadlines
    assert np.all(late >= 0) and np.all(late < 5e-5)  # on the deadline, not before
    assert all(s == pytest.approx(0.01 - 0.004 - 0.001, abs=1e-4) for s in ft.sleeps[1:])
    assert pacer.late == 0


def test_pacer_does_not_burst_after_a_stall():
    ft = FakeTime()
    pacer = Pacer(100, clock=ft.clock, sleep=ft.sleep)
    pacer.wait()
    ft.t += 0.050  # a 50 ms stall
    t_after = pacer.wait()
    ft.t += 0.001
    t_next = pacer.wait()
    assert pacer.late == 1
    assert t_next - t_after == pytest.approx(0.01, abs=1e-4)  # one period, not zero


def test_pacer_on_the_real_clock_holds_the_rate():
    pacer = Pacer(200)
    # Measured on the pacer's own return times: the k-th frame after the first returns no
    # earlier than k periods after it. (Timing from a perf_counter() read after the first
    # wait() failed once beside three busy loops: a 4 ms preemption between the two reads.)
    t0 = pacer.wait()
    last = t0
    for _ in range(40):
        last = pacer.wait()
    # Never early: load can only make the sleeper wake late, so this holds on a busy
    # 2-core machine. How late it wakes is a machine figure (bench/bench_budget.py), and
    # the deadlines themselves are checked exactly with the fake clock above.
    assert last - t0 >= 40 / 200 - 1e-9


# ------------------------------------------------------------------ reports

REQUIRED = (
    "target_fps budget_ms frames overruns overrun_ratio longest_streak p50_ms p95_ms p99_ms "
    "max_ms fps_mean one_percent_low_fps timing_source render_scale per_second"
).split()


def test_report_json_csv_and_plot(tmp_path):
    rng = np.random.default_rng(5)
    mon = FrameMonitor(100, "adapt", warmup_frames=2, timing_source="synthetic")
    for i in range(450):
        mon.record(float(rng.uniform(4, 8)) if i % 97 else 30.0)
    rep = mon.write_report(tmp_path / "r.json", scene="synthetic")
    loaded = json.loads((tmp_path / "r.json").read_text())
    assert loaded == rep
    for key in REQUIRED:
        assert key in loaded and loaded[key] is not None, key
    assert loaded["frames"] == 448 and loaded["overruns"] == 4
    assert set(loaded["render_scale"]) >= {"min", "mean"}
    assert len(loaded["per_second"]) == 4 and loaded["scene"] == "synthetic"
    assert loaded["timing_source"] == "synthetic"
    n = mon.write_frame_log(tmp_path / "f.csv")
    rows = list(csv.DictReader((tmp_path / "f.csv").open()))
    assert n == len(rows) == 450
    assert sum(int(r["overrun"]) for r in rows) == 4
    assert sum(int(r["warmup"]) for r in rows) == 2
    assert {r["detail_level"] for r in rows} <= {str(n) for n in range(8)}
    assert all(r["one_off"] == "0" for r in rows)
    mon.write_plot(tmp_path / "p.png")
    from PIL import Image

    with Image.open(tmp_path / "p.png") as im:
        assert im.size[0] >= 800 and im.size[1] >= 500


def test_report_of_an_empty_run_is_valid_json():
    rep = FrameMonitor(100).report()
    json.dumps(rep, allow_nan=False)
    assert rep["frames"] == 0 and rep["budget_held_p95"] is False


def test_adapt_decides_early_when_frames_are_far_over_budget():
    mon = FrameMonitor(100, AdaptPolicy(min_scale=0.25), warmup_frames=0)
    frames = 0
    while mon.scale == 1.0 and frames < 12:
        mon.record(80.0 * mon.scale**2 + 2.0)
        frames += 1
    assert frames == 4  # after 4 frames (328 ms of them), not a whole window of 12
    assert mon.scale <= 0.35  # sqrt(8 / 82) ~ 0.31, quantised down


def test_percentiles_never_exceed_the_extremes():
    mon = FrameMonitor(100, warmup_frames=0)
    for _ in range(50):
        mon.record(2.0)
    mon.record(81.95)  # one stall in 51 frames: the nearest-rank p99 is the stall itself
    s = mon.run_stats()
    assert s.p99_ms == s.max_ms == 81.95  # not the bin centre just above it
    assert s.p50_ms == pytest.approx(2.0, rel=2e-3) and s.p50_ms >= 2.0 - 1e-12


def test_adapt_steps_down_after_min_window_frames_just_over_budget():
    # 9.5 ms frames: over high (9.0 ms) but far from decide_ms (250 ms) in a window; the
    # window's p95 is its slowest frame, so the step is certain after min_window frames
    mon = FrameMonitor(100, AdaptPolicy(min_scale=0.5), warmup_frames=0)
    frames = 0
    while mon.scale == 1.0 and frames < 12:
        mon.record(9.5)
        frames += 1
    assert frames == 4
    # frames under high still wait for a whole window before anything moves up or down
    mon = FrameMonitor(100, AdaptPolicy(min_scale=0.5), warmup_frames=0)
    mon.scale = 0.5
    for _ in range(11):
        mon.record(3.0)
    assert mon.policy.changes == 0


def _still_frames(mon: FrameMonitor, frames: int, slow_ms: float, every: int, still: bool):
    """Frames of 4 ms, one in ``every`` of them ``slow_ms`` (a still view's refresh parts
    and noise), each marked as a still view's (``mark_view``) or not."""
    for i in range(frames):
        if still:
            mon.mark_view("still")
        mon.record(slow_ms if i % every == every - 1 else 4.0)


def test_adapt_judges_a_still_views_window_by_its_median():
    # two slow frames in a window of 20 make its p95 12 ms: a moving view's window steps
    # down; a still view's (its median 4 ms) does not, since a step would draw its static
    # layer anew at the new scale and no step makes the slow frames cheaper
    moving = FrameMonitor(100, AdaptPolicy(min_scale=0.5), warmup_frames=0)
    _still_frames(moving, 200, 12.0, 10, still=False)
    assert moving.scale < 1.0
    still = FrameMonitor(100, AdaptPolicy(min_scale=0.5), warmup_frames=0)
    _still_frames(still, 400, 12.0, 10, still=True)
    assert still.scale == 1.0 and still.policy.changes == 0
    assert still.last_view == "still"
    # a still view whose median is over the budget still steps down
    _still_frames(still, 100, 12.0, 1, still=True)
    assert still.scale < 1.0
    # and one below scale 1 whose median is under the low threshold steps back up, its
    # p95 over it notwithstanding
    up = FrameMonitor(100, AdaptPolicy(min_scale=0.5), warmup_frames=0)
    up.scale = 0.8
    _still_frames(up, 200, 12.0, 10, still=True)
    assert up.scale > 0.8
