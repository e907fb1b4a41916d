"""How long the sky table and an ambient table take to derive, and how long ``table_for`` takes on the
render thread when the date changes (it must return the nearest table at once).

    python bench/bench_ambient.py [--rounds 20]

These were wall-clock assertions in tests/test_ambient.py; on a loaded 2-core machine
they are figures to read, not thresholds to fail on (issue 17).
"""

from __future__ import annotations

import argparse
import statistics
import time
from datetime import timedelta

from simplugin.ambient import AmbientProvider, bake
from simplugin.scene.model import Airport
from simplugin.sky import SkyModel
from simplugin.sun import DEFAULT_DATE


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=20)
    args = ap.parse_args()
    airport = Airport()
    bakes, calls = [], []
    with AmbientProvider(airport, initial_date=DEFAULT_DATE) as prov:
        for i in range(args.rounds):
            d = DEFAULT_DATE + timedelta(days=i + 1)
            t0 = time.perf_counter()
            prov.table_for(d)  # not ready: must return the nearest table at once
            calls.append(time.perf_counter() - t0)
            prov.wait(d, timeout=30.0)
    for i in range(args.rounds):
        t0 = time.perf_counter()
        bake(airport, DEFAULT_DATE + timedelta(days=100 + i))
        bakes.append(time.perf_counter() - t0)
    t0 = time.perf_counter()
    SkyModel().compute()
    print(f"{'SkyModel().compute()':28s} {time.perf_counter() - t0:9.2f} s (once)")
    for name, xs, unit in (("bake()", bakes, 1e3), ("table_for() on a new date", calls, 1e6)):
        print(
            f"{name:28s} min {min(xs) * unit:9.2f}  median {statistics.median(xs) * unit:9.2f}"
            f"  max {max(xs) * unit:9.2f} {'ms' if unit == 1e3 else 'us'}"
        )


if __name__ == "__main__":
    main()
