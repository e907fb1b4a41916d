"""The frame's view (simplugin.render.view): the matrices a frame is drawn with, the same as
the camera's own, kept while nothing that makes them changes."""

from __future__ import annotations

import numpy as np
import pytest

from simplugin.render.view import FrameView, eye_of
from simplugin.scene.model import Camera


def test_the_eye_of_a_view_matrix_is_its_inverse_translation():
    rng = np.random.default_rng(3)
    for _ in range(200):
        V = np.eye(4)
        V[:3, :3] = rng.normal(size=(3, 3))  # not only rotations: any invertible affine map
        V[:3, 3] = rng.normal(scale=500.0, size=3)
        want = np.linalg.inv(V)[:3, 3]
        assert np.allclose(eye_of(V), want, rtol=1e-9, atol=1e-6 * np.abs(want).max())
    with pytest.raises(ValueError, match="no inverse"):
        eye_of(np.zeros((4, 4)))


def _camera(**kw):
    base = {"name": "c", "eye": np.array([10.0, 20.0, 30.0]), "target": np.zeros(3)}
    return Camera(**{**base, **kw})


def test_the_view_is_the_cameras_and_is_kept_while_the_camera_stands_still():
    fv, cam = FrameView(), _camera()
    first = fv.update(cam, 640, 360)
    V, P, VP, key = first.V, first.P, first.VP, first.key
    assert np.array_equal(V, cam.view_matrix())
    assert np.array_equal(P, cam.projection_matrix(640 / 360))
    assert np.array_equal(VP, P @ V) and np.array_equal(first.eye, cam.eye)
    # the same camera, or an equal one made anew (the loop makes one a frame): the same arrays
    again = fv.update(_camera(), 640, 360)
    assert again.V is V and again.VP is VP and again.key == key
    with pytest.raises(ValueError):  # shared by the frames: nobody may write into them
        again.VP[0, 0] = 1.0
    # whatever makes the matrices, changed, makes them again
    for cam2, size in (
        (_camera(eye=np.array([10.0, 20.0, 31.0])), (640, 360)),
        (_camera(target=np.array([0.0, 1.0, 0.0])), (640, 360)),
        (_camera(yfov_deg=30.0), (640, 360)),
        (_camera(), (320, 360)),
    ):
        fv.update(cam, 640, 360)
        new = fv.update(cam2, *size)
        assert new.key != key
        assert np.array_equal(
            new.VP, cam2.projection_matrix(size[0] / size[1]) @ cam2.view_matrix()
        )


def test_a_camera_given_as_lists_is_taken_too():
    fv = FrameView()
    cam = Camera(name="c", eye=[10.0, 20.0, 30.0], target=[0.0, 0.0, 0.0], up=[0.0, 1.0, 0.0])
    out = fv.update(cam, 640, 360)
    assert np.array_equal(out.VP, _camera().projection_matrix(640 / 360) @ _camera().view_matrix())
    assert out.key == FrameView().update(_camera(), 640, 360).key


def test_a_hosts_matrices_are_used_as_given_and_its_eye_comes_from_the_view():
    fv, cam = FrameView(), _camera()
    V = _camera(eye=np.array([-5.0, 2.0, 7.0])).view_matrix()
    P = np.diag([1.5, 2.0, -1.0, 0.0])
    P[3, 2] = -1.0
    out = fv.update(cam, 640, 360, view=V, projection=P)
    assert np.array_equal(out.VP, P @ V)
    assert np.allclose(out.eye, [-5.0, 2.0, 7.0])
    key = out.key
    V2 = V.copy()
    V2[0, 3] += 1.0
    assert fv.update(cam, 640, 360, view=V2, projection=P).key != key
    assert fv.update(cam, 640, 360, view=V, projection=P).key == key
