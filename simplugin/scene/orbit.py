"""A scene camera the mouse can orbit around its target (the demo's drag and scroll)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from .model import Camera


class OrbitCamera:
    """A scene camera the mouse can orbit around its target (yaw, pitch, distance)."""

    def __init__(self, base: Camera):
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

    def camera(self) -> Camera:
        t = np.asarray(self.base.target, float)
        cp = math.cos(self.pitch)
        eye = t + self.distance * np.array(
            [cp * math.sin(self.yaw), math.sin(self.pitch), cp * math.cos(self.yaw)]
        )
        return replace(self.base, eye=eye)
