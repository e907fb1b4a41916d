#version 330 core
// The scene program: paper Eq. 5 (Blinn-Phong, ambient from the 24-hour texture)
// and Eq. 6 (day/night blend), then the haze along the view ray (include/fog.glsl), then
// one sRGB encode.
// The numpy oracle of the same maths is simplugin/lighting.py.
//
// Per-frame constants: the Eq. 6 weight u_w and the ambient light u_ipa depend on the
// frame's time and weather only. The renderer computes them once per frame on the CPU
// (simplugin.lighting.day_weight and ambient_at, the same interpolation of the same
// ambient table as include/timeofday.glsl does on the texture; tests/test_frame_constants.py
// holds the two to 1/255) and passes them as uniforms.
//
// Per-vertex diffuse: ka * Ipa + kd * Ipd * max(L.N, 0) is computed per vertex and
// interpolated. For a flat face under the directional sun it is the same at the three
// vertices, so exact. Vertices of curved surfaces (triangles whose vertex normals differ)
// carry layer + 32 (simplugin.render.meshdata.SMOOTH_FLAG) and get the diffuse term per
// fragment, as before. The specular term and the fog stay per fragment.
//
// Switches (#define): INSTANCED (per-instance model matrix), NO_SPECULAR (the adapt
// policy's last levels, and any frame with the sun down), EQ6_DAY / EQ6_NIGHT (w = 1 / 0:
// see main()), UBO (the per-frame uniforms in one uniform block, GL 3.1+), VERTEX_LIT (the
// adapt policy's last level, always with NO_SPECULAR: the diffuse light of curved surfaces,
// the moonlight and the haze per vertex, interpolated; the fragment only fetches, blends
// and encodes. Not the paper's per-pixel maths: docs/rendering.md shows the difference).

#if defined UBO
layout(std140) uniform Frame {
    mat4 m_viewproj;
    vec4 u_eye4;          // xyz: eye; w: fog beta (Koschmieder 3.912 / visibility, per metre)
    vec4 u_sun_dir4;      // xyz: unit, towards the sun; w: Eq. 6 weight of the day colour
    vec4 u_ipa4;          // xyz: Eq. 5 ambient light (linear); w: top of the haze layer, world y
    vec4 u_ipd4;          // xyz: direct sun, diffuse
    vec4 u_ips4;          // xyz: direct sun, specular
    vec4 u_fog_colour4;   // xyz: linear
    vec4 u_moon4;         // xyz: moonlight at night, on ka * mean albedo (simplugin.moon)
};
#define u_eye (u_eye4.xyz)
#define u_fog_beta (u_eye4.w)
#define u_sun_dir (u_sun_dir4.xyz)
#define u_w (u_sun_dir4.w)
#define u_ipa (u_ipa4.xyz)
#define u_fog_top (u_ipa4.w)
#define u_moon_ambient (u_moon4.xyz)
#define u_ipd (u_ipd4.xyz)
#define u_ips (u_ips4.xyz)
#define u_fog_colour (u_fog_colour4.xyz)
#else
uniform mat4 m_viewproj;
uniform vec3 u_eye;
uniform float u_fog_beta;
uniform vec3 u_sun_dir;
uniform float u_w;
uniform vec3 u_ipa;
uniform vec3 u_ipd;
uniform vec3 u_ips;
uniform vec3 u_fog_colour;
uniform float u_fog_top;         // top of the haze layer, world y (include/fog.glsl)
uniform vec3 u_moon_ambient;     // moonlight at night, on ka * mean albedo (simplugin.moon)
#endif
uniform vec4 u_material[32];     // (ka, kd, ks, n) per material
uniform vec3 u_albedo_mean[32];  // linear mean of each material's day texture (moonlight)

#if defined VERTEX_LIT && !defined NO_SPECULAR
#error "VERTEX_LIT is built with NO_SPECULAR only"
#endif

#if defined VERTEX_SHADER

#ifdef VERTEX_LIT
#include "include/fog.glsl"
out float v_fog;                 // the haze transmittance of this vertex
out vec3 v_moon;                 // the moonlight on this vertex's material
#endif

in vec3 in_position;
in vec3 in_normal;
in vec2 in_texcoord_0;
in float in_layer;          // material index = layer of the day/night texture arrays

#ifdef INSTANCED
in mat4 in_model;           // per instance: levels of detail of repeated objects, movers
#endif
// the model matrix is rigid: mat3(in_model) transforms normals. Without INSTANCED the
// vertices are in world space already (the static batch): no matrix at all.

