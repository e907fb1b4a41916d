"""The clock against a host that sends no rate (RMC once a second, whole seconds).

Prints, per scenario, the jumps after the lock and the clock error (clock minus host) once
settled, over a sweep of change instants and message phases (fake wall clock, 60 fps); for
the freeze, how long after the freeze (and after the resume) the rate reads 0 (and 1); for
a 1x host with jittered stamps, the provisional freezes the next message withdrew:

    .venv/bin/python bench/clock_scenarios.py
"""

from __future__ import annotations

import math
import random
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from test_clock_host import piecewise, run  # noqa: E402


def main() -> None:
    instants = [20.0 + i * 0.05 for i in range(20)]
    phases = (0.05, 0.37, 0.7, 0.95)
    rows = {
        "frozen 20 s": lambda f: piecewise((f, 0.0), (f + 20, 1.0)),
        "10x for 20 s": lambda f: piecewise((f, 10.0), (f + 20, 1.0)),
        "step +1 s": lambda f: piecewise((f, 1.0, 1.0)),
        "jump +1 h": lambda f: piecewise((f, 1.0, 3600.0)),
        "host lost 12 s": lambda f: piecewise(),
        "1x, +-50 ms": lambda f: piecewise(),
    }
    print(f"{'scenario':16s} {'runs':>5s} {'max jumps':>10s} {'max |err| settled':>18s}  notes")
    for name, make in rows.items():
        worst_j, worst_e, notes, transient = 0, 0.0, "", 0.0
        delays, resumes, false_holds = [], [], 0
        for n_run, f in enumerate(instants):
            for ph in phases:
                silent = [(f, f + 12)] if name.startswith("host lost") else ()
                shift = None
                if name.startswith("1x"):
                    rnd = random.Random(n_run * 10 + int(ph * 100))
                    offsets = [rnd.uniform(-0.05, 0.05) for _ in range(61)]
                    shift = offsets.__getitem__
                    ph = 0.05 + 0.01 * n_run - 0.1 * (n_run % 2)  # fractions near 0 too
                r = run(make(f), phase=ph, silent=silent, shift=shift)
                worst_j = max(worst_j, len(r.jumps) - 1)
                false_holds += r.clock.estimator.false_holds
                settle = {"step +1 s": 16.0, "frozen 20 s": 25.0}.get(name, 5.0)
                if name.startswith("10x"):
                    worst_e = max(worst_e, r.max_abs_error(f + 4, f + 20))
                    worst_e = max(worst_e, r.max_abs_error(f + 24))
                    transient = max(transient, r.max_abs_error(f, f + 4))
                    transient = max(transient, r.max_abs_error(f + 20, f + 24))
                elif name.startswith("1x"):
                    worst_e = max(worst_e, r.max_abs_error(3.0))
                else:
                    worst_e = max(worst_e, r.max_abs_error(f + settle))
                if name.startswith("frozen"):
                    d = r.first(f, lambda rate, s: rate == 0.0) - f
                    delays.append(d)
                    resumes.append(r.first(f + 20, lambda rate, s: rate == 1.0) - f - 20)
                    worst_e = max(worst_e, r.max_abs_error(f + d, f + 20))
        if delays:
            notes = (
                f"rate 0 after {min(delays):.2f}-{max(delays):.2f} s, "
                f"1 again after {min(resumes):.2f}-{max(resumes):.2f} s"
            )
        if transient:
            notes = f"up to {transient:.1f} s off in the 4 s after each change"
        if false_holds or name.startswith("1x"):
            notes += f" withdrawn freezes: {false_holds}"
        n = len(instants) * len(phases)
        print(f"{name:16s} {n:5d} {worst_j:10d} {worst_e:17.2f}s  {notes}")
    assert math.isfinite(worst_e)


if __name__ == "__main__":
    main()
