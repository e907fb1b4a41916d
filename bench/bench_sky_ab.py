"""The sky pass alone, A/B: variants of shaders/sky.glsl rendered full screen in one process,
interleaved (the order rotates every round), wall and process CPU time per frame.

    python bench/bench_sky_ab.py [VARIANT ...]

A VARIANT is ``name=SPEC``, SPEC a ``|``-separated list of ``old=>new`` text edits of the
preprocessed sky shader, ``FILE=>path`` (another sky.glsl, e.g. an older one from
``git show REV:shaders/sky.glsl``) or ``TEX=>rgb32f|rgba32f|rgba16f|rgb16f`` (the dome table
uploaded in that format). ``base`` (this checkout) is always first. The camera looks 9 deg up
in a scene with nothing in front of it, so every pixel is sky; 1280x720, 16:00 clear, 10
rounds of 4 frames. It prints the median CPU time as a ratio to ``base`` and the largest
difference of each variant's picture from ``base`` (/255).

Session 5's issue-11 figure: ``python bench/bench_sky_ab.py "old=FILE=>/tmp/sky_old.glsl|TEX=>rgb32f"``
with ``git show 8610d10:shaders/sky.glsl > /tmp/sky_old.glsl`` (old/new CPU 1.045 on an idle
machine). Since session 6 the sky is a dome mesh drawn with ``sky.glsl``'s DOME switch, so a
sky.glsl from before fc8dc67 no longer loads here; the dome against the per-fragment pass
over a whole frame is ``simplugin bench --ab screen=R:sky_dome=false base``
(``bench/compare_versions.sh`` runs it).
"""

import resource
import statistics
import sys
import time

import numpy as np

from simplugin.frame import FrameComposer, to_utc
from simplugin.render import renderer as rmod
from simplugin.render import shaders
from simplugin.render.context import create_egl
from simplugin.render.offscreen import OffscreenTarget
from simplugin.scene.model import Airport, Camera, Material, Node, Scene
from simplugin.scene.primitives import quad
from simplugin.state import typical_weather
from simplugin.sun import DEFAULT_DATE

VARIANTS = {"base": []}
for arg in sys.argv[1:]:
    name, _, spec = arg.partition("=")
    VARIANTS[name] = [tuple(p.split("=>")) for p in spec.split("|") if p]
handle = create_egl()
ctx = handle.ctx
px = np.full((4, 4, 4), 128, np.uint8)
mesh = quad((0.0, -500.0, 0.0), (1.0, 0.0, 0.0), (0.0, 0.0, 1.0), 0)
eye = np.array([0.0, 70.0, 0.0])
cam = Camera("c", eye, eye + (0.3, 0.15, -1.0), yfov_deg=40, znear=0.5, zfar=5e4)
scene = Scene([Material("m", px, px)], [mesh], [Node("n", 0)], [cam], {}, Airport())
comp = FrameComposer(Airport(), fade_s=0.0)
li = comp.inputs(to_utc(DEFAULT_DATE, 16 * 3600.0, "Europe/Vienna"), typical_weather("clear"))
real = shaders.preprocess
rs = {}
for name, edits in VARIANTS.items():

    def pre(n, stage, defines=(), edits=edits, name=name):
        src, files = real(n, stage, defines)
        if n == "sky.glsl" and any(e[0] == "FILE" for e in edits):
            from pathlib import Path

            f = [e for e in edits if e[0] == "FILE"][0][1]
            lines = shaders._expand(Path(f).resolve(), [])
            extra = [f"#define {d}" for d in defines]
            src = "\n".join([lines[0], f"#define {stage}", *extra, *lines[1:]]) + "\n"
        elif n == "sky.glsl":
            for old, new in [e for e in edits if not e[0].startswith("TEX")]:
                if old not in src and stage == "FRAGMENT_SHADER":
                    raise SystemExit(f"{name}: {old!r} not found")
                src = src.replace(old, new)
        return src, files

    shaders.preprocess = pre
    rs[name] = rmod.Renderer(ctx, scene, np.full((5, 24, 3), 0.2, np.float32), static_layer=False)
    fmt = [e for e in edits if e[0].startswith("TEX")]
    if fmt:
        r = rs[name]
        kind = fmt[0][1]

        def skytex(li, r=r, kind=kind):
            data = np.ascontiguousarray(li.sky, np.float32)
            ne, ng = data.shape[:2]
            if getattr(r, "_mytex", None) is None:
                if kind == "rgba32f":
                    d4 = np.concatenate([data, np.ones((ne, ng, 1), np.float32)], axis=2)
                    r._mytex = ctx.texture((ng, ne), 4, d4.tobytes(), dtype="f4")
                elif kind == "rgba16f":
                    d4 = np.concatenate([data, np.ones((ne, ng, 1), np.float32)], axis=2).astype(
                        np.float16
                    )
                    r._mytex = ctx.texture((ng, ne), 4, d4.tobytes(), dtype="f2")
                elif kind == "rgb32f":
                    r._mytex = ctx.texture((ng, ne), 3, data.tobytes(), dtype="f4")
                elif kind == "rgb16f":
                    r._mytex = ctx.texture(
                        (ng, ne), 3, data.astype(np.float16).tobytes(), dtype="f2"
                    )
                r._mytex.repeat_x = r._mytex.repeat_y = False
            return r._mytex

        r._sky_texture = skytex
shaders.preprocess = real
W, H = 1280, 720
t = OffscreenTarget(ctx, (W, H))
imgs = {}
for n, r in rs.items():
    r.render(t.fbo, cam, (0, 0, W, H), li)
    imgs[n] = t.read().astype(int)
res = {n: [] for n in rs}
names = list(rs)
for rnd in range(10):
    k = rnd % len(names)
    for n in names[k:] + names[:k]:
        r = rs[n]
        for _ in range(4):
            ru = resource.getrusage(resource.RUSAGE_SELF)
            c0 = ru.ru_utime + ru.ru_stime
            t0 = time.perf_counter()
            r.render(t.fbo, cam, (0, 0, W, H), li)
            ctx.finish()
            ru = resource.getrusage(resource.RUSAGE_SELF)
            res[n].append(
                ((time.perf_counter() - t0) * 1e3, (ru.ru_utime + ru.ru_stime - c0) * 1e3)
            )
b = statistics.median(x[1] for x in res["base"])
for n in names:
    c = statistics.median(x[1] for x in res[n])
    d = np.abs(imgs[n] - imgs["base"]).max()
    print(
        f"{n:12s} wall min {min(x[0] for x in res[n]):6.2f} med {statistics.median(x[0] for x in res[n]):6.2f}  cpu {c:6.2f} ({c / b:.3f})  maxdiff {d}"
    )
