"""Interleaved A/B of renderer variants in one process: the only comparison that counts on a
shared, drifting 2-core machine.

    simplugin bench --ab [--camera tower_cab] [--size 640x360] [--rounds 8] [--frames 8]
                         [--time 12:00] [--weather clear] [--diff out.png] VARIANT [VARIANT ...]

(or ``python bench/bench_ab.py ...``).

The scene is loaded once. Each variant is a :class:`~simplugin.render.renderer.Renderer`
(built once) or the flat floor; every round renders ``--frames`` frames of each variant in
turn (the order rotates every round, after one unmeasured warm-up frame per turn), each
frame ``render()`` + ``ctx.finish()``. It prints per variant the minimum and median frame
time over all rounds, both as a ratio to the first variant, the median CPU time of the
whole process per frame (every thread, llvmpipe's included: the work itself, which other
jobs on the machine do not inflate as they do wall time), and the median of this thread's
CPU time in ``render()`` outside draw calls (``DrawStats.python_thread_s``).

A VARIANT is ``name`` from :data:`PRESETS`, or ``name=SPEC`` with SPEC a ``|``-separated list of

* ``D:NAME``: an extra ``#define`` for the scene programs;
* ``R:key=value``: a :class:`Renderer` keyword (``mdi=0``, ``ubo=1``, ``lod_bias=1``...;
  ints, floats, or ``true``/``false``);
* ``S:key=value``: a :meth:`Renderer.set_detail` keyword (``lod_bias=1``, ``min_pixels=4``,
  ``specular=false``: the adapt policy's levels);
* ``E:old=>new``: a text edit of the preprocessed scene shader source (both stages) that must
  match at least once, for one-off experiments that are not worth a ``#define``;
* ``F:path``: the scene program from another file (e.g. an older ``scene.glsl``).

``floor`` is the flat one-call floor of ``simplugin bench``.
"""

from __future__ import annotations

import argparse
import resource
import statistics
import sys
import time
from pathlib import Path

# One-off experiments and the shader's switches, by name.
PRESETS: dict[str, str] = {
    "base": "",
    "floor": "",
    "nospec": "D:NO_SPECULAR",
    # each of these removes (or replaces) one per-fragment cost of the current shader
    "no_encode": "E:f_colour = vec4(linear_to_srgb(colour), 1.0);=>f_colour = vec4(colour, 1.0);",
    "no_fog": "E:float fog = fog_transmittance(u_eye, u_eye - v_to_eye, u_fog_beta, u_fog_top);"
    "=>float fog = 1.0;",
    "nocull": "R:cull_faces=false",  # back faces drawn (they were before session 5)
    "sky_per_fragment": "R:sky_dome=false",  # the sky per fragment everywhere (before session 6)
    "no_day_fetch": "E:texture(u_day, v_uvl).rgb=>vec3(0.5)",
    "no_normalize": "E:vec3 N = normalize(v_normal);=>vec3 N = v_normal;",
    "trivial": "E:f_colour = vec4(linear_to_srgb(colour), 1.0);=>f_colour = vec4(fract(v_uvl + v_to_eye + v_normal + v_diffuse), 1.0);",
    # the encode without pow: three sqrt fitted to the curve (max error 0.25/255)
    "fast_encode": "E:vec3 hi = 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055;=>vec3 s1 = sqrt(c); "
    "vec3 s2 = sqrt(s1); vec3 hi = 0.662002687 * s1 + 0.684122060 * s2 "
    "- 0.323583601 * sqrt(s2) - 0.0225411470 * c;",
    "flat_normal": "E:out vec3 v_normal;=>flat out vec3 v_normal;|E:in vec3 v_normal;=>flat in vec3 v_normal;",
    "flat_nd": "E:out vec3 v_normal;=>flat out vec3 v_normal;|E:in vec3 v_normal;=>flat in vec3 v_normal;"
    "|E:out vec3 v_diffuse;=>flat out vec3 v_diffuse;|E:in vec3 v_diffuse;=>flat in vec3 v_diffuse;",
    "srgb_lut": "T:format=rgba8",
    "tex256": "T:size=256",
    "tex512": "T:size=512",
    "nearest_mip": "T:filter=nearest_mipmap_nearest",
    "bilinear_mip_linear": "T:filter=linear_mipmap_linear",
}


