"""``simplugin build-airport`` (generate the procedural airport) and ``simplugin
scene-info`` (what a scene file holds)."""

from __future__ import annotations

import argparse
import logging

from ..clioutput import add_json_flag, emit, print_json

log = logging.getLogger(__name__)


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "build-airport",
        help="generate the procedural airport as a .glb",
        description="Generate the procedural airport (deterministic for a seed).",
    )
    from ..scene.airport import DEFAULT_SEED

    p.add_argument("--seed", type=int, default=DEFAULT_SEED, help=f"default {DEFAULT_SEED}")
    p.add_argument("-o", "--output", required=True, help="output .glb path")
    add_json_flag(p, "what was written")
    p.set_defaults(func=build_airport)

    q = subparsers.add_parser(
        "scene-info",
        help="triangles, meshes, materials, movers and cameras of a scene",
        description="Describe a glTF scene (default: the committed airport).",
    )
    q.add_argument("--scene", default=None, help="a .glb/.gltf file (default: assets/airport.glb)")
    add_json_flag(q, "the scene's summary")
    q.set_defaults(func=scene_info)


def build_airport(args: argparse.Namespace) -> int:
    from ..clioutput import Stages
    from ..extras import need
    from ..scene.airport import write_airport
    from ..scene.airport.build import BUILD_STAGES

    need("scipy", "build-airport")  # before the build, one line naming the extra
    need("trimesh", "build-airport")
    with Stages(len(BUILD_STAGES), "build-airport") as bar:  # stderr, a terminal only
        rep = write_airport(args.output, seed=args.seed, stage=bar.stage)
    emit(
        args,
        {
            "output": str(rep.path),
            "triangles": rep.triangles,
            "materials": rep.materials,
            "movers": rep.movers,
            "cameras": rep.cameras,
            "bytes": rep.bytes,
            "seed": rep.seed,
            "seconds": round(rep.seconds, 3),
        },
        f"wrote {rep.path}: {rep.triangles} triangles, {rep.materials} materials, "
        f"{rep.movers} movers, {rep.cameras} cameras, {rep.bytes / 1e6:.1f} MB "
        f"(seed {rep.seed}, {rep.seconds:.1f} s)",
    )
    return 0


def scene_info(args: argparse.Namespace) -> int:
    from ..scene import load_scene, scene_summary

    info = scene_summary(load_scene(args.scene))
    if args.json:
        print_json(info)
        return 0
    a = info["airport"]
    print(
        f"{info['source']}: {a['name']} ({a['icao']}) {a['lat']:.4f}, {a['lon']:.4f}, "
        f"{a['elevation_m']:.0f} m, {a['timezone']}"
    )
    print(f"  triangles {info['triangles']}, nodes {info['nodes']}, meshes {len(info['meshes'])}")
    print(f"  materials {len(info['materials'])}:")
    for m in info["materials"]:
        print(
            f"    {m['name']:<12} day {'yes' if m['day_texture'] else 'no ':<3} "
            f"{m['day_size'][0]}x{m['day_size'][1]}  night {'yes' if m['night_texture'] else 'no ':<3} "
            f"{m['night_size'][0]}x{m['night_size'][1]}  ka {m['ka']:g} kd {m['kd']:g} "
            f"ks {m['ks']:g} n {m['shininess']:g}"
        )
    print(f"  movers {len(info['movers'])}:")
    for mv in info["movers"]:
        print(f"    {mv['name']:<16} {mv['kind']:<9} loops every {mv['period_s']:.1f} s")
    lods = info["levels_of_detail"]
    if lods:
        print(f"  levels of detail (MSFT_lod) {sum(g['instances'] for g in lods)} nodes:")
        for g in lods:
            levels = ", ".join(
                f"{t} tris" + (f" ({e:g} m)" if e else "")
                for t, e in zip(g["triangles"], g["error_m"], strict=True)
            )
            print(f"    {g['mesh']:<28} x{g['instances']:<3} {levels}")
    print(f"  cameras {len(info['cameras'])}: " + ", ".join(c["name"] for c in info["cameras"]))
    return 0
