"""A still view's frames by what the static layer did in each: copied, a refresh part,
drawn whole, or drawn without it; per render scale and detail level, and refresh frames
by their place in the refresh.

    python bench/bench_layer_use.py [--trace N] [-- SIMPLUGIN RUN ARGS]
    (default: run --source none --offscreen --size 1280x720 --frames 2000
     --budget-policy adapt, at 06:20 local)

Runs ``simplugin`` in this process with ``Renderer.render`` wrapped to note each frame's
``DrawStats.layer`` and the refresh's part and parts before it, joins that to the frame log
and prints, per (layer use, scale, level), the frames, p50 and p95 of ``frame_ms``, then
the refresh frames per kind (relit strips or drawn parts), number of parts and place
(first, middle, the last two: the parked aircraft and the sky, ``layerplan.tail_parts``);
``--trace N``: also the first N frames one by one (use, part, scale, time). The frames of a step down through dawn
are there (docs/performance.md, Session 15).
"""

from __future__ import annotations

import csv
import os
import statistics
import sys
import tempfile
from collections import defaultdict
from pathlib import Path

DEFAULT = (
    "run --source none --offscreen --size 1280x720 --frames 2000 --budget-policy adapt"
).split()


def _place(part: int, parts: int) -> str:
    if part == 0:
        return "first"
    if part >= parts - 2:
        return "last two"
    return "middle"


def _row(label: str, ms: list[float]) -> str:
    ms = sorted(ms)
    p95 = ms[max(0, -(-len(ms) * 95 // 100) - 1)]
    return f"{label:34s} {len(ms):6d} {statistics.median(ms):8.2f} {p95:8.2f}"


def main(argv: list[str] | None = None) -> int:
    from simplugin.cli import main as cli
    from simplugin.render import renderer

    args = list(sys.argv[1:] if argv is None else argv)
    trace = 0
    if args[:1] == ["--trace"]:
        trace, args = int(args[1]), args[2:]
    if args[:1] == ["--"]:
        args = args[1:]
    tmp = Path(tempfile.mkdtemp())
    if not args:
        (tmp / "dawn.toml").write_text('[clock]\ntime = "06:20"\n')
        args = [*DEFAULT, "--config", str(tmp / "dawn.toml")]
    log = tmp / "frames.csv"
    uses: list[tuple[str, int, int]] = []
    render = renderer.Renderer.render

    def noted(self, *a, **k):
        layer = self.static_layer
        part, parts = (layer.part, layer.parts) if layer is not None else (0, 0)
        stats = render(self, *a, **k)
        relit = layer is not None and layer.relighting
        uses.append((stats.layer or "off", part, parts, relit))
        return stats

    renderer.Renderer.render = noted  # type: ignore[method-assign]
    rc = cli([*args, "--frame-log", str(log)])
    rows = list(csv.DictReader(log.open()))
    by: dict[str, list[float]] = defaultdict(list)
    parts: dict[str, list[float]] = defaultdict(list)
    for i, (r, (use, part, n, relit)) in enumerate(zip(rows, uses, strict=False)):
        if i < trace:
            kind = f" {'relit' if relit else 'drawn'} part {part}/{n}" if use == "refresh" else ""
            print(f"frame {i:5d} {use}{kind} scale {float(r['scale']):.2f} {r['frame_ms']} ms")
        if r["warmup"] == "1":
            continue
        ms = float(r["frame_ms"])
        by[f"{use}, scale {float(r['scale']):.2f}, level {r['detail_level']}"].append(ms)
        if use == "refresh":
            parts[f"{'relit' if relit else 'drawn'}, {n} parts, {_place(part, n)}"].append(ms)
    print(f"{'frames':34s} {'count':>6s} {'p50 ms':>8s} {'p95 ms':>8s}")
    for label, ms in sorted(by.items(), key=lambda kv: -len(kv[1])):
        print(_row(label, ms))
    print(f"{'refresh frames':34s} {'count':>6s} {'p50 ms':>8s} {'p95 ms':>8s}")
    for label, ms in sorted(
        parts.items(), key=lambda kv: (kv[0].split()[0], int(kv[0].split()[1]), kv[0])
    ):
        print(_row(label, ms))
    for f in tmp.iterdir():
        os.unlink(f)
    tmp.rmdir()
    return rc


if __name__ == "__main__":
    sys.exit(main())
