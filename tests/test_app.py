"""The standalone loop and ``simplugin run``: strict stops, adapt lowers the scale, reports,
pacing, the host status, settings files and bad arguments."""

from __future__ import annotations

import csv
import json
import time

import numpy as np
import pytest

from simplugin.cli import main
from simplugin.errors import ConfigError, FrameBudgetExceeded
from simplugin.frameloop import FrameLoop, LoopOptions
from simplugin.render.renderer import Renderer
from simplugin.settings import Settings
from simplugin.simulation import Simulation

pytestmark = pytest.mark.gl

REQUIRED = (
    "target_fps budget_ms frames overruns overrun_ratio longest_streak p50_ms p95_ms p99_ms "
    "max_ms fps_mean one_percent_low_fps timing_source render_scale per_second"
).split()


def offscreen(**kw) -> Settings:
    base = {"scene.path": "test", "display.mode": "offscreen", "display.size": (64, 36)}
    base.update(kw)
    return Settings().override(base)


class PixelCostRenderer:
    """Stands in for the renderer: draws nothing, costs time in proportion to the pixels of
    its viewport (a pixel-bound scene with a known cost), so the adapt policy's effect on the
    loop can be checked without depending on how fast this machine rasterises."""

    def __init__(self, ctx, scene, ambient, *, full_ms=16.0, fixed_ms=1.0, full_px=64 * 36):
        self.full_ms, self.fixed_ms, self.full_px = full_ms, fixed_ms, full_px
        self.viewports = []
        self.triangles_in_scene = 0

    def set_ambient(self, table):
        pass

    def render(self, fbo, camera, viewport, inputs, sim_time_s=0.0, **kw):
        self.viewports.append(tuple(viewport))
        cost = self.fixed_ms + self.full_ms * viewport[2] * viewport[3] / self.full_px
        end = time.perf_counter() + cost / 1000.0
        while time.perf_counter() < end:
            pass

    def release(self):
        pass


def test_adapt_lowers_the_render_scale_until_the_budget_holds(tmp_path):
    s = offscreen(
        **{"budget.policy": "adapt", "budget.min_scale": 0.3, "report.csv": str(tmp_path / "f.csv")}
    )
    loop = FrameLoop(
        s, LoopOptions(frames=250), renderer_factory=PixelCostRenderer, say=lambda m: None
    )
    rep = loop.run()
    assert rep["render_scale"]["min"] < 0.8
    assert rep["render_scale"]["max"] == 1.0
    vps = loop.renderer.viewports
    assert vps[0] == (0, 0, 64, 36)  # full size first
    assert vps[-1][2] < 64 * 0.8  # then into a smaller viewport, upscaled
    rows = list(csv.DictReader((tmp_path / "f.csv").open()))
    settled = np.array([float(r["frame_ms"]) for r in rows[100:]])
    # the scale chosen makes the known cost fit (p95 itself is at the mercy of whatever
    # else runs on a 2-core CI machine, so it is checked on the cost model and the median)
    final = loop.monitor.scale
    r = loop.renderer
    assert r.fixed_ms + r.full_ms * final * final <= 0.9 * 10.0
    # Settled frames cost, by the renderer's known cost model, under the budget. (The
    # measured frame_ms adds whatever else runs on the machine: under three busy loops
    # beside the suite its median was 9.75 ms, so it is printed, not asserted; issue 17.)
    modelled = [r.fixed_ms + r.full_ms * vp[2] * vp[3] / r.full_px for vp in r.viewports[100:]]
    assert np.median(modelled) <= 0.9 * 10.0, "adapt did not bring the frames under the budget"
    print(f"settled frames: median {np.median(settled):.2f} ms measured")
    early = np.array([float(r["frame_ms"]) for r in rows[3:8]])
    assert early.min() > 10.0  # the full-size frames really were over budget


