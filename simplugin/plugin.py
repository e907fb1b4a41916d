"""The embedding API: :class:`SimPlugin`, the renderer for a host that owns the window and the
GL context (docs/embedding.md)."""

from __future__ import annotations

import logging
import time
from dataclasses import replace
from datetime import datetime
from typing import Any

import moderngl
import numpy as np

from bus_adapters.updates import HostStatus, RateUpdate

from .budget import make_monitor
from .errors import ContextError
from .render.context import GLHandle
from .render.context import attach as attach_context
from .render.glstate import GLState
from .render.offscreen import ScaledRender
from .render.renderer import Renderer
from .scene import load_scene_named
from .settings import Settings
from .simulation import Simulation, Tick, open_time_source
from .state import Weather
from .timeofday import sim_seconds

log = logging.getLogger(__name__)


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
        self._guard: GLState | None = GLState() if guard_state else None
        if self._guard is not None and not self._guard.available:
            log.warning("no system GL library found: the host's GL state cannot be guarded")
        self.handle: GLHandle | None = None
        self.renderer: Renderer | None = None
        self.scaled: ScaledRender | None = None
        self.sim: Simulation | None = None
        self._source: Any = None
        self._utc: datetime | None = None
        self._weather: Weather | None = None
        self.last_tick: Tick | None = None
        timing = (
            "wall time of render() (no GPU sync: CPU-side cost of the call)"
            if monitor_mode == "render"
            else "wall time between the host's frame_done() calls"
        )
        self.monitor = make_monitor(self.settings.budget, timing)
        if attach:
            self.attach()

    def attach(self) -> None:
        """Attach to the GL context current on this thread and build the GPU resources."""
        if self.handle is not None:
            return
        saved = self._guard.capture() if self._guard else None
        try:
            self.handle = attach_context()
            scene = (
                self._scene
                if self._scene is not None
                else load_scene_named(self.settings.scene.path)
            )
            airport = self.settings.airport_for(scene.airport)
            scene.airport = airport
            self.scene = scene
            if self.settings.source.url != "none":
                self._source = open_time_source(self.settings)
            self.sim = Simulation(self.settings, airport, self._source)
            self.renderer = Renderer(self.ctx, scene, self.sim.composer.ambient)
            self.scaled = ScaledRender(self.ctx)
        except ContextError:
            raise
        finally:
            if saved is not None and self._guard is not None:
                self._guard.restore(saved)

    @property
    def ctx(self) -> moderngl.Context:
        if self.handle is None:
            raise ContextError("SimPlugin is not attached to a GL context (call attach())")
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
            if self.sim is None:
                self.attach()
            assert self.sim is not None
            self.sim.inject(RateUpdate(float(rate)))

    def _tick(self, wall: float) -> Tick:
        sim = self.sim
        assert sim is not None  # attached
        if self._weather is not None:
            sim.weather = self._weather
        if self._utc is not None:
            inputs = sim.composer.inputs(self._utc, sim.weather, wall)
            reading = replace(sim.clock.now(wall), utc=self._utc, state="host")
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
            assert self.scaled is not None and self.renderer is not None
            self.scaled.render(
                self.renderer,
                fbo,
                (viewport[0], viewport[1], viewport[2], viewport[3]),
                cam,
                tick.inputs,
                sim_seconds(tick.reading.utc),
                scale=mon.scale,
                detail_level=mon.detail_level,
                view=view,
                projection=projection,
            )
        finally:
            if saved is not None and self._guard is not None:
                self._guard.restore(saved)
        if self.monitor_mode == "render":
            if self.renderer.stats.one_off:  # FrameMonitor.mark_one_off
                mon.mark_one_off(1)
            mon.mark_view(self.renderer.stats.view_kind)
            mon.end_frame()
        return tick

    def frame_done(self) -> None:
        """``monitor_mode="host"``: the host's frame ended (call once per frame after swap)."""
        self.monitor.tick()

    def send_status(self) -> None:
        """Offer the monitor's numbers to the time source's back channel (if any)."""
        if self._source is None:
            return
        w = self.monitor.window_stats()
        self._source.send_status(
            HostStatus(
                frame=self.monitor.frames,
                fps=float(w.fps),
                p99_ms=float(w.p99_ms if w.frames else 0.0),
                overruns_last_s=int(w.overruns),
                render_scale=float(self.monitor.scale),
                detail_level=int(self.monitor.detail_level),
            )
        )

    def close(self) -> None:
        """Release GPU resources and the time source (the host keeps its context)."""
        if self._source is not None:
            self._source.close()
            self._source = None
        if self.renderer is not None:
            saved = self._guard.capture() if self._guard else None
            if self.scaled is not None:
                self.scaled.release()
            self.renderer.release()
            if saved is not None and self._guard is not None:
                self._guard.restore(saved)
            self.renderer = None

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()
