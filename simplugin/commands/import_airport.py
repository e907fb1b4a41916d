"""``simplugin import-airport``: a real airport from apt.dat (+ FlightGear scenery) as a scene.

    simplugin import-airport --apt ../shared/external/aptdat/LOWW.dat \\
        --stg ../shared/external/loww/loww.stg -o loww.glb
    simplugin render --scene loww.glb --time 22:30 -o night.png
"""

from __future__ import annotations

import argparse
import dataclasses
import logging
import os
import sys
import time
from pathlib import Path

from ..clioutput import add_json_flag, print_json, progress_enabled

log = logging.getLogger(__name__)


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "import-airport",
        help="build a scene from an apt.dat layout and FlightGear .stg scenery",
        description="Import a real airport: apt.dat (1000 layout) ground, lights and stands, "
        "FlightGear .stg/.xml/.ac models with _LIT night textures, written as a .glb.",
    )
    p.add_argument("--apt", required=True, help="apt.dat file (X-Plane 1000 layout)")
    p.add_argument("--icao", default=None, help="airport to read (default: the first)")
    p.add_argument("--stg", action="append", default=[], help="FlightGear .stg file (repeatable)")
    p.add_argument(
        "--fg-root",
        default=os.environ.get("FG_ROOT") or None,
        help="FlightGear's data folder, where OBJECT_SHARED models are found (default: "
        "$FG_ROOT; without it they are skipped and counted)",
    )
    p.add_argument(
        "--texture-size",
        type=int,
        default=2048,
        choices=(512, 1024, 2048),
        help="size of every texture page (default 2048)",
    )
    p.add_argument("--seed", type=int, default=2026, help="seed of the procedural parts")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("-o", "--output", required=True, help="output .glb")
    add_json_flag(p, "the summary (what was written, counts, skipped records, the ground fit)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..errors import SimPluginError

    try:
        from ..importers.build import write_scene
    except ImportError as exc:  # shapely / mapbox_earcut are the [import] extra
        raise SimPluginError(
            f"the importer needs {exc.name}: pip install 'simplugin[import]'"
        ) from None

    if args.fg_root is not None and not Path(args.fg_root).is_dir():
        raise SimPluginError(f"--fg-root {args.fg_root}: not a folder")
    t0 = time.perf_counter()
    rep = write_scene(
        args.apt,
        args.output,
        icao=args.icao,
        stg_paths=args.stg,
        texture_size=args.texture_size,
        seed=args.seed,
        fg_root=args.fg_root,
        progress=not args.no_progress and progress_enabled(),
    )
    peak = _peak_rss_bytes()
    if args.json:
        print_json({**dataclasses.asdict(rep), "seconds": round(time.perf_counter() - t0, 3),
                    "peak_rss_bytes": peak})  # fmt: skip
        return 0
    print(
        f"wrote {rep.path}: {rep.icao} {rep.name} ({rep.timezone}), "
        f"{rep.triangles} triangles (ground {rep.ground_triangles}, models "
        f"{rep.model_triangles}, aircraft {rep.triangles - rep.ground_triangles - rep.model_triangles}), "
        f"{rep.objects} .stg objects, {rep.aircraft} parked aircraft, {rep.movers} movers, "
        f"{rep.lights} lights, {rep.textures} texture pages "
        f"({rep.texture_bytes_gpu / 2**20:.0f} MiB on the GPU), {rep.bytes / 1e6:.1f} MB, "
        f"{time.perf_counter() - t0:.1f} s" + (f", peak RSS {peak / 2**20:.0f} MiB" if peak else "")
    )
    t = rep.terrain
    if t.get("samples"):
        a, b, c = t["plane"]
        print(
            f"  ground: {t['rule']} through {t['samples']} .stg elevations, "
            f"{c:+.2f} m at the reference point against apt.dat's elevation, slope "
            f"{1000 * (a * a + b * b) ** 0.5:.1f} m/km, objects off it by rms "
            f"{t['rms_m']:.2f} m, max {t['max_m']:.2f} m"
        )
    if rep.skipped:
        print("  skipped: " + ", ".join(f"{k} {v}" for k, v in rep.skipped.items()))
    if rep.counts:
        print("  notes: " + ", ".join(f"{k} {v}" for k, v in sorted(rep.counts.items())))
    return 0


def _peak_rss_bytes() -> int | None:
    """Peak resident memory of this process so far (Linux/macOS), else None."""
    try:
        import resource
    except ImportError:  # pragma: no cover - Windows
        return None
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return int(rss if sys.platform == "darwin" else rss * 1024)
