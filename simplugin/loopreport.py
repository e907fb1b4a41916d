"""What the frame loop tells people: the HUD's lines, the budget report's extra fields and
the plot's title (pure functions of a :class:`~simplugin.frameloop.FrameLoop`'s state)."""

from __future__ import annotations

import dataclasses
import time
from typing import TYPE_CHECKING, Any

import numpy as np

from .budget import software_renderer
from .eyepoint import look_angles
from .simulation import Tick

if TYPE_CHECKING:
    from .frameloop import FrameLoop


def hud_lines(loop: FrameLoop, tick: Tick) -> list[str]:
    """The HUD's text for one frame: time, weather, source, budget, camera, keys."""
    r = tick.reading
    local = loop.sim.local_time(r.utc)
    w = tick.weather
    win = loop.monitor.window_stats()
    src = loop._source
    src_text = f"{getattr(src, 'url', 'none')} [{getattr(src, 'state', '-')}]"
    rate = f"x{r.rate:g}" if r.rate else "paused"
    policy = loop.monitor.policy.name
    return [
        f"{loop.airport.icao}  {local:%Y-%m-%d %H:%M:%S} local  ({r.utc:%H:%M} UTC)  {rate}",
        tick.weather_info.text()
        if tick.weather_info is not None
        else f"weather {w.condition}  intensity {w.intensity:.0%}"
        f"  visibility {w.visibility_m:,.0f} m  cloud {w.cloud_cover:.0%}",
        f"source {src_text}  clock {r.state}  sun {tick.inputs.sun_elevation_deg:+.1f} deg",
        f"{win.fps:.1f} fps  p99 {win.p99_ms:.1f} ms  overruns {win.overruns}/s"
        f"  budget {loop.monitor.budget_ms:.1f} ms  scale {loop.monitor.scale:.2f} ({policy})",
        f"camera {loop.cameras[loop.camera_index].name}  detail {loop._detail_text()}"
        f"  layer {getattr(loop.renderer.stats, 'layer', '') or 'off'}",
        *eyepoint_lines(loop),
    ] + (
        [
            "space pause  +/- rate  1-5 paper times  w weather  c camera  drag orbit  "
            "s screenshot  h HUD  q quit"
        ]
        if loop.options.demo_keys
        else []
    )


def _aspect(loop: FrameLoop) -> float:
    w, h = loop._output()[1][2:]
    return w / max(h, 1)


def _view(loop: FrameLoop) -> Any:
    """The camera the last frame was rendered with (eyepoint, then channel), if any."""
    return getattr(loop, "_channel_camera", None)


def eyepoint_lines(loop: FrameLoop) -> list[str]:
    """The HUD's eyepoint and channel lines: the host's eyepoint (mode, position, attitude,
    east/north/up about the reference point), the view's line of sight, the channel."""
    cam = _view(loop) or loop.cameras[loop.camera_index]
    heading, pitch = look_angles(cam)
    return [
        f"eyepoint {loop.sim.eyepoint.text()}",
        f"view hdg {heading:.1f} pitch {pitch:+.1f}  channel "
        + loop._channel.text(_aspect(loop), float(cam.yfov_deg)),
    ]


def report_extra(loop: FrameLoop, frames: int, error: BaseException | None) -> dict[str, Any]:
    """What the loop adds to the budget report: output, scene, source, clock, weather, ..."""
    s = loop.settings
    src = loop._source
    try:
        counters = src.counters.as_dict() if hasattr(src, "counters") else {}
    except Exception:  # noqa: BLE001
        counters = {}
    reading = loop.sim.clock.now(time.perf_counter())
    fbo_size = loop._output()[1][2:]
    layer = getattr(loop.renderer, "static_layer", None)  # a test's stand-in may have none
    return {
        "mode": "offscreen" if loop._handle.offscreen else "window",
        "frames_in_flight": getattr(getattr(loop.window, "fences", None), "in_flight", 1),
        "offscreen_reason": loop._handle.reason or None,
        "size": list(fbo_size),
        "gl_renderer": str(loop.ctx.info.get("GL_RENDERER", "")),
        "software_renderer": software_renderer(loop.ctx),
        "scene": {
            "source": str(loop.scene.source),
            "triangles": int(loop.renderer.triangles_in_scene),
        },
        # frames that drew the static layer, copied it, or were drawn without it
        # (simplugin.render.staticlayer); null when it is off
        "static_layer": None if layer is None else dict(layer.counts),
        "source": {
            "url": getattr(src, "url", s.source.url),
            "state": getattr(src, "state", None),
            "counters": counters,
            "updates_applied": loop.sim.updates_total,
        },
        "clock": {
            "state": reading.state,
            "utc": reading.utc.isoformat(),
            "rate": reading.rate,
            "rate_source": reading.rate_source,
            "jumps": reading.jumps,
            "last_error_s": reading.last_error_s,
        },
        "weather": loop.sim.weather_track.now(time.perf_counter()).as_dict(),
        "eyepoint": {**loop.sim.eyepoint.as_dict(), "view": view_report(loop)},
        "channel": {**dataclasses.asdict(s.channel), **channel_report(loop)},
        "hud": loop.hud.lines if loop.hud is not None else None,
        "capture_at": getattr(loop, "capture_at_frame", None),
        "pacing": {
            "paced": loop.pacer is not None,
            "late_resets": loop.pacer.late if loop.pacer is not None else 0,
        },
        "frames_rendered": frames,
        "captures": list(loop.captures),
        "stopped_by": (
            f"{type(error).__name__}: {error}" if error is not None else loop._stop or "frames"
        ),
    }


def channel_report(loop: FrameLoop) -> dict[str, Any]:
    """The last frame's view and projection (what a panorama stitcher needs)."""
    cam = getattr(loop, "_channel_camera", None)
    if cam is None:
        return {}
    m = getattr(loop, "_channel_matrices", {}) or {}
    w, h = loop._output()[1][2:]
    view = m.get("view", cam.view_matrix())
    proj = m.get("projection", cam.projection_matrix(w / max(h, 1)))
    edges = loop._channel.edges(w / max(h, 1), float(cam.yfov_deg))
    return {
        "view": np.asarray(view).tolist(),
        "projection": np.asarray(proj).tolist(),
        "edges_deg": [round(float(e), 4) for e in edges],
    }


def view_report(loop: FrameLoop) -> dict[str, Any] | None:
    """Where the last frame looked from: the eye (world metres: +X east, +Y up, -Z north)
    and the line of sight after the eyepoint and the channel."""
    cam = _view(loop)
    if cam is None:
        return None
    heading, pitch = look_angles(cam)
    return {
        "eye_m": [round(float(x), 3) for x in cam.eye],
        "heading_deg": round(heading, 3),
        "pitch_deg": round(pitch, 3),
        "text": eyepoint_lines(loop),
    }


def plot_title(loop: FrameLoop) -> str:
    """The budget plot's title: policy, size, output, GL renderer."""
    s = loop.settings
    fbo_size = loop._output()[1][2:]
    return (
        f"simplugin, budget policy {s.budget.policy}: {fbo_size[0]}x{fbo_size[1]}, "
        f"{'offscreen' if loop._handle.offscreen else 'window'}, "
        f"{loop.ctx.info.get('GL_RENDERER', '')}"
    )
