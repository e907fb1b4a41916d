"""Interleaved A/B of renderer variants in one process (``simplugin bench --ab``).

    python bench/bench_ab.py [--camera tower_cab] [--size 640x360] [--rounds 8] [--frames 8]
                             [--time 12:00] [--weather clear] [--diff out.png] VARIANT [VARIANT ...]

is the same as ``simplugin bench --ab VARIANT ... [options]``; see simplugin/perf_ab.py for the
variant syntax and the presets.
"""

import sys

from simplugin.perf_ab import main

if __name__ == "__main__":
    sys.exit(main())
