"""The garbage collector inside the frame loop: its collections while frames run, with the
loop's freeze (simplugin.budget.timing.loop_process) and without it.

    python bench/bench_gc.py [--size 640x360] [--frames 1000] [--rounds 2]

Runs ``simplugin run --source none --offscreen`` in this process, times every collection
that starts after the loop's set-up (``gc.callbacks``), and prints per generation how many,
their median and longest, what one full collection (``gc.collect()``, which CPython also
makes by itself every tenth generation-1 collection, every few minutes of a loop) costs in
the last frame, and the run's worst frame, alternating "frozen" (the loop as it
is) and "not frozen" (the loop before it: ``gc.collect`` and ``gc.freeze`` made no-ops; the
module is the process's one ``gc``, put back after each run).
"""

from __future__ import annotations

import argparse
import gc
import json
import statistics
import tempfile
import time
from pathlib import Path


def one_run(frozen: bool, a: argparse.Namespace, report: Path) -> tuple[dict, list, float]:
    from simplugin.budget import timing
    from simplugin.cli import main
    from simplugin.frameloop import FrameLoop

    pauses: list[tuple[int, float]] = []
    started = [0.0]
    in_loop = [False]

    def callback(phase, info):
        if not in_loop[0]:
            return
        if phase == "start":
            started[0] = time.perf_counter()
        else:
            pauses.append((info["generation"], (time.perf_counter() - started[0]) * 1e3))

    real_frame = FrameLoop._frame
    real_freeze, real_collect = timing.gc.freeze, timing.gc.collect
    full: list[float] = []

    def frame(self, sched):
        in_loop[0] = True
        if self._frames == a.frames - 1:  # what a full collection costs now, mid-run
            t0 = time.perf_counter()
            real_collect()
            full.append((time.perf_counter() - t0) * 1e3)
            pauses.pop()  # not one the collector chose
        return real_frame(self, sched)

    gc.callbacks.append(callback)
    FrameLoop._frame = frame  # type: ignore[method-assign]
    if not frozen:  # the loop as it was: neither the collection before it nor the freeze
        timing.gc.freeze = lambda: None  # type: ignore[assignment]
        timing.gc.collect = lambda *a: 0  # type: ignore[assignment]
    try:
        main(
            ["run", "--source", "none", "--offscreen", "--size", a.size]
            + ["--frames", str(a.frames), "--report", str(report)]
        )
    finally:
        gc.callbacks.remove(callback)
        FrameLoop._frame = real_frame  # type: ignore[method-assign]
        timing.gc.freeze = real_freeze  # type: ignore[assignment]
        timing.gc.collect = real_collect  # type: ignore[assignment]
    return json.loads(report.read_text()), pauses, full[0]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", default="640x360")
    ap.add_argument("--frames", type=int, default=1000)
    ap.add_argument("--rounds", type=int, default=2)
    a = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        for rnd in range(a.rounds):
            for frozen in (True, False) if rnd % 2 == 0 else (False, True):
                rep, pauses, full_ms = one_run(frozen, a, Path(tmp) / "r.json")
                what = "frozen    " if frozen else "not frozen"
                gens = []
                for g in (0, 1, 2):
                    ms = [p for gen, p in pauses if gen == g]
                    if ms:
                        gens.append(
                            f"gen {g}: {len(ms)} x median {statistics.median(ms):.2f}, "
                            f"max {max(ms):.2f} ms"
                        )
                print(
                    f"{what} {a.size}: a full collection in the last frame {full_ms:.2f} ms; "
                    f"worst frame {rep['max_ms']:.1f} ms, p99 "
                    f"{rep['p99_ms']:.1f} ms; the collector's own in the loop: "
                    + ("; ".join(gens) or "none")
                )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
