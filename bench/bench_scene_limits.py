"""Peak RSS and load time of the worst scenes of issue 16 (each in a fresh process).

    .venv/bin/python bench/bench_scene_limits.py

Prints one line per case: accepted or the SceneError, seconds, peak RSS (ru_maxrss).
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import test_scene_limits as t  # noqa: E402  (the same builders as the tests)

CHILD = """
import sys, time
from simplugin.errors import SceneError
from simplugin.scene.gltf import load_gltf
t0 = time.perf_counter()
try:
    s = load_gltf(sys.argv[1]); what = f"accepted ({len(s.nodes)} nodes, {len(s.movers)} movers)"
except SceneError as e:
    what = "refused: " + str(e).split(": ", 1)[-1][:70]
took = time.perf_counter() - t0
print(f"{what} | {took:.2f} s")
"""


def main() -> None:
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        cases = {}
        for w in (8192, 4096):
            sub = tmp / f"tex{w}"
            sub.mkdir()
            cases[f"{w}x{w} PNG, no emissive"] = t._textured(sub, w, w)
        doc = t._doc()
        doc["accessors"].append({"componentType": 5126, "count": 150_000_000, "type": "VEC3"})
        doc["meshes"][0]["primitives"][0]["attributes"]["NORMAL"] = 1
        cases["accessor count 150,000,000 without bufferView"] = t._write(tmp, doc, "acc.gltf")
        n = 4000
        nodes = [{"translation": [0.001, 0, 0], "children": [i + 1]} for i in range(n - 1)]
        cases["chain of 4,000 nodes"] = t._write(tmp, t._doc(nodes=nodes + [{"mesh": 0}]), "c.gltf")
        cases["8,000 movers under one animated root"] = t._write(
            tmp, t._animated_root_doc(8000), "m.gltf"
        )
        cases["MSFT_lod 300 nodes x 30 ids"] = t._write(tmp, t._lod_doc(300, 30), "l30.gltf")
        cases["MSFT_lod 300 nodes x 8 ids"] = t._write(tmp, t._lod_doc(300, 8), "l8.gltf")
        for name, path in cases.items():
            # ru_maxrss survives fork+exec on Linux (this process built an 8192x8192 image):
            # /usr/bin/time -f %M reports the peak of its own, freshly forked child
            out = subprocess.run(
                ["/usr/bin/time", "-f", "%M", sys.executable, "-c", CHILD, str(path)],
                capture_output=True,
                text=True,
            )
            rss_mib = int(out.stderr.strip().splitlines()[-1]) // 1024
            line = f"{out.stdout.strip()} | peak RSS {rss_mib} MiB (/usr/bin/time -f %M)"
            print(f"{name:48s} {path.stat().st_size:>9d} B | {line}")


if __name__ == "__main__":
    main()