def _parse_value(v: str):
    if v.lower() in ("true", "false"):
        return v.lower() == "true"
    for cast in (int, float):
        try:
            return cast(v)
        except ValueError:
            pass
    return v


def _process_cpu() -> float:
    """CPU seconds of this process, every thread (llvmpipe's raster threads included): on a
    loaded machine a steadier measure of the work than wall time."""
    ru = resource.getrusage(resource.RUSAGE_SELF)
    return ru.ru_utime + ru.ru_stime


def parse_variant(arg: str) -> tuple[str, dict]:
    name, eq, spec = arg.partition("=")
    if not eq:
        if name not in PRESETS:
            raise SystemExit(f"unknown variant {name!r}: one of {', '.join(PRESETS)} or name=SPEC")
        spec = PRESETS[name]
    v: dict = {"defines": [], "kwargs": {}, "edits": [], "file": None, "floor": name == "floor"}
    v["textures"] = {}
    v["detail"] = {}
    for part in filter(None, (p.strip() for p in spec.split("|"))):
        kind, _, body = part.partition(":")
        if kind == "D":
            v["defines"].append(body)
        elif kind == "R":
            k, _, val = body.partition("=")
            v["kwargs"][k] = _parse_value(val)
        elif kind == "E":
            old, sep, new = body.partition("=>")
            if not sep:
                raise SystemExit(f"edit {body!r}: want old=>new")
            v["edits"].append((old, new))
        elif kind == "S":
            k, _, val = body.partition("=")
            v["detail"][k] = _parse_value(val)
        elif kind == "T":
            k, _, val = body.partition("=")
            v["textures"][k] = val
        elif kind == "F":
            v["file"] = Path(body)
        else:
            raise SystemExit(f"variant part {part!r}: want D:, R:, E: or F:")
    return name, v


def build(ctx, scene, v: dict):
    """A Renderer for one variant (scene shader edited/replaced while it compiles)."""
    from simplugin.render import renderer as rmod
    from simplugin.render import shaders

    if v["floor"]:
        from simplugin.perf import Floor

        return Floor(ctx, scene)
    real = shaders.preprocess

    def preprocess(name, stage, defines=()):
        if name == "scene.glsl" and v["file"] is not None:
            files: list = []
            lines = shaders._expand(v["file"].resolve(), files)
            extra = [f"#define {d}" for d in (*defines, *v["defines"])]
            return "\n".join([lines[0], f"#define {stage}", *extra, *lines[1:]]) + "\n", files
        src, files = real(
            name, stage, (*defines, *v["defines"]) if name == "scene.glsl" else defines
        )
        if name == "scene.glsl":
            for old, new in v["edits"]:
                if old not in src and stage == "FRAGMENT_SHADER":
                    raise SystemExit(f"edit not found in scene.glsl: {old!r}")
                src = src.replace(old, new)
        return src, files

    shaders.preprocess = preprocess
    try:
        # every frame drawn whole unless a variant asks for the layer (R:static_layer=true)
        r = rmod.Renderer(ctx, scene, None, **{"static_layer": False, **v["kwargs"]})
    finally:
        shaders.preprocess = real
    if v["file"] is not None:
        _feed_old_uniforms(r)
    if v["textures"]:
        _retexture(ctx, scene, r, v["textures"])
    if v["detail"]:
        r.set_detail(**v["detail"])
    return r


