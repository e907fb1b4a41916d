"""The loops that tie the pieces together: the standalone loop (``simplugin run`` and
``simplugin demo``) and the embedding API (:class:`SimPlugin`).

One frame, on the render thread (the only thread that touches GL)::

    pacer.wait()                      sleep to the deadline, spin the last millisecond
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

import ctypes
import ctypes.util
import logging
import math
import queue
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path
from typing import Any

import moderngl
import numpy as np

from .budget import FrameMonitor, GpuTimer, Pacer, make_policy, software_renderer
from .errors import ContextError
from .settings import Settings
from .state import WEATHERS, Weather, typical_weather

log = logging.getLogger(__name__)

PAPER_TIMES = ("05:00", "06:20", "12:00", "19:30", "22:30")  # the paper's Fig. 4-8
CAN_SCHEMES = ("can", "slcan", "replay")  # sources that take the CAN profile options


# ----------------------------------------------------------------------------- helpers


def load_scene_for(settings: Settings):
    """The scene ``settings.scene.path`` names (None: the committed airport, "test": built-in)."""
    path = settings.scene.path
    if path == "test":
        from .scene.testscene import build_test_scene

        return build_test_scene()
    from .scene import load_scene

    return load_scene(path)


def load_ambient(settings: Settings):
    if not settings.scene.ambient:
        return None
    from .ambient import AmbientTable

    return AmbientTable.load(settings.scene.ambient)


def start_utc(settings: Settings, airport) -> datetime:
    """The clock's start: [clock] date and time, local to the airport."""
    from .frame import to_utc

    day = settings.clock.date
    if day is None:
        from .sun import DEFAULT_DATE

        day = DEFAULT_DATE
    return to_utc(day, settings.start_seconds, airport.timezone)


def open_time_source(settings: Settings):
    """Open ``settings.source.url``, passing the CAN profile settings to CAN sources."""
    from bus_adapters import open_source

    src = settings.source
    scheme = src.url.partition("://")[0] if "://" in src.url else src.url.partition("?")[0]
    options: dict[str, Any] = {}
    if src.status_rate_hz > 0:
        options["status_interval_s"] = 1.0 / src.status_rate_hz
    if scheme in CAN_SCHEMES:
        options["node_id"] = src.node_id
        if src.dbc:
            options["dbc"] = src.dbc
        if src.host_node is not None:
            options["host_node"] = src.host_node
        if src.ids:
            options["ids"] = dict(src.ids)
    return open_source(src.url, **options)


def make_monitor(settings: Settings, timing_source: str) -> FrameMonitor:
    b = settings.budget
    policy = make_policy(b.policy, min_scale=b.min_scale, strict_consecutive=b.strict_consecutive)
    return FrameMonitor(b.fps, policy, warmup_frames=b.warmup_frames, timing_source=timing_source)


def timing_source_text(ctx: moderngl.Context, sync: str, gpu: GpuTimer | None) -> str:
    renderer = str(ctx.info.get("GL_RENDERER", "?"))
    text = f"wall time (perf_counter) begin_frame -> {sync}"
    if gpu is None:
        return text + f"; no GL timer queries ({renderer})"
    if gpu.meaningful:
        return text + f"; GL timer queries ({gpu.lag} frames late) recorded as gpu_query_ms"
    return (
        text + f"; GL timer queries recorded as gpu_query_ms but not meaningful on {renderer} "
        "(a software rasteriser), so the budget uses wall time only"
    )


def sim_seconds(utc: datetime) -> float:
    """Simulation time for the movers: seconds since 2000-01-01 UTC (their paths loop)."""
    return (utc - datetime(2000, 1, 1, tzinfo=utc.tzinfo)).total_seconds()


# ----------------------------------------------------------------------------- simulation


@dataclass
class Tick:
    """What the simulation gives one frame (pure values)."""

    reading: Any  # simplugin.clock.ClockReading
    weather: Weather
    inputs: Any  # simplugin.frame.LightingInputs
    updates: int  # updates drained this frame


class Simulation:
    """Time source -> clock -> weather -> lighting inputs. No GL; ``step`` never blocks.

    ``inject(update)`` applies an update as if the host had sent it (the demo's keys when
    there is no host to ask).
    """

    def __init__(self, settings: Settings, airport, source=None, composer=None, wall=None):
        from .clock import SimClock
        from .frame import FrameComposer

        self.settings = settings
        self.airport = airport
        self.source = source
        self.clock = SimClock(start_utc(settings, airport), rate=settings.clock.rate)
        self.weather = typical_weather(settings.clock.weather)
        self.composer = composer or FrameComposer(
            airport, load_ambient(settings), keyframes=settings.scene.keyframes
        )
        self.updates_total = 0
        self._injected: list[Any] = []
        wall = time.perf_counter() if wall is None else wall
        reading = self.clock.now(wall)  # anchor the start
        # the first inputs: keyframes and the ambient table for the start date are derived
        # here, at setup, not in the first frame
        self.composer.inputs(reading.utc, self.weather, wall)

    def inject(self, update: Any) -> None:
        self._injected.append(update)

    def _apply(self, updates: list[Any], wall: float) -> None:
        from bus_adapters.updates import WeatherUpdate

        for u in updates:
            if isinstance(u, WeatherUpdate):
                self.weather = u.apply_to(self.weather)
            else:
                self.clock.apply(u, wall)

    def step(self, wall: float) -> Tick:
        updates = self.source.poll() if self.source is not None else []
        if self._injected:
            updates = updates + self._injected
            self._injected = []
        if updates:
            self._apply(updates, wall)
            self.updates_total += len(updates)
        reading = self.clock.now(wall)
        inputs = self.composer.inputs(reading.utc, self.weather, wall)
        return Tick(reading, self.weather, inputs, len(updates))

    def local_time(self, utc: datetime) -> datetime:
        from zoneinfo import ZoneInfo

        return utc.astimezone(ZoneInfo(self.airport.timezone))


