"""Every mover's world matrix at one time, evaluated together (:class:`MoverPoses`).

The renderer needs each mover's ``transform_at(t) @ offset`` every frame, still views
included (the static layer keeps the airport, not the traffic). One mover at a time that is
two keyframe lookups, a slerp, a matrix and two products in plain Python: for the committed
airport's 11 movers, with their float32 copies and distances, 176 µs a frame against 85 µs
here (``python bench/bench_mover_poses.py``). Here the movers whose path is one animated node with LINEAR translation and
rotation (what the scene build writes, and most glTF vehicle paths) are evaluated with a
fixed number of numpy calls for all of them at once; any other mover (a STEP or CUBICSPLINE
channel, an animated scale, several animated nodes in its chain, a callable of its own) is
evaluated by its own ``transform_at``. The result equals the one-at-a-time evaluation to
rounding (tests/test_mover_poses.py).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from .animation import StepsTransform, _NodeTRS


def _rotation_map() -> np.ndarray:
    """(16, 9): the rotation matrix of a unit quaternion ``[x, y, z, w]`` (row-major, the
    formula of animation.trs_matrix) as a linear map of its 16 products ``q_i q_j``."""
    c = np.zeros((4, 4, 3, 3))
    x, y, z, w = range(4)
    for (i, j), terms in {
        (0, 0): ((1, w, w), (1, x, x), (-1, y, y), (-1, z, z)),
        (1, 1): ((1, w, w), (-1, x, x), (1, y, y), (-1, z, z)),
        (2, 2): ((1, w, w), (-1, x, x), (-1, y, y), (1, z, z)),
        (0, 1): ((2, x, y), (-2, z, w)),
        (0, 2): ((2, x, z), (2, y, w)),
        (1, 0): ((2, x, y), (2, z, w)),
        (1, 2): ((2, y, z), (-2, x, w)),
        (2, 0): ((2, x, z), (-2, y, w)),
        (2, 1): ((2, y, z), (2, x, w)),
    }.items():
        for k, a, b in terms:
            c[a, b, i, j] += k
    return c.reshape(16, 9)


_ROTATION = _rotation_map()


class _Keys:
    """Every batched mover's keys laid end to end (translation xyz, rotation xyzw), with what
    each key pair's interpolation needs worked out once: the time step, and the slerp's
    angle, its sine and the sign of the second quaternion (animation._slerp's rules)."""

    def __init__(self, nodes: Sequence[_NodeTRS]):
        times, rows, shifts, lo, hi, dur = [], [], [], [], [], []
        base, start = 0.0, 0
        for node in nodes:
            ch = {c.path: c for c in node.channels}
            t = np.asarray(next(iter(ch.values())).times, np.float64) if ch else np.zeros(1)
            move = ch["translation"].values if "translation" in ch else [node.t] * len(t)
            turn = ch["rotation"].values if "rotation" in ch else [node.r] * len(t)
            v = np.hstack([np.asarray(move, np.float64), np.asarray(turn, np.float64)])
            if len(t) == 1:  # one key: doubled, so every mover has a pair
                t, v = np.array([t[0], t[0] + 1.0]), np.vstack([v, v])
            times.append(t)
            rows.append(v)
            shifts.append(base - t[0])  # this mover's key k sits at t_k - t_0 + base
            lo.append(start)
            hi.append(start + len(t) - 2)  # its last pair's first key
            d = max((c.duration for c in node.channels), default=0.0)
            dur.append(d if d > 0.0 else np.inf)
            base += t[-1] - t[0] + 1.0
            start += len(t)
        self.times = np.concatenate(times)
        self.keys = np.concatenate([t + s for t, s in zip(times, shifts, strict=True)])
        self.shifts, self.dur = np.array(shifts), np.array(dur)
        self.lo, self.hi = np.array(lo), np.array(hi)
        v = np.concatenate(rows)
        self.move = v[:, :3]
        q0 = v[:, 3:]
        q1 = np.roll(q0, -1, axis=0)  # the pair's second key (garbage past a mover's last)
        dt = np.roll(self.times, -1) - self.times
        self.inv_dt = np.where(dt > 0.0, 1.0 / np.where(dt > 0.0, dt, 1.0), 0.0)
        d = np.einsum("ij,ij->i", q0, q1)
        self.q0, self.q1 = q0, np.where((d < 0.0)[:, None], -q1, q1)
        d = np.abs(d)
        self.theta = np.arccos(np.minimum(d, 1.0))
        st = np.sin(self.theta)
        self.near = (d > 0.9995) | (st == 0.0)  # interpolated linearly, then normalised
        self.inv_sin = np.where(self.near, 0.0, 1.0 / np.where(self.near, 1.0, st))

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Each mover's translation (n, 3) and unit rotation quaternion (n, 4) at ``t``,
        looped by its animation's duration and held before its first and after its last key."""
        tq = np.mod(t, self.dur)
        k = np.searchsorted(self.keys, tq + self.shifts, side="right") - 1
        np.clip(k, self.lo, self.hi, out=k)
        a = np.clip((tq - self.times[k]) * self.inv_dt[k], 0.0, 1.0)
        m0 = self.move[k]
        move = m0 + (self.move[k + 1] - m0) * a[:, None]
        th, inv_sin, near = self.theta[k], self.inv_sin[k], self.near[k]
        k0 = np.where(near, 1.0 - a, np.sin((1.0 - a) * th) * inv_sin)
        k1 = np.where(near, a, np.sin(a * th) * inv_sin)
        q = k0[:, None] * self.q0[k] + k1[:, None] * self.q1[k]
        n = np.sqrt(np.einsum("ij,ij->i", q, q))
        zero = n == 0.0
        if zero.any():  # trs_matrix's rule for a zero quaternion
            q[zero], n[zero] = (0.0, 0.0, 0.0, 1.0), 1.0
        return move, q / n[:, None]


def _batchable(
    transform: Callable[[float], np.ndarray],
) -> tuple[np.ndarray, _NodeTRS, np.ndarray] | None:
    """(the constant product before, the animated node, the constant product after) of a
    path with one animated node whose channels are LINEAR translation and rotation on the
    same key times."""
    if not isinstance(transform, StepsTransform):
        return None
    animated = [
        i for i, s in enumerate(transform.steps) if isinstance(s, _NodeTRS) and s.matrix is None
    ]
    if len(animated) != 1:
        return None
    node = transform.steps[animated[0]]
    paths = sorted(c.path for c in node.channels)
    if paths not in ([], ["translation"], ["rotation"], ["rotation", "translation"]):
        return None
    if any(c.interpolation != "LINEAR" for c in node.channels):
        return None
    if len(node.channels) == 2 and not np.array_equal(*(c.times for c in node.channels)):
        return None
    if node.channels and max(c.duration for c in node.channels) <= 0.0:
        return None

    def product(steps: Sequence[Any]) -> np.ndarray:
        m = np.eye(4)
        for s in steps:  # constant matrices, or nodes with a matrix of their own
            m = m @ np.asarray(s.matrix if isinstance(s, _NodeTRS) else s, np.float64)
        return m

    i = animated[0]
    return product(transform.steps[:i]), node, product(transform.steps[i + 1 :])


class MoverPoses:
    """``at(t)``: ``transforms[i](t) @ offsets[i]`` for every i, as one (n, 4, 4) array."""

    def __init__(
        self, transforms: Sequence[Callable[[float], np.ndarray]], offsets: Sequence[np.ndarray]
    ):
        self.n = len(transforms)
        self.transforms = list(transforms)
        self.offsets = [np.asarray(o, np.float64) for o in offsets]
        parts = [_batchable(f) for f in self.transforms]
        self.batched = [i for i, p in enumerate(parts) if p is not None]
        self.single = [i for i, p in enumerate(parts) if p is None]
        found = [p for p in parts if p is not None]
        self._keys = _Keys([p[1] for p in found]) if found else None
        self._pre = np.array([p[0] for p in found]).reshape(-1, 4, 4)
        self._plain_pre = bool(
            np.array_equal(self._pre, np.broadcast_to(np.eye(4), self._pre.shape))
        )
        # the node's scale, the steps after it and the offset: one constant matrix each
        after = []
        for i, (_, node, post) in zip(self.batched, found, strict=True):
            after.append(np.diag([*map(float, node.s), 1.0]) @ post @ self.offsets[i])
        self._after = np.array(after).reshape(-1, 4, 4)

    def at(self, t: float) -> np.ndarray:
        out = np.empty((self.n, 4, 4))
        if self._keys is not None:
            move, q = self._keys.at(t)
            n = len(q)
            R = ((q[:, :, None] * q[:, None, :]).reshape(n, 16) @ _ROTATION).reshape(n, 3, 3)
            A = self._after
            m = np.empty((n, 4, 4))
            m[:, :3] = R @ A[:, :3] + move[:, :, None] * A[:, 3:4]
            m[:, 3] = A[:, 3]
            out[self.batched] = m if self._plain_pre else self._pre @ m
        for i in self.single:
            out[i] = self.transforms[i](t) @ self.offsets[i]
        return out
