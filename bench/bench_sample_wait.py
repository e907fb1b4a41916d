"""Whether a draw that samples a texture waits for the scenes that write it (why the adapt
policy's upscale is drawn a frame later: ``ScaledRender(defer=True)``).

    python bench/bench_sample_wait.py [--size 1280x720] [--frames 40]

Each frame draws a heavy full-screen pass into texture A, then a copy pass into an output
that samples either A (just drawn) or B (drawn long ago), then ``ctx.finish()``. Prints the
median time of each call. On llvmpipe the copy that samples A waits in its draw call for A's
rasterisation (40 ms of a 40 ms pass in session 13); the one that samples B returns at once.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

HEAVY = """#version 330
out vec4 c;
uniform float k;
void main() {
    vec2 q = gl_FragCoord.xy * 0.001;
    float s = 0.0;
    for (int i = 0; i < 40; i++) s += sin(q.x * float(i) + k) * cos(q.y * float(i));
    c = vec4(s, 0.0, 0.0, 1.0);
}
"""
COPY = """#version 330
in vec2 uv;
out vec4 c;
uniform sampler2D t;
void main() { c = texture(t, uv); }
"""
VERTEX = """#version 330
in vec2 p;
out vec2 uv;
void main() { uv = p * 0.5 + 0.5; gl_Position = vec4(p, 0.0, 1.0); }
"""


def main(argv=None) -> int:
    from simplugin.cliargs import size
    from simplugin.render.context import create_egl

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=size, default=(1280, 720))
    ap.add_argument("--frames", type=int, default=40)
    a = ap.parse_args(argv)
    ctx = create_egl().ctx
    w, h = a.size
    a_tex, b_tex, out_tex = (ctx.texture((w, h), 4) for _ in range(3))
    draw_a, out = ctx.framebuffer([a_tex]), ctx.framebuffer([out_tex])
    ctx.framebuffer([b_tex]).clear(0.2, 0.3, 0.4, 1.0)
    heavy = ctx.program(vertex_shader=VERTEX, fragment_shader=HEAVY)
    copy = ctx.program(vertex_shader=VERTEX, fragment_shader=COPY)
    tri = ctx.buffer(np.array([-1, -1, 3, -1, -1, 3], "f4").tobytes())
    heavy_vao = ctx.vertex_array(heavy, [(tri, "2f", "p")])
    copy_vao = ctx.vertex_array(copy, [(tri, "2f", "p")])
    print(f"{ctx.info['GL_RENDERER']}, {w}x{h}, medians of {a.frames} frames")
    for label, src in (("samples A, just drawn", a_tex), ("samples B, idle", b_tex)):
        rows = []
        for k in range(a.frames + 5):
            t0 = time.perf_counter()
            draw_a.use()
            heavy["k"] = k * 0.01
            heavy_vao.render()
            t1 = time.perf_counter()
            out.use()
            src.use(0)
            copy_vao.render()
            t2 = time.perf_counter()
            ctx.finish()
            t3 = time.perf_counter()
            if k >= 5:
                rows.append(((t1 - t0) * 1e3, (t2 - t1) * 1e3, (t3 - t2) * 1e3))
        med = [statistics.median(r[i] for r in rows) for i in range(3)]
        print(
            f"  copy {label:22s}: heavy pass call {med[0]:6.2f} ms, "
            f"copy call {med[1]:6.2f} ms, finish {med[2]:6.2f} ms"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
