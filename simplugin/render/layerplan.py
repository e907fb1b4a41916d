"""What each part of a static layer's refresh by drawing draws (render/staticlayer.py).

A refresh that draws the layer again (a new render scale or detail level in a still view,
or a drift at a level without the G-buffer) draws it in parts over as many frames: the
cells' triangles, front to back, cut into stretches of about the same estimated cost
(:func:`part_plan`, from :func:`triangle_pixels`), then the parked aircraft and the sky
(:func:`tail_parts`).
"""

from __future__ import annotations

import numpy as np

# A triangle's own cost on llvmpipe (vertex shading, clipping, setup), in pixels of fragment
# work: at 1280x720, dawn, a refresh part of about 540 triangles and 2,000 pixels took 0.7 ms
# more than a copied frame, one with a run of 180,000 pixels 8 ms: about 44 ns a pixel and
# 1.1 µs a triangle (bench/bench_layer_refresh.py, session 12).
TRIANGLE_PIXELS = 25.0


def tail_parts(parts: int) -> tuple[int, int]:
    """How many of a refresh's last parts draw the parked aircraft (the LOD groups) and
    the sky, after the cells: one each up to 16 parts, more for more (at 1280x720 either
    one drawn in a single part made a 9-11 ms frame, a part of the cells 4-5 ms)."""
    return max(1, round(parts / 24)), max(1, round(parts / 12))


def triangle_pixels(
    ranges: list, indices: np.ndarray, positions: np.ndarray, VP: np.ndarray, size
) -> np.ndarray:
    """Each triangle's pixels on a ``size`` screen, roughly, for the triangles of ``ranges``
    in order: its projected area, at most that of its bounding box on the screen. Corners
    behind the eye are taken at 0.1 m in front of it (a bound, not a clip: only the cost
    estimate of :func:`part_plan` uses this)."""
    if not ranges:
        return np.zeros(0)
    offsets = np.concatenate([np.arange(f, f + c - 2, 3) for f, c in ranges])
    tri = indices[offsets[:, None] + np.arange(3)]
    W, H = float(size[0]), float(size[1])
    # every vertex projected once (float32 throughout: np.clip and float64 temporaries
    # made this 16 ms for 20,000 triangles, 2 ms now)
    hom = positions @ VP[:, :3].T.astype(np.float32) + VP[:, 3].astype(np.float32)
    inv_w = 1.0 / np.maximum(hom[:, 3], np.float32(0.1))
    x = (hom[:, 0] * inv_w * np.float32(0.5 * W))[tri]  # (T, 3) pixels from the centre
    y = (hom[:, 1] * inv_w * np.float32(0.5 * H))[tri]
    area = 0.5 * np.abs(
        (x[:, 1] - x[:, 0]) * (y[:, 2] - y[:, 0]) - (y[:, 1] - y[:, 0]) * (x[:, 2] - x[:, 0])
    )
    hw, hh = np.float32(0.5 * W), np.float32(0.5 * H)
    # (elementwise over the three corners: numpy's reductions along an axis of 3 are slow)
    bw = np.minimum(_max3(x), hw) - np.maximum(_min3(x), -hw)
    bh = np.minimum(_max3(y), hh) - np.maximum(_min3(y), -hh)
    box = np.maximum(bw, 0.0) * np.maximum(bh, 0.0)
    front = (hom[:, 3] > 0.0)[tri]
    seen = front[:, 0] | front[:, 1] | front[:, 2]
    return np.where(seen, np.minimum(area, box), 0.0)


def _max3(v: np.ndarray) -> np.ndarray:
    return np.maximum(np.maximum(v[:, 0], v[:, 1]), v[:, 2])


def _min3(v: np.ndarray) -> np.ndarray:
    return np.minimum(np.minimum(v[:, 0], v[:, 1]), v[:, 2])


def part_plan(ranges: list, parts: int, pixels: np.ndarray | None = None) -> list[list]:
    """The static batch's ranges that each part of a refresh in ``parts`` parts draws.

    The ranges' triangles, in their front-to-back order, are cut into as many stretches as
    there are parts before the :func:`tail_parts`, each of about the same estimated cost:
    ``pixels`` (:func:`triangle_pixels`; none: the same for every triangle) plus
    :data:`TRIANGLE_PIXELS` a triangle. The near cells' big triangles are what makes a part
    slow: at 1280x720, dealt out by count in runs of 256 triangles, two parts of 64 held a
    run of 156,000 and 197,000 pixels and took 11-12 ms, the others 3-4 ms. The tail
    parts draw none: they draw the LOD groups and the sky (Renderer._layer_then_movers).
    Returns one list of (first, count) ranges a part."""
    n = parts - sum(tail_parts(parts))
    plan: list[list] = [[] for _ in range(parts)]
    tris = np.array([c // 3 for _, c in ranges], np.int64)
    total = int(tris.sum())
    if n <= 0 or total == 0:
        return plan
    cost = TRIANGLE_PIXELS + (0.0 if pixels is None else np.asarray(pixels, np.float64))
    cum = np.cumsum(np.broadcast_to(cost, (total,)))
    # part k draws triangles [cut[k], cut[k + 1]) of the ranges laid end to end
    cut = np.searchsorted(cum, cum[-1] * np.arange(1, n) / n, side="left") + 1
    cut = np.concatenate([[0], np.minimum(cut, total), [total]])
    start = np.concatenate([[0], np.cumsum(tris)])
    for k in range(n):
        a, b = int(cut[k]), int(cut[k + 1])
        i = int(np.searchsorted(start, a, side="right")) - 1
        while a < b:
            first = ranges[i][0]
            end = min(b, int(start[i + 1]))
            if end > a:
                plan[k].append((first + 3 * (a - int(start[i])), 3 * (end - a)))
            a, i = max(a, end), i + 1
    return plan
