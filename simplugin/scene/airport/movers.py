"""Paths of the moving objects: poly-lines with rounded corners, sampled into LINEAR
glTF keyframes (translation + heading rotation) that loop."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .glb import yaw_quat


@dataclass(frozen=True)
class Keyframes:
    times: np.ndarray  # (K,) seconds, strictly increasing, times[0] == 0
    translations: np.ndarray  # (K, 3)
    rotations: np.ndarray  # (K, 4) quaternions [x, y, z, w]

    @property
    def period(self) -> float:
        return float(self.times[-1])


def fillet(points: ArrayLike, radius: float, closed: bool, n_arc: int = 10) -> np.ndarray:
    """Round the corners of a 2-D or 3-D poly-line with quadratic arcs of about ``radius``."""
    p = np.asarray(points, float)
    n = len(p)
    out = []
    idx = range(n) if closed else range(n)
    for i in idx:
        if not closed and (i == 0 or i == n - 1):
            out.append(p[i])
            continue
        a, c, b = p[i - 1], p[i], p[(i + 1) % n]
        u, v = c - a, b - c
        lu, lv = np.linalg.norm(u), np.linalg.norm(v)
        u, v = u / lu, v / lv
        cosang = float(np.clip(np.dot(u, v), -1, 1))
        theta = math.acos(cosang)
        if theta < 1e-3:
            out.append(c)
            continue
        d = min(radius * math.tan(theta / 2), 0.45 * lu, 0.45 * lv)
        t1, t2 = c - u * d, c + v * d
        for k in range(n_arc + 1):
            s = k / n_arc
            out.append((1 - s) ** 2 * t1 + 2 * (1 - s) * s * c + s * s * t2)
    if closed:
        out.append(out[0])
    return np.asarray(out)


def _heading_quat(dx: float, dz: float) -> np.ndarray:
    heading = math.atan2(dx, -dz)  # compass, radians
    return np.asarray(yaw_quat(-heading))


def sample(
    path3d: np.ndarray, speed: Callable[[float], float], dt: float = 1.0, hold_s: float = 0.0
) -> Keyframes:
    """Move along ``path3d`` (N, 3) with ``speed(distance_travelled)`` m/s; a key every
    ``dt`` s (and at the end). ``hold_s`` adds a pause at the end before the loop restarts."""
    seg = np.linalg.norm(np.diff(path3d[:, [0, 2]], axis=0), axis=1)
    seg3 = np.linalg.norm(np.diff(path3d, axis=0), axis=1)
    seg = np.where(seg > 1e-9, seg3, seg3)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    total = float(cum[-1])
    ts, ss = [0.0], [0.0]
    s, t = 0.0, 0.0
    while s < total:
        v = max(float(speed(s)), 0.1)
        step = v * dt
        if s + step >= total:
            t += (total - s) / v
            s = total
        else:
            s += step
            t += dt
        ts.append(t)
        ss.append(s)
    ss_a = np.asarray(ss)
    pos = np.stack([np.interp(ss_a, cum, path3d[:, k]) for k in range(3)], axis=1)
    rots: list[np.ndarray] = []
    for sv in ss_a:
        a = np.array([np.interp(max(sv - 1.0, 0), cum, path3d[:, k]) for k in range(3)])
        b = np.array([np.interp(min(sv + 1.0, total), cum, path3d[:, k]) for k in range(3)])
        d = b - a
        q = _heading_quat(d[0], d[2])
        if rots and np.dot(q, rots[-1]) < 0:
            q = -q
        rots.append(q)
    times = np.asarray(ts)
    rot = np.asarray(rots)
    if hold_s > 0:
        times = np.append(times, times[-1] + hold_s)
        pos = np.vstack([pos, pos[-1]])
        rot = np.vstack([rot, rot[-1]])
    return Keyframes(times, pos, rot)


def loop(
    points_xz: Sequence[tuple[float, float]],
    radius: float,
    speed: float,
    y: float = 0.0,
    dt: float = 1.0,
    phase: float = 0.0,
) -> Keyframes:
    """A closed loop at constant speed, starting ``phase`` (0..1) of the way round."""
    pts = [(x, y, z) for x, z in points_xz]
    path = fillet(pts, radius, closed=True)
    if phase:
        seg = np.linalg.norm(np.diff(path, axis=0), axis=1)
        cum = np.concatenate([[0.0], np.cumsum(seg)])
        s0 = phase * cum[-1]
        k = int(np.searchsorted(cum, s0))
        start = np.array([np.interp(s0, cum, path[:, j]) for j in range(3)])
        path = np.vstack([start, path[k:-1], path[:k], start])
    return sample(path, lambda s: speed, dt)
