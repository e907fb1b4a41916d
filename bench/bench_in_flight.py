"""One frame in flight against two: the frame loop's figures, alternating processes.

    python bench/bench_in_flight.py [--size 640x360] [--rounds 4] [--frames 1000]
        [--policy report] [--no-pace] [--camera tower_cab] [--modes 1,2]

Runs ``simplugin run --source none --offscreen`` with ``--frames-in-flight 1`` and ``2`` in
turn (the order swapped every round, so drift on this machine hits both alike), and prints
per run and per mode (median over the runs) the report's p50, p95, p99, fps and overrun share,
and where the adapt policy settled. docs/performance.md, "Frames in flight".
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

KEYS = ("p50_ms", "p95_ms", "p99_ms", "fps_mean", "overrun_ratio")


def one_run(mode: int, a: argparse.Namespace, out: Path) -> dict:
    cmd = [sys.executable, "-m", "simplugin", "run", "--source", "none", "--offscreen"]
    cmd += ["--size", a.size, "--frames", str(a.frames), "--budget-policy", a.policy]
    cmd += ["--camera", a.camera, "--frames-in-flight", str(mode), "--report", str(out)]
    if a.no_pace:
        cmd.append("--no-pace")
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return json.loads(out.read_text())


def line(mode: int, r: dict) -> str:
    scale = r["render_scale"]
    level = r["detail_level"]
    return (
        f"  {mode} in flight: p50 {r['p50_ms']:6.2f}  p95 {r['p95_ms']:6.2f}  "
        f"p99 {r['p99_ms']:6.2f} ms  {r['fps_mean']:6.1f} fps  overruns "
        f"{100 * r['overrun_ratio']:5.1f} %  scale mean {scale['mean']:.2f} "
        f"level max {level['max']}"
    )


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", default="640x360")
    ap.add_argument("--rounds", type=int, default=4)
    ap.add_argument("--frames", type=int, default=1000)
    ap.add_argument("--policy", default="report", choices=("report", "adapt", "strict"))
    ap.add_argument("--camera", default="tower_cab")
    ap.add_argument("--no-pace", action="store_true")
    ap.add_argument("--modes", default="1,2")
    a = ap.parse_args(argv)
    modes = [int(m) for m in a.modes.split(",")]
    runs: dict[int, list[dict]] = {m: [] for m in modes}
    pace = "unpaced" if a.no_pace else "paced"
    print(f"{a.camera} {a.size}, policy {a.policy}, {pace}, {a.frames} frames a run")
    with tempfile.TemporaryDirectory() as tmp:
        for rnd in range(a.rounds):
            order = modes if rnd % 2 == 0 else modes[::-1]
            print(f"round {rnd + 1}")
            for m in order:
                r = one_run(m, a, Path(tmp) / f"r{m}.json")
                runs[m].append(r)
                print(line(m, r))
    print("median over the runs:")
    for m, rs in runs.items():
        med = {k: statistics.median(r[k] for r in rs) for k in KEYS}
        print(
            f"  {m} in flight: p50 {med['p50_ms']:.2f}  p95 {med['p95_ms']:.2f}  "
            f"p99 {med['p99_ms']:.2f} ms  {med['fps_mean']:.1f} fps  "
            f"overruns {100 * med['overrun_ratio']:.1f} %"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