out vec3 v_to_eye;               // eye - world position
out vec3 v_normal;
out vec3 v_uvl;                  // texture coordinates, layer
out vec3 v_diffuse;              // ka * Ipa + kd * Ipd * max(L.N, 0), for flat faces
flat out int v_smooth;           // 1: a curved surface, diffuse per fragment

void main() {
#ifdef INSTANCED
    vec4 world = in_model * vec4(in_position, 1.0);
    vec3 N = mat3(in_model) * in_normal;
#else
    vec4 world = vec4(in_position, 1.0);
    vec3 N = in_normal;
#endif
    v_to_eye = u_eye - world.xyz;
    v_normal = N;
    float code = floor(in_layer + 0.5);              // layer + 32 on curved surfaces
    float layer = mod(code, 32.0);
    v_smooth = code >= 32.0 ? 1 : 0;
    v_uvl = vec3(in_texcoord_0, layer);
    vec4 m = u_material[int(layer)];
    v_diffuse = m.x * u_ipa + m.y * u_ipd * max(dot(u_sun_dir, normalize(N)), 0.0);
#ifdef VERTEX_LIT
    v_fog = fog_transmittance(u_eye, world.xyz, u_fog_beta, u_fog_top);
    v_moon = u_moon_ambient * m.x * u_albedo_mean[int(layer)];
#endif
    gl_Position = m_viewproj * world;
}

#elif defined FRAGMENT_SHADER

#include "include/colour.glsl"
#include "include/fog.glsl"

in vec3 v_to_eye;
in vec3 v_normal;
in vec3 v_uvl;
in vec3 v_diffuse;
flat in int v_smooth;
#ifdef VERTEX_LIT
in float v_fog;
in vec3 v_moon;
#endif

uniform sampler2DArray u_day;    // sRGB albedo, one layer per material
uniform sampler2DArray u_night;  // sRGB night colour with local lights baked in

out vec4 f_colour;

void main() {
    // The Eq. 6 weight is the same for the whole frame. llvmpipe runs both sides of a
    // branch even when its condition is uniform, so the renderer picks a program variant
    // per frame instead (Renderer._variant): EQ6_DAY when w = 1 (no night fetch), EQ6_NIGHT
    // when w = 0 (no day lighting), neither through dawn and dusk; NO_SPECULAR while the
    // sun is down. Each variant gives the same value as the full blend at its w.
    float w = u_w;
    vec3 colour = vec3(0.0);
#if !defined EQ6_NIGHT
#if !defined EQ6_DAY
    if (w > 0.0)     // the blend: both sides run, but LLVM keeps fewer values live this way
#endif
    {
        vec3 albedo = texture(u_day, v_uvl).rgb;
        vec3 light = v_diffuse;
#ifndef VERTEX_LIT
        vec4 m = u_material[int(v_uvl.z)];
        vec3 N = normalize(v_normal);
        if (v_smooth != 0) {   // a curved surface: Eq. 5's diffuse term per fragment
            light = m.x * u_ipa + m.y * u_ipd * max(dot(u_sun_dir, N), 0.0);
        }
#endif
        vec3 day = light * albedo;
#ifndef NO_SPECULAR
        float dist = length(v_to_eye);
        vec3 H = normalize(u_sun_dir + v_to_eye / dist);
        day += m.z * u_ips * pow(max(dot(N, H), 0.0), m.w);
#endif
        colour = day * w;
    }
#endif
#if !defined EQ6_DAY
#if !defined EQ6_NIGHT
    if (w < 1.0)
#endif
    {
        vec3 night = texture(u_night, v_uvl).rgb;
        // moonlight on the material's mean albedo (simplugin.moon): no texture fetch
#ifdef VERTEX_LIT
        night += v_moon;
#else
        night += u_moon_ambient * u_material[int(v_uvl.z)].x * u_albedo_mean[int(v_uvl.z)];
#endif
        colour += night * (1.0 - w);
    }
#endif
    // the haze along the view ray inside the boundary layer (include/fog.glsl)
#ifdef VERTEX_LIT
    float fog = v_fog;
#else
    float fog = fog_transmittance(u_eye, u_eye - v_to_eye, u_fog_beta, u_fog_top);
#endif
    colour = mix(u_fog_colour, colour, fog);
    f_colour = vec4(linear_to_srgb(colour), 1.0);
}

#endif
