"""MoverPoses (simplugin/scene/gltf/poses.py): every mover's world matrix at once equals each
mover's own ``transform_at(t) @ offset``, for the committed airport and for the paths it
must hand back to ``transform_at`` (STEP, CUBICSPLINE, animated scale, unshared key times)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from simplugin.scene import load_scene
from simplugin.scene.gltf.animation import StepsTransform, _Channel, _NodeTRS
from simplugin.scene.gltf.poses import MoverPoses

TIMES = np.concatenate(
    [np.linspace(-250.0, 2500.0, 4001), [0.0, 1e-9, 59.999999, 1e6, 12345.678, -1e-7]]
)


def one_at_a_time(transforms, offsets, t):
    return np.array([f(t) @ o for f, o in zip(transforms, offsets, strict=True)])


def test_the_committed_airport_s_movers_are_all_evaluated_together_and_equal():
    scene = load_scene()
    transforms = [m.transform_at for m in scene.movers.values()]
    rng = np.random.default_rng(3)
    offsets = [np.eye(4)] + [
        np.vstack([rng.normal(size=(3, 4)), [0, 0, 0, 1]]) for _ in transforms[1:]
    ]
    poses = MoverPoses(transforms, offsets)
    assert poses.single == [] and len(poses.batched) == len(transforms) >= 10
    for t in TIMES:
        np.testing.assert_allclose(
            poses.at(t), one_at_a_time(transforms, offsets, t), rtol=0, atol=1e-9
        )


def quat(axis, deg):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    h = math.radians(deg) / 2
    return [*(axis * math.sin(h)), math.cos(h)]


def channel(path, times, values, interp="LINEAR", duration=None):
    times = np.asarray(times, float)
    dur = float(times[-1]) if duration is None else duration
    return _Channel(path, times, np.asarray(values, float), interp, dur)


def node(*channels, t=(1.0, 2.0, 3.0), r=(0.0, 0.0, 0.0, 1.0), s=(1.0, 1.0, 1.0)):
    return _NodeTRS(tuple(t), tuple(r), tuple(s), None, tuple(channels))


KEYS = [0.0, 2.0, 5.0, 9.0]
MOVE = [[0, 0, 0], [10, 0, 1], [10, 20, 2], [-5, 3, 0]]
# turns of 0, 90, 270 (the short way: a sign flip) and 1e-3 degrees (the linear case)
TURN = [quat((0, 0, 1), 0), quat((0, 0, 1), 90), quat((0, 1, 1), 270), quat((0, 1, 1), 270.001)]


def paths():
    pre = np.array([[0, -1, 0, 100], [1, 0, 0, -50], [0, 0, 1, 7], [0, 0, 0, 1]], float)
    post = np.diag([2.0, 2.0, 2.0, 1.0])
    post[:3, 3] = (0.5, -1.0, 0.25)
    both = node(channel("translation", KEYS, MOVE), channel("rotation", KEYS, TURN))
    batched = {
        "translation and rotation": StepsTransform((both,)),
        "between constant steps": StepsTransform((pre, both, post)),
        "scaled node": StepsTransform(
            (
                node(
                    channel("translation", KEYS, MOVE), channel("rotation", KEYS, TURN), s=(2, 3, 4)
                ),
            )
        ),
        "translation only": StepsTransform((node(channel("translation", KEYS, MOVE)),)),
        "rotation only, longer loop": StepsTransform(
            (node(channel("rotation", KEYS, TURN, duration=12.0), r=TURN[1]),)
        ),
        "one key": StepsTransform((node(channel("translation", [3.0], [MOVE[1]])),)),
    }
    single = {
        "step": StepsTransform((node(channel("translation", KEYS, MOVE, "STEP")),)),
        "animated scale": StepsTransform((node(channel("scale", KEYS, np.abs(MOVE) + 1)),)),
        "unshared key times": StepsTransform(
            (node(channel("translation", KEYS, MOVE), channel("rotation", [0, 1, 4, 9], TURN)),)
        ),
        "two animated nodes": StepsTransform((both, both)),
        "a callable of its own": lambda t: np.diag([1.0, 1.0, 1.0, 1.0 + 0 * t]),
    }
    return batched, single


def test_paths_are_batched_where_they_can_be_and_every_result_is_the_same():
    batched, single = paths()
    transforms = [*batched.values(), *single.values()]
    offsets = [np.eye(4)] * len(transforms)
    offsets[1] = np.array([[1, 0, 0, 3], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]], float)
    poses = MoverPoses(transforms, offsets)
    assert poses.batched == list(range(len(batched)))
    assert poses.single == list(range(len(batched), len(transforms)))
    for t in TIMES:
        np.testing.assert_allclose(
            poses.at(t), one_at_a_time(transforms, offsets, t), rtol=0, atol=1e-9
        )


@pytest.mark.parametrize("n", [0, 1])
def test_no_movers_or_one(n):
    batched, _ = paths()
    transforms = list(batched.values())[:n]
    poses = MoverPoses(transforms, [np.eye(4)] * n)
    assert poses.at(4.2).shape == (n, 4, 4)
