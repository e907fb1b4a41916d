"""The pacer's spin against the frame budget, alternating processes.

    python bench/bench_pacer.py [--spins 1,0.2,0] [--rounds 3] [-- SIMPLUGIN RUN ARGS]
    (default: run --source none --offscreen --size 1280x720 --frames 2000
     --budget-policy adapt --no-static-layer)

``Pacer`` sleeps to a frame's deadline and spins the last ``spin_s``. With frames in flight
llvmpipe's raster threads finish the frame before while the loop waits, so on a 2-core
machine a spin takes a core from them. Each round runs the loop once per spin (ms), in
turn, and prints its report line: p50, p95, p99, overruns. Compare within one run of this
script only (this machine drifts).
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys

DEFAULT = (
    "run --source none --offscreen --size 1280x720 --frames 2000 "
    "--budget-policy adapt --no-static-layer"
).split()

CHILD = """
import os, sys
from simplugin.budget import timing
spin = float(os.environ["SIMPLUGIN_BENCH_SPIN_MS"]) / 1000.0
init = timing.Pacer.__init__
def patched(self, fps, **kw):
    kw["spin_s"] = spin
    init(self, fps, **kw)
timing.Pacer.__init__ = patched
from simplugin.cli import main
sys.exit(main(sys.argv[1:]))
"""


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    rest = argv[argv.index("--") + 1 :] if "--" in argv else []
    own = argv[: argv.index("--")] if "--" in argv else argv
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spins", default="1,0.2,0", help="comma-separated spin times, ms")
    ap.add_argument("--rounds", type=int, default=3)
    a = ap.parse_args(own)
    spins = [float(s) for s in a.spins.split(",")]
    for r in range(a.rounds):
        for spin in spins if r % 2 == 0 else spins[::-1]:
            env = {**os.environ, "SIMPLUGIN_BENCH_SPIN_MS": str(spin)}
            out = subprocess.run(
                [sys.executable, "-c", CHILD, *(rest or DEFAULT)],
                env=env,
                capture_output=True,
                text=True,
                check=True,
            )
            line = re.search(r"p50 .*?overruns [^;]*", out.stdout + out.stderr)
            print(f"round {r + 1}, spin {spin:g} ms: {line.group(0) if line else '?'}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