class StillViewRenderer(PixelCostRenderer):
    """A still view's frames: 4 ms, every tenth 12 ms (a refresh part), at any scale, each
    saying in its stats whether it showed the static layer (DrawStats.view_kind)."""

    def __init__(self, *a, still=True, **kw):
        super().__init__(*a, **kw)
        self.stats = type("Stats", (), {"view_kind": "still" if still else "", "one_off": False})()

    def render(self, fbo, camera, viewport, inputs, sim_time_s=0.0, **kw):
        self.viewports.append(tuple(viewport))
        end = time.perf_counter() + (12.0 if len(self.viewports) % 10 == 0 else 4.0) / 1000.0
        while time.perf_counter() < end:
            pass


@pytest.mark.parametrize("still", [True, False])
def test_adapt_holds_a_still_views_scale_through_its_slow_frames(still):
    # the frame loop hands the renderer's DrawStats.view_kind to the monitor (mark_view): a
    # still view's two slow frames in a window do not step the scale down, a moving one's do
    s = offscreen(**{"budget.policy": "adapt", "budget.min_scale": 0.5})

    def factory(*a, **kw):
        return StillViewRenderer(*a, still=still, **kw)

    loop = FrameLoop(s, LoopOptions(frames=150), renderer_factory=factory, say=lambda m: None)
    rep = loop.run()
    assert (rep["render_scale"]["min"] == 1.0) == still, rep["render_scale"]


def test_strict_stops_the_loop_and_still_writes_the_report(tmp_path):
    s = offscreen(
        **{
            "budget.policy": "strict",
            "budget.strict_consecutive": 4,
            "report.json": str(tmp_path / "r.json"),
        }
    )
    loop = FrameLoop(
        s, LoopOptions(frames=100), renderer_factory=PixelCostRenderer, say=lambda m: None
    )
    with pytest.raises(FrameBudgetExceeded, match=r"frame budget 10\.0 ms"):
        loop.run()
    rep = json.loads((tmp_path / "r.json").read_text())
    assert rep["frames"] == 4 and rep["longest_streak"] == 4
    assert rep["stopped_by"].startswith("FrameBudgetExceeded")


def test_pacing_holds_the_target_rate_when_frames_are_cheap():
    s = offscreen(**{"budget.fps": 50.0})
    rep = FrameLoop(s, LoopOptions(frames=40), say=lambda m: None).run()
    assert rep["target_fps"] == 50.0 and rep["budget_ms"] == 20.0
    # Paced: never faster than the target (free-running would be far above it here). The
    # first measured frame may start up to one period late (more and the pacer starts over),
    # so 39 intervals span at least 38 periods: under three busy loops 51.05 fps was seen.
    assert rep["fps_mean"] <= 50.0 * 40 / 38
    assert rep["pacing"]["paced"] is True
    free = FrameLoop(
        offscreen(**{"budget.fps": 50.0, "budget.pace": False}),
        LoopOptions(frames=40),
        say=lambda m: None,
    ).run()
    # Unpaced, the loop runs without the pacer. (It was also asserted to run faster than
    # the paced one: true on an idle machine, not beside three busy loops, where it ran at
    # 23 fps; the pacer's deadlines are tested exactly with a fake clock in test_budget.py.)
    assert free["pacing"]["paced"] is False and free["pacing"]["late_resets"] == 0


def test_report_is_complete_and_names_the_timing_source(tmp_path):
    s = offscreen(
        **{
            "report.json": str(tmp_path / "r.json"),
            "report.csv": str(tmp_path / "f.csv"),
            "report.plot": str(tmp_path / "p.png"),
        }
    )
    FrameLoop(s, LoopOptions(frames=30), say=lambda m: None).run()
    rep = json.loads((tmp_path / "r.json").read_text())
    for key in REQUIRED:
        assert key in rep and rep[key] is not None, key
    assert rep["frames"] == 27 and rep["frames_total"] == 30 and rep["mode"] == "offscreen"
    # offscreen the default is two frames in flight (simplugin.render.glsync); on a software
    # rasteriser the timer queries are then not issued (tests/test_frames_in_flight.py)
    assert rep["frames_in_flight"] == 2
    assert "the previous frame's fence" in rep["timing_source"]
    if rep["software_renderer"]:
        assert "no GL timer queries" in rep["timing_source"]
    assert rep["scene"]["source"] == "<built-in test scene>"
    assert rep["clock"]["state"] == "free" and rep["source"]["url"] == "none"
    assert len(list(csv.DictReader((tmp_path / "f.csv").open()))) == 30
    assert (tmp_path / "p.png").stat().st_size > 10_000


