"""The standalone loop (``simplugin run`` and ``simplugin demo``): a window or offscreen output,
the renderer, the monitor, the pacer.

One frame, on the render thread (the only thread that touches GL)::

    pacer.wait()                      sleep to the deadline, spin the last 200 µs
    monitor.begin_frame()
    window events                     (keys and mouse: queued by glfw callbacks)
    simulation.step(wall)             source.poll() (never blocks) -> clock -> weather -> inputs
    scaled.render(...)                Renderer.render into the output, or at monitor.scale
                                      into an offscreen texture that is then upscaled
    hud.draw(...)                     text rasterised on a worker thread, uploaded here
    monitor.mark_sync()
    swap / ctx.finish()               the GPU wait is inside the frame's time
    monitor.end_frame()               statistics, policy (adapt: next scale; strict: raise)
    status to the host                every 1 / status_rate_hz seconds, non-blocking

Screenshots and offscreen frames are read back on the render thread after ``end_frame``
and written to disk by a writer thread, so no file I/O happens in the loop.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path
from typing import Any

import moderngl

from bus_adapters.updates import HostStatus

from . import loopreport
from .budget import (
    GpuTimer,
    Pacer,
    loop_process,
    make_gpu_timer,
    make_monitor,
    timing_source_text,
)
from .errors import ConfigError
from .eyepoint import Channel
from .hud import Hud
from .outputs import write_text
from .render.context import create_context
from .render.detail import detail_at
from .render.glsync import frame_fences
from .render.offscreen import ImageWriter, OffscreenTarget, ScaledRender, read_rgb
from .render.renderer import Renderer
from .scene import load_scene_named
from .scene.orbit import OrbitCamera
from .settings import Settings
from .signals import check_stop
from .simulation import PAPER_TIMES, LocalControl, Simulation, Tick, open_time_source
from .timeofday import sim_seconds
from .window import KEY_ACTIONS, GlfwWindow, OffscreenWindow

log = logging.getLogger(__name__)

# CPython's thread switch interval while the loop runs (FrameLoop.run)
LOOP_SWITCH_INTERVAL_S = 0.001


@dataclass
class LoopOptions:
    frames: int | None = None  # stop after this many frames (None: until closed)
    hud: bool = False
    capture_frames: tuple[int, ...] = ()  # frame indices saved as PNG (offscreen)
    capture_times_s: tuple[float, ...] = ()  # or seconds after the start (same pattern)
    capture_pattern: str = "frame_{frame:05d}.png"
    screenshot_dir: str = "."
    stop_after_s: float | None = None  # wall-clock limit (None: none)
    demo_keys: bool = False
    extra_report: dict = field(default_factory=dict)
    # save the first frame whose simulated UTC time of day reaches this (seconds of day),
    # to capture_at_path: every channel of a rig saves the same simulated instant
    capture_at_s: float | None = None
    capture_at_path: str | None = None
    # per-frame CSV: frame, wall (time.time(), shared by processes), simulated UTC, rate
    sync_log: str | None = None


@dataclass
class _Schedule:
    """When the loop next sends status, refreshes the HUD and captures a timed frame."""

    t_start: float
    status_every: float | None
    next_status: float
    pending_times: tuple[float, ...]
    next_hud: float = 0.0

    @property
    def next_capture_s(self) -> float | None:
        return self.pending_times[0] if self.pending_times else None

    def capture_due(self, wall: float) -> bool:
        due = self.next_capture_s is not None and wall - self.t_start >= self.next_capture_s
        if due:
            self.pending_times = self.pending_times[1:]
        return due


class FrameLoop:
    """The standalone loop: a window (or offscreen), the renderer, the monitor, the pacer.

    ``FrameLoop(settings, options).run()`` returns the budget report (a dict); it writes the
    [report] files at the end, also when the strict policy stops it (and re-raises).
    """

    #: The renderer class used when no ``renderer_factory`` is passed (None: the real
    #: :class:`~simplugin.render.renderer.Renderer`). A seam for command-line tests that
    #: need a known frame cost rather than this machine's speed.
    default_renderer_factory: Callable[..., Any] | None = None

    def __init__(
        self,
        settings: Settings,
        options: LoopOptions | None = None,
        *,
        source: Any = None,
        control_factory: Callable[[FrameLoop], Any] | None = None,
        handle: Any = None,
        scene: Any = None,
        renderer_factory: Callable[..., Any] | None = None,
        say: Callable[[str], None] = print,
    ):
        self.settings = settings
        self._renderer_factory = renderer_factory
        self.options = options or LoopOptions()
        self._say = say
        self._source = source
        self._control_factory = control_factory
        self._handle = handle
        self._scene = scene
        self.report: dict | None = None
        self.window: GlfwWindow | OffscreenWindow | None = None
        self._stop: str | None = None

    # ---- setup

    def _setup(self) -> None:
        s = self.settings
        # the scene and the camera first: a bad file or name fails before any GL is made
        self.scene = self._scene if self._scene is not None else load_scene_named(s.scene.path)
        self.airport = s.airport_for(self.scene.airport)
        self.scene.airport = self.airport
        self.cameras = list(self.scene.cameras)
        try:
            first = self.scene.camera(s.scene.camera)
        except ValueError as exc:
            raise ConfigError(f"[scene] camera: {exc}") from None
        self.camera_index = self.cameras.index(first)
        self.orbit = OrbitCamera(first)
        self._open_context()
        if self._source is None:
            self._source = open_time_source(s)
            self._own_source = True
        else:
            self._own_source = False
        self.sim = Simulation(s, self.airport, self._source)
        self._setup_gl()
        self.writer = ImageWriter()
        self.control = self._control_factory(self) if self._control_factory else LocalControl(self)
        self._dragging = False
        self._cursor: tuple[float, float] | None = None

    def _open_context(self) -> None:
        s = self.settings
        mode = {"auto": "auto", "window": "window", "offscreen": "egl"}[s.display.mode]
        if self._handle is None:
            # a window without a depth buffer for adapt and for the static layer: the frame
            # is drawn into a texture and copied (render/offscreen.py, render/staticlayer.py)
            d = s.display
            depth = s.budget.policy != "adapt" and not d.static_layer
            self._handle = create_context(
                mode, size=d.size, title=d.title, vsync=d.vsync, depth=depth
            )
            self._own_handle = True
        else:
            self._own_handle = False
        h = self._handle
        self.ctx: moderngl.Context = h.ctx
        if h.offscreen:
            why = h.reason or "offscreen requested"
            self._say(f"offscreen: {why} ({s.display.size[0]}x{s.display.size[1]}, EGL)")

    def _setup_gl(self) -> None:
        s = self.settings
        h = self._handle
        make_renderer = self._renderer_factory or self.default_renderer_factory or Renderer
        self.renderer = make_renderer(self.ctx, self.scene, self.sim.composer.ambient)
        getattr(self.renderer, "set_static_layer", lambda on: None)(s.display.static_layer)
        font_px = max(10, min(28, round(s.display.size[1] / 45)))
        self.hud = Hud(self.ctx, font_px=font_px) if self.options.hud else None
        # the output: a window on the display, or an offscreen target (window.py)
        sync, overlap = "swap_buffers()", False
        if h.offscreen or h.window is None:
            fences, sync = frame_fences(self.ctx, s.display.frames_in_flight)
            overlap = fences.in_flight > 1
            self.window = OffscreenWindow(OffscreenTarget(self.ctx, s.display.size), fences)
        else:
            self.window = GlfwWindow(h.window, self.ctx)
        self.scaled = ScaledRender(self.ctx, defer=overlap)  # the upscale a frame later
        self.gpu: GpuTimer | None = make_gpu_timer(self.ctx, overlap)
        source = timing_source_text(self.ctx, sync, self.gpu, overlap)
        self.monitor = make_monitor(s.budget, source)
        self.pacer = Pacer(s.budget.fps) if s.budget.pace else None

    # ---- per frame

    def _output(self) -> tuple[moderngl.Framebuffer, tuple[int, int, int, int]]:
        assert self.window is not None
        return self.window.target()

    def _handle_events(self) -> None:
        assert self.window is not None
        for ev in self.window.poll():
            if ev.kind == "key":
                self._on_key(ev.key)
            elif ev.kind == "drag":
                self._dragging = ev.pressed
            elif ev.kind == "cursor":
                if self._dragging and self._cursor is not None:
                    self.orbit.orbit(ev.x - self._cursor[0], ev.y - self._cursor[1])
                self._cursor = (ev.x, ev.y)
            elif ev.kind == "scroll":
                self.orbit.zoom(ev.y)
        if self.window.should_close():
            self._stop = "window closed"

    def _on_key(self, key: int) -> None:
        action = KEY_ACTIONS.get(key)
        if action == "quit":
            self._stop = "quit key"
        elif action is not None and self.options.demo_keys:
            self._on_action(action)

    def _on_action(self, action: str) -> None:
        c = self.control
        simple: dict[str, Callable[[], None]] = {
            "pause": lambda: c.toggle_pause(),
            "faster": lambda: c.faster(),
            "slower": lambda: c.slower(),
            "weather": lambda: c.cycle_weather(),
            "camera": self.next_camera,
            "reset_view": lambda: self.orbit.reset(),
        }
        if action in simple:
            simple[action]()
        elif action.startswith("time:"):
            c.jump_local(PAPER_TIMES[int(action[5:])])
        elif action == "screenshot":
            self._want_screenshot = True
        elif action == "hud" and self.hud is not None:
            self.hud.visible = not self.hud.visible

    def next_camera(self) -> None:
        self.camera_index = (self.camera_index + 1) % len(self.cameras)
        self.orbit = OrbitCamera(self.cameras[self.camera_index])

    def _detail_text(self) -> str:
        """The adapt policy's detail level for the HUD: ``0 full``, ``3 lod+2 >4px``..."""
        level = int(self.monitor.detail_level)
        return f"{level} {detail_at(level).label()}"

    def hud_lines(self, tick: Tick) -> list[str]:
        return loopreport.hud_lines(self, tick)

    def screenshot(self, path: str | Path | None = None) -> str:
        """Read the output back now and queue it for writing (render thread only)."""
        fbo, vp = self._output()
        img = read_rgb(fbo, vp)
        if path is None:
            stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
            path = (
                Path(self.options.screenshot_dir) / f"simplugin-{stamp}-{self.monitor.frames}.png"
            )
        self.writer.put(path, img)
        self.captures.append(str(path))
        return str(path)

    def _capture(self, target: str | Path) -> None:
        path = self.screenshot(None if target == "auto" else target)
        if target == "auto":
            self._say(f"screenshot: {path}")

    def run(self) -> dict:
        try:
            self._setup()
        except BaseException:
            self._teardown()  # whatever was made before the failure
            raise
        opts = self.options
        rate = self.settings.source.status_rate_hz
        now = time.perf_counter()
        sched = _Schedule(
            t_start=now,
            status_every=1.0 / rate if rate > 0 else None,
            next_status=now,
            pending_times=tuple(sorted(opts.capture_times_s)),
        )
        self._stop = None
        self._want_screenshot = False
        self.captures: list[str] = []
        self._frames = 0
        self._channel = Channel(**dataclasses.asdict(self.settings.channel))
        self._sync_rows: list[tuple] = []
        self._capture_at = opts.capture_at_s
        self.capture_at_frame: dict | None = None
        error: BaseException | None = None
        # The bus reader threads hold the GIL for up to the switch interval (5 ms by default):
        # half a budget. At 1 ms the render thread's worst lateness beside a busy serial reader
        # went 22 -> 2.7 ms, beside a full-speed replay 225 -> 17 ms (bench/bench_poll.py). The
        # objects made so far are frozen out of the collector. Our own loop only (loop_process).
        try:
            with loop_process(LOOP_SWITCH_INTERVAL_S):
                while self._stop is None:
                    if opts.frames is not None and self._frames >= opts.frames:
                        break
                    self._frame(sched)
        except BaseException as exc:
            error = exc
            raise
        finally:
            if opts.sync_log is not None:
                self._write_sync_log(opts.sync_log, self._sync_rows)
            self.report = self._finish(self._frames, error)
        return self.report

    @staticmethod
    def _write_sync_log(path: str, rows: list[tuple]) -> None:
        buf = io.StringIO()
        w = csv.writer(buf)
        w.writerow(("frame", "wall_unix_s", "sim_utc", "rate"))
        w.writerows(rows)
        write_text(path, buf.getvalue(), what="sync log")

    def _capture_at_target(self, tick: Tick, wall_unix: float) -> str | None:
        """``capture_at_path`` on the first locked frame at or after ``capture_at_s``."""
        if self._capture_at is None or tick.reading.state == "free":
            return None
        sod = tick.reading.seconds_of_day
        if not 0.0 <= (sod - self._capture_at) % 86400.0 < 43200.0:
            return None
        self._capture_at = None
        target = self.options.capture_at_path or "auto"
        self.capture_at_frame = {
            "frame": self.monitor.frames,
            "sim_utc": tick.reading.utc.isoformat(),
            "wall": wall_unix,
            "path": None if target == "auto" else str(target),
        }
        return target

    def _capture_target(self, sched: _Schedule, wall: float) -> str | Path | None:
        """Where this frame is saved (a path, "auto" for the screenshot key), or None."""
        opts = self.options
        frame_index = self.monitor.frames
        due = sched.capture_due(wall)
        if frame_index in opts.capture_frames or due:
            return Path(opts.screenshot_dir) / opts.capture_pattern.format(frame=frame_index)
        if self._want_screenshot:
            self._want_screenshot = False
            return "auto"
        return None

    def _frame(self, sched: _Schedule) -> None:
        check_stop()  # a stop signal whose KeyboardInterrupt was lost (simplugin.signals)
        mon = self.monitor
        if self.pacer is not None:
            self.pacer.wait()
        mon.begin_frame()
        self._handle_events()
        wall = time.perf_counter()
        wall_unix = time.time()  # the same instant on the clock processes share
        tick = self.sim.step(wall)
        fbo, vp = self._output()
        if self.hud is not None:
            self.hud.upload()  # before the scene: Hud.upload says why
        if self.gpu is not None:
            self.gpu.begin()
        eye_cam = self.sim.eyepoint.camera(self.orbit.camera())
        self._channel_matrices = self._channel.matrices(eye_cam, vp[2] / max(vp[3], 1))
        self._channel_camera = self._channel.camera(eye_cam)
        capture = self._capture_target(sched, wall) or self._capture_at_target(tick, wall_unix)
        self.scaled.render(
            self.renderer, fbo, vp, self._channel_camera, tick.inputs,
            sim_seconds(tick.reading.utc),
            scale=mon.scale,
            detail_level=mon.detail_level,
            defer=None if capture is None else False,  # a capture shows its own frame
            **self._channel_matrices,
        )  # fmt: skip
        if self.hud is not None:
            if wall >= sched.next_hud:
                self.hud.set_lines(self.hud_lines(tick))
                sched.next_hud = wall + 0.25
            self.hud.draw(fbo, vp)
        gpu_ms = self.gpu.end() if self.gpu is not None else math.nan
        if self.options.sync_log is not None:
            self._sync_rows.append(
                (mon.frames, wall_unix, tick.reading.utc.isoformat(), tick.reading.rate)
            )
        mon.mark_sync()
        window = self.window
        assert window is not None
        if capture is not None and not window.capture_after_present:
            # a window's back buffer is undefined after the swap: read it now
            # (this frame's time includes the read-back)
            self._capture(capture)
        window.present()  # swap, or wait for the frame (offscreen)
        stats = getattr(self.renderer, "stats", None)
        if getattr(stats, "one_off", False):
            mon.mark_one_off(getattr(getattr(window, "fences", None), "in_flight", 1))
        mon.mark_view(getattr(stats, "view_kind", ""))
        mon.end_frame(gpu_query_ms=gpu_ms)
        self._frames += 1
        # after the frame's measured span: offscreen captures, status, limits
        if capture is not None and window.capture_after_present:
            self._capture(capture)
        if sched.status_every is not None and wall >= sched.next_status:
            sched.next_status = wall + sched.status_every
            self._send_status()
        stop_after = self.options.stop_after_s
        if stop_after is not None and wall - sched.t_start >= stop_after:
            self._stop = f"time limit {stop_after:g} s"

    def _send_status(self) -> None:
        w = self.monitor.window_stats()
        p99 = w.p99_ms if w.frames else 0.0
        wx = self.sim.weather_track.now(time.perf_counter())
        try:
            self._source.send_status(
                HostStatus(
                    frame=self.monitor.frames,
                    fps=float(w.fps),
                    p99_ms=float(p99),
                    overruns_last_s=int(w.overruns),
                    render_scale=float(self.monitor.scale),
                    detail_level=int(self.monitor.detail_level),
                    mode=1,
                    weather=wx.weather.condition,
                    visibility_m=wx.weather.visibility_m,
                    weather_source=wx.source,
                    weather_age_s=wx.age_s,
                )
            )
        except Exception:  # noqa: BLE001 - the back channel never stops the loop
            log.warning("status to the host failed", exc_info=True)

    def _finish(self, frames: int, error: BaseException | None) -> dict:
        extra = dict(self.options.extra_report)
        extra.update(loopreport.report_extra(self, frames, error))
        report = self.monitor.report(**extra)
        r = self.settings.report
        try:
            if r.json:
                self.monitor.write_report(r.json, **extra)
            if r.csv:
                self.monitor.write_frame_log(r.csv)
            if r.plot:
                self.monitor.write_plot(r.plot, title=loopreport.plot_title(self))
        finally:
            self._teardown()
        return report

    def _teardown(self) -> None:
        """Release what exists (also after a setup that failed half-way)."""

        def attr(name: str) -> Any:
            return getattr(self, name, None)

        if attr("writer") is not None:
            self.writer.close()
        hud = attr("hud")
        if hud is not None:
            hud.close()
        if attr("_own_source") and self._source is not None:
            try:
                self._source.close()
            except Exception:  # noqa: BLE001
                log.warning("closing the time source failed", exc_info=True)
        for name in ("gpu", "scaled", "window", "renderer"):
            obj = attr(name)
            if obj is not None:
                obj.release()
        if attr("_own_handle") and self._handle is not None:
            self._handle.release()