def _retexture(ctx, scene, r, opts: dict) -> None:
    """``T:`` options: the day/night arrays rebuilt at ``size``, in ``format`` (``rgba8``: no
    sRGB decode, so the colours are wrong; only for timing the decode), or with ``filter``."""
    import moderngl

    from simplugin.render import textures

    size = int(opts.get("size", r.buffers.layer_size))
    filt = {
        "nearest_mipmap_nearest": (moderngl.NEAREST_MIPMAP_NEAREST, moderngl.NEAREST),
        "linear_mipmap_nearest": (moderngl.LINEAR_MIPMAP_NEAREST, moderngl.LINEAR),
        "linear_mipmap_linear": (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR),
        "linear": (moderngl.LINEAR, moderngl.LINEAR),
    }
    for attr in ("day", "night"):
        old = getattr(r.buffers, attr)
        imgs = [getattr(m, attr) for m in scene.materials]
        if opts.get("format") == "rgba8":
            import numpy as np

            data = np.stack([textures._fit(im, size)[::-1] for im in imgs])
            tex = ctx.texture_array((size, size, len(imgs)), 4, data.tobytes())
            tex.build_mipmaps()
            tex.filter = textures.QUALITY[r.buffers.quality][0]
        else:
            tex = textures.srgb_texture_array(ctx, imgs, size, r.buffers.quality)
        if "filter" in opts:
            tex.filter = filt[opts["filter"]]
        old.release()
        setattr(r.buffers, attr, tex)


def _feed_old_uniforms(r) -> None:
    """For an older scene.glsl (``F:``): also write the uniforms it evaluated the frame
    constants from on the GPU (time, keyframes, weather, gain) and bind the ambient texture."""
    import numpy as np

    own = r._scene_uniform_bytes

    def uniform_bytes(VP, eye, li):
        r._ambient_tex.use(2)
        extra = (
            ("u_time", li.t_local_s),
            ("u_keyframes", li.keyframes),
            ("u_weather", li.weather),
            ("u_ambient_gain", li.ambient_gain),
        )
        old = [(n, np.asarray(x, np.float32).tobytes()) for n, x in extra]
        return own(VP, eye, li) + old + [("m_model", np.eye(4, dtype=np.float32).tobytes())]

    r._scene_uniform_bytes = uniform_bytes
    if "Frame" not in r.program and r._frame_ubo is not None:
        # an older shader has no uniform block: its plain uniforms are written instead
        r._frame_ubo.release()
        r._frame_ubo = None


def main(argv=None) -> int:
    from simplugin.frame import FrameComposer, to_utc
    from simplugin.render.context import create_egl
    from simplugin.render.offscreen import OffscreenTarget
    from simplugin.scene import load_scene
    from simplugin.state import Weather
    from simplugin.sun import DEFAULT_DATE

    ap = argparse.ArgumentParser(prog="simplugin bench --ab", description=__doc__.splitlines()[0])
    ap.add_argument("variants", nargs="+")
    ap.add_argument("--camera", default="tower_cab")
    ap.add_argument("--size", default="640x360")
    ap.add_argument("--rounds", type=int, default=8)
    ap.add_argument("--frames", type=int, default=8, help="measured frames per variant per round")
    ap.add_argument("--time", default="12:00")
    ap.add_argument("--weather", default="clear")
    ap.add_argument("--visibility", type=float, default=None)
    ap.add_argument("--scene", default=None)
    ap.add_argument(
        "--diff",
        metavar="PNG",
        help="instead of timing: one frame of each variant, the share of pixels that differ "
        "from the first, and a difference image of the last against the first",
    )
    a = ap.parse_args(argv)
    w, h = (int(x) for x in a.size.lower().split("x"))
    variants = [parse_variant(x) for x in a.variants]
    handle = create_egl()
    ctx = handle.ctx
    scene = load_scene(a.scene)
    camera = scene.camera(a.camera)
    comp = FrameComposer(scene.airport, None, keyframes="sun", fade_s=0.0)
    hh, mm = (int(x) for x in a.time.split(":"))
    utc = to_utc(DEFAULT_DATE, hh * 3600.0 + mm * 60.0, scene.airport.timezone)
    vis = a.visibility or (800.0 if a.weather == "fog" else 30000.0)
    inputs = comp.inputs(utc, Weather(a.weather, visibility_m=vis), wall=0.0)
    target = OffscreenTarget(ctx, (w, h))
    built = [(name, build(ctx, scene, v)) for name, v in variants]
    for _, r in built:
        if hasattr(r, "set_ambient"):
            r.set_ambient(comp.ambient)
    if a.diff:
        return _diff(a, built, target, camera, inputs, handle)
    ms, py, cpu = _interleave(ctx, built, target, camera, inputs, a.rounds, a.frames)
    _print_table(ctx, a, (w, h), built, ms, py, cpu)
    handle.release()
    return 0