# ----------------------------------------------------------------------------- GL pieces


class OffscreenOutput:
    """The output framebuffer when there is no window: RGBA8 colour + depth, read back as
    ``(H, W, 3) uint8`` top row first."""

    def __init__(self, ctx: moderngl.Context, size: tuple[int, int]):
        self.ctx = ctx
        self.size = tuple(size)
        self.colour = ctx.renderbuffer(self.size, 4)
        self.depth = ctx.depth_renderbuffer(self.size)
        self.fbo = ctx.framebuffer([self.colour], self.depth)

    def release(self) -> None:
        for o in (self.fbo, self.colour, self.depth):
            o.release()


def read_rgb(fbo: moderngl.Framebuffer, viewport: tuple[int, int, int, int] | None = None):
    """Pixels of ``fbo`` (or a viewport of it) as ``(H, W, 3) uint8``, top row first."""
    vp = viewport or (0, 0, *fbo.size)
    raw = fbo.read(viewport=vp, components=3, alignment=1)
    return np.frombuffer(raw, np.uint8).reshape(vp[3], vp[2], 3)[::-1].copy()


class ScaledRender:
    """Renders at a scale of the output size and upscales (dynamic resolution).

    At scale 1.0 the renderer draws straight into the output. Below, it draws into the
    lower-left ``scale`` part of a texture the size of the output (so no reallocation as the
    scale moves) and :class:`~simplugin.hud.Overlay` stretches that part over the output
    viewport with linear filtering.
    """

    def __init__(self, ctx: moderngl.Context, overlay=None):
        self.ctx = ctx
        self._overlay = overlay
        self._tex: moderngl.Texture | None = None
        self._depth = None
        self._fbo: moderngl.Framebuffer | None = None
        self.last_size = (0, 0)

    def _ensure(self, size: tuple[int, int]) -> None:
        if self._tex is not None and self._tex.size == tuple(size):
            return
        self.release()
        self._tex = self.ctx.texture(tuple(size), 4)
        self._tex.filter = (moderngl.LINEAR, moderngl.LINEAR)
        self._tex.repeat_x = self._tex.repeat_y = False
        self._depth = self.ctx.depth_renderbuffer(tuple(size))
        self._fbo = self.ctx.framebuffer([self._tex], self._depth)

    @property
    def overlay(self):
        if self._overlay is None:
            from .hud import Overlay

            self._overlay = Overlay(self.ctx)
        return self._overlay

    def render(
        self,
        renderer,
        out: moderngl.Framebuffer,
        viewport: tuple[int, int, int, int],
        camera,
        inputs,
        sim_time_s: float,
        scale: float = 1.0,
        **matrices: Any,
    ) -> tuple[int, int]:
        """Draw one frame into ``out`` at ``viewport``; returns the size actually rendered."""
        x, y, w, h = viewport
        if scale >= 0.999:
            renderer.render(out, camera, viewport, inputs, sim_time_s=sim_time_s, **matrices)
            self.last_size = (w, h)
            return self.last_size
        sw, sh = max(1, round(w * scale)), max(1, round(h * scale))
        self._ensure((w, h))
        if matrices.get("projection") is None:
            # the aspect of the scaled viewport differs from the output's by rounding only;
            # keep the output's so the picture does not breathe as the scale moves
            matrices["projection"] = camera.projection_matrix(w / max(h, 1))
        renderer.render(
            self._fbo, camera, (0, 0, sw, sh), inputs, sim_time_s=sim_time_s, **matrices
        )
        uv = (0.5 / w, 0.5 / h, (sw - 0.5) / w, (sh - 0.5) / h)
        self.overlay.draw(out, self._tex, (0, 0, w, h), uv=uv, blend=False, viewport=viewport)
        self.last_size = (sw, sh)
        return self.last_size

    def release(self) -> None:
        for o in (self._fbo, self._tex, self._depth):
            if o is not None:
                o.release()
        self._fbo = self._tex = self._depth = None


class ImageWriter:
    """Writes PNG files on a worker thread (the render loop only hands arrays over)."""

    def __init__(self):
        self._q: queue.Queue = queue.Queue(maxsize=64)
        self.written: list[str] = []
        self.errors = 0
        self.dropped = 0
        self._thread = threading.Thread(target=self._work, name="simplugin-png", daemon=True)
        self._thread.start()

    def put(self, path: str | Path, image: np.ndarray) -> bool:
        try:
            self._q.put_nowait((str(path), image))
            return True
        except queue.Full:
            self.dropped += 1
            log.warning("image writer busy: %s not written", path)
            return False

    def _work(self) -> None:
        from PIL import Image

        while True:
            item = self._q.get()
            if item is None:
                return
            path, image = item
            try:
                Path(path).parent.mkdir(parents=True, exist_ok=True)
                Image.fromarray(image).save(path)
                self.written.append(path)
                log.info("wrote %s", path)
            except OSError as exc:
                self.errors += 1
                log.error("cannot write %s: %s", path, exc)

    def close(self, timeout: float = 30.0) -> None:
        self._q.put(None)
        self._thread.join(timeout)


# ----------------------------------------------------------------------------- cameras


