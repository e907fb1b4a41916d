"""One frame in one call: the ambient table travels inside LightingInputs, and the renderer
uploads it only when the table changes (issue 14)."""

from __future__ import annotations

from datetime import datetime, timezone

import numpy as np
import pytest

from simplugin.frame import FrameComposer
from simplugin.render.offscreen import OffscreenTarget
from simplugin.render.renderer import Renderer
from simplugin.scene.testscene import build_test_scene
from simplugin.state import Weather

pytestmark = pytest.mark.gl

NOON = datetime(2024, 6, 21, 12, 0, tzinfo=timezone.utc)


def test_inputs_carry_the_table_they_sampled():
    scene = build_test_scene()
    composer = FrameComposer(scene.airport, None, fade_s=0.0)
    inputs = composer.inputs(NOON, Weather("clear"), 0.0)
    assert inputs.ambient is composer.ambient  # the provider's table for the local date
    fixed = FrameComposer(scene.airport, inputs.ambient, fade_s=0.0)
    assert fixed.inputs(NOON, Weather("rain"), 0.0).ambient is inputs.ambient


def test_render_takes_the_table_from_the_inputs_and_uploads_it_once(ctx):
    scene = build_test_scene()
    size = (64, 36)
    dark = np.full((5, 48, 3), 0.02, np.float32)
    bright = np.full((5, 48, 3), 0.9, np.float32)
    composer = FrameComposer(scene.airport, None, fade_s=0.0)
    inputs = composer.inputs(NOON, Weather(), 0.0)  # day: the ambient term is lit
    target = OffscreenTarget(ctx, size)
    r = Renderer(ctx, scene)  # no table yet: the frame brings it
    cam = scene.cameras[0]
    images = []
    tex = None
    try:
        for table in (dark, dark, bright):
            inputs.ambient = table
            r.render(target.fbo, cam, (0, 0, *size), inputs)
            assert r._ambient_src is table
            if table is dark and images:
                assert r._ambient_tex is tex  # same table: no new upload, same texture
            tex = r._ambient_tex
            images.append(target.read().astype(int))
    finally:
        target.release()
        r.release()
    assert np.array_equal(images[0], images[1])
    assert images[2].mean() > images[0].mean() + 5  # the new table reached the shader
