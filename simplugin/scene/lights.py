"""Airport light points in a scene: what they are and how a glTF file carries them.

A :class:`LightGroup` is one kind of light (runway edge, taxiway centreline, ...) with one
colour, one luminous intensity and one size on screen, at many positions. A scene holds a
list of them (``Scene.lights``); :mod:`simplugin.render.lights` draws them all as GL points
in one draw call.

In a glTF file they are the scene's ``extras.simplugin.lights`` (docs/scene.md)::

    {"kind": "runway_edge", "colour": [1.0, 0.93, 0.78], "intensity_cd": 2000,
     "size_px": 3.0, "positions": [[x, y, z], ...]}

and, for a rotating beacon, ``"flash": {"rpm": 12, "phase_deg": 0, "beam_deg": 6}``.
Positions are world metres of the file (+X east, +Y up, +Z south), the light's centre.
``colour`` is linear RGB of the light (max component 1); ``intensity_cd`` the intensity
seen by an observer at night (the lights' night brightness step); ``size_px`` the diameter
of a near light at 720 lines (scaled with the viewport height).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

#: Kinds known to the renderer and the importers (others are accepted and drawn the same).
KINDS = (
    "runway_edge", "runway_threshold", "runway_end", "runway_centreline", "runway_tdz",
    "approach", "taxiway_edge", "taxiway_centreline", "apron_flood", "obstruction", "beacon",
)  # fmt: skip


@dataclass
class LightGroup:
    kind: str
    positions: np.ndarray  # (N, 3) float32 world metres
    colour: tuple[float, float, float] = (1.0, 1.0, 1.0)  # linear RGB
    intensity_cd: float = 1000.0
    size_px: float = 3.0
    flash: dict[str, float] | None = field(default=None)  # {"rpm", "phase_deg", "beam_deg"}

    def __post_init__(self) -> None:
        self.positions = np.asarray(self.positions, np.float32).reshape(-1, 3)

    def to_json(self) -> dict[str, Any]:
        d: dict[str, Any] = {
            "kind": self.kind,
            "colour": [round(float(c), 4) for c in self.colour],
            "intensity_cd": float(self.intensity_cd),
            "size_px": float(self.size_px),
            "positions": np.round(self.positions.astype(np.float64), 2).tolist(),
        }
        if self.flash:
            d["flash"] = dict(self.flash)
        return d


def _num(v: Any, where: str, lo: float, hi: float) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not lo <= float(v) <= hi:
        raise ValueError(f"{where} must be a number in [{lo:g}, {hi:g}], got {v!r}")
    return float(v)


def lights_from_json(data: Any) -> list[LightGroup]:
    """Parse ``extras.simplugin.lights`` (``None``: no lights); ValueError names the bad field."""
    if data is None:
        return []
    if not isinstance(data, list):
        raise ValueError("extras.simplugin.lights must be a list of light groups")
    out = []
    for i, g in enumerate(data):
        w = f"extras.simplugin.lights[{i}]"
        if not isinstance(g, dict):
            raise ValueError(f"{w} must be an object")
        kind = g.get("kind")
        if not isinstance(kind, str) or not kind:
            raise ValueError(f"{w}.kind must be a non-empty string")
        col = g.get("colour", [1.0, 1.0, 1.0])
        if not isinstance(col, list) or len(col) != 3:
            raise ValueError(f"{w}.colour must be [r, g, b]")
        colour = tuple(_num(c, f"{w}.colour", 0.0, 1.0) for c in col)
        try:
            pos = np.asarray(g.get("positions"), np.float64)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"{w}.positions must be a list of [x, y, z]") from exc
        if pos.ndim != 2 or pos.shape[1] != 3 or not np.all(np.isfinite(pos)):
            raise ValueError(f"{w}.positions must be a list of finite [x, y, z]")
        flash = g.get("flash")
        if flash is not None:
            if not isinstance(flash, dict):
                raise ValueError(f"{w}.flash must be an object")
            flash = {
                "rpm": _num(flash.get("rpm", 12), f"{w}.flash.rpm", 0.0, 600.0),
                "phase_deg": _num(flash.get("phase_deg", 0), f"{w}.flash.phase_deg", -360, 360),
                "beam_deg": _num(flash.get("beam_deg", 6), f"{w}.flash.beam_deg", 0.1, 180.0),
            }
        out.append(
            LightGroup(
                kind=kind,
                positions=pos,
                colour=colour,  # type: ignore[arg-type]
                intensity_cd=_num(g.get("intensity_cd", 1000.0), f"{w}.intensity_cd", 0.0, 1e7),
                size_px=_num(g.get("size_px", 3.0), f"{w}.size_px", 0.0, 64.0),
                flash=flash,
            )
        )
    return out


def lights_to_json(groups: list[LightGroup]) -> list[dict[str, Any]]:
    return [g.to_json() for g in groups]


def beam_exponent(beam_deg: float) -> float:
    """Exponent n of a rotating beam cos(angle)^n that falls to half at beam_deg / 2."""
    return math.log(0.5) / math.log(math.cos(math.radians(beam_deg) / 2.0))