class OrbitCamera:
    """A scene camera the mouse can orbit around its target (yaw, pitch, distance)."""

    def __init__(self, base):
        self.base = base
        self.reset()

    def reset(self) -> None:
        d = np.asarray(self.base.eye, float) - np.asarray(self.base.target, float)
        self.distance = float(np.linalg.norm(d))
        self.yaw = math.atan2(d[0], d[2])
        self.pitch = math.asin(max(-1.0, min(1.0, d[1] / max(self.distance, 1e-9))))

    def orbit(self, dx_px: float, dy_px: float) -> None:
        self.yaw -= dx_px * 0.005
        self.pitch = max(-0.1, min(1.45, self.pitch + dy_px * 0.005))

    def zoom(self, steps: float) -> None:
        self.distance = max(5.0, self.distance * (0.9**steps))

    def camera(self):
        from dataclasses import replace

        t = np.asarray(self.base.target, float)
        cp = math.cos(self.pitch)
        eye = t + self.distance * np.array(
            [cp * math.sin(self.yaw), math.sin(self.pitch), cp * math.cos(self.yaw)]
        )
        return replace(self.base, eye=eye)


# ----------------------------------------------------------------------------- the loop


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
        source=None,
        control_factory: Callable[[FrameLoop], Any] | None = None,
        handle=None,
        scene=None,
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

    # ---- setup

    def _setup(self) -> None:
        from .render.context import create_context
        from .render.renderer import Renderer

        s = self.settings
        # the scene and the camera first: a bad file or name fails before any GL is made
        self.scene = self._scene if self._scene is not None else load_scene_for(s)
        self.airport = s.airport_for(self.scene.airport)
        self.scene.airport = self.airport
        self.cameras = list(self.scene.cameras)
        try:
            first = self.scene.camera(s.scene.camera)
        except ValueError as exc:
            from .errors import ConfigError

            raise ConfigError(f"[scene] camera: {exc}") from None
        self.camera_index = self.cameras.index(first)
        self.orbit = OrbitCamera(first)
        mode = {"auto": "auto", "window": "window", "offscreen": "egl"}[s.display.mode]
        if self._handle is None:
            self._handle = create_context(
                mode, size=s.display.size, title=s.display.title, vsync=s.display.vsync
            )
            self._own_handle = True
        else:
            self._own_handle = False
        h = self._handle
        self.ctx = h.ctx
        if h.offscreen:
            why = h.reason or "offscreen requested"
            self._say(f"offscreen: {why} ({s.display.size[0]}x{s.display.size[1]}, EGL)")
        if self._source is None:
            self._source = open_time_source(s)
            self._own_source = True
        else:
            self._own_source = False
        self.sim = Simulation(s, self.airport, self._source)
        make_renderer = self._renderer_factory or self.default_renderer_factory or Renderer
        self.renderer = make_renderer(self.ctx, self.scene, self.sim.composer.ambient)
        from .hud import Hud, Overlay

        self.overlay = Overlay(self.ctx)
        self.scaled = ScaledRender(self.ctx, self.overlay)
        font_px = max(10, min(28, round(s.display.size[1] / 45)))
        self.hud = (
            Hud(self.ctx, font_px=font_px, overlay=self.overlay) if self.options.hud else None
        )
        if h.offscreen:
            self.output = OffscreenOutput(self.ctx, s.display.size)
        else:
            self.output = None
        try:
            self.gpu = GpuTimer(self.ctx, lag=3)
        except Exception:  # noqa: BLE001 - no timer queries: wall time only
            log.info("GL timer queries unavailable", exc_info=True)
            self.gpu = None
        sync = "ctx.finish()" if h.offscreen else "swap_buffers()"
        self.monitor = make_monitor(s, timing_source_text(self.ctx, sync, self.gpu))
        self.pacer = Pacer(s.budget.fps) if s.budget.pace else None
        self.writer = ImageWriter()
        self.control = self._control_factory(self) if self._control_factory else LocalControl(self)
        self.events: list[tuple] = []
        if h.window is not None:
            self._install_callbacks(h.window)

    def _install_callbacks(self, window) -> None:
        import glfw

        def on_key(_w, key, _scancode, action, mods):
            if action in (glfw.PRESS, glfw.REPEAT):
                self.events.append(("key", key, mods))

        def on_button(_w, button, action, _mods):
            if button == glfw.MOUSE_BUTTON_LEFT:
                self.events.append(("drag", action == glfw.PRESS))

        def on_cursor(_w, x, y):
            self.events.append(("cursor", x, y))

        def on_scroll(_w, _dx, dy):
            self.events.append(("scroll", dy))

        glfw.set_key_callback(window, on_key)
        glfw.set_mouse_button_callback(window, on_button)
        glfw.set_cursor_pos_callback(window, on_cursor)
        glfw.set_scroll_callback(window, on_scroll)
        self._dragging = False
        self._cursor: tuple[float, float] | None = None

    # ---- per frame

    def _output(self) -> tuple[moderngl.Framebuffer, tuple[int, int, int, int]]:
        if self.output is not None:
            return self.output.fbo, (0, 0, *self.output.size)
        import glfw

        w, h = glfw.get_framebuffer_size(self._handle.window)
        return self.ctx.screen, (0, 0, max(1, w), max(1, h))

    def _handle_events(self) -> None:
        import glfw

        glfw.poll_events()
        events, self.events = self.events, []
        for ev in events:
            if ev[0] == "key":
                self._on_key(ev[1])
            elif ev[0] == "drag":
                self._dragging = ev[1]
            elif ev[0] == "cursor":
                if self._dragging and self._cursor is not None:
                    self.orbit.orbit(ev[1] - self._cursor[0], ev[2] - self._cursor[1])
                self._cursor = (ev[1], ev[2])
            elif ev[0] == "scroll":
                self.orbit.zoom(ev[1])
        if glfw.window_should_close(self._handle.window):
            self._stop = "window closed"

    def _on_key(self, key: int) -> None:
        import glfw

        c = self.control
        if key in (glfw.KEY_ESCAPE, glfw.KEY_Q):
            self._stop = "quit key"
        elif not self.options.demo_keys:
            return
        elif key == glfw.KEY_SPACE:
            c.toggle_pause()
        elif key in (glfw.KEY_EQUAL, glfw.KEY_KP_ADD, glfw.KEY_RIGHT_BRACKET):
            c.faster()
        elif key in (glfw.KEY_MINUS, glfw.KEY_KP_SUBTRACT, glfw.KEY_LEFT_BRACKET):
            c.slower()
        elif glfw.KEY_1 <= key <= glfw.KEY_5:
            c.jump_local(PAPER_TIMES[key - glfw.KEY_1])
        elif key == glfw.KEY_W:
            c.cycle_weather()
        elif key == glfw.KEY_C:
            self.next_camera()
        elif key == glfw.KEY_R:
            self.orbit.reset()
        elif key == glfw.KEY_S:
            self._want_screenshot = True
        elif key == glfw.KEY_H and self.hud is not None:
            self.hud.visible = not self.hud.visible

    def next_camera(self) -> None:
        self.camera_index = (self.camera_index + 1) % len(self.cameras)
        self.orbit = OrbitCamera(self.cameras[self.camera_index])

    def hud_lines(self, tick: Tick) -> list[str]:
        r = tick.reading
        local = self.sim.local_time(r.utc)
        w = tick.weather
        win = self.monitor.window_stats()
        src = self._source
        src_text = f"{getattr(src, 'url', 'none')} [{getattr(src, 'state', '-')}]"
        rate = f"x{r.rate:g}" if r.rate else "paused"
        policy = self.monitor.policy.name
        return [
            f"{self.airport.icao}  {local:%Y-%m-%d %H:%M:%S} local  ({r.utc:%H:%M} UTC)  {rate}",
            f"weather {w.condition}  intensity {w.intensity:.0%}  visibility {w.visibility_m:,.0f} m"
            f"  cloud {w.cloud_cover:.0%}",
            f"source {src_text}  clock {r.state}  sun {tick.inputs.sun_elevation_deg:+.1f} deg",
            f"{win.fps:.1f} fps  p99 {win.p99_ms:.1f} ms  overruns {win.overruns}/s"
            f"  budget {self.monitor.budget_ms:.1f} ms  scale {self.monitor.scale:.2f} ({policy})",
            f"camera {self.cameras[self.camera_index].name}",
        ] + (
            [
                "space pause  +/- rate  1-5 paper times  w weather  c camera  drag orbit  "
                "s screenshot  h HUD  q quit"
            ]
            if self.options.demo_keys
            else []
        )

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
        s = self.settings
        mon, sim = self.monitor, self.sim
        self._stop: str | None = None
        self._want_screenshot = False
        self.captures: list[str] = []
        status_every = 1.0 / s.source.status_rate_hz if s.source.status_rate_hz > 0 else None
        next_status = time.perf_counter()
        next_hud = 0.0
        t_start = time.perf_counter()
        pending_times = tuple(sorted(opts.capture_times_s))
        next_capture_s = pending_times[0] if pending_times else None
        window = self._handle.window
        frames = 0
        error: BaseException | None = None
        try:
            while self._stop is None:
                if opts.frames is not None and frames >= opts.frames:
                    break
                if self.pacer is not None:
                    self.pacer.wait()
                mon.begin_frame()
                if window is not None:
                    self._handle_events()
                wall = time.perf_counter()
                tick = sim.step(wall)
                self.renderer.set_ambient(sim.composer.ambient)
                fbo, vp = self._output()
                if self.gpu is not None:
                    self.gpu.begin()
                self.scaled.render(
                    self.renderer,
                    fbo,
                    vp,
                    self.orbit.camera(),
                    tick.inputs,
                    sim_seconds(tick.reading.utc),
                    scale=mon.scale,
                )
                if self.hud is not None:
                    if wall >= next_hud:
                        self.hud.set_lines(self.hud_lines(tick))
                        next_hud = wall + 0.25
                    self.hud.draw(fbo, vp)
                gpu_ms = self.gpu.end() if self.gpu is not None else math.nan
                frame_index = mon.frames
                capture: str | Path | None = None
                due = next_capture_s is not None and wall - t_start >= next_capture_s
                if due:
                    pending_times = pending_times[1:]
                    next_capture_s = pending_times[0] if pending_times else None
                if frame_index in opts.capture_frames or due:
                    capture = Path(opts.screenshot_dir) / opts.capture_pattern.format(
                        frame=frame_index
                    )
                elif self._want_screenshot:
                    self._want_screenshot = False
                    capture = "auto"
                mon.mark_sync()
                if window is not None:
                    import glfw

                    if capture is not None:
                        # a window's back buffer is undefined after the swap: read it now
                        # (this frame's time includes the read-back)
                        self._capture(capture)
                    glfw.swap_buffers(window)
                else:
                    self.ctx.finish()
                mon.end_frame(gpu_query_ms=gpu_ms)
                frames += 1
                # after the frame's measured span: offscreen captures, status, limits
                if capture is not None and window is None:
                    self._capture(capture)
                if status_every is not None and wall >= next_status:
                    next_status = wall + status_every
                    self._send_status()
                if opts.stop_after_s is not None and wall - t_start >= opts.stop_after_s:
                    self._stop = f"time limit {opts.stop_after_s:g} s"
        except BaseException as exc:
            error = exc
            raise
        finally:
            self.report = self._finish(frames, error)
        return self.report

    def _send_status(self) -> None:
        from bus_adapters.updates import HostStatus

        w = self.monitor.window_stats()
        p99 = w.p99_ms if w.frames else 0.0
        try:
            self._source.send_status(
                HostStatus(
                    frame=self.monitor.frames,
                    fps=float(w.fps),
                    p99_ms=float(p99),
                    overruns_last_s=int(w.overruns),
                    render_scale=float(self.monitor.scale),
                    mode=1,
                )
            )
        except Exception:  # noqa: BLE001 - the back channel never stops the loop
            log.warning("status to the host failed", exc_info=True)

    def _finish(self, frames: int, error: BaseException | None) -> dict:
        s = self.settings
        extra = dict(self.options.extra_report)
        src = self._source
        try:
            counters = src.counters.as_dict() if hasattr(src, "counters") else {}
        except Exception:  # noqa: BLE001
            counters = {}
        reading = self.sim.clock.now(time.perf_counter())
        fbo_size = self._output()[1][2:]
        extra.update(
            {
                "mode": "offscreen" if self._handle.offscreen else "window",
                "offscreen_reason": self._handle.reason or None,
                "size": list(fbo_size),
                "gl_renderer": str(self.ctx.info.get("GL_RENDERER", "")),
                "software_renderer": software_renderer(self.ctx),
                "scene": {
                    "source": str(self.scene.source),
                    "triangles": int(self.renderer.triangles_in_scene),
                },
                "source": {
                    "url": getattr(src, "url", s.source.url),
                    "state": getattr(src, "state", None),
                    "counters": counters,
                    "updates_applied": self.sim.updates_total,
                },
                "clock": {
                    "state": reading.state,
                    "utc": reading.utc.isoformat(),
                    "rate": reading.rate,
                    "jumps": reading.jumps,
                },
                "pacing": {
                    "paced": self.pacer is not None,
                    "late_resets": self.pacer.late if self.pacer is not None else 0,
                },
                "frames_rendered": frames,
                "captures": list(self.captures),
                "stopped_by": (
                    f"{type(error).__name__}: {error}"
                    if error is not None
                    else self._stop or "frames"
                ),
            }
        )
        report = self.monitor.report(**extra)
        r = s.report
        try:
            if r.json:
                self.monitor.write_report(r.json, **extra)
            if r.csv:
                self.monitor.write_frame_log(r.csv)
            if r.plot:
                self.monitor.write_plot(r.plot, title=self._plot_title())
        finally:
            self._teardown()
        return report

    def _plot_title(self) -> str:
        s = self.settings
        fbo_size = self._output()[1][2:]
        return (
            f"simplugin, budget policy {s.budget.policy}: {fbo_size[0]}x{fbo_size[1]}, "
            f"{'offscreen' if self._handle.offscreen else 'window'}, "
            f"{self.ctx.info.get('GL_RENDERER', '')}"
        )

    def _teardown(self) -> None:
        """Release what exists (also after a setup that failed half-way)."""

        def attr(name):
            return getattr(self, name, None)

        if attr("writer") is not None:
            self.writer.close()
        if attr("hud") is not None:
            self.hud.close()
        if attr("_own_source") and self._source is not None:
            try:
                self._source.close()
            except Exception:  # noqa: BLE001
                log.warning("closing the time source failed", exc_info=True)
        for name in ("gpu", "scaled", "output", "renderer"):
            obj = attr(name)
            if obj is not None:
                obj.release()
        if attr("_own_handle") and self._handle is not None:
            self._handle.release()