def _interleave(ctx, built, target, camera, inputs, rounds: int, frames: int):
    """Every variant ``frames`` frames a round, the order rotating each round after one
    unmeasured warm-up frame per turn: wall ms, this thread's Python ms and process CPU ms
    of each measured frame, per variant."""
    w, h = target.size
    ms: dict[str, list[float]] = {n: [] for n, _ in built}
    py: dict[str, list[float]] = {n: [] for n, _ in built}
    cpu: dict[str, list[float]] = {n: [] for n, _ in built}
    frame_no = 0

    def one(r) -> tuple[float, float, float]:
        nonlocal frame_no
        frame_no += 1
        c0 = _process_cpu()
        t0 = time.perf_counter()
        if hasattr(r, "set_ambient"):
            st = r.render(target.fbo, camera, (0, 0, w, h), inputs, sim_time_s=frame_no * 0.01)
        else:
            r.render(target.fbo, camera, (w, h))
            st = None
        ctx.finish()
        wall = (time.perf_counter() - t0) * 1e3
        return wall, (st.python_thread_s * 1e3 if st else 0.0), (_process_cpu() - c0) * 1e3

    for rnd in range(rounds):
        k = rnd % len(built)
        for name, r in built[k:] + built[:k]:
            one(r)  # warm-up after the switch
            for _ in range(frames):
                f, p, c = one(r)
                ms[name].append(f)
                py[name].append(p)
                cpu[name].append(c)
    return ms, py, cpu


def _print_table(ctx, a, size, built, ms, py, cpu) -> None:
    w, h = size
    print(
        f"{ctx.info['GL_RENDERER']}; {a.camera} {w}x{h} {a.time} {a.weather}; "
        f"{a.rounds} rounds x {a.frames} frames, interleaved"
    )
    print(
        "| variant | min ms | median ms | min / first | median / first | CPU ms (all threads) "
        "| CPU / first | py+driver ms |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    first = built[0][0]
    m0, d0, c0 = min(ms[first]), statistics.median(ms[first]), statistics.median(cpu[first])
    for name, _ in built:
        mn, md, cp = min(ms[name]), statistics.median(ms[name]), statistics.median(cpu[name])
        print(
            f"| {name} | {mn:.2f} | {md:.2f} | {mn / m0:.3f} | {md / d0:.3f} | {cp:.2f} | "
            f"{cp / c0:.3f} | {statistics.median(py[name]):.3f} |"
        )


def _diff(a, built, target, camera, inputs, handle) -> int:
    import numpy as np
    from PIL import Image

    w, h = target.size
    imgs = []
    for _, r in built:
        r.render(target.fbo, camera, (0, 0, w, h), inputs, sim_time_s=0.0)
        imgs.append(target.read().astype(int))
    print(f"{a.camera} {w}x{h} {a.time} {a.weather}: pixels that differ from {built[0][0]}")
    print("| variant | any | > 2/255 | > 16/255 | max |")
    print("| --- | --- | --- | --- | --- |")
    for (name, _), img in zip(built[1:], imgs[1:], strict=True):
        d = np.abs(img - imgs[0]).max(axis=2)
        print(
            f"| {name} | {np.mean(d > 0):.3%} | {np.mean(d > 2):.3%} | {np.mean(d > 16):.3%} "
            f"| {d.max()} |"
        )
    d = np.abs(imgs[-1] - imgs[0]).max(axis=2)
    grey = (imgs[0].mean(axis=2) * 0.5).astype(np.uint8)
    out = np.stack([grey] * 3, axis=2)
    out[d > 2] = (255, 0, 0)
    out[(d > 0) & (d <= 2)] = (255, 200, 0)
    Image.fromarray(out).save(a.diff)
    Image.fromarray(imgs[0].astype(np.uint8)).save(a.diff.replace(".png", "_a.png"))
    Image.fromarray(imgs[-1].astype(np.uint8)).save(a.diff.replace(".png", "_b.png"))
    print(f"wrote {a.diff}: red > 2/255, yellow 1-2/255, on the first variant at half brightness")
    handle.release()
    return 0


if __name__ == "__main__":
    sys.exit(main())