def test_status_goes_to_the_host_from_the_monitor():
    class Recorder:
        url, state = "recorder", "ok"

        def __init__(self):
            self.sent = []

        def poll(self):
            return []

        def send_status(self, status):
            self.sent.append(status)

        def close(self):
            pass

    src = Recorder()
    s = offscreen(**{"source.status_rate_hz": 20.0})
    FrameLoop(s, LoopOptions(frames=30), source=src, say=lambda m: None).run()
    assert len(src.sent) >= 3
    last = src.sent[-1]
    assert last.frame > 0 and last.fps > 0 and last.render_scale == 1.0
    assert [st.frame for st in src.sent] == sorted(st.frame for st in src.sent)


def test_simulation_applies_host_updates_without_blocking():
    from bus_adapters.updates import RateUpdate, TimeUpdate, WeatherUpdate
    from simplugin.scene.testscene import build_test_scene

    class Queue:
        url, state = "q", "ok"

        def __init__(self, batches):
            self.batches = list(batches)

        def poll(self):
            return self.batches.pop(0) if self.batches else []

    src = Queue(
        [
            [TimeUpdate(19 * 3600.0 + 30 * 60.0)],
            [RateUpdate(60.0), WeatherUpdate(condition="rain", intensity=0.5)],
            [],
        ]
    )
    scene = build_test_scene()
    sim = Simulation(Settings(), scene.airport, src, wall=0.0)
    t1 = sim.step(1.0)
    assert t1.reading.state == "locked" and t1.reading.utc.hour == 19 and t1.updates == 1
    t2 = sim.step(2.0)
    assert t2.weather.condition == "rain" and t2.reading.rate == 60.0
    t3 = sim.step(3.0)
    assert (t3.reading.utc - t2.reading.utc).total_seconds() == pytest.approx(60.0, abs=0.5)
    assert t3.updates == 0


# ------------------------------------------------------------------ the command line


class SlowRenderer(Renderer):
    """The real renderer plus a known 15 ms of work per frame: a frame over the 10 ms
    budget on any machine, a GPU included (issue 17: the test relied on this machine
    being too slow)."""

    def render(self, *args, **kw):
        out = super().render(*args, **kw)
        end = time.perf_counter() + 0.015
        while time.perf_counter() < end:
            pass
        return out


def test_run_strict_exits_nonzero_naming_the_budget(tmp_path, capsys, monkeypatch):
    """The strict policy from the command line stops at once and names the budget."""
    monkeypatch.setattr(FrameLoop, "default_renderer_factory", SlowRenderer)
    report = tmp_path / "strict.json"
    rc = main(
        ["run", "--source", "none", "--offscreen", "--size", "320x180",
         "--budget-policy", "strict", "--frames", "200", "--report", str(report)]
    )  # fmt: skip
    err = capsys.readouterr().err
    assert rc != 0
    assert "frame budget 10.0 ms (100 fps) exceeded" in err and len(err.strip().splitlines()) == 1
    rep = json.loads(report.read_text())
    assert rep["frames"] == 5 and rep["overruns"] == 5  # stopped at once, not after 200 frames
    assert rep["scene"]["triangles"] > 50_000  # the airport, not a toy