class LocalControl:
    """The demo's keys acting on the local clock (as if a host had sent the updates)."""

    RATES = (0.0, 1.0, 10.0, 60.0, 180.0, 360.0, 720.0, 1440.0, 3600.0)

    def __init__(self, loop: FrameLoop):
        self.loop = loop
        self._rate_before_pause = None

    @property
    def sim(self) -> Simulation:
        return self.loop.sim

    def _rate(self) -> float:
        return self.sim.clock.rate

    def set_rate(self, rate: float) -> None:
        from bus_adapters.updates import RateUpdate

        self.sim.inject(RateUpdate(rate, received=time.perf_counter()))

    def toggle_pause(self) -> None:
        if self._rate() > 0:
            self._rate_before_pause = self._rate()
            self.set_rate(0.0)
        else:
            self.set_rate(self._rate_before_pause or 1.0)

    def faster(self) -> None:
        r = self._rate()
        self.set_rate(next((x for x in self.RATES if x > r), self.RATES[-1]))

    def slower(self) -> None:
        r = self._rate()
        self.set_rate(next((x for x in reversed(self.RATES) if 0 < x < r), self.RATES[1]))

    def jump_local(self, hhmm: str) -> None:
        from bus_adapters.updates import TimeUpdate

        from .frame import to_utc
        from .settings import seconds_of_day

        reading = self.sim.clock.now(time.perf_counter())
        local_day = self.sim.local_time(reading.utc).date()
        utc = to_utc(local_day, seconds_of_day(hhmm), self.sim.airport.timezone)
        secs = utc.hour * 3600 + utc.minute * 60 + utc.second
        self.sim.inject(TimeUpdate(float(secs), date=utc.date(), received=time.perf_counter()))

    def cycle_weather(self) -> None:
        from bus_adapters.updates import WeatherUpdate

        cur = self.sim.weather.condition
        nxt = WEATHERS[(WEATHERS.index(cur) + 1) % len(WEATHERS)]
        w = typical_weather(nxt)
        self.sim.inject(
            WeatherUpdate(
                condition=w.condition,
                intensity=w.intensity,
                visibility_m=w.visibility_m,
                cloud_cover=w.cloud_cover,
            )
        )


