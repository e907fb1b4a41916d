"""The frame loop of this checkout against an older revision, alternating processes.

    python bench/ab_versions.py OLD_REV [--rounds 4] [--busy N] -- run --source none --offscreen \\
        --size 1280x720 --budget-policy adapt --frames 2000

Checks OLD_REV out with ``git worktree`` beside the repository (removed at the end), runs the
``simplugin`` command after ``--`` with both (this checkout's virtual environment; the old
tree first on PYTHONPATH), swapping the order every round so that drift on this machine hits
both alike, and prints each run's report (``--report`` is added) and the medians per side:
p50, p95, p99, fps, overruns, where the adapt policy settled, the process's CPU time
(every thread, start-up included), and p95 / p99 of the frames once the adapt policy first
held still for 20 frames (the report's "settled", from the frame log). Compare the two sides of one
run of this script only (docs/performance.md: absolute times drift here by 1.5x).
``--busy N`` runs N busy loops beside both sides for the whole A/B: a slow hour of this
machine, reproduced (one takes one of the two cores from llvmpipe).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import resource
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
KEYS = ("p50_ms", "p95_ms", "p99_ms", "fps_mean", "overrun_ratio", "cpu_s", "set_p95", "set_p99")
QUIET = 20  # AdaptPolicy's window: its report's "settled" frames start after one without a change


def settled(log: Path) -> tuple[float, float]:
    """p95, p99 (ms) of the frames from the first QUIET counted frames in a row at one render
    scale and detail level on (the report's "settled", worked out from the frame log, so
    that an old revision without it is measured alike); NaN if it never held still."""
    import csv

    rows = [r for r in csv.DictReader(log.open()) if r["warmup"] == "0"]
    keys = [(r["scale"], r.get("detail_level", "0")) for r in rows]
    run = 0
    for i, k in enumerate(keys):
        run = run + 1 if i and k == keys[i - 1] else 1
        if run == QUIET:
            ms = sorted(float(r["frame_ms"]) for r in rows[i - QUIET + 1 :])
            p95, p99 = (ms[max(0, math.ceil(q * len(ms)) - 1)] for q in (0.95, 0.99))
            return p95, p99
    return (float("nan"), float("nan"))


def one(tree: Path, cmd: list[str], report: Path) -> dict:
    """One run's report, with ``cpu_s``: the CPU time of the process, every thread, the
    start-up included (less swayed by other load on the machine than the wall clock)."""
    log = report.with_suffix(".csv")
    full = [
        sys.executable,
        "-m",
        "simplugin",
        *cmd,
        "--report",
        str(report),
        "--frame-log",
        str(log),
    ]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run(
        full,
        cwd=tree,
        env={**os.environ, "PYTHONPATH": str(tree)},
        check=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    rep = json.loads(report.read_text())
    rep["cpu_s"] = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    rep["set_p95"], rep["set_p99"] = settled(log)
    return rep


def line(r: dict) -> str:
    scale, level = r["render_scale"], r["detail_level"]
    return (
        f"p50 {r['p50_ms']:6.2f}  p95 {r['p95_ms']:6.2f}  p99 {r['p99_ms']:6.2f} ms  "
        f"{r['fps_mean']:6.1f} fps  overruns {100 * r['overrun_ratio']:5.1f} %  "
        f"scale mean {scale['mean']:.2f}  level max {level['max']}  CPU {r['cpu_s']:.1f} s  "
        f"settled p95 {r['set_p95']:.2f} p99 {r['set_p99']:.2f}"
    )


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if "--" not in argv:
        raise SystemExit("usage: ab_versions.py OLD_REV [--rounds N] -- SIMPLUGIN ARGS...")
    split = argv.index("--")
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old")
    ap.add_argument("--rounds", type=int, default=4)
    ap.add_argument(
        "--busy", type=int, default=0,
        help="busy-loop processes beside both sides for the whole A/B: a slow hour of "
        "this machine, reproduced (1 takes one of the two cores from llvmpipe)",
    )  # fmt: skip
    a = ap.parse_args(argv[:split])
    busy = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(a.busy)]
    cmd = argv[split + 1 :]
    with tempfile.TemporaryDirectory() as tmp:
        old_tree = Path(tmp) / "old"
        subprocess.run(
            ["git", "-C", str(ROOT), "worktree", "add", "--detach", str(old_tree), a.old],
            check=True,
            stdout=subprocess.DEVNULL,
        )
        try:
            sides = {"old": old_tree, "new": ROOT}
            runs: dict[str, list[dict]] = {"old": [], "new": []}
            print(f"old = {a.old}, new = this checkout: simplugin {' '.join(cmd)}")
            for rnd in range(a.rounds):
                order = ["old", "new"] if rnd % 2 == 0 else ["new", "old"]
                for side in order:
                    r = one(sides[side], cmd, Path(tmp) / f"{side}.json")
                    runs[side].append(r)
                    print(f"  round {rnd + 1} {side}: {line(r)}")
        finally:
            for p in busy:
                p.kill()
            subprocess.run(
                ["git", "-C", str(ROOT), "worktree", "remove", "--force", str(old_tree)],
                check=False,
            )
    print("median over the runs:")
    med = {}
    for side, rs in runs.items():
        med[side] = {k: statistics.median(r[k] for r in rs) for k in KEYS}
        m = med[side]
        print(
            f"  {side}: p50 {m['p50_ms']:.2f}  p95 {m['p95_ms']:.2f}  p99 {m['p99_ms']:.2f} ms"
            f"  {m['fps_mean']:.1f} fps  overruns {100 * m['overrun_ratio']:.1f} %"
            f"  CPU {m['cpu_s']:.1f} s  settled p95 {m['set_p95']:.2f} p99 {m['set_p99']:.2f} ms"
        )
    o, n = med["old"], med["new"]
    print(
        f"  new/old: p50 {n['p50_ms'] / o['p50_ms']:.3f}  p95 {n['p95_ms'] / o['p95_ms']:.3f}"
        f"  p99 {n['p99_ms'] / o['p99_ms']:.3f}  fps {n['fps_mean'] / o['fps_mean']:.3f}"
        f"  CPU {n['cpu_s'] / o['cpu_s']:.3f}  settled p95 {n['set_p95'] / o['set_p95']:.3f}"
        f"  p99 {n['set_p99'] / o['set_p99']:.3f}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