def test_run_adapt_reports_the_scale_it_used(tmp_path, capsys, monkeypatch):
    # Every frame costs over 15 ms on any machine, so the policy must lower the scale to
    # its floor; that a lower scale buys time is tested with injected pixel costs above.
    monkeypatch.setattr(FrameLoop, "default_renderer_factory", SlowRenderer)
    report = tmp_path / "adapt.json"
    rc = main(
        ["run", "--source", "none", "--offscreen", "--scene", "test", "--size", "320x180",
         "--budget-policy", "adapt", "--min-scale", "0.25", "--frames", "150",
         "--report", str(report), "--frame-log", str(tmp_path / "f.csv")]
    )  # fmt: skip
    out = capsys.readouterr().out
    assert rc == 0
    rep = json.loads(report.read_text())
    sc = rep["render_scale"]
    assert f"render scale min {sc['min']:.2f} mean {sc['mean']:.2f} (adapt)" in out
    assert sc["min"] == pytest.approx(0.25) and sc["mean"] < 1.0
    rows = list(csv.DictReader((tmp_path / "f.csv").open()))
    scales = [float(r["scale"]) for r in rows]
    assert scales[0] == 1.0 and scales[-1] == pytest.approx(0.25)
    assert all(b <= a + 1e-9 for a, b in zip(scales, scales[1:], strict=False))  # only down


def test_run_with_a_settings_file_and_flag_override(tmp_path, capsys):
    cfg = tmp_path / "rig.toml"
    cfg.write_text(
        '[scene]\npath = "test"\n[display]\nmode = "offscreen"\nsize = "48x32"\n'
        '[budget]\nfps = 200\npolicy = "adapt"\n'
    )
    report = tmp_path / "r.json"
    rc = main(
        ["run", "--config", str(cfg), "--fps", "50", "--frames", "12", "--report", str(report)]
    )
    assert rc == 0
    rep = json.loads(report.read_text())
    assert rep["target_fps"] == 50.0 and rep["policy"]["name"] == "adapt"  # flag over file
    assert rep["size"] == [48, 32]
    cfg.write_text("[budget]\npolicy = 'sometimes'\n")
    rc = main(["run", "--config", str(cfg), "--frames", "1"])
    err = capsys.readouterr().err
    assert rc == 2 and "[budget] policy = 'sometimes'" in err and str(cfg) in err


@pytest.mark.parametrize(
    "argv, text",
    [
        (["--size", "big"], "invalid size"),
        (["--fps", "0"], "invalid fps"),
        (["--budget-policy", "fast"], "invalid choice"),
        (["--frames", "-3"], "invalid count"),
        (["--window", "--offscreen"], "not allowed with"),
        (["--min-scale", "2"], "invalid scale"),
    ],
)
def test_bad_run_arguments_exit_2_with_one_line(argv, text, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["run", *argv])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and text in err, err


def test_unknown_camera_is_a_config_error():
    with pytest.raises(ConfigError, match="camera"):
        FrameLoop(
            offscreen(**{"scene.camera": "nope"}), LoopOptions(frames=1), say=lambda m: None
        ).run()


def test_settings_reach_the_can_source_and_the_status_reaches_the_host():
    """[source] url, node_id and ids go to the CAN profile; the loop's budget status
    (CAN 210/211) arrives at an emulated host on the same virtual bus."""
    import os
    from datetime import datetime, timezone

    from bus_adapters.emulator import HostEmulator
    from simplugin.simulation import open_time_source

    url = f"can://virtual/test-app-status-{os.getpid()}"
    s = offscreen(**{"source.url": url, "source.node_id": 7, "source.status_rate_hz": 10.0})
    src = open_time_source(s.override({"source.ids": {"frame_counter": 1210}}))
    try:
        assert src.profile.node_id == 7 and src.profile.id_of("frame_counter") == 1210
    finally:
        src.close()
    emu = HostEmulator(url, speed=60.0, start=datetime(2024, 5, 1, 17, 0, tzinfo=timezone.utc))
    emu.start()
    try:
        rep = FrameLoop(s, LoopOptions(frames=60), say=lambda m: None).run()
        deadline = time.perf_counter() + 3.0
        while time.perf_counter() < deadline and "render_scale" not in emu.last_status:
            time.sleep(0.05)
    finally:
        emu.close()
    assert rep["clock"]["state"] == "locked"  # the host's clock was applied
    assert rep["source"]["counters"]["status_sent"] >= 1
    assert emu.statuses >= 1
    assert emu.last_status.get("render_scale") == pytest.approx(1.0)
    assert emu.last_status.get("frame", 0) > 0