# ----------------------------------------------------------------------------- embedding


_GL_CONSTS = {
    "FRAMEBUFFER_BINDING": 0x8CA6,
    "READ_FRAMEBUFFER_BINDING": 0x8CAA,
    "VIEWPORT": 0x0BA2,
    "SCISSOR_BOX": 0x0C10,
    "CURRENT_PROGRAM": 0x8B8D,
    "VERTEX_ARRAY_BINDING": 0x85B5,
    "ARRAY_BUFFER_BINDING": 0x8894,
    "ACTIVE_TEXTURE": 0x84E0,
    "TEXTURE_BINDING_2D": 0x8069,
    "TEXTURE_BINDING_2D_ARRAY": 0x8C1D,
    "SAMPLER_BINDING": 0x8919,
    "BLEND_SRC_RGB": 0x80C9,
    "BLEND_DST_RGB": 0x80C8,
    "BLEND_SRC_ALPHA": 0x80CB,
    "BLEND_DST_ALPHA": 0x80CA,
    "BLEND_EQUATION_RGB": 0x8009,
    "BLEND_EQUATION_ALPHA": 0x883D,
    "DEPTH_FUNC": 0x0B74,
    "DEPTH_WRITEMASK": 0x0B72,
    "COLOR_WRITEMASK": 0x0C23,
    "CULL_FACE_MODE": 0x0B45,
    "FRONT_FACE": 0x0B46,
    "UNPACK_ALIGNMENT": 0x0CF5,
    "PACK_ALIGNMENT": 0x0D05,
    "POLYGON_MODE": 0x0B40,
}
_GL_CAPS = {
    "BLEND": 0x0BE2,
    "DEPTH_TEST": 0x0B71,
    "CULL_FACE": 0x0B44,
    "SCISSOR_TEST": 0x0C11,
    "STENCIL_TEST": 0x0B90,
    "FRAMEBUFFER_SRGB": 0x8DB9,
    "PROGRAM_POINT_SIZE": 0x8642,
    "POLYGON_OFFSET_FILL": 0x8037,
}
_GL_TEXTURE0 = 0x84C0
_GL_UNITS = 4  # texture units the renderer and the overlay use (0..3)


