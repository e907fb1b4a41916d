#version 330 core
// A textured screen rectangle: the HUD text overlay (premultiplied alpha, blended) and the
// upscale of a render made at a reduced scale (opaque copy with linear filtering).
// No vertex buffer: four vertices of a triangle strip from gl_VertexID.
//
// u_rect: the rectangle in normalised device coordinates (x0, y0, x1, y1).
// u_uv:   the texture rectangle it shows (u0, v0, u1, v1), v = 0 at the bottom.
//
// COPY (the upscale, simplugin.render.offscreen.ScaledRender): the texel and nothing else.
// llvmpipe recognises a fragment shader that only samples one texture and, from a BGRA8
// texture into a BGRA8 target with no depth buffer, copies on its fast "linear" path at a
// third of the cost; a multiply by u_opacity already takes it off that path.

#if defined VERTEX_SHADER

uniform vec4 u_rect;
uniform vec4 u_uv;

out vec2 v_uv;

void main() {
    vec2 corner = vec2(float(gl_VertexID & 1), float((gl_VertexID >> 1) & 1));
    v_uv = mix(u_uv.xy, u_uv.zw, corner);
    gl_Position = vec4(mix(u_rect.xy, u_rect.zw, corner), 0.0, 1.0);
}

#elif defined FRAGMENT_SHADER

uniform sampler2D u_tex;
#ifndef COPY
uniform float u_opacity;   // multiplies the texel (premultiplied alpha keeps this exact)
#endif

in vec2 v_uv;
out vec4 f_colour;

void main() {
    // Texels are passed through: the scene texture already holds sRGB-encoded values and
    // so does the HUD image; no colour-space conversion happens here.
#ifdef COPY
    f_colour = texture(u_tex, v_uv);
#else
    f_colour = texture(u_tex, v_uv) * u_opacity;
#endif
}

#endif
