"""The frame's view: the matrices and the eyepoint a frame is drawn with, kept while the
camera stands still.

A still camera gives the same matrices every frame, and working them out again costs more
in a frame than alone: after the rasterizer has run, the caches are cold, and the four
numpy calls took 0.15 ms of the frame's Python at 640x360 (docs/performance.md, Session 15).
"""

from __future__ import annotations

import numpy as np

from ..scene.model import Camera


def eye_of(view: np.ndarray) -> np.ndarray:
    """The eyepoint of an affine view matrix (world -> eye): ``-A^-1 t`` by Cramer's rule
    in plain floats (``np.linalg.inv`` took 0.12 ms in a frame, 6 us alone)."""
    (a, b, c, x), (d, e, f, y), (g, h, i, z) = view[:3].tolist()
    det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
    if det == 0.0:
        raise ValueError("a view matrix with no inverse")
    # -A^-1 t: the adjugate's rows times t, over det
    ex = -((e * i - f * h) * x - (b * i - c * h) * y + (b * f - c * e) * z) / det
    ey = -(-(d * i - f * g) * x + (a * i - c * g) * y - (a * f - c * d) * z) / det
    ez = -((d * h - e * g) * x - (a * h - b * g) * y + (a * e - b * d) * z) / det
    return np.array([ex, ey, ez])


class FrameView:
    """``V``, ``P``, ``VP``, ``eye`` and ``key`` (bytes that differ whenever the view does)
    of the last frame; :meth:`update` works them out again only when the camera, the
    host's matrices or the aspect changed."""

    def __init__(self) -> None:
        self._of: tuple | None = None
        self.V = self.P = self.VP = np.eye(4)
        self.eye = np.zeros(3)
        self.key = b""

    def update(
        self,
        camera: Camera,
        w: int,
        h: int,
        view: np.ndarray | None = None,
        projection: np.ndarray | None = None,
    ) -> FrameView:
        of = (
            np.asarray([camera.eye, camera.target, camera.up], np.float64).tobytes()
            if view is None
            else np.asarray(view, np.float64).tobytes(),
            (camera.yfov_deg, camera.znear, camera.zfar, w, h)
            if projection is None
            else np.asarray(projection, np.float64).tobytes(),
        )
        if of == self._of:
            return self
        V = camera.view_matrix() if view is None else np.array(view, np.float64)
        P = (
            camera.projection_matrix(w / max(h, 1))
            if projection is None
            else np.array(projection, np.float64)
        )
        self.V, self.P, self.VP = V, P, P @ V
        self.eye = np.asarray(camera.eye, np.float64).copy() if view is None else eye_of(V)
        self.key = self.VP.tobytes() + self.eye.tobytes()
        for a in (self.V, self.P, self.VP, self.eye):  # shared by the frames that follow
            a.setflags(write=False)
        self._of = of
        return self