class GLState:
    """Raw OpenGL state, read and written through the system's GL library (ctypes).

    :meth:`capture` returns a snapshot dict, :meth:`restore` puts one back. The embedding
    API uses it to leave a host's state exactly as found; the tests use it to check that.
    Linux (libOpenGL / libGL through glvnd) only; elsewhere ``available`` is False.
    """

    def __init__(self):
        self.gl = None
        for name in ("libOpenGL.so.0", "libGL.so.1", ctypes.util.find_library("GL")):
            if not name:
                continue
            try:
                self.gl = ctypes.CDLL(name)
                break
            except OSError:
                continue
        self.available = self.gl is not None

    def _ints(self, pname: int, n: int = 4) -> tuple[int, ...]:
        buf = (ctypes.c_int * 16)()
        self.gl.glGetIntegerv(ctypes.c_uint(pname), buf)
        return tuple(buf[:n])

    def _floats(self, pname: int, n: int = 4) -> tuple[float, ...]:
        buf = (ctypes.c_float * 16)()
        self.gl.glGetFloatv(ctypes.c_uint(pname), buf)
        return tuple(round(v, 6) for v in buf[:n])

    def capture(self) -> dict[str, Any]:
        if not self.available:
            return {}
        gl = self.gl
        gl.glIsEnabled.restype = ctypes.c_ubyte
        st: dict[str, Any] = {}
        counts = {"VIEWPORT": 4, "SCISSOR_BOX": 4, "COLOR_WRITEMASK": 4, "POLYGON_MODE": 2}
        for name, pname in _GL_CONSTS.items():
            if name in ("TEXTURE_BINDING_2D", "TEXTURE_BINDING_2D_ARRAY", "SAMPLER_BINDING"):
                continue
            st[name] = self._ints(pname, counts.get(name, 1))
        for name, cap in _GL_CAPS.items():
            st[name] = bool(gl.glIsEnabled(ctypes.c_uint(cap)))
        st["COLOR_CLEAR_VALUE"] = self._floats(0x0C22, 4)
        st["DEPTH_CLEAR_VALUE"] = self._floats(0x0B73, 1)
        active = st["ACTIVE_TEXTURE"][0]
        units = []
        for i in range(_GL_UNITS):
            gl.glActiveTexture(ctypes.c_uint(_GL_TEXTURE0 + i))
            units.append(
                (
                    self._ints(_GL_CONSTS["TEXTURE_BINDING_2D"], 1)[0],
                    self._ints(_GL_CONSTS["TEXTURE_BINDING_2D_ARRAY"], 1)[0],
                    self._ints(_GL_CONSTS["SAMPLER_BINDING"], 1)[0],
                )
            )
        gl.glActiveTexture(ctypes.c_uint(active))
        st["TEXTURE_UNITS"] = tuple(units)
        return st

    def restore(self, st: dict[str, Any]) -> None:
        if not self.available or not st:
            return
        gl = self.gl
        u = ctypes.c_uint
        for name, cap in _GL_CAPS.items():
            (gl.glEnable if st[name] else gl.glDisable)(u(cap))
        gl.glBindFramebuffer(u(0x8CA9), u(st["FRAMEBUFFER_BINDING"][0]))  # DRAW_FRAMEBUFFER
        gl.glBindFramebuffer(u(0x8CA8), u(st["READ_FRAMEBUFFER_BINDING"][0]))  # READ_FRAMEBUFFER
        gl.glViewport(*map(ctypes.c_int, st["VIEWPORT"]))
        gl.glScissor(*map(ctypes.c_int, st["SCISSOR_BOX"]))
        gl.glBlendFuncSeparate(
            u(st["BLEND_SRC_RGB"][0]),
            u(st["BLEND_DST_RGB"][0]),
            u(st["BLEND_SRC_ALPHA"][0]),
            u(st["BLEND_DST_ALPHA"][0]),
        )
        gl.glBlendEquationSeparate(u(st["BLEND_EQUATION_RGB"][0]), u(st["BLEND_EQUATION_ALPHA"][0]))
        gl.glDepthFunc(u(st["DEPTH_FUNC"][0]))
        gl.glDepthMask(ctypes.c_ubyte(st["DEPTH_WRITEMASK"][0]))
        gl.glColorMask(*(ctypes.c_ubyte(v) for v in st["COLOR_WRITEMASK"]))
        gl.glCullFace(u(st["CULL_FACE_MODE"][0]))
        gl.glFrontFace(u(st["FRONT_FACE"][0]))
        gl.glPolygonMode(u(0x0408), u(st["POLYGON_MODE"][0]))  # FRONT_AND_BACK
        gl.glPixelStorei(u(0x0CF5), ctypes.c_int(st["UNPACK_ALIGNMENT"][0]))
        gl.glPixelStorei(u(0x0D05), ctypes.c_int(st["PACK_ALIGNMENT"][0]))
        gl.glClearColor(*(ctypes.c_float(v) for v in st["COLOR_CLEAR_VALUE"]))
        gl.glClearDepth(ctypes.c_double(st["DEPTH_CLEAR_VALUE"][0]))
        for i, (tex2d, tex2da, sampler) in enumerate(st["TEXTURE_UNITS"]):
            gl.glActiveTexture(u(_GL_TEXTURE0 + i))
            gl.glBindTexture(u(0x0DE1), u(tex2d))  # TEXTURE_2D
            gl.glBindTexture(u(0x8C1A), u(tex2da))  # TEXTURE_2D_ARRAY
            gl.glBindSampler(u(i), u(sampler))
        gl.glActiveTexture(u(st["ACTIVE_TEXTURE"][0]))
        gl.glUseProgram(u(st["CURRENT_PROGRAM"][0]))
        gl.glBindVertexArray(u(st["VERTEX_ARRAY_BINDING"][0]))
        gl.glBindBuffer(u(0x8892), u(st["ARRAY_BUFFER_BINDING"][0]))  # ARRAY_BUFFER

    def reset_defaults(self) -> None:
        """The state the renderer expects on entry (GL defaults for what it does not set)."""
        if not self.available:
            return
        gl = self.gl
        u = ctypes.c_uint
        for cap in _GL_CAPS.values():
            gl.glDisable(u(cap))
        gl.glDepthFunc(u(0x0201))  # LESS
        gl.glDepthMask(ctypes.c_ubyte(1))
        gl.glColorMask(*(ctypes.c_ubyte(1) for _ in range(4)))
        gl.glPolygonMode(u(0x0408), u(0x1B02))  # FILL
        gl.glBlendEquationSeparate(u(0x8006), u(0x8006))  # FUNC_ADD
        gl.glPixelStorei(u(0x0CF5), ctypes.c_int(1))
        gl.glPixelStorei(u(0x0D05), ctypes.c_int(1))


