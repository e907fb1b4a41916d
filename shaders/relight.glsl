#version 330 core
// The static layer's relight (simplugin.render.relight): Eq. 5 and 6 and the haze of
// scene.glsl again, per pixel, from the layer's G-buffer (scene.glsl's GBUFFER outputs)
// instead of from the geometry: a still view whose light drifts (dawn, dusk) gets its
// layer lit anew in a full-screen pass, in strips over a few frames, without drawing a
// triangle. The same expressions as scene.glsl's fragment stage, in the same order; the
// inputs are those values rounded to half floats (tests/test_relight.py holds the two
// within 1/255).
//
// Switches: NO_SPECULAR (as scene.glsl). The per-frame values are plain uniforms
// (include/frame.glsl without UBO), written by simplugin.render.relight.Relight.write.

#include "include/frame.glsl"
#include "include/blinnphong.glsl"
uniform vec4 u_material[32];     // (ka, kd, ks, n) per material
uniform vec3 u_albedo_mean[32];  // linear mean of each material's day texture (moonlight)

#if defined VERTEX_SHADER

void main() {
    // one triangle over the viewport at the far plane: depth-tested with ">" against the
    // layer's depth, it shades the pixels the scene covers and leaves the sky's
    vec2 p = vec2(gl_VertexID == 1 ? 3.0 : -1.0, gl_VertexID == 2 ? 3.0 : -1.0);
    gl_Position = vec4(p, 1.0, 1.0);
}

#elif defined FRAGMENT_SHADER

#include "include/colour.glsl"
#include "include/fog.glsl"

uniform sampler2D g_day;     // rgb: day texture (linear); a: material
uniform sampler2D g_night;   // rgb: night texture (linear)
uniform sampler2D g_normal;  // xyz: unit normal
uniform sampler2D g_to_eye;  // xyz: eye - world position
uniform ivec2 u_origin;      // the viewport's corner in the target (the G-buffer's 0, 0)

out vec4 f_colour;

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy) - u_origin;
    vec4 day4 = texelFetch(g_day, p, 0);
    int mat = int(day4.a + 0.5);
    vec4 m = u_material[mat];
    vec3 to_eye = texelFetch(g_to_eye, p, 0).xyz;
    float w = u_w;
    vec3 colour = vec3(0.0);
    if (w > 0.0) {
        vec3 N = texelFetch(g_normal, p, 0).xyz;
        vec3 day = diffuse_light(m, N) * day4.rgb;
#ifndef NO_SPECULAR
        day += specular_light(m, N, to_eye);
#endif
        colour = day * w;
    }
    if (w < 1.0) {
        vec3 night = texelFetch(g_night, p, 0).rgb;
        night += u_moon_ambient * m.x * u_albedo_mean[mat];
        colour += night * (1.0 - w);
    }
    float fog = fog_transmittance(u_eye, u_eye - to_eye, u_fog_beta, u_fog_top);
    colour = mix(u_fog_colour, colour, fog);
    f_colour = vec4(linear_to_srgb(colour), 1.0);
}

#endif
