"""Node transforms and animation channels (LINEAR, STEP, CUBICSPLINE), evaluated as plain
floats because they run for every moving node every frame."""

from __future__ import annotations

import bisect
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .checks import Json, _Bad, _index, _numbers
from .reader import _Reader


def trs_matrix(t: Sequence[float], r: Sequence[float], s: Sequence[float]) -> np.ndarray:
    """Translation, rotation quaternion ``[x,y,z,w]`` and scale -> 4x4 (T @ R @ S)."""
    x, y, z, w = map(float, r)
    n = math.sqrt(x * x + y * y + z * z + w * w)
    if n == 0.0:
        x, y, z, w = 0.0, 0.0, 0.0, 1.0
    else:
        x, y, z, w = x / n, y / n, z / n, w / n
    sx, sy, sz = map(float, s)
    tx, ty, tz = map(float, t)
    # Plain floats: this runs for every moving node every frame, where numpy's
    # per-call overhead on 3x3 arrays would dominate.
    return np.array(
        [
            [
                (1 - 2 * (y * y + z * z)) * sx,
                2 * (x * y - z * w) * sy,
                2 * (x * z + y * w) * sz,
                tx,
            ],
            [
                2 * (x * y + z * w) * sx,
                (1 - 2 * (x * x + z * z)) * sy,
                2 * (y * z - x * w) * sz,
                ty,
            ],
            [
                2 * (x * z - y * w) * sx,
                2 * (y * z + x * w) * sy,
                (1 - 2 * (x * x + y * y)) * sz,
                tz,
            ],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def _slerp(q0: Sequence[float], q1: Sequence[float], a: float) -> tuple[float, ...]:
    """Spherical interpolation of unit quaternions (plain floats; see trs_matrix)."""
    x0, y0, z0, w0 = map(float, q0)
    x1, y1, z1, w1 = map(float, q1)
    d = x0 * x1 + y0 * y1 + z0 * z1 + w0 * w1
    if d < 0.0:
        x1, y1, z1, w1, d = -x1, -y1, -z1, -w1, -d
    if d > 0.9995:
        k0, k1 = 1.0 - a, a
    else:
        th = math.acos(min(1.0, d))
        st = math.sin(th)
        k0, k1 = math.sin((1 - a) * th) / st, math.sin(a * th) / st
    x, y, z, w = k0 * x0 + k1 * x1, k0 * y0 + k1 * y1, k0 * z0 + k1 * z1, k0 * w0 + k1 * w1
    n = math.sqrt(x * x + y * y + z * z + w * w)
    return (x / n, y / n, z / n, w / n)


@dataclass(frozen=True)
class _Channel:
    path: str  # translation | rotation | scale
    times: np.ndarray  # (K,)
    values: np.ndarray  # (K, C) (or (3K, C) for CUBICSPLINE)
    interpolation: str
    duration: float  # of the animation it belongs to: the loop period
    _times: list[float] = field(init=False, repr=False, compare=False)
    _vals: list[tuple[float, ...]] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        # Plain-float copies for the LINEAR path, which runs for every animated node every
        # frame: bisect and tuple arithmetic instead of numpy calls on tiny arrays.
        object.__setattr__(self, "_times", [float(x) for x in self.times])
        vals = [tuple(float(c) for c in row) for row in np.asarray(self.values)]
        object.__setattr__(self, "_vals", vals)

    def at(self, t: float) -> Any:
        """The channel's value at ``t`` (looping): a tuple for LINEAR, else an array."""
        if self.duration > 0.0:
            t = math.fmod(t, self.duration)
            if t < 0.0:
                t += self.duration
        if self.interpolation == "LINEAR":
            return self._linear(t)
        times = self.times
        cubic = self.interpolation == "CUBICSPLINE"
        vals = self.values[1::3] if cubic else self.values
        if t <= times[0] or len(times) == 1:
            return vals[0].copy()
        if t >= times[-1]:
            return vals[-1].copy()
        k = int(np.searchsorted(times, t, side="right")) - 1
        t0, t1 = float(times[k]), float(times[k + 1])
        a = (t - t0) / (t1 - t0) if t1 > t0 else 0.0
        if self.interpolation == "STEP":
            return vals[k].copy()
        if cubic:
            dt = t1 - t0
            p0, m0 = vals[k], self.values[3 * k + 2] * dt
            p1, m1 = vals[k + 1], self.values[3 * (k + 1)] * dt
            a2, a3 = a * a, a * a * a
            v = (
                (2 * a3 - 3 * a2 + 1) * p0
                + (a3 - 2 * a2 + a) * m0
                + (-2 * a3 + 3 * a2) * p1
                + (a3 - a2) * m1
            )
            if self.path == "rotation":
                v = v / np.linalg.norm(v)
            return v
        if self.path == "rotation":
            return _slerp(vals[k], vals[k + 1], a)
        return vals[k] * (1 - a) + vals[k + 1] * a

    def _linear(self, t: float) -> tuple[Any, ...]:
        times, vals = self._times, self._vals
        if t <= times[0] or len(times) == 1:
            return vals[0]
        if t >= times[-1]:
            return vals[-1]
        k = bisect.bisect_right(times, t) - 1
        t0, t1 = times[k], times[k + 1]
        a = (t - t0) / (t1 - t0) if t1 > t0 else 0.0
        if self.path == "rotation":
            return _slerp(vals[k], vals[k + 1], a)
        b = 1.0 - a
        return tuple(p * b + q * a for p, q in zip(vals[k], vals[k + 1], strict=True))


@dataclass(frozen=True)
class _NodeTRS:
    t: tuple[Any, ...]
    r: tuple[Any, ...]
    s: tuple[Any, ...]
    matrix: np.ndarray | None  # explicit matrix (then never animated)
    channels: tuple[Any, ...]  # of _Channel

    def local(self, time: float | None) -> np.ndarray:
        if self.matrix is not None:
            return self.matrix
        t, r, s = self.t, self.r, self.s
        if time is not None:
            for ch in self.channels:
                v = ch.at(time)
                if ch.path == "translation":
                    t = v
                elif ch.path == "rotation":
                    r = v
                elif ch.path == "scale":
                    s = v
        return trs_matrix(t, r, s)


class StepsTransform:
    """The world matrix at time t from ``steps``: constant matrices and animated
    :class:`_NodeTRS`, root first (a mover's ``transform_at``, built by the scene build from
    a node's chain). The steps stay readable so that
    :class:`~simplugin.scene.gltf.poses.MoverPoses` can evaluate many movers at once."""

    __slots__ = ("steps",)

    def __init__(self, steps: tuple[Any, ...]):
        self.steps = tuple(steps)

    def __call__(self, t_seconds: float) -> np.ndarray:
        t = float(t_seconds)
        m = None
        for step in self.steps:
            local = step if isinstance(step, np.ndarray) else step.local(t)
            m = local if m is None else m @ local
        return np.eye(4) if m is None else m.copy()


# --------------------------------------------------------------------------- reader


def _node_trs(node: Json, channels: tuple[Any, ...]) -> _NodeTRS:
    if "matrix" in node:
        m = np.asarray(_numbers(node["matrix"], 16, "node matrix"), float)
        return _NodeTRS((0, 0, 0), (0, 0, 0, 1), (1, 1, 1), m.reshape(4, 4).T.copy(), ())
    t = _numbers(node.get("translation", [0.0, 0.0, 0.0]), 3, "node translation")
    r = _numbers(node.get("rotation", [0.0, 0.0, 0.0, 1.0]), 4, "node rotation")
    s = _numbers(node.get("scale", [1.0, 1.0, 1.0]), 3, "node scale")
    return _NodeTRS(t, r, s, None, channels)


def _animations(reader: _Reader, doc: Json) -> tuple[dict[int, list[_Channel]], dict[int, float]]:
    by_node: dict[int, list[_Channel]] = {}
    period: dict[int, float] = {}
    for ai, anim in enumerate(doc.get("animations") or []):
        samplers = anim.get("samplers") or []
        chans = []
        duration = 0.0
        for ch in anim.get("channels") or []:
            target = ch.get("target") or {}
            path = target.get("path")
            if "node" not in target or path not in ("translation", "rotation", "scale"):
                continue  # morph weights / pointer targets are not used here
            si = _index(ch.get("sampler"), f"animation {ai} sampler")
            if si >= len(samplers):
                raise _Bad(f"animation {ai}: sampler {si} does not exist")
            s = samplers[si]
            times = reader.accessor(doc, s["input"]).reshape(-1).astype(np.float64)
            vals = reader.accessor(doc, s["output"]).astype(np.float64)
            if not np.isfinite(vals).all():
                raise _Bad(f"animation {ai}: non-finite key values")
            interp = s.get("interpolation", "LINEAR")
            if interp not in ("LINEAR", "STEP", "CUBICSPLINE"):
                raise _Bad(f"animation {ai}: unknown interpolation {interp!r}")
            want = (3 if interp == "CUBICSPLINE" else 1) * len(times)
            if len(times) == 0 or len(vals) != want:
                raise _Bad(f"animation {ai}: sampler input/output counts do not match")
            if np.any(np.diff(times) <= 0) or not np.isfinite(times).all():
                raise _Bad(f"animation {ai}: key times are not strictly increasing")
            duration = max(duration, float(times[-1]))
            chans.append(
                (_index(target["node"], "animation target node"), path, times, vals, interp)
            )
        for node, path, times, vals, interp in chans:
            c = _Channel(path, times, vals, interp, duration)
            by_node.setdefault(node, []).append(c)
            period[node] = max(period.get(node, 0.0), duration)
    return by_node, period