class SimPlugin:
    """The renderer for a host that owns the window and the GL context (embedding).

    ::

        plugin = SimPlugin(settings)                 # GL context current on this thread
        ...
        plugin.update(utc=sim_utc, weather=Weather("rain", 0.5))   # or from settings.source
        plugin.render(framebuffer=host_fbo_id, viewport=(x, y, w, h),
                      view=host_view, projection=host_proj)
        plugin.monitor.window_stats()                # the budget, driven by the host's frames

    * ``render`` attaches to the host's *current* context (created lazily on the first
      call, or at construction with ``attach=True``), draws into ``framebuffer`` (a
      moderngl ``Framebuffer``, a GL framebuffer name, or None for the one bound now) at
      ``viewport`` with the host's camera (a :class:`~simplugin.scene.model.Camera` or
      ``view``/``projection`` matrices), and leaves the GL state as it found it (the state
      :class:`GLState` covers: bindings, viewport, scissor, enables, blend, depth, masks,
      texture units 0-3, pixel store).
    * Time and weather come from ``settings.source`` (polled, never blocking) when its URL is
      not ``"none"``, else from ``update()``, which the host calls with its own values.
    * The monitor: by default ``render`` times itself (``begin_frame`` .. ``end_frame``, no
      GPU sync, so it is the CPU-side cost of the call). A host that wants its whole frame
      measured passes ``monitor_mode="host"`` and calls ``plugin.frame_done()`` once per frame
      after its swap. With the ``adapt`` policy ``render`` draws at ``monitor.scale``.
    """

    def __init__(
        self,
        settings: Settings | None = None,
        *,
        scene=None,
        attach: bool = True,
        monitor_mode: str = "render",
        guard_state: bool = True,
    ):
        if monitor_mode not in ("render", "host"):
            raise ValueError(f"monitor_mode must be 'render' or 'host', not {monitor_mode!r}")
        self.settings = settings or Settings()
        self.monitor_mode = monitor_mode
        self._scene = scene
        self._guard = GLState() if guard_state else None
        if guard_state and not self._guard.available:
            log.warning("no system GL library found: the host's GL state cannot be guarded")
        self.handle = None
        self.renderer = None
        self.scaled = None
        self.sim: Simulation | None = None
        self._source = None
        self._utc: datetime | None = None
        self._weather: Weather | None = None
        self.last_tick: Tick | None = None
        timing = (
            "wall time of render() (no GPU sync: CPU-side cost of the call)"
            if monitor_mode == "render"
            else "wall time between the host's frame_done() calls"
        )
        self.monitor = make_monitor(self.settings, timing)
        if attach:
            self.attach()

    def attach(self) -> None:
        """Attach to the GL context current on this thread and build the GPU resources."""
        if self.handle is not None:
            return
        from .render.context import attach
        from .render.renderer import Renderer

        saved = self._guard.capture() if self._guard else None
        try:
            self.handle = attach()
            scene = self._scene if self._scene is not None else load_scene_for(self.settings)
            airport = self.settings.airport_for(scene.airport)
            scene.airport = airport
            self.scene = scene
            if self.settings.source.url != "none":
                self._source = open_time_source(self.settings)
            self.sim = Simulation(self.settings, airport, self._source)
            self.renderer = Renderer(self.handle.ctx, scene, self.sim.composer.ambient)
            self.scaled = ScaledRender(self.handle.ctx)
        except ContextError:
            raise
        finally:
            if saved is not None:
                self._guard.restore(saved)

    @property
    def ctx(self) -> moderngl.Context:
        return self.handle.ctx

    def update(
        self,
        utc: datetime | None = None,
        weather: Weather | None = None,
        rate: float | None = None,
    ) -> None:
        """Set the simulated time (aware UTC), weather and time rate directly (the host's)."""
        if utc is not None:
            if utc.tzinfo is None:
                raise ValueError("utc must be timezone-aware")
            self._utc = utc
        if weather is not None:
            self._weather = weather
        if rate is not None:
            from bus_adapters.updates import RateUpdate

            if self.sim is None:
                self.attach()
            self.sim.inject(RateUpdate(float(rate)))

    def _tick(self, wall: float) -> Tick:
        sim = self.sim
        if self._weather is not None:
            sim.weather = self._weather
        if self._utc is not None:
            inputs = sim.composer.inputs(self._utc, sim.weather, wall)
            reading = sim.clock.now(wall)
            from dataclasses import replace

            reading = replace(reading, utc=self._utc, state="host")
            return Tick(reading, sim.weather, inputs, 0)
        return sim.step(wall)

    def render(
        self,
        framebuffer: moderngl.Framebuffer | int | None = None,
        viewport: tuple[int, int, int, int] | None = None,
        camera=None,
        *,
        view: np.ndarray | None = None,
        projection: np.ndarray | None = None,
    ):
        """Draw one frame into the host's framebuffer; the GL state is left as found."""
        if self.handle is None:
            self.attach()
        mon = self.monitor
        if self.monitor_mode == "render":
            mon.begin_frame()
        saved = self._guard.capture() if self._guard else None
        try:
            if self._guard:
                self._guard.reset_defaults()
            ctx = self.ctx
            if framebuffer is None:
                fbo = ctx.detect_framebuffer()
            elif isinstance(framebuffer, int):
                fbo = ctx.detect_framebuffer(framebuffer)
            else:
                fbo = framebuffer
            if viewport is None:
                viewport = tuple(saved["VIEWPORT"]) if saved else (0, 0, *fbo.size)
            cam = camera if camera is not None else self.scene.camera(self.settings.scene.camera)
            wall = time.perf_counter()
            tick = self._tick(wall)
            self.last_tick = tick
            self.renderer.set_ambient(self.sim.composer.ambient)
            self.scaled.render(
                self.renderer,
                fbo,
                tuple(viewport),
                cam,
                tick.inputs,
                sim_seconds(tick.reading.utc),
                scale=mon.scale,
                view=view,
                projection=projection,
            )
        finally:
            if saved is not None:
                self._guard.restore(saved)
        if self.monitor_mode == "render":
            mon.end_frame()
        return tick

    def frame_done(self) -> None:
        """``monitor_mode="host"``: the host's frame ended (call once per frame after swap)."""
        self.monitor.tick()

    def send_status(self) -> None:
        """Offer the monitor's numbers to the time source's back channel (if any)."""
        if self._source is None:
            return
        from bus_adapters.updates import HostStatus

        w = self.monitor.window_stats()
        self._source.send_status(
            HostStatus(
                frame=self.monitor.frames,
                fps=float(w.fps),
                p99_ms=float(w.p99_ms if w.frames else 0.0),
                overruns_last_s=int(w.overruns),
                render_scale=float(self.monitor.scale),
            )
        )

    def close(self) -> None:
        """Release GPU resources and the time source (the host keeps its context)."""
        if self._source is not None:
            self._source.close()
            self._source = None
        if self.renderer is not None:
            saved = self._guard.capture() if self._guard else None
            self.scaled.release()
            self.renderer.release()
            if saved is not None:
                self._guard.restore(saved)
            self.renderer = None

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()
