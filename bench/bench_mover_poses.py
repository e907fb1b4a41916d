"""Every mover's matrix for a frame: one MoverPoses evaluation against one call per mover.

    python bench/bench_mover_poses.py [--reps 3000] [--rounds 5]

Times, interleaved over ``--rounds``, what ``Renderer._draw_instanced`` needs each frame for
the committed airport's movers: their world matrices (``transform_at(t) @ offset``), the
float32 column-major copies for the instance buffer, and their nearest distances for the
level of detail. "one by one" is the code before scene/gltf/poses.py; "together" is
``MoverPoses.at``. Prints the median µs per frame of each.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np


def main(argv=None) -> int:
    from simplugin.scene import load_scene
    from simplugin.scene.gltf.poses import MoverPoses

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=3000)
    ap.add_argument("--rounds", type=int, default=5)
    a = ap.parse_args(argv)
    scene = load_scene()
    movers = [n for n in scene.nodes if n.mover is not None]
    transforms = [scene.movers[n.mover].transform_at for n in movers]
    offsets = [np.asarray(n.matrix, np.float64) for n in movers]
    radius = np.ones(len(movers))
    eye = np.array([10.0, 30.0, -40.0])
    poses = MoverPoses(transforms, offsets)

    def one_by_one(t):
        at = [f(t) @ o for f, o in zip(transforms, offsets, strict=True)]
        centres = np.array([M[:3, 3] for M in at])
        near = np.linalg.norm(centres - eye, axis=1) - radius
        return near, [np.asarray(M.T, np.float32).reshape(1, 4, 4) for M in at]

    def together(t):
        at = poses.at(t)
        near = np.linalg.norm(at[:, :3, 3] - eye, axis=1) - radius
        columns = np.ascontiguousarray(at.transpose(0, 2, 1), np.float32)
        return near, [columns[i : i + 1] for i in range(len(at))]

    us: dict[str, list[float]] = {"one by one": [], "together": []}
    for _ in range(a.rounds):
        for name, f in (("one by one", one_by_one), ("together", together)):
            t0 = time.perf_counter()
            for i in range(a.reps):
                f(i * 0.01)
            us[name].append((time.perf_counter() - t0) / a.reps * 1e6)
    print(f"{len(movers)} movers ({len(poses.batched)} evaluated together), median of "
          f"{a.rounds} rounds of {a.reps} frames:")  # fmt: skip
    for name, v in us.items():
        print(f"  {name:10s} {statistics.median(v):6.1f} µs a frame")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
