"""The detail levels the adapt policy walks once the render scale is at its floor.

Dynamic resolution alone cannot hold the budget when the geometry is most of the frame (on
llvmpipe the vertex stage runs on one thread and does not shrink with the pixels). Below the
lowest render scale the policy (simplugin.budget, ``AdaptPolicy``) steps down this list, one
level at a time, with the same hysteresis as the scale; the renderer applies a level with
:meth:`~simplugin.render.renderer.Renderer.set_detail`:

0. full detail;
1-2. LOD bias 1, 2: levels of detail switch 2x, 4x nearer;
3-5. LOD bias 2, 3, 3, and cells and parked aircraft that project to fewer than 4, 8,
   16 pixels are not drawn (movers, the traffic, always are);
6. and the specular term off;
7. and the light, the moonlight and the haze per vertex (``VERTEX_LIT``,
   simplugin.render.variants): the fragment only fetches, blends and encodes. Not the
   paper's per-pixel maths; docs/rendering.md shows the difference.
"""

from __future__ import annotations

from typing import NamedTuple


class Detail(NamedTuple):
    lod_bias: float = 0.0
    min_pixels: float = 0.0
    specular: bool = True
    vertex_lit: bool = False

    def label(self) -> str:
        """Short text for the HUD and the log: ``full``, ``lod+2 >8px nospec``..."""
        parts = []
        if self.lod_bias:
            parts.append(f"lod+{self.lod_bias:g}")
        if self.min_pixels:
            parts.append(f">{self.min_pixels:g}px")
        if not self.specular:
            parts.append("nospec")
        if self.vertex_lit:
            parts.append("vertexlit")
        return " ".join(parts) or "full"

    def as_dict(self) -> dict:
        return self._asdict()


DETAIL_LEVELS: tuple[Detail, ...] = (
    Detail(),
    Detail(lod_bias=1.0),
    Detail(lod_bias=2.0),
    Detail(lod_bias=2.0, min_pixels=4.0),
    Detail(lod_bias=3.0, min_pixels=8.0),
    Detail(lod_bias=3.0, min_pixels=16.0),
    Detail(lod_bias=3.0, min_pixels=16.0, specular=False),
    Detail(lod_bias=3.0, min_pixels=16.0, specular=False, vertex_lit=True),
)


def detail_at(level: int) -> Detail:
    """The detail of ``level`` (clamped to the list)."""
    return DETAIL_LEVELS[max(0, min(int(level), len(DETAIL_LEVELS) - 1))]
